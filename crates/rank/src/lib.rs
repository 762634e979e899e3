//! Design metrics and rankings of tendon layouts and designs.
//!
//! A study with a `[rank]` table reduces, per cell of the network/`layout`
//! axis × the design axes (axes bound to model parameters), over the
//! *workspace* axes (those bound to `q.K` or `tau.K` only), with the engine's
//! own `[[reduce]]` machinery (so both backends compute them):
//!
//! | column | reduction | MATH.md |
//! |---|---|---|
//! | `alpha_min` | min of `α*`: the largest α with α·(τ + τ_box) sustainable for every vertex τ_box of the torque box (it scales the whole torque, [`ALPHA_DEFINITION`]) | §6 |
//! | `worst_case_max` | max of `max_{τ∈T} S∞` | §6 |
//! | `feasible_fraction` | share of points with `S∞ < 1` (infeasible = saturated) | §6 |
//! | `s_inf_mean`, `s_inf_max` | mean and max of `S∞` | §4 |
//! | `bound_ls_max`, `bound_ratio` | max of the §4 bound `k₁ + k₂‖τ‖∞`, and its ratio to `s_inf_max` (the leverage comparison of §4: how far the paper's bound is from the exact value) | §6 |
//!
//! **Status.** `rank_deficient`: at some workspace point the torque box leaves
//! `range G` (rank lost) or a tendon has zero length (`worst_case` has
//! infeasible points). `slack`: otherwise, but at some configuration no
//! strictly positive tension has `G t = 0`, i.e. `S∞(τ = 0) ≥ 1` (then `α* = 0`,
//! MATH.md §6), so not every tendon can be held taut. `ok`: neither.
//!
//! **Order.** `ok` before `slack` before `rank_deficient`; within a status by
//! the objective (best first, NaN last), then `alpha_min` (larger first),
//! `worst_case_max`, `s_inf_mean` (smaller first), `feasible_fraction` (larger
//! first), and finally the cell index (layout order), so ties are broken the
//! same way on every machine. Metrics are compared to 10 significant digits,
//! so values equal but for rounding are ties. Rows of equal status and
//! objective form a tie (`Row::tie`, `Row::tie_size`), and `ranking.csv`
//! puts its metric columns in this order ([`metric_columns`]).
//!
//! **Backends.** A ranking of a GPU (f32) result re-evaluates in f64, on the
//! CPU engine, every layout whose objective lies within the kernel's
//! tolerance of the top `K` (`top`, at least 10), so the published order and
//! values are the CPU's ([`recheck`]); `manifest.json` records how many
//! (`ranking.rechecked_f64`).

mod error;
pub mod figures;
pub mod interference;
pub mod recheck;
pub mod search;

pub use error::RankError;

use std::cmp::Ordering;
use std::path::{Path, PathBuf};
use taut_core::engine::Agg;
pub use taut_core::study::rank::{
    is_workspace, Crossover, Interference, Objective, RankSpec, RANK_REDUCTIONS,
};
use taut_core::study::{AxisClass, Metric, Study};

type Result<T, E = RankError> = std::result::Result<T, E>;

/// Why a layout cannot serve everywhere in its workspace.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Status {
    Ok,
    /// Otherwise ok, but a tendon passes through a bar or crosses another
    /// somewhere in the workspace (`[rank] interference = "mark"`).
    Interferes,
    Slack,
    RankDeficient,
}

impl Status {
    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Interferes => "interferes",
            Status::Slack => "slack",
            Status::RankDeficient => "rank_deficient",
        }
    }
}

/// One ranked cell: a layout (network) and a design point.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// Cell index (network-major over the kept axes, C order).
    pub cell: usize,
    pub network: usize,
    /// Values of the design axes (axis units).
    pub design: Vec<f64>,
    pub alpha_min: f64,
    pub worst_case_max: f64,
    pub feasible_fraction: f64,
    pub s_inf_mean: f64,
    pub s_inf_max: f64,
    pub bound_ls_max: f64,
    pub points: u64,
    /// Workspace points without a `worst_case` value.
    pub infeasible: u64,
    /// Share of workspace points where the layout interferes (0 unless
    /// `[rank] interference` checks it).
    pub interference: f64,
    pub status: Status,
    /// 1 = best.
    pub rank: usize,
    /// The rank of the first row of this row's tie: rows of the same status
    /// whose objectives are equal (to [`KEY_DIGITS`] digits) share it; the
    /// tie-breaks (see the module docs) ordered them.
    pub tie: usize,
    /// How many rows share the tie (1: none).
    pub tie_size: usize,
}

