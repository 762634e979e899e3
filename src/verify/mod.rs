//! `taut verify`: re-evaluates grid points of a finished result independently,
//! in f64, and compares them with the stored fields.
//!
//! The study comes from the result itself (`DIR/study.toml`, whose SHA-256 must
//! equal the manifest's `study_hash`); relative network paths resolve against
//! the directory of the manifest's `study_path`. Each sampled point is rebuilt
//! with [`crate::engine::cpu::point_inputs`] (`G`, yields, `τ`) and every field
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

pub mod reductions;

pub use crate::output::report::{Coord, FieldReport, PointReport, ReductionReport, VerifyReport};

use crate::engine::cpu::point_inputs;
use crate::lp::{self, LpOutcome};
use crate::output::{npy, Manifest};
use crate::saturation::{saturation_of, Decomposition};
use crate::study::{Metric, Study};
use anyhow::{anyhow, bail, Context, Result};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus};
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Default number of random points.
pub const DEFAULT_SAMPLES: u64 = 1000;
/// Most torque-box vertices (LPs per point) `worst_case`/`alpha` are checked with.
pub const MAX_VERTICES: usize = 4096;
/// Below this LP `S∞` the ratio `S₂/S∞` is not checked (ill-conditioned).
pub const RATIO_MIN_S_INF: f64 = 1e-6;
/// Relative singular-value cut-off of the independent pseudo-inverse
/// (the engine's rank tolerance, `saturation::decomp::RANK_RTOL`).
const PINV_RTOL: f64 = crate::saturation::decomp::RANK_RTOL;

/// Which points to check.
#[derive(Clone, Debug)]
pub struct VerifyOptions {
    /// Random points to check; `None` checks every point.
    pub samples: Option<u64>,
    pub seed: u64,
}

/// The tolerance a stored value must meet: `rel·max(scale, |ref|) + rounding·|ref|`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Tolerance {
    pub rel: f64,
    pub rounding: f64,
}

impl Tolerance {
    /// The tolerance for a field made by `backend` and stored as `dtype`
    /// (`float32`/`float64`).
    pub fn for_field(backend: &str, dtype: &str) -> Tolerance {
        let f32_storage = dtype != "float64";
        let rounding = if f32_storage {
            f32::EPSILON as f64
        } else {
            0.0
        };
        if backend == "cpu" {
            Tolerance {
                rel: if f32_storage { 1e-6 } else { 1e-7 },
                rounding,
            }
        } else {
            // gpu (f32 arithmetic), merged `cpu+gpu`, or unknown: the loosest.
            Tolerance {
                rel: 1e-4,
                rounding,
            }
        }
    }

    pub fn at(&self, reference: f64, scale: f64) -> f64 {
        self.rel * scale.max(reference.abs()) + self.rounding * reference.abs()
    }

    pub fn describe(&self, scale: &str) -> String {
        if self.rounding > 0.0 {
            format!(
                "{:.0e}·max({scale}, |ref|) + {:.2e}·|ref| (float32 rounding)",
                self.rel, self.rounding
            )
        } else {
            format!("{:.0e}·max({scale}, |ref|)", self.rel)
        }
    }
}

/// A result directory, loaded and checked for `verify`.
pub struct LoadedResult {
    pub dir: PathBuf,
    pub manifest: Manifest,
    pub study: Study,
}

