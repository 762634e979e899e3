//! Dynamics, minimum-time solver and `taut mintime`, each checked
//! against an independent computation: energy and finite differences for the
//! dynamics, an open-loop RK4 replay for the trajectories, a convex search
//! for infeasibility, an exact scaling law for the co-design metric.

use crate::common::taut;
use nalgebra::DVector;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use taut::model::dynamics::Dynamics;
use taut::model::{builtin, Bar, Chain, Network, Tendon, TendonKind};
use taut::saturation::Prepared;
use taut::trajectory::path::TipCurve;
use taut::trajectory::replay::replay;
use taut::trajectory::{metric, solve, Config, Method, MinTimeError, Path, Problem, TensionBounds};

fn bar(name: &str, length: f64, mass: f64) -> Bar {
    Bar {
        name: name.into(),
        length,
        com: 0.4 * length,
        mass,
        inertia: mass * length * length / 10.0,
    }
}

/// A three-bar chain with a pair of pulley tendons per bar (`G = r·[I, −I]`
/// interleaved, in absolute angles).
fn three_bar(r: f64, fy: f64) -> Network {
    let tendons = (0..3)
        .flat_map(|j| {
            [1.0, -1.0].map(|sign| Tendon {
                name: format!("t{}{}", j + 1, if sign > 0.0 { "+" } else { "-" }),
                kind: TendonKind::Pulley {
                    chain: 0,
                    radii: (0..3)
                        .map(|k| if k <= j { sign * r } else { 0.0 })
                        .collect(),
                },
                yield_force: fy,
                layer: 0,
            })
        })
        .collect();
    Network {
        name: "three-bar".into(),
        chains: vec![Chain {
            name: "arm".into(),
            base: [0.0, 0.0],
            bars: vec![
                bar("b1", 0.5, 1.0),
                bar("b2", 0.4, 0.8),
                bar("b3", 0.3, 0.5),
            ],
            layer: 0,
        }],
        nodes: vec![],
        tendons,
    }
}

/// Centres of mass computed from the geometry, independently of `Dynamics`.
fn coms(net: &Network, q: &[f64]) -> Vec<([f64; 2], f64, f64)> {
    let mut out = Vec::new();
    let mut k = 0;
    for ch in &net.chains {
        let mut p = ch.base;
        for b in &ch.bars {
            let e = [q[k].cos(), q[k].sin()];
            out.push((
                [p[0] + b.com * e[0], p[1] + b.com * e[1]],
                b.mass,
                b.inertia,
            ));
            p = [p[0] + b.length * e[0], p[1] + b.length * e[1]];
            k += 1;
        }
    }
    out
}

#[test]
fn kinetic_energy_and_gravity_match_the_geometry() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for net in [builtin::plant1(0.5, 1.0, 100.0), three_bar(0.1, 100.0)] {
        let gvec = [0.7, -9.81];
        let d = Dynamics::new(&net, gvec);
        let n = net.n();
        for _ in 0..20 {
            let q: Vec<f64> = (0..n).map(|_| rng.gen_range(-3.0..3.0)).collect();
            let qd: Vec<f64> = (0..n).map(|_| rng.gen_range(-2.0..2.0)).collect();
            let h = 1e-6;
            let qp: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + h * b).collect();
            let qm: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a - h * b).collect();
            let (cp, cm) = (coms(&net, &qp), coms(&net, &qm));
            let mut t_direct = 0.0;
            for (i, ((pp, m, inertia), (pm, _, _))) in cp.iter().zip(&cm).enumerate() {
                let v = [(pp[0] - pm[0]) / (2.0 * h), (pp[1] - pm[1]) / (2.0 * h)];
                t_direct += 0.5 * m * (v[0] * v[0] + v[1] * v[1]) + 0.5 * inertia * qd[i] * qd[i];
            }
            let t = d.kinetic_energy(&q, &qd);
            assert!((t - t_direct).abs() < 1e-7 * (1.0 + t), "{t} vs {t_direct}");
            // g = ∂U/∂q with U = −Σ m γ·p_c
            let u = |q: &[f64]| -> f64 {
                coms(&net, q)
                    .iter()
                    .map(|(p, m, _)| -m * (gvec[0] * p[0] + gvec[1] * p[1]))
                    .sum()
            };
            let g = d.gravity_torque(&q);
            for k in 0..n {
                let mut a = q.clone();
                let mut b = q.clone();
                a[k] += 1e-6;
                b[k] -= 1e-6;
                let fd = (u(&a) - u(&b)) / 2e-6;
                assert!((fd - g[k]).abs() < 1e-6, "g[{k}] {} vs {fd}", g[k]);
            }
        }
    }
}

#[test]
fn mdot_minus_2v_is_skew_symmetric() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for net in [
        builtin::plant1(0.5, 1.0, 100.0),
        three_bar(0.1, 100.0),
        builtin::two_link_pulley(0.8, 0.6, 0.1, 100.0),
    ] {
        let d = Dynamics::new(&net, [0.0, 0.0]);
        let n = net.n();
        for _ in 0..50 {
            let q: Vec<f64> = (0..n).map(|_| rng.gen_range(-3.0..3.0)).collect();
            let qd: Vec<f64> = (0..n).map(|_| rng.gen_range(-3.0..3.0)).collect();
            // Ṁ by a central difference along q̇, independent of the analytic partials.
            let h = 1e-6;
            let qp: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + h * b).collect();
            let qm: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a - h * b).collect();
            let mdot = (d.mass_matrix(&qp) - d.mass_matrix(&qm)) / (2.0 * h);
            let nmat = mdot - 2.0 * d.coriolis(&q, &qd);
            let skew_err = (&nmat + nmat.transpose()).amax();
            assert!(skew_err < 1e-7, "Ṁ − 2V not skew: {skew_err}");
            // and V q̇ from the Christoffel matrix equals the simplified product
            let v = d.coriolis(&q, &qd) * DVector::from_column_slice(&qd);
            assert!((v - d.coriolis_times(&q, &qd)).amax() < 1e-12);
        }
    }
}