impl Row {
    /// The value of `o` for this row.
    pub fn objective(&self, o: Objective) -> f64 {
        match o {
            Objective::Alpha => self.alpha_min,
            Objective::WorstCase => self.worst_case_max,
            Objective::FeasibleFraction => self.feasible_fraction,
            Objective::MeanSInf => self.s_inf_mean,
            Objective::MaxSInf => self.s_inf_max,
        }
    }

    pub fn bound_ratio(&self) -> f64 {
        self.bound_ls_max / self.s_inf_max
    }
}

/// The status from the aggregates (see the module docs).
pub fn status_of(infeasible: u64, worst_case_max: f64, alpha_min: f64) -> Status {
    if infeasible > 0 || worst_case_max.is_nan() {
        Status::RankDeficient
    } else if !(alpha_min > 0.0) {
        Status::Slack
    } else {
        Status::Ok
    }
}

/// `x` to [`KEY_DIGITS`] significant digits: design metrics that differ by
/// rounding only (the exchange path's α* of layouts limited by the same
/// facet, say) compare equal and fall through to the next key. Rounding is a
/// function of each value alone, so the order stays total.
pub fn key(x: f64) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let e = x.abs().log10().floor() as i32 - (KEY_DIGITS - 1);
    let unit = 10f64.powi(e);
    if unit == 0.0 || !unit.is_finite() {
        return x; // beyond f64's exponents: compare as is
    }
    (x / unit).round() * unit
}

/// Significant digits the ranking compares metrics to.
pub const KEY_DIGITS: i32 = 10;

/// A row's metrics from its aggregates over the workspace (`s_inf`,
/// `worst_case`, `alpha`, `bound_ls`): the values the reduction CSVs hold
/// (`run::finish::reduction_csv`), and the status.
pub(crate) fn fill_row(r: &mut Row, s: &Agg, w: &Agg, al: &Agg, b: &Agg) {
    let max = |a: &Agg| if a.numeric > 0 { a.max } else { f64::NAN };
    let min = |a: &Agg| if a.numeric > 0 { a.min } else { f64::NAN };
    let mean = |a: &Agg| {
        if a.numeric > 0 {
            a.sum / a.numeric as f64
        } else {
            f64::NAN
        }
    };
    r.alpha_min = min(al);
    r.worst_case_max = max(w);
    r.feasible_fraction = s.feasible as f64 / s.points.max(1) as f64;
    r.s_inf_mean = mean(s);
    r.s_inf_max = max(s);
    r.bound_ls_max = max(b);
    r.points = w.points;
    r.infeasible = w.points - w.numeric;
    r.status = with_interference(
        status_of(r.infeasible, r.worst_case_max, r.alpha_min),
        r.interference,
    );
}

pub(crate) fn cmp_key(a: f64, b: f64, maximise: bool) -> Ordering {
    let (a, b) = (key(a), key(b));
    match (a.is_nan(), b.is_nan()) {
        (true, true) => Ordering::Equal,
        (true, false) => Ordering::Greater,
        (false, true) => Ordering::Less,
        _ if maximise => b.total_cmp(&a),
        _ => a.total_cmp(&b),
    }
}

/// Sorts `rows` (see the module docs) and numbers them from 1.
pub fn sort_rows(rows: &mut [Row], objective: Objective) {
    rows.sort_by(|a, b| {
        a.status
            .cmp(&b.status)
            .then(cmp_key(
                a.objective(objective),
                b.objective(objective),
                objective.maximise(),
            ))
            .then(cmp_key(a.alpha_min, b.alpha_min, true))
            .then(cmp_key(a.worst_case_max, b.worst_case_max, false))
            .then(cmp_key(a.s_inf_mean, b.s_inf_mean, false))
            .then(cmp_key(a.feasible_fraction, b.feasible_fraction, true))
            .then(a.cell.cmp(&b.cell))
    });
    for (i, r) in rows.iter_mut().enumerate() {
        r.rank = i + 1;
    }
    // Ties: runs of equal status and objective.
    let mut start = 0;
    for i in 1..=rows.len() {
        let same = i < rows.len()
            && rows[i].status == rows[start].status
            && cmp_key(
                rows[i].objective(objective),
                rows[start].objective(objective),
                false,
            ) == Ordering::Equal;
        if !same {
            for r in &mut rows[start..i] {
                r.tie = start + 1;
                r.tie_size = i - start;
            }
            start = i;
        }
    }
}

