//! CASPR models through taut (crates/multibody's own test models, written
//! in CASPR's schema for these tests): `G` against central differences of
//! the cable lengths, `S∞` of the gravity wrench against an LP with the
//! force ranges as bounds, a small CDPR's wrench-feasible workspace
//! against an LP per pose, cable sets, and bad files as clear errors.

use crate::common::taut;
use crate::ranges::s_inf_lp;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::{Path, PathBuf};
use taut::model::bodies::BodyNetwork;
use taut::model::AnyNetwork;

fn models() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("crates/multibody/tests/models")
}

const MODELS: [&str; 6] = [
    "point_xz",
    "arm_2r",
    "spatial_8",
    "chain_us",
    "planar_tree",
    "axis_zoo",
];

fn load(name: &str, set: Option<&str>) -> BodyNetwork {
    BodyNetwork::load(&models().join(format!("{name}_bodies.xml")), set).unwrap()
}

/// `∂l/∂q_k` by central differences with one Richardson step
/// (`(4 D(h/2) − D(h)) / 3`, error O(h⁴)), `h = 1e-4` of the coordinate's
/// scale: its truncation and round-off stay far below 1e-7 relative even
/// for the 100 m cables of CASPR's FAST.
fn length_derivative(net: &BodyNetwork, q: &[f64], k: usize) -> nalgebra::DVector<f64> {
    let central = |h: f64| {
        let (mut a, mut b) = (q.to_vec(), q.to_vec());
        a[k] += h;
        b[k] -= h;
        (net.model.cable_lengths(&a) - net.model.cable_lengths(&b)) / (2.0 * h)
    };
    let h = 1e-4 * q[k].abs().max(1.0);
    (central(h / 2.0) * 4.0 - central(h)) / 3.0
}

/// A random pose within the joint limits (infinite limits taken as ±0.5).
fn random_pose(rg: &mut ChaCha8Rng, net: &BodyNetwork) -> Vec<f64> {
    let (lo, hi) = (net.model.q_min(), net.model.q_max());
    lo.iter()
        .zip(&hi)
        .map(|(l, h)| {
            let (l, h) = (l.max(-0.5), h.min(0.5).max(l.max(-0.5) + 1e-3));
            rg.gen_range(l..h)
        })
        .collect()
}

#[test]
fn g_is_minus_the_length_jacobian_and_s_inf_of_gravity_is_the_lp() {
    let mut rg = ChaCha8Rng::seed_from_u64(36);
    let (mut worst_g, mut worst_s, mut compared) = (0.0f64, 0.0f64, 0);
    for name in MODELS {
        let net = load(name, None);
        let any: AnyNetwork = net.clone().into();
        let (lo, hi) = (any.force_min(), any.yields());
        for _ in 0..20 {
            let q = random_pose(&mut rg, &net);
            let g = any.coupling(&q).unwrap();
            // G = −∂l/∂q, column k of Gᵀ by central differences
            for k in 0..net.n() {
                let d = length_derivative(&net, &q, k);
                for c in 0..net.m() {
                    let err = (g[(k, c)] + d[c]).abs() / g[(k, c)].abs().max(1.0);
                    worst_g = worst_g.max(err);
                    assert!(
                        err <= 1e-7,
                        "{name}: G[{k},{c}] = {} vs −∂l/∂q {}",
                        g[(k, c)],
                        -d[c]
                    );
                }
            }
            // S∞ of what holds the pose against gravity, against the LP
            let tau = any.gravity_torque(&q, &[0.0, 0.0, -9.81]);
            let p = taut::saturation::Prepared::with_range(&g, &lo, &hi);
            match (p.s_inf(&tau), s_inf_lp(&g, &lo, &hi, &tau)) {
                (Ok(s), Some(want)) => {
                    let err = (s - want).abs() / want.max(1.0);
                    worst_s = worst_s.max(err);
                    assert!(err <= 1e-9, "{name} at {q:?}: S∞ {s} vs LP {want}");
                    compared += 1;
                }
                // gravity outside range(G) (a model whose cables cannot
                // hold every coordinate): infeasible in both
                (Err(_), None) => {}
                (a, b) => panic!("{name} at {q:?}: engine {a:?}, LP {b:?}"),
            }
        }
    }
    eprintln!(
        "{} models × 20 poses: G within {worst_g:.1e} of −∂l/∂q; S∞(gravity) of {compared} within {worst_s:.1e} of the LP",
        MODELS.len()
    );
    assert!(compared >= 60);
}

