//! Rankings that do not depend on the backend.
//!
//! The GPU kernel computes in f32, so two layouts whose objectives agree to
//! within f32 rounding may be ordered differently than on the f64 CPU engine.
//! A ranking of a GPU result therefore re-evaluates, with the CPU engine and
//! in memory, every layout that could belong to the published top `K`
//! ([`recheck_k`]: `top`, at least [`MIN_RECHECK`]) given the kernel's
//! tolerance, and ranks them by their f64 values:
//!
//! - a row is a *candidate* unless it is certainly worse than row `K` of the
//!   f32 order: its status, taken optimistically, is worse than row `K`'s
//!   taken pessimistically, or the same and its objective, moved by the
//!   tolerance towards better, is still worse than row `K`'s moved towards
//!   worse. The tolerance is [`F32_VALUE_RTOL`] × max(1, |x|) on each side,
//!   what `tests/it/gpu.rs` asserts of every kernel value. `rank_deficient`
//!   is exact on both backends (decided on the host, in f64); `ok`/`slack`
//!   hinge on `α* > 0` and count as uncertain where `α*` is within the
//!   tolerance of 0.
//! - every candidate (the f32 top `K` among them) is evaluated on the CPU:
//!   exactly the chunks of the study that hold its points, with the same
//!   chunking and the same fold as a CPU run, so its aggregates are
//!   bit-identical to a CPU run's. Any non-candidate is below `K` rows whose
//!   f64 values are certainly better, so the re-sorted top `K` is the CPU's,
//!   in order and values.
//!
//! The count of re-checked layouts is returned and recorded in
//! `manifest.json` (`ranking.rechecked_f64`).

use super::{sort_rows, Row, Status};
use rayon::prelude::*;
use taut_core::engine::cpu::CpuBackend;
use taut_core::engine::{chunks, kept_axes, Agg, Backend, BackendError, Chunk, Odometer};
use taut_core::study::rank::RankSpec;
use taut_core::study::{Metric, Study};

/// How far a value of the f32 kernel may lie from the f64 reference,
/// relative to max(1, |x|) (the bound `tests/it/gpu.rs` asserts).
pub use taut_core::engine::F32_VALUE_RTOL;

/// The least `K` a GPU ranking re-checks in f64.
pub const MIN_RECHECK: usize = 10;

/// `K`: the published top (`[rank] top`), at least [`MIN_RECHECK`].
pub fn recheck_k(spec: &RankSpec) -> usize {
    spec.top.max(MIN_RECHECK)
}

fn tol(x: f64) -> f64 {
    F32_VALUE_RTOL * x.abs().max(1.0)
}

/// Status bounds under the kernel's tolerance: (best, worst) it may be in f64.
fn status_bounds(r: &Row) -> (Status, Status) {
    match r.status {
        Status::RankDeficient => (Status::RankDeficient, Status::RankDeficient),
        Status::Slack if !r.alpha_min.is_nan() => (Status::Ok, Status::Slack),
        Status::Ok if r.alpha_min <= tol(0.0) => (Status::Ok, Status::Slack),
        s => (s, s),
    }
}

/// Whether `r` may rank at or above `b` once both are evaluated in f64.
fn may_reach(r: &Row, b: &Row, spec: &RankSpec) -> bool {
    let (best_r, _) = status_bounds(r);
    let (_, worst_b) = status_bounds(b);
    if best_r != worst_b {
        return best_r < worst_b;
    }
    let (x, y) = (r.objective(spec.objective), b.objective(spec.objective));
    if y.is_nan() {
        return true; // everything of this status sorts at or above NaN
    }
    if x.is_nan() {
        return false; // NaN objectives are host-decided (no numeric point)
    }
    if spec.objective.maximise() {
        x + tol(x) >= y - tol(y)
    } else {
        x - tol(x) <= y + tol(y)
    }
}

/// The cells (rows' `cell`) to re-check: rows sorted by [`sort_rows`].
pub fn candidates(rows: &[Row], spec: &RankSpec) -> Vec<usize> {
    if rows.is_empty() {
        return Vec::new();
    }
    let k = recheck_k(spec).min(rows.len());
    let b = &rows[k - 1];
    rows.iter()
        .filter(|r| may_reach(r, b, spec))
        .map(|r| r.cell)
        .collect()
}