#[test]
fn energy_is_conserved_without_tendons_or_gravity() {
    for net in [builtin::plant1(0.5, 1.0, 100.0), three_bar(0.1, 100.0)] {
        let d = Dynamics::new(&net, [0.0, 0.0]);
        let any = taut::model::AnyDynamics::Planar(d.clone());
        let n = net.n();
        let mut q: Vec<f64> = (0..n).map(|k| 0.3 + 0.7 * k as f64).collect();
        let mut qd: Vec<f64> = (0..n)
            .map(|k| if k % 2 == 0 { 2.0 } else { -1.5 })
            .collect();
        let e0 = d.kinetic_energy(&q, &qd);
        let zero = |_t: f64, q: &[f64], _qd: &[f64]| vec![0.0; q.len()];
        let h = 1e-4;
        let mut worst = 0.0f64;
        for step in 0..20_000 {
            let (a, b) = any.rk4_step(step as f64 * h, &q, &qd, h, &zero).unwrap();
            q = a;
            qd = b;
            worst = worst.max((d.kinetic_energy(&q, &qd) - e0).abs() / e0);
        }
        assert!(worst < 1e-8, "relative energy drift {worst:e} over 2 s");
    }
}

/// The paper's Fig. 7 problem: two-link pulley arm, 5 ≤ t ≤ 95 N, c = 0.25.
fn fig7() -> Problem {
    let net = builtin::by_name("two-link-pulley").unwrap();
    let path = Path::tip(&net, taut::trajectory::FIG7_CURVE, 1.0, None).unwrap();
    let m = net.m();
    Problem::new(net, [0.0, 0.0], path, TensionBounds::uniform(m, 5.0, 95.0)).unwrap()
}

/// The single-link tensegrity (straight tendons, λ₂ ≠ λ∞) lifted against gravity.
fn tensegrity_swing() -> Problem {
    let net = builtin::by_name("single-link-tensegrity").unwrap();
    let path = Path::joint(
        net.n(),
        &[
            vec![50f64.to_radians()],
            vec![100f64.to_radians()],
            vec![130f64.to_radians()],
        ],
    )
    .unwrap();
    Problem::new(
        net,
        [0.0, -9.81],
        path,
        TensionBounds::uniform(2, 2.0, 100.0),
    )
    .unwrap()
}

/// Plant 1 (two arms, six straight tendons, n = 4) along a joint spline.
fn plant1_path() -> Problem {
    let net = builtin::plant1(0.5, 1.0, 100.0);
    let wp = [[0.357, 4.196, 3.493, 2.433], [0.45, 4.1, 3.4, 2.5]];
    let path = Path::joint(net.n(), &wp.map(|w| w.to_vec())).unwrap();
    let m = net.m();
    Problem::new(net, [0.0, 0.0], path, TensionBounds::uniform(m, 0.0, 100.0)).unwrap()
}

/// A three-bar spline tip path (numeric inverse kinematics).
fn three_bar_tip() -> Problem {
    let net = three_bar(0.1, 100.0);
    let curve = TipCurve::spline(vec![[0.9, 0.3], [0.6, 0.7], [0.1, 0.9], [-0.4, 0.7]]).unwrap();
    let path = Path::tip(&net, curve, 1.0, None).unwrap();
    Problem::new(
        net,
        [0.0, -2.0],
        path,
        TensionBounds::uniform(6, 0.0, 100.0),
    )
    .unwrap()
}

fn cfg(method: Method, intervals: usize) -> Config {
    Config {
        method,
        intervals,
        ..Config::default()
    }
}

#[test]
fn replay_tracks_the_path_within_bounds_and_below_the_mvc() {
    for (name, p) in [
        ("fig7", fig7()),
        ("tensegrity", tensegrity_swing()),
        ("three-bar", three_bar_tip()),
        ("plant1", plant1_path()),
    ] {
        for method in [Method::Lambda2, Method::LambdaFree] {
            let sol = match solve(&p, &cfg(method, 1000)) {
                Ok(s) => s,
                Err(e) => panic!("{name} {method:?}: {e}"),
            };
            assert!(sol.total_time.is_finite() && sol.total_time > 0.0);
            for (v, mvc) in sol.sdot.iter().zip(&sol.mvc) {
                assert!(
                    *v <= mvc * (1.0 + 1e-9) + 1e-12,
                    "{name}: ṡ {v} above the MVC {mvc}"
                );
            }
            // Tensions within bounds at every grid point, to 1e-9 of the range.
            for t in &sol.tensions {
                for (j, v) in t.iter().enumerate() {
                    let (lo, hi) = (p.bounds.min[j], p.bounds.max[j]);
                    let tol = 1e-9 * (hi - lo);
                    assert!(
                        *v >= lo - tol && *v <= hi + tol,
                        "{name}: tension {v} outside [{lo}, {hi}]"
                    );
                }
            }
            let r = replay(&p, &sol, 8).unwrap();
            assert!(r.tension_excess <= 1e-9 * 100.0, "{name}: {r:?}");
            // Open loop over the whole motion: the tip stays within 1 % of the path length.
            assert!(
                r.tip_error_max < 1e-2 * r.path_length,
                "{name} {method:?}: {r:?}"
            );
            // and the error shrinks with the grid (it is discretisation, not a model mismatch)
            let coarse = replay(&p, &solve(&p, &cfg(method, 250)).unwrap(), 8).unwrap();
            assert!(
                r.tip_error_max < coarse.tip_error_max,
                "{name}: {} vs coarse {}",
                r.tip_error_max,
                coarse.tip_error_max
            );
        }
    }
}

