//! The sweep engine: the grid is cut into numbered chunks, a [`Backend`]
//! evaluates each into field slices and per-chunk reduction partials, and
//! [`run`] stores, resumes, shards and assembles them.
//!
//! A chunk is a contiguous range of the *internal* flat index, whose axis order
//! is [`Study::internal_order`] (geometry first, torque last), so consecutive
//! points share their geometry and its facets (MATH.md §4).

pub mod cpu;
pub mod gpu;
pub mod run;

use crate::study::{Axis, Metric, Study};
use serde::{Deserialize, Serialize};

/// One chunk: internal flat indices `start..end`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Chunk {
    pub index: u64,
    pub start: u64,
    pub end: u64,
}

/// The chunks of a study, in order.
pub fn chunks(study: &Study) -> Vec<Chunk> {
    let total = study.points();
    let size = study.chunk_points;
    (0..total.div_ceil(size))
        .map(|i| Chunk {
            index: i,
            start: i * size,
            end: ((i + 1) * size).min(total),
        })
        .collect()
}

/// Partial aggregate of one reduction cell.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Agg {
    pub cell: u64,
    pub points: u64,
    /// Points with a value (not infeasible).
    pub numeric: u64,
    /// Points counted as unsaturated by the metric's rule.
    pub feasible: u64,
    pub sum: f64,
    pub min: f64,
    pub max: f64,
}

impl Agg {
    pub fn new(cell: u64) -> Agg {
        Agg {
            cell,
            points: 0,
            numeric: 0,
            feasible: 0,
            sum: 0.0,
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
        }
    }

    pub fn push(&mut self, metric: Metric, v: f64) {
        self.points += 1;
        if !v.is_nan() {
            self.numeric += 1;
            self.sum += v;
            self.min = self.min.min(v);
            self.max = self.max.max(v);
            self.feasible += u64::from(metric.is_feasible(v));
        }
    }

    /// Pushes every value of `vs`: the same counts, min and max as pushing
    /// them one by one; the sum is accumulated over the slice first, in
    /// eight interleaved partial sums added in a fixed order, then added
    /// (deterministic for a given chunk, which is all resume and shards
    /// need). Branch-free and lane-parallel, so it vectorises.
    pub fn push_slice(&mut self, metric: Metric, vs: &[f64]) {
        const LANES: usize = 8;
        fn go(a: &mut Agg, vs: &[f64], feasible_if: impl Fn(f64) -> bool) {
            let mut numeric = [0u64; LANES];
            let mut feasible = [0u64; LANES];
            let mut sum = [0.0f64; LANES];
            let (mut lo, mut hi) = ([a.min; LANES], [a.max; LANES]);
            let mut step = |l: usize, v: f64| {
                let num = !v.is_nan();
                numeric[l] += u64::from(num);
                feasible[l] += u64::from(feasible_if(v));
                sum[l] += if num { v } else { 0.0 };
                // f64::min/max ignore a NaN operand.
                lo[l] = lo[l].min(v);
                hi[l] = hi[l].max(v);
            };
            let mut blocks = vs.chunks_exact(LANES);
            for b in &mut blocks {
                for (l, &v) in b.iter().enumerate() {
                    step(l, v);
                }
            }
            for (l, &v) in blocks.remainder().iter().enumerate() {
                step(l, v);
            }
            a.points += vs.len() as u64;
            a.numeric += numeric.iter().sum::<u64>();
            a.feasible += feasible.iter().sum::<u64>();
            a.sum += sum.iter().sum::<f64>();
            a.min = lo.iter().fold(a.min, |x, y| x.min(*y));
            a.max = hi.iter().fold(a.max, |x, y| x.max(*y));
        }
        // One instance per rule, so the test is a constant inside the loop.
        use crate::study::FeasibleRule as R;
        match metric.feasible_rule() {
            R::BelowOne => go(self, vs, |v| R::BelowOne.test(v)),
            R::Positive => go(self, vs, |v| R::Positive.test(v)),
            R::AtLeastOne => go(self, vs, |v| R::AtLeastOne.test(v)),
            R::Never => go(self, vs, |v| R::Never.test(v)),
        }
    }

    pub fn merge(&mut self, o: &Agg) {
        self.points += o.points;
        self.numeric += o.numeric;
        self.feasible += o.feasible;
        self.sum += o.sum;
        self.min = self.min.min(o.min);
        self.max = self.max.max(o.max);
    }
}

/// One chunk's values of one field, in the study's dtype, internal order,
/// `NaN` = infeasible: the bytes that go to the field file as they are.
#[derive(Clone, Debug, PartialEq)]
pub enum FieldData {
    F32(Vec<f32>),
    F64(Vec<f64>),
}

// Field files are little-endian; `FieldData::bytes` hands the values over
// as they lie in memory.
#[cfg(target_endian = "big")]
compile_error!("taut writes little-endian .npy files from native floats");

impl FieldData {
    pub fn new(dtype: crate::study::Dtype, capacity: usize) -> FieldData {
        match dtype {
            crate::study::Dtype::F32 => FieldData::F32(Vec::with_capacity(capacity)),
            crate::study::Dtype::F64 => FieldData::F64(Vec::with_capacity(capacity)),
        }
    }

    /// Appends f64 values, rounded to the dtype (round to nearest, as `as f32`).
    pub fn extend(&mut self, vs: &[f64]) {
        match self {
            FieldData::F32(d) => d.extend(vs.iter().map(|&v| v as f32)),
            FieldData::F64(d) => d.extend_from_slice(vs),
        }
    }

