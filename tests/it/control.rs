//! Feedback simulation (MATH.md §9), each property checked against
//! an independent computation: the LP for the min-max tensions and for
//! whether a torque needs clipping, closed-form equilibria of the closed
//! loop for the steady errors, a hand-computed `ḡ`, the forward dynamics
//! for the closed-loop decomposition, and RK4's order of accuracy.

use crate::common::taut;
use nalgebra::DVector;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use taut::control::sim::{Integrator, SimConfig, Simulation};
use taut::control::{
    diagnose, simulate, study, Controller, Disturbance, Gains, Model, Plant, Reference, Robust,
    TensionRule,
};
use taut::lp::{self, LpOutcome};
use taut::model::{builtin, Network};
use taut::trajectory::TensionBounds;

const LAMBDA: f64 = 20.0;
const K_R: f64 = 2.0;

fn arm() -> Network {
    builtin::by_name("two-link-pulley").unwrap()
}

fn model() -> Model {
    Model::new(arm(), [0.0, 0.0], TensionBounds::uniform(4, 5.0, 95.0)).unwrap()
}

fn controller(k_d: f64, robust: Robust) -> Controller {
    Controller {
        model: model(),
        gains: Gains {
            lambda: vec![LAMBDA; 2],
            k_r: vec![K_R; 2],
            k_d,
            robust,
            rule: TensionRule::MinMax,
        },
    }
}

/// A smooth reference well inside the tension bounds (≈ 4 N·m of the 9 N·m
/// each joint can take).
fn sine(duration: f64) -> Reference {
    Reference::Sine {
        center: vec![0.6, 1.6],
        amplitude: vec![0.3, 0.4],
        frequency: 0.5,
        duration,
    }
}

/// A rest-to-rest joint motion (minimum-jerk timing), ≈ 3 N·m peak.
fn timed(duration: f64) -> Reference {
    Reference::Timed {
        path: taut::trajectory::Path::joint(2, &[vec![0.4, 1.2], vec![0.9, 2.0]]).unwrap(),
        duration,
    }
}

fn rk4(step: f64, hold: f64, initial_error: [f64; 2]) -> SimConfig {
    SimConfig {
        integrator: Integrator::Rk4 { step },
        hold,
        initial_error: initial_error.to_vec(),
    }
}

/// The plant with heavier bars, tendon gain errors and a disturbance.
fn uncertain_plant(eps: [f64; 4], disturbance: Disturbance) -> Plant {
    let mut net = arm();
    for b in &mut net.chains[0].bars {
        b.mass *= 1.2;
        b.inertia *= 1.2;
    }
    Plant::new(
        net,
        [0.0, 0.0],
        eps.iter().map(|e| 1.0 + e).collect(),
        disturbance,
    )
    .unwrap()
}

/// `max ‖z‖∞` over the samples with `time ≥ from`.
fn z_after(sim: &Simulation, from: f64) -> f64 {
    sim.samples
        .iter()
        .filter(|s| s.time >= from)
        .map(|s| s.z_norm())
        .fold(0.0, f64::max)
}

fn lp_s_inf(g: &nalgebra::DMatrix<f64>, tau: &[f64], bounds: &TensionBounds) -> f64 {
    let shifted = DVector::from_column_slice(tau) - bounds.torque_offset(g);
    match lp::s_inf(g, &bounds.shifted_yields(), shifted.as_slice()) {
        LpOutcome::Solved { s_inf, .. } => s_inf,
        other => panic!("LP failed: {other:?}"),
    }
}