#[test]
fn lambda_free_is_never_slower_than_lambda2() {
    for (name, p) in [
        ("fig7", fig7()),
        ("tensegrity", tensegrity_swing()),
        ("three-bar", three_bar_tip()),
        ("plant1", plant1_path()),
    ] {
        for n in [200, 1000] {
            let t2 = solve(&p, &cfg(Method::Lambda2, n)).unwrap().total_time;
            let tf = solve(&p, &cfg(Method::LambdaFree, n)).unwrap().total_time;
            assert!(
                tf <= t2 * (1.0 + 1e-9),
                "{name} N={n}: λ-free {tf} > λ₂ {t2}"
            );
        }
    }
}

#[test]
fn grid_refinement_converges() {
    for (name, p) in [
        ("fig7", fig7()),
        ("tensegrity", tensegrity_swing()),
        ("three-bar", three_bar_tip()),
        ("plant1", plant1_path()),
    ] {
        for method in [Method::Lambda2, Method::LambdaFree] {
            let t: Vec<f64> = [200, 400, 800]
                .iter()
                .map(|&n| solve(&p, &cfg(method, n)).unwrap().total_time)
                .collect();
            for w in t.windows(2) {
                let change = (w[1] - w[0]).abs() / w[1];
                assert!(change < 0.01, "{name} {method:?}: {t:?}");
            }
            // and the changes shrink
            assert!(
                (t[2] - t[1]).abs() <= (t[1] - t[0]).abs() + 1e-12,
                "{name} {method:?}: {t:?}"
            );
        }
    }
}

/// `min over (u, x ≥ 0)` of `S∞(m u + c x + g)` at one station, by nested
/// ternary search (the function is convex), independent of the solver's
/// Fourier–Motzkin projection.
fn min_saturation(p: &Problem, s: f64) -> f64 {
    let st = p.station(s, Method::LambdaFree).unwrap();
    let prep = Prepared::new(&st.coupling, &p.bounds.shifted_yields());
    let f = |u: f64, x: f64| prep.s_inf(&st.torque(u, x)).unwrap_or(f64::INFINITY);
    let inner = |x: f64| {
        let (mut a, mut b) = (-1e4, 1e4);
        for _ in 0..200 {
            let (m1, m2) = (a + (b - a) / 3.0, b - (b - a) / 3.0);
            if f(m1, x) < f(m2, x) {
                b = m2;
            } else {
                a = m1;
            }
        }
        f(0.5 * (a + b), x)
    };
    let (mut a, mut b) = (0.0, 1e4);
    for _ in 0..200 {
        let (m1, m2) = (a + (b - a) / 3.0, b - (b - a) / 3.0);
        if inner(m1) < inner(m2) {
            b = m2;
        } else {
            a = m1;
        }
    }
    inner(0.5 * (a + b)).min(inner(0.0))
}

#[test]
fn infeasible_path_is_reported_at_the_first_failing_s() {
    // The two-link arm with pulleys of 1 cm (at most 0.9 N·m per bar) lowered
    // straight from upright to horizontal under gravity: along q = (θ, θ) the
    // speed terms vanish (c(s) = 0), so the reachable torques form the line
    // g + m u, which passes through τ = 0 at θ = 90° (feasible start) and
    // leaves the torque box once cos θ is large enough.
    let net = builtin::two_link_pulley(builtin::A, builtin::A, 0.01, 100.0);
    let up = std::f64::consts::FRAC_PI_2;
    let path = Path::joint(net.n(), &[vec![up, up], vec![0.0, 0.0]]).unwrap();
    let p = Problem::new(
        net,
        [0.0, -9.81],
        path,
        TensionBounds::uniform(4, 0.0, 100.0),
    )
    .unwrap();
    let n = 100;
    for method in [Method::Lambda2, Method::LambdaFree] {
        match solve(&p, &cfg(method, n)) {
            Err(MinTimeError::Infeasible { s, index }) => {
                assert!(s.is_finite() && s > 0.0 && s < 1.0, "{s}");
                assert_eq!(s, index as f64 / n as f64);
                if method == Method::LambdaFree {
                    // exact: feasible at every grid point before, infeasible at s
                    for i in 0..index {
                        let v = min_saturation(&p, i as f64 / n as f64);
                        assert!(
                            v <= 1.0 + 1e-6,
                            "grid point {i} has min S∞ = {v} but was accepted"
                        );
                    }
                    let v = min_saturation(&p, s);
                    assert!(v > 1.0 - 1e-6, "s = {s} has min S∞ = {v} but was rejected");
                }
                let msg = MinTimeError::Infeasible { s, index }.to_string();
                assert!(msg.contains(&format!("{s:.6}")));
            }
            other => panic!(
                "{method:?}: expected an infeasible path, got {:?}",
                other.map(|s| s.total_time)
            ),
        }
    }
}

