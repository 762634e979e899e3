//! The Chebyshev exchange solver (large n, small k) against Clarabel and the
//! facet enumeration, on random networks with n up to 24 and k = 1..6,
//! including rank-deficient G, duplicated and zero columns, and torques
//! outside range(G).

use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use taut::lp::{self, LpOutcome};
use taut::saturation::{self, choose_method, Infeasible, Method, Prepared};

#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Generic,
    RankDeficient,
    DuplicatedColumn,
    ZeroColumn,
    OutOfRange,
}

/// A random `G` (n × m) of rank `r` with `k = m − r` and the kind's feature.
fn network(rg: &mut ChaCha8Rng, kind: Kind, n: usize, k: usize) -> DMatrix<f64> {
    let r = match kind {
        Kind::RankDeficient | Kind::OutOfRange => rg.gen_range(1..n.max(2)).min(n),
        _ => n,
    };
    let m = r + k;
    let left = DMatrix::from_fn(n, r, |_, _| rg.gen_range(-1.0..1.0));
    let mut g = left * DMatrix::from_fn(r, m, |_, _| rg.gen_range(-1.0..1.0));
    match kind {
        Kind::DuplicatedColumn => {
            // replace a column by a copy of another: rank stays r only if the
            // rest still spans, which holds almost surely while m − 1 ≥ r.
            let (a, b) = (rg.gen_range(0..m), rg.gen_range(0..m));
            if a != b {
                let c = g.column(a).into_owned();
                g.set_column(b, &c);
            }
        }
        Kind::ZeroColumn => {
            let j = rg.gen_range(0..m);
            g.column_mut(j).fill(0.0);
        }
        _ => {}
    }
    g
}

#[test]
fn exchange_equals_clarabel_on_random_networks() {
    let mut rg = ChaCha8Rng::seed_from_u64(9);
    let kinds = [
        Kind::Generic,
        Kind::RankDeficient,
        Kind::DuplicatedColumn,
        Kind::ZeroColumn,
        Kind::OutOfRange,
    ];
    let (mut solved, mut infeasible, mut above_one, mut vs_facets) = (0, 0, 0, 0);
    let mut worst = 0.0f64;
    for trial in 0..600 {
        let kind = kinds[trial % kinds.len()];
        let n = 1 + (trial / kinds.len()) % 24;
        let k = 1 + trial % 6;
        let g = network(&mut rg, kind, n, k);
        let m = g.ncols();
        let fy: Vec<f64> = (0..m).map(|_| rg.gen_range(50.0..150.0)).collect();
        let tau: Vec<f64> =
            if kind == Kind::OutOfRange && saturation::Decomposition::new(&g).rank < n {
                (0..n).map(|_| rg.gen_range(-50.0..50.0)).collect()
            } else {
                // Half the torques come from admissible tensions (S∞ < 1), half need not.
                let (lo, hi) = if trial % 2 == 0 {
                    (0.05, 0.95)
                } else {
                    (-0.3, 1.3)
                };
                let t = DVector::from_fn(m, |j, _| fy[j] * rg.gen_range(lo..hi));
                (&g * t).iter().copied().collect()
            };
        let cheb = saturation::evaluate_with(&g, &fy, &tau, Method::Chebyshev);
        let reference = lp::s_inf(&g, &fy, &tau);
        match (&cheb, &reference) {
            (Ok(e), LpOutcome::Solved { s_inf, .. }) => {
                let d = (e.s_inf - s_inf).abs();
                worst = worst.max(d);
                assert!(
                    d < 1e-7,
                    "trial {trial} {kind:?} n={n} k={k}: exchange {} vs Clarabel {s_inf}",
                    e.s_inf
                );
                // The tensions reach the value and produce τ.
                let t = DVector::from_column_slice(&e.t_inf);
                let res = (&g * t - DVector::from_column_slice(&tau)).amax();
                assert!(
                    res < 1e-8 * (1.0 + fy.iter().sum::<f64>()),
                    "residual {res}"
                );
                assert!((saturation::saturation_of(&e.t_inf, &fy) - e.s_inf).abs() < 1e-9);
                // A solved problem at a facet-friendly size agrees with the facets too.
                if choose_method(m, e.rank) == Method::Facets {
                    let f = saturation::evaluate_with(&g, &fy, &tau, Method::Facets).unwrap();
                    assert!(
                        (f.s_inf - e.s_inf).abs() < 1e-7,
                        "facets {} vs {}",
                        f.s_inf,
                        e.s_inf
                    );
                    vs_facets += 1;
                }
                solved += 1;
                if e.s_inf > 1.0 {
                    above_one += 1;
                }
            }
            (Err(Infeasible::OutOfRange { .. }), LpOutcome::Infeasible(_)) => infeasible += 1,
            (c, r) => panic!("trial {trial} {kind:?} n={n} k={k}: exchange {c:?}, Clarabel {r:?}"),
        }
    }
    eprintln!(
        "exchange vs Clarabel: {solved} solved ({above_one} with S∞ > 1, {vs_facets} also vs facets), \
         {infeasible} infeasible, max |ΔS∞| = {worst:.2e}"
    );
    assert!(
        solved >= 450 && infeasible >= 80,
        "{solved} solved, {infeasible} infeasible"
    );
}

