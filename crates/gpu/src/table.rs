//! The geometry table: what pass 1 computes once per geometry and pass 2
//! reads for every torque of it (MATH.md §4.4).
//!
//! A *geometry* is one grid point of the non-torque axes (network,
//! configuration, parameters). The torque axes are the trailing internal
//! axes ([`Study::internal_order`]), so the `T = Π (torque axis lengths)`
//! points of geometry `g` are the internal indices `g·T .. (g+1)·T`, and a
//! point's torque is `τ = τ_b + Σ_a v_a d_a` (`τ_b` from the geometry's own
//! bindings and `tau`, `d_a` the direction torque axis `a` moves it in, `v_a`
//! its value). Every quantity pass 2 needs is affine in the `v_a`, so the
//! table stores it as `(value at v = 0, slope per torque axis)`:
//!
//! - facet `F` (normal `c̃` scaled by `1/h`, offset `o`): `A = c̃ᵀτ_b − o`,
//!   `D_a = c̃ᵀd_a`; with a torque box also `C = c̃ᵀc_box`, `O = o`,
//!   `W = |c̃|ᵀh_box`. Then `S∞ = max_F |A + Σ v_a D_a|` (one multiply-add per
//!   facet and torque axis), and the worst case and `α*` follow per facet;
//! - tendon `i` of the least-squares map `D t₂ − e = ls_offset + ls_matrix·τ`:
//!   `a_i = ls_offset_i + row_iᵀτ_b`, `b_ia = row_iᵀd_a`, so
//!   `S₂ = max_i |a_i + Σ v_a b_ia|`;
//! - the head: a flag (0: evaluated here; 1: the host evaluates every point of
//!   this geometry in f64), the facet count, `min f_y`, the §4 bound
//!   constants `k₁`, `k₂`, then `τ_b` and the `d_a` for the bound's `‖τ‖∞`.
//!
//! One record per geometry, [`TableLayout::stride`] f32 words. Pass 1 runs on
//! the device for the planar networks the kernel models
//! (`shaders/geometry.wgsl`), and here in f64 for every other network
//! ([`cpu_records`]: 3-D bars, `n > 4`, `m > 16`, mass or centre-of-mass
//! parameters, numbers beyond the kernel's f32 range), from the reference's
//! own [`Prepared`]: its facets, or for the exchange solver's geometries
//! the dual facets of its nullspace form ([`NullspaceForm::facets`]).
//!
//! [`NullspaceForm::facets`]: taut_core::saturation::NullspaceForm::facets

use bytemuck::{Pod, Zeroable};
use rayon::prelude::*;
use taut_core::engine::point::{geometry_torque, prepare_point};
use taut_core::engine::Odometer;
use taut_core::saturation::{binomial, Facets, Prepared};
use taut_core::study::{AxisClass, Study};

/// Word offsets of the record head (`T_FLAG` … in both shaders).
pub const T_FLAG: u32 = 0;
pub const T_NF: u32 = 1;
pub const T_FY_MIN: u32 = 2;
pub const T_K1: u32 = 3;
pub const T_K2: u32 = 4;
/// Words of the head (`T_HEAD`); `τ_b` starts here.
pub const T_HEAD: u32 = 8;
/// Flag of a geometry the host evaluates (`FLAG_HOST`).
pub const FLAG_HOST: f32 = 1.0;
/// Largest magnitude of a table entry computed on the host; beyond it the
/// geometry goes to the host path (f32 products would overflow).
const MAX_ENTRY: f64 = 1e30;
/// Most facets per geometry a table holds (beyond it: the CPU engine).
pub const MAX_FACETS: f64 = (1u64 << 26) as f64;

/// Where each part of a geometry's record lives (words), the same for
/// every geometry of a study. WGSL twin: `struct Layout` of both shaders.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct TableLayout {
    /// Words per geometry.
    pub stride: u32,
    /// Torque axes (trailing internal axes).
    pub nt: u32,
    /// Coordinates.
    pub n: u32,
    /// Least-squares rows: `m_max` rows of `1 + nt` words, at `ls_at`.
    pub m_max: u32,
    pub ls_at: u32,
    /// Facet rows: up to `f_max` rows of `facet_row` words, at `facet_at`.
    pub facet_at: u32,
    pub facet_row: u32,
    /// 1 when a torque box is stored (`C, O, W` after the slopes).
    pub boxed: u32,
}

