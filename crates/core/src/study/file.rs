//! The study TOML file as written by a user: a serde shape with no meaning
//! attached yet. [`super::Study::from_file`] validates it.

use serde::{Deserialize, Serialize};

#[derive(Debug, Deserialize, Serialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct StudyFile {
    /// The study's name in figures and messages (default: its networks' names).
    pub title: Option<String>,
    /// One network: a built-in name or a network TOML path (relative to the study file).
    pub network: Option<String>,
    /// Several networks on the same grid: an implicit first axis `network`.
    pub networks: Option<Vec<String>>,
    /// Metrics evaluated at every point (the table below).
    pub metrics: Vec<String>,
    /// Metrics written as dense `.npy` fields; default: all of `metrics`.
    /// `fields = []` keeps only the reductions (for sweeps too large to store).
    pub fields: Option<Vec<String>>,
    /// The cable set of a CASPR model network (its `cable_set` id; default:
    /// the cables file's `default_cable_set`).
    pub cable_set: Option<String>,
    /// Gravitational acceleration (m/s²; `[x, y]` for planar networks,
    /// `[x, y, z]` otherwise): every point's torque gets `g(q)`, what the
    /// tendons must supply to hold the pose against gravity.
    pub gravity: Option<Vec<f64>>,
    /// Yield force of every tendon (N), overriding the networks' own.
    #[serde(rename = "yield")]
    pub yield_force: Option<f64>,
    /// `"f32"` (default) or `"f64"` for the `.npy` fields.
    pub dtype: Option<String>,
    /// Points per chunk (the unit of sharding and resume); default from the grid size.
    pub chunk_points: Option<u64>,
    /// Configuration for coordinates no axis binds (rad or m by coordinate,
    /// or strings with a unit of its kind: "60deg", "0.1m"); default 0.
    pub q: Option<Vec<NumberOrText>>,
    /// Generalized forces no axis binds (N·m for an angle coordinate, N for
    /// a length, or strings with a unit: "3Nm", "40N"); default 0.
    pub tau: Option<Vec<NumberOrText>>,
    /// The required torque set `T` of `worst_case`, `alpha` and `alpha_box`,
    /// `lo ≤ τ ≤ hi` around the grid's torque.
    pub torque_box: Option<TorqueBoxFile>,
    /// The grid's axes, outermost first (`[[axes]]`).
    #[serde(default)]
    pub axes: Vec<AxisFile>,
    /// Reductions over some axes, written as CSVs (`[[reduce]]`).
    #[serde(default)]
    pub reduce: Vec<ReduceFile>,
    /// Figures drawn once the result is assembled (docs/guide/plots.md).
    #[serde(default)]
    pub plot: Vec<PlotFile>,
    /// Candidate tendon layouts on a base network: the `layout` axis (the
    /// `[layouts]` table, `super::layouts`); replaces `network`/`networks`.
    pub layouts: Option<super::layouts::LayoutsFile>,
    /// Rank the layouts/designs by design metrics over the workspace
    /// (`ranking.csv`; the `[rank]` table, computed by `taut_rank`).
    pub rank: Option<RankFile>,
}

/// The `[rank]` table.
#[derive(Debug, Deserialize, Serialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct RankFile {
    /// `alpha` (default: largest smallest α* first), `worst_case`, `feasible_fraction`,
    /// `mean_s_inf` or `max_s_inf`.
    pub objective: Option<String>,
    /// Layouts in the top-k figure (default 4; 0 = no figure).
    pub top: Option<usize>,
    /// The top-k figure, relative to `--out` (default `ranking-top.png`).
    pub figure: Option<String>,
    /// The two axes of the saturation maps in the top-k figure.
    pub map: Option<Vec<String>>,
    /// The metric of those maps (default `s_inf`).
    pub map_metric: Option<String>,
    /// Where layout `a` beats layout `b` over two design axes.
    pub crossover: Option<CrossoverFile>,
    /// `"bounded"` (the default where it applies: `[layouts]` without design
    /// axes, objective `alpha`, `worst_case` or `max_s_inf`): the exact top
    /// rows by branch and bound, without evaluating every layout everywhere;
    /// `"exhaustive"`: every layout at every point, the whole ranking.
    pub search: Option<String>,
    /// Tendons passing through bars or crossing each other anywhere in the
    /// workspace (`crate::model::interference`): `"ignore"` (default),
    /// `"mark"` (status `interferes`, after `ok`) or `"exclude"` (not ranked).
    pub interference: Option<String>,
    /// Bar radius of the interference check (m, default 0).
    pub bar_radius: Option<f64>,
    /// Tendon radius of the interference check (m, default 0).
    pub tendon_radius: Option<f64>,
}

#[derive(Debug, Deserialize, Serialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct CrossoverFile {
    /// The design axis along the figure's x.
    pub x: String,
    /// The design axis along the figure's y.
    pub y: String,
    /// The first layout or network compared.
    pub a: String,
    /// The second.
    pub b: String,
    /// Figure file (default `crossover.png`).
    pub figure: Option<String>,
}

