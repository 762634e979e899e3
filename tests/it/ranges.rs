//! Force ranges `[f_min, f_max]` (MATH.md §1.1) against LPs written with
//! the bounds themselves (Clarabel; not the shifted nullspace form the
//! library uses), on random networks with `f_min > 0`, and `[0, f_y]`
//! unchanged bit for bit.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, SupportedConeT, ZeroConeT,
};
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use taut::saturation::Prepared;

/// `min s` over `t` with `G t = τ`, `|2(t_i − c_i)/w_i| ≤ s`.
pub fn s_inf_lp(g: &DMatrix<f64>, lo: &[f64], hi: &[f64], tau: &[f64]) -> Option<f64> {
    let (n, m) = g.shape();
    let nv = m + 1;
    let mut rows = Vec::new();
    let mut rhs = Vec::new();
    for (i, t) in tau.iter().enumerate().take(n) {
        let mut r = vec![0.0; nv];
        r[..m].copy_from_slice(&g.row(i).iter().copied().collect::<Vec<_>>());
        rows.push(r);
        rhs.push(*t);
    }
    for sign in [1.0, -1.0] {
        for i in 0..m {
            let d = 2.0 / (hi[i] - lo[i]);
            let c = (hi[i] + lo[i]) / 2.0;
            let mut r = vec![0.0; nv];
            r[i] = sign * d;
            r[m] = -1.0;
            rows.push(r);
            rhs.push(sign * d * c);
        }
    }
    let mut q = vec![0.0; nv];
    q[m] = 1.0;
    let cones: Vec<SupportedConeT<f64>> = vec![ZeroConeT(n), NonnegativeConeT(2 * m)];
    solve(&rows, &rhs, &q, &cones).map(|x| x[m])
}

/// `max α` over `t` with `G t = α τ_v`, `f_min ≤ t ≤ f_max`, `α ≥ 0`.
fn alpha_lp(g: &DMatrix<f64>, lo: &[f64], hi: &[f64], tau: &[f64]) -> f64 {
    let (n, m) = g.shape();
    let nv = m + 1;
    let mut rows = Vec::new();
    let mut rhs = Vec::new();
    for (i, t) in tau.iter().enumerate().take(n) {
        let mut r = vec![0.0; nv];
        r[..m].copy_from_slice(&g.row(i).iter().copied().collect::<Vec<_>>());
        r[m] = -t;
        rows.push(r);
        rhs.push(0.0);
    }
    for i in 0..m {
        let mut r = vec![0.0; nv];
        r[i] = -1.0;
        rows.push(r);
        rhs.push(-lo[i]);
        let mut r = vec![0.0; nv];
        r[i] = 1.0;
        rows.push(r);
        rhs.push(hi[i]);
    }
    let mut r = vec![0.0; nv];
    r[m] = -1.0;
    rows.push(r);
    rhs.push(0.0);
    let mut q = vec![0.0; nv];
    q[m] = -1.0;
    let cones: Vec<SupportedConeT<f64>> = vec![ZeroConeT(n), NonnegativeConeT(2 * m + 1)];
    solve(&rows, &rhs, &q, &cones).map_or(f64::INFINITY, |x| x[m].max(0.0))
}

fn solve(
    rows: &[Vec<f64>],
    rhs: &[f64],
    q: &[f64],
    cones: &[SupportedConeT<f64>],
) -> Option<Vec<f64>> {
    let a = CscMatrix::from(rows);
    let nv = q.len();
    let p = CscMatrix::<f64>::zeros((nv, nv));
    let mut s = DefaultSolver::new(&p, q, &a, rhs, cones, taut::lp::settings()).ok()?;
    s.solve();
    match s.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => Some(s.solution.x.clone()),
        // unbounded (α*), or no tension gives the torque at all
        SolverStatus::DualInfeasible
        | SolverStatus::AlmostDualInfeasible
        | SolverStatus::PrimalInfeasible
        | SolverStatus::AlmostPrimalInfeasible => None,
        other => panic!("LP: {other:?}"),
    }
}

/// A random full-row-rank network with ranges `0 < f_min < f_max`.
fn random(rg: &mut ChaCha8Rng, n: usize, m: usize) -> (DMatrix<f64>, Vec<f64>, Vec<f64>) {
    let g = DMatrix::from_fn(n, m, |_, _| rg.gen_range(-1.0..1.0));
    let lo: Vec<f64> = (0..m).map(|_| rg.gen_range(1.0..30.0)).collect();
    let hi: Vec<f64> = lo.iter().map(|l| l + rg.gen_range(20.0..200.0)).collect();
    (g, lo, hi)
}

