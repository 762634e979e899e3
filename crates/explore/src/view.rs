//! A view of a study: two axes swept (at the study's or a chosen
//! resolution), every other axis held at one value. The view *is* a study
//! (the original with its axes cut down), evaluated by the same backend
//! and engine code as `taut run`, so a map at the study's resolution is,
//! bit for bit, the slice of `taut run`'s field.

use super::ExploreError;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use taut_core::engine::{chunks, Backend, FieldData};
use taut_core::study::{AxisClass, Metric, Study};
use taut_plot::levels::{level_curves, LevelCurve};
use taut_plot::schema::{AxisView, Quantity};
use taut_plot::slice::Grid2;

/// Where a held axis stands: one of its grid values, or any value in its
/// range (in the axis unit).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum At {
    Index { index: usize },
    Value { value: f64 },
}

/// `POST /api/map`.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapRequest {
    pub x: String,
    pub y: String,
    /// Default: the study's first metric.
    #[serde(default)]
    pub metric: Option<String>,
    /// The held axes (missing ones: the middle value; a network axis: its first).
    #[serde(default)]
    pub at: BTreeMap<String, At>,
    /// Resolution along x and y (default: the axis' own values).
    #[serde(default)]
    pub nx: Option<usize>,
    #[serde(default)]
    pub ny: Option<usize>,
    /// Level curves, in the metric's stored units (default: 0.2, 0.6, 1
    /// for saturations, none otherwise).
    #[serde(default)]
    pub levels: Option<Vec<f64>>,
    /// The network edited ([`super::edit`]): parameters, tendons out and in.
    #[serde(default)]
    pub edit: super::edit::Edit,
    /// Which panel of the page asks (stale requests are dropped per panel).
    #[serde(default)]
    pub panel: u32,
    #[serde(default)]
    pub seq: u64,
}

/// Level curves a map request may ask for.
pub const MAX_LEVELS: usize = 32;
/// Panels a page may number (`panel` of a map request is below this), so the
/// server's table of each panel's latest `seq` stays small.
pub const MAX_PANELS: u32 = 1024;
use super::error::cap;
pub use super::error::MAX_NAME;

/// The caps every held-axes map (`at`) of a request obeys: at most one
/// entry per axis of the study, names no longer than [`MAX_NAME`].
pub(super) fn check_at(at: &BTreeMap<String, At>, axes: usize) -> Result<(), ExploreError> {
    cap("at", at.len(), axes)?;
    at.keys()
        .try_for_each(|k| cap("at: axis name length", k.len(), MAX_NAME))
}

impl MapRequest {
    /// Every list and name of the request within its cap, before any work
    /// (`nx`, `ny` are checked against the explorer's `Limits` with the axes).
    pub fn check(&self, axes: usize) -> Result<(), ExploreError> {
        cap("x: name length", self.x.len(), MAX_NAME)?;
        cap("y: name length", self.y.len(), MAX_NAME)?;
        cap(
            "metric: name length",
            self.metric.as_ref().map_or(0, String::len),
            MAX_NAME,
        )?;
        cap(
            "levels",
            self.levels.as_ref().map_or(0, Vec::len),
            MAX_LEVELS,
        )?;
        cap("panel", self.panel as usize, MAX_PANELS as usize - 1)?;
        self.edit.check()?;
        check_at(&self.at, axes)
    }
}

/// A study cut down to a view.
pub struct Slice {
    pub study: Study,
    /// Map axes (indices into the axes), `None` for a single point.
    pub x: Option<usize>,
    pub y: Option<usize>,
    /// The held axes: name, unit, value (axis unit), index if on the grid.
    pub held: Vec<Held>,
    /// For a held network axis: the chosen network's index in the full study.
    pub network: Option<usize>,
}

#[derive(Clone, Debug, Serialize)]
pub struct Held {
    pub name: String,
    pub unit: String,
    pub value: f64,
    pub index: Option<usize>,
    /// The network's name, for a network axis.
    pub label: Option<String>,
}

pub struct Limits {
    /// Points per map.
    pub max_points: u64,
    /// Values along one map axis.
    pub max_side: usize,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_points: 1 << 20,
            max_side: 2048,
        }
    }
}