    pub fn len(&self) -> usize {
        match self {
            FieldData::F32(d) => d.len(),
            FieldData::F64(d) => d.len(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Value `i` as f64.
    pub fn get(&self, i: usize) -> f64 {
        match self {
            FieldData::F32(d) => d[i] as f64,
            FieldData::F64(d) => d[i],
        }
    }

    /// The values as little-endian bytes.
    pub fn bytes(&self) -> &[u8] {
        match self {
            FieldData::F32(d) => bytemuck::cast_slice(d),
            FieldData::F64(d) => bytemuck::cast_slice(d),
        }
    }

    /// Number of NaN values (infeasible points).
    pub fn nan_count(&self) -> u64 {
        match self {
            FieldData::F32(d) => d.iter().filter(|v| v.is_nan()).count() as u64,
            FieldData::F64(d) => d.iter().filter(|v| v.is_nan()).count() as u64,
        }
    }
}

/// What a backend returns for one chunk.
#[derive(Clone, Debug, PartialEq)]
pub struct ChunkResult {
    pub index: u64,
    /// One per `study.fields`.
    pub fields: Vec<FieldData>,
    /// One list per `study.reductions`, in visit order (a cell may recur;
    /// partials are merged in order, so results do not depend on sharding).
    pub reductions: Vec<Vec<Agg>>,
}

/// A backend failure; the run finishes the remaining chunks on the CPU.
#[derive(Debug, thiserror::Error)]
pub enum BackendError {
    #[error("{0}")]
    Device(String),
}

/// Evaluates chunks of a study. CPU (f64, rayon) is the reference.
pub trait Backend: Sync {
    /// A line for the user and the manifest (e.g. `cpu (rayon, 2 threads, f64)`).
    fn describe(&self) -> String;
    /// The short name written in the manifest (`cpu`, `gpu`).
    fn name(&self) -> &'static str;
    fn eval_chunk(&self, study: &Study, chunk: Chunk) -> Result<ChunkResult, BackendError>;
}

/// Walks the internal grid: per-axis indices in internal order and the
/// matching user flat index and reduction cells, advanced point by point.
#[derive(Clone, Debug)]
pub struct Odometer {
    /// Axis index (user order) for each internal position.
    pub order: Vec<usize>,
    pub dims: Vec<u64>,
    /// Current index per internal position.
    pub idx: Vec<u64>,
}

impl Odometer {
    pub fn new(axes: &[Axis], order: &[usize], start: u64) -> Odometer {
        let order = order.to_vec();
        let dims: Vec<u64> = order.iter().map(|&a| axes[a].len() as u64).collect();
        let mut idx = vec![0; dims.len()];
        let mut r = start;
        for k in (0..dims.len()).rev() {
            idx[k] = r % dims[k];
            r /= dims[k];
        }
        Odometer { order, dims, idx }
    }

    /// Index along user axis `a`.
    pub fn axis_index(&self, a: usize) -> u64 {
        let k = self
            .order
            .iter()
            .position(|&o| o == a)
            .expect("axis in order");
        self.idx[k]
    }

    /// Advances by `steps` along the last internal axis (carrying).
    pub fn advance(&mut self, steps: u64) {
        let Some(last) = self.dims.len().checked_sub(1) else {
            return;
        };
        let mut carry = steps;
        let mut k = last;
        loop {
            let v = self.idx[k] + carry;
            self.idx[k] = v % self.dims[k];
            carry = v / self.dims[k];
            if carry == 0 || k == 0 {
                break;
            }
            k -= 1;
        }
    }

    /// Flat index in the C order of the axes listed in `axes` (user order),
    /// e.g. all axes for the field position, or the kept axes of a reduction.
    pub fn flat_in(&self, all: &[Axis], axes: &[usize]) -> u64 {
        let mut f = 0;
        for &a in axes {
            f = f * all[a].len() as u64 + self.axis_index(a);
        }
        f
    }
}

/// Axes kept by a reduction (user order).
pub fn kept_axes(study: &Study, over: &[usize]) -> Vec<usize> {
    kept_of(study.axes.len(), over)
}

pub fn kept_of(naxes: usize, over: &[usize]) -> Vec<usize> {
    (0..naxes).filter(|a| !over.contains(a)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn push_slice_equals_pushing_one_by_one() {
        // Lengths around the lane count, NaNs (infeasible points) and values
        // on both sides of the feasibility threshold.
        let mut rnd = crate::util::test_rng(7);
        for len in [0usize, 1, 7, 8, 9, 31, 100] {
            let vs: Vec<f64> = (0..len)
                .map(|i| if i % 5 == 3 { f64::NAN } else { 1.0 + rnd() })
                .collect();
            for metric in [Metric::SInf, Metric::Margin, Metric::Ratio] {
                let (mut a, mut b) = (Agg::new(3), Agg::new(3));
                a.push_slice(metric, &vs);
                for &v in &vs {
                    b.push(metric, v);
                }
                assert_eq!(
                    (a.points, a.numeric, a.feasible, a.min, a.max),
                    (b.points, b.numeric, b.feasible, b.min, b.max),
                    "{metric:?} len {len}"
                );
                assert!((a.sum - b.sum).abs() <= 1e-12 * b.sum.abs().max(1.0));
            }
        }
    }
}
