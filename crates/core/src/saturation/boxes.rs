//! The torque-box metrics of a [`Prepared`] configuration (MATH.md §6):
//! the worst case over a box, `α*` and `α*_box`, by facets or, for the
//! exchange, by the box's vertices.

use super::prepared::fixed;
use super::*;

impl Prepared {
    /// A box `center ± half` lies in `range(G)` iff its center and every
    /// edge direction do.
    fn check_box(&self, center: &[f64], half: &[f64]) -> Result<(), Infeasible> {
        if self.perp.is_empty() {
            return Ok(()); // full row rank: every torque is in range
        }
        self.check_range(center)?;
        let mut e = vec![0.0; self.n];
        for (i, &h) in half.iter().enumerate() {
            if h != 0.0 {
                e.iter_mut().for_each(|v| *v = 0.0);
                e[i] = h;
                self.check_range(&e)?;
            }
        }
        Ok(())
    }

    /// Worst case `max_{τ ∈ box} S∞(τ)` over the box `center ± half`
    /// (MATH.md §6: the maximum of the convex gauge is at a vertex; per facet
    /// it is `|c̃ᵀcenter − o| + |c̃|ᵀhalf`, the same value without listing the
    /// `2ⁿ` vertices).
    ///
    /// With [`Method::Chebyshev`] there are no facets: the maximum is taken
    /// over the box's vertices (one exchange solve each), up to
    /// 2^[`MAX_BOX_DIMS`] of them, and [`Infeasible::Unsupported`] beyond.
    /// WGSL twin: the `want_box` branch of the facet loop in `shaders/points.wgsl`.
    pub fn worst_case(&self, center: &[f64], half: &[f64]) -> Result<f64, Infeasible> {
        self.check_box(center, half)?;
        if self.nullspace.is_some() {
            let mut worst = 0.0f64;
            for v in self.box_vertices(center, half)? {
                worst = worst.max(self.s_inf_unchecked(&v)?);
            }
            return Ok(worst);
        }
        let f = &self.facets;
        if center.len() >= f.n && half.len() >= f.n {
            match f.n {
                1 => return Ok(self.worst_case_n::<1>(fixed(center), fixed(half))),
                2 => return Ok(self.worst_case_n::<2>(fixed(center), fixed(half))),
                3 => return Ok(self.worst_case_n::<3>(fixed(center), fixed(half))),
                4 => return Ok(self.worst_case_n::<4>(fixed(center), fixed(half))),
                _ => {}
            }
        }
        Ok((0..f.count())
            .map(|k| facet_worst(f.normal(k), f.offsets[k], center, half))
            .fold(0.0, f64::max))
    }

    /// Sustainable torque scale `α* = sup{α ≥ 0 : S∞(ατ) ≤ 1 ∀τ ∈ box}` (MATH.md §6),
    /// exact: per facet, with `w± = max/min_{τ∈box} c̃ᵀτ`, `α ≤ (1 + o)/w⁺` when
    /// `w⁺ > 0` and `α ≤ (1 − o)/(−w⁻)` when `w⁻ < 0`. It is 0 when even zero torque
    /// saturates (`S∞(0) ≥ 1`, to [`ALPHA_ZERO_TOL`]) or the box leaves `range(G)`, and `+∞` when no
    /// facet limits it.
    ///
    /// With [`Method::Chebyshev`], per vertex `τ_v` of the box the largest `α`
    /// with `S∞(α τ_v) ≤ 1` is found by regula falsi (Illinois) on the convex,
    /// piecewise-linear `α ↦ S∞(ατ_v)` to a relative 1e-13; the result is NaN when the box has more than
    /// 2^[`MAX_BOX_DIMS`] vertices or a solve fails.
    /// WGSL twin: the `alpha` updates of the facet loop in `shaders/points.wgsl`.
    pub fn alpha(&self, center: &[f64], half: &[f64]) -> f64 {
        if self.check_box(center, half).is_err() {
            return 0.0;
        }
        if self.nullspace.is_some() {
            return self.alpha_by_vertices(center, half).unwrap_or(f64::NAN);
        }
        let f = &self.facets;
        if center.len() >= f.n && half.len() >= f.n {
            match f.n {
                1 => return self.alpha_n::<1>(fixed(center), fixed(half)),
                2 => return self.alpha_n::<2>(fixed(center), fixed(half)),
                3 => return self.alpha_n::<3>(fixed(center), fixed(half)),
                4 => return self.alpha_n::<4>(fixed(center), fixed(half)),
                _ => {}
            }
        }
        let mut a = f64::INFINITY;
        for k in 0..f.count() {
            match facet_alpha(f.normal(k), f.offsets[k], center, half, a) {
                Some(next) => a = next,
                None => return 0.0,
            }
        }
        a
    }