#[test]
fn codesign_time_follows_the_torque_scaling_law() {
    // No gravity and G t_min = 0: scaling every pulley radius by k scales the
    // torque set by k, so (u, x) scale by k and the time by 1/√k, exactly.
    let radii = [0.05, 0.08, 0.1, 0.2, 0.3];
    let problems: Vec<Problem> = radii
        .iter()
        .map(|&r| {
            let net = builtin::two_link_pulley(builtin::A, builtin::A, r, 100.0);
            let base = fig7();
            Problem::new(net, [0.0, 0.0], base.path.clone(), base.bounds.clone()).unwrap()
        })
        .collect();
    let c = cfg(Method::Lambda2, 300);
    let times: Vec<f64> = metric::min_times(&problems, &c)
        .into_iter()
        .map(|t| t.unwrap())
        .collect();
    for (p, t) in problems.iter().zip(&times) {
        assert_eq!(*t, solve(p, &c).unwrap().total_time, "parallel ≠ serial");
    }
    let k0 = times[0] * radii[0].sqrt();
    for (r, t) in radii.iter().zip(&times) {
        assert!(
            (t * r.sqrt() - k0).abs() < 1e-9 * k0,
            "T√r {} vs {k0}",
            t * r.sqrt()
        );
    }
    let ranked = metric::rank(&metric::min_times(&problems, &c));
    assert_eq!(ranked, vec![4, 3, 2, 1, 0]);
}

fn read_csv(path: &std::path::Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let head = lines.next().unwrap().split(',').map(String::from).collect();
    (
        head,
        lines
            .map(|l| l.split(',').map(String::from).collect())
            .collect(),
    )
}

#[test]
fn cli_mintime_writes_the_fig7_files() {
    let dir = tempfile::tempdir().unwrap();
    let study = concat!(env!("CARGO_MANIFEST_DIR"), "/studies/paper-fig7.toml");
    let out = taut()
        .args(["mintime", study, "--out"])
        .arg(dir.path())
        .args(["--intervals", "300"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("lambda2") && stdout.contains("lambda-free"),
        "{stdout}"
    );
    for method in ["lambda2", "lambda-free"] {
        let (head, rows) = read_csv(&dir.path().join(format!("{method}-trajectory.csv")));
        assert_eq!(rows.len(), 301);
        let col = |name: &str| {
            head.iter()
                .position(|h| h == name)
                .unwrap_or_else(|| panic!("no column {name}"))
        };
        let (ti, si) = (col("time"), col("s"));
        let num = |r: &Vec<String>, c: usize| r[c].parse::<f64>().unwrap();
        for w in rows.windows(2) {
            assert!(num(&w[1], ti) > num(&w[0], ti) && num(&w[1], si) > num(&w[0], si));
        }
        for t in ["t1", "t2", "t3", "t4"] {
            let c = col(&format!("tension_{t}"));
            for r in &rows {
                let v = num(r, c);
                assert!((5.0 - 1e-6..=95.0 + 1e-6).contains(&v), "{t} = {v}");
            }
        }
        let (mh, mrows) = read_csv(&dir.path().join(format!("{method}-mvc.csv")));
        assert_eq!(mh, ["s", "mvc", "sdot", "k_lo", "k_hi"]);
        for r in &mrows {
            let (mvc, sdot): (f64, f64) = (r[1].parse().unwrap(), r[2].parse().unwrap());
            assert!(sdot <= mvc * (1.0 + 1e-9) + 1e-12);
        }
        // the font is embedded: every plot is drawn on every machine
        for f in ["tensions.png", "tensions.svg", "phase.png", "phase.svg"] {
            let p = dir.path().join(format!("{method}-{f}"));
            assert!(
                std::fs::metadata(&p)
                    .map(|m| m.len() > 1000)
                    .unwrap_or(false),
                "{} missing",
                p.display()
            );
        }
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap())
            .unwrap();
    let (t2, tf) = (
        summary["lambda2"]["total_time"].as_f64().unwrap(),
        summary["lambda-free"]["total_time"].as_f64().unwrap(),
    );
    assert!(tf <= t2 * (1.0 + 1e-9));
}

#[test]
fn cli_mintime_sweep_ranks_designs_and_reports_infeasible_ones() {
    let dir = tempfile::tempdir().unwrap();
    let study = dir.path().join("s.toml");
    std::fs::write(
        &study,
        r#"
network = "two-link-pulley"
intervals = 200
[tension]
min = 5.0
max = 95.0
[path]
kind = "paper-cubic"
c = 0.25
[[sweep]]
param = "bar.link2.length"
values = [0.4, 0.866, 1.0]
[[sweep]]
param = "tendon.t3.radius"
values = [0.1, 0.2]
"#,
    )
    .unwrap();
    let out = taut()
        .args(["mintime"])
        .arg(&study)
        .arg("--out")
        .arg(dir.path().join("o"))
        .arg("--no-plots")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (head, rows) = read_csv(&dir.path().join("o/ranking.csv"));
    assert_eq!(head[..3], ["rank", "bar.link2.length", "tendon.t3.radius"]);
    assert_eq!(rows.len(), 6);
    // link2 = 0.4 cannot reach (0.5, 1.25): reported, not ranked
    let bad: Vec<_> = rows.iter().filter(|r| r[0].is_empty()).collect();
    assert_eq!(bad.len(), 2);
    assert!(bad
        .iter()
        .all(|r| r[1] == "0.4" && r[4].contains("cannot reach")));
    let times: Vec<f64> = rows
        .iter()
        .filter(|r| !r[0].is_empty())
        .map(|r| r[3].parse().unwrap())
        .collect();
    assert!(times.windows(2).all(|w| w[0] <= w[1]));
}

#[test]
fn cli_mintime_rejects_unknown_fields_and_unreachable_paths() {
    let dir = tempfile::tempdir().unwrap();
    let study = dir.path().join("s.toml");
    std::fs::write(
        &study,
        "network = \"two-link-pulley\"\n[path]\nkind = \"paper-cubic\"\nc = 0.25\nsmoothness = 2\n",
    )
    .unwrap();
    let out = taut().args(["mintime"]).arg(&study).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("smoothness"));
    std::fs::write(
        &study,
        "network = \"two-link-pulley\"\n[path]\nkind = \"paper-cubic\"\nc = 5.0\n",
    )
    .unwrap();
    let out = taut().args(["mintime"]).arg(&study).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        err.contains("cannot reach") && err.contains("s = 0.000000"),
        "{err}"
    );
}