/// The metric columns of `ranking.csv` in the order the ranking compares
/// them: the objective's own column, then the tie-breaks `alpha_min`,
/// `worst_case_max`, `s_inf_mean`, `feasible_fraction` (the objective's not
/// repeated), then the columns that only inform.
pub fn metric_columns(objective: Objective) -> Vec<&'static str> {
    let own = objective_column(objective);
    let mut v = vec![own];
    v.extend(tie_breaks(objective));
    for c in ["s_inf_max", "bound_ls_max", "bound_ratio"] {
        if c != own {
            v.push(c);
        }
    }
    v
}

/// The tie-breaks after the objective, in order (its own column left out).
pub fn tie_breaks(objective: Objective) -> Vec<&'static str> {
    let own = objective_column(objective);
    [
        "alpha_min",
        "worst_case_max",
        "s_inf_mean",
        "feasible_fraction",
    ]
    .into_iter()
    .filter(|c| *c != own)
    .collect()
}

/// The column holding an objective's value.
pub fn objective_column(objective: Objective) -> &'static str {
    match objective {
        Objective::Alpha => "alpha_min",
        Objective::WorstCase => "worst_case_max",
        Objective::FeasibleFraction => "feasible_fraction",
        Objective::MeanSInf => "s_inf_mean",
        Objective::MaxSInf => "s_inf_max",
    }
}

impl Row {
    /// The value of a column of [`metric_columns`].
    pub fn column(&self, name: &str) -> f64 {
        match name {
            "alpha_min" => self.alpha_min,
            "worst_case_max" => self.worst_case_max,
            "s_inf_mean" => self.s_inf_mean,
            "feasible_fraction" => self.feasible_fraction,
            "s_inf_max" => self.s_inf_max,
            "bound_ls_max" => self.bound_ls_max,
            "bound_ratio" => self.bound_ratio(),
            _ => f64::NAN,
        }
    }
}

/// A ranking read back from a result directory.
#[derive(Clone, Debug)]
pub struct Ranking {
    pub rows: Vec<Row>,
    pub file: PathBuf,
    /// Rows re-evaluated in f64 ([`recheck`]; 0 unless the result came from
    /// the GPU backend).
    pub rechecked_f64: usize,
    /// A bounded search's work ([`search`]; `None`: every cell ranked).
    pub search: Option<search::SearchStats>,
    /// The tendons every ranked layout has (of the whole layout space).
    pub shared_tendons: Vec<String>,
}

impl Ranking {
    pub fn count(&self, s: Status) -> usize {
        self.rows.iter().filter(|r| r.status == s).count()
    }

    /// One line for the user.
    pub fn summary(&self, what: &str) -> String {
        let interferes = match self.count(Status::Interferes) {
            0 => String::new(),
            n => format!(", {n} interfere"),
        };
        format!(
            "ranking: {} {what}: {} ok{interferes}, {} slack (cannot hold every tendon taut somewhere), {} rank-deficient",
            self.rows.len(),
            self.count(Status::Ok),
            self.count(Status::Slack),
            self.count(Status::RankDeficient)
        )
    }

    /// The winner's line: its name, objective, and the size of the top tie
    /// (`name` of a row: its layout and design).
    pub fn winner(&self, objective: Objective, name: impl Fn(&Row) -> String) -> String {
        let Some(w) = self.rows.first() else {
            return "winner: none (nothing ranked)".into();
        };
        let tie = if w.tie_size > 1 {
            format!(
                "; {} rows tie on {} (ranks 1–{}), ordered by the tie-breaks {}",
                w.tie_size,
                objective_column(objective),
                w.tie_size,
                tie_breaks(objective).join(", ")
            )
        } else {
            "; no tie".into()
        };
        format!(
            "winner: {} ({} = {}, {}){tie}",
            name(w),
            objective_column(objective),
            w.objective(objective),
            w.status.name()
        )
    }
}