    /// The box scale `α*_box = sup{α ≥ 0 : S∞(τ + c + α δ) ≤ 1 ∀ |δᵢ| ≤ hᵢ}`
    /// (MATH.md §6.3): how far the required box may grow around the
    /// point's own torque `center = τ + c`, which stays as it is (`α*`
    /// scales the whole torque). `≥ 1` exactly when `worst_case ≤ 1`.
    /// With facets, exact: `S∞(center + αδ)` on facet `F` is at most
    /// `|c̃ᵀcenter − o| + α|c̃|ᵀh`, so `α*_box = min_F (1 − |c̃ᵀcenter − o|) / |c̃|ᵀh`.
    /// 0 when the point itself saturates (`S∞(center) ≥ 1 −` [`ALPHA_ZERO_TOL`])
    /// or the box leaves `range(G)`; `+∞` when no facet limits it. With
    /// [`Method::Chebyshev`], per vertex of `±h` by the regula falsi of
    /// [`Prepared::alpha`]. No GPU twin: studies with it run on the CPU.
    pub fn alpha_box(&self, center: &[f64], half: &[f64]) -> f64 {
        if self.check_box(center, half).is_err() {
            return 0.0;
        }
        if self.nullspace.is_some() {
            let zero = vec![0.0; self.n];
            return self
                .box_vertices(&zero, half)
                .and_then(|dirs| self.scale_by_vertices(center, dirs))
                .unwrap_or(f64::NAN);
        }
        let f = &self.facets;
        let mut a = f64::INFINITY;
        for k in 0..f.count() {
            let c = f.normal(k);
            let mid: f64 = c.iter().zip(center).map(|(x, y)| x * y).sum::<f64>() - f.offsets[k];
            let room = 1.0 - mid.abs();
            if room <= ALPHA_ZERO_TOL {
                return 0.0;
            }
            let spread: f64 = c.iter().zip(half).map(|(x, h)| x.abs() * h).sum();
            if spread > 0.0 {
                a = a.min(room / spread);
            }
        }
        a
    }

    /// The facet part of [`Prepared::worst_case`] for `n = N` (the same
    /// sums over fixed-size rows).
    fn worst_case_n<const N: usize>(&self, center: &[f64; N], half: &[f64; N]) -> f64 {
        self.facets
            .rows::<N>()
            .map(|(c, o)| facet_worst(c, o, center, half))
            .fold(0.0, f64::max)
    }

    /// The facet part of [`Prepared::alpha`] for `n = N` (the same sums over
    /// fixed-size rows).
    fn alpha_n<const N: usize>(&self, center: &[f64; N], half: &[f64; N]) -> f64 {
        let mut a = f64::INFINITY;
        for (c, o) in self.facets.rows::<N>() {
            match facet_alpha(c, o, center, half, a) {
                Some(next) => a = next,
                None => return 0.0,
            }
        }
        a
    }
}

/// One facet's part of [`Prepared::worst_case`]: `|cᵀcenter − o| + |c|ᵀhalf`
/// (shared by the general and the fixed-size rows, which inline it with
/// their lengths known).
#[inline(always)]
fn facet_worst(c: &[f64], o: f64, center: &[f64], half: &[f64]) -> f64 {
    let mid: f64 = c.iter().zip(center).map(|(a, b)| a * b).sum::<f64>() - o;
    let spread: f64 = c.iter().zip(half).map(|(a, b)| a.abs() * b).sum();
    mid.abs() + spread
}

/// One facet's bound on [`Prepared::alpha`]: the running minimum `a`
/// lowered by this facet, or `None` when zero torque already saturates it
/// (`|o| ≥ 1 −` [`ALPHA_ZERO_TOL`], so `α* = 0`).
#[inline(always)]
fn facet_alpha(c: &[f64], o: f64, center: &[f64], half: &[f64], mut a: f64) -> Option<f64> {
    if o.abs() >= 1.0 - ALPHA_ZERO_TOL {
        return None;
    }
    let mid: f64 = c.iter().zip(center).map(|(a, b)| a * b).sum();
    let spread: f64 = c.iter().zip(half).map(|(a, b)| a.abs() * b).sum();
    let (wp, wm) = (mid + spread, mid - spread);
    if wp > 0.0 {
        a = a.min((1.0 + o) / wp);
    }
    if wm < 0.0 {
        a = a.min((1.0 - o) / -wm);
    }
    Some(a)
}

