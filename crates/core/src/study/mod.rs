//! Studies: a validated grid over networks, configurations, torques and
//! model parameters, with the metrics and reductions to compute.
//!
//! Two steps, as in ripgrep's LowArgs/HiArgs: [`file::StudyFile`] is the TOML
//! shape (`deny_unknown_fields`), [`Study`] the checked value the engine
//! trusts. Every error names the field and says how to fix it.

mod axes;
pub mod file;
pub mod layouts;
mod metrics;
mod networks;
pub mod plot;
mod point;
pub mod prelude;
pub mod rank;
pub mod symmetry;

pub use axes::{resolve_target, BindingError};

use crate::model::params::Param;
use crate::model::AnyNetwork;
use file::StudyFile;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// What a study can compute at each grid point: the metric registry
/// ([`crate::metric`], one file per metric).
pub use crate::metric::{FeasibleRule, Metric};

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

impl Target {
    /// What the target's value is in `net` (the unit of an axis bound to it
    /// must fit this kind).
    pub fn kind(&self, net: &AnyNetwork) -> crate::model::units::Kind {
        match *self {
            Target::Q(k) => net.coordinate_kind(k),
            Target::Tau(k) => net.force_kind(k),
            Target::TurnZ(_) => crate::model::units::Kind::Angle,
            Target::Param(p) => p.kind(net),
        }
    }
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
    /// How figures name the axis (`label = "a / r"`); by default from the
    /// binding (`q.0` → θ₁, `tau.0` → τ₁) or the name.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub label: Option<String>,
    /// How a value in the axis unit becomes its internal value (a study's
    /// own mapping; not part of plans and manifests, which store values).
    #[serde(skip)]
    pub map: ValueMap,
}

/// The map from an axis value (its unit) to the internal value: `v · s`
/// (units: deg → rad), or `s / v` (`transform = "reciprocal"`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum ValueMap {
    /// Network and layout axes: the value is the index.
    #[default]
    Index,
    Scale(f64),
    Reciprocal(f64),
}

impl ValueMap {
    pub fn apply(self, v: f64) -> f64 {
        match self {
            ValueMap::Index => v,
            ValueMap::Scale(s) => v * s,
            ValueMap::Reciprocal(s) => s / v,
        }
    }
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
    /// `gravity` (m/s²): every point's torque gets the network's `g(q)`
    /// for it ([`crate::model::AnyNetwork::gravity_torque`]).
    pub gravity: Option<Vec<f64>>,
    /// Figures to draw into the result directory (`[[plot]]`), checked
    /// against the result's axes and fields; `file` is relative to `--out`.
    pub plots: Vec<plot::PlotRequest>,
    /// `[rank]`: design metrics per layout/design and `ranking.csv`.
    pub rank: Option<rank::RankSpec>,
    /// The layouts of `[layouts]`: `networks` lists them all, or, when a
    /// bounded search streams more than [`layouts::STREAM_ABOVE`], the first
    /// only ([`Study::streamed`]); [`Study::layout_window`] makes the study
    /// of any of them.
    pub layouts: Option<std::sync::Arc<layouts::LayoutSpace>>,
    /// The text the study was parsed from (what `taut run` copies into the
    /// result as `study.toml`).
    pub text: Option<String>,
    /// Where the CPU engine keeps and finds its prepared geometries across
    /// evaluations (the explorer's views; `None` for `taut run`). The same
    /// numbers either way.
    pub prepared_cache: Option<crate::saturation::cache::CacheView>,
    /// The layout kernel and each network's columns among its candidates
    /// (`crate::saturation::layout`): the CPU engine then prepares a network
    /// from the kernel's per-configuration table where it answers. Only
    /// the bounded search's coarse pass sets it (values within
    /// `layout::KERNEL_RTOL`, not the same bits; `None` everywhere else).
    pub layout_columns: Option<crate::saturation::layout::LayoutColumns>,
}

