//! The small, allocation-free preparation (`taut::saturation::small`, taken by
//! `Prepared::new` for n ≤ 4, m ≤ 16) against the general nalgebra path
//! (`Prepared::new_general`): the same numbers bit for bit, on random
//! networks and on rank-deficient and degenerate `G`; and the sweep's
//! per-point preparation against `G` from `point_inputs` on the general path.

use crate::common::random_network;
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use taut::saturation::small::{self, MAX_M, MAX_N};
use taut::saturation::{Method, Prepared};

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Every field of the two preparations, exactly.
fn assert_same(g: &DMatrix<f64>, fy: &[f64], what: &str) {
    let (n, m) = g.shape();
    assert!(small::fits(n, m));
    let a = Prepared::new(g, fy);
    let b = Prepared::new_general(g, fy);
    let c = Prepared::from_col_major(g.as_slice(), n, m, fy);
    for (p, name) in [(&a, "new"), (&c, "from_col_major")] {
        let ctx = format!("{what} ({name}), G = {g}");
        assert_eq!((p.n, p.m, p.rank), (b.n, b.m, b.rank), "{ctx}");
        assert_eq!(p.method, Method::Facets, "{ctx}");
        assert_eq!(b.method, Method::Facets, "{ctx}");
        assert!(p.nullspace.is_none() && b.nullspace.is_none(), "{ctx}");
        assert_eq!(p.facets.n, b.facets.n, "{ctx}");
        assert_eq!(bits(&p.facets.normals), bits(&b.facets.normals), "{ctx}");
        assert_eq!(bits(&p.facets.offsets), bits(&b.facets.offsets), "{ctx}");
        assert_eq!(bits(&p.ls_offset), bits(&b.ls_offset), "{ctx}");
        assert_eq!(bits(&p.ls_matrix), bits(&b.ls_matrix), "{ctx}");
        assert_eq!(bits(&p.perp), bits(&b.perp), "{ctx}");
        assert_eq!(
            p.range_abs_tol.to_bits(),
            b.range_abs_tol.to_bits(),
            "{ctx}"
        );
        assert_eq!(p.min_yield.to_bits(), b.min_yield.to_bits(), "{ctx}");
    }
}

fn yields(rg: &mut ChaCha8Rng, m: usize) -> Vec<f64> {
    (0..m).map(|_| rg.gen_range(20.0..200.0)).collect()
}

#[test]
fn small_path_equals_general_path_on_random_networks() {
    let mut rg = ChaCha8Rng::seed_from_u64(14);
    for n in 1..=MAX_N {
        for m in 1..=MAX_M {
            for trial in 0..12 {
                let pulleys = [0.0, 0.3, 1.0][trial % 3];
                let net = random_network(&mut rg, n, m, pulleys);
                let q: Vec<f64> = (0..n).map(|_| rg.gen_range(-3.2..3.2)).collect();
                let Ok(g) = net.coupling(&q) else { continue };
                assert_same(&g, &net.yields(), &format!("n={n} m={m} trial {trial}"));
            }
        }
    }
}

#[test]
fn small_path_equals_general_path_on_rank_deficient_and_degenerate_g() {
    let mut rg = ChaCha8Rng::seed_from_u64(15);
    for n in 1..=MAX_N {
        for m in 1..=MAX_M {
            let fy = yields(&mut rg, m);
            // G = 0 (rank 0).
            assert_same(&DMatrix::zeros(n, m), &fy, "zero G");
            // Products of lower rank, with and without tiny noise.
            for k in 1..n.min(m).max(2) {
                for noise in [0.0, 1e-14, 1e-9] {
                    let a = DMatrix::from_fn(n, k, |_, _| rg.gen_range(-1.0..1.0));
                    let b = DMatrix::from_fn(k, m, |_, _| rg.gen_range(-1.0..1.0));
                    let g = a * b + DMatrix::from_fn(n, m, |_, _| noise * rg.gen_range(-1.0..1.0));
                    assert_same(&g, &fy, &format!("rank {k} + {noise:e}"));
                }
            }
            // Repeated and antagonistic columns, zero columns and rows,
            // integer entries (exact ties in the Jacobi sweep and the facets).
            let base = DMatrix::from_fn(n, m, |_, _| rg.gen_range(-2i32..=2) as f64);
            assert_same(&base, &fy, "small integers");
            let mut g = DMatrix::from_fn(n, m, |_, _| rg.gen_range(-1.0..1.0));
            for j in (1..m).step_by(2) {
                let c = g.column(j - 1).clone_owned();
                g.set_column(j, &(-&c));
            }
            assert_same(&g, &fy, "antagonistic pairs");
            let mut g2 = g.clone();
            g2.column_mut(0).fill(0.0);
            g2.row_mut(n - 1).fill(0.0);
            assert_same(&g2, &fy, "zero column and row");
            // Scales far from 1 (the relative tolerances).
            for s in [1e-9, 1e9] {
                assert_same(&(&g * s), &fy, &format!("scaled {s:e}"));
            }
            // A column a rounding away from another one.
            if m >= 2 {
                let mut g3 = DMatrix::from_fn(n, m, |_, _| rg.gen_range(-1.0..1.0));
                let c = g3.column(0) * (1.0 + 1e-15);
                g3.set_column(1, &c);
                assert_same(&g3, &fy, "nearly parallel columns");
            }
        }
    }
}