impl TableLayout {
    /// The layout of `study`'s records, or why no table can hold them.
    pub fn of(study: &Study) -> Result<TableLayout, String> {
        let order = study.internal_order();
        let nt = order
            .iter()
            .filter(|&&a| study.axes[a].class == AxisClass::Torque)
            .count();
        let n = study.n;
        let m_max = study.networks.iter().map(|net| net.m()).max().unwrap_or(0);
        let mut f_max = 0.0f64;
        for net in &study.networks {
            // rank n (anything less goes to the host): C(m, n−1) facets at most
            let f = binomial(net.m(), n.saturating_sub(1));
            if f > MAX_FACETS {
                return Err(format!(
                    "network `{}` has C({}, {}) = {f:.3e} facets per geometry (a GPU table holds ≤ {MAX_FACETS:.3e})",
                    net.name(),
                    net.m(),
                    n - 1
                ));
            }
            f_max = f_max.max(f);
        }
        let boxed = study.evaluated().iter().any(|m| m.needs().torque_box);
        let facet_row = 1 + nt + if boxed { 3 } else { 0 };
        let ls_at = T_HEAD as usize + n * (1 + nt);
        let facet_at = ls_at + m_max * (1 + nt);
        let stride = facet_at as f64 + f_max * facet_row as f64;
        if stride > (u32::MAX / 4) as f64 {
            return Err(format!(
                "a geometry's table has {stride:.3e} words (more than a GPU buffer can address)"
            ));
        }
        Ok(TableLayout {
            stride: stride as u32,
            nt: nt as u32,
            n: n as u32,
            m_max: m_max as u32,
            ls_at: ls_at as u32,
            facet_at: facet_at as u32,
            facet_row: facet_row as u32,
            boxed: u32::from(boxed),
        })
    }

    /// Bytes of one geometry's record.
    pub fn bytes(&self) -> u64 {
        4 * self.stride as u64
    }

    /// Facet rows a record has room for.
    pub fn facet_rows(&self) -> u64 {
        ((self.stride - self.facet_at) / self.facet_row.max(1)) as u64
    }

    /// The most loop iterations `points.wgsl`'s `eval_point` runs for one
    /// point of this layout: the torque digits (`nt`), then per facet row,
    /// least-squares row and coordinate one pass of the outer loop and `nt`
    /// of the inner one. What a software adapter's loop budget
    /// ([`crate::SOFTWARE_LOOP_BUDGET`]) is checked against.
    pub fn point_loop_iterations(&self) -> u64 {
        let per_row = 1 + self.nt as u64;
        self.nt as u64 + (self.facet_rows() + self.m_max as u64 + self.n as u64) * per_row
    }
}

/// How much more the host may spend per point building dual-facet tables
/// than the CPU engine's exchange solver would spend evaluating the point
/// (the flop estimates of [`host_table_too_costly`]). Measured on 2 cores:
/// Plant 2 twist × load (`k = 3`, 161 torques per geometry) estimates 1.8×
/// and its tables take as long as the CPU engine's whole run (0.28 s against
/// 0.13–0.21 s; the device then adds little), while the ranking of extra
/// tendons (`k` up to 5, one point per geometry) estimates ~8000× and took
/// 87 s against 1 s.
pub const MAX_TABLE_COST_RATIO: f64 = 10.0;

/// `Some(why)` when the host would spend far more building the geometry
/// tables of `study`'s exchange-solver networks (dual facets, MATH.md §5.4:
/// `C(m, k+1)` subsets of `k + 1` cofactors of size `k` and an `n`-vector
/// each) than the CPU engine evaluating its points (a few tens of exchange
/// steps of `(m + k)(k + 1)` each: `10 (m + k)(k + 1)²` flops), by more than
/// [`MAX_TABLE_COST_RATIO`]: the GPU engine declines it.
pub fn host_table_too_costly(study: &Study) -> Option<String> {
    let t = points_per_geometry(study) as f64;
    let n = study.n;
    study.networks.iter().find_map(|net| {
        let m = net.m();
        if m <= n || taut_core::saturation::choose_method(m, n) != taut_core::saturation::Method::Chebyshev {
            return None;
        }
        let k = (m - n) as f64;
        let table = binomial(m, m - n + 1) * (k + 1.0) * (k.powi(3) / 3.0 + n as f64);
        let exchange = 10.0 * (m as f64 + k) * (k + 1.0).powi(2);
        let ratio = table / t / exchange;
        (ratio > MAX_TABLE_COST_RATIO).then(|| {
            format!(
                "network `{}`: its geometry tables (C({m}, {}) dual facets each, {} points per geometry) would cost the host ~{ratio:.0}× the CPU engine's own evaluation",
                net.name(),
                m - n + 1,
                t
            )
        })
    })
}