/// Reads one reduction CSV: per row, the named op columns and `points`, `infeasible`.
fn read_reduction(dir: &Path, file: &str, ops: &[&str]) -> Result<Vec<(Vec<f64>, u64, u64)>> {
    let path = dir.join(file);
    let text = std::fs::read_to_string(&path).map_err(|error| RankError::Read {
        path: path.clone(),
        error,
    })?;
    let mut lines = text.lines();
    let head: Vec<&str> = lines
        .next()
        .ok_or_else(|| RankError::Empty { path: path.clone() })?
        .split(',')
        .collect();
    let col = |name: &str| {
        head.iter()
            .position(|h| *h == name)
            .ok_or_else(|| RankError::NoColumn {
                path: path.clone(),
                column: name.to_string(),
            })
    };
    let idx: Vec<usize> = ops.iter().map(|o| col(o)).collect::<Result<_>>()?;
    let (pc, ic) = (col("points")?, col("infeasible")?);
    lines
        .map(|l| {
            // Network names never contain commas (checked), so splitting is safe.
            let f: Vec<&str> = l.split(',').collect();
            let num = |i: usize| -> Result<f64> {
                f.get(i)
                    .ok_or_else(|| RankError::ShortRow { path: path.clone() })?
                    .parse::<f64>()
                    .map_err(|error| RankError::NotANumber {
                        path: path.clone(),
                        error,
                    })
            };
            Ok((
                idx.iter().map(|&i| num(i)).collect::<Result<_>>()?,
                num(pc)? as u64,
                num(ic)? as u64,
            ))
        })
        .collect()
}

/// Builds the ranking of a finished result in `dir` from its reduction CSVs
/// and writes `dir/ranking.csv`.
pub fn write_ranking(study: &Study, spec: &RankSpec, dir: &Path) -> Result<Ranking> {
    let plan = taut_core::output::Plan::of(study);
    let file_of = |m: Metric| {
        let r = study
            .reductions
            .iter()
            .find(|r| r.metric == m && r.over == spec.workspace)
            .expect("added by RankSpec::from_file");
        plan.reduction_file(r)
    };
    let s = read_reduction(
        dir,
        &file_of(Metric::S_INF),
        &["max", "mean", "feasible_fraction"],
    )?;
    let w = read_reduction(dir, &file_of(Metric::WORST_CASE), &["max"])?;
    let a = read_reduction(dir, &file_of(Metric::ALPHA), &["min"])?;
    let b = read_reduction(dir, &file_of(Metric::BOUND_LS), &["max"])?;
    let kept: Vec<usize> = (0..study.axes.len())
        .filter(|x| !spec.workspace.contains(x))
        .collect();
    let dims: Vec<usize> = kept.iter().map(|&k| study.axes[k].len()).collect();
    let cells: usize = dims.iter().product();
    if [s.len(), w.len(), a.len(), b.len()] != [cells; 4] {
        return Err(RankError::Mismatch {
            dir: dir.to_path_buf(),
            cells,
        });
    }
    let mut rows = Vec::with_capacity(cells);
    for c in 0..cells {
        let mut idx = vec![0; dims.len()];
        let mut r = c;
        for k in (0..dims.len()).rev() {
            idx[k] = r % dims[k];
            r /= dims[k];
        }
        let mut network = 0;
        let mut design = Vec::new();
        for (k, &ax) in kept.iter().enumerate() {
            if study.axes[ax].class == AxisClass::Network {
                network = idx[k];
            } else {
                design.push(study.axes[ax].values[idx[k]]);
            }
        }
        let (infeasible, wc, am) = (w[c].2, w[c].0[0], a[c].0[0]);
        rows.push(Row {
            cell: c,
            network,
            design,
            alpha_min: am,
            worst_case_max: wc,
            feasible_fraction: s[c].0[2],
            s_inf_mean: s[c].0[1],
            s_inf_max: s[c].0[0],
            bound_ls_max: b[c].0[0],
            points: w[c].1,
            infeasible,
            interference: 0.0,
            status: status_of(infeasible, wc, am),
            rank: 0,
            tie: 0,
            tie_size: 0,
        });
    }
    mark_interference(study, spec, &mut rows);
    sort_rows(&mut rows, spec.objective);
    // An f32 result: near-ties of the top K are decided in f64.
    let rechecked_f64 = if result_backend(dir)?.as_deref() == Some("gpu") {
        recheck::recheck_f64(study, spec, &mut rows, rayon::current_num_threads())?
    } else {
        0
    };
    let file = dir.join("ranking.csv");
    taut_core::util::write_atomic(&file, ranking_csv(study, spec, &rows).as_bytes()).map_err(
        |error| RankError::Write {
            path: file.clone(),
            error,
        },
    )?;
    Ok(Ranking {
        rows,
        file,
        rechecked_f64,
        search: None,
        shared_tendons: shared_tendons(study),
    })
}