pub fn axis_index(study: &Study, name: &str) -> Result<usize, ExploreError> {
    study
        .axes
        .iter()
        .position(|a| a.name == name)
        .ok_or_else(|| ExploreError::UnknownAxis {
            name: name.to_string(),
            axes: study.axes.iter().map(|a| a.name.clone()).collect(),
        })
}

pub fn metric_of(study: &Study, name: Option<&str>) -> Result<Metric, ExploreError> {
    let unknown = || ExploreError::UnknownMetric {
        name: name.unwrap_or("").to_string(),
        metrics: study.metrics.iter().map(|m| m.name().to_string()).collect(),
    };
    match name {
        None => study.metrics.first().copied().ok_or_else(unknown),
        Some(n) => {
            let m = Metric::parse(n).map_err(|_| unknown())?;
            study.metrics.contains(&m).then_some(m).ok_or_else(unknown)
        }
    }
}

/// `n` values from the first to the last of `values`, evenly spaced.
fn resample(values: &[f64], n: usize) -> Vec<f64> {
    let (lo, hi) = (values[0], values[values.len() - 1]);
    (0..n)
        .map(|i| {
            if i + 1 == n {
                hi
            } else {
                lo + (hi - lo) * i as f64 / (n - 1) as f64
            }
        })
        .collect()
}

/// The study cut to the view: `map` axes `(index, resolution)` swept, the
/// others held where `at` says, its networks edited by `edit`.
pub fn slice(
    study: &Study,
    map: [Option<(usize, Option<usize>)>; 2],
    at: &BTreeMap<String, At>,
    edit: &super::edit::Edit,
    limits: &Limits,
) -> Result<Slice, ExploreError> {
    for name in at.keys() {
        axis_index(study, name)?;
    }
    let mut s = study.clone();
    let mut held = Vec::new();
    let mut network = None;
    for (ai, axis) in s.axes.iter_mut().enumerate() {
        if let Some((_, n)) = map.iter().flatten().find(|(i, _)| *i == ai) {
            let n = n.unwrap_or(axis.len());
            if n != axis.len() {
                if axis.class == AxisClass::Network {
                    return Err(ExploreError::DiscreteResolution {
                        axis: axis.name.clone(),
                        len: axis.len(),
                    });
                }
                if n < 2 || n > limits.max_side {
                    return Err(ExploreError::BadResolution {
                        axis: axis.name.clone(),
                        n,
                        max: limits.max_side,
                    });
                }
                axis.values = resample(&axis.values, n);
                axis.internal = axis.values.iter().map(|&v| axis.map.apply(v)).collect();
            }
            continue;
        }
        let default = if axis.class == AxisClass::Network {
            0
        } else {
            axis.len() / 2
        };
        let want = at
            .get(&axis.name)
            .copied()
            .unwrap_or(At::Index { index: default });
        let (value, internal, index) = match want {
            At::Index { index } => {
                if index >= axis.len() {
                    return Err(ExploreError::BadIndex {
                        axis: axis.name.clone(),
                        index,
                        len: axis.len(),
                    });
                }
                (axis.values[index], axis.internal[index], Some(index))
            }
            At::Value { value } => {
                if axis.class == AxisClass::Network {
                    return Err(ExploreError::DiscreteValue {
                        axis: axis.name.clone(),
                    });
                }
                let lo = axis.values.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = axis
                    .values
                    .iter()
                    .copied()
                    .fold(f64::NEG_INFINITY, f64::max);
                let slack = 1e-9 * (hi - lo).abs().max(hi.abs()).max(1e-300);
                if !(value >= lo - slack && value <= hi + slack) {
                    return Err(ExploreError::OutOfRange {
                        axis: axis.name.clone(),
                        value,
                        lo,
                        hi,
                    });
                }
                // A value on the grid is that grid point, to the bit.
                match axis.values.iter().position(|&v| v == value) {
                    Some(i) => (value, axis.internal[i], Some(i)),
                    None => (value, axis.map.apply(value), None),
                }
            }
        };
        let label = (axis.class == AxisClass::Network).then(|| {
            let i = index.expect("a network axis is held by index");
            network = Some(i);
            study.networks[i].name().to_string()
        });
        held.push(Held {
            name: axis.name.clone(),
            unit: axis.unit.clone(),
            value,
            index,
            label,
        });
        axis.values = vec![value];
        axis.internal = vec![internal];
    }
    if let Some(i) = network {
        // The network of a point is the index along the network axis.
        s.networks = vec![study.networks[i].clone()];
        s.terms = vec![study.terms[i].clone()];
        s.inputs.clear();
    }
    s.reductions.clear();
    s.plots.clear();
    s.rank = None;
    super::edit::apply(&mut s, edit)?;
    Ok(Slice {
        study: s,
        x: map[0].map(|m| m.0),
        y: map[1].map(|m| m.0),
        held,
        network,
    })
}

