//! The `[rank]` request of a study: what the ranking sorts by, which axes
//! are the workspace (reduced) and which the design (kept), and the
//! reductions it adds to the study. The ranking itself — reading the
//! reductions of a finished result, sorting, the CSV and the figures — is
//! `taut_rank`.

use super::file::RankFile;
use super::{Axis, AxisClass, Metric, Op, Reduction, Target, Term};
use std::path::{Path, PathBuf};

/// What the ranking sorts by.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Objective {
    /// Largest smallest sustainable torque scale `α*` first.
    Alpha,
    /// Smallest worst-case `S∞` over the torque box first.
    WorstCase,
    /// Largest feasible fraction first.
    FeasibleFraction,
    /// Smallest mean `S∞` first.
    MeanSInf,
    /// Smallest max `S∞` first.
    MaxSInf,
}

impl Objective {
    pub const ALL: [Objective; 5] = [
        Objective::Alpha,
        Objective::WorstCase,
        Objective::FeasibleFraction,
        Objective::MeanSInf,
        Objective::MaxSInf,
    ];

    /// How figures write the objective.
    pub fn symbol(self) -> &'static str {
        match self {
            Objective::Alpha => "α*",
            Objective::WorstCase => "max S∞ over T",
            Objective::FeasibleFraction => "feasible fraction",
            Objective::MeanSInf => "mean S∞",
            Objective::MaxSInf => "max S∞",
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Objective::Alpha => "alpha",
            Objective::WorstCase => "worst_case",
            Objective::FeasibleFraction => "feasible_fraction",
            Objective::MeanSInf => "mean_s_inf",
            Objective::MaxSInf => "max_s_inf",
        }
    }

    pub fn parse(s: &str) -> Result<Objective, String> {
        Objective::ALL
            .into_iter()
            .find(|o| o.name() == s)
            .ok_or_else(|| {
                let names: Vec<&str> = Objective::ALL.iter().map(|o| o.name()).collect();
                format!(
                    "[rank] objective: unknown `{s}` (objectives: {})",
                    names.join(", ")
                )
            })
    }

    /// Larger is better.
    pub fn maximise(self) -> bool {
        matches!(self, Objective::Alpha | Objective::FeasibleFraction)
    }

    /// An extreme over the workspace (min or max of a metric), so the value
    /// on any subset of the workspace bounds it: what a bounded search needs.
    pub fn is_extreme(self) -> bool {
        matches!(
            self,
            Objective::Alpha | Objective::WorstCase | Objective::MaxSInf
        )
    }
}

/// What the ranking does with layouts whose tendons pass through a bar or
/// cross another tendon somewhere in the workspace
/// (`crate::model::interference`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interference {
    /// Not checked.
    Ignore,
    /// Checked: such a layout has the status `interferes` (after `ok`, before
    /// `slack`) and `ranking.csv` the workspace fraction where it occurs.
    Mark,
    /// Checked: such a layout is not ranked.
    Exclude,
}

impl Interference {
    pub fn name(self) -> &'static str {
        match self {
            Interference::Ignore => "ignore",
            Interference::Mark => "mark",
            Interference::Exclude => "exclude",
        }
    }
}

/// How the ranking finds its rows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Search {
    /// Every cell at every workspace point: the whole ranking.
    Exhaustive,
    /// Branch and bound over layouts and workspace points: exactly the top
    /// rows of the exhaustive ranking (`taut_rank::search`).
    Bounded,
}

impl Search {
    pub fn name(self) -> &'static str {
        match self {
            Search::Exhaustive => "exhaustive",
            Search::Bounded => "bounded",
        }
    }
}

/// Whether `file` asks for a bounded search (explicitly, or by default:
/// `[layouts]` with an extreme objective), before its axes are read; a
/// bounded request the axes then rule out is an error of
/// [`RankSpec::from_file`], so the two agree.
pub fn bounded_requested(file: &super::file::StudyFile) -> bool {
    let Some(r) = &file.rank else { return false };
    let extreme = Objective::parse(r.objective.as_deref().unwrap_or("alpha"))
        .is_ok_and(Objective::is_extreme);
    match r.search.as_deref() {
        Some("bounded") => true,
        Some(_) => false,
        None => file.layouts.is_some() && extreme && !has_design_axes(file),
    }
}

/// Whether an axis of the file binds something other than `q`, `tau` or
/// `turn_z` (a design axis), read from the bindings as written.
fn has_design_axes(file: &super::file::StudyFile) -> bool {
    file.axes.iter().any(|a| {
        a.bind_terms()
            .iter()
            .any(|t| !(t.starts_with("q.") || t.starts_with("tau.") || t.starts_with("turn_z.")))
    })
}

