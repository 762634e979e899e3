//! The bounded search: exactly the top rows of the exhaustive ranking of a
//! `[layouts]` study, without evaluating every layout at every workspace
//! point (`[rank] search = "bounded"`, the default for the objectives that
//! are an extreme over the workspace: `alpha`, `worst_case`, `max_s_inf`).
//!
//! **Bounds.** A row's sort key is (status, objective). On any subset of the
//! workspace the same aggregates give an *optimistic* key: the minimum of α*
//! over fewer points is no smaller, a maximum no larger, and a point that is
//! rank-deficient or slack on the subset is one of the whole workspace
//! ([`optimistic`]). So a layout whose optimistic key is strictly worse
//! than the exact key of the `K`-th best row found so far cannot reach the
//! top `K`, nor tie with it.
//!
//! **Search.** Layouts are streamed in blocks of [`BLOCK`] (never listed
//! whole). Each block is evaluated on a coarse grid of the workspace (up to
//! [`COARSE_STEPS`] values per axis, its ends included); its layouts are
//! then taken best bound first and evaluated exactly, a few at a time,
//! until the next bound cannot beat the `K`-th row. Thresholds only
//! improve, so a layout passed over could never have entered. Every layout
//! whose key equals the `K`-th row's is evaluated exactly, so the ties
//! (`tie`, `tie_size`) at the boundary are those of the exhaustive ranking.
//!
//! **Exact values.** A layout is evaluated exactly on the chunks the
//! exhaustive study would cut its points into (the same boundaries, the same
//! fold from `Agg::new` in chunk order), so its aggregates, means included,
//! are bit-identical to the exhaustive run's ([`exact_rows`]).
//!
//! **Where `rank_deficient` is the `K`-th row's status** (fewer than `K`
//! layouts without a rank-deficient point), objectives are not compared
//! (rank-deficient rows' aggregates skip points without values): every
//! layout that may be rank-deficient is evaluated exactly.

use super::{cmp_key, fill_row, sort_rows, Row, Status};
use rayon::prelude::*;
use std::cmp::Ordering;
use std::time::Instant;
use taut_core::engine::cpu::CpuBackend;
use taut_core::engine::point::{point_model, point_torque};
use taut_core::engine::Odometer;
use taut_core::engine::{chunks, Agg, Backend, BackendError, Chunk};
use taut_core::saturation::layout::{LayoutColumns, LayoutKernel};
use taut_core::study::rank::{Interference, Objective, RankSpec, RANK_REDUCTIONS};
use taut_core::study::symmetry::{Mirror, GEOMETRY_RTOL, MIRROR_RTOL};
use taut_core::study::{Metric, Op, Reduction, Study};

/// The study of the top layouts: `study`'s text with `[layouts]` listing
/// `found`'s layouts as `sets` (in layout order) and `[rank] search =
/// "exhaustive"`. It is what a bounded run runs into its result
/// directory (and keeps as `study.toml`), so every command reads that
/// result as an ordinary study; `ranking.csv` holds the search's rows.
pub fn window_text(study: &Study, found: &Found) -> Result<String, SearchError> {
    let src = study.text.as_deref().ok_or(SearchError::NoText)?;
    let mut file: taut_core::study::file::StudyFile = taut_core::study::prelude::parse(src)
        .map_err(|e| taut_core::study::StudyError::Invalid {
            path: String::new(),
            message: e.to_string(),
        })?;
    let space = study.layouts.as_ref().expect("a [layouts] study");
    let lay = file.layouts.as_mut().expect("a [layouts] study");
    lay.size = None;
    lay.sizes = None;
    lay.symmetry = None; // the listed top layouts are not searched
    lay.sets = Some(
        found
            .layouts
            .iter()
            .map(|&l| space.names_of(&space.subset(l)))
            .collect(),
    );
    if let Some(r) = file.rank.as_mut() {
        r.search = Some("exhaustive".into());
    }
    let body = toml::to_string(&file).map_err(|e| taut_core::study::StudyError::Invalid {
        path: String::new(),
        message: e.to_string(),
    })?;
    Ok(format!(
        "# The top {} of {} layouts of a bounded search (`rank::search`) of {}:\n# this study lists them as `sets`; ranking.csv holds their exact ranks among all {}.\n{body}",
        found.layouts.len(),
        space.count,
        study
            .source
            .as_ref()
            .map(|p| p.display().to_string())
            .unwrap_or_else(|| "an inline study".into()),
        space.count
    ))
}