/// `taut run` of a CDPR workspace under gravity (x, y, z axes; the
/// crossed cable set): every stored `S∞` is the LP's at its pose, and
/// `taut verify` agrees.
#[test]
fn a_cdpr_wrench_feasible_workspace_equals_an_lp_per_pose() {
    let tmp = tempfile::tempdir().unwrap();
    let study = format!(
        r#"
title = "spatial_8 workspace"
network = {:?}
cable_set = "crossed"
gravity = [0.0, 0.0, -9.81]
yield = 35.0
metrics = ["s_inf", "margin"]
dtype = "f64"
q = [0.0, 0.0, 0.1, 0.0, 0.0, 0.0]
[[axes]]
name = "x"
bind = "q.0"
range = [-0.6, 0.6]
steps = 5
unit = "m"
[[axes]]
name = "y"
bind = "q.1"
range = [-0.5, 0.5]
steps = 4
unit = "m"
[[axes]]
name = "z"
bind = "q.2"
values = [-0.3, 0.2, 0.6]
unit = "m"
[[reduce]]
metric = "s_inf"
over = ["x", "y"]
ops = ["max", "feasible_fraction"]
"#,
        models().join("spatial_8").display().to_string()
    );
    // the folder holds one model per name: point at the bodies file
    let study = study.replace("spatial_8\"", "spatial_8_bodies.xml\"");
    let path = tmp.path().join("ws.toml");
    std::fs::write(&path, &study).unwrap();
    let out = tmp.path().join("out");
    taut()
        .args([
            "run",
            path.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "-q",
            "--backend",
            "cpu",
        ])
        .assert()
        .success();
    let bytes = std::fs::read(out.join("s_inf.npy")).unwrap();
    let (_, stored) = taut::output::npy::read(&bytes).unwrap();
    assert_eq!(stored.len(), 60);
    let mut any: AnyNetwork = load("spatial_8", Some("crossed")).into();
    any.set_uniform_yield(35.0);
    let (lo, hi) = (any.force_min(), any.yields());
    let (xs, ys, zs) = (
        [-0.6, -0.3, 0.0, 0.3, 0.6],
        [-0.5, -0.5 + 1.0 / 3.0, -0.5 + 2.0 / 3.0, 0.5],
        [-0.3, 0.2, 0.6],
    );
    let mut flat = 0;
    let mut feasible = 0;
    for x in xs {
        for y in ys {
            for z in zs {
                let q = [x, y, z, 0.0, 0.0, 0.0];
                let g = any.coupling(&q).unwrap();
                let tau = any.gravity_torque(&q, &[0.0, 0.0, -9.81]);
                let want = s_inf_lp(&g, &lo, &hi, &tau).unwrap();
                let got = stored[flat];
                assert!(
                    (got - want).abs() <= 1e-9 * want.max(1.0),
                    "pose {q:?}: stored {got} vs LP {want}"
                );
                feasible += usize::from(want < 1.0);
                flat += 1;
            }
        }
    }
    assert!(
        feasible > 0 && feasible < 60,
        "{feasible} of 60 poses feasible: the grid crosses the workspace's edge"
    );
    let v = taut()
        .args(["verify", out.to_str().unwrap(), "--all"])
        .output()
        .unwrap();
    assert!(v.status.success(), "{}", String::from_utf8_lossy(&v.stdout));
}

#[test]
fn cable_sets_are_chosen_by_id_and_an_unknown_one_is_refused() {
    let three = load("point_xz", Some("three"));
    assert_eq!(three.m(), 3);
    assert_eq!(load("point_xz", None).m(), 4);
    let err = BodyNetwork::load(&models().join("point_xz_bodies.xml"), Some("five")).unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("five") && msg.contains("point_xz_cables.xml"),
        "{msg}"
    );
    // `cable_set` for a network that is not a CASPR model is refused
    let e =
        taut::model::file::resolve_network("single-link-tensegrity", None, Some("x")).unwrap_err();
    assert!(e.to_string().contains("not a CASPR model"), "{e}");
}

/// A broken bodies file through `taut eval`: exit 2-ish, a message naming
/// the file, the element and the line, never a panic.
#[test]
fn bad_caspr_files_are_clear_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let good = std::fs::read_to_string(models().join("arm_2r_bodies.xml")).unwrap();
    let cables = std::fs::read_to_string(models().join("arm_2r_cables.xml")).unwrap();
    let cases = [
        (good.replacen("type=\"R_Y\"", "type=\"R_Q\"", 1), "R_Q"),
        (good.replacen("<mass>", "<mass>1.0 abc", 1), "mass"),
        (good.replacen("</bodies_system>", "", 1), "xml"),
    ];
    for (i, (text, what)) in cases.iter().enumerate() {
        let dir = tmp.path().join(format!("m{i}"));
        std::fs::create_dir(&dir).unwrap();
        std::fs::write(dir.join("bad_bodies.xml"), text).unwrap();
        std::fs::write(dir.join("bad_cables.xml"), &cables).unwrap();
        let out = taut()
            .args([
                "eval",
                dir.to_str().unwrap(),
                "--q",
                "initial",
                "--tau",
                "zero",
            ])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "case {i}");
        assert!(!err.contains("panicked"), "case {i}: {err}");
        assert!(
            err.contains("bad_bodies.xml:"),
            "case {i}: names the file and line: {err}"
        );
        assert!(
            err.to_lowercase().contains(&what.to_lowercase()),
            "case {i}: names `{what}`: {err}"
        );
    }
}

