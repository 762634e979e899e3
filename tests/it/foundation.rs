//! Networks, G(q) and the f64 saturation maths against independent computations.

use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use taut::lp::{self, LpOutcome};
use taut::model::builtin;
use taut::saturation::{self, Infeasible, Prepared};

fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

#[test]
fn builder_reproduces_g1_and_g2_closed_forms() {
    let (a, b, r, fy) = (builtin::A, builtin::B, builtin::R, 100.0);
    let sys1 = builtin::single_link_pulley(a, r, fy);
    let sys2 = builtin::single_link_tensegrity(a, b, fy);
    let mut rg = rng(1);
    for _ in 0..200 {
        let th: f64 = rg.gen_range(-std::f64::consts::PI..std::f64::consts::PI);
        let g1 = sys1.coupling(&[th]).unwrap();
        assert_eq!((g1[(0, 0)], g1[(0, 1)]), (r, -r));
        let e = b / a;
        let c1 = 1.0 + e * e + 2.0 * e * th.cos();
        let c2 = c1 - 4.0 * e * th.cos();
        let g2 = sys2.coupling(&[th]).unwrap();
        let want = [a * e * th.sin() / c1.sqrt(), -a * e * th.sin() / c2.sqrt()];
        for j in 0..2 {
            assert!(
                (g2[(0, j)] - want[j]).abs() < 1e-12,
                "θ={th}: {} vs {}",
                g2[(0, j)],
                want[j]
            );
        }
    }
}

#[test]
fn plant1_has_the_papers_zero_pattern_and_rank_4() {
    // §8: rows θ1..θ4, columns tendons 1..6; 'x' = generically non-zero.
    let pattern = ["0xxxxx", "000x0x", "x0xxxx", "0000xx"];
    let net = builtin::by_name("plant1").unwrap();
    let mut rg = rng(2);
    let mut checked = 0;
    while checked < 200 {
        let q: Vec<f64> = (0..4)
            .map(|_| rg.gen_range(0.0..std::f64::consts::TAU))
            .collect();
        let Ok(g) = net.coupling(&q) else { continue };
        for (i, row) in pattern.iter().enumerate() {
            for (j, c) in row.chars().enumerate() {
                if c == '0' {
                    assert_eq!(g[(i, j)], 0.0, "G[{i},{j}] at {q:?}");
                } else {
                    assert!(g[(i, j)].abs() > 1e-9, "G[{i},{j}] vanished at {q:?}");
                }
            }
        }
        assert_eq!(saturation::Decomposition::new(&g).rank, 4, "at {q:?}");
        checked += 1;
    }
}

#[test]
fn single_link_pulley_s_inf_is_tau_over_r_fy() {
    let mut rg = rng(3);
    for _ in 0..500 {
        let r = rg.gen_range(0.01..1.0);
        let fy = rg.gen_range(1.0..500.0);
        let net = builtin::single_link_pulley(builtin::A, r, fy);
        let th = rg.gen_range(-3.0..3.0);
        let tau = rg.gen_range(-2.0 * r * fy..2.0 * r * fy);
        let g = net.coupling(&[th]).unwrap();
        let e = saturation::evaluate(&g, &net.yields(), &[tau]).unwrap();
        let exact = tau.abs() / (r * fy);
        assert!(
            (e.s_inf - exact).abs() <= 4.0 * f64::EPSILON * exact.max(1e-300),
            "{} vs {exact}",
            e.s_inf
        );
        let p = Prepared::new(&g, &net.yields());
        let s = p.s_inf(&[tau]).unwrap();
        assert!((s - exact).abs() <= 4.0 * f64::EPSILON * exact.max(1e-300));
    }
}