#[test]
fn exact_model_tracks_to_integration_accuracy() {
    let ctl = controller(0.0, Robust::Sign);
    let plant = Plant::exact(&ctl.model);
    let reference = sine(2.0);
    let run = |h: f64| simulate(&plant, &ctl, &reference, &rk4(h, 0.0, [0.0, 0.0])).unwrap();
    let coarse = run(0.02);
    let fine = run(0.01);
    let (e1, e2) = (coarse.summary.z_max, fine.summary.z_max);
    eprintln!(
        "exact model: max |z| = {e1:.3e} (h = 0.02), {e2:.3e} (h = 0.01), ratio {:.2}",
        e1 / e2
    );
    // The exact closed-loop solution is z ≡ 0: what remains is RK4's global
    // error, O(h⁴): halving h divides it by ≈ 16.
    assert!(e2 < 1e-6, "max |z| = {e2:e}");
    assert!((10.0..24.0).contains(&(e1 / e2)), "ratio {}", e1 / e2);
    assert_eq!(fine.summary.clips, 0);
    assert!(fine.summary.g_bar < 1e-12);
    assert!(fine.summary.dt_max < 1e-9, "d_t = {}", fine.summary.dt_max);
    assert!(fine.summary.condition_holds);
    // The commanded tensions are the S∞-optimal ones for the feedforward
    // torque M q̈_d + V q̇_d + g: their saturation equals the LP's.
    let dynm = &ctl.model.dynamics;
    for s in fine.samples.iter().step_by(20) {
        let rp = reference.eval(s.time).unwrap();
        let tau_ff = dynm.mass_matrix(&rp.q) * DVector::from_column_slice(&rp.qdd)
            + dynm.coriolis_times(&rp.q, &rp.qd)
            + dynm.gravity_torque(&rp.q);
        let g = ctl.model.net.coupling(&rp.q).unwrap();
        let want = lp_s_inf(&g, tau_ff.as_slice(), &ctl.model.bounds);
        assert!(
            (s.s_cmd - want).abs() < 1e-5,
            "t = {}: S = {} vs LP {}",
            s.time,
            s.s_cmd,
            want
        );
        // And the law produces exactly the commanded torque through Ĝ.
        let back = &g * DVector::from_column_slice(&s.t_cmd);
        for k in 0..2 {
            assert!((back[k] - s.tau[k]).abs() < 1e-9);
        }
    }
}

#[test]
fn adaptive_integrator_agrees_with_fine_rk4() {
    let ctl = controller(
        1.5,
        Robust::Saturation {
            boundary_layer: 0.05,
        },
    );
    let plant = uncertain_plant(
        [0.04, -0.02, -0.03, 0.01],
        Disturbance::Signal {
            constant: vec![0.3, -0.2],
            amplitude: vec![0.2, 0.1],
            frequency: 2.0,
            phase: 0.0,
        },
    );
    let reference = sine(1.0);
    let fixed = simulate(&plant, &ctl, &reference, &rk4(1e-4, 0.2, [0.01, -0.01])).unwrap();
    let adaptive = simulate(
        &plant,
        &ctl,
        &reference,
        &SimConfig {
            integrator: Integrator::Adaptive {
                rtol: 1e-10,
                atol: 1e-12,
                output_step: 0.01,
                max_step: 0.01,
            },
            hold: 0.2,
            initial_error: vec![0.01, -0.01],
        },
    )
    .unwrap();
    let (a, b) = (
        fixed.samples.last().unwrap(),
        adaptive.samples.last().unwrap(),
    );
    assert_eq!(a.time, b.time);
    let d =
        a.q.iter()
            .zip(&b.q)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
    eprintln!(
        "adaptive: {} steps ({} rejected) vs rk4 {} steps; final |Δq| = {d:.3e}",
        adaptive.summary.steps, adaptive.summary.rejected_steps, fixed.summary.steps
    );
    assert!(d < 1e-8, "final q differ by {d:e}");
    assert!(adaptive.summary.steps < fixed.summary.steps / 5);
}