#[derive(Debug, Deserialize, Serialize, Clone)]
/// A number in internal units, or text with a unit (`"30deg"`,
/// [`crate::model::units::parse_quantity`]).
#[serde(untagged)]
pub enum NumberOrText {
    Number(f64),
    Text(String),
}

#[derive(Debug, Deserialize, Serialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct TorqueBoxFile {
    /// Lower corner, one entry per coordinate (N·m or N), added to each point's torque.
    pub lo: Vec<f64>,
    /// Upper corner, as `lo`.
    pub hi: Vec<f64>,
}

#[derive(Debug, Deserialize, Serialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct AxisFile {
    /// The axis' name in the manifest, CSVs and `[[plot]]`s.
    pub name: String,
    /// What it drives: `q.K`, `tau.K` or a network parameter
    /// (`bar.NAME.length`, `node.NAME.x`, `tendon.NAME.yield`, …), or a list
    /// of `{ param, factor, optional }` terms.
    pub bind: BindFile,
    /// `[first, last]`, with `steps` values evenly spaced (in `unit`).
    pub range: Option<Vec<f64>>,
    /// Number of values of a `range` (≥ 1).
    pub steps: Option<i64>,
    /// Explicit values (in `unit`), instead of `range` and `steps`.
    pub values: Option<Vec<f64>>,
    /// `deg`, `rad`, `m`, `N`, `Nm`, `kg` or none: it must fit what the
    /// binding drives.
    pub unit: Option<String>,
    /// `"reciprocal"`: the bindings receive `1/value` (in the unit), so an
    /// axis of ratios `a/r` can drive `r = a·(1/value)` linearly.
    pub transform: Option<String>,
    /// How figures name the axis, e.g. `"a / r"` (the CSVs keep `name`).
    pub label: Option<String>,
}

#[derive(Debug, Deserialize, Serialize, Clone)]
#[serde(untagged)]
pub enum BindFile {
    One(String),
    Many(Vec<BindTermFile>),
}

impl AxisFile {
    /// The parameters its binding names, as written.
    pub fn bind_terms(&self) -> Vec<&str> {
        match &self.bind {
            BindFile::One(s) => vec![s.as_str()],
            BindFile::Many(v) => v.iter().map(|t| t.param.as_str()).collect(),
        }
    }
}

#[derive(Debug, Deserialize, Serialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct BindTermFile {
    /// The parameter driven (as `bind`).
    pub param: String,
    /// The parameter receives `factor × value` (default 1).
    #[serde(default = "one")]
    pub factor: f64,
    /// Networks that lack this parameter ignore the term (for axes that
    /// drive a parameter of some of the `networks` only).
    #[serde(default)]
    pub optional: bool,
}

fn one() -> f64 {
    1.0
}

#[derive(Debug, Deserialize, Serialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct ReduceFile {
    /// The metric reduced.
    pub metric: String,
    /// The axes reduced away; the CSV has a row per value of the others.
    pub over: Vec<String>,
    /// `max`, `min`, `mean`, `feasible_fraction`.
    pub ops: Vec<String>,
}

/// A `[[plot]]` table: one figure, drawn after `taut run` assembles the result.
#[derive(Debug, Deserialize, Serialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct PlotFile {
    /// Output file relative to the result directory (`.png` or `.svg`).
    pub file: Option<String>,
    /// `heatmap` (default), `difference`, `ratio`, `line` or `bounds`.
    pub kind: Option<String>,
    /// The figure's title (default from the study and metric).
    pub title: Option<String>,
    /// One field, or several with `metrics`; `METRIC@AXIS=VALUE` selects too.
    pub metric: Option<String>,
    /// Several fields, one panel each.
    pub metrics: Option<Vec<String>>,
    /// Second operand of `difference` / `ratio`.
    pub vs: Option<String>,
    /// The axis along x (default: the first swept axis).
    pub x: Option<String>,
    /// The axis along y of a map (default: the second).
    pub y: Option<String>,
    /// Axes held fixed: `{ network = "NAME", b = 0.5, theta = "#3" }`.
    #[serde(default)]
    pub fix: std::collections::BTreeMap<String, NumberOrText>,
    /// Level curves in display units (percent for saturations).
    pub levels: Option<Vec<f64>>,
    /// The colour or value range `[lo, hi]` in display units (default: the data's).
    pub range: Option<Vec<f64>>,
    /// What the values are, for the colour bar or value axis (default: the
    /// metric's symbol and unit, `S∞ (%)`).
    pub label: Option<String>,
    /// Picture width in pixels.
    pub width: Option<u32>,
    /// Picture height in pixels.
    pub height: Option<u32>,
    /// Explicit panels, in order; without them `metrics` × networks.
    #[serde(default)]
    pub panels: Vec<PanelFile>,
}

/// One panel of a `[[plot]]`.
#[derive(Debug, Deserialize, Serialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct PanelFile {
    /// The panel's field (as the plot's `metric`).
    pub metric: String,
    /// Second operand of a `difference` / `ratio` panel.
    pub vs: Option<String>,
    /// Axes held fixed in this panel (as the plot's `fix`).
    #[serde(default)]
    pub fix: std::collections::BTreeMap<String, NumberOrText>,
    /// Panel title, e.g. "(a) system 1, S∞".
    pub label: Option<String>,
}