/// With `[rank] interference`: each row's interference fraction, its
/// status `interferes` where it is otherwise ok (`mark`), or the row left
/// out (`exclude`).
fn mark_interference(study: &Study, spec: &RankSpec, rows: &mut Vec<Row>) {
    if spec.interference == Interference::Ignore {
        return;
    }
    let configs = interference::workspace_configs(study);
    for r in rows.iter_mut() {
        r.interference =
            interference::fraction(&study.networks[r.network], &configs, &spec.clearance);
        r.status = with_interference(r.status, r.interference);
    }
    if spec.interference == Interference::Exclude {
        rows.retain(|r| r.interference == 0.0);
    }
}

/// A status given the interference fraction: `ok` becomes `interferes`.
pub fn with_interference(s: Status, fraction: f64) -> Status {
    if s == Status::Ok && fraction > 0.0 {
        Status::Interferes
    } else {
        s
    }
}

/// The backend `dir/manifest.json` names (`None` without a manifest).
fn result_backend(dir: &Path) -> Result<Option<String>> {
    Ok(taut_core::output::Manifest::read(dir)?.map(|m| m.backend))
}

/// Records the ranking in `dir/manifest.json` (`ranking`), if there is one.
fn record_in_manifest(spec: &RankSpec, dir: &Path, r: &Ranking) -> Result<()> {
    let entry = taut_core::output::RankingEntry {
        file: "ranking.csv".into(),
        rows: r.rows.len(),
        rechecked_f64: r.rechecked_f64,
        rechecked_top: recheck::recheck_k(spec),
        search: r.search.clone(),
    };
    taut_core::output::Manifest::update(dir, |m| m.ranking = Some(entry))?;
    Ok(())
}

/// The tendons every network of the study has (in the first's order).
pub fn shared_tendons(study: &Study) -> Vec<String> {
    let mut shared: Vec<&str> = study.networks[0].tendon_names();
    for n in &study.networks[1..] {
        let names = n.tendon_names();
        shared.retain(|t| names.contains(t));
    }
    if study.networks.len() < 2 {
        return Vec::new();
    }
    shared.into_iter().map(String::from).collect()
}

/// How `ranking.csv` defines α* (also docs/guide/codesign.md and the studies' comments).
pub const ALPHA_DEFINITION: &str = "alpha_min: the smallest over the workspace of α*, the largest α such that α·(τ + τ_box) is sustainable (every tendon taut and below yield) for every vertex τ_box of the torque box: α* scales the whole torque, the point's τ and the box (MATH.md §6)";

/// `ranking.csv`, one row per layout/design in rank order, after `#`
/// comment lines that define the columns, the order and the shared tendons.
pub fn ranking_csv(study: &Study, spec: &RankSpec, rows: &[Row]) -> String {
    ranking_csv_with(study, spec, rows, &shared_tendons(study), "")
}