/// Where layout `a` beats layout `b` over two design axes.
#[derive(Clone, Debug, PartialEq)]
pub struct Crossover {
    pub x: usize,
    pub y: usize,
    pub a: usize,
    pub b: usize,
    pub figure: PathBuf,
}

/// A validated `[rank]` table.
#[derive(Clone, Debug, PartialEq)]
pub struct RankSpec {
    pub objective: Objective,
    pub top: usize,
    pub figure: PathBuf,
    /// The two axes of the top-k maps.
    pub map: Option<[usize; 2]>,
    pub map_metric: Metric,
    pub crossover: Option<Crossover>,
    /// Reduced axes (q/τ bound), sorted.
    pub workspace: Vec<usize>,
    /// Kept parameter axes (user order), beside the network axis.
    pub design: Vec<usize>,
    pub search: Search,
    pub interference: Interference,
    /// The radii of the interference check.
    pub clearance: crate::model::interference::Clearance,
}

/// The metrics and ops the ranking reads.
pub const RANK_REDUCTIONS: [(Metric, &[Op]); 4] = [
    (Metric::S_INF, &[Op::Max, Op::Mean, Op::FeasibleFraction]),
    (Metric::WORST_CASE, &[Op::Max]),
    (Metric::ALPHA, &[Op::Min]),
    (Metric::BOUND_LS, &[Op::Max]),
];

fn rel_file(s: &str, what: &str) -> Result<PathBuf, String> {
    if Path::new(s).is_absolute() || s.contains("..") {
        return Err(format!(
            "[rank] {what} = \"{s}\" must be a relative path inside the result directory"
        ));
    }
    let ext = Path::new(s)
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    if !matches!(ext.as_deref(), Some("png") | Some("svg")) {
        return Err(format!("[rank] {what} = \"{s}\": name a .png or .svg file"));
    }
    Ok(s.into())
}

/// Whether an axis only moves the configuration or the torque.
pub fn is_workspace(axis: usize, axes: &[Axis], terms: &[Vec<Vec<Term>>]) -> bool {
    axes[axis].class != AxisClass::Network
        && terms.iter().all(|t| {
            t[axis]
                .iter()
                .all(|t| matches!(t.target, Target::Q(_) | Target::Tau(_) | Target::TurnZ(_)))
        })
}

