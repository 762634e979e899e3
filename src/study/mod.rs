//! Studies: a validated grid over networks, configurations, torques and
//! model parameters, with the metrics and reductions to compute.
//!
//! Two steps, as in ripgrep's LowArgs/HiArgs: [`file::StudyFile`] is the TOML
//! shape (`deny_unknown_fields`), [`Study`] the checked value the engine
//! trusts. Every error names the field and says how to fix it.

pub mod file;
pub mod layouts;
pub mod plot;
pub mod rank;

use crate::model::params::Param;
use crate::model::AnyNetwork;
use file::{AngleOrNumber, BindFile, StudyFile};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// What a study can compute at each grid point.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Metric {
    /// `S∞`, minimal saturation (facets).
    SInf,
    /// `S₂`, saturation of the least-squares tensions.
    SLs,
    /// `S₂ / S∞ ≥ 1` (1 where both are 0).
    Ratio,
    /// `μ = (1 − S∞)·min f_y / 2` (N).
    Margin,
    /// `max S∞` over the torque box around the point's torque.
    WorstCase,
    /// Sustainable torque scale `α*` of the torque box around the point's torque.
    Alpha,
    /// The paper's §4 upper bound `k₁ + k₂‖τ‖∞` on `S₂`.
    BoundLs,
}

impl Metric {
    pub const ALL: [Metric; 7] = [
        Metric::SInf,
        Metric::SLs,
        Metric::Ratio,
        Metric::Margin,
        Metric::WorstCase,
        Metric::Alpha,
        Metric::BoundLs,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Metric::SInf => "s_inf",
            Metric::SLs => "s_ls",
            Metric::Ratio => "ratio",
            Metric::Margin => "margin",
            Metric::WorstCase => "worst_case",
            Metric::Alpha => "alpha",
            Metric::BoundLs => "bound_ls",
        }
    }

    pub fn parse(s: &str) -> Result<Metric, String> {
        Metric::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| {
                let names: Vec<&str> = Metric::ALL.iter().map(|m| m.name()).collect();
                let hint = crate::util::nearest(s, names.iter().copied())
                    .map(|n| format!("; did you mean `{n}`?"))
                    .unwrap_or_default();
                format!("unknown metric `{s}` (metrics: {}){hint}", names.join(", "))
            })
    }

    /// Whether a value counts as "unsaturated" for `feasible_fraction`.
    pub fn is_feasible(self, v: f64) -> bool {
        self.feasible_rule().test(v)
    }

    pub fn feasible_rule(self) -> FeasibleRule {
        match self {
            Metric::SInf | Metric::SLs | Metric::WorstCase | Metric::BoundLs => {
                FeasibleRule::BelowOne
            }
            Metric::Margin => FeasibleRule::Positive,
            Metric::Alpha => FeasibleRule::AtLeastOne,
            Metric::Ratio => FeasibleRule::Never,
        }
    }
}

/// When a metric's value counts as unsaturated: `S < 1` for the saturations,
/// `μ > 0`, `α* ≥ 1` (sustains the whole box). NaN (infeasible) never does.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FeasibleRule {
    BelowOne,
    Positive,
    AtLeastOne,
    Never,
}

impl FeasibleRule {
    #[inline(always)]
    pub fn test(self, v: f64) -> bool {
        match self {
            FeasibleRule::BelowOne => v < 1.0,
            FeasibleRule::Positive => v > 0.0,
            FeasibleRule::AtLeastOne => v >= 1.0,
            FeasibleRule::Never => false,
        }
    }
}

/// A reduction operation over some axes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Op {
    Max,
    Min,
    Mean,
    FeasibleFraction,
}