/// Re-evaluates the candidate rows of a GPU ranking with the f64 CPU engine,
/// writes their f64 metrics into `rows` and re-sorts them; returns how many
/// rows were re-checked.
pub fn recheck_f64(
    study: &Study,
    spec: &RankSpec,
    rows: &mut [Row],
    threads: usize,
) -> Result<usize, BackendError> {
    let cells = candidates(rows, spec);
    if cells.is_empty() {
        return Ok(0);
    }
    let aggs = cpu_aggregates(study, spec, &cells, threads)?;
    for r in rows.iter_mut() {
        let Some(a) = aggs.get(&r.cell) else { continue };
        let v = |m: Metric| a.iter().find(|(mm, _)| *mm == m).expect("rank metric").1;
        let (s, w, al, b) = (
            v(Metric::S_INF),
            v(Metric::WORST_CASE),
            v(Metric::ALPHA),
            v(Metric::BOUND_LS),
        );
        super::fill_row(r, &s, &w, &al, &b);
    }
    sort_rows(rows, spec.objective);
    Ok(cells.len())
}

/// Per cell of `cells`, the aggregate of each rank metric over the
/// workspace, as a CPU run folds it.
fn cpu_aggregates(
    study: &Study,
    spec: &RankSpec,
    cells: &[usize],
    threads: usize,
) -> Result<std::collections::HashMap<usize, Vec<(Metric, Agg)>>, BackendError> {
    let want: std::collections::HashSet<u64> = cells.iter().map(|&c| c as u64).collect();
    // the rank reductions (RankSpec::from_file added them) and their indices
    let red: Vec<(usize, Metric)> = taut_core::study::rank::RANK_REDUCTIONS
        .iter()
        .map(|(m, _)| {
            let i = study
                .reductions
                .iter()
                .position(|r| r.metric == *m && r.over == spec.workspace)
                .expect("added by RankSpec::from_file");
            (i, *m)
        })
        .collect();
    // Fields are not needed: the same values feed the reductions.
    let mut lean = study.clone();
    lean.fields.clear();
    let kept = kept_axes(study, &spec.workspace);
    let order = study.internal_order();
    // Runs of points sharing a cell: the trailing internal axes that are reduced.
    let mut run_len = 1u64;
    for &a in order.iter().rev() {
        if spec.workspace.contains(&a) {
            run_len *= study.axes[a].len() as u64;
        } else {
            break;
        }
    }
    let touches = |c: &Chunk| {
        let mut p = c.start;
        while p < c.end {
            let od = Odometer::new(&study.axes, &order, p);
            if want.contains(&od.flat_in(&study.axes, &kept)) {
                return true;
            }
            p = ((p / run_len + 1) * run_len).min(c.end);
        }
        false
    };
    let todo: Vec<Chunk> = chunks(study).into_iter().filter(|c| touches(c)).collect();
    let cpu = CpuBackend { threads: 1 };
    let eval = |c: &Chunk| cpu.eval_chunk(&lean, *c).map(|r| r.reductions);
    let parts: Vec<Vec<Vec<Agg>>> = if threads > 1 {
        todo.par_iter().map(eval).collect::<Result<_, _>>()?
    } else {
        todo.iter().map(eval).collect::<Result<_, _>>()?
    };
    let mut out: std::collections::HashMap<usize, Vec<(Metric, Agg)>> = cells
        .iter()
        .map(|&c| {
            (
                c,
                red.iter().map(|(_, m)| (*m, Agg::new(c as u64))).collect(),
            )
        })
        .collect();
    // merged in chunk order from `Agg::new`, as run::status::Fold does
    for part in &parts {
        for (k, (ri, _)) in red.iter().enumerate() {
            for a in &part[*ri] {
                if let Some(cell) = out.get_mut(&(a.cell as usize)) {
                    cell[k].1.merge(a);
                }
            }
        }
    }
    Ok(out)
}