/// A random coupling matrix; with probability 1/4 of rank below `min(n, m)`.
fn random_g(rg: &mut ChaCha8Rng, n: usize, m: usize) -> DMatrix<f64> {
    if rg.gen_bool(0.25) && n > 1 {
        let k = rg.gen_range(1..n);
        let a = DMatrix::from_fn(n, k, |_, _| rg.gen_range(-1.0..1.0));
        let b = DMatrix::from_fn(k, m, |_, _| rg.gen_range(-1.0..1.0));
        a * b
    } else if rg.gen_bool(0.1) {
        // duplicate / antagonistic columns, as in pulley networks
        let mut g = DMatrix::from_fn(n, m, |_, _| rg.gen_range(-1.0..1.0));
        let j = rg.gen_range(1..m);
        let col = g.column(0).clone_owned() * -rg.gen_range(0.5..2.0);
        g.set_column(j, &col);
        g
    } else {
        DMatrix::from_fn(n, m, |_, _| rg.gen_range(-1.0..1.0))
    }
}

fn close(a: f64, b: f64, rtol: f64, atol: f64) -> bool {
    (a - b).abs() <= rtol * a.abs().max(b.abs()) || (a - b).abs() <= atol
}

#[test]
fn facets_equal_the_clarabel_lp_on_random_networks() {
    let mut rg = rng(4);
    let (mut cases, mut deficient, mut saturated, mut out_of_range) = (0, 0, 0, 0);
    let mut worst = 0.0f64;
    for n in 1..=5usize {
        for m in n + 1..=n + 6 {
            for _ in 0..40 {
                let g = random_g(&mut rg, n, m);
                let fy: Vec<f64> = (0..m).map(|_| rg.gen_range(20.0..200.0)).collect();
                let dec = saturation::Decomposition::new(&g);
                // τ = G t for a random t (in range), scaled to land on both sides of S = 1.
                let t = DVector::from_fn(m, |j, _| rg.gen_range(-0.5..1.5) * fy[j]);
                let tau: Vec<f64> = (&g * t).iter().copied().collect();
                let e = saturation::evaluate(&g, &fy, &tau)
                    .unwrap_or_else(|w| panic!("{w:?} n={n} m={m} sigma={:?}", dec.sigma));
                let lp = lp::s_inf(&g, &fy, &tau);
                let LpOutcome::Solved { s_inf: s_lp, .. } = lp else {
                    panic!("LP failed: {lp:?}")
                };
                assert!(
                    close(e.s_inf, s_lp, 1e-7, 1e-6),
                    "n={n} m={m} rank={} facets {} vs LP {s_lp}",
                    dec.rank,
                    e.s_inf
                );
                worst = worst.max((e.s_inf - s_lp).abs());
                // the recovered tensions
                let gt = &g * DVector::from_column_slice(&e.t_inf);
                let res = (gt - DVector::from_column_slice(&tau)).amax();
                assert!(
                    res < 1e-9 * (1.0 + DVector::from_column_slice(&tau).amax()),
                    "G t − τ = {res}"
                );
                let s_t = saturation::saturation_of(&e.t_inf, &fy);
                assert!((s_t - e.s_inf).abs() < 1e-9, "S(t∞) = {s_t} vs {}", e.s_inf);
                assert!(e.s_ls >= e.s_inf - 1e-12);
                // the sweep path agrees with the exact one
                let p = Prepared::new(&g, &fy);
                assert!((p.s_inf(&tau).unwrap() - e.s_inf).abs() < 1e-9);
                assert!((p.s_ls(&tau).unwrap() - e.s_ls).abs() < 1e-9);
                cases += 1;
                deficient += usize::from(dec.rank < n);
                saturated += usize::from(e.s_inf >= 1.0);
                // and a torque off the range is infeasible for both
                if dec.rank < n {
                    let mut off = DVector::from_column_slice(&tau);
                    let perp = DMatrix::identity(n, n) - &dec.range * dec.range.transpose();
                    let dir = &perp * DVector::from_fn(n, |_, _| rg.gen_range(-1.0..1.0));
                    off += dir * 10.0;
                    let off: Vec<f64> = off.iter().copied().collect();
                    assert!(matches!(
                        saturation::evaluate(&g, &fy, &off),
                        Err(Infeasible::OutOfRange { .. })
                    ));
                    assert!(matches!(p.s_inf(&off), Err(Infeasible::OutOfRange { .. })));
                    assert!(matches!(lp::s_inf(&g, &fy, &off), LpOutcome::Infeasible(_)));
                    out_of_range += 1;
                }
            }
        }
    }
    eprintln!(
        "{cases} networks ({deficient} rank-deficient, {saturated} with S∞ ≥ 1, {out_of_range} off-range checks); largest |facets − LP| = {worst:.2e}"
    );
    assert!(cases >= 1000 && deficient >= 100 && saturated >= 50);
}

