//! The CPU backend: f64, one rayon task per chunk, the reference every other
//! backend is compared with.
//!
//! Inside a chunk the points are walked in internal order by the line loop
//! of [`super::line`] (the geometry — network, configuration, parameters →
//! `G` → [`crate::saturation::Prepared`], [`super::point`] — rebuilt only
//! when a geometry axis moves; along the innermost torque axis the line
//! kernels of `Prepared`, which vectorise); this file stores the values in
//! blocks and hands them to the sink.

use super::line::{for_each_line, Reducers};
use super::{Agg, Backend, BackendError, Chunk, ChunkResult, FieldData, FieldSink};
use crate::study::Study;

pub struct CpuBackend {
    pub threads: usize,
}

impl Backend for CpuBackend {
    fn describe(&self) -> String {
        format!("cpu (rayon, {} threads, f64)", self.threads)
    }

    fn name(&self) -> &'static str {
        "cpu"
    }

    fn eval_chunk_into(
        &self,
        study: &Study,
        chunk: Chunk,
        sink: &mut dyn FieldSink,
    ) -> Result<Vec<Vec<Agg>>, BackendError> {
        eval_chunk_into(study, chunk, sink)
    }
}

/// Points per block that [`eval_chunk_into`] hands to its sink: 256 KiB of
/// f32 per field, so a block stays in cache from its store to its write.
pub const BLOCK_POINTS: usize = 1 << 16;

/// Evaluates one chunk in f64: fields stored in the study's dtype line by
/// line into blocks of [`BLOCK_POINTS`] handed to `sink`, reductions fed
/// line by line, so the chunk's values are never held whole.
pub fn eval_chunk_into(
    study: &Study,
    chunk: Chunk,
    sink: &mut dyn FieldSink,
) -> Result<Vec<Vec<Agg>>, BackendError> {
    let evaluated = study.evaluated();
    let slots: Vec<usize> = study
        .fields
        .iter()
        .map(|f| evaluated.iter().position(|e| e == f).expect("evaluated"))
        .collect();
    let cap = BLOCK_POINTS.min((chunk.end - chunk.start) as usize);
    let mut blocks: Vec<FieldData> = slots
        .iter()
        .map(|_| FieldData::new(study.dtype, cap))
        .collect();
    let mut reducers = Reducers::new(study);
    let mut failed: Option<BackendError> = None;
    for_each_line(study, chunk.start, chunk.end, |od, lines| {
        for (b, &s) in blocks.iter_mut().zip(&slots) {
            b.extend(&lines[s]);
        }
        if blocks.first().is_some_and(|b| b.len() >= BLOCK_POINTS) && failed.is_none() {
            for (fi, b) in blocks.iter_mut().enumerate() {
                if let Err(e) = sink.put(fi, b) {
                    failed = Some(e);
                }
                b.clear();
            }
        }
        reducers.push_line(od, lines);
    });
    if let Some(e) = failed {
        return Err(e);
    }
    for (fi, b) in blocks.iter().enumerate() {
        if !b.is_empty() {
            sink.put(fi, b)?;
        }
    }
    Ok(reducers.finish())
}

/// [`eval_chunk_into`] into memory.
pub fn eval_chunk(study: &Study, chunk: Chunk) -> ChunkResult {
    CpuBackend { threads: 1 }
        .eval_chunk(study, chunk)
        .expect("collecting in memory does not fail")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::line::{eval_values, reduce_values};
    use crate::engine::{kept_axes, Agg, Odometer};
    use crate::study::Metric;

    /// Reductions the simplest way: every point pushed one by one into the
    /// cell its kept axes give, consecutive points of one cell merged.
    fn naive(study: &Study, r: &crate::study::Reduction, start: u64, vs: &[f64]) -> Vec<Agg> {
        let kept = kept_axes(study, &r.over);
        let mut od = Odometer::new(&study.axes, &study.internal_order(), start);
        let mut out: Vec<Agg> = Vec::new();
        for &v in vs {
            let cell = od.flat_in(&study.axes, &kept);
            if out.last().is_none_or(|a| a.cell != cell) {
                out.push(Agg::new(cell));
            }
            out.last_mut().unwrap().push(r.metric, v);
            od.advance(1);
        }
        out
    }

    #[test]
    fn chunk_reductions_equal_pushing_every_point() {
        // Reductions along the torque line (over τ, over θ × τ) and across it
        // (over θ, keeping τ); chunks that start and end inside lines; a
        // torque axis bound with two terms and one that is not the line.
        let text = r#"
title = "t"
networks = ["single-link-tensegrity", "single-link-pulley"]
metrics = ["s_inf", "s_ls"]
fields = ["s_ls"]
chunk_points = 37
[[axes]]
name = "theta"
bind = "q.0"
range = [0.0, 180.0]
steps = 9
unit = "deg"
[[axes]]
name = "tau"
bind = "tau.0"
range = [-60.0, 60.0]
steps = 11
unit = "Nm"
[[reduce]]
metric = "s_inf"
over = ["tau"]
ops = ["max", "mean", "feasible_fraction"]
[[reduce]]
metric = "s_inf"
over = ["theta", "tau"]
ops = ["max", "mean"]
[[reduce]]
metric = "s_inf"
over = ["theta"]
ops = ["max"]
[[reduce]]
metric = "s_ls"
over = ["network", "tau"]
ops = ["min"]
"#;
        let study = Study::parse(text, None).unwrap();
        let evaluated = study.evaluated();
        for c in crate::engine::chunks(&study) {
            let vals = eval_values(&study, c.start, c.end);
            let got = eval_chunk(&study, c);
            for (ri, r) in study.reductions.iter().enumerate() {
                let v = &vals[evaluated.iter().position(|m| *m == r.metric).unwrap()];
                let want = naive(&study, r, c.start, v);
                assert_eq!(got.reductions[ri].len(), want.len(), "chunk {}", c.index);
                for (a, b) in got.reductions[ri].iter().zip(&want) {
                    assert_eq!(
                        (a.cell, a.points, a.numeric, a.feasible, a.min, a.max),
                        (b.cell, b.points, b.numeric, b.feasible, b.min, b.max)
                    );
                    assert!((a.sum - b.sum).abs() <= 1e-12 * b.sum.abs().max(1.0));
                }
                assert_eq!(got.reductions[ri], reduce_values(&study, r, c.start, v));
            }
            // The field is the f64 value rounded to f32.
            let s_ls = &vals[evaluated.iter().position(|m| *m == Metric::S_LS).unwrap()];
            let want = FieldData::F32(s_ls.iter().map(|&v| v as f32).collect());
            assert_eq!(got.fields[0].bytes(), want.bytes()); // NaN patterns included
        }
    }
}