/// A bounded run: the search, then the study of the top layouts run into
/// `opts.out` by `backend`, then its ranking (`ranking.csv` from the
/// search) and figures. Returns the result study, the run and the search.
/// `cancel` stops the run of the top layouts as in
/// [`taut_core::run::run_study_cancellable`] (the search itself runs to its end).
pub fn run_bounded(
    study: &Study,
    backend: &dyn Backend,
    opts: &taut_core::run::RunOptions,
    cancel: Option<&std::sync::atomic::AtomicBool>,
) -> Result<(Study, taut_core::run::RunSummary, Found), SearchError> {
    if opts.shard.is_some() {
        return Err(SearchError::Sharded);
    }
    let spec = study.rank.as_ref().expect("a [rank] study");
    // The coarse pass runs on the GPU when the run does (the exact values
    // on the CPU engine).
    let on = (backend.name() == "gpu").then_some(backend);
    let found = search_on(study, spec, on, opts.quiet)?;
    let text = window_text(study, &found)?;
    let window = Study::parse(&text, study.source.as_deref())?;
    let s = taut_core::run::run_study_cancellable(&window, backend, opts, cancel)?;
    Ok((window, s, found))
}

/// Layouts per block of the stream.
pub const BLOCK: usize = 1 << 14;

/// Most values per workspace axis in the coarse pass.
pub const COARSE_STEPS: usize = 5;

/// What the search found and what it cost.
#[derive(Clone, Debug)]
pub struct Found {
    /// The exact top rows (at most `K`), ranked, `cell` = the layout index,
    /// `network` = the position in [`Found::layouts`].
    pub rows: Vec<Row>,
    /// The layouts of `rows`, in layout order (what the result study lists).
    pub layouts: Vec<u64>,
    pub stats: SearchStats,
}

pub use taut_core::output::SearchStats;