/// A study file that cannot be used, with a message saying why.
///
/// Each variant's `Display` is `study PATH: MESSAGE` (`cannot read study
/// PATH: …` for [`StudyError::Io`]); the specific variants carry the
/// details a program embedding taut can match on, [`StudyError::Invalid`]
/// the remaining failures.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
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
    /// Neither `network`, `networks` nor `[layouts]` names a network.
    #[error("study {path}: {message}")]
    MissingNetwork { path: String, message: String },
    /// A number outside the range taut accepts (`yield`, `q`, an axis value…).
    #[error("study {path}: {source}")]
    NumberOutOfRange {
        path: String,
        source: crate::numeric::NumberError,
    },
    /// `context` (`` `metrics` ``, `` `fields` ``, `reduce[K].metric`) names
    /// `metric`, which is not a metric.
    #[error("study {path}: {context}: {message}")]
    UnknownMetric {
        path: String,
        context: String,
        metric: String,
        message: String,
    },
    /// `axes[index]` (named `axis`) is malformed: its name, unit, values,
    /// transform or the kind of its bindings.
    #[error("study {path}: axes[{index}] (`{axis}`): {message}")]
    BadAxis {
        path: String,
        index: usize,
        axis: String,
        message: String,
    },
    /// A `bind` term of `axes[index]` (named `axis`), `binding`, names what
    /// a network does not have (a parameter, a coordinate, a bar): `source`
    /// says which network and why.
    #[error("study {path}: axes[{index}] (`{axis}`).bind: {source}")]
    UnknownBinding {
        path: String,
        index: usize,
        axis: String,
        binding: String,
        source: Box<BindingError>,
    },
}

impl StudyError {
    /// The study path the error names.
    pub fn path(&self) -> &str {
        match self {
            StudyError::Io { path, .. }
            | StudyError::Invalid { path, .. }
            | StudyError::Network { path, .. }
            | StudyError::MissingNetwork { path, .. }
            | StudyError::NumberOutOfRange { path, .. }
            | StudyError::UnknownMetric { path, .. }
            | StudyError::BadAxis { path, .. }
            | StudyError::UnknownBinding { path, .. } => path,
        }
    }

    /// An [`StudyError::Invalid`] of the study at `path` (also what the
    /// explorer refuses a study with).
    pub fn invalid(path: &str, message: impl Into<String>) -> StudyError {
        StudyError::Invalid {
            path: path.to_string(),
            message: message.into(),
        }
    }

    pub(crate) fn number(path: &str, source: crate::numeric::NumberError) -> StudyError {
        StudyError::NumberOutOfRange {
            path: path.to_string(),
            source,
        }
    }