impl Op {
    pub fn parse(s: &str) -> Result<Op, String> {
        match s {
            "max" => Ok(Op::Max),
            "min" => Ok(Op::Min),
            "mean" => Ok(Op::Mean),
            "feasible_fraction" => Ok(Op::FeasibleFraction),
            _ => Err(format!(
                "unknown reduction `{s}` (max, min, mean, feasible_fraction)"
            )),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Op::Max => "max",
            Op::Min => "min",
            Op::Mean => "mean",
            Op::FeasibleFraction => "feasible_fraction",
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Dtype {
    F32,
    F64,
}

impl Dtype {
    pub fn size(self) -> usize {
        match self {
            Dtype::F32 => 4,
            Dtype::F64 => 8,
        }
    }
}

/// What an axis value drives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Target {
    Q(usize),
    Tau(usize),
    Param(Param),
    /// `turn_z.BAR` of a 3-D network: bar `BAR` turned by the value (rad)
    /// about a vertical axis ([`crate::model::spatial::SpatialNetwork::turn_z`]),
    /// applied after every `q.K` term, so a set of such terms moves bars
    /// rigidly (e.g. twists plant2's upper stage).
    TurnZ(usize),
}

/// One term of an axis binding: `target += factor · value` (value in internal units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Term {
    pub target: Target,
    pub factor: f64,
}

/// How the engine treats an axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AxisClass {
    /// Selects the network (the implicit axis of `networks = [...]`).
    Network,
    /// Changes the configuration or a model parameter: new facets per value.
    Geometry,
    /// Changes the torque only: facets are reused along it (MATH.md §4).
    Torque,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Axis {
    pub name: String,
    pub unit: String,
    /// Values in the axis unit, as the user wrote them (for output and plots).
    pub values: Vec<f64>,
    /// Values in internal units (deg → rad).
    pub internal: Vec<f64>,
    pub class: AxisClass,
    /// The binding as written, for the manifest.
    pub bind: String,
}

impl Axis {
    pub fn len(&self) -> usize {
        self.values.len()
    }

    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Reduction {
    pub metric: Metric,
    /// Indices of the reduced axes (user order).
    pub over: Vec<usize>,
    pub ops: Vec<Op>,
}

/// The torque box of `worst_case`/`alpha`: `τ_point + center ± half`.
#[derive(Clone, Debug, PartialEq)]
pub struct TorqueBox {
    pub center: Vec<f64>,
    pub half: Vec<f64>,
}

/// A validated study.
#[derive(Clone, Debug)]
pub struct Study {
    pub title: String,
    pub source: Option<PathBuf>,
    /// SHA-256 of the study text (hex).
    pub hash: String,
    /// The files besides the study text that determine its result: every
    /// network file it names, with the SHA-256 of the bytes read.
    pub inputs: Vec<InputFile>,
    pub networks: Vec<AnyNetwork>,
    /// Number of generalized coordinates, shared by every network.
    pub n: usize,
    pub axes: Vec<Axis>,
    /// `terms[network][axis]`: the binding resolved against each network.
    pub terms: Vec<Vec<Vec<Term>>>,
    pub metrics: Vec<Metric>,
    pub fields: Vec<Metric>,
    pub reductions: Vec<Reduction>,
    pub dtype: Dtype,
    pub chunk_points: u64,
    pub q0: Vec<f64>,
    pub tau0: Vec<f64>,
    pub torque_box: Option<TorqueBox>,
    /// Figures to draw into the result directory (`[[plot]]`), checked
    /// against the result's axes and fields; `file` is relative to `--out`.
    pub plots: Vec<plot::PlotRequest>,
    /// `[rank]`: design metrics per layout/design and `ranking.csv`.
    pub rank: Option<rank::RankSpec>,
}

/// A study file that cannot be used, with a message saying why.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    #[error("cannot read study {path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("study {path}: {message}")]
    Invalid { path: String, message: String },
    #[error("study {path}: {source}")]
    Network {
        path: String,
        source: crate::model::file::NetworkError,
    },
}

/// Default limit on grid points (`--max-points`).
pub const DEFAULT_MAX_POINTS: u64 = 10_000_000_000;

/// Most values one axis may have: its values are held in memory (twice:
/// as written and in internal units), 64 MiB at this size.
pub const MAX_AXIS_STEPS: u64 = 1 << 22;

/// Most points a grid may have whatever `--max-points` says (2⁴⁸ ≈ 2.8·10¹⁴:
/// a century of evaluation at 10⁵ points/s, and far from overflowing the
/// engine's u64 point indices).
pub const MAX_GRID_POINTS: u64 = 1 << 48;

/// Refuses a worst case or α* over a torque box with more than
/// 2^`MAX_BOX_DIMS` vertices for a network whose `S∞` may be solved by the
/// Chebyshev exchange (MATH.md §6: it enumerates the vertices; the facet
/// path needs none). The method depends on the rank of `G`, so every rank
/// the network can have is considered.
fn check_box_vertices(
    networks: &[AnyNetwork],
    metrics: &[Metric],
    torque_box: Option<&TorqueBox>,
) -> Result<(), String> {
    use crate::saturation::{choose_method, Method, MAX_BOX_DIMS};
    let (Some(b), Some(metric)) = (
        torque_box,
        metrics
            .iter()
            .find(|m| matches!(m, Metric::WorstCase | Metric::Alpha)),
    ) else {
        return Ok(());
    };
    let dims = b.half.iter().filter(|h| **h != 0.0).count();
    if dims <= MAX_BOX_DIMS {
        return Ok(());
    }
    for net in networks {
        let (n, m) = (net.n(), net.m());
        if (1..=n.min(m)).any(|r| choose_method(m, r) == Method::Chebyshev) {
            return Err(format!(
                "metric `{}`: the torque box has {dims} non-zero widths (2^{dims} vertices); network `{}` \
                 (n = {n}, m = {m}) is solved by the Chebyshev exchange, which enumerates the vertices, \
                 at most 2^{MAX_BOX_DIMS}: give at most {MAX_BOX_DIMS} components a non-zero width",
                metric.name(),
                net.name()
            ));
        }
    }
    Ok(())
}

/// Checks the axis sizes from the file alone, before any axis value is
/// allocated (`steps = 10^12` is refused here, not by running out of memory).
fn check_grid_size(axes: &[file::AxisFile], networks: usize) -> Result<(), String> {
    let mut total = networks.max(1) as u64;
    for (ai, a) in axes.iter().enumerate() {
        let len = match (a.steps, &a.values) {
            (Some(s), _) => s.max(1) as u64,
            (None, Some(v)) => v.len().max(1) as u64,
            (None, None) => 1,
        };
        if len > MAX_AXIS_STEPS {
            return Err(format!(
                "axes[{ai}] (`{}`): {len} steps, more than one axis may have ({MAX_AXIS_STEPS}); \
                 split the sweep over more axes or shards",
                a.name
            ));
        }
        total = total.saturating_mul(len);
    }
    if total > MAX_GRID_POINTS {
        return Err(format!(
            "the grid has {total} points (or more), more than taut evaluates ({MAX_GRID_POINTS}); use fewer steps"
        ));
    }
    Ok(())
}

fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::Digest;
    sha2::Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// A file a study read, pinned by its bytes.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct InputFile {
    /// The path as read (absolute where it can be made so).
    pub path: String,
    pub sha256: String,
}