#[test]
fn prepared_picks_the_exchange_for_large_networks_and_agrees_with_evaluate() {
    let mut rg = ChaCha8Rng::seed_from_u64(21);
    // n = 21, m = 25: C(25, 20) · 21⁴ / 3 ≈ 3e9 flops of facet enumeration.
    let g = network(&mut rg, Kind::Generic, 21, 4);
    let fy = vec![100.0; 25];
    assert_eq!(choose_method(25, 21), Method::Chebyshev);
    assert_eq!(choose_method(6, 4), Method::Facets);
    let p = Prepared::new(&g, &fy);
    assert_eq!(p.method, Method::Chebyshev);
    assert_eq!(p.facets.count(), 0);
    let base: Vec<f64> = (0..21).map(|_| rg.gen_range(-5.0..5.0)).collect();
    let dir: Vec<f64> = (0..21).map(|_| rg.gen_range(-1.0..1.0)).collect();
    let vals: Vec<f64> = (0..9).map(|i| i as f64 * 2.0 - 8.0).collect();
    let mut line = vec![0.0; vals.len()];
    p.s_inf_line(&base, &dir, &vals, &mut line);
    for (j, v) in vals.iter().enumerate() {
        let tau: Vec<f64> = (0..21).map(|i| base[i] + v * dir[i]).collect();
        let e = saturation::evaluate(&g, &fy, &tau).unwrap();
        let LpOutcome::Solved { s_inf, .. } = lp::s_inf(&g, &fy, &tau) else {
            panic!("Clarabel failed")
        };
        assert!((line[j] - e.s_inf).abs() < 1e-12);
        assert!((e.s_inf - s_inf).abs() < 1e-7, "{} vs {s_inf}", e.s_inf);
    }
    // The worst case over a small box is the maximum over its vertices.
    let mut half = vec![0.0; 21];
    half[3] = 2.0;
    half[10] = 1.0;
    let wc = p.worst_case(&base, &half).unwrap();
    let mut want = 0.0f64;
    for bits in 0..4 {
        let mut t = base.clone();
        t[3] += if bits & 1 == 1 { 2.0 } else { -2.0 };
        t[10] += if bits & 2 == 2 { 1.0 } else { -1.0 };
        let LpOutcome::Solved { s_inf, .. } = lp::s_inf(&g, &fy, &t) else {
            panic!("Clarabel failed")
        };
        want = want.max(s_inf);
    }
    assert!((wc - want).abs() < 1e-7, "{wc} vs {want}");
    // α*: the box scaled by α* just saturates.
    let a = p.alpha(&base, &half);
    let s_scaled = |s: f64| {
        let c: Vec<f64> = base.iter().map(|v| v * s).collect();
        let h: Vec<f64> = half.iter().map(|v| v * s).collect();
        p.worst_case(&c, &h).unwrap()
    };
    if a.is_finite() && a > 0.0 {
        assert!(
            (s_scaled(a) - 1.0).abs() < 1e-9,
            "S at α* = {}",
            s_scaled(a)
        );
    }
    // A box with too many vertices is refused, not approximated.
    let wide = vec![1.0; 21];
    assert!(matches!(
        p.worst_case(&base, &wide),
        Err(Infeasible::Unsupported(_))
    ));
}

/// A random generic `G` (n = 2..4, nullspace 1..3) with random yields,
/// prepared by facets and by the exchange.
fn both_methods(rg: &mut ChaCha8Rng) -> (DMatrix<f64>, Vec<f64>, Prepared, Prepared) {
    let n = rg.gen_range(2..5);
    let k = rg.gen_range(1..4);
    let g = network(rg, Kind::Generic, n, k);
    let fy: Vec<f64> = (0..g.ncols()).map(|_| rg.gen_range(50.0..150.0)).collect();
    let facets = Prepared::with_method(&g, &fy, Method::Facets);
    let exchange = Prepared::with_method(&g, &fy, Method::Chebyshev);
    (g, fy, facets, exchange)
}