#[test]
fn random_planar_networks_match_the_lp() {
    // Random straight-tendon networks on one or two chains.
    use taut::model::*;
    let mut rg = rng(5);
    let mut done = 0;
    while done < 200 {
        let n = rg.gen_range(1..=4);
        let m = rg.gen_range(n + 1..=n + 4);
        let net = crate::common::random_network(&mut rg, n, m, 0.0);
        let q: Vec<f64> = (0..n)
            .map(|_| rg.gen_range(0.0..std::f64::consts::TAU))
            .collect();
        let Ok(g) = net.coupling(&q) else { continue };
        let fy = net.yields();
        let t = DVector::from_fn(m, |j, _| rg.gen_range(0.0..1.0) * fy[j]);
        let tau: Vec<f64> = (&g * t).iter().copied().collect();
        let e = saturation::evaluate(&g, &fy, &tau).unwrap();
        let LpOutcome::Solved { s_inf, .. } = lp::s_inf(&g, &fy, &tau) else {
            panic!()
        };
        assert!(close(e.s_inf, s_inf, 1e-7, 1e-6), "{} vs {s_inf}", e.s_inf);
        // virtual work: G t equals Σ J_Bᵀ(t u) − J_Aᵀ(t u) by finite differences of tendon lengths:
        // the column of tendon j is −∂L_j/∂q.
        for (j, tnd) in net.tendons.iter().enumerate() {
            let TendonKind::Straight { from, to } = tnd.kind else {
                unreachable!()
            };
            let len = |q: &[f64]| {
                let p = net.node_positions(q);
                (p[from][0] - p[to][0]).hypot(p[from][1] - p[to][1])
            };
            for k in 0..n {
                let h = 1e-6;
                let mut qp = q.clone();
                qp[k] += h;
                let mut qm = q.clone();
                qm[k] -= h;
                let d = -(len(&qp) - len(&qm)) / (2.0 * h);
                assert!(
                    (g[(k, j)] - d).abs() < 1e-7,
                    "G[{k},{j}] = {} vs −∂L/∂q = {d}",
                    g[(k, j)]
                );
            }
        }
        done += 1;
    }
}

#[test]
fn degenerate_tendon_is_an_outcome_not_a_number() {
    // Tendon from an anchor at the tip position: zero length at θ = 0.
    let src = r#"
        [[chains]]
        name = "arm"
        [[chains.bars]]
        name = "link"
        length = 1.0
        [[nodes]]
        name = "a"
        base = [1.0, 0.0]
        [[nodes]]
        name = "b"
        base = [-1.0, 0.0]
        [[nodes]]
        name = "tip"
        bar = "link"
        along_fraction = 1.0
        [[tendons]]
        name = "t1"
        from = "a"
        to = "tip"
        [[tendons]]
        name = "t2"
        from = "b"
        to = "tip"
    "#;
    let net = taut::model::file::parse_network(src, "inline", "x").unwrap();
    let err = net.coupling(&[0.0]).unwrap_err();
    assert_eq!(err.tendon, "t1");
    assert!(net.coupling(&[0.5]).is_ok());
}