impl InputFile {
    /// Pins `path` (its bytes now).
    pub fn pin(path: &Path) -> Result<InputFile, std::io::Error> {
        let bytes = std::fs::read(path)?;
        Ok(InputFile {
            path: std::fs::canonicalize(path)
                .unwrap_or_else(|_| path.to_path_buf())
                .display()
                .to_string(),
            sha256: sha256_hex(&bytes),
        })
    }
}

/// The first input of `old` that `new` lacks or whose bytes differ, as a
/// sentence naming the file; `None` when both pin the same bytes.
pub fn changed_input(old: &[InputFile], new: &[InputFile]) -> Option<String> {
    for o in old {
        match new.iter().find(|n| n.path == o.path) {
            None => return Some(format!("network file {} is no longer read", o.path)),
            Some(n) if n.sha256 != o.sha256 => {
                return Some(format!("network file {} has changed since the run", o.path))
            }
            _ => {}
        }
    }
    new.iter()
        .find(|n| !old.iter().any(|o| o.path == n.path))
        .map(|n| format!("network file {} was not read by the run", n.path))
}

/// The default chunk size: about 64 chunks, between 2¹² and 2²⁰ points,
/// a function of the grid size only so chunk numbers never depend on the machine.
pub fn default_chunk_points(total: u64) -> u64 {
    (total / 64).next_power_of_two().clamp(1 << 12, 1 << 20)
}

impl Study {
    /// Reads and validates a study file.
    pub fn load(path: &Path) -> Result<Study, StudyError> {
        let src = std::fs::read_to_string(path).map_err(|source| StudyError::Io {
            path: path.display().to_string(),
            source,
        })?;
        Study::parse(&src, Some(path))
    }

    /// Parses and validates study text; `path` locates relative network files.
    pub fn parse(src: &str, path: Option<&Path>) -> Result<Study, StudyError> {
        let shown = path
            .map(|p| p.display().to_string())
            .unwrap_or_else(|| "<inline>".into());
        crate::numeric::check_toml(src).map_err(|e| StudyError::Invalid {
            path: shown.clone(),
            message: e.to_string(),
        })?;
        let file: StudyFile = toml::from_str(src).map_err(|e| StudyError::Invalid {
            path: shown.clone(),
            message: e.to_string(),
        })?;
        let mut study = Study::from_file(file, path).map_err(|e| match e {
            StudyError::Invalid { message, .. } => StudyError::Invalid {
                path: shown.clone(),
                message,
            },
            StudyError::Network { source, .. } => StudyError::Network {
                path: shown.clone(),
                source,
            },
            other => other,
        })?;
        study.hash = sha256_hex(src.as_bytes());
        Ok(study)
    }