#[test]
fn gain_condition_met_converges_zero_gain_does_not() {
    let eps = [0.04, -0.02, -0.03, 0.01];
    let dist = Disturbance::Signal {
        constant: vec![0.6, -0.4],
        amplitude: vec![0.2, 0.1],
        frequency: 2.0,
        phase: 0.0,
    };
    let plant = uncertain_plant(eps, dist);
    let reference = timed(2.0);
    let cfg = rk4(1e-4, 1.5, [0.0, 0.0]);
    let robust = simulate(&plant, &controller(1.0, Robust::Sign), &reference, &cfg).unwrap();
    let none = simulate(&plant, &controller(0.0, Robust::Sign), &reference, &cfg).unwrap();
    let s = &robust.summary;
    // ḡ by hand: Ĝ = r[[1, −1, 0, 0], [0, 0, 1, −1]], G = Ĝ diag(1 + ε), so
    // G Ĝ⁺ = diag(1 + (ε₁ + ε₂)/2, 1 + (ε₃ + ε₄)/2).
    let g_bar = (0.5 * (eps[0] + eps[1]))
        .abs()
        .max((0.5 * (eps[2] + eps[3])).abs());
    assert!(
        (s.g_bar - g_bar).abs() < 1e-12,
        "ḡ = {} vs {g_bar}",
        s.g_bar
    );
    eprintln!(
        "k_d = 1: ḡ = {:.4}, max ‖d_t‖ = {:.4}, required {:.4}; z after 3 s: {:.3e} (k_d = 1), {:.3e} (k_d = 0)",
        s.g_bar,
        s.dt_max,
        s.k_required.unwrap(),
        z_after(&robust, 3.0),
        z_after(&none, 3.0)
    );
    assert!(s.condition_holds, "k_d = 1 < required {:?}", s.k_required);
    assert!(s.dt_max > plant.disturbance.bound() * 0.5);
    assert_eq!(s.clips, 0, "the Lyapunov argument needs unclipped tensions");
    // Converges: over the last half second the error stays below 1e-4 rad.
    const BOUND: f64 = 1e-4;
    assert!(z_after(&robust, 3.0) < BOUND);
    assert!(robust.summary.z_end < BOUND);
    // Without the robust term the same disturbance keeps the error large.
    assert!(z_after(&none, 3.0) > 10.0 * BOUND);
    assert!(!none.summary.condition_holds);
}

#[test]
fn zero_gain_steady_error_matches_the_closed_loop_equilibrium() {
    // Exact model, constant d_w, k_d = 0: at rest r = Λz and τ = −K_rΛz,
    // so the plant's balance τ = d_w gives z = −(K_rΛ)⁻¹ d_w.
    let d = [0.3, -0.2];
    let ctl = controller(0.0, Robust::Sign);
    let mut plant = Plant::exact(&ctl.model);
    plant.disturbance = Disturbance::Signal {
        constant: d.to_vec(),
        amplitude: vec![0.0; 2],
        frequency: 0.0,
        phase: 0.0,
    };
    let sim = simulate(&plant, &ctl, &timed(1.0), &rk4(1e-3, 15.0, [0.0, 0.0])).unwrap();
    let last = sim.samples.last().unwrap();
    for (k, (z, dk)) in last.z.iter().zip(d).enumerate() {
        let want = -dk / (K_R * LAMBDA);
        assert!(
            (z - want).abs() < 1e-5 * want.abs(),
            "z[{k}] = {z} vs {want}"
        );
    }
}

#[test]
fn opposing_disturbance_defeats_a_gain_below_condition() {
    // d_w = −δ sgn(r) pushes r away from 0. With k_d < δ the loop settles
    // where K_r r balances (δ − k_d) sgn r: |r| = (δ − k_d)/K_r, z = r/Λ.
    let delta = 0.5;
    let ctl_of = |k_d| controller(k_d, Robust::Sign);
    let mut plant = Plant::exact(&ctl_of(0.0).model);
    plant.disturbance = Disturbance::Opposing {
        magnitude: vec![delta; 2],
    };
    let z0 = [1e-3, -1e-3];
    let cfg = rk4(1e-4, 4.0, z0);
    let reference = timed(1.0);
    let below = simulate(&plant, &ctl_of(0.25), &reference, &cfg).unwrap();
    let above = simulate(&plant, &ctl_of(0.75), &reference, &cfg).unwrap();
    let zero = simulate(&plant, &ctl_of(0.0), &reference, &cfg).unwrap();
    let req = below.summary.k_required.unwrap();
    assert!((req - delta).abs() < 1e-9, "required k_d = {req}");
    assert!(!below.summary.condition_holds);
    assert!(above.summary.condition_holds);
    let predict = |k_d: f64| (delta - k_d) / (K_R * LAMBDA);
    for (sim, k_d) in [(&below, 0.25), (&zero, 0.0)] {
        let last = sim.samples.last().unwrap();
        for k in 0..2 {
            assert!(
                (last.z[k].abs() - predict(k_d)).abs() < 0.01 * predict(k_d),
                "k_d = {k_d}: z[{k}] = {} vs ±{}",
                last.z[k],
                predict(k_d)
            );
        }
    }
    eprintln!(
        "opposing δ = 0.5: z_end = {:.3e} (k_d = 0), {:.3e} (0.25), {:.3e} (0.75); z0 = 1e-3",
        zero.summary.z_end, below.summary.z_end, above.summary.z_end
    );
    // The error grows from its initial value when k_d is below (5) …
    assert!(below.summary.z_end > 4.0 * 1e-3);
    assert!(zero.summary.z_end > below.summary.z_end);
    // … and decays when it meets it.
    assert!(above.summary.z_end < 1e-4);
}