/// `α* = 0` when `S∞(0) ≥ 1 − ALPHA_ZERO_TOL`: a network whose zero torque
/// already needs tendons at 0 or at yield (`S∞(0) = 1` exactly: no strictly
/// positive self-stress, common for random networks) has no margin, and the
/// rounding of `S∞(0)` on either side of 1 must not decide between 0 and a
/// positive `α*`; both methods use the same threshold.
pub const ALPHA_ZERO_TOL: f64 = 1e-12;

/// Most non-zero half-widths of a torque box whose vertices the Chebyshev
/// path enumerates (2¹² = 4096 solves).
pub const MAX_BOX_DIMS: usize = 12;

impl Prepared {
    fn box_vertices(&self, center: &[f64], half: &[f64]) -> Result<Vec<Vec<f64>>, Infeasible> {
        let dims: Vec<usize> = (0..self.n).filter(|&i| half[i] != 0.0).collect();
        if dims.len() > MAX_BOX_DIMS {
            return Err(Infeasible::Unsupported(format!(
                "a torque box with {} non-zero half-widths has 2^{} vertices; networks solved by \
                 the Chebyshev exchange (n = {}, m = {}) allow at most {MAX_BOX_DIMS}",
                dims.len(),
                dims.len(),
                self.n,
                self.m
            )));
        }
        Ok((0..1usize << dims.len())
            .map(|bits| {
                let mut v = center[..self.n].to_vec();
                for (b, &i) in dims.iter().enumerate() {
                    v[i] += if bits >> b & 1 == 1 {
                        half[i]
                    } else {
                        -half[i]
                    };
                }
                v
            })
            .collect())
    }

    fn alpha_by_vertices(&self, center: &[f64], half: &[f64]) -> Result<f64, Infeasible> {
        let zero = vec![0.0; self.n];
        self.scale_by_vertices(&zero, self.box_vertices(center, half)?)
    }

    /// `min_v sup{α ≥ 0 : S∞(base + α·v) ≤ 1}` over the directions `v`
    /// (0 when `S∞(base) ≥ 1 −` [`ALPHA_ZERO_TOL`]): `α*` with `base = 0`
    /// and the box vertices, the box scale with `base = τ + c` and the
    /// vertices of `±h`.
    fn scale_by_vertices(&self, base: &[f64], dirs: Vec<Vec<f64>>) -> Result<f64, Infeasible> {
        let mut best = f64::INFINITY;
        let mut scaled = vec![0.0; self.n];
        for v in dirs {
            let mut s_at = |a: f64| -> Result<f64, Infeasible> {
                for ((o, x), b) in scaled.iter_mut().zip(&v).zip(base) {
                    *o = b + a * x;
                }
                self.s_inf_unchecked(&scaled)
            };
            if s_at(0.0)? >= 1.0 - ALPHA_ZERO_TOL {
                return Ok(0.0);
            }
            // S∞(ατ) is convex in α and < 1 at 0: {α : S ≤ 1} is [0, α_v].
            // A vertex lowers the minimum only when α_v < best, i.e. when
            // S∞(best·τ_v) > 1; then α_v lies in [0, best].
            let hi = if best.is_finite() {
                if s_at(best)? <= 1.0 {
                    continue;
                }
                best
            } else {
                let mut hi = 1.0;
                while s_at(hi)? <= 1.0 && hi <= 1e30 {
                    hi *= 2.0;
                }
                if hi > 1e30 {
                    continue; // no bound along this vertex
                }
                hi
            };
            // The root of S∞(α τ_v) = 1 in [lo, hi]: α ↦ S∞(α τ_v) is convex
            // and piecewise linear (a maximum of |α c·τ_v − o| over facets),
            // so regula falsi with the Illinois weighting lands on it in a few
            // solves where bisection needs ~45; it keeps a bracket
            // f(lo) ≤ 0 < f(hi) (f = S∞ − 1) and stops, as bisection did,
            // when the bracket is 1e-13 relative, or on an exact root.
            let (mut lo, mut hi) = (0.0, hi);
            let (mut flo, mut fhi) = (s_at(lo)? - 1.0, s_at(hi)? - 1.0);
            let mut last = 0i8;
            for _ in 0..200 {
                if hi - lo <= 1e-13 * hi {
                    break;
                }
                let mut x = lo - flo * (hi - lo) / (fhi - flo);
                if !(x > lo && x < hi) {
                    x = 0.5 * (lo + hi);
                }
                let fx = s_at(x)? - 1.0;
                if fx <= 0.0 {
                    lo = x;
                    flo = fx;
                    if fx == 0.0 {
                        break;
                    }
                    if last == -1 {
                        fhi *= 0.5;
                    }
                    last = -1;
                } else {
                    hi = x;
                    fhi = fx;
                    if last == 1 {
                        flo *= 0.5;
                    }
                    last = 1;
                }
            }
            best = best.min(lo);
        }
        Ok(best)
    }
}