    /// Validates a parsed file.
    pub fn from_file(file: StudyFile, path: Option<&Path>) -> Result<Study, StudyError> {
        let shown = path.map(|p| p.display().to_string()).unwrap_or_default();
        let bad = |message: String| StudyError::Invalid {
            path: shown.clone(),
            message,
        };
        let base_dir = path.and_then(|p| p.parent());
        let mut inputs: Vec<InputFile> = Vec::new();
        let pin = |inputs: &mut Vec<InputFile>, read: Option<PathBuf>| -> Result<(), StudyError> {
            if let Some(p) = read {
                let f = InputFile::pin(&p).map_err(|e| StudyError::Invalid {
                    path: shown.clone(),
                    message: format!("reading {}: {e}", p.display()),
                })?;
                if !inputs.contains(&f) {
                    inputs.push(f);
                }
            }
            Ok(())
        };

        let (specs, networks, layout_axis) = if let Some(lay) = &file.layouts {
            if file.network.is_some() || file.networks.is_some() {
                return Err(bad(
                    "give `[layouts]` or `network`/`networks`, not both (the layouts' base network replaces them)".into(),
                ));
            }
            let (mut base, read) = crate::model::file::resolve_any_file(&lay.base, base_dir)
                .map_err(|source| StudyError::Network {
                    path: shown.clone(),
                    source,
                })?;
            pin(&mut inputs, read)?;
            let default_yield = match file.yield_force {
                Some(fy) => {
                    crate::numeric::positive("`yield`", fy).map_err(|e| bad(e.to_string()))?;
                    base.set_uniform_yield(fy);
                    fy
                }
                None => base
                    .yields()
                    .first()
                    .copied()
                    .unwrap_or(crate::model::file::DEFAULT_YIELD),
            };
            let cands = layouts::candidates(&base, lay, default_yield).map_err(&bad)?;
            let sets = layouts::subsets(lay, &cands).map_err(&bad)?;
            let nets = layouts::networks(&base, lay, &cands, &sets);
            for net in &nets {
                net.validate()
                    .map_err(|e| bad(format!("layout `{}`: {e}", net.name())))?;
            }
            let specs: Vec<String> = nets.iter().map(|n| n.name().to_string()).collect();
            let bind = format!(
                "{} layouts of {} candidate tendons on `{}`{}",
                nets.len(),
                cands.len(),
                base.name(),
                if lay.with_base_tendons {
                    " (with its own tendons)"
                } else {
                    ""
                }
            );
            (specs, nets, Some(bind))
        } else {
            let specs: Vec<String> = match (&file.network, &file.networks) {
                (Some(n), None) => vec![n.clone()],
                (None, Some(ns)) if !ns.is_empty() => ns.clone(),
                (None, Some(_)) => return Err(bad("`networks` is empty".into())),
                (Some(_), Some(_)) => {
                    return Err(bad("give `network` or `networks`, not both".into()))
                }
                (None, None) => return Err(bad(
                    "missing `network = \"NAME\"` (a built-in, see `taut plants`, or a network TOML file), or a `[layouts]` table"
                        .into(),
                )),
            };
            let mut networks = Vec::new();
            for s in &specs {
                let (mut net, read) =
                    crate::model::file::resolve_any_file(s, base_dir).map_err(|source| {
                        StudyError::Network {
                            path: shown.clone(),
                            source,
                        }
                    })?;
                pin(&mut inputs, read)?;
                if let Some(fy) = file.yield_force {
                    crate::numeric::positive("`yield`", fy).map_err(|e| bad(e.to_string()))?;
                    net.set_uniform_yield(fy);
                }
                networks.push(net);
            }
            (specs, networks, None)
        };
        let n = networks[0].n();
        if let Some(other) = networks.iter().find(|net| net.n() != n) {
            return Err(bad(format!(
                "networks must share the number of coordinates: `{}` has {n}, `{}` has {}",
                networks[0].name(),
                other.name(),
                other.n()
            )));
        }

        let parse_list = |what: &str, v: &[String]| -> Result<Vec<Metric>, StudyError> {
            let mut out = Vec::new();
            for s in v {
                let m = Metric::parse(s).map_err(|e| bad(format!("`{what}`: {e}")))?;
                if out.contains(&m) {
                    return Err(bad(format!("`{what}`: `{s}` is listed twice")));
                }
                out.push(m);
            }
            Ok(out)
        };
        let metrics = parse_list("metrics", &file.metrics)?;
        if metrics.is_empty() {
            return Err(bad(
                "`metrics` is empty (e.g. metrics = [\"s_inf\", \"s_ls\"])".into(),
            ));
        }
        let fields = match &file.fields {
            Some(f) => parse_list("fields", f)?,
            None => metrics.clone(),
        };
        if let Some(m) = fields.iter().find(|m| !metrics.contains(m)) {
            return Err(bad(format!("`fields`: `{}` is not in `metrics`", m.name())));
        }

        let dtype = match file.dtype.as_deref() {
            None | Some("f32") => Dtype::F32,
            Some("f64") => Dtype::F64,
            Some(other) => {
                return Err(bad(format!(
                    "`dtype` must be \"f32\" or \"f64\", got \"{other}\""
                )))
            }
        };

        let q0 = match &file.q {
            // Planar: zeros; 3-D: the home pose, which networks sharing
            // their bars share.
            None => {
                let q = networks[0].default_q();
                if let Some(other) = networks.iter().find(|net| net.default_q() != q) {
                    return Err(bad(format!(
                        "networks `{}` and `{}` have different home poses; give `q`",
                        networks[0].name(),
                        other.name()
                    )));
                }
                q
            }
            Some(v) if v.len() == n => v
                .iter()
                .enumerate()
                .map(|(i, a)| match a {
                    AngleOrNumber::Number(x) => Ok(*x),
                    AngleOrNumber::Text(s) => {
                        crate::util::parse_angle(s).map_err(|e| bad(format!("q[{i}]: {e}")))
                    }
                })
                .collect::<Result<_, _>>()?,
            Some(v) => {
                return Err(bad(format!(
                    "`q` has {} entries, the network has {n} coordinates",
                    v.len()
                )))
            }
        };
        crate::numeric::signed_all("`q`", &q0).map_err(|e| bad(e.to_string()))?;
        let tau0 = match &file.tau {
            None => vec![0.0; n],
            Some(v) if v.len() == n => v.clone(),
            Some(v) => {
                return Err(bad(format!(
                    "`tau` has {} entries, the network has {n} coordinates",
                    v.len()
                )))
            }
        };
        crate::numeric::signed_all("`tau`", &tau0).map_err(|e| bad(e.to_string()))?;
        let torque_box = match &file.torque_box {
            None => None,
            Some(b) => {
                if b.lo.len() != n || b.hi.len() != n {
                    return Err(bad(format!(
                        "`torque_box`: `lo` and `hi` need {n} entries each"
                    )));
                }
                crate::numeric::signed_all("`torque_box.lo`", &b.lo)
                    .and_then(|_| crate::numeric::signed_all("`torque_box.hi`", &b.hi))
                    .map_err(|e| bad(e.to_string()))?;
                if let Some(i) = (0..n).find(|&i| {
                    !(b.lo[i] <= b.hi[i]) || !b.lo[i].is_finite() || !b.hi[i].is_finite()
                }) {
                    return Err(bad(format!(
                        "`torque_box`: lo[{i}] = {} must be ≤ hi[{i}] = {}",
                        b.lo[i], b.hi[i]
                    )));
                }
                if n > 24 {
                    return Err(bad("`torque_box` supports at most 24 coordinates".into()));
                }
                Some(TorqueBox {
                    center: (0..n).map(|i| (b.lo[i] + b.hi[i]) / 2.0).collect(),
                    half: (0..n).map(|i| (b.hi[i] - b.lo[i]) / 2.0).collect(),
                })
            }
        };
        if torque_box.is_none() {
            if let Some(m) = metrics
                .iter()
                .find(|m| matches!(m, Metric::WorstCase | Metric::Alpha))
            {
                return Err(bad(format!(
                    "metric `{}` needs a `[torque_box]` with `lo` and `hi` ({n} entries each)",
                    m.name()
                )));
            }
        }

        check_grid_size(&file.axes, networks.len()).map_err(&bad)?;
        // Axes.
        let mut axes = Vec::new();
        let mut terms: Vec<Vec<Vec<Term>>> = vec![Vec::new(); networks.len()];
        if networks.len() > 1 || layout_axis.is_some() {
            axes.push(Axis {
                name: if layout_axis.is_some() {
                    "layout".into()
                } else {
                    "network".into()
                },
                unit: String::new(),
                values: (0..networks.len()).map(|i| i as f64).collect(),
                internal: (0..networks.len()).map(|i| i as f64).collect(),
                class: AxisClass::Network,
                bind: layout_axis.clone().unwrap_or_else(|| specs.join(", ")),
            });
            for t in &mut terms {
                t.push(Vec::new());
            }
        }
        for (ai, a) in file.axes.iter().enumerate() {
            let at = format!("axes[{ai}] (`{}`)", a.name);
            if a.name.is_empty() || a.name.contains(['/', '\\', ',']) {
                return Err(bad(format!(
                    "{at}: a name needs at least one character and no / \\ ,"
                )));
            }
            if axes.iter().any(|x: &Axis| x.name == a.name) {
                return Err(bad(format!("{at}: duplicate axis name")));
            }
            let unit = a.unit.clone().unwrap_or_default();
            let scale = match unit.as_str() {
                "deg" => std::f64::consts::PI / 180.0,
                "" | "rad" | "N" | "Nm" | "m" => 1.0,
                other => {
                    return Err(bad(format!(
                        "{at}: unknown unit `{other}` (deg, rad, N, Nm, m, or none)"
                    )))
                }
            };
            let values: Vec<f64> = match (&a.range, a.steps, &a.values) {
                (Some(r), Some(steps), None) => {
                    if r.len() != 2 {
                        return Err(bad(format!("{at}: `range` needs two numbers [lo, hi]")));
                    }
                    let (lo, hi) = (r[0], r[1]);
                    crate::numeric::signed_all(format_args!("{at}: `range`"), r)
                        .map_err(|e| bad(e.to_string()))?;
                    if steps < 1 {
                        return Err(bad(format!("{at}: `steps` must be ≥ 1, got {steps}")));
                    }
                    if steps == 1 {
                        vec![lo]
                    } else {
                        if !(lo < hi) {
                            return Err(bad(format!(
                                "{at}: `range` = [{lo}, {hi}] is empty or reversed; write [low, high] with low < high"
                            )));
                        }
                        let k = (steps - 1) as f64;
                        (0..steps)
                            .map(|i| lo + (hi - lo) * (i as f64 / k))
                            .collect()
                    }
                }
                (None, None, Some(v)) => {
                    if v.is_empty() {
                        return Err(bad(format!("{at}: `values` is empty")));
                    }
                    crate::numeric::signed_all(format_args!("{at}: `values`"), v)
                        .map_err(|e| bad(e.to_string()))?;
                    v.clone()
                }
                (Some(_), None, None) => return Err(bad(format!("{at}: `range` needs `steps`"))),
                _ => {
                    return Err(bad(format!(
                        "{at}: give either `range = [lo, hi]` with `steps = N`, or `values = [...]`"
                    )))
                }
            };
            let reciprocal = match a.transform.as_deref() {
                None => false,
                Some("reciprocal") => true,
                Some(other) => {
                    return Err(bad(format!(
                        "{at}: unknown `transform = \"{other}\"` (only \"reciprocal\")"
                    )))
                }
            };
            if reciprocal && values.contains(&0.0) {
                return Err(bad(format!(
                    "{at}: `transform = \"reciprocal\"` needs non-zero values"
                )));
            }
            let internal: Vec<f64> = values
                .iter()
                .map(|v| if reciprocal { scale / v } else { v * scale })
                .collect();
            crate::numeric::signed_all(format_args!("{at}: internal value"), &internal)
                .map_err(|e| bad(e.to_string()))?;
            let max_internal = internal.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            let raw_terms: Vec<(String, f64, bool)> = match &a.bind {
                BindFile::One(s) => vec![(s.clone(), 1.0, false)],
                BindFile::Many(v) if !v.is_empty() => v
                    .iter()
                    .map(|t| (t.param.clone(), t.factor, t.optional))
                    .collect(),
                BindFile::Many(_) => return Err(bad(format!("{at}: `bind` is empty"))),
            };
            let mut all_tau = true;
            let mut resolved_any = false;
            for (ni, net) in networks.iter().enumerate() {
                let mut ts = Vec::new();
                for (p, factor, optional) in &raw_terms {
                    // The largest value this term adds: factor × the axis's
                    // largest internal value, within the guarded range too.
                    crate::numeric::signed(format_args!("{at}: factor of `{p}`"), *factor)
                        .and_then(|_| {
                            crate::numeric::signed(
                                format_args!("{at}: factor × value of `{p}`"),
                                factor * max_internal,
                            )
                        })
                        .map_err(|e| bad(e.to_string()))?;
                    let target = match resolve_target(net, p) {
                        Ok(t) => t,
                        Err(_) if *optional => continue,
                        Err(e) => return Err(bad(format!("{at}.bind: {e}"))),
                    };
                    resolved_any = true;
                    if (unit == "deg" || unit == "rad")
                        && !matches!(target, Target::Q(_) | Target::TurnZ(_))
                    {
                        return Err(bad(format!(
                            "{at}: unit `{unit}` only suits `q.K` and `turn_z.BAR` bindings, not `{p}`"
                        )));
                    }
                    all_tau &= matches!(target, Target::Tau(_));
                    ts.push(Term {
                        target,
                        factor: *factor,
                    });
                }
                terms[ni].push(ts);
            }
            if !resolved_any {
                return Err(bad(format!(
                    "{at}: no network has any parameter of `bind` (every term is optional and missing)"
                )));
            }
            let bind = raw_terms
                .iter()
                .map(|(p, f, _)| {
                    if *f == 1.0 {
                        p.clone()
                    } else {
                        format!("{f}*{p}")
                    }
                })
                .collect::<Vec<_>>()
                .join(" + ");
            axes.push(Axis {
                name: a.name.clone(),
                unit,
                internal,
                values,
                class: if all_tau {
                    AxisClass::Torque
                } else {
                    AxisClass::Geometry
                },
                bind,
            });
        }

        let mut reductions = Vec::new();
        for (ri, r) in file.reduce.iter().enumerate() {
            let at = format!("reduce[{ri}]");
            let metric = Metric::parse(&r.metric).map_err(|e| bad(format!("{at}.metric: {e}")))?;
            if !metrics.contains(&metric) {
                return Err(bad(format!(
                    "{at}.metric: `{}` is not in `metrics`",
                    r.metric
                )));
            }
            let mut over = Vec::new();
            for o in &r.over {
                let i = axes.iter().position(|a| a.name == *o).ok_or_else(|| {
                    let names: Vec<&str> = axes.iter().map(|a| a.name.as_str()).collect();
                    bad(format!(
                        "{at}.over: no axis `{o}` (axes: {})",
                        names.join(", ")
                    ))
                })?;
                if over.contains(&i) {
                    return Err(bad(format!("{at}.over: `{o}` listed twice")));
                }
                over.push(i);
            }
            over.sort_unstable();
            if over.is_empty() {
                return Err(bad(format!("{at}.over is empty: name the axes to reduce")));
            }
            let ops = r
                .ops
                .iter()
                .map(|o| Op::parse(o).map_err(|e| bad(format!("{at}.ops: {e}"))))
                .collect::<Result<Vec<_>, _>>()?;
            if ops.is_empty() {
                return Err(bad(format!(
                    "{at}.ops is empty (max, min, mean, feasible_fraction)"
                )));
            }
            if metric == Metric::Ratio && ops.contains(&Op::FeasibleFraction) {
                return Err(bad(format!(
                    "{at}: feasible_fraction has no meaning for `ratio`"
                )));
            }
            reductions.push(Reduction { metric, over, ops });
        }
        let mut metrics = metrics;
        let rank = match &file.rank {
            None => None,
            Some(f) => Some(
                rank::RankSpec::from_file(
                    f,
                    &axes,
                    &terms,
                    &networks
                        .iter()
                        .map(|n| n.name().to_string())
                        .collect::<Vec<_>>(),
                    torque_box.is_some(),
                    &mut metrics,
                    &mut reductions,
                )
                .map_err(&bad)?,
            ),
        };
        if fields.is_empty() && reductions.is_empty() {
            return Err(bad(
                "nothing to output: `fields = []` and no `[[reduce]]`".into()
            ));
        }
        check_box_vertices(&networks, &metrics, torque_box.as_ref()).map_err(&bad)?;

        let total: u64 = axes.iter().map(|a| a.len() as u64).product();
        let plot_files = file.plot.clone();
        let chunk_points = match file.chunk_points {
            Some(0) => return Err(bad("`chunk_points` must be ≥ 1".into())),
            Some(c) => c,
            None => default_chunk_points(total),
        };
        let mut study = Study {
            title: file.title.unwrap_or_else(|| specs.join(" vs ")),
            source: path.map(Path::to_path_buf),
            hash: String::new(),
            inputs,
            networks,
            n,
            axes,
            terms,
            metrics,
            fields,
            reductions,
            dtype,
            chunk_points,
            q0,
            tau0,
            torque_box,
            plots: Vec::new(),
            rank,
        };
        // The requests are parsed here; whether each fits the result the
        // study will have is checked by `crate::plot::check_study` (plots
        // consume results; the study does not depend on them).
        for (i, p) in plot_files.iter().enumerate() {
            let req = plot_request(p, i).map_err(|e| bad(format!("plot[{i}]: {e}")))?;
            study.plots.push(req);
        }
        if let Some(f) = study.plots.iter().enumerate().find_map(|(i, p)| {
            study.plots[..i]
                .iter()
                .any(|q| q.file == p.file)
                .then_some(&p.file)
        }) {
            return Err(bad(format!(
                "two [[plot]]s write `{}`; give each its own `file`",
                f.display()
            )));
        }
        Ok(study)
    }