/// A map's values, row-major (`y` rows of `x` values), in the study's dtype.
pub enum MapValues {
    F32(Vec<f32>),
    F64(Vec<f64>),
}

impl MapValues {
    pub fn get(&self, i: usize) -> f64 {
        match self {
            MapValues::F32(v) => v[i] as f64,
            MapValues::F64(v) => v[i],
        }
    }
    pub fn len(&self) -> usize {
        match self {
            MapValues::F32(v) => v.len(),
            MapValues::F64(v) => v.len(),
        }
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Little-endian bytes.
    pub fn bytes(&self) -> Vec<u8> {
        match self {
            MapValues::F32(v) => bytemuck::cast_slice(v).to_vec(),
            MapValues::F64(v) => bytemuck::cast_slice(v).to_vec(),
        }
    }
    pub fn dtype(&self) -> &'static str {
        match self {
            MapValues::F32(_) => "f32",
            MapValues::F64(_) => "f64",
        }
    }
}

#[derive(Clone, Debug, Serialize)]
pub struct AxisOut {
    pub name: String,
    pub unit: String,
    pub label: String,
    pub values: Vec<f64>,
}

#[derive(Clone, Debug, Serialize)]
pub struct Contour {
    pub level: f64,
    pub paths: Vec<Vec<[f64; 2]>>,
}

/// Everything of a map but its values (the JSON head of `/api/map`).
#[derive(Clone, Debug, Serialize)]
pub struct MapHead {
    pub panel: u32,
    pub seq: u64,
    pub nx: usize,
    pub ny: usize,
    pub x: AxisOut,
    pub y: AxisOut,
    pub metric: String,
    /// `S∞ (%)`-style label; values are stored as fractions, shown × `scale`.
    pub quantity: String,
    pub scale: f64,
    pub percent: bool,
    pub dtype: &'static str,
    pub min: Option<f64>,
    pub max: Option<f64>,
    /// 1st and 99th percentiles of the finite values (the default colour scale).
    pub p01: Option<f64>,
    pub p99: Option<f64>,
    pub infeasible: usize,
    pub contours: Vec<Contour>,
    pub held: Vec<Held>,
    pub network: Option<String>,
    pub backend: String,
    pub eval_ms: f64,
}

pub struct Map {
    pub head: MapHead,
    pub values: MapValues,
}