/// Reads `DIR/manifest.json` and the study it was made from, with clear
/// errors for directories that are not (finished) taut results.
pub fn load_result(dir: &Path) -> Result<LoadedResult> {
    if !dir.is_dir() {
        bail!("{} is not a directory", dir.display());
    }
    let mpath = dir.join("manifest.json");
    if !mpath.exists() {
        if dir.join("plan.json").exists() {
            bail!(
                "{} holds an unfinished taut run (plan.json but no manifest.json): finish it with `taut run --resume`, or join shards with `taut merge`",
                dir.display()
            );
        }
        bail!(
            "{} is not a taut result: no manifest.json (a finished `taut run --out DIR` writes one)",
            dir.display()
        );
    }
    let text =
        std::fs::read_to_string(&mpath).with_context(|| format!("reading {}", mpath.display()))?;
    let manifest: Manifest = serde_json::from_str(&text).with_context(|| {
        format!(
            "{} is not a taut manifest (made by another program or version?)",
            mpath.display()
        )
    })?;

    // The study: DIR/study.toml (the copy the run made), else the original file.
    let original = manifest.study_path.as_ref().map(PathBuf::from);
    let copy = dir.join("study.toml");
    let (src, read_from) = if copy.exists() {
        (
            std::fs::read_to_string(&copy)
                .with_context(|| format!("reading {}", copy.display()))?,
            copy.clone(),
        )
    } else if let Some(p) = original.as_ref().filter(|p| p.exists()) {
        (
            std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?,
            p.clone(),
        )
    } else {
        bail!(
            "{}: the result has no study.toml and its study file {} is missing; verify needs the study the result was made from",
            dir.display(),
            original
                .as_ref()
                .map(|p| format!("`{}`", p.display()))
                .unwrap_or_else(|| "(none recorded)".into())
        );
    };
    let hash = {
        use sha2::Digest;
        sha2::Sha256::digest(src.as_bytes())
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect::<String>()
    };
    if hash != manifest.study_hash {
        bail!(
            "{} does not match the result: its SHA-256 is {hash}, the manifest records {}",
            read_from.display(),
            manifest.study_hash
        );
    }
    // Relative network paths resolve against the original study's directory.
    let base = original.unwrap_or_else(|| copy.clone());
    let study = Study::parse(&src, Some(&base)).with_context(|| {
        let hint = if base.is_relative() && base != copy {
            format!(
                "; the manifest's study_path `{}` is relative to the directory `taut run` ran in: run verify from there",
                base.display()
            )
        } else {
            String::new()
        };
        format!(
            "loading the study of {} (network paths relative to {}{hint})",
            dir.display(),
            base.parent()
                .map(|p| p.display().to_string())
                .filter(|s| !s.is_empty())
                .unwrap_or_else(|| ".".into())
        )
    })?;
    // The network files must be the bytes the run read.
    if let Some(why) = crate::study::changed_input(&manifest.inputs, &study.inputs) {
        bail!(
            "{}: {why}; verify needs the inputs the result was made from",
            dir.display()
        );
    }
    let shape = study.shape();
    let names: Vec<&str> = study.axes.iter().map(|a| a.name.as_str()).collect();
    let mnames: Vec<&str> = manifest.axes.iter().map(|a| a.name.as_str()).collect();
    let mshape: Vec<usize> = manifest.axes.iter().map(|a| a.values.len()).collect();
    if names != mnames || shape != mshape {
        bail!(
            "{}: the manifest's axes {mnames:?} {mshape:?} differ from its study's {names:?} {shape:?}",
            dir.display()
        );
    }
    // The axis values, units and bindings are what the study says (the
    // field files carry no coordinates of their own).
    for (ma, sa) in manifest.axes.iter().zip(&study.axes) {
        let differ = |what: &str, m: String, s: String| {
            anyhow!(
                "{}: the manifest's axis `{}` has {what} {m}, its study {s}; the manifest was edited or belongs to another result",
                dir.display(),
                ma.name
            )
        };
        if let Some(i) =
            (0..ma.values.len()).find(|&i| ma.values[i].to_bits() != sa.values[i].to_bits())
        {
            return Err(differ(
                &format!("value [{i}] ="),
                format!("{}", ma.values[i]),
                format!("{}", sa.values[i]),
            ));
        }
        if ma.unit != sa.unit {
            return Err(differ(
                "unit",
                format!("`{}`", ma.unit),
                format!("`{}`", sa.unit),
            ));
        }
        if ma.bind != sa.bind {
            return Err(differ(
                "binding",
                format!("`{}`", ma.bind),
                format!("`{}`", sa.bind),
            ));
        }
    }
    let names: Vec<String> = study
        .networks
        .iter()
        .map(|n| n.name().to_string())
        .collect();
    if manifest.networks != names {
        bail!(
            "{}: the manifest names networks {:?}, its study {names:?}",
            dir.display(),
            manifest.networks
        );
    }
    Ok(LoadedResult {
        dir: dir.to_path_buf(),
        manifest,
        study,
    })
}

/// SplitMix64: a small deterministic generator (the same points for the
/// same seed on every machine).
struct SplitMix(u64);

impl SplitMix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `0..n` (n > 0), without modulo bias.
    fn below(&mut self, n: u64) -> u64 {
        let zone = u64::MAX - u64::MAX % n;
        loop {
            let v = self.next();
            if v < zone {
                return v % n;
            }
        }
    }
}

/// `count` distinct points of `0..total`, sorted (all of them when `count ≥ total`).
pub fn sample_points(total: u64, count: u64, seed: u64) -> Vec<u64> {
    if count >= total {
        return (0..total).collect();
    }
    let mut rng = SplitMix(seed);
    // Floyd's algorithm: exactly `count` distinct values.
    let mut set = std::collections::BTreeSet::new();
    for j in total - count..total {
        let t = rng.below(j + 1);
        if !set.insert(t) {
            set.insert(j);
        }
    }
    set.into_iter().collect()
}

/// A reference value of one metric at one point.
#[derive(Clone, Debug, PartialEq)]
enum Ref {
    Value(f64),
    Infeasible,
    /// The LP could not solve it (Clarabel's status).
    Failed(String),
    /// Not compared, with the reason.
    Skipped,
}