impl RankSpec {
    /// Checks `[rank]` against the study's axes and networks and adds the
    /// metrics and reductions it needs.
    #[allow(clippy::too_many_arguments)]
    pub fn from_file(
        f: &RankFile,
        axes: &[Axis],
        terms: &[Vec<Vec<Term>>],
        network_names: &[String],
        has_box: bool,
        metrics: &mut Vec<Metric>,
        reductions: &mut Vec<Reduction>,
    ) -> Result<RankSpec, String> {
        if !has_box {
            return Err(
                "[rank] needs a `[torque_box]` (the required torque set of worst_case and alpha)"
                    .into(),
            );
        }
        let objective = Objective::parse(f.objective.as_deref().unwrap_or("alpha"))?;
        let workspace: Vec<usize> = (0..axes.len())
            .filter(|&a| is_workspace(a, axes, terms))
            .collect();
        if workspace.is_empty() {
            return Err(
                "[rank] needs workspace axes (bound to q.K, tau.K or turn_z.BAR) to reduce over"
                    .into(),
            );
        }
        let design: Vec<usize> = (0..axes.len())
            .filter(|&a| axes[a].class != AxisClass::Network && !workspace.contains(&a))
            .collect();
        let axis = |name: &str, what: &str| -> Result<usize, String> {
            axes.iter().position(|a| a.name == name).ok_or_else(|| {
                let names: Vec<&str> = axes.iter().map(|a| a.name.as_str()).collect();
                format!(
                    "[rank] {what}: no axis `{name}` (axes: {})",
                    names.join(", ")
                )
            })
        };
        let map = match &f.map {
            None => None,
            Some(v) if v.len() == 2 => {
                let (x, y) = (axis(&v[0], "map")?, axis(&v[1], "map")?);
                if x == y || !workspace.contains(&x) || !workspace.contains(&y) {
                    return Err(format!(
                        "[rank] map = [\"{}\", \"{}\"]: name two different workspace axes (q.K, tau.K or turn_z.BAR)",
                        v[0], v[1]
                    ));
                }
                Some([x, y])
            }
            Some(_) => return Err("[rank] map needs two axis names".into()),
        };
        let map_metric = Metric::parse(f.map_metric.as_deref().unwrap_or("s_inf"))
            .map_err(|e| format!("[rank] map_metric: {e}"))?;
        let crossover = match &f.crossover {
            None => None,
            Some(c) => {
                let (x, y) = (axis(&c.x, "crossover.x")?, axis(&c.y, "crossover.y")?);
                let mut want = vec![x, y];
                want.sort_unstable();
                if x == y || want != design {
                    let names: Vec<&str> = design.iter().map(|&a| axes[a].name.as_str()).collect();
                    return Err(format!(
                        "[rank] crossover: x and y must be the study's two design axes (it has: {})",
                        if names.is_empty() { "none".into() } else { names.join(", ") }
                    ));
                }
                let net = |n: &str, what: &str| -> Result<usize, String> {
                    network_names.iter().position(|m| m == n).ok_or_else(|| {
                        format!(
                            "[rank] crossover.{what}: no network `{n}` (networks: {})",
                            network_names.join(", ")
                        )
                    })
                };
                let (a, b) = (net(&c.a, "a")?, net(&c.b, "b")?);
                if a == b {
                    return Err("[rank] crossover: `a` and `b` must differ".into());
                }
                let figure = rel_file(
                    c.figure.as_deref().unwrap_or("crossover.png"),
                    "crossover.figure",
                )?;
                Some(Crossover { x, y, a, b, figure })
            }
        };
        for (m, ops) in RANK_REDUCTIONS.iter().chain([(map_metric, &[][..])].iter()) {
            if !metrics.contains(m) {
                metrics.push(*m);
            }
            if ops.is_empty() {
                continue;
            }
            match reductions
                .iter_mut()
                .find(|r| r.metric == *m && r.over == workspace)
            {
                Some(r) => {
                    for o in ops.iter() {
                        if !r.ops.contains(o) {
                            r.ops.push(*o);
                        }
                    }
                }
                None => reductions.push(Reduction {
                    metric: *m,
                    over: workspace.clone(),
                    ops: ops.to_vec(),
                }),
            }
        }
        let layouts = axes
            .first()
            .is_some_and(|a| a.class == AxisClass::Network && a.name == "layout");
        let bounded_ok = if !layouts {
            Err("it ranks `[layouts]` (not `networks`)")
        } else if !objective.is_extreme() {
            Err("its objective is not an extreme over the workspace (a subset of the workspace bounds only alpha, worst_case and max_s_inf)")
        } else if !design.is_empty() {
            Err("the study has design axes (the bounded search ranks layouts alone)")
        } else if crossover.is_some() {
            Err("it draws a crossover")
        } else {
            Ok(())
        };
        let search = match f.search.as_deref() {
            Some("exhaustive") => Search::Exhaustive,
            Some("bounded") => match bounded_ok {
                Ok(()) => Search::Bounded,
                Err(why) => {
                    return Err(format!(
                        "[rank] search = \"bounded\" cannot serve this study: {why}; use search = \"exhaustive\""
                    ))
                }
            },
            Some(other) => {
                return Err(format!(
                    "[rank] search: unknown `{other}` (searches: bounded, exhaustive)"
                ))
            }
            None if bounded_ok.is_ok() => Search::Bounded,
            None => Search::Exhaustive,
        };
        let interference = match f.interference.as_deref() {
            None | Some("ignore") => Interference::Ignore,
            Some("mark") => Interference::Mark,
            Some("exclude") => Interference::Exclude,
            Some(other) => {
                return Err(format!(
                    "[rank] interference: unknown `{other}` (ignore, mark, exclude)"
                ))
            }
        };
        if interference != Interference::Ignore && (!layouts || !design.is_empty()) {
            return Err(format!(
                "[rank] interference = \"{}\" checks `[layouts]` rankings without design axes (the configurations every layout shares)",
                interference.name()
            ));
        }
        let radius = |v: Option<f64>, what: &str| -> Result<f64, String> {
            match v {
                None => Ok(0.0),
                Some(r) if r.is_finite() && r >= 0.0 => Ok(r),
                Some(r) => Err(format!("[rank] {what} = {r}: give a length ≥ 0 (m)")),
            }
        };
        let clearance = crate::model::interference::Clearance {
            bar_radius: radius(f.bar_radius, "bar_radius")?,
            tendon_radius: radius(f.tendon_radius, "tendon_radius")?,
        };
        Ok(RankSpec {
            interference,
            clearance,
            search,
            objective,
            top: f.top.unwrap_or(4),
            figure: rel_file(f.figure.as_deref().unwrap_or("ranking-top.png"), "figure")?,
            map,
            map_metric,
            crossover,
            workspace,
            design,
        })
    }
}