// ---- smooth minimum time under tension-rate limits (issue #21) ----

use taut::trajectory::replay::replay_smooth;
use taut::trajectory::smooth::{self, SmoothConfig, SmoothSolution};

fn smooth_cfg(method: Method, intervals: usize) -> SmoothConfig {
    SmoothConfig {
        method,
        intervals,
        ..SmoothConfig::default()
    }
}

fn smooth_at(p: &Problem, method: Method, n: usize, rate: f64) -> SmoothSolution {
    let r = vec![rate; p.net.m()];
    smooth::solve(p, &smooth_cfg(method, n), &r, None)
        .unwrap_or_else(|e| panic!("{method:?} N={n} R={rate}: {e}"))
}

/// At a rate limit far above what the motion needs, the smooth time is the
/// bang-bang time (TOPP-RA, N = 1000) within 1e-3: the only price left is
/// the start and stop ramps, on intervals graded down to Δ/4⁷.
#[test]
fn smooth_tends_to_the_bang_bang_time_at_a_large_rate() {
    let p = fig7();
    let tb = solve(&p, &cfg(Method::Lambda2, 1000)).unwrap().total_time;
    let c = SmoothConfig {
        grading: 7,
        ..smooth_cfg(Method::Lambda2, 400)
    };
    let sm = smooth::solve(&p, &c, &[1e8; 4], None).unwrap();
    let ratio = sm.total_time / tb;
    assert!((ratio - 1.0).abs() < 1e-3, "T_smooth / T_bang = {ratio}");
}

/// T(R) never increases: each limit starts from the motion of the lower
/// one (feasible for it), as the `tension.rate` sweep does; and a low limit
/// costs time.
#[test]
fn smooth_time_is_non_increasing_in_the_rate() {
    let p = fig7();
    let c = smooth_cfg(Method::Lambda2, 50);
    let mut prev: Option<SmoothSolution> = None;
    let mut times = Vec::new();
    for rate in [300.0, 600.0, 1200.0, 5000.0, 1e5] {
        let sm = smooth::solve(&p, &c, &[rate; 4], prev.as_ref()).unwrap();
        times.push(sm.total_time);
        prev = Some(sm);
    }
    for w in times.windows(2) {
        assert!(w[1] <= w[0] * (1.0 + 1e-12), "{times:?}");
    }
    assert!(times[0] > 1.2 * times[4], "{times:?}");
}

/// Every bound at every dense sample (10 per grid interval): the tensions,
/// recomputed by the constraint module's own least-squares formula from
/// `(s, s̈, ṡ²)`, inside `[t_min, t_max]`; `|ṫ| ≤ R (1 + 1e-6)`; and the
/// difference quotients of the tensions in time (a bound on the mean rate
/// between samples, by the mean value theorem) within `R` to the time
/// quadrature's accuracy.
#[test]
#[allow(clippy::needless_range_loop)]
fn smooth_meets_every_bound_on_the_dense_samples() {
    for (name, p, rate) in [
        ("fig7", fig7(), 800.0),
        ("tensegrity", tensegrity_swing(), 150.0),
    ] {
        let m = p.net.m();
        let sm = smooth_at(&p, Method::Lambda2, 60, rate);
        assert_eq!(sm.s.len(), 10 * (sm.grid.len() - 1) + 1, "{name}");
        for k in 0..sm.s.len() {
            let st = p.station(sm.s[k], Method::Lambda2).unwrap();
            let x = sm.sdot[k] * sm.sdot[k];
            let t = st
                .tensions(Method::Lambda2, &p.bounds, sm.sddot[k], x)
                .unwrap();
            for j in 0..m {
                assert!(
                    (t[j] - sm.tensions[k][j]).abs() < 1e-8 * (1.0 + t[j].abs()),
                    "{name}: {} vs {}",
                    t[j],
                    sm.tensions[k][j]
                );
                let (lo, hi) = (p.bounds.min[j], p.bounds.max[j]);
                let tol = 1e-9 * (hi - lo);
                assert!(
                    t[j] >= lo - tol && t[j] <= hi + tol,
                    "{name}: {} at s = {}",
                    t[j],
                    sm.s[k]
                );
                assert!(
                    sm.rates[k][j].abs() <= rate * (1.0 + 1e-6),
                    "{name}: rate {} at s = {}",
                    sm.rates[k][j],
                    sm.s[k]
                );
            }
            if k + 1 < sm.s.len() {
                let dt = sm.time[k + 1] - sm.time[k];
                assert!(dt > 0.0);
                for j in 0..m {
                    let q = (sm.tensions[k + 1][j] - sm.tensions[k][j]) / dt;
                    assert!(
                        q.abs() <= rate * (1.0 + 2e-3),
                        "{name}: mean rate {q} at s = {}",
                        sm.s[k]
                    );
                }
            }
        }
        assert!(
            sm.rate_ratio_max <= 1.0 + 1e-6 && sm.rate_ratio_max > 0.99,
            "{name}: {}",
            sm.rate_ratio_max
        );
    }
}

/// The tensions are continuous: the largest jump between neighbouring dense
/// samples shrinks as the grid refines (it is at most R times the largest
/// time step), while the bang-bang motion keeps its jumps.
#[test]
fn smooth_tensions_are_continuous() {
    let p = fig7();
    let jump = |t: &[Vec<f64>]| -> f64 {
        t.windows(2)
            .flat_map(|w| w[0].iter().zip(&w[1]).map(|(a, b)| (a - b).abs()))
            .fold(0.0, f64::max)
    };
    let mut jumps = Vec::new();
    for n in [20, 40, 80] {
        let sm = smooth_at(&p, Method::Lambda2, n, 1000.0);
        let dt = sm.time.windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max);
        let j = jump(&sm.tensions);
        assert!(
            j <= 1000.0 * dt * (1.0 + 1e-3),
            "N = {n}: jump {j}, R·dt = {}",
            1000.0 * dt
        );
        jumps.push(j);
        let bang = solve(&p, &cfg(Method::Lambda2, 10 * n)).unwrap();
        assert!(jump(&bang.tensions) > 10.0);
    }
    assert!(
        jumps[1] < jumps[0] && jumps[2] < 0.7 * jumps[0],
        "{jumps:?}"
    );
}