/// `G⁺` without any SVD (independent of the engine's Jacobi SVD; nalgebra's
/// bidiagonal SVD is not used because it is wrong on rank-deficient matrices):
/// column-pivoted Householder QR `G P = Q R`, rank `r` from `|R_ii| > tol·|R_00|`,
/// so `G = Q_r B` with `B = R_r Pᵀ` of full row rank and
/// `G⁺ = Bᵀ (B Bᵀ)⁻¹ Q_rᵀ` (Cholesky of the r × r matrix `B Bᵀ`).
fn independent_pinv(g: &DMatrix<f64>) -> Result<DMatrix<f64>, String> {
    let (n, m) = g.shape();
    let qr = g.clone().col_piv_qr();
    let q = qr.q();
    let r = qr.r();
    let k = n.min(m);
    let r00 = if k > 0 { r[(0, 0)].abs() } else { 0.0 };
    let rank = (0..k)
        .filter(|&i| r00 > 0.0 && r[(i, i)].abs() > PINV_RTOL * r00)
        .count();
    if rank == 0 {
        return Ok(DMatrix::zeros(m, n));
    }
    // B = R_r Pᵀ: undo the column permutation on the first r rows of R.
    let mut b = r.rows(0, rank).into_owned();
    qr.p().inv_permute_columns(&mut b);
    let bbt = &b * b.transpose();
    let chol = bbt
        .cholesky()
        .ok_or_else(|| "B Bᵀ is not positive definite (rank decision failed)".to_string())?;
    let qr_t = q.columns(0, rank).transpose();
    Ok(b.transpose() * chol.solve(&qr_t))
}

/// `S₂ = S(t₂)`, `t₂ = t_d + G⁺(τ − G t_d)`, and the §4 bound `k₁ + k₂‖τ‖∞`.
fn ls_and_bound(g: &DMatrix<f64>, fy: &[f64], tau: &[f64]) -> Result<(f64, f64), String> {
    let m = fy.len();
    let pinv = independent_pinv(g)?;
    let td = DVector::from_iterator(m, fy.iter().map(|f| f / 2.0));
    let tau_v = DVector::from_column_slice(tau);
    let t2 = &td + &pinv * (&tau_v - g * &td);
    let s_ls = saturation_of(t2.as_slice(), fy);
    let dpinv = DMatrix::from_fn(m, g.nrows(), |i, k| 2.0 / fy[i] * pinv[(i, k)]);
    let k1 = (&dpinv * (g * &td)).amax();
    let k2 = (0..m)
        .map(|i| dpinv.row(i).iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let tinf = tau.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    Ok((s_ls, k1 + k2 * tinf))
}

fn lp_ref(o: LpOutcome) -> Ref {
    match o {
        LpOutcome::Solved { s_inf, .. } => Ref::Value(s_inf),
        LpOutcome::Infeasible(_) => Ref::Infeasible,
        LpOutcome::Failed(s) => Ref::Failed(s),
    }
}

/// `α_v = sup{α ≥ 0 : ∃λ, 0 ≤ α p + G⊥λ ≤ f_y}`, `p = G⁺τ_v`: the largest
/// scale of the torque `τ_v` some admissible-or-boundary tension produces
/// (`S∞(ατ_v) ≤ 1` ⇔ `0 ≤ t ≤ f_y`). `+∞` when Clarabel certifies it unbounded.
fn alpha_lp(p: &DVector<f64>, null: &DMatrix<f64>, fy: &[f64]) -> Result<f64, String> {
    let (m, k) = null.shape();
    let nv = k + 1;
    // Rows of A x + s = b, s ≥ 0, x = (λ, α):
    //   −(G⊥λ + αp)_i ≤ 0,   (G⊥λ + αp)_i ≤ f_y,i,   −α ≤ 0.
    let mut dense = vec![vec![0.0; nv]; 2 * m + 1];
    let mut rhs = vec![0.0; 2 * m + 1];
    for i in 0..m {
        for j in 0..k {
            dense[i][j] = -null[(i, j)];
            dense[m + i][j] = null[(i, j)];
        }
        dense[i][k] = -p[i];
        dense[m + i][k] = p[i];
        rhs[m + i] = fy[i];
    }
    dense[2 * m][k] = -1.0;
    let a = CscMatrix::from(&dense);
    let pm = CscMatrix::<f64>::zeros((nv, nv));
    let mut q = vec![0.0; nv];
    q[k] = -1.0;
    let cones = [NonnegativeConeT(2 * m + 1)];
    let mut solver = DefaultSolver::new(&pm, &q, &a, &rhs, &cones, lp::settings())
        .map_err(|e| format!("{e:?}"))?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => Ok(solver.solution.x[k].max(0.0)),
        SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => Ok(f64::INFINITY),
        other => Err(format!("alpha LP: {other:?}")),
    }
}