/// Points per geometry: the product of the torque axes' lengths.
pub fn points_per_geometry(study: &Study) -> u64 {
    study
        .axes
        .iter()
        .filter(|a| a.class == AxisClass::Torque)
        .map(|a| a.len() as u64)
        .product()
}

/// The records of geometries `first .. first + count`, computed in f64 on
/// the host (rayon over geometries) and rounded to f32.
/// WGSL twin: `main` of `shaders/geometry.wgsl` (the device's pass 1).
pub fn cpu_records(study: &Study, lay: &TableLayout, first: u64, count: u64) -> Vec<f32> {
    let stride = lay.stride as usize;
    let order = study.internal_order();
    let t = points_per_geometry(study);
    let mut out = vec![0.0f32; stride * count as usize];
    out.par_chunks_mut(stride).enumerate().for_each(|(k, rec)| {
        let od = Odometer::new(&study.axes, &order, (first + k as u64) * t);
        record(study, lay, &od, rec)
    });
    out
}

/// The record of the geometry whose first point `od` stands at, into `rec`
/// (zeros on entry).
fn record(study: &Study, lay: &TableLayout, od: &Odometer, rec: &mut [f32]) {
    let (ni, prepared, gravity) = prepare_point(study, od);
    let host = |rec: &mut [f32]| {
        rec.iter_mut().for_each(|v| *v = 0.0);
        rec[T_FLAG as usize] = FLAG_HOST;
    };
    let p = match prepared {
        Ok(p) if p.rank == p.n => p,
        // rank deficient, degenerate or an invalid model: decided in f64 by the host path
        _ => return host(rec),
    };
    let (mut tau_b, dirs) = geometry_torque(study, ni, od);
    for (t, g) in tau_b.iter_mut().zip(&gravity) {
        *t += g;
    }
    let facets = p.torque_facets();
    if facets.count() == 0 || !fill(study, lay, &p, &facets, &tau_b, &dirs, rec) {
        host(rec);
    }
}

/// Writes the record of a prepared full-rank geometry; false when an entry
/// is beyond f32's safe range.
fn fill(
    study: &Study,
    lay: &TableLayout,
    p: &Prepared,
    facets: &Facets,
    tau_b: &[f64],
    dirs: &[Vec<f64>],
    rec: &mut [f32],
) -> bool {
    let (n, nt) = (p.n, lay.nt as usize);
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let mut ok = true;
    let mut put = |rec: &mut [f32], at: usize, v: f64| {
        ok &= v.is_finite() && v.abs() <= MAX_ENTRY;
        rec[at] = v as f32;
    };
    put(rec, T_NF as usize, facets.count() as f64);
    put(rec, T_FY_MIN as usize, p.min_yield);
    let k1 = p.ls_offset.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let rows = |i: usize| &p.ls_matrix[i * n..(i + 1) * n];
    let k2 = (0..p.m)
        .map(|i| rows(i).iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    put(rec, T_K1 as usize, k1);
    put(rec, T_K2 as usize, k2);
    let head = T_HEAD as usize;
    for k in 0..n {
        put(rec, head + k, tau_b[k]);
        for (a, d) in dirs.iter().enumerate() {
            put(rec, head + n * (1 + a) + k, d[k]);
        }
    }
    for i in 0..p.m {
        let at = lay.ls_at as usize + i * (1 + nt);
        put(rec, at, p.ls_offset[i] + dot(rows(i), tau_b));
        for (a, d) in dirs.iter().enumerate() {
            put(rec, at + 1 + a, dot(rows(i), d));
        }
    }
    let bx = study.torque_box.as_ref().filter(|_| lay.boxed == 1);
    for f in 0..facets.count() {
        let c = facets.normal(f);
        let o = facets.offsets[f];
        let at = lay.facet_at as usize + f * lay.facet_row as usize;
        put(rec, at, dot(c, tau_b) - o);
        for (a, d) in dirs.iter().enumerate() {
            put(rec, at + 1 + a, dot(c, d));
        }
        if let Some(b) = bx {
            put(rec, at + 1 + nt, dot(c, &b.center));
            put(rec, at + 2 + nt, o);
            let w: f64 = c.iter().zip(&b.half).map(|(x, h)| x.abs() * h).sum();
            put(rec, at + 3 + nt, w);
        }
    }
    ok
}