    /// Total number of grid points.
    pub fn points(&self) -> u64 {
        self.axes.iter().map(|a| a.len() as u64).product()
    }

    /// Shape of a dense field (axis lengths in user order).
    pub fn shape(&self) -> Vec<usize> {
        self.axes.iter().map(|a| a.len()).collect()
    }

    /// The metrics the engine must evaluate: the fields and the reduced ones.
    pub fn evaluated(&self) -> Vec<Metric> {
        self.metrics
            .iter()
            .copied()
            .filter(|m| self.fields.contains(m) || self.reductions.iter().any(|r| r.metric == *m))
            .collect()
    }

    /// Axis indices in evaluation order: network and geometry axes first,
    /// torque axes last, each group in user order, so consecutive points
    /// share their geometry (and its facets).
    pub fn internal_order(&self) -> Vec<usize> {
        let mut o: Vec<usize> = (0..self.axes.len())
            .filter(|&i| self.axes[i].class != AxisClass::Torque)
            .collect();
        o.extend((0..self.axes.len()).filter(|&i| self.axes[i].class == AxisClass::Torque));
        o
    }
}

/// Resolves a binding name: `q.K`, `tau.K`, `turn_z.BAR` (3-D) or a model
/// parameter path.
pub fn resolve_target(net: &AnyNetwork, p: &str) -> Result<Target, String> {
    let n = net.n();
    let name = net.name();
    let index = |k: usize, what: &str| -> Result<usize, String> {
        if k >= n {
            return Err(format!(
                "`{what}.{k}`: network `{name}` has coordinates 0..{}",
                n - 1
            ));
        }
        Ok(k)
    };
    if let Some(k) = p.strip_prefix("q.").and_then(|r| r.parse::<usize>().ok()) {
        return index(k, "q").map(Target::Q);
    }
    if let Some(k) = p.strip_prefix("tau.").and_then(|r| r.parse::<usize>().ok()) {
        return index(k, "tau").map(Target::Tau);
    }
    if let Some(bar) = p.strip_prefix("turn_z.") {
        let Some(sn) = net.spatial() else {
            return Err(format!(
                "`{p}`: `turn_z.BAR` turns a 3-D bar; network `{name}` is planar (bind `q.K`)"
            ));
        };
        return sn.find_bar(bar).map(Target::TurnZ).ok_or_else(|| {
            let bars: Vec<&str> = sn.bars.iter().map(|b| b.name.as_str()).collect();
            format!(
                "`{p}`: network `{name}` has no bar `{bar}` (bars: {})",
                bars.join(", ")
            )
        });
    }
    Param::try_resolve_any(net, p)
        .map(Target::Param)
        .ok_or_else(|| {
            let mut names: Vec<String> = (0..n).map(|k| format!("q.{k}")).collect();
            names.extend((0..n).map(|k| format!("tau.{k}")));
            if let Some(sn) = net.spatial() {
                names.extend(sn.bars.iter().map(|b| format!("turn_z.{}", b.name)));
            }
            names.extend(Param::all_names_any(net));
            match crate::util::nearest(p, names.iter().map(String::as_str)) {
                Some(s) => format!(
                    "unknown binding `{p}` for network `{name}`; did you mean `{s}`?"
                ),
                None => format!(
                "unknown binding `{p}` for network `{name}` (q.K, tau.K, or a parameter such as {})",
                names.iter().skip(2 * n).take(4).cloned().collect::<Vec<_>>().join(", ")
            ),
            }
        })
}