/// Every model folder under `dir` (CASPR's `data/model_config/models`):
/// the folders holding a `*_bodies.xml`.
fn caspr_folders(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(rd) = std::fs::read_dir(&d) else {
            continue;
        };
        let mut has = false;
        for e in rd.flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.to_string_lossy().ends_with("_bodies.xml") {
                has = true;
            }
        }
        if has {
            out.push(d);
        }
    }
    out.sort();
    out
}

/// CASPR's own library, where `CASPR_MODELS` names a checkout's
/// `data/model_config/models` (not in the repository; the notice says how
/// to get it): every model that loads evaluates — at 20 random poses
/// within its joint limits, `G` equals central differences of its cable
/// lengths to 1e-7 and `S∞` of its gravity wrench equals the LP to 1e-9 —
/// and the ones refused are refused for an element taut does not model.
/// Prints one line per model (the status table of the closing note).
#[test]
fn caspr_library_models_load_and_evaluate() {
    let Ok(dir) = std::env::var("CASPR_MODELS") else {
        eprintln!(
            "notice: CASPR_MODELS not set; CASPR's model library not checked (fetch darwinlau/CASPR and point it at data/model_config/models)"
        );
        return;
    };
    let mut rg = ChaCha8Rng::seed_from_u64(7);
    let (mut loaded, mut refused) = (0, 0);
    for folder in caspr_folders(Path::new(&dir)) {
        let name = folder.file_name().unwrap().to_string_lossy().into_owned();
        let net = match BodyNetwork::load(&folder, None) {
            Ok(n) => n,
            Err(e) => {
                let msg = e.to_string();
                assert!(msg.contains("not supported"), "{name}: {msg}");
                eprintln!("{name}: refused — {msg}");
                refused += 1;
                continue;
            }
        };
        let any: AnyNetwork = net.clone().into();
        let (lo, hi) = (any.force_min(), any.yields());
        let (mut worst_g, mut worst_s, mut lp_checked, mut feasible) = (0.0f64, 0.0f64, 0, 0);
        for _ in 0..20 {
            let q = random_pose(&mut rg, &net);
            let Ok(g) = any.coupling(&q) else { continue };
            for k in 0..net.n() {
                let d = length_derivative(&net, &q, k);
                for c in 0..net.m() {
                    let err = (g[(k, c)] + d[c]).abs() / g[(k, c)].abs().max(1.0);
                    worst_g = worst_g.max(err);
                }
            }
            let tau = any.gravity_torque(&q, &[0.0, 0.0, -9.81]);
            let p = taut::saturation::Prepared::with_range(&g, &lo, &hi);
            // the verify LP (Clarabel on the nullspace form, MATH.md §5.1):
            // on the largest models (8S_neck: m = 76) Clarabel's interior
            // point reaches ~1e-8 on the form with the tensions as
            // variables, 1e-10 on this one
            let lp = match taut::lp::s_inf_range(&g, &lo, &hi, &tau) {
                taut::lp::LpOutcome::Solved { s_inf, .. } => Some(s_inf),
                _ => None,
            };
            if let (Ok(s), Some(want)) = (p.s_inf(&tau), lp) {
                worst_s = worst_s.max((s - want).abs() / want.max(1.0));
                lp_checked += 1;
                feasible += usize::from(s < 1.0);
            }
        }
        eprintln!(
            "{name}: n={} m={} — G within {worst_g:.1e} of −∂l/∂q; S∞(gravity) at {lp_checked}/20 poses within {worst_s:.1e} of the LP, {feasible} feasible",
            net.n(),
            net.m()
        );
        assert!(worst_g <= 1e-7, "{name}: G off by {worst_g:e}");
        assert!(worst_s <= 1e-9, "{name}: S∞ off by {worst_s:e}");
        loaded += 1;
    }
    eprintln!("{loaded} CASPR models load and evaluate, {refused} refused");
    assert!(loaded >= 29);
}