/// The torque-box vertices around `tau` (only the components whose half-width
/// is not 0 vary).
fn box_vertices(study: &Study, tau: &[f64]) -> Vec<Vec<f64>> {
    let b = study
        .torque_box
        .as_ref()
        .expect("validated: metric needs a box");
    let center: Vec<f64> = tau.iter().zip(&b.center).map(|(t, c)| t + c).collect();
    let free: Vec<usize> = (0..study.n).filter(|&i| b.half[i] != 0.0).collect();
    (0..1usize << free.len())
        .map(|mask| {
            let mut v = center.clone();
            for (bit, &i) in free.iter().enumerate() {
                v[i] += if mask >> bit & 1 == 1 {
                    b.half[i]
                } else {
                    -b.half[i]
                };
            }
            v
        })
        .collect()
}

fn vertex_count(study: &Study) -> usize {
    study
        .torque_box
        .as_ref()
        .map(|b| b.half.iter().filter(|h| **h != 0.0).count())
        .map(|k| if k >= 32 { usize::MAX } else { 1usize << k })
        .unwrap_or(1)
}

/// References of the `wanted` metrics at one point.
fn references(study: &Study, flat: u64, wanted: &[Metric]) -> Vec<Ref> {
    let (g, fy, tau) = match point_inputs(study, flat) {
        Ok(x) => x,
        Err(_) => return vec![Ref::Infeasible; wanted.len()],
    };
    let needs = |m: Metric| wanted.contains(&m);
    let s_inf = (needs(Metric::SInf) || needs(Metric::Margin) || needs(Metric::Ratio))
        .then(|| lp_ref(lp::s_inf(&g, &fy, &tau)));
    let dec = Decomposition::new(&g);
    let mean_fy = fy.iter().sum::<f64>() / fy.len() as f64;
    let own_in_range = dec.in_range(&DVector::from_column_slice(&tau), mean_fy);
    let ls = (needs(Metric::SLs) || needs(Metric::Ratio) || needs(Metric::BoundLs)).then(|| {
        if own_in_range {
            ls_and_bound(&g, &fy, &tau)
        } else {
            Err(String::new())
        }
    });
    let ls_ref = |pick: fn(&(f64, f64)) -> f64| match &ls {
        Some(Ok(v)) => Ref::Value(pick(v)),
        Some(Err(e)) if e.is_empty() => Ref::Infeasible,
        Some(Err(e)) => Ref::Failed(format!("pseudo-inverse: {e}")),
        None => unreachable!("computed when needed"),
    };
    let min_fy = fy.iter().copied().fold(f64::INFINITY, f64::min);
    wanted
        .iter()
        .map(|m| match m {
            Metric::SInf => s_inf.clone().expect("computed"),
            Metric::SLs => ls_ref(|v| v.0),
            Metric::BoundLs => ls_ref(|v| v.1),
            Metric::Margin => match s_inf.clone().expect("computed") {
                Ref::Value(s) => Ref::Value((1.0 - s) * min_fy / 2.0),
                other => other,
            },
            Metric::Ratio => match (s_inf.clone().expect("computed"), ls_ref(|v| v.0)) {
                (Ref::Value(a), Ref::Value(_)) if a < RATIO_MIN_S_INF => Ref::Skipped,
                (Ref::Value(a), Ref::Value(b)) => Ref::Value(b / a),
                (Ref::Failed(e), _) | (_, Ref::Failed(e)) => Ref::Failed(e),
                _ => Ref::Infeasible,
            },
            Metric::WorstCase | Metric::Alpha if !own_in_range => Ref::Infeasible,
            Metric::WorstCase => {
                let mut worst = 0.0f64;
                for v in box_vertices(study, &tau) {
                    match lp_ref(lp::s_inf(&g, &fy, &v)) {
                        Ref::Value(s) => worst = worst.max(s),
                        other => return other,
                    }
                }
                Ref::Value(worst)
            }
            Metric::Alpha => alpha_ref(study, &g, &fy, &tau, &dec),
        })
        .collect()
}

fn alpha_ref(study: &Study, g: &DMatrix<f64>, fy: &[f64], tau: &[f64], dec: &Decomposition) -> Ref {
    let mean_fy = fy.iter().sum::<f64>() / fy.len() as f64;
    let verts = box_vertices(study, tau);
    // A box leaving range(G) cannot be sustained at any scale > 0: α* = 0.
    if verts
        .iter()
        .any(|v| !dec.in_range(&DVector::from_column_slice(v), mean_fy))
    {
        return Ref::Value(0.0);
    }
    // Zero torque already saturated (no strictly admissible prestress): α* = 0.
    match lp_ref(lp::s_inf(g, fy, &vec![0.0; study.n])) {
        Ref::Value(s0) if s0 >= 1.0 - 1e-9 => return Ref::Value(0.0),
        Ref::Value(_) => {}
        other => return other,
    }
    let mut a = f64::INFINITY;
    for v in verts {
        let p = &dec.pinv * DVector::from_column_slice(&v);
        match alpha_lp(&p, &dec.null, fy) {
            Ok(av) => a = a.min(av),
            Err(e) => return Ref::Failed(e),
        }
    }
    Ref::Value(a)
}

