//! The sweep engine: the grid is cut into numbered chunks, a [`Backend`]
//! evaluates each into field slices and per-chunk reduction partials, and
//! [`run`] stores, resumes, shards and assembles them.
//!
//! A chunk is a contiguous range of the *internal* flat index, whose axis order
//! is [`Study::internal_order`] (geometry first, torque last), so consecutive
//! points share their geometry and its facets (MATH.md §4).

pub mod cpu;
pub mod line;
pub mod point;

/// How far a value of the f32 GPU kernel (`taut-gpu`) may lie from the f64
/// reference, relative to max(1, |x|): what `tests/it/gpu.rs` asserts of
/// every value, and the tolerance `rank::recheck` re-checks near-ties within.
pub const F32_VALUE_RTOL: f64 = 1e-4;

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
    /// WGSL twin: `main` of `shaders/reduce.wgsl` (one run per workgroup, f32).
    pub fn push_slice(&mut self, metric: Metric, vs: &[f64]) {
        // One value (lines one point long: studies without a torque axis)
        // is one `push`: the same bits (its lane sum is `v` exactly).
        if let [v] = vs {
            return self.push(metric, *v);
        }
        push_lanes(self, vs, metric.feasible_rule());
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

/// Lanes of [`Agg::push_slice`]'s partial sums: value `i` of a slice goes
/// to lane `i mod 8`, and the lanes are added in order at the end (the same
/// bits on every path).
const LANES: usize = 8;

/// The accumulators of [`Agg::push_slice`], one per lane.
struct Lanes {
    numeric: [f64; LANES],
    feasible: [f64; LANES],
    sum: [f64; LANES],
    lo: [f64; LANES],
    hi: [f64; LANES],
}

impl Lanes {
    fn new(a: &Agg) -> Lanes {
        Lanes {
            numeric: [0.0; LANES],
            feasible: [0.0; LANES],
            sum: [0.0; LANES],
            lo: [a.min; LANES],
            hi: [a.max; LANES],
        }
    }

    /// One value into lane `l`. Counts are f64 (exact below 2⁵³); the
    /// minimum is `if v < lo { v } else { lo }`, which skips a NaN `v` as
    /// `f64::min` does and is what MINPD computes.
    #[inline(always)]
    fn step(&mut self, rule: crate::study::FeasibleRule, l: usize, v: f64) {
        let num = !v.is_nan();
        self.numeric[l] += if num { 1.0 } else { 0.0 };
        self.feasible[l] += if rule.test(v) { 1.0 } else { 0.0 };
        self.sum[l] += if num { v } else { 0.0 };
        self.lo[l] = if v < self.lo[l] { v } else { self.lo[l] };
        self.hi[l] = if v > self.hi[l] { v } else { self.hi[l] };
    }

    fn finish(self, a: &mut Agg, len: usize) {
        a.points += len as u64;
        a.numeric += self.numeric.iter().map(|&c| c as u64).sum::<u64>();
        a.feasible += self.feasible.iter().map(|&c| c as u64).sum::<u64>();
        a.sum += self.sum.iter().sum::<f64>();
        a.min = self.lo.iter().fold(a.min, |x, y| x.min(*y));
        a.max = self.hi.iter().fold(a.max, |x, y| x.max(*y));
    }
}

/// The body of [`Agg::push_slice`]: eight lanes, AVX2 where the CPU has it
/// (the same arithmetic per lane, so the same bits).
fn push_lanes(a: &mut Agg, vs: &[f64], rule: crate::study::FeasibleRule) {
    let mut lanes = Lanes::new(a);
    let mut blocks = vs.chunks_exact(LANES);
    #[cfg(target_arch = "x86_64")]
    if crate::simd::has_avx2() {
        // SAFETY: the CPU supports AVX2 (checked at run time).
        unsafe { push_blocks_avx2(&mut lanes, &mut blocks, rule) };
    }
    for b in &mut blocks {
        for (l, &v) in b.iter().enumerate() {
            lanes.step(rule, l, v);
        }
    }
    for (l, &v) in blocks.remainder().iter().enumerate() {
        lanes.step(rule, l, v);
    }
    lanes.finish(a, vs.len());
}

/// Whole blocks of eight through AVX2: two registers of four lanes per
/// accumulator; lane `l` gets the same operations as [`Lanes::step`].
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn push_blocks_avx2(
    lanes: &mut Lanes,
    blocks: &mut std::slice::ChunksExact<'_, f64>,
    rule: crate::study::FeasibleRule,
) {
    use crate::study::FeasibleRule as R;
    use std::arch::x86_64::*;
    let one = _mm256_set1_pd(1.0);
    let zero = _mm256_setzero_pd();
    // (macros, not closures: everything here is compiled with AVX2)
    macro_rules! ld {
        ($a:expr) => {
            [
                _mm256_loadu_pd($a.as_ptr()),
                _mm256_loadu_pd($a.as_ptr().add(4)),
            ]
        };
    }
    macro_rules! st {
        ($a:expr, $r:expr) => {
            _mm256_storeu_pd($a.as_mut_ptr(), $r[0]);
            _mm256_storeu_pd($a.as_mut_ptr().add(4), $r[1]);
        };
    }
    let (mut num, mut fea, mut sum, mut lo, mut hi) = (
        ld!(lanes.numeric),
        ld!(lanes.feasible),
        ld!(lanes.sum),
        ld!(lanes.lo),
        ld!(lanes.hi),
    );
    for b in blocks.by_ref() {
        for h in 0..2 {
            let v = _mm256_loadu_pd(b.as_ptr().add(4 * h));
            let ord = _mm256_cmp_pd::<_CMP_ORD_Q>(v, v);
            let feasible = match rule {
                R::BelowOne => _mm256_cmp_pd::<_CMP_LT_OQ>(v, one),
                R::Positive => _mm256_cmp_pd::<_CMP_GT_OQ>(v, zero),
                R::AtLeastOne => _mm256_cmp_pd::<_CMP_GE_OQ>(v, one),
                R::Never => zero,
            };
            num[h] = _mm256_add_pd(num[h], _mm256_and_pd(ord, one));
            fea[h] = _mm256_add_pd(fea[h], _mm256_and_pd(feasible, one));
            sum[h] = _mm256_add_pd(sum[h], _mm256_and_pd(ord, v));
            // MINPD(v, lo) is `v < lo ? v : lo` (lo when v is NaN).
            lo[h] = _mm256_min_pd(v, lo[h]);
            hi[h] = _mm256_max_pd(v, hi[h]);
        }
    }
    st!(lanes.numeric, num);
    st!(lanes.feasible, fea);
    st!(lanes.sum, sum);
    st!(lanes.lo, lo);
    st!(lanes.hi, hi);
}

crate::simd_fn! {
    fn to_f32(out: &mut Vec<f32>, vs: &[f64]) {
        out.extend(vs.iter().map(|&v| v as f32))
    }
}

crate::simd_fn! {
    fn nan_count_f32(d: &[f32]) -> u64 {
        d.iter().filter(|v| v.is_nan()).count() as u64
    }
}

crate::simd_fn! {
    fn nan_count_f64(d: &[f64]) -> u64 {
        d.iter().filter(|v| v.is_nan()).count() as u64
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
            FieldData::F32(d) => to_f32(d, vs),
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

    pub fn clear(&mut self) {
        match self {
            FieldData::F32(d) => d.clear(),
            FieldData::F64(d) => d.clear(),
        }
    }

    /// Number of NaN values (infeasible points).
    pub fn nan_count(&self) -> u64 {
        match self {
            FieldData::F32(d) => nan_count_f32(d),
            FieldData::F64(d) => nan_count_f64(d),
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

/// A backend failure. A device failure makes the run finish the remaining
/// chunks on the CPU; an output failure (the sink could not store values)
/// ends the run.
#[derive(Debug, thiserror::Error)]
pub enum BackendError {
    #[error("{0}")]
    Device(String),
    #[error("{0}")]
    Output(String),
}

/// Where a backend hands a chunk's field values as it computes them: for
/// each field, consecutive blocks in chunk (internal) order, each block the
/// next values after the previous one. `taut run` writes each block straight
/// to its place in the field file, so a chunk's values pass through memory
/// one cache-sized block at a time.
pub trait FieldSink {
    fn put(&mut self, field: usize, block: &FieldData) -> Result<(), BackendError>;
}

/// A sink that keeps every value: a chunk's whole fields in memory.
pub struct Collect(pub Vec<FieldData>);

impl FieldSink for Collect {
    fn put(&mut self, field: usize, block: &FieldData) -> Result<(), BackendError> {
        match (&mut self.0[field], block) {
            (FieldData::F32(d), FieldData::F32(b)) => d.extend_from_slice(b),
            (FieldData::F64(d), FieldData::F64(b)) => d.extend_from_slice(b),
            _ => return Err(BackendError::Output("block of another dtype".into())),
        }
        Ok(())
    }
}

/// Evaluates chunks of a study. CPU (f64, rayon) is the reference.
pub trait Backend: Send + Sync {
    /// A line for the user and the manifest (e.g. `cpu (rayon, 2 threads, f64)`).
    fn describe(&self) -> String;
    /// The short name written in the manifest (`cpu`, `gpu`).
    fn name(&self) -> &'static str;
    /// Evaluates one chunk: its field values go to `sink` (see
    /// [`FieldSink`]), its reduction partials are returned, one list per
    /// `study.reductions`.
    fn eval_chunk_into(
        &self,
        study: &Study,
        chunk: Chunk,
        sink: &mut dyn FieldSink,
    ) -> Result<Vec<Vec<Agg>>, BackendError>;

    /// Evaluates one chunk into memory (tests, benchmarks, small checks).
    fn eval_chunk(&self, study: &Study, chunk: Chunk) -> Result<ChunkResult, BackendError> {
        let len = (chunk.end - chunk.start) as usize;
        let mut sink = Collect(
            study
                .fields
                .iter()
                .map(|_| FieldData::new(study.dtype, len))
                .collect(),
        );
        let reductions = self.eval_chunk_into(study, chunk, &mut sink)?;
        Ok(ChunkResult {
            index: chunk.index,
            fields: sink.0,
            reductions,
        })
    }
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
            for metric in [Metric::S_INF, Metric::MARGIN, Metric::RATIO] {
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