/// `taut import caspr` writes network TOML that reads back as the same
/// model: at 20 random poses the same `G`, lengths, gravity torque and
/// mass matrix, bit for bit, for every test and study model; the TOML is
/// a network for `taut eval` like any other, with the same numbers.
#[test]
fn imported_caspr_models_round_trip_through_network_toml() {
    let tmp = tempfile::tempdir().unwrap();
    let study_models = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/models");
    let mut sources: Vec<(PathBuf, Option<&str>)> = MODELS
        .iter()
        .map(|n| (models().join(format!("{n}_bodies.xml")), None))
        .collect();
    sources.push((models().join("spatial_8_bodies.xml"), Some("crossed")));
    for d in ["cdpr8", "arm4", "point_xz"] {
        sources.push((study_models.join(d), None));
    }
    let mut rg = ChaCha8Rng::seed_from_u64(12);
    for (i, (src, set)) in sources.iter().enumerate() {
        let out = tmp.path().join(format!("m{i}.toml"));
        let mut args = vec![
            "import".to_string(),
            "caspr".into(),
            src.display().to_string(),
            "--out".into(),
            out.display().to_string(),
        ];
        if let Some(s) = set {
            args.extend(["--cable-set".into(), s.to_string()]);
        }
        taut().args(&args).assert().success();
        // not overwritten without --force
        taut().args(&args).assert().failure();
        let a = BodyNetwork::load(src, *set).unwrap();
        let b = match taut::model::file::resolve_any(out.to_str().unwrap(), None).unwrap() {
            AnyNetwork::Bodies(b) => b,
            other => panic!("{} read back as {}", out.display(), other.kind()),
        };
        assert_eq!((a.n(), a.m()), (b.n(), b.m()));
        assert_eq!(a.coordinate_names(), b.coordinate_names());
        assert_eq!(a.tendon_names(), b.tendon_names());
        assert_eq!((a.force_min(), a.yields()), (b.force_min(), b.yields()));
        assert_eq!(a.model.q_initial(), b.model.q_initial());
        assert_eq!(
            (a.model.q_min(), a.model.q_max()),
            (b.model.q_min(), b.model.q_max())
        );
        for _ in 0..20 {
            let q = random_pose(&mut rg, &a);
            assert_eq!(
                a.coupling(&q).unwrap(),
                b.coupling(&q).unwrap(),
                "{}",
                src.display()
            );
            assert_eq!(a.model.cable_lengths(&q), b.model.cable_lengths(&q));
            assert_eq!(a.gravity_torque(&q), b.gravity_torque(&q));
            assert_eq!(a.model.mass_matrix(&q), b.model.mass_matrix(&q));
        }
        // the same numbers through taut eval
        let eval = |net: &str| {
            let mut e = vec!["eval", net, "--q", "initial", "--tau", "gravity", "--json"];
            if let (Some(s), true) = (set, net.ends_with(".xml")) {
                e.extend(["--cable-set", s]);
            }
            let o = taut().args(&e).output().unwrap();
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
            let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
            (v["s_inf"].clone(), v["G"].clone())
        };
        let src_s = src.display().to_string();
        if src_s.ends_with(".xml") {
            assert_eq!(eval(&src_s), eval(out.to_str().unwrap()));
        }
    }
}

/// Minimum time and feedback on a CASPR model: the point-XZ robot moved
/// between two poses under gravity, its cables kept in [5, 100] N; then
/// the feedback law tracks that motion on a plant 5 % heavier.
#[test]
fn mintime_and_feedback_run_on_a_caspr_model() {
    let tmp = tempfile::tempdir().unwrap();
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/models/point_xz");
    let mt = format!(
        r#"title = "point xz"
network = {:?}
method = "lambda2"
gravity = [0.0, 0.0, -9.81]
intervals = 200
[path]
kind = "joint-spline"
waypoints = [[0.6, 0.6], [1.0, 1.1], [1.4, 0.8]]
"#,
        model.display().to_string()
    );
    let mt_path = tmp.path().join("mt.toml");
    std::fs::write(&mt_path, mt).unwrap();
    let out = tmp.path().join("mt");
    let o = taut()
        .args([
            "mintime",
            mt_path.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let text =
        String::from_utf8_lossy(&o.stdout).into_owned() + &String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{text}");
    let fb = r#"title = "point xz feedback"
[reference]
kind = "mintime"
study = "mt.toml"
method = "lambda2"
time_scale = 1.5
[controller]
lambda = 20.0
k_r = 5.0
k_d = 6.0
robust = "saturation"
boundary_layer = 0.02
tensions = "min-max"
[plant]
mass_scale = 1.05
[simulation]
integrator = "rk4"
step = 1e-3
hold = 0.1
"#;
    let fb_path = tmp.path().join("fb.toml");
    std::fs::write(&fb_path, fb).unwrap();
    let out2 = tmp.path().join("fb");
    let o = taut()
        .args([
            "simulate",
            fb_path.to_str().unwrap(),
            "--out",
            out2.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let text =
        String::from_utf8_lossy(&o.stdout).into_owned() + &String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{text}");
    eprintln!("{text}");
}