fn fmt_value(v: f64) -> String {
    if v.is_nan() {
        "infeasible".into()
    } else {
        format!("{v:.9}")
    }
}

fn coords(study: &Study, m: &Manifest, flat: u64) -> Vec<Coord> {
    let mut r = flat;
    let mut idx = vec![0usize; study.axes.len()];
    for k in (0..study.axes.len()).rev() {
        let len = study.axes[k].len() as u64;
        idx[k] = (r % len) as usize;
        r /= len;
    }
    study
        .axes
        .iter()
        .zip(&idx)
        .enumerate()
        .map(|(a, (ax, &i))| Coord {
            axis: ax.name.clone(),
            index: i,
            value: m.axes[a]
                .labels
                .as_ref()
                .and_then(|l| l.get(i).cloned())
                .unwrap_or_else(|| format!("{}", ax.values[i])),
            unit: ax.unit.clone(),
        })
        .collect()
}

/// Verifies the result in `dir`.
pub fn verify_dir(dir: &Path, opts: &VerifyOptions) -> Result<VerifyReport> {
    let start = std::time::Instant::now();
    let r = load_result(dir)?;
    let (study, manifest) = (&r.study, &r.manifest);
    if manifest.fields.is_empty() {
        bail!(
            "{} has no dense fields (`fields = []`): there is nothing to verify",
            dir.display()
        );
    }
    let total = study.points();
    if total != manifest.points {
        bail!(
            "{}: the manifest counts {} points, its study {total}",
            dir.display(),
            manifest.points
        );
    }
    if opts.samples == Some(0) {
        bail!("--samples must be ≥ 1");
    }

    // Read every field and decide how it is checked.
    struct Field {
        metric: Metric,
        values: Vec<f64>,
        tol: Tolerance,
        checkable: Option<String>,
    }
    let nverts = vertex_count(study);
    let mut fields = Vec::new();
    for f in &manifest.fields {
        let metric = Metric::parse(&f.name)
            .map_err(|e| anyhow!("{}: manifest field: {e}", dir.display()))?;
        let path = dir.join(&f.file);
        let bytes = std::fs::read(&path).map_err(|e| {
            anyhow!(
                "the manifest lists field `{}` in {}, which cannot be read ({e}); the result is incomplete or was moved",
                f.name,
                path.display()
            )
        })?;
        let (shape, values) = npy::read(&bytes).map_err(|e| anyhow!("{}: {e}", path.display()))?;
        if shape != study.shape() {
            bail!(
                "{}: shape {shape:?}, the study's grid is {:?}",
                path.display(),
                study.shape()
            );
        }
        let not_checkable = match metric {
            Metric::WorstCase | Metric::Alpha if nverts > MAX_VERTICES => Some(format!(
                "the torque box has {} vertices, more than {MAX_VERTICES} LPs per point",
                if nverts == usize::MAX {
                    "≥ 2³²".to_string()
                } else {
                    nverts.to_string()
                }
            )),
            _ => None,
        };
        fields.push(Field {
            metric,
            values,
            tol: Tolerance::for_field(&manifest.backend, &f.dtype),
            checkable: not_checkable,
        });
    }
    // Every chunk's bytes must still match the checksum its run recorded:
    // a flipped byte is refused here, naming its chunk, before any LP runs
    // (the LP comparison below is for values a run computed wrongly).
    let expected_csv = crate::run::check_complete(dir)?;
    let stored: Vec<reductions::StoredField> = fields
        .iter()
        .zip(&manifest.fields)
        .map(|(f, e)| reductions::StoredField {
            metric: f.metric,
            values: &f.values,
            f32: e.dtype == "float32",
        })
        .collect();
    let reduction_reports = reductions::check(manifest, &expected_csv, &stored, |file| {
        let path = dir.join(file);
        std::fs::read_to_string(&path).map_err(|e| {
            format!(
                "the manifest lists reduction {}, which cannot be read ({e}); the result is incomplete or was moved",
                path.display()
            )
        })
    })
    .map_err(anyhow::Error::msg)?;
    let mut wanted: Vec<Metric> = fields
        .iter()
        .filter(|f| f.checkable.is_none())
        .map(|f| f.metric)
        .collect();
    // The ratio's tolerance needs the LP S∞ even without an `s_inf` field.
    if wanted.contains(&Metric::Ratio) && !wanted.contains(&Metric::SInf) {
        wanted.push(Metric::SInf);
    }

    let points = match opts.samples {
        None => (0..total).collect(),
        Some(n) => sample_points(total, n, opts.seed),
    };
    let refs: Vec<Vec<Ref>> = points
        .par_iter()
        .map(|&p| references(study, p, &wanted))
        .collect();
    let min_fy_of = |flat: u64| -> f64 {
        point_inputs(study, flat)
            .map(|(_, fy, _)| fy.iter().copied().fold(f64::INFINITY, f64::min))
            .unwrap_or(1.0)
    };

    let mut reports = Vec::new();
    for (fi, f) in fields.iter().enumerate() {
        let entry = &manifest.fields[fi];
        let scale_name = if f.metric == Metric::Margin {
            "min f_y/2"
        } else {
            "1"
        };
        let method = match f.metric {
            Metric::SInf => "Clarabel LP S∞ (MATH.md §5), f64".to_string(),
            Metric::SLs => "S(t₂), t₂ = t_d + G⁺(τ − G t_d), G⁺ from a column-pivoted QR, f64".into(),
            Metric::Margin => "(1 − S∞_LP)·min f_y / 2, f64".into(),
            Metric::Ratio => format!("S₂_ref / S∞_LP (skipped where S∞_LP < {RATIO_MIN_S_INF:e})"),
            Metric::WorstCase => format!("max of the LP S∞ over the {nverts} torque-box vertices"),
            Metric::Alpha => format!(
                "min over the {nverts} torque-box vertices of the LP max α (0 ≤ α G⁺τ_v + G⊥λ ≤ f_y); 0 when S∞_LP(0) ≥ 1 or the box leaves range G"
            ),
            Metric::BoundLs => "k₁ + k₂‖τ‖∞ with the QR G⁺ (closed form; not an LP quantity)".into(),
        };
        let mut rep = FieldReport::new(
            entry.name.clone(),
            entry.file.clone(),
            match &f.checkable {
                Some(why) => format!("not checkable by LP: {why}"),
                None => method,
            },
            f.checkable.is_none(),
            if f.metric == Metric::Ratio {
                format!(
                    "propagated from S₂ and S∞: (tol(S₂) + r·tol(S∞))/S∞ + rounding·r, tol(S) = {}",
                    f.tol.describe("1")
                )
            } else {
                f.tol.describe(scale_name)
            },
        );
        if !rep.checkable {
            reports.push(rep);
            continue;
        }
        let wi = wanted.iter().position(|m| *m == f.metric).expect("wanted");
        let s_inf_i = wanted.iter().position(|m| *m == Metric::SInf);
        compare_field(
            &mut rep,
            f.metric,
            f.tol,
            &Inputs {
                points: &points,
                stored: &f.values,
                reference: &|pi| &refs[pi][wi],
                s_inf: &|pi| s_inf_i.map(|i| &refs[pi][i]),
                scale: &|flat| {
                    if f.metric == Metric::Margin {
                        min_fy_of(flat) / 2.0
                    } else {
                        1.0
                    }
                },
                coords: &|flat| coords(study, manifest, flat),
            },
        );
        reports.push(rep);
    }
    let passed = reports.iter().all(|f| f.passed) && reduction_reports.iter().all(|r| r.passed);
    // A field not checkable by LP (too many torque-box vertices) has every
    // point unverified.
    let complete = reports.iter().all(|f| f.checkable && f.unverified == 0);
    Ok(VerifyReport {
        dir: dir.display().to_string(),
        backend: manifest.backend.clone(),
        samples: opts.samples,
        seed: opts.seed,
        points_total: total,
        points_checked: points.len() as u64,
        seconds: start.elapsed().as_secs_f64(),
        fields: reports,
        reductions: reduction_reports,
        passed,
        complete,
    })
}