/// Why a bounded search could not run.
#[derive(Debug, thiserror::Error)]
pub enum SearchError {
    #[error("{0}")]
    Backend(#[from] BackendError),
    /// The run of the result study (the top layouts) failed.
    #[error(transparent)]
    Run(#[from] taut_core::run::RunError),
    /// The result study did not parse back (a bug: it is written by taut).
    #[error("the study of the top layouts: {0}")]
    Study(#[from] taut_core::study::StudyError),
    #[error("a bounded search is not sharded (it keeps a running top K): run it whole, or shard `[rank] search = \"exhaustive\"`")]
    Sharded,
    #[error("the study has no text to derive the study of its top layouts from")]
    NoText,
    /// `[layouts] symmetry` declared on a study that is not symmetric.
    #[error("`[layouts] symmetry = \"mirror-x\"`: {0}")]
    Symmetry(String),
    /// A layout the stream made is not a valid network.
    #[error("layout `{name}`: {error}")]
    Layout {
        name: String,
        error: taut_core::model::ModelError,
    },
}

/// The optimistic key of a layout from aggregates over a workspace subset.
#[derive(Clone, Copy, Debug)]
struct Bound {
    layout: u64,
    status: Status,
    /// The objective, optimistic (the best value where the subset had none).
    objective: f64,
}

/// The metrics whose aggregates the bounds read: `worst_case` (the points
/// with a value decide rank deficiency), `alpha` (slack), and the
/// objective's own.
fn bound_reductions(objective: Objective, workspace: &[usize]) -> Vec<Reduction> {
    let mut r = vec![
        Reduction {
            metric: Metric::WORST_CASE,
            over: workspace.to_vec(),
            ops: vec![Op::Max],
        },
        Reduction {
            metric: Metric::ALPHA,
            over: workspace.to_vec(),
            ops: vec![Op::Min],
        },
    ];
    if objective == Objective::MaxSInf {
        r.push(Reduction {
            metric: Metric::S_INF,
            over: workspace.to_vec(),
            ops: vec![Op::Max],
        });
    }
    r
}

/// How far a coarse pass's values may lie from the exact ones, relative
/// (`· max(1, |x|)`): its bounds are moved towards better by it.
#[derive(Clone, Copy, Debug)]
struct Widen {
    /// For the objective.
    value: f64,
    /// For the slack test (α\*_min at 0).
    slack: f64,
}

impl Widen {
    /// The CPU engine on every layout's own `G`: the exact values.
    const EXACT: Widen = Widen {
        value: 0.0,
        slack: 0.0,
    };
    /// The f32 GPU kernel: each value within `F32_VALUE_RTOL`·max(1, |x|)
    /// of the f64 one (what `tests/it/gpu.rs` asserts), taken twice (the
    /// tolerance is taken at the f32 value, not the f64 one).
    const F32: Widen = Widen {
        value: 2.0 * super::recheck::F32_VALUE_RTOL,
        slack: 2.0 * super::recheck::F32_VALUE_RTOL,
    };
    /// The layout kernel (`taut_core::saturation::layout`): values within
    /// `KERNEL_RTOL`; an α\* of 0 is never its own (it hands near-slack
    /// layouts back to the per-layout path), so the slack test is exact.
    const KERNEL: Widen = Widen {
        value: taut_core::saturation::layout::KERNEL_RTOL,
        slack: 0.0,
    };
}

/// The optimistic key from the subset's aggregates (`[worst_case, alpha,
/// s_inf?]`, see [`bound_reductions`]).
///
/// `widen`: how far the coarse pass's values may be from the exact ones
/// ([`Widen`]); every value is moved by it towards better: `slack` only
/// where α*_min is below 0 by more than it, the objective made better by
/// it. Rank deficiency is decided on the host in f64 on every path.
fn optimistic(layout: u64, a: &[Agg], objective: Objective, widen: Widen) -> Bound {
    let (w, al) = (&a[0], &a[1]);
    let tol = |x: f64, rtol: f64| rtol * x.abs().max(1.0);
    // Each rule holds on the whole workspace if it holds on a subset.
    let status = if w.numeric < w.points {
        Status::RankDeficient
    } else if al.numeric > 0 && !(al.min + tol(al.min, widen.slack) > 0.0) {
        Status::Slack
    } else {
        Status::Ok
    };
    let best = if objective.maximise() {
        f64::INFINITY
    } else {
        f64::NEG_INFINITY
    };
    let value = match objective {
        Objective::Alpha => (al.numeric > 0).then_some(al.min),
        Objective::WorstCase => (w.numeric > 0).then_some(w.max),
        Objective::MaxSInf => (a[2].numeric > 0).then_some(a[2].max),
        _ => unreachable!("RankSpec allows bounded searches for extremes only"),
    };
    let objective = match value {
        Some(v) if objective.maximise() => v + tol(v, widen.value),
        Some(v) => v - tol(v, widen.value),
        None => best,
    };
    Bound {
        layout,
        status,
        objective,
    }
}

/// Whether a layout with bound `b` may rank at or above row `t` (its exact
/// key is no better than the bound).
fn may_reach(b: &Bound, t: &Row, objective: Objective) -> bool {
    match b.status.cmp(&t.status) {
        Ordering::Less => true,
        Ordering::Greater => false,
        // rank-deficient aggregates skip points: no objective bound
        Ordering::Equal if t.status == Status::RankDeficient => true,
        Ordering::Equal => {
            cmp_key(b.objective, t.objective(objective), objective.maximise()) != Ordering::Greater
        }
    }
}

/// Best bound first: status, objective, layout.
fn cmp_bounds(a: &Bound, b: &Bound, objective: Objective) -> Ordering {
    a.status
        .cmp(&b.status)
        .then(cmp_key(a.objective, b.objective, objective.maximise()))
        .then(a.layout.cmp(&b.layout))
}

/// Indices of `len` values spread over an axis, both ends included.
fn coarse_indices(len: usize) -> Vec<usize> {
    let c = len.min(COARSE_STEPS);
    if c <= 1 {
        return vec![0];
    }
    (0..c)
        .map(|i| (i * (len - 1) + (c - 1) / 2) / (c - 1))
        .collect()
}

/// The study evaluated on the workspace subset: every workspace axis cut
/// to [`coarse_indices`], no fields, only the bound reductions.
fn coarse_study(study: &Study, spec: &RankSpec) -> Study {
    let mut c = study.layout_window(&[0]);
    for &a in &spec.workspace {
        let idx = coarse_indices(c.axes[a].len());
        let ax = &mut c.axes[a];
        ax.values = idx.iter().map(|&i| ax.values[i]).collect();
        ax.internal = idx.iter().map(|&i| ax.internal[i]).collect();
    }
    c.fields.clear();
    c.reductions = bound_reductions(spec.objective, &spec.workspace);
    c.plots.clear();
    c
}

/// The study of `layouts` (indices into the study's layout space), its
/// networks checked.
fn window(study: &Study, layouts: &[u64]) -> Result<Study, SearchError> {
    let w = study.layout_window(layouts);
    for n in &w.networks {
        n.validate().map_err(|error| SearchError::Layout {
            name: n.name().to_string(),
            error,
        })?;
    }
    Ok(w)
}

/// Evaluates every chunk of `w` (in parallel) and folds each reduction's
/// partials per cell in chunk order.
/// `on`: a backend that parallelises a chunk itself (the GPU), given the
/// chunks one by one; `None`: the CPU engine, a chunk per rayon task.
fn fold_chunks(
    w: &Study,
    pieces: &[Chunk],
    cells: usize,
    on: Option<&dyn Backend>,
) -> Result<Vec<Vec<Agg>>, BackendError> {
    let cpu = CpuBackend { threads: 1 };
    let parts: Vec<Vec<Vec<Agg>>> = match on {
        None => pieces
            .par_iter()
            .map(|c| cpu.eval_chunk(w, *c).map(|r| r.reductions))
            .collect::<Result<_, _>>()?,
        Some(b) => pieces
            .iter()
            .map(|c| b.eval_chunk(w, *c).map(|r| r.reductions))
            .collect::<Result<_, _>>()?,
    };
    let mut out: Vec<Vec<Agg>> = (0..cells)
        .map(|c| vec![Agg::new(c as u64); w.reductions.len()])
        .collect();
    for part in &parts {
        for (ri, aggs) in part.iter().enumerate() {
            for a in aggs {
                out[a.cell as usize][ri].merge(a);
            }
        }
    }
    Ok(out)
}

/// What the search checks besides the metrics: interference, at the
/// coarse configurations and at every workspace configuration.
struct Checks<'a> {
    spec: &'a RankSpec,
    coarse: super::interference::Configs,
    all: super::interference::Configs,
    /// The backend of the coarse pass (`None`: the CPU engine); a device
    /// failure there sets it to `None` and says why in `fell_back`.
    coarse_on: std::sync::Mutex<Option<&'a dyn Backend>>,
    fell_back: std::sync::Mutex<Option<String>>,
    /// The layout kernel of the coarse pass on the CPU (`None` where the
    /// space or the bound metrics do not take it, see [`layout_kernel`]).
    kernel: Option<std::sync::Arc<LayoutKernel>>,
}

/// The layout kernel for the coarse study `coarse`, where its evaluated
/// metrics read only the facets (no least-squares data, which the kernel's
/// layouts do not carry) and the space's full network takes one.
fn layout_kernel(coarse: &Study) -> Option<std::sync::Arc<LayoutKernel>> {
    let facets_only = coarse.evaluated().iter().all(|m| {
        let n = m.needs();
        !(n.s_ls || n.ls_rows || n.tau_norm)
    });
    let space = coarse.layouts.as_ref()?;
    facets_only
        .then(|| LayoutKernel::new(space.full_network()))
        .flatten()
        .map(std::sync::Arc::new)
}

/// Optimistic bounds of `layouts` from the coarse study `coarse`, and of
/// each one's mirror image `mirrors[i]` where it is another layout
/// (`[layouts] symmetry`); with `[rank] interference = "exclude"`, layouts
/// that interfere at a coarse configuration are left out (they interfere
/// in the workspace).
fn bounds(
    coarse: &Study,
    layouts: &[u64],
    mirrors: &[u64],
    checks: &Checks,
) -> Result<Vec<Bound>, SearchError> {
    let objective = checks.spec.objective;
    let mut w = window(coarse, layouts)?;
    let per: u64 = w.axes[1..].iter().map(|a| a.len() as u64).product();
    let on = *checks.coarse_on.lock().expect("not poisoned");
    // about four chunks per thread (one per block on the GPU), whole layouts each
    let per_chunk = match on {
        None => (layouts.len() as u64)
            .div_ceil(4 * rayon::current_num_threads() as u64)
            .max(1),
        Some(_) => layouts.len().max(1) as u64,
    };
    w.chunk_points = per * per_chunk;
    // On the CPU, through the layout kernel where the space has one.
    let kernel = match (on, &checks.kernel) {
        (None, Some(k)) => {
            let space = coarse.layouts.as_ref().expect("a [layouts] study");
            w.layout_columns = Some(LayoutColumns {
                kernel: k.clone(),
                columns: layouts
                    .iter()
                    .map(|&l| space.columns_of(&space.subset(l)))
                    .collect(),
            });
            true
        }
        _ => false,
    };
    let widen = match (on, kernel) {
        (Some(_), _) => Widen::F32,
        (None, true) => Widen::KERNEL,
        (None, false) => Widen::EXACT,
    };
    let aggs = match fold_chunks(&w, &chunks(&w), layouts.len(), on) {
        Ok(a) => a,
        // The GPU cannot take it (e.g. host tables too costly): the CPU
        // engine does this and every later block, as a run falls back.
        Err(BackendError::Device(why)) if on.is_some() => {
            *checks.coarse_on.lock().expect("not poisoned") = None;
            *checks.fell_back.lock().expect("not poisoned") = Some(why);
            return bounds(coarse, layouts, mirrors, checks);
        }
        Err(e) => return Err(e.into()),
    };
    let mode = checks.spec.interference;
    let c = &checks.spec.clearance;
    // with interference checked: a layout that interferes at a coarse
    // configuration is excluded, or ranked as interfering
    let checked = |mut b: Bound, net: &taut_core::model::AnyNetwork| {
        if mode != Interference::Ignore && super::interference::any(net, &checks.coarse, c) {
            if mode == Interference::Exclude {
                return None;
            }
            b.status = super::with_interference(b.status, 1.0);
        }
        Some(b)
    };
    let space = coarse.layouts.as_ref().expect("a [layouts] study");
    let out: Vec<Vec<Bound>> = layouts
        .par_iter()
        .zip(mirrors)
        .zip(&aggs)
        .zip(&w.networks)
        .map(|(((&l, &m), a), net)| {
            let b = optimistic(l, a, objective, widen);
            let mut v: Vec<Bound> = checked(b, net).into_iter().collect();
            // its mirror image, bounded from it (`[layouts] symmetry`)
            if m != l {
                v.extend(checked(mirror_bound(&b, m, objective), &space.network(m)));
            }
            v
        })
        .collect();
    Ok(out.into_iter().flatten().collect())
}

/// The bound of layout `m`, the mirror image of `b`'s layout: the same
/// workspace extremes up to rounding (`taut_core::study::symmetry`), so
/// `b`'s objective moved towards better by [`MIRROR_RTOL`]; the status `ok`
/// (a status the image has only from a threshold its rounding might not
/// cross; the mirror's own interference is checked by the caller).
fn mirror_bound(b: &Bound, m: u64, objective: Objective) -> Bound {
    let tol = MIRROR_RTOL * b.objective.abs().max(1.0);
    Bound {
        layout: m,
        status: Status::Ok,
        objective: if objective.maximise() {
            b.objective + tol
        } else {
            b.objective - tol
        },
    }
}

/// The exact rows of `layouts`: each evaluated on the pieces of the chunks
/// the exhaustive study cuts its points into, folded as a run folds them,
/// so every aggregate is the exhaustive run's to the bit.
fn exact_rows(study: &Study, checks: &Checks, layouts: &[u64]) -> Result<Vec<Row>, SearchError> {
    let spec = checks.spec;
    let mut w = window(study, layouts)?;
    w.fields.clear();
    w.plots.clear();
    w.reductions = RANK_REDUCTIONS
        .iter()
        .map(|(m, ops)| Reduction {
            metric: *m,
            over: spec.workspace.clone(),
            ops: ops.to_vec(),
        })
        .collect();
    let per: u64 = w.axes[1..].iter().map(|a| a.len() as u64).product();
    let c = study.chunk_points;
    let mut pieces = Vec::new();
    for (j, &l) in layouts.iter().enumerate() {
        let (start, end) = (l * per, (l + 1) * per);
        let mut a = start;
        while a < end {
            let b = end.min((a / c + 1) * c);
            pieces.push(Chunk {
                index: pieces.len() as u64,
                start: j as u64 * per + (a - start),
                end: j as u64 * per + (b - start),
            });
            a = b;
        }
    }
    let aggs = fold_chunks(&w, &pieces, layouts.len(), None)?;
    let rows: Vec<Row> = layouts
        .par_iter()
        .zip(&aggs)
        .zip(&w.networks)
        .map(|((&l, a), net)| {
            let mut r = Row {
                cell: l as usize,
                network: 0,
                design: Vec::new(),
                alpha_min: f64::NAN,
                worst_case_max: f64::NAN,
                feasible_fraction: f64::NAN,
                s_inf_mean: f64::NAN,
                s_inf_max: f64::NAN,
                bound_ls_max: f64::NAN,
                points: 0,
                infeasible: 0,
                interference: if spec.interference == Interference::Ignore {
                    0.0
                } else {
                    super::interference::fraction(net, &checks.all, &spec.clearance)
                },
                status: Status::Ok,
                rank: 0,
                tie: 0,
                tie_size: 0,
            };
            // RANK_REDUCTIONS order: s_inf, worst_case, alpha, bound_ls
            fill_row(&mut r, &a[0], &a[1], &a[2], &a[3]);
            r
        })
        .collect();
    Ok(if spec.interference == Interference::Exclude {
        rows.into_iter().filter(|r| r.interference == 0.0).collect()
    } else {
        rows
    })
}

/// The best rows so far: every exact row whose key is no worse than the
/// `K`-th's (so the boundary's tie is whole), sorted.
struct Best {
    k: usize,
    objective: Objective,
    rows: Vec<Row>,
}

impl Best {
    /// The `K`-th row, once there are `K`.
    fn threshold(&self) -> Option<&Row> {
        self.rows.get(self.k - 1)
    }

    fn add(&mut self, rows: Vec<Row>) {
        self.rows.extend(rows);
        sort_rows(&mut self.rows, self.objective);
        if let Some(t) = self.threshold().cloned() {
            let o = self.objective;
            self.rows.retain(|r| {
                r.status < t.status
                    || (r.status == t.status
                        && cmp_key(r.objective(o), t.objective(o), o.maximise())
                            != Ordering::Greater)
            });
        }
    }

    fn can_enter(&self, b: &Bound) -> bool {
        self.threshold()
            .is_none_or(|t| may_reach(b, t, self.objective))
    }
}

/// Progress lines on stderr, at most one every two seconds.
struct Progress {
    start: Instant,
    last: Instant,
    quiet: bool,
}

impl Progress {
    fn report(&mut self, done: u64, total: u64, refined: u64, best: &Best, force: bool) {
        if self.quiet || (!force && self.last.elapsed().as_secs_f64() < 2.0) {
            return;
        }
        self.last = Instant::now();
        let t = self.start.elapsed().as_secs_f64();
        let eta = if done > 0 {
            t * (total - done) as f64 / done as f64
        } else {
            f64::NAN
        };
        let kth = best
            .threshold()
            .map(|r| {
                format!(
                    "{}-th {} = {} ({})",
                    best.k,
                    super::objective_column(best.objective),
                    r.objective(best.objective),
                    r.status.name()
                )
            })
            .unwrap_or_else(|| format!("fewer than {} rows yet", best.k));
        eprintln!(
            "search: {done}/{total} layouts ({:.1} %), {refined} evaluated exactly, {kth}, {t:.1} s, ETA {eta:.0} s",
            100.0 * done as f64 / total.max(1) as f64
        );
    }
}

/// The exact top `K` rows (`K` = [`super::recheck::recheck_k`]: `top`, at
/// least 10) of the exhaustive ranking of `study`, by branch and bound; the
/// layouts stream from `study.layouts`.
pub fn search(study: &Study, spec: &RankSpec, quiet: bool) -> Result<Found, SearchError> {
    search_on(study, spec, None, quiet)
}

/// [`search`] with the coarse pass preparing every layout's own `G` (no
/// layout kernel): the reference the kernel is tested and timed against.
pub fn search_per_layout(
    study: &Study,
    spec: &RankSpec,
    quiet: bool,
) -> Result<Found, SearchError> {
    search_with(study, spec, None, false, quiet)
}

/// [`search`] with its coarse pass on `coarse_on` (the f32 GPU kernel: its
/// bounds are widened by the kernel's tolerance, see [`optimistic`]); the
/// exact values are the CPU engine's either way.
pub fn search_on(
    study: &Study,
    spec: &RankSpec,
    coarse_on: Option<&dyn Backend>,
    quiet: bool,
) -> Result<Found, SearchError> {
    search_with(study, spec, coarse_on, true, quiet)
}

/// The search; `kernel`: a CPU coarse pass may take the layout kernel.
fn search_with(
    study: &Study,
    spec: &RankSpec,
    coarse_on: Option<&dyn Backend>,
    kernel: bool,
    quiet: bool,
) -> Result<Found, SearchError> {
    let start = Instant::now();
    let space = study
        .layouts
        .as_ref()
        .expect("bounded searches rank [layouts]");
    if let Some(why) = space.mirror.as_ref().and_then(|m| mirror_refusal(study, m)) {
        return Err(SearchError::Symmetry(why));
    }
    let k = super::recheck::recheck_k(spec);
    let per: u64 = study.axes[1..].iter().map(|a| a.len() as u64).product();
    let coarse = coarse_study(study, spec);
    let checks = Checks {
        spec,
        coarse: if spec.interference == Interference::Ignore {
            Default::default()
        } else {
            super::interference::workspace_configs(&coarse)
        },
        all: if spec.interference == Interference::Ignore {
            Default::default()
        } else {
            super::interference::workspace_configs(&study.layout_window(&[0]))
        },
        coarse_on: std::sync::Mutex::new(coarse_on),
        fell_back: std::sync::Mutex::new(None),
        kernel: if kernel { layout_kernel(&coarse) } else { None },
    };
    let coarse_per: u64 = coarse.axes[1..].iter().map(|a| a.len() as u64).product();
    let mut best = Best {
        k,
        objective: spec.objective,
        rows: Vec::new(),
    };
    let mut progress = Progress {
        start,
        last: start,
        quiet,
    };
    let batch = (2 * rayon::current_num_threads()).max(4);
    let (mut refined, mut done, mut coarse_layouts) = (0u64, 0u64, 0u64);
    while done < space.count {
        let n = (space.count - done).min(BLOCK as u64);
        // with a symmetry, the first of each mirror pair (its image is
        // bounded from it, whichever block it is in)
        let (block, mirrors): (Vec<u64>, Vec<u64>) = (done..done + n)
            .map(|l| (l, space.mirror_of(l)))
            .filter(|&(l, m)| m >= l)
            .unzip();
        coarse_layouts += block.len() as u64;
        let mut bs = bounds(&coarse, &block, &mirrors, &checks)?;
        bs.sort_by(|a, b| cmp_bounds(a, b, spec.objective));
        let mut i = 0;
        while i < bs.len() && best.can_enter(&bs[i]) {
            let take: Vec<u64> = bs[i..bs.len().min(i + batch)]
                .iter()
                .filter(|b| best.can_enter(b))
                .map(|b| b.layout)
                .collect();
            i = bs.len().min(i + batch);
            refined += take.len() as u64;
            best.add(exact_rows(study, &checks, &take)?);
        }
        done += n;
        progress.report(done, space.count, refined, &best, false);
    }
    progress.report(done, space.count, refined, &best, true);
    let fell_back = checks.fell_back.lock().expect("not poisoned").clone();
    let mut rows = best.rows;
    rows.truncate(k);
    let mut layouts: Vec<u64> = rows.iter().map(|r| r.cell as u64).collect();
    layouts.sort_unstable();
    for r in &mut rows {
        r.network = layouts.binary_search(&(r.cell as u64)).expect("listed");
    }
    Ok(Found {
        rows,
        layouts,
        stats: SearchStats {
            layouts: space.count,
            workspace_points: per,
            coarse_points: coarse_per,
            refined,
            evaluations: coarse_layouts * coarse_per + refined * per,
            mirrored: space.count - coarse_layouts,
            exhaustive_evaluations: space.count * per,
            seconds: start.elapsed().as_secs_f64(),
            coarse_kernel: checks.kernel.as_ref().map_or(0, |k| k.answered()),
            coarse_backend: match (coarse_on, fell_back.as_ref()) {
                (_, Some(why)) => format!("cpu (the GPU refused: {why})"),
                (Some(b), None) => b.name().into(),
                (None, None) => "cpu".into(),
            },
        },
    })
}

/// Why a study's workspace is not its own mirror image, if it is not
/// (`taut_core::study::symmetry`): the torque box must be its own image and
/// every workspace grid point (its `q` and `τ`, gravity included) must have
/// its image among the grid points.
fn mirror_refusal(study: &Study, m: &Mirror) -> Option<String> {
    let near = |a: &[f64], b: &[f64], tol: f64| a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tol);
    if let Some(b) = &study.torque_box {
        let scale = b
            .center
            .iter()
            .chain(&b.half)
            .fold(1.0f64, |a, x| a.max(x.abs()));
        let half: Vec<f64> = m.tau(&b.half).iter().map(|x| -x).collect();
        if !(near(&m.tau(&b.center), &b.center, GEOMETRY_RTOL * scale)
            && near(&half, &b.half, GEOMETRY_RTOL * scale))
        {
            return Some(format!(
                "the torque box (centre {:?}, half-widths {:?}) is not its own mirror image (τ'_P(k) = −τ_k)",
                b.center, b.half
            ));
        }
    }
    let per: u64 = study.axes[1..].iter().map(|a| a.len() as u64).product();
    let user: Vec<usize> = (0..study.axes.len()).collect();
    let mut points = Vec::with_capacity(per as usize);
    for flat in 0..per {
        let od = Odometer::new(&study.axes, &user, flat);
        let (ni, model) = point_model(study, &od);
        let Ok((net, q)) = model else {
            return Some(format!("grid point {flat} has no model to mirror"));
        };
        let tau = point_torque(study, ni, &od, &net, &q);
        points.push([q, tau].concat());
    }
    let scale = points.iter().flatten().fold(1.0f64, |a, x| a.max(x.abs()));
    let tol = GEOMETRY_RTOL * scale;
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_by(|&a, &b| points[a][0].total_cmp(&points[b][0]));
    let n = study.n;
    for p in &points {
        let image = [m.q(&p[..n]), m.tau(&p[n..])].concat();
        let from = order.partition_point(|&i| points[i][0] < image[0] - tol);
        let found = order[from..]
            .iter()
            .take_while(|&&i| points[i][0] <= image[0] + tol)
            .any(|&i| near(&points[i], &image, tol));
        if !found {
            return Some(format!(
                "the workspace is not its own mirror image (q'_P(k) = π − q_k, τ'_P(k) = −τ_k): the point q = {:?}, τ = {:?} has no image among the grid points (q' = {:?}, τ' = {:?})",
                &p[..n],
                &p[n..],
                &image[..n],
                &image[n..]
            ));
        }
    }
    None
}
