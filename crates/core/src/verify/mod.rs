//! `taut verify`: re-evaluates grid points of a finished result independently,
//! in f64, and compares them with the stored fields.
//!
//! The study comes from the result itself (`DIR/study.toml`, whose SHA-256 must
//! equal the manifest's `study_hash`); relative network paths resolve against
//! the directory of the manifest's `study_path`. Each sampled point is rebuilt
//! with [`crate::engine::point::point_inputs`] (`G`, yields, `τ`) and every field
//! is recomputed by a method that does not use the facet enumeration:
//!
//! | field        | reference                                                                 |
//! |--------------|---------------------------------------------------------------------------|
//! | `s_inf`      | the Clarabel LP of MATH.md §5 ([`crate::lp::s_inf`])                      |
//! | `s_ls`       | `t₂ = t_d + G⁺(τ − G t_d)` with `G⁺` from a column-pivoted QR (no SVD, not the engine's Jacobi SVD), then `S(t₂)` |
//! | `margin`     | `(1 − S∞_LP)·min f_y / 2`                                                  |
//! | `ratio`      | `S₂_ref / S∞_LP`; skipped where `S∞_LP < 1e-6` (ill-conditioned)          |
//! | `worst_case` | `max` of the LP `S∞` over the `2ᵏ` vertices of the box `τ + torque_box`   |
//! | `alpha`      | `min` over the vertices `τ_v` of the LP `max α` s.t. `0 ≤ α G⁺τ_v + G⊥λ ≤ f_y`; 0 when `S∞_LP(0) ≥ 1` or the box leaves `range G` |
//! | `bound_ls`   | `‖D G⁺ G t_d‖∞ + ‖D G⁺‖∞‖τ‖∞` with nalgebra's `G⁺` (a closed form, not an LP quantity) |
//!
//! The infeasible mask (NaN) is compared too: the references use the same
//! documented range test (`saturation::decomp`) as the engine, so a point is
//! infeasible in both or it is a disagreement. A point the LP cannot solve is
//! counted as *unverified*, never as agreement.
//!
//! **Tolerances** (per field, on `|stored − reference|`, `s = max(scale, |ref|)`,
//! `scale` = 1 for the dimensionless metrics and `min f_y / 2` for `margin`):
//! - `cpu`, stored as float32: `1e-6·s + ε₃₂·|ref|` (`ε₃₂ = 2⁻²³`, float32 rounding);
//! - `cpu`, stored as float64: `1e-7·s`;
//! - `gpu` (f32 arithmetic), or a merged/unknown backend: `1e-4·s` (`+ ε₃₂·|ref|` as float32).
//!
//! `ratio` uses the propagated tolerance `(tol(S₂) + r·tol(S∞)) / S∞ + rounding·r`.
//!
//! The parts: [`load`](load_result) reads the result and checks that its
//! manifest and study agree, `sample` draws the points, `reference` computes
//! the references, `compare` holds the tolerances and fills in each field's
//! report, [`reductions`] checks the CSVs; [`verify_dir`] runs them in turn.
//! The report types live in [`crate::output::report`] (the manifest holds
//! one); what stops a check altogether is a [`VerifyError`].

mod compare;
mod error;
mod load;
pub mod reductions;
mod reference;
mod sample;
mod tolerance;

pub use crate::output::report::{Coord, FieldReport, PointReport, ReductionReport, VerifyReport};
pub use error::VerifyError;
pub use load::{load_result, LoadedResult};
pub use sample::sample_points;
pub use tolerance::Tolerance;

use crate::engine::point::point_inputs;
use crate::metric::{Ref, TolRule};
use crate::output::{FieldEntry, Manifest};
use crate::study::{Metric, Study};
use compare::{compare_field, coords, Inputs};
use load::Field;
use rayon::prelude::*;
use reference::{references, vertex_count};
use std::path::Path;

/// Default number of random points.
pub const DEFAULT_SAMPLES: u64 = 1000;
/// Most torque-box vertices (LPs per point) `worst_case`/`alpha` are checked with.
pub const MAX_VERTICES: usize = 4096;
pub use crate::metric::RATIO_MIN_S_INF;

/// Which points to check.
#[derive(Clone, Debug)]
pub struct VerifyOptions {
    /// Random points to check; `None` checks every point.
    pub samples: Option<u64>,
    pub seed: u64,
}