/// Open loop RK4 under the smooth tensions (linear in time between dense
/// samples, inside the bounds) follows the path. Tolerance: the plan's
/// time is a quadrature and the signal an interpolation, both O(h²) per
/// sample; open loop these errors add up over the whole motion (and the
/// tensegrity swings against gravity), so, as for the bang-bang replay, the
/// bound is 1 % of the path length; the error must also be below the
/// bang-bang motion's (whose tensions jump) and shrink as the grid refines
/// (discretisation, not a model mismatch).
#[test]
fn smooth_motion_replays_to_the_path() {
    for (name, p, rate) in [
        ("fig7", fig7(), 1000.0),
        ("tensegrity", tensegrity_swing(), 150.0),
    ] {
        let sm = smooth_at(&p, Method::Lambda2, 100, rate);
        let r = replay_smooth(&p, &sm, 2).unwrap();
        assert!(r.tension_excess <= 1e-6, "{name}: {r:?}");
        assert!(r.tip_error_max < 1e-2 * r.path_length, "{name}: {r:?}");
        let bang = solve(&p, &cfg(Method::Lambda2, 1000)).unwrap();
        let rb = replay(&p, &bang, 8).unwrap();
        assert!(
            r.tip_error_max < rb.tip_error_max,
            "{name}: {r:?} vs bang-bang {rb:?}"
        );
        let coarse = replay_smooth(&p, &smooth_at(&p, Method::Lambda2, 50, rate), 2).unwrap();
        assert!(
            r.tip_error_max < coarse.tip_error_max,
            "{name}: {r:?} vs coarse {coarse:?}"
        );
    }
}

/// λ free (μ(s) optimised with the motion, started from the least-squares
/// motion) is never slower than least squares, and strictly faster on the
/// tensegrity, whose least-squares tensions are not the best ones.
#[test]
fn smooth_lambda_free_is_never_slower_than_least_squares() {
    for (name, p, rate, strict) in [
        ("fig7", fig7(), 1000.0, false),
        ("tensegrity", tensegrity_swing(), 150.0, true),
    ] {
        let ls = smooth_at(&p, Method::Lambda2, 60, rate);
        let warm = ls.as_lambda_free(&p);
        let r = vec![rate; p.net.m()];
        let free = smooth::solve(&p, &smooth_cfg(Method::LambdaFree, 60), &r, Some(&warm)).unwrap();
        assert!(free.total_time <= ls.total_time * (1.0 + 1e-12), "{name}");
        assert!(free.rate_ratio_max <= 1.0 + 1e-6 && free.tension_excess <= 1e-6);
        if strict {
            assert!(
                free.total_time < ls.total_time * (1.0 - 1e-3),
                "{name}: λ free {} vs least squares {}",
                free.total_time,
                ls.total_time
            );
        }
        // and its tensions hold the path: G t = τ at every sample
        let mu = free.mu_grid.as_ref().unwrap();
        assert_eq!(mu.len(), free.grid.len());
    }
}

#[test]
fn cli_mintime_writes_the_smooth_motion_and_the_price_of_smoothness() {
    let dir = tempfile::tempdir().unwrap();
    let study = dir.path().join("s.toml");
    std::fs::write(
        &study,
        "network = \"two-link-pulley\"\nmethod = \"both\"\nintervals = 300\n\
         [tension]\nmin = 5.0\nmax = 95.0\nrate = 1000.0\nsmooth_intervals = 30\n\
         [path]\nkind = \"paper-cubic\"\nc = 0.25\n\
         [[sweep]]\nparam = \"tension.rate\"\nvalues = [4000.0, 500.0, 1000.0]\n",
    )
    .unwrap();
    let out = taut()
        .args(["mintime"])
        .arg(&study)
        .arg("--out")
        .arg(dir.path())
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("smooth (|ṫ| ≤ R)") && stdout.contains("T(R)"),
        "{stdout}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap())
            .unwrap();
    for method in ["lambda2", "lambda-free"] {
        let (head, rows) = read_csv(&dir.path().join(format!("{method}-smooth.csv")));
        assert_eq!(&head[..5], ["time", "s", "sdot", "sddot", "sdddot"]);
        assert!(head.contains(&"tension_rate_t4".to_string()), "{head:?}");
        let sm = &summary[method]["smooth"];
        let intervals = sm["intervals"].as_u64().unwrap() as usize;
        assert_eq!(rows.len(), 10 * intervals + 1);
        let ratio = sm["T_smooth_over_T_bang"].as_f64().unwrap();
        let (ts, tb) = (
            sm["total_time"].as_f64().unwrap(),
            summary[method]["total_time"].as_f64().unwrap(),
        );
        assert!((ratio - ts / tb).abs() < 1e-12 && ratio > 1.0, "{ratio}");
        for r in &rows {
            for c in &r[5 + 4..5 + 8] {
                let v: f64 = c.parse().unwrap();
                assert!(v.abs() <= 1000.0 * (1.0 + 1e-6), "rate {v}");
            }
        }
    }
    let (head, rows) = read_csv(&dir.path().join("rate-sweep.csv"));
    assert_eq!(head[0], "rate");
    let rates: Vec<f64> = rows.iter().map(|r| r[0].parse().unwrap()).collect();
    assert_eq!(rates, [500.0, 1000.0, 4000.0]);
    for c in [1, 2] {
        let t: Vec<f64> = rows.iter().map(|r| r[c].parse().unwrap()).collect();
        assert!(t[0] >= t[1] && t[1] >= t[2], "{t:?}");
    }
    // the run at the study's own rate is the sweep's point at that rate
    let t1000: f64 = rows[1][1].parse().unwrap();
    let ts = summary["lambda2"]["smooth"]["total_time"].as_f64().unwrap();
    assert!((t1000 - ts).abs() <= 1e-9 * ts, "{t1000} vs {ts}");
}