/// [`ranking_csv`] with the tendons every ranked layout has given, and
/// `note` (comment lines) after the header comments.
pub fn ranking_csv_with(
    study: &Study,
    spec: &RankSpec,
    rows: &[Row],
    shared: &[String],
    note: &str,
) -> String {
    let net_axis = study
        .axes
        .iter()
        .find(|a| a.class == AxisClass::Network)
        .map(|a| a.name.clone())
        .unwrap_or_else(|| "network".into());
    let own = |n: &taut_core::model::AnyNetwork| -> String {
        n.tendon_names()
            .into_iter()
            .filter(|t| !shared.iter().any(|s| s == t))
            .collect::<Vec<_>>()
            .join("+")
    };
    // The tendons column, unless it would repeat the layout name.
    let tendons_col = study.networks.iter().any(|n| own(n) != n.name());
    let metrics = metric_columns(spec.objective);
    let mut s = String::new();
    s.push_str(&format!(
        "# taut ranking: best first by status ({}), then {} ({}), then the tie-breaks {} (columns in that order), then the cell index; metrics compared to {KEY_DIGITS} significant digits\n",
        if spec.interference == Interference::Mark { "ok, interferes, slack, rank_deficient" } else { "ok, slack, rank_deficient" },
        metrics[0],
        if spec.objective.maximise() { "larger first" } else { "smaller first" },
        tie_breaks(spec.objective).join(", "),
    ));
    s.push_str("# tie: the rank of the first row with the same status and objective; tie_size: how many rows share it\n");
    s.push_str(&format!("# {ALPHA_DEFINITION}\n"));
    if spec.interference != Interference::Ignore {
        s.push_str(&format!(
            "# interference ({}): share of workspace points where a tendon passes within bar radius {} m + tendon radius {} m of a bar or another tendon (crossings in the plane for planar networks, layers apart); status interferes: otherwise ok{}\n",
            spec.interference.name(),
            spec.clearance.bar_radius,
            spec.clearance.tendon_radius,
            if spec.interference == Interference::Exclude { "; layouts that interfere are left out" } else { "" }
        ));
    }
    s.push_str("# feasible_fraction: share of workspace points with S∞ < 1 at the point's own τ; box_infeasible: points where some torque of the box leaves range G (no worst_case value, status rank_deficient)\n");
    if !shared.is_empty() {
        s.push_str(&format!(
            "# every layout has the tendons {}; the tendons column lists the others\n",
            shared.join("+")
        ));
    }
    s.push_str(note);
    let mut head = vec![
        "rank".to_string(),
        "tie".into(),
        "tie_size".into(),
        net_axis,
    ];
    if tendons_col {
        head.push("tendons".into());
    }
    head.extend(spec.design.iter().map(|&a| study.axes[a].name.clone()));
    head.push("status".into());
    head.extend(metrics.iter().map(|m| m.to_string()));
    head.extend(["points", "box_infeasible"].map(String::from));
    let checked = spec.interference != Interference::Ignore;
    if checked {
        head.push("interference".into());
    }
    s.push_str(&head.join(","));
    s.push('\n');
    for r in rows {
        let net = &study.networks[r.network];
        let mut f = vec![
            r.rank.to_string(),
            r.tie.to_string(),
            r.tie_size.to_string(),
            net.name().to_string(),
        ];
        if tendons_col {
            f.push(own(net));
        }
        f.extend(r.design.iter().map(|v| format!("{v}")));
        f.push(r.status.name().into());
        for m in &metrics {
            f.push(format!("{}", r.column(m)));
        }
        f.push(r.points.to_string());
        f.push(r.infeasible.to_string());
        if checked {
            f.push(format!("{}", r.interference));
        }
        s.push_str(&f.join(","));
        s.push('\n');
    }
    s
}

/// Everything a finished run of a `[rank]` study writes: `ranking.csv`, the
/// top-k figure and the crossover map; prints the status counts.
pub fn finish(study: &Study, spec: &RankSpec, dir: &Path, quiet: bool) -> Result<Ranking> {
    let ranking = write_ranking(study, spec, dir)?;
    publish(study, spec, dir, ranking, quiet)
}