/// Torque-box half-widths with 1–3 non-zero components.
fn random_half(rg: &mut ChaCha8Rng, n: usize) -> Vec<f64> {
    let mut half = vec![0.0; n];
    for _ in 0..rg.gen_range(1..4) {
        half[rg.gen_range(0..n)] = rg.gen_range(0.5..15.0);
    }
    half
}

#[test]
fn exchange_worst_case_and_alpha_equal_the_facet_closed_forms() {
    // The same G through both methods: the facet path has closed forms for
    // the worst case and α* (MATH.md §6), the exchange path maximises over
    // vertices and finds each vertex's limit by regula falsi. Boxes of 1–3 non-zero half-widths.
    let mut rg = ChaCha8Rng::seed_from_u64(9);
    let mut compared = 0;
    for trial in 0..300 {
        let (g, _, facets, exchange) = both_methods(&mut rg);
        let (n, m) = g.shape();
        let center: Vec<f64> = (0..n).map(|_| rg.gen_range(-20.0..20.0)).collect();
        let half = random_half(&mut rg, n);
        let (wa, wb) = (
            facets.worst_case(&center, &half).unwrap(),
            exchange.worst_case(&center, &half).unwrap(),
        );
        assert!(
            (wa - wb).abs() < 1e-8 * wa.max(1.0),
            "trial {trial}: worst case {wa} vs {wb}"
        );
        let (aa, ab) = (facets.alpha(&center, &half), exchange.alpha(&center, &half));
        if aa.is_finite() {
            assert!(
                (aa - ab).abs() < 1e-8 * aa.max(1.0),
                "trial {trial} (n {n}, m {m}): α* {aa} (facets) vs {ab} (exchange)"
            );
            compared += usize::from(aa > 0.0);
        } else {
            assert!(ab.is_infinite(), "trial {trial}: α* ∞ vs {ab}");
        }
    }
    // Random G often has no strictly positive self-stress (S∞(0) = 1, α* = 0
    // by both methods); 92 of the 300 seeded trials have α* > 0.
    assert!(compared >= 80, "{compared} positive α* compared");
}

#[test]
fn box_scale_by_facets_equals_the_exchange_and_reads_the_worst_case() {
    // α*_box = sup{α : S∞(τ + c + αδ) ≤ 1 ∀ |δ| ≤ h}: the facet closed form
    // against the exchange's per-vertex regula falsi, and its meaning:
    // α*_box ≥ 1 exactly when the worst case over the box is ≤ 1, and the
    // worst case over the box scaled by α*_box is 1.
    let mut rg = ChaCha8Rng::seed_from_u64(17);
    let mut positive = 0;
    for trial in 0..300 {
        let (g, fy, facets, exchange) = both_methods(&mut rg);
        let (n, m) = g.shape();
        // Points inside the admissible set: a random tension mapped by G.
        let t: Vec<f64> = fy.iter().map(|f| rg.gen_range(0.1..0.9) * f).collect();
        let center: Vec<f64> = (0..n)
            .map(|i| (0..m).map(|j| g[(i, j)] * t[j]).sum())
            .collect();
        let half = random_half(&mut rg, n);
        let (a, b) = (
            facets.alpha_box(&center, &half),
            exchange.alpha_box(&center, &half),
        );
        assert!(
            (a - b).abs() < 1e-8 * a.max(1.0) || (a.is_infinite() && b.is_infinite()),
            "trial {trial} (n {n}, m {m}): α*_box {a} (facets) vs {b} (exchange)"
        );
        let worst = facets.worst_case(&center, &half).unwrap();
        assert_eq!(
            a >= 1.0,
            worst <= 1.0 + 1e-12,
            "trial {trial}: α*_box {a}, worst case {worst}"
        );
        if a.is_finite() && a > 0.0 {
            let scaled: Vec<f64> = half.iter().map(|h| h * a).collect();
            let w = facets.worst_case(&center, &scaled).unwrap();
            assert!(
                (w - 1.0).abs() < 1e-9,
                "trial {trial}: worst case at α*_box·h is {w}"
            );
            positive += 1;
        }
    }
    assert!(positive >= 200, "{positive} positive box scales compared");
}