#[test]
fn force_range_metrics_equal_lps_with_the_bounds() {
    let mut rg = ChaCha8Rng::seed_from_u64(31);
    let (mut worst_s, mut worst_a, mut cases, mut zero_saturated) = (0.0f64, 0.0f64, 0, 0);
    // n ≤ 4 facets by the small path, n = 5, 6 by the general one; m = n + 1
    // and m ≥ n + 3 (the exchange when the facets would be many)
    for (n, m) in [
        (1, 3),
        (2, 3),
        (2, 6),
        (3, 5),
        (4, 8),
        (5, 7),
        (6, 8),
        (3, 14),
    ] {
        for _ in 0..6 {
            let (g, lo, hi) = random(&mut rg, n, m);
            let p = Prepared::with_range(&g, &lo, &hi);
            for _ in 0..4 {
                // a torque some tension in (roughly) the box gives, scaled
                let t: Vec<f64> = lo
                    .iter()
                    .zip(&hi)
                    .map(|(l, h)| rg.gen_range(*l..*h) * rg.gen_range(0.2..1.6))
                    .collect();
                let tau: Vec<f64> = (&g * nalgebra::DVector::from_vec(t))
                    .iter()
                    .copied()
                    .collect();
                let want = s_inf_lp(&g, &lo, &hi, &tau).expect("bounded");
                let got = p.s_inf(&tau).unwrap();
                let err = (got - want).abs() / want.max(1.0);
                worst_s = worst_s.max(err);
                assert!(err <= 1e-9, "n={n} m={m}: S∞ {got} vs LP {want}");
                // the library's own LP with the substitution agrees too
                let lp = match taut::lp::s_inf_range(&g, &lo, &hi, &tau) {
                    taut::lp::LpOutcome::Solved { s_inf, t } => {
                        let gt = &g * nalgebra::DVector::from_vec(t);
                        assert!((gt - nalgebra::DVector::from_column_slice(&tau)).amax() < 1e-8);
                        s_inf
                    }
                    other => panic!("{other:?}"),
                };
                assert!((lp - want).abs() <= 1e-9 * want.max(1.0));
                // S₂: t₂ = c + G⁺(τ − G c)
                let c: Vec<f64> = lo.iter().zip(&hi).map(|(l, h)| (l + h) / 2.0).collect();
                let cv = nalgebra::DVector::from_column_slice(&c);
                let pinv = g.clone().pseudo_inverse(1e-12).unwrap();
                let t2 = &cv + pinv * (nalgebra::DVector::from_column_slice(&tau) - &g * &cv);
                let s2 = (0..m)
                    .map(|i| (2.0 * (t2[i] - c[i]) / (hi[i] - lo[i])).abs())
                    .fold(0.0, f64::max);
                assert!((p.s_ls(&tau).unwrap() - s2).abs() <= 1e-9 * s2.max(1.0));
                // α* of a box around τ, against the LP per vertex (n ≤ 4: 16 vertices)
                if n <= 4 {
                    let half: Vec<f64> = tau.iter().map(|x| 0.2 * x.abs() + 0.5).collect();
                    // the worst case over the box: max of the LP over its vertices
                    let mut worst = 0.0f64;
                    for v in 0..1usize << n {
                        let tv: Vec<f64> = (0..n)
                            .map(|k| tau[k] + if v >> k & 1 == 1 { half[k] } else { -half[k] })
                            .collect();
                        worst = worst.max(s_inf_lp(&g, &lo, &hi, &tv).expect("bounded"));
                    }
                    let wc = p.worst_case(&tau, &half).unwrap();
                    assert!(
                        (wc - worst).abs() <= 1e-9 * worst.max(1.0),
                        "worst {wc} vs LP {worst}"
                    );
                    let got = p.alpha(&tau, &half);
                    // α* scales the box from zero torque: 0 when zero torque
                    // itself is out of reach (with f_min > 0 it can be).
                    let s0 = s_inf_lp(&g, &lo, &hi, &vec![0.0; n]).expect("bounded");
                    if s0 >= 1.0 - 1e-9 {
                        assert_eq!(got, 0.0, "n={n} m={m}: S∞(0) = {s0}");
                        zero_saturated += 1;
                    } else {
                        let mut a = f64::INFINITY;
                        for v in 0..1usize << n {
                            let tv: Vec<f64> = (0..n)
                                .map(|k| tau[k] + if v >> k & 1 == 1 { half[k] } else { -half[k] })
                                .collect();
                            a = a.min(alpha_lp(&g, &lo, &hi, &tv));
                        }
                        if a.is_finite() {
                            let err = (got - a).abs() / a.max(1.0);
                            worst_a = worst_a.max(err);
                            assert!(err <= 1e-8, "n={n} m={m}: α* {got} vs LP {a}");
                        } else {
                            assert!(got.is_infinite(), "α* {got}, LP unbounded");
                        }
                    }
                }
                cases += 1;
            }
        }
    }
    eprintln!(
        "{cases} torques: S∞ within {worst_s:.1e} of the LP, α* within {worst_a:.1e} ({zero_saturated} with zero torque out of reach)"
    );
}

/// `[0, f_y]` through `with_range` is `Prepared::new` bit for bit.
#[test]
fn zero_lower_bounds_change_nothing() {
    let mut rg = ChaCha8Rng::seed_from_u64(5);
    for (n, m) in [(2, 4), (5, 7), (3, 14)] {
        let (g, _, hi) = random(&mut rg, n, m);
        let a = Prepared::with_range(&g, &vec![0.0; m], &hi);
        let b = Prepared::new(&g, &hi);
        let tau: Vec<f64> = (0..n).map(|_| rg.gen_range(-20.0..20.0)).collect();
        assert_eq!(
            a.s_inf(&tau).unwrap().to_bits(),
            b.s_inf(&tau).unwrap().to_bits()
        );
        assert_eq!(a.ls_offset, b.ls_offset);
        assert_eq!(a.facets.offsets, b.facets.offsets);
    }
}