fn mintime_study(time_scale: f64) -> study::SimStudy {
    let origin =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/test-feedback.toml");
    let src = format!(
        r#"
title = "faster"
[reference]
kind = "mintime"
study = "paper-fig7.toml"
method = "lambda2"
time_scale = {time_scale}
intervals = 1000
[controller]
lambda = 20.0
k_r = 2.0
k_d = 0.0
[simulation]
step = 1e-3
hold = 0.2
"#
    );
    study::parse(&src, &origin).unwrap()
}

#[test]
fn faster_than_minimum_time_saturates_and_clips_are_counted() {
    let run = |scale: f64| {
        let st = mintime_study(scale);
        let sim = simulate(&st.plant, &st.controller, &st.reference, &st.config).unwrap();
        (st, sim)
    };
    let (_, slow) = run(1.1);
    let (_, planned) = run(1.0);
    let (st, fast) = run(0.7);
    let (w, p, f) = (&slow.summary, &planned.summary, &fast.summary);
    eprintln!(
        "time scale 1.1: max S = {:.4}, {} clips; 1: max S = {:.4}, {} clips; 0.7: max S = {:.4}, {} clips in {} events, {:.4} s",
        w.s_max,
        w.clips,
        p.s_max,
        p.clips,
        f.s_max,
        f.clips,
        f.events.len(),
        f.saturated_time
    );
    // Slower than the plan leaves a margin: nothing clips. (At exactly the
    // minimum time the plan has no margin: between grid points, and on the
    // step that crosses a switching point, its piecewise-constant s̈ asks
    // slightly more than the bounds, so clipping starts there and the
    // feedback that follows asks more still.)
    assert!(w.s_max < 1.0, "10 % slower needs S = {}", w.s_max);
    assert_eq!(w.clips, 0);
    assert!(f.s_max > 1.2);
    assert!(f.clips > p.clips && f.clips > 100);
    assert!(!f.events.is_empty() && f.saturated_time > 0.0);
    let b = &st.controller.model.bounds;
    let mut recount = 0;
    for s in &fast.samples {
        for j in 0..4 {
            // Applied tensions respect the bounds, always.
            assert!(s.t_applied[j] >= b.min[j] && s.t_applied[j] <= b.max[j]);
            let tol = taut::control::CLIP_RTOL * (b.max[j] - b.min[j]);
            let out = s.t_cmd[j] < b.min[j] - tol || s.t_cmd[j] > b.max[j] + tol;
            assert_eq!(out, s.clipped[j], "t = {}, tendon {j}", s.time);
            recount += out as usize;
        }
    }
    assert_eq!(recount, f.clips);
    assert_eq!(f.clips, f.clips_per_tendon.iter().sum::<usize>());
    let durations: f64 = f.events.iter().map(|e| e.duration).sum();
    assert!((durations - f.saturated_time).abs() < 1e-12);
    // Clipping happens exactly where the LP says no admissible tension
    // produces the commanded torque (k_d = 0: τ_c = τ).
    let mut checked = 0;
    for s in fast.samples.iter().step_by(7) {
        let g = st.controller.model.net.coupling(&s.q).unwrap();
        let lp = lp_s_inf(&g, &s.tau, b);
        assert!(
            (lp - s.s_cmd).abs() < 1e-6 * lp.max(1.0),
            "S {} vs LP {lp}",
            s.s_cmd
        );
        let any = s.clipped.iter().any(|c| *c);
        if lp > 1.0 + 1e-6 {
            assert!(any, "t = {}: S∞ = {lp} but nothing clipped", s.time);
            checked += 1;
        } else if lp < 1.0 - 1e-6 {
            assert!(!any, "t = {}: S∞ = {lp} but clipped", s.time);
        }
    }
    assert!(checked > 5);
}