/// Records `ranking` in the manifest, reports it and draws its figures.
fn publish(
    study: &Study,
    spec: &RankSpec,
    dir: &Path,
    ranking: Ranking,
    quiet: bool,
) -> Result<Ranking> {
    record_in_manifest(spec, dir, &ranking)?;
    let what = if spec.design.is_empty() {
        "layouts"
    } else {
        "layout/design cells"
    };
    match &ranking.search {
        Some(st) => eprintln!(
            "ranking: bounded search (coarse pass on the {}{}), the exact top {} of {} layouts: {} evaluated at every point, {:.4e} of {:.4e} layout × point evaluations ({:.2} %) in {:.2} s",
            st.coarse_backend,
            [
                (st.coarse_kernel > 0).then(|| format!(
                    ", {:.1} % of it by the layout kernel",
                    100.0 * st.coarse_kernel as f64
                        / st.coarse_evaluations().max(1) as f64
                )),
                (st.mirrored > 0).then(|| format!(
                    ", {} layouts bounded from their mirror image",
                    st.mirrored
                )),
            ]
            .into_iter()
            .flatten()
            .collect::<String>(),
            ranking.rows.len(),
            st.layouts,
            st.refined,
            st.evaluations as f64,
            st.exhaustive_evaluations as f64,
            100.0 * st.evaluations as f64 / st.exhaustive_evaluations.max(1) as f64,
            st.seconds
        ),
        None => eprintln!("{}", ranking.summary(what)),
    }
    if ranking.rechecked_f64 > 0 {
        eprintln!(
            "ranking: {} layouts near the top {} re-checked in f64 on the CPU (GPU result)",
            ranking.rechecked_f64,
            recheck::recheck_k(spec)
        );
    }
    eprintln!(
        "{}",
        ranking.winner(spec.objective, |r| {
            let mut n = study.networks[r.network].name().to_string();
            for (d, &a) in spec.design.iter().enumerate() {
                n.push_str(&format!(" {}={}", study.axes[a].name, r.design[d]));
            }
            n
        })
    );
    if !quiet {
        eprintln!("  {}", ranking.file.display());
    }
    if spec.top > 0 {
        let f = figures::top_k(study, spec, &ranking, dir)?;
        if !quiet {
            eprintln!("  {}", f.display());
        }
    }
    if let Some(c) = figures::crossover(study, spec, &ranking, dir)? {
        if !quiet {
            eprintln!("  {}\n  {}", c.csv.display(), c.figure.display());
        }
    }
    Ok(ranking)
}

/// What a bounded search's run writes once its result study (the top
/// layouts, [`search::window_text`]) is run into `dir`: `ranking.csv` with
/// the search's exact rows, the manifest entry with its work, the figures.
pub fn finish_bounded(
    window: &Study,
    dir: &Path,
    found: &search::Found,
    shared: &[String],
    quiet: bool,
) -> Result<Ranking> {
    let spec = window.rank.as_ref().expect("the result study keeps [rank]");
    let st = &found.stats;
    let note = format!(
        "# bounded search: the exact top {} of {} layouts of the exhaustive ranking (ranks, ties and values as it gives them); {} layouts evaluated at every one of {} workspace points, the others at {}{}\n",
        found.rows.len(),
        st.layouts,
        st.refined,
        st.workspace_points,
        st.coarse_points,
        if st.mirrored > 0 {
            format!(
                " or ({}) bounded from their mirror image ([layouts] symmetry)",
                st.mirrored
            )
        } else {
            String::new()
        }
    );
    let file = dir.join("ranking.csv");
    let text = ranking_csv_with(window, spec, &found.rows, shared, &note);
    taut_core::util::write_atomic(&file, text.as_bytes()).map_err(|error| RankError::Write {
        path: file.clone(),
        error,
    })?;
    let ranking = Ranking {
        rows: found.rows.clone(),
        file,
        rechecked_f64: 0,
        search: Some(st.clone()),
        shared_tendons: shared.to_vec(),
    };
    publish(window, spec, dir, ranking, quiet)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_tie_values_equal_but_for_rounding() {
        // two α* of the exchange path that differ in the 14th digit
        assert_eq!(
            cmp_key(1.4110221378138663, 1.4110221378138574, true),
            Ordering::Equal
        );
        assert_eq!(cmp_key(0.5, 0.5 + 1e-8, true), Ordering::Greater);
        assert_eq!(cmp_key(0.5, 0.5 + 1e-8, false), Ordering::Less);
        assert_eq!(cmp_key(f64::NAN, 1.0, true), Ordering::Greater);
        assert_eq!(cmp_key(f64::INFINITY, 1e300, true), Ordering::Less);
        for x in [1e-300, 3.7e-5, 0.9999999999, 1.0, 123456.789, -2.5] {
            assert!((key(x) - x).abs() <= 1e-9 * x.abs(), "{x}");
        }
    }
}