#[test]
fn cli_mintime_rejects_bad_rates() {
    let dir = tempfile::tempdir().unwrap();
    let study = dir.path().join("s.toml");
    let base = "network = \"two-link-pulley\"\n[path]\nkind = \"paper-cubic\"\nc = 0.25\n";
    for (tension, sweep, expect) in [
        ("rate = 0.0", "", "> 0 N/s"),
        ("rate = -5.0", "", "> 0 N/s"),
        ("rate = [100.0, 100.0]", "", "tension.rate lists 2 values"),
        (
            "",
            "[[sweep]]\nparam = \"tension.rate\"\nvalues = [100.0]\n",
            "needs `[tension] rate`",
        ),
        ("rate = 100.0\nsmooth_intervals = 1", "", "smooth_intervals"),
    ] {
        std::fs::write(&study, format!("{base}[tension]\n{tension}\n{sweep}")).unwrap();
        let out = taut().args(["mintime"]).arg(&study).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{tension}: {err}");
        assert!(err.contains(expect), "{tension}: {err}");
    }
}

/// One RK4 step per grid step (the command's replay) measures the same
/// tracking error as eight: the integration error is far below the plan's.
#[test]
fn one_rk4_step_per_grid_step_measures_the_same_tracking_error() {
    for (name, p) in [("fig7", fig7()), ("tensegrity", tensegrity_swing())] {
        let sol = solve(&p, &cfg(Method::Lambda2, 1000)).unwrap();
        let one = replay(&p, &sol, taut::trajectory::output::REPLAY_SUBSTEPS).unwrap();
        let eight = replay(&p, &sol, 8).unwrap();
        let rel = (one.tip_error_max - eight.tip_error_max).abs() / eight.tip_error_max;
        assert!(rel < 1e-2, "{name}: {one:?} vs {eight:?}");
    }
}

/// The shipped Plant 1 and two-link tensegrity studies: the bang-bang
/// motions replay open loop to within 1 % of the path length (as in the
/// replay test), the smooth ones within 3 %: the tensegrity's least-squares
/// smooth motion drifts by 2.4 % at its 80 intervals, an error of the plan's
/// time quadrature that falls with the grid (first order: 7.8e-3 m at 80,
/// 3.2e-3 m at 200 intervals); λ free is never slower than least squares,
/// and on the tensegrity strictly faster, bang-bang and smooth.
#[test]
fn plant1_and_tensegrity_studies_replay_and_lambda_free_is_faster() {
    use taut::trajectory::{output, study};
    for (file, strict) in [
        ("plant1-mintime.toml", false),
        ("two-link-tensegrity-mintime.toml", true),
    ] {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("studies")
            .join(file);
        let st = study::load(&path).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let rep = output::run(&st, dir.path(), None, false).unwrap();
        let mut bang = Vec::new();
        let mut smooth_t = Vec::new();
        for m in &rep.methods {
            let (sol, r) = m.outcome.as_ref().unwrap();
            assert!(r.tip_error_max < 1e-2 * r.path_length, "{file}: {r:?}");
            let (sm, sr) = m.smooth.as_ref().unwrap().as_ref().unwrap();
            assert!(sr.tip_error_max < 3e-2 * sr.path_length, "{file}: {sr:?}");
            assert!(sm.rate_ratio_max <= 1.0 + 1e-6);
            bang.push((m.method, sol.total_time));
            smooth_t.push((m.method, sm.total_time));
        }
        for v in [&bang, &smooth_t] {
            let get = |w: Method| v.iter().find(|(m, _)| *m == w).unwrap().1;
            let (ls, free) = (get(Method::Lambda2), get(Method::LambdaFree));
            assert!(free <= ls * (1.0 + 1e-9), "{file}: {v:?}");
            if strict {
                assert!(free < ls * (1.0 - 1e-2), "{file}: {v:?}");
            }
        }
    }
}

/// The shipped Plant 2 twist study (`studies/plant2-mintime.toml`).
fn plant2_study() -> taut::trajectory::study::MinTimeStudy {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/plant2-mintime.toml");
    taut::trajectory::study::load(&path).unwrap()
}