#[test]
fn closed_loop_decomposition_matches_the_forward_dynamics() {
    // M ṙ = −K_r r − V r − d_t + G u_r + G(t_a − t), with ṙ from the plant.
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let plant = uncertain_plant(
        [0.05, -0.03, 0.02, 0.04],
        Disturbance::Signal {
            constant: vec![0.2, 0.1],
            amplitude: vec![0.3, -0.2],
            frequency: 1.3,
            phase: 0.4,
        },
    );
    let reference = sine(2.0);
    let mut clipped = 0;
    for (i, rule) in [TensionRule::MinMax, TensionRule::LeastSquares]
        .iter()
        .cycle()
        .take(200)
        .enumerate()
    {
        let mut ctl = controller(
            rng.gen_range(0.0..2.0),
            if i % 3 == 0 {
                Robust::Sign
            } else {
                Robust::Saturation {
                    boundary_layer: 0.1,
                }
            },
        );
        ctl.gains.rule = *rule;
        ctl.gains.k_r = vec![rng.gen_range(0.5..20.0), rng.gen_range(0.5..20.0)];
        let t = rng.gen_range(0.0..2.0);
        let rp = reference.eval(t).unwrap();
        let q: Vec<f64> = rp.q.iter().map(|v| v + rng.gen_range(-0.2..0.2)).collect();
        let qd: Vec<f64> = rp.qd.iter().map(|v| v + rng.gen_range(-1.0..1.0)).collect();
        let cmd = ctl.command(&q, &qd, &rp).unwrap();
        let d = diagnose(&plant, &ctl, t, &q, &qd, &rp, &cmd).unwrap();
        clipped += cmd.clipped.iter().any(|c| *c) as usize;
        let tau = &d.g_true * DVector::from_column_slice(&cmd.t_applied)
            - DVector::from_column_slice(&d.d_w);
        let acc = plant
            .dynamics
            .acceleration(&q, &qd, tau.as_slice())
            .unwrap();
        let rdot = DVector::from_fn(2, |k, _| acc[k] - rp.qdd[k] + LAMBDA * (qd[k] - rp.qd[k]));
        let lhs = plant.dynamics.mass_matrix(&q) * rdot;
        let r = DVector::from_column_slice(&cmd.r);
        let kr = DVector::from_column_slice(&ctl.gains.k_r);
        let rhs = -kr.component_mul(&r)
            - plant.dynamics.coriolis(&q, &qd) * &r
            - DVector::from_column_slice(&d.d_t)
            + DVector::from_column_slice(&d.g_ur)
            + DVector::from_column_slice(&d.clip_torque);
        assert!(
            (&lhs - &rhs).amax() < 1e-9 * (1.0 + lhs.amax()),
            "{lhs} vs {rhs}"
        );
    }
    assert!(clipped > 0, "no state exercised the clipping term");
}