/// What [`compare_field`] compares: the sampled points (flat indices), the
/// stored field, and per sample index the reference (and the LP `S∞`, for the
/// ratio's tolerance); per flat index the tolerance scale and the coordinates.
struct Inputs<'a> {
    points: &'a [u64],
    stored: &'a [f64],
    reference: &'a (dyn Fn(usize) -> &'a Ref + Sync),
    s_inf: &'a (dyn Fn(usize) -> Option<&'a Ref> + Sync),
    scale: &'a (dyn Fn(u64) -> f64 + Sync),
    coords: &'a (dyn Fn(u64) -> Vec<Coord> + Sync),
}

/// Compares one field with its references into `rep`.
fn compare_field(rep: &mut FieldReport, metric: Metric, tolerance: Tolerance, inp: &Inputs) {
    let mut worst_key = -1.0f64;
    for (pi, &flat) in inp.points.iter().enumerate() {
        rep.points += 1;
        let stored = inp.stored[flat as usize];
        let reference = (inp.reference)(pi);
        let point = |err: Option<f64>, tol: Option<f64>, reference: String| PointReport {
            flat,
            coords: (inp.coords)(flat),
            stored: fmt_value(stored),
            reference,
            error: err,
            tolerance: tol,
        };
        match reference {
            Ref::Failed(why) => {
                rep.unverified += 1;
                if rep.unverified_points.len() < 5 {
                    rep.unverified_points.push(format!(
                        "{}: {why}",
                        point(None, None, String::new()).place()
                    ));
                }
            }
            Ref::Skipped => rep.skipped += 1,
            Ref::Infeasible if stored.is_nan() => rep.both_infeasible += 1,
            Ref::Infeasible => {
                rep.mask_disagreements += 1;
                let p = point(None, None, "infeasible".into());
                if worst_key < f64::INFINITY {
                    worst_key = f64::INFINITY;
                    rep.worst = Some(p.clone());
                }
                if rep.failures.len() < 10 {
                    rep.failures.push(p);
                }
            }
            Ref::Value(v) if stored.is_nan() => {
                rep.mask_disagreements += 1;
                let p = point(None, None, fmt_value(*v));
                if worst_key < f64::INFINITY {
                    worst_key = f64::INFINITY;
                    rep.worst = Some(p.clone());
                }
                if rep.failures.len() < 10 {
                    rep.failures.push(p);
                }
            }
            Ref::Value(v) => {
                rep.compared += 1;
                let v = *v;
                let scale = (inp.scale)(flat);
                let err = if stored == v {
                    0.0 // equal infinities included
                } else {
                    (stored - v).abs()
                };
                let tol = if metric == Metric::Ratio {
                    // The ratio's references always include the LP S∞.
                    let sref = match (inp.s_inf)(pi) {
                        Some(Ref::Value(s)) => *s,
                        _ => f64::NAN,
                    };
                    let s2 = v * sref;
                    (tolerance.at(s2, 1.0) + v * tolerance.at(sref, 1.0)) / sref
                        + tolerance.rounding * v.abs()
                } else {
                    tolerance.at(v, scale)
                };
                let rel = err / scale.max(v.abs());
                rep.max_abs_error = rep.max_abs_error.max(err);
                rep.max_rel_error =
                    rep.max_rel_error
                        .max(if rel.is_nan() { f64::INFINITY } else { rel });
                let key = if err == 0.0 { 0.0 } else { err / tol };
                let key = if key.is_nan() { f64::INFINITY } else { key };
                rep.max_error_over_tolerance = rep.max_error_over_tolerance.max(key);
                let over = key > 1.0;
                if key > worst_key || rep.worst.is_none() {
                    worst_key = key;
                    rep.worst = Some(point(Some(err), Some(tol), fmt_value(v)));
                }
                if over {
                    rep.over_tolerance += 1;
                    if rep.failures.len() < 10 {
                        rep.failures.push(point(Some(err), Some(tol), fmt_value(v)));
                    }
                }
            }
        }
    }
    rep.passed = rep.mask_disagreements == 0 && rep.over_tolerance == 0;
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The QR pseudo-inverse satisfies the four Moore–Penrose conditions on
    /// rank-deficient products, wide and tall (where nalgebra's SVD fails).
    #[test]
    fn independent_pinv_is_the_moore_penrose_inverse() {
        let mut rnd = crate::util::test_rng(11u64);
        for trial in 0..200 {
            let (n, m, k) = (1 + trial % 5, 1 + trial % 9, 1 + trial % 4);
            let a = DMatrix::from_fn(n, k, |_, _| rnd());
            let b = DMatrix::from_fn(k, m, |_, _| rnd());
            let g = a * b;
            let p = independent_pinv(&g).unwrap();
            assert!((&g * &p * &g - &g).amax() < 1e-10, "GPG = G, trial {trial}");
            assert!(
                (&p * &g * &p - &p).amax() < 1e-8 * (1.0 + p.amax()),
                "PGP = P, trial {trial}"
            );
            let gp = &g * &p;
            let pg = &p * &g;
            assert!(
                (&gp - gp.transpose()).amax() < 1e-9,
                "GP symmetric, trial {trial}"
            );
            assert!(
                (&pg - pg.transpose()).amax() < 1e-9,
                "PG symmetric, trial {trial}"
            );
        }
    }

    #[test]
    fn samples_are_distinct_sorted_and_reproducible() {
        let a = sample_points(1000, 100, 7);
        assert_eq!(a.len(), 100);
        assert!(a.windows(2).all(|w| w[0] < w[1]));
        assert!(a.iter().all(|&p| p < 1000));
        assert_eq!(a, sample_points(1000, 100, 7));
        assert_ne!(a, sample_points(1000, 100, 8));
        assert_eq!(sample_points(5, 10, 1), vec![0, 1, 2, 3, 4]);
    }

    #[test]
    fn tolerances_follow_backend_and_dtype() {
        let c32 = Tolerance::for_field("cpu", "float32");
        assert_eq!(c32.rel, 1e-6);
        assert!((c32.at(2.0, 1.0) - (2e-6 + 2.0 * f32::EPSILON as f64)).abs() < 1e-18);
        assert!((Tolerance::for_field("cpu", "float64").at(0.5, 1.0) - 1e-7).abs() < 1e-20);
        assert!((Tolerance::for_field("gpu", "float64").at(3.0, 1.0) - 3e-4).abs() < 1e-18);
        assert_eq!(Tolerance::for_field("cpu+gpu", "float64").rel, 1e-4);
    }

    fn blank(metric: Metric) -> FieldReport {
        FieldReport::new(
            metric.name().into(),
            String::new(),
            String::new(),
            true,
            String::new(),
        )
    }

    #[test]
    fn lp_failures_are_unverified_never_agreement() {
        let refs = [
            Ref::Value(0.5),
            Ref::Failed("MaxIterations".into()),
            Ref::Infeasible,
            Ref::Skipped,
        ];
        let stored = [0.5, 0.25, f64::NAN, 7.0];
        let points = [0u64, 1, 2, 3];
        let mut rep = blank(Metric::SInf);
        compare_field(
            &mut rep,
            Metric::SInf,
            Tolerance::for_field("cpu", "float64"),
            &Inputs {
                points: &points,
                stored: &stored,
                reference: &|i| &refs[i],
                s_inf: &|i| Some(&refs[i]),
                scale: &|_| 1.0,
                coords: &|_| Vec::new(),
            },
        );
        assert_eq!(
            (
                rep.points,
                rep.compared,
                rep.unverified,
                rep.both_infeasible,
                rep.skipped
            ),
            (4, 1, 1, 1, 1)
        );
        assert!(rep.passed, "no disagreement among the verified points");
        assert_eq!(rep.unverified_points.len(), 1);
        assert!(rep.unverified_points[0].contains("MaxIterations"));
        let report = VerifyReport {
            dir: "d".into(),
            backend: "cpu".into(),
            samples: Some(4),
            seed: 1,
            points_total: 4,
            points_checked: 4,
            seconds: 0.0,
            passed: true,
            complete: rep.unverified == 0,
            fields: vec![rep],
            reductions: Vec::new(),
        };
        assert_eq!(report.exit_code(), 3, "unverified points do not pass");
        assert!(report.render().contains("INCOMPLETE"));
    }

    #[test]
    fn infinite_errors_survive_a_json_round_trip() {
        let refs = [Ref::Value(0.5)];
        let stored = [f64::INFINITY];
        let mut rep = blank(Metric::Alpha);
        compare_field(
            &mut rep,
            Metric::Alpha,
            Tolerance::for_field("gpu", "float32"),
            &Inputs {
                points: &[0],
                stored: &stored,
                reference: &|i| &refs[i],
                s_inf: &|_| None,
                scale: &|_| 1.0,
                coords: &|_| Vec::new(),
            },
        );
        assert!(!rep.passed);
        assert_eq!(rep.max_abs_error, f64::INFINITY);
        let text = serde_json::to_string(&rep).unwrap();
        let back: FieldReport = serde_json::from_str(&text).unwrap();
        assert_eq!(back.max_abs_error, f64::INFINITY);
        assert_eq!(back.worst.unwrap().error, Some(f64::INFINITY));
    }

    #[test]
    fn alpha_lp_matches_the_facet_alpha() {
        let g = DMatrix::from_row_slice(2, 4, &[1.0, -0.5, 0.2, -0.7, 0.3, 1.0, -1.0, 0.1]);
        let fy = [100.0; 4];
        let p = crate::saturation::Prepared::new(&g, &fy);
        let dec = Decomposition::new(&g);
        let (c, h) = ([5.0, -3.0], [10.0, 4.0]);
        let mut a = f64::INFINITY;
        for v in 0..4 {
            let t = [
                c[0] + if v & 1 == 0 { -h[0] } else { h[0] },
                c[1] + if v & 2 == 0 { -h[1] } else { h[1] },
            ];
            let pv = &dec.pinv * DVector::from_column_slice(&t);
            a = a.min(alpha_lp(&pv, &dec.null, &fy).unwrap());
        }
        let exact = p.alpha(&c, &h);
        assert!((a - exact).abs() < 1e-8 * exact.max(1.0), "{a} vs {exact}");
    }

    #[test]
    fn independent_ls_matches_the_engine() {
        let g = DMatrix::from_row_slice(2, 3, &[1.0, -0.5, 0.2, 0.3, 1.0, -1.0]);
        let fy = [100.0, 80.0, 120.0];
        let p = crate::saturation::Prepared::new(&g, &fy);
        for tau in [[0.0, 0.0], [10.0, -5.0], [-30.0, 20.0]] {
            let (s2, bound) = ls_and_bound(&g, &fy, &tau).unwrap();
            assert!((s2 - p.s_ls(&tau).unwrap()).abs() < 1e-12);
            assert!((bound - p.ls_bound(&tau)).abs() < 1e-12);
        }
    }
}