    /// The same error naming the study `shown` (all but [`StudyError::Io`],
    /// which names the file it could not read).
    fn with_path(mut self, shown: &str) -> StudyError {
        match &mut self {
            StudyError::Io { .. } => {}
            StudyError::Invalid { path, .. }
            | StudyError::Network { path, .. }
            | StudyError::MissingNetwork { path, .. }
            | StudyError::NumberOutOfRange { path, .. }
            | StudyError::UnknownMetric { path, .. }
            | StudyError::BadAxis { path, .. }
            | StudyError::UnknownBinding { path, .. } => *path = shown.to_string(),
        }
        self
    }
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

/// SHA-256 of `bytes` as lowercase hex (study and input hashes).
pub fn sha256_hex(bytes: &[u8]) -> String {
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

/// The serde shape of study text, its numbers guarded.
fn parse_file(src: &str, shown: &str) -> Result<StudyFile, StudyError> {
    prelude::parse(src).map_err(|e| match e {
        prelude::PreludeError::Number(source) => StudyError::NumberOutOfRange {
            path: shown.to_string(),
            source,
        },
        prelude::PreludeError::Toml(e) => StudyError::Invalid {
            path: shown.to_string(),
            message: e.to_string(),
        },
    })
}

impl Study {
    /// [`Study::load`] with `[rank] search` set to `search` (`taut run
    /// --search`). The study's text becomes the file with that setting
    /// (re-serialised, so without its comments): what the result keeps as
    /// `study.toml` is what ran.
    pub fn load_with_search(path: &Path, search: rank::Search) -> Result<Study, StudyError> {
        let shown = path.display().to_string();
        let src = prelude::read(path).map_err(|source| StudyError::Io {
            path: shown.clone(),
            source,
        })?;
        let mut file = parse_file(&src, &shown)?;
        let Some(r) = file.rank.as_mut() else {
            return Err(StudyError::invalid(
                &shown,
                "--search: the study has no [rank] table",
            ));
        };
        r.search = Some(search.name().into());
        let text =
            toml::to_string(&file).map_err(|e| StudyError::invalid(&shown, e.to_string()))?;
        Study::parse(&text, Some(path))
    }

    /// Reads and validates a study file.
    pub fn load(path: &Path) -> Result<Study, StudyError> {
        let src = prelude::read(path).map_err(|source| StudyError::Io {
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
        let file = parse_file(src, &shown)?;
        let mut study = Study::from_file(file, path).map_err(|e| e.with_path(&shown))?;
        study.hash = sha256_hex(src.as_bytes());
        study.text = Some(src.to_string());
        Ok(study)
    }

    /// Validates a parsed file, step by step: the networks, what to compute,
    /// the base point, the axes, the reductions and `[rank]`, the chunking
    /// and the figures.
    pub fn from_file(file: StudyFile, path: Option<&Path>) -> Result<Study, StudyError> {
        let shown = path.map(|p| p.display().to_string()).unwrap_or_default();
        let shown = shown.as_str();
        let base_dir = path.and_then(|p| p.parent());
        let networks::Networks {
            specs,
            networks,
            layout_bind,
            inputs,
            n,
            layouts,
        } = networks::networks(&file, base_dir, shown)?;
        let (mut metrics, fields) = metrics::metrics_and_fields(&file, shown)?;
        let dtype = metrics::dtype(&file, shown)?;
        let point::BasePoint {
            q0,
            tau0,
            torque_box,
        } = point::base_point(&file, &networks, n, &metrics, shown)?;
        axes::check_grid_size(&file.axes, networks.len(), shown)?;
        let axes::Axes { axes, terms } =
            axes::axes(&file.axes, &networks, &specs, layout_bind.as_deref(), shown)?;
        let mut reductions = metrics::reductions(&file.reduce, &metrics, &axes, shown)?;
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
                .map_err(|e| StudyError::invalid(shown, e))?,
            ),
        };
        if fields.is_empty() && reductions.is_empty() {
            return Err(StudyError::invalid(
                shown,
                "nothing to output: `fields = []` and no `[[reduce]]`",
            ));
        }
        point::check_box_vertices(&networks, &metrics, torque_box.as_ref())
            .map_err(|e| StudyError::invalid(shown, e))?;
        let mut chunk_points = metrics::chunk_points(&file, &axes, shown)?;
        if let (Some(space), None) = (&layouts, file.chunk_points) {
            // A streamed layout axis lists one layout: the chunks are those
            // of the whole space (what a bounded search's exact values fold).
            if space.count as usize > networks.len() {
                let per_layout: u64 = axes[1..].iter().map(|a| a.len() as u64).product();
                chunk_points = default_chunk_points(space.count.saturating_mul(per_layout));
            }
        }
        let plots = plot::requests(&file.plot, shown)?;
        let gravity = point::gravity(&file, &networks, shown)?;
        Ok(Study {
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
            gravity,
            plots,
            rank,
            layouts: layouts.map(std::sync::Arc::new),
            text: None,
            prepared_cache: None,
            layout_columns: None,
        })
    }

    /// Whether the layout axis lists only part of the layouts (a bounded
    /// search streams them; only `taut run` takes such a study).
    pub fn streamed(&self) -> bool {
        self.layouts
            .as_ref()
            .is_some_and(|s| s.count as usize > self.networks.len())
    }

    /// The study of the layouts `idx` (indices into [`Study::layouts`], in
    /// that order) in place of its layout axis: the same workspace axes,
    /// terms, metrics and chunk size. Only for studies whose axes bind
    /// every layout alike (workspace and torque axes; checked).
    pub fn layout_window(&self, idx: &[u64]) -> Study {
        let space = self.layouts.as_ref().expect("a [layouts] study");
        assert_eq!(self.axes[0].class, AxisClass::Network, "layout axis first");
        assert!(
            self.terms.windows(2).all(|w| w[0] == w[1]),
            "a layout window needs terms shared by every layout"
        );
        let v: Vec<f64> = (0..idx.len()).map(|i| i as f64).collect();
        let mut axes = self.axes.clone();
        axes[0].values = v.clone();
        axes[0].internal = v;
        // Field by field, so the (possibly many) listed networks are not cloned.
        Study {
            title: self.title.clone(),
            source: self.source.clone(),
            hash: self.hash.clone(),
            inputs: self.inputs.clone(),
            networks: idx.iter().map(|&i| space.network(i)).collect(),
            n: self.n,
            axes,
            terms: vec![self.terms[0].clone(); idx.len()],
            metrics: self.metrics.clone(),
            fields: self.fields.clone(),
            reductions: self.reductions.clone(),
            dtype: self.dtype,
            chunk_points: self.chunk_points,
            q0: self.q0.clone(),
            tau0: self.tau0.clone(),
            torque_box: self.torque_box.clone(),
            gravity: self.gravity.clone(),
            plots: self.plots.clone(),
            rank: self.rank.clone(),
            layouts: self.layouts.clone(),
            text: self.text.clone(),
            prepared_cache: None,
            layout_columns: None,
        }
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