fn fixes(t: &std::collections::BTreeMap<String, AngleOrNumber>) -> Result<Vec<plot::Fix>, String> {
    t.iter()
        .map(|(axis, v)| {
            let value = match v {
                AngleOrNumber::Number(x) => plot::FixValue::Value(*x),
                AngleOrNumber::Text(s) => plot::FixValue::parse(s)?,
            };
            Ok(plot::Fix {
                axis: axis.clone(),
                value,
            })
        })
        .collect()
}

/// A `[[plot]]` table as a request (checked against the study by the caller).
fn plot_request(p: &file::PlotFile, i: usize) -> Result<plot::PlotRequest, String> {
    use plot::{Operand, PanelSpec, PlotKind};
    let kind = match &p.kind {
        Some(k) => PlotKind::parse(k)?,
        None => PlotKind::Heatmap,
    };
    let mut metrics: Vec<Operand> = Vec::new();
    match (&p.metric, &p.metrics) {
        (Some(_), Some(_)) => return Err("give `metric` or `metrics`, not both".into()),
        (Some(m), None) => metrics.push(Operand::parse(m)?),
        (None, Some(ms)) => {
            for m in ms {
                metrics.push(Operand::parse(m)?);
            }
        }
        (None, None) => {}
    }
    let panels = p
        .panels
        .iter()
        .map(|q| {
            let mut a = Operand::parse(&q.metric)?;
            a.fix.extend(fixes(&q.fix)?);
            Ok(PanelSpec {
                a,
                b: q.vs.as_deref().map(Operand::parse).transpose()?,
                label: q.label.clone(),
            })
        })
        .collect::<Result<Vec<_>, String>>()?;
    if !panels.is_empty() && !metrics.is_empty() {
        return Err("give `metric(s)` or `[[plot.panels]]`, not both".into());
    }
    let range = match &p.range {
        None => None,
        Some(r) if r.len() == 2 => Some([r[0], r[1]]),
        Some(_) => return Err("`range` needs two numbers [low, high]".into()),
    };
    let file = p
        .file
        .clone()
        .unwrap_or_else(|| format!("plot{}-{}.png", i + 1, kind.name()));
    if std::path::Path::new(&file).is_absolute() || file.contains("..") {
        return Err(format!(
            "`file = \"{file}\"` must be a relative path inside the result directory"
        ));
    }
    Ok(plot::PlotRequest {
        kind,
        metrics,
        vs: p.vs.as_deref().map(Operand::parse).transpose()?,
        panels,
        x: p.x.clone(),
        y: p.y.clone(),
        fix: fixes(&p.fix)?,
        levels: p.levels.clone(),
        range,
        title: p.title.clone(),
        width: p.width,
        height: p.height,
        file: file.into(),
    })
}