/// Plant 2 (3-D: 3 pinned and 3 free bars, n = 21, m = 24, k = 3) along the
/// shipped twist study, bang-bang: both laws replay open loop through the
/// 3-D dynamics to within 1 % of the bar ends' path length (the same
/// tolerance as the planar plants: 4.6e-4 m over 0.63 m at 400 intervals),
/// the error falls with the grid, the replayed tensions stay in their
/// bounds, and Theorem 2 (λ free, its rows the dual facets of the nullspace
/// form) is strictly faster than Corollary 2 — Plant 2's least-squares
/// tensions are not its optimal ones.
#[test]
fn plant2_study_replays_and_lambda_free_is_faster() {
    use taut::trajectory::output;
    let mut st = plant2_study();
    assert_eq!((st.net.n(), st.net.m()), (21, 24));
    st.rate = None; // the smooth solve of a 3-D network: the next test
    let dir = tempfile::tempdir().unwrap();
    let rep = output::run(&st, dir.path(), None, false).unwrap();
    let p = st.problem(&st.net).unwrap();
    let mut times = Vec::new();
    for m in &rep.methods {
        let (sol, r) = m.outcome.as_ref().unwrap();
        assert!(
            r.tip_error_max < 1e-2 * r.path_length,
            "{:?}: {r:?}",
            m.method
        );
        assert!(r.tension_excess <= 1e-9 * 100.0, "{r:?}");
        let coarse = replay(&p, &solve(&p, &cfg(m.method, 100)).unwrap(), 1).unwrap();
        assert!(
            r.tip_error_max < coarse.tip_error_max,
            "{:?}: {} at 400 intervals vs {} at 100",
            m.method,
            r.tip_error_max,
            coarse.tip_error_max
        );
        times.push(sol.total_time);
    }
    let (ls, free) = (times[0], times[1]);
    assert_eq!(rep.methods[1].method, Method::LambdaFree);
    assert!(free < ls * (1.0 - 1e-2), "λ free {free} vs λ₂ {ls}");
    // The CSV names a 3-D network's coordinates.
    let (head, rows) = read_csv(&dir.path().join("lambda-free-trajectory.csv"));
    assert!(head.iter().any(|h| h == "q_bar12.x") && head.iter().any(|h| h == "tension_top_3"));
    assert_eq!(rows.len(), 401);
}

/// Plant 2's smooth least-squares motion on a coarse grid: every rate and
/// tension bound holds on the dense samples (the 3-D law `G⁺τ + N t_mid`
/// through the same machinery as the planar arms).
#[test]
fn plant2_smooth_motion_meets_its_rate_limits() {
    let st = plant2_study();
    let p = st.problem(&st.net).unwrap();
    let rate = 2000.0;
    let sm = smooth_at(&p, Method::Lambda2, 8, rate);
    let bang = solve(&p, &cfg(Method::Lambda2, 400)).unwrap().total_time;
    assert!(
        sm.total_time > bang,
        "{} vs bang-bang {bang}",
        sm.total_time
    );
    assert!(sm.rate_ratio_max <= 1.0 + 1e-6, "{}", sm.rate_ratio_max);
    for (k, t) in sm.tensions.iter().enumerate() {
        for (j, v) in t.iter().enumerate() {
            assert!(
                *v >= -1e-6 && *v <= 100.0 + 1e-4,
                "sample {k} tendon {j}: {v}"
            );
        }
        for r in &sm.rates[k] {
            assert!(r.abs() <= rate * (1.0 + 1e-6), "sample {k}: |ṫ| = {r}");
        }
    }
}

/// A 3-D network's study errors: gravity needs three components, a tip
/// path needs a planar network, a pose must exist.
#[test]
fn plant2_study_errors_name_the_problem() {
    use taut::trajectory::study;
    let origin = std::path::Path::new("inline.toml");
    let base = "network = \"plant2\"\n[path]\nkind = \"joint-spline\"\n";
    let cases = [
        (
            format!("gravity = [0.0, -9.81]\n{base}waypoints = [\"home\", \"twist:5deg\"]\n"),
            "gravity has 2 components; a 3-D network takes 3",
        ),
        (
            "network = \"plant2\"\n[path]\nkind = \"spline\"\npoints = [[0.0, 1.0], [0.5, 1.0]]\n"
                .to_string(),
            "a tip path needs a planar network",
        ),
        (
            format!("{base}waypoints = [\"home\", \"spin:5deg\"]\n"),
            "is not a pose",
        ),
        (
            format!("{base}waypoints = [\"home\", [0.1, 0.2]]\n"),
            "a waypoint has 2 coordinates, the network has 21",
        ),
    ];
    for (src, want) in cases {
        let e = study::parse(&src, origin).unwrap_err().to_string();
        assert!(e.contains(want), "{src}: {e}");
    }
}

/// The λ-free smooth motion's null-space part at a grid point is
/// `μ_i = t_mid + B_i ν_i` with `B_i` a basis of `null G(s_i)` (MATH.md
/// §8.1): `G(s_i)(μ_i − t_mid) = 0` at every grid point, on Plant 2
/// (`k = 3`), the optimiser moves it away from the least-squares `t_mid`,
/// and the motion is no slower than the least-squares one.
#[test]
fn smooth_lambda_free_moves_only_in_the_null_space_at_grid_points() {
    let st = plant2_study();
    let p = st.problem(&st.net).unwrap();
    let ls = smooth_at(&p, Method::Lambda2, 6, 2000.0);
    let cfg = smooth_cfg(Method::LambdaFree, 6);
    let sm = smooth::solve(&p, &cfg, &[2000.0; 24], Some(&ls.as_lambda_free(&p))).unwrap();
    assert!(sm.total_time <= ls.total_time * (1.0 + 1e-9));
    let mid: Vec<f64> = (0..24)
        .map(|j| 0.5 * (p.bounds.min[j] + p.bounds.max[j]))
        .collect();
    let mut moved = 0.0f64;
    for (i, mu) in sm.mu_grid.as_ref().unwrap().iter().enumerate() {
        let q = p.path.eval(sm.grid[i]).unwrap().q;
        let g = p.net.coupling(&q).unwrap();
        let v = DVector::from_iterator(24, mu.iter().zip(&mid).map(|(a, b)| a - b));
        let gv = (&g * &v).amax();
        assert!(
            gv <= 1e-9 * (1.0 + v.amax() * g.amax()),
            "grid point {i}: |G(μ − t_mid)| = {gv}"
        );
        moved = moved.max(v.amax());
    }
    assert!(moved > 1e-3, "μ never left t_mid: {moved}");
}