#[test]
fn simulate_cli_writes_the_report() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fb");
    let study =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/paper-feedback.toml");
    let o = taut()
        .args([
            "simulate",
            study.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{text}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(text.contains("gain (5)"), "{text}");
    for f in ["simulation.csv", "events.csv", "summary.json"] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    for f in ["tracking-error", "tensions", "saturation", "gain"] {
        for ext in ["png", "svg"] {
            let p = out.join(format!("{f}.{ext}"));
            assert!(
                std::fs::metadata(&p).unwrap().len() > 1000,
                "{}",
                p.display()
            );
        }
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let r = &summary["result"];
    let csv = std::fs::read_to_string(out.join("simulation.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header[0], "time");
    assert!(header.contains(&"tension_t1") && header.contains(&"z_link2"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len() as u64, r["samples"].as_u64().unwrap());
    // The clip count in the summary is the CSV's `clipped` column summed.
    let col = header.iter().position(|h| *h == "clipped").unwrap();
    let clips: f64 = rows.iter().map(|r| r[col]).sum();
    assert_eq!(clips as u64, r["clips"].as_u64().unwrap());
    let events = std::fs::read_to_string(out.join("events.csv")).unwrap();
    assert_eq!(
        events.lines().count() - 1,
        r["events"].as_array().unwrap().len()
    );
}

#[test]
fn simulate_study_errors_are_clear() {
    let dir = tempfile::tempdir().unwrap();
    let fig7 = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/paper-fig7.toml");
    let head = format!(
        "[reference]\nkind = \"mintime\"\nstudy = {:?}\n",
        fig7.to_str().unwrap()
    );
    let cases = [
        (
            format!("{head}[controller]\nlambda = 1.0\nk_r = 1.0\nk_d = 0.0\nkp = 3.0\n"),
            "unknown field `kp`",
        ),
        (
            format!("{head}[controller]\nlambda = [1.0, 2.0, 3.0]\nk_r = 1.0\nk_d = 0.0\n"),
            "controller.lambda lists 3 values",
        ),
        (
            format!("{head}[controller]\nlambda = 1.0\nk_r = 1.0\nk_d = 0.0\nrobust = \"saturation\"\n"),
            "needs boundary_layer",
        ),
        (
            format!("{head}[controller]\nlambda = 1.0\nk_r = 1.0\nk_d = 0.0\n[plant]\nparams = {{ \"tendon.t9.radius\" = 0.1 }}\n"),
            "unknown parameter `tendon.t9.radius`",
        ),
        (
            format!("network = \"two-link-pulley\"\n{head}[controller]\nlambda = 1.0\nk_r = 1.0\nk_d = 0.0\n"),
            "`network` cannot be set with a mintime reference",
        ),
    ];
    for (i, (src, want)) in cases.iter().enumerate() {
        let p = dir.path().join(format!("bad{i}.toml"));
        std::fs::write(&p, src).unwrap();
        let o = taut()
            .args(["simulate", p.to_str().unwrap(), "--no-plots", "--out"])
            .arg(dir.path().join("o"))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "case {i}: {err}");
        assert!(err.contains(want), "case {i}: `{err}` lacks `{want}`");
    }
}

#[test]
fn study_file_builds_the_uncertain_plant() {
    let origin = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/x.toml");
    let src = r#"
network = "two-link-pulley"
[tension]
min = 2.0
max = [90.0, 91.0, 92.0, 93.0]
[reference]
kind = "joint-spline"
waypoints = [[20.0, 70.0], [50.0, 110.0]]
unit = "deg"
duration = 1.0
[controller]
lambda = [10.0, 15.0]
k_r = 3.0
k_d = 0.4
robust = "saturation"
boundary_layer = 0.05
tensions = "least-squares"
[plant]
mass_scale = 1.2
length_scale = [1.0, 1.1]
tendon_scale = 1.05
params = { "tendon.t1.radius" = 0.12 }
[disturbance]
kind = "opposing"
magnitude = 0.3
[simulation]
integrator = "adaptive"
rtol = 1e-9
output_step = 0.01
hold = 0.3
initial_error = [1.0, -1.0]
unit = "deg"
"#;
    let st = study::parse(src, &origin).unwrap();
    let (model, plant) = (&st.controller.model, &st.plant);
    assert_eq!(model.bounds.min, vec![2.0; 4]);
    assert_eq!(model.bounds.max, vec![90.0, 91.0, 92.0, 93.0]);
    assert_eq!(st.controller.gains.lambda, vec![10.0, 15.0]);
    assert_eq!(st.controller.gains.rule, TensionRule::LeastSquares);
    let (mb, pb) = (
        &model.net.planar().unwrap().chains[0].bars,
        &plant.net.planar().unwrap().chains[0].bars,
    );
    assert!((pb[0].mass - 1.2 * mb[0].mass).abs() < 1e-15);
    assert!((pb[1].length - 1.1 * mb[1].length).abs() < 1e-15);
    assert!((pb[1].inertia - 1.2 * 1.21 * mb[1].inertia).abs() < 1e-12);
    assert_eq!(pb[0].length, mb[0].length);
    assert_eq!(plant.tendon_scale, vec![1.05; 4]);
    // The true G: t1's radius changed, every column scaled by 1.05.
    let q = [0.3, 1.2];
    let (g, gh) = (plant.coupling(&q).unwrap(), model.net.coupling(&q).unwrap());
    assert!((g[(0, 0)] - 1.05 * 0.12).abs() < 1e-14 && (gh[(0, 0)] - 0.1).abs() < 1e-14);
    assert!((g[(1, 2)] - 1.05 * gh[(1, 2)]).abs() < 1e-14);
    assert_eq!(
        plant.disturbance,
        Disturbance::Opposing {
            magnitude: vec![0.3; 2]
        }
    );
    assert!((st.config.initial_error[0] - 1f64.to_radians()).abs() < 1e-15);
    assert!(matches!(
        st.config.integrator,
        Integrator::Adaptive { rtol, output_step, .. } if rtol == 1e-9 && output_step == 0.01
    ));
    let sim = simulate(plant, &st.controller, &st.reference, &st.config).unwrap();
    assert!((sim.summary.duration - 1.3).abs() < 1e-12);
    // The reference starts at the first waypoint and ends at the last, at rest.
    let end = st.reference.eval(1.0).unwrap();
    assert!((end.q[1] - 110f64.to_radians()).abs() < 1e-12 && end.qd[1].abs() < 1e-12);
}

/// `taut simulate` on a 3-D network: the shipped Plant 2 feedback study
/// (its mintime twist played 1.5× slower, heavier bars, tendon gain errors)
/// tracks its reference with no clipped tension, and the gain condition (5)
/// holds for its `k_d`.
#[test]
fn plant2_feedback_tracks_the_twist() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/plant2-feedback.toml");
    let st = taut::control::study::load(&path).unwrap();
    assert_eq!(st.controller.model.net.n(), 21);
    let sim =
        taut::control::simulate(&st.plant, &st.controller, &st.reference, &st.config).unwrap();
    let sum = &sim.summary;
    assert!(sum.z_max < 1e-3, "max tracking error {}", sum.z_max);
    assert_eq!(sum.events.len(), 0);
    assert_eq!(sum.clips, 0);
    assert!(
        sum.condition_holds,
        "k_d {} vs required {:?}",
        sum.k_d, sum.k_required
    );
}

/// `taut simulate` on a multi-chain planar network: Plant 1 (two arms, six
/// straight tendons) along its mintime joint path, played 1.5× slower, with
/// heavier bars and tendon gain errors, tracks within 1e-3 rad without a
/// clipped tension and meets the gain condition (5).
#[test]
fn plant1_feedback_tracks_the_joint_path() {
    let origin = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/inline.toml");
    let src = r#"
[reference]
kind = "mintime"
study = "plant1-mintime.toml"
method = "lambda-free"
time_scale = 1.5
[controller]
lambda = 20.0
k_r = 2.0
k_d = 2.0
robust = "saturation"
boundary_layer = 0.02
[plant]
mass_scale = 1.05
tendon_scale = [1.02, 0.98, 1.0, 1.01, 0.99, 1.0]
[simulation]
step = 2e-4
hold = 0.2
"#;
    let st = taut::control::study::parse(src, &origin).unwrap();
    assert_eq!(st.controller.model.net.planar().unwrap().chains.len(), 2);
    let sim =
        taut::control::simulate(&st.plant, &st.controller, &st.reference, &st.config).unwrap();
    let sum = &sim.summary;
    assert!(sum.z_max < 1e-3, "max tracking error {}", sum.z_max);
    assert_eq!(sum.clips, 0);
    assert!(
        sum.condition_holds,
        "k_d {} vs required {:?}",
        sum.k_d, sum.k_required
    );
}