#[test]
fn small_path_saturation_values_equal_general_path() {
    // The metric kernels read only the prepared lists, so equal lists give
    // equal values; checked here on a few torques and boxes all the same.
    let mut rg = ChaCha8Rng::seed_from_u64(16);
    for n in 1..=MAX_N {
        for m in [n, n + 2, 8, 13] {
            let net = random_network(&mut rg, n, m, 0.2);
            let q: Vec<f64> = (0..n).map(|_| rg.gen_range(-3.2..3.2)).collect();
            let Ok(g) = net.coupling(&q) else { continue };
            let fy = net.yields();
            let (a, b) = (Prepared::new(&g, &fy), Prepared::new_general(&g, &fy));
            for _ in 0..5 {
                let tau: Vec<f64> = (0..n).map(|_| rg.gen_range(-20.0..20.0)).collect();
                let half: Vec<f64> = (0..n).map(|_| rg.gen_range(0.0..5.0)).collect();
                assert_eq!(a.s_inf(&tau), b.s_inf(&tau));
                assert_eq!(a.s_ls(&tau), b.s_ls(&tau));
                assert_eq!(a.worst_case(&tau, &half), b.worst_case(&tau, &half));
                assert_eq!(
                    a.alpha(&tau, &half).to_bits(),
                    b.alpha(&tau, &half).to_bits()
                );
                assert_eq!(a.ls_bound(&tau).to_bits(), b.ls_bound(&tau).to_bits());
            }
        }
    }
}

#[test]
fn coupling_into_equals_coupling() {
    let mut rg = ChaCha8Rng::seed_from_u64(17);
    for n in 1..=6 {
        for m in [1, 3, 7] {
            let net = random_network(&mut rg, n, m, 0.3);
            let q: Vec<f64> = (0..n).map(|_| rg.gen_range(-3.2..3.2)).collect();
            let mut buf = vec![f64::NAN; n * m];
            match net.coupling(&q) {
                Ok(g) => {
                    net.coupling_into(&q, &mut buf).unwrap();
                    assert_eq!(bits(g.as_slice()), bits(&buf));
                }
                Err(e) => assert_eq!(net.coupling_into(&q, &mut buf), Err(e)),
            }
        }
    }
}

/// Every point of `text`'s study: the sweep's values against the general
/// path on `point_inputs` (network, parameters and `q` rebuilt per point).
#[allow(clippy::needless_range_loop)] // `i` walks the points in visit order
fn sweep_matches_general_path(text: &str, dir: Option<&std::path::Path>) {
    use taut::engine::line::eval_values;
    use taut::engine::point::point_inputs;
    use taut::study::{Metric, Study};
    let study = Study::parse(text, dir).unwrap();
    let evaluated = study.evaluated();
    let total = study.points();
    let order = study.internal_order();
    let vals = eval_values(&study, 0, total);
    let user: Vec<usize> = (0..study.axes.len()).collect();
    let mut od = taut::engine::Odometer::new(&study.axes, &order, 0);
    for i in 0..total as usize {
        let flat = od.flat_in(&study.axes, &user);
        let want: Vec<f64> = match point_inputs(&study, flat) {
            Err(_) => vec![f64::NAN; evaluated.len()],
            Ok(taut::engine::point::PointInputs {
                g, f_max: fy, tau, ..
            }) => {
                let p = Prepared::new_general(&g, &fy);
                let b = study.torque_box.as_ref();
                let center: Option<Vec<f64>> =
                    b.map(|b| tau.iter().zip(&b.center).map(|(t, c)| t + c).collect());
                evaluated
                    .iter()
                    .map(|m| {
                        if p.check_range(&tau).is_err() {
                            return f64::NAN;
                        }
                        match *m {
                            Metric::S_INF => p.s_inf(&tau).unwrap(),
                            Metric::S_LS => p.s_ls(&tau).unwrap(),
                            Metric::BOUND_LS => p.ls_bound(&tau),
                            Metric::WORST_CASE => p
                                .worst_case(center.as_ref().unwrap(), &b.unwrap().half)
                                .unwrap_or(f64::NAN),
                            Metric::ALPHA => p.alpha(center.as_ref().unwrap(), &b.unwrap().half),
                            Metric::MARGIN => p.margin(p.s_inf(&tau).unwrap()),
                            _ => unreachable!("not in these studies"),
                        }
                    })
                    .collect()
            }
        };
        for (k, w) in want.iter().enumerate() {
            let got = vals[k][i];
            assert!(
                got.to_bits() == w.to_bits() || (got.is_nan() && w.is_nan()),
                "{}: point {flat} {:?}: sweep {got} vs general {w}",
                study.title,
                evaluated[k]
            );
        }
        od.advance(1);
    }
}