/// Verifies the result in `dir`.
pub fn verify_dir(dir: &Path, opts: &VerifyOptions) -> Result<VerifyReport, VerifyError> {
    let start = std::time::Instant::now();
    let r = load_result(dir)?;
    let (study, manifest) = (&r.study, &r.manifest);
    if manifest.fields.is_empty() {
        return Err(VerifyError::NoFields {
            dir: dir.to_path_buf(),
        });
    }
    let total = study.points();
    if total != manifest.points {
        return Err(VerifyError::PointsMismatch {
            dir: dir.to_path_buf(),
            manifest: manifest.points,
            study: total,
        });
    }
    if opts.samples == Some(0) {
        return Err(VerifyError::NoSamples);
    }
    let nverts = vertex_count(study);
    let fields = load::read_fields(dir, study, manifest, nverts)?;
    let reductions = check_reductions(dir, manifest, &fields)?;

    let points = match opts.samples {
        None => (0..total).collect(),
        Some(n) => sample_points(total, n, opts.seed),
    };
    let wanted = wanted_metrics(&fields);
    let refs: Vec<Vec<Ref>> = points
        .par_iter()
        .map(|&p| references(study, p, &wanted))
        .collect();
    let sampled = Sampled {
        study,
        manifest,
        points,
        wanted,
        refs,
    };
    let reports: Vec<FieldReport> = fields
        .iter()
        .zip(&manifest.fields)
        .map(|(f, entry)| check_field(f, entry, nverts, &sampled))
        .collect();
    let passed = reports.iter().all(|f| f.passed) && reductions.iter().all(|r| r.passed);
    // A field not checkable by LP (too many torque-box vertices) has every
    // point unverified.
    let complete = reports.iter().all(|f| f.checkable && f.unverified == 0);
    Ok(VerifyReport {
        dir: dir.display().to_string(),
        backend: manifest.backend.clone(),
        samples: opts.samples,
        seed: opts.seed,
        points_total: total,
        points_checked: sampled.points.len() as u64,
        seconds: start.elapsed().as_secs_f64(),
        fields: reports,
        reductions,
        passed,
        complete,
    })
}

/// Checks that every chunk is in the journal with the bytes its run
/// recorded, then every reduction CSV against the journal and the fields.
fn check_reductions(
    dir: &Path,
    manifest: &Manifest,
    fields: &[Field],
) -> Result<Vec<ReductionReport>, VerifyError> {
    // Every chunk's bytes must still match the checksum its run recorded:
    // a flipped byte is refused here, naming its chunk, before any LP runs
    // (the LP comparison is for values a run computed wrongly).
    let expected_csv =
        crate::run::check_complete(dir).map_err(|e| VerifyError::Chunks(format!("{e:#}")))?;
    let stored: Vec<reductions::StoredField> = fields
        .iter()
        .zip(&manifest.fields)
        .map(|(f, e)| reductions::StoredField {
            metric: f.metric,
            values: &f.values,
            f32: e.dtype == "float32",
        })
        .collect();
    reductions::check(manifest, &expected_csv, &stored, |file| {
        let path = dir.join(file);
        std::fs::read_to_string(&path)
            .map_err(|cause| VerifyError::UnreadableReduction { path, cause })
    })
}

/// The metrics whose references are computed at every sampled point: those
/// of the checkable fields, and the LP `S∞` the ratio's tolerance needs.
fn wanted_metrics(fields: &[Field]) -> Vec<Metric> {
    let mut wanted: Vec<Metric> = fields
        .iter()
        .filter(|f| f.not_checkable.is_none())
        .map(|f| f.metric)
        .collect();
    // A ratio's tolerance needs the LP S∞ even without an `s_inf` field.
    if wanted
        .iter()
        .any(|m| m.def().tolerance() == TolRule::RatioOfSInf)
        && !wanted.contains(&Metric::S_INF)
    {
        wanted.push(Metric::S_INF);
    }
    wanted
}

/// The sampled points (flat indices) and, per point, the references of the
/// `wanted` metrics, in that order.
struct Sampled<'a> {
    study: &'a Study,
    manifest: &'a Manifest,
    points: Vec<u64>,
    wanted: Vec<Metric>,
    refs: Vec<Vec<Ref>>,
}

/// The check of one field (stored as `entry`) at the sampled points.
fn check_field(f: &Field, entry: &FieldEntry, nverts: usize, s: &Sampled) -> FieldReport {
    let mut rep = compare::describe(f, entry, nverts);
    if !rep.checkable {
        return rep;
    }
    let min_fy_of = |flat: u64| -> f64 {
        point_inputs(s.study, flat)
            .map(|p| {
                p.f_max
                    .iter()
                    .zip(&p.f_min)
                    .map(|(hi, lo)| hi - lo)
                    .fold(f64::INFINITY, f64::min)
            })
            .unwrap_or(1.0)
    };
    let wi = s
        .wanted
        .iter()
        .position(|m| *m == f.metric)
        .expect("wanted");
    let s_inf_i = s.wanted.iter().position(|m| *m == Metric::S_INF);
    compare_field(
        &mut rep,
        f.metric,
        f.tol,
        &Inputs {
            points: &s.points,
            stored: &f.values,
            reference: &|pi| &s.refs[pi][wi],
            s_inf: &|pi| s_inf_i.map(|i| &s.refs[pi][i]),
            scale: &|flat| match f.metric.def().tolerance() {
                TolRule::HalfMinYield => min_fy_of(flat) / 2.0,
                TolRule::Unit | TolRule::RatioOfSInf => 1.0,
            },
            coords: &|flat| coords(s.study, s.manifest, flat),
        },
    );
    rep
}