/// Evaluates `slice` (two map axes) on `backend`, chunk by chunk on `pool`;
/// `stale()` is asked between chunks and ends the work early.
pub fn evaluate_map(
    slice: &Slice,
    metric: Metric,
    backend: &dyn Backend,
    pool: &rayon::ThreadPool,
    stale: &(dyn Fn() -> bool + Sync),
) -> Result<MapValues, ExploreError> {
    let (xi, yi) = (slice.x.expect("a map"), slice.y.expect("a map"));
    let mut s = slice.study.clone();
    s.fields = vec![metric];
    let (nx, ny) = (s.axes[xi].len(), s.axes[yi].len());
    let total = s.points();
    let workers = pool.current_num_threads().max(1) as u64;
    s.chunk_points = (total / (4 * workers)).clamp(512, 1 << 16);
    let list = chunks(&s);
    use rayon::prelude::*;
    let parts: Vec<Result<FieldData, ExploreError>> = pool.install(|| {
        list.par_iter()
            .map(|c| {
                if stale() {
                    return Err(ExploreError::Stale);
                }
                let mut r = backend.eval_chunk(&s, *c)?;
                Ok(r.fields.remove(0))
            })
            .collect()
    });
    // Internal order: network and geometry axes, then torque axes; the
    // held axes have one value, so the flat index runs over the two map
    // axes, in that order.
    let order = s.internal_order();
    let x_first = order.iter().position(|&a| a == xi) < order.iter().position(|&a| a == yi);
    let src = |ix: usize, iy: usize| if x_first { ix * ny + iy } else { iy * nx + ix };
    macro_rules! gather {
        ($variant:ident, $t:ty) => {{
            let mut flat: Vec<$t> = Vec::with_capacity(total as usize);
            for p in parts {
                match p? {
                    FieldData::$variant(v) => flat.extend_from_slice(&v),
                    _ => unreachable!("one dtype per study"),
                }
            }
            let mut out = vec![0 as $t; total as usize];
            for iy in 0..ny {
                for ix in 0..nx {
                    out[iy * nx + ix] = flat[src(ix, iy)];
                }
            }
            MapValues::$variant(out)
        }};
    }
    Ok(match s.dtype {
        taut_core::study::Dtype::F32 => gather!(F32, f32),
        taut_core::study::Dtype::F64 => gather!(F64, f64),
    })
}

fn percentile(sorted: &[f64], p: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let i = ((sorted.len() - 1) as f64 * p).round() as usize;
    Some(sorted[i])
}

/// The figure's view of a study axis (its display label included).
pub fn axis_view(a: &taut_core::study::Axis) -> AxisView {
    AxisView {
        name: a.name.clone(),
        unit: a.unit.clone(),
        values: a.values.clone(),
        labels: None,
        bind: a.bind.clone(),
        display: a.label.clone(),
    }
}

fn axis_out(a: &taut_core::study::Axis) -> AxisOut {
    let view = axis_view(a);
    AxisOut {
        name: a.name.clone(),
        unit: a.unit.clone(),
        label: view.label(),
        values: a.values.clone(),
    }
}

/// The head of a map: ranges, level curves (the marching squares of
/// `taut plot`), the held axes.
pub fn map_head(
    req: &MapRequest,
    slice: &Slice,
    metric: Metric,
    values: &MapValues,
    backend: String,
    eval_ms: f64,
) -> MapHead {
    let (xi, yi) = (slice.x.expect("a map"), slice.y.expect("a map"));
    let (ax, ay) = (&slice.study.axes[xi], &slice.study.axes[yi]);
    let (nx, ny) = (ax.len(), ay.len());
    let z: Vec<f64> = (0..values.len()).map(|i| values.get(i)).collect();
    let mut finite: Vec<f64> = z.iter().copied().filter(|v| v.is_finite()).collect();
    finite.sort_by(|a, b| a.total_cmp(b));
    let q = Quantity::of(metric.name());
    let levels = req.levels.clone().unwrap_or_else(|| {
        if q.is_saturation() {
            vec![0.2, 0.6, 1.0]
        } else {
            Vec::new()
        }
    });
    let grid = Grid2 {
        x: axis_view(ax),
        y: axis_view(ay),
        z: z.clone(),
    };
    let contours = level_curves(&grid, &levels)
        .into_iter()
        .map(|LevelCurve { level, paths }| Contour { level, paths })
        .collect();
    MapHead {
        panel: req.panel,
        seq: req.seq,
        nx,
        ny,
        x: axis_out(ax),
        y: axis_out(ay),
        metric: metric.name().to_string(),
        quantity: q.label(),
        scale: q.scale,
        percent: q.is_saturation(),
        dtype: values.dtype(),
        min: finite.first().copied(),
        max: finite.last().copied(),
        p01: percentile(&finite, 0.01),
        p99: percentile(&finite, 0.99),
        infeasible: z.len() - finite.len(),
        contours,
        held: slice.held.clone(),
        // A held network is the cut-down study's only one.
        network: slice
            .network
            .map(|_| slice.study.networks[0].name().to_string()),
        backend,
        eval_ms,
    }
}