#[test]
fn sweep_preparation_equals_general_path() {
    // Configuration axes only (the network is borrowed, not cloned).
    sweep_matches_general_path(
        r#"
title = "plant1 q"
network = "plant1"
metrics = ["s_inf", "worst_case", "alpha", "bound_ls", "s_ls"]
yield = 100.0
[torque_box]
lo = [-5.0, -5.0, -5.0, -5.0]
hi = [5.0, 5.0, 5.0, 5.0]
[[axes]]
name = "theta1"
bind = "q.0"
range = [0.0, 360.0]
steps = 7
unit = "deg"
[[axes]]
name = "theta3"
bind = "q.2"
range = [185.0, 215.0]
steps = 5
unit = "deg"
[[axes]]
name = "tau"
bind = "tau.1"
range = [-3.0, 3.0]
steps = 3
"#,
        None,
    );
    // A parameter axis (the network copied and changed per point), an
    // invalid parameter value (a negative length) and a torque line.
    sweep_matches_general_path(
        r#"
title = "single link, lengths"
networks = ["single-link-pulley", "single-link-tensegrity"]
metrics = ["s_inf", "margin", "worst_case", "alpha", "s_ls"]
[torque_box]
lo = [-2.0]
hi = [2.0]
[[axes]]
name = "theta"
bind = "q.0"
range = [0.0, 180.0]
steps = 5
unit = "deg"
[[axes]]
name = "len"
bind = "bar.link.length"
range = [-0.2, 1.2]
steps = 4
[[axes]]
name = "tau"
bind = "tau.0"
range = [-40.0, 40.0]
steps = 5
"#,
        None,
    );
}

#[test]
fn column_cache_gives_coupling_into_bits() {
    use taut::model::columns::ColumnCache;
    use taut::model::{Along, Bar, Chain, Network, Node, NodeAt, Tendon, TendonKind};
    let mut rg = ChaCha8Rng::seed_from_u64(18);
    let mut cache = ColumnCache::new();
    for n in 1..=4 {
        // One base (its chains and nodes) with layouts of random tendons,
        // plus another base now and then (the cache starts over for it).
        let base = random_network(&mut rg, n, 12, 0.2);
        let other = random_network(&mut rg, n, 5, 0.2);
        let qs: Vec<Vec<f64>> = (0..6)
            .map(|_| (0..n).map(|_| rg.gen_range(-3.2..3.2)).collect())
            .collect();
        for layout in 0..40 {
            let mut net = if layout % 7 == 6 {
                other.clone()
            } else {
                base.clone()
            };
            let m = rg.gen_range(1..=6);
            let picks: Vec<usize> = (0..m)
                .map(|_| rg.gen_range(0..base.tendons.len()))
                .collect();
            if layout % 7 != 6 {
                net.tendons = picks.iter().map(|&j| base.tendons[j].clone()).collect();
            }
            for q in &qs {
                let mut want = vec![f64::NAN; n * net.m()];
                let mut got = vec![f64::NAN; n * net.m()];
                let a = net.coupling_into(q, &mut want);
                let b = cache.coupling(&net, q, &mut got);
                assert_eq!(a, b);
                if a.is_ok() {
                    assert_eq!(bits(&want), bits(&got), "n={n} layout {layout}");
                }
            }
        }
    }
    // A tendon of zero length at q = 0 (its nodes meet), cached at q = 0.5.
    let net = Network {
        name: "meet".into(),
        chains: vec![Chain {
            name: "c".into(),
            base: [0.0, 0.0],
            bars: vec![Bar {
                name: "b".into(),
                length: 1.0,
                com: 0.5,
                mass: 1.0,
                inertia: 0.1,
            }],
            layer: 0,
        }],
        nodes: vec![
            Node {
                name: "tip".into(),
                at: NodeAt::Bar {
                    chain: 0,
                    bar: 0,
                    along: Along::Fraction(1.0),
                    across: 0.0,
                },
            },
            Node {
                name: "a".into(),
                at: NodeAt::Base { x: 1.0, y: 0.0 },
            },
            Node {
                name: "b".into(),
                at: NodeAt::Base { x: 0.0, y: 1.0 },
            },
        ],
        tendons: [(0, 2), (0, 1)]
            .iter()
            .enumerate()
            .map(|(j, &(from, to))| Tendon {
                name: format!("t{j}"),
                kind: TendonKind::Straight { from, to },
                yield_force: 100.0,
                layer: 0,
            })
            .collect(),
    };
    for q in [0.5, 0.0, 0.5, 0.0] {
        let (mut want, mut got) = ([0.0; 2], [0.0; 2]);
        let a = net.coupling_into(&[q], &mut want);
        assert_eq!(a, cache.coupling(&net, &[q], &mut got), "q = {q}");
        assert_eq!(a.is_err(), q == 0.0);
        assert_eq!(bits(&want), bits(&got));
    }
}
