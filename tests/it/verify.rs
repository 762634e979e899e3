//! `taut verify` and `taut run --verify N` through the real binary: correct
//! results pass, an edited value fails and is named, tolerances follow the
//! manifest's backend, and broken result directories are clear errors.

use crate::common::taut;
use std::path::{Path, PathBuf};

/// Two networks (a network axis), geometry and torque axes, every metric, and
/// infeasible points: θ = 0 puts the tensegrity's tendons along its bar.
const STUDY: &str = r#"
title = "verify test"
networks = ["single-link-tensegrity", "single-link-pulley"]
metrics = ["s_inf", "s_ls", "ratio", "margin", "worst_case", "alpha", "bound_ls"]
yield = 100.0
chunk_points = 16

[torque_box]
lo = [-3.0]
hi = [2.0]

[[axes]]
name = "theta"
bind = "q.0"
values = [0.0, 40.0, 90.0, 130.0]
unit = "deg"

[[axes]]
name = "tau"
bind = "tau.0"
range = [-30.0, 30.0]
steps = 7
unit = "Nm"
"#;

fn run_study(dir: &Path, text: &str, extra: &[&str]) -> PathBuf {
    let study = dir.join("study-src.toml");
    std::fs::write(&study, text).unwrap();
    let out = dir.join("result");
    let mut args = vec![
        "run".to_string(),
        study.to_string_lossy().into_owned(),
        "--out".into(),
        out.to_string_lossy().into_owned(),
        "-q".into(),
    ];
    // The CPU tolerances are tested here unless a test names its backend.
    if !extra.contains(&"--backend") {
        args.extend(["--backend".into(), "cpu".into()]);
    }
    args.extend(extra.iter().map(|s| s.to_string()));
    taut().args(&args).assert().success();
    out
}

fn verify(dir: &Path, extra: &[&str]) -> (i32, String, String) {
    let out = taut().arg("verify").arg(dir).args(extra).output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Byte offset and size of value `flat` in a `.npy` file.
fn value_at(bytes: &[u8], flat: usize) -> (usize, usize) {
    let hlen = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    let size = if String::from_utf8_lossy(&bytes[..10 + hlen]).contains("'<f8'") {
        8
    } else {
        4
    };
    (10 + hlen + flat * size, size)
}

fn read_value(bytes: &[u8], flat: usize) -> f64 {
    let (at, size) = value_at(bytes, flat);
    if size == 4 {
        f32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as f64
    } else {
        f64::from_le_bytes(bytes[at..at + 8].try_into().unwrap())
    }
}

fn write_value(bytes: &mut [u8], flat: usize, v: f64) {
    let (at, size) = value_at(bytes, flat);
    if size == 4 {
        bytes[at..at + 4].copy_from_slice(&(v as f32).to_le_bytes());
    } else {
        bytes[at..at + 8].copy_from_slice(&v.to_le_bytes());
    }
}

fn report(stdout: &str) -> serde_json::Value {
    serde_json::from_str(stdout).unwrap_or_else(|e| panic!("{e}: {stdout}"))
}

#[test]
fn a_correct_result_passes_for_every_metric_and_dtype() {
    for dtype in ["f32", "f64"] {
        let tmp = tempfile::tempdir().unwrap();
        let text = STUDY.replacen(
            "chunk_points = 16",
            &format!("chunk_points = 16\ndtype = \"{dtype}\""),
            1,
        );
        let out = run_study(tmp.path(), &text, &[]);
        let (code, text, err) = verify(&out, &["--all"]);
        assert_eq!(code, 0, "{text}{err}");
        assert!(text.contains("verify: PASS"), "{text}");
        let tol = if dtype == "f32" {
            "1e-6·max(1, |ref|) + 1.19e-7·|ref|"
        } else {
            "1e-7·max(1, |ref|)"
        };
        assert!(text.contains(tol), "{text}");

        let (code, json, _) = verify(&out, &["--all", "--json"]);
        assert_eq!(code, 0);
        let r = report(&json);
        assert_eq!(r["points_total"], 56);
        assert_eq!(r["points_checked"], 56);
        assert_eq!(r["fields"].as_array().unwrap().len(), 7);
        for f in r["fields"].as_array().unwrap() {
            assert_eq!(f["passed"], true, "{f}");
            assert_eq!(f["checkable"], true, "{f}");
            assert_eq!(f["points"], 56);
            assert_eq!(f["unverified"], 0, "{f}");
            assert_eq!(f["mask_disagreements"], 0, "{f}");
            // θ = 0 with τ ≠ 0 is infeasible for the tensegrity (G = 0): 6 points;
            // at τ = 0 too for worst_case, whose box leaves range(G).
            let infeasible = if f["field"] == "worst_case" { 7 } else { 6 };
            assert_eq!(f["both_infeasible"], infeasible, "{f}");
            assert_eq!(
                f["compared"].as_u64().unwrap() + f["skipped"].as_u64().unwrap(),
                56 - infeasible,
                "{f}"
            );
            let bound = if dtype == "f32" { 1e-6 } else { 1e-7 };
            assert!(f["max_rel_error"].as_f64().unwrap() <= bound, "{f}");
        }
    }
}

#[test]
fn an_edited_value_fails_and_names_its_point() {
    let tmp = tempfile::tempdir().unwrap();
    let out = run_study(tmp.path(), STUDY, &[]);
    let (code, text, _) = verify(&out, &["--all"]);
    assert_eq!(code, 0, "{text}");

    // network 1 (pulley), θ = 90° (index 2), τ = 10 N·m (index 4): flat 1·28 + 2·7 + 4.
    let flat = 28 + 2 * 7 + 4;
    let path = out.join("s_inf.npy");
    let original = std::fs::read(&path).unwrap();
    let v = read_value(&original, flat);
    assert!(
        (v - 1.0).abs() < 1e-6,
        "pulley: S∞ = |τ|/(r f_y) = 1, got {v}"
    );
    let mut bytes = original.clone();
    write_value(&mut bytes, flat, v + 1e-4);
    std::fs::write(&path, &bytes).unwrap();
    // A plain edit fails the chunk's checksum, and verify refuses it.
    let (code, _, err) = verify(&out, &["--all"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("1 chunks fail their checksums (chunk "),
        "{err}"
    );
    // The same value as a wrong engine would have written it (journal
    // consistent with the bytes): the LP comparison catches it.
    crate::common::rejournal(&out);

    let (code, text, err) = verify(&out, &["--all"]);
    assert_eq!(code, 1, "{text}{err}");
    assert!(text.contains("verify: FAIL"), "{text}");
    assert!(text.contains("in s_inf"), "{text}");
    let named = format!("point {flat} (network = single-link-pulley, theta = 90 deg, tau = 10 Nm)");
    assert!(text.contains(&named), "{text}");
    let (_, json, _) = verify(&out, &["--all", "--json"]);
    let r = report(&json);
    let s_inf = &r["fields"][0];
    assert_eq!(s_inf["field"], "s_inf");
    assert_eq!(s_inf["passed"], false);
    assert_eq!(s_inf["over_tolerance"], 1);
    assert_eq!(s_inf["worst"]["flat"], flat);
    let e = s_inf["max_abs_error"].as_f64().unwrap();
    assert!((e - 1e-4).abs() < 1e-6, "{e}");
    // The other fields still pass.
    assert!(r["fields"].as_array().unwrap()[1..]
        .iter()
        .all(|f| f["passed"] == true));

    // A value where the point is infeasible is a mask disagreement.
    let mut bytes = original.clone();
    write_value(&mut bytes, 1, 0.5); // tensegrity, θ = 0, τ = −20: infeasible
    std::fs::write(&path, &bytes).unwrap();
    crate::common::rejournal(&out);
    let (code, text, _) = verify(&out, &["--all"]);
    assert_eq!(code, 1, "{text}");
    assert!(text.contains("1 infeasible-mask disagreements"), "{text}");
    assert!(
        text.contains("point 1 (network = single-link-tensegrity, theta = 0 deg, tau = -20 Nm): stored 0.500000000, reference infeasible"),
        "{text}"
    );
}

#[test]
fn the_tolerance_follows_the_backend_in_the_manifest() {
    // A stand-in for an f32 GPU result: every value off by 3e-5·max(1, |S|),
    // inside the gpu tolerance (1e-4) and outside the cpu one (1e-6).
    let tmp = tempfile::tempdir().unwrap();
    let out = run_study(
        tmp.path(),
        &STUDY.replace(
            "metrics = [\"s_inf\", \"s_ls\", \"ratio\", \"margin\", \"worst_case\", \"alpha\", \"bound_ls\"]",
            "metrics = [\"s_inf\", \"s_ls\"]",
        ),
        &[],
    );
    for f in ["s_inf.npy", "s_ls.npy"] {
        let path = out.join(f);
        let mut bytes = std::fs::read(&path).unwrap();
        for flat in 0..56 {
            let v = read_value(&bytes, flat);
            if v.is_finite() {
                write_value(&mut bytes, flat, v + 3e-5 * v.abs().max(1.0));
            }
        }
        std::fs::write(&path, &bytes).unwrap();
    }
    crate::common::rejournal(&out);
    let (code, text, _) = verify(&out, &["--all"]);
    assert_eq!(code, 1, "cpu tolerance must reject 3e-5: {text}");
    let mpath = out.join("manifest.json");
    let mut m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&mpath).unwrap()).unwrap();
    m["backend"] = "gpu".into();
    std::fs::write(&mpath, serde_json::to_string_pretty(&m).unwrap()).unwrap();
    let (code, text, _) = verify(&out, &["--all"]);
    assert_eq!(code, 0, "gpu tolerance must accept 3e-5: {text}");
    assert!(text.contains("backend `gpu`"), "{text}");
    assert!(text.contains("1e-4·max(1, |ref|)"), "{text}");
}

#[test]
fn samples_are_reproducible_and_bounded() {
    let tmp = tempfile::tempdir().unwrap();
    let out = run_study(tmp.path(), STUDY, &[]);
    let (c1, a, _) = verify(&out, &["--samples", "10", "--seed", "5", "--json"]);
    let (c2, b, _) = verify(&out, &["--samples", "10", "--seed", "5", "--json"]);
    assert_eq!((c1, c2), (0, 0));
    let (a, b) = (report(&a), report(&b));
    assert_eq!(a["points_checked"], 10);
    assert_eq!(a["fields"][0]["points"], 10);
    assert_eq!(a["fields"], b["fields"]);
    let (_, c, _) = verify(&out, &["--samples", "1000", "--json"]);
    assert_eq!(
        report(&c)["points_checked"],
        56,
        "more samples than points: every point"
    );
}

#[test]
fn run_with_verify_writes_the_verify_section() {
    let tmp = tempfile::tempdir().unwrap();
    let out = run_study(tmp.path(), STUDY, &["--verify", "50"]);
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    let v = &m["verify"];
    assert_eq!(v["points_checked"], 50, "{v}");
    assert_eq!(v["samples"], 50);
    assert_eq!(v["passed"], true);
    assert_eq!(v["complete"], true);
    assert_eq!(v["backend"], "cpu");
    let names: Vec<&str> = v["fields"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["field"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "s_inf",
            "s_ls",
            "ratio",
            "margin",
            "worst_case",
            "alpha",
            "bound_ls"
        ]
    );
    // The manifest with its verify section still reads as a result.
    let (code, text, _) = verify(&out, &["--samples", "5"]);
    assert_eq!(code, 0, "{text}");
    // Without --verify there is no section.
    let tmp2 = tempfile::tempdir().unwrap();
    let out2 = run_study(tmp2.path(), STUDY, &[]);
    let text = std::fs::read_to_string(out2.join("manifest.json")).unwrap();
    assert!(!text.contains("\"verify\""));
}

#[test]
fn broken_result_directories_are_clear_errors() {
    let tmp = tempfile::tempdir().unwrap();
    // Not a result at all.
    let (code, _, err) = verify(tmp.path(), &[]);
    assert_eq!(code, 2);
    assert!(
        err.contains("is not a taut result: no manifest.json"),
        "{err}"
    );
    let (code, _, err) = verify(&tmp.path().join("nowhere"), &[]);
    assert_eq!(code, 2);
    assert!(err.contains("is not a directory"), "{err}");
    // A manifest that is not taut's.
    let other = tmp.path().join("other");
    std::fs::create_dir(&other).unwrap();
    std::fs::write(other.join("manifest.json"), "{\"name\": \"x\"}").unwrap();
    let (code, _, err) = verify(&other, &[]);
    assert_eq!(code, 2);
    assert!(err.contains("is not a taut manifest"), "{err}");

    // A manifest that refers to a missing field file.
    let out = run_study(tmp.path(), STUDY, &[]);
    std::fs::remove_file(out.join("s_ls.npy")).unwrap();
    let (code, _, err) = verify(&out, &[]);
    assert_eq!(code, 2);
    assert!(
        err.contains("the manifest lists field `s_ls` in")
            && err.contains("s_ls.npy, which cannot be read"),
        "{err}"
    );

    // A study copy that is not the one the result was made from.
    let study = out.join("study.toml");
    let text = std::fs::read_to_string(&study).unwrap();
    std::fs::write(&study, text.replace("verify test", "edited")).unwrap();
    let (code, _, err) = verify(&out, &[]);
    assert_eq!(code, 2);
    assert!(err.contains("does not match the result"), "{err}");
}

#[test]
fn gpu_and_cpu_results_of_one_study_verify_within_their_tolerances() {
    if let Err(e) = taut::engine::gpu::GpuBackend::open() {
        assert_ne!(
            std::env::var("TAUT_REQUIRE_GPU").as_deref(),
            Ok("1"),
            "TAUT_REQUIRE_GPU=1 but {e}"
        );
        eprintln!("notice: skipping GPU verify test: {e}");
        return;
    }
    for backend in ["cpu", "gpu"] {
        let tmp = tempfile::tempdir().unwrap();
        let out = run_study(tmp.path(), STUDY, &["--backend", backend]);
        let m: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap())
                .unwrap();
        assert_eq!(m["backend"], backend);
        let (code, text, err) = verify(&out, &["--all"]);
        assert_eq!(code, 0, "{backend}: {text}{err}");
        let tol = if backend == "gpu" {
            "1e-4·max(1, |ref|)"
        } else {
            "1e-6·max(1, |ref|)"
        };
        assert!(text.contains(tol), "{backend}: {text}");
    }
}

/// The box scale `alpha_box` against its LP reference (per vertex of ±h,
/// the largest step from the point's own tensions), next to α* (on the
/// CPU; `tests/it/gpu.rs` holds the kernel's to the CPU's).
#[test]
fn the_box_scale_verifies_against_its_lp_reference() {
    let tmp = tempfile::tempdir().unwrap();
    let text = STUDY.replacen(r#""alpha", "bound_ls"]"#, r#""alpha", "alpha_box"]"#, 1);
    assert!(text.contains("alpha_box"));
    let out = run_study(tmp.path(), &text, &["--backend", "cpu"]);
    let (code, json, err) = verify(&out, &["--all", "--json"]);
    assert_eq!(code, 0, "{json}{err}");
    let r = report(&json);
    let f = r["fields"]
        .as_array()
        .unwrap()
        .iter()
        .find(|f| f["field"] == "alpha_box")
        .unwrap()
        .clone();
    assert_eq!(f["passed"], true, "{f}");
    assert!(f["compared"].as_u64().unwrap() >= 40, "{f}");
    // α*_box and α* differ where the point's own torque is not zero.
    let (_, a) = taut::output::npy::read(&std::fs::read(out.join("alpha.npy")).unwrap()).unwrap();
    let (_, b) =
        taut::output::npy::read(&std::fs::read(out.join("alpha_box.npy")).unwrap()).unwrap();
    let differ = a
        .iter()
        .zip(&b)
        .filter(|(x, y)| x.is_finite() && y.is_finite() && (*x - *y).abs() > 1e-6)
        .count();
    assert!(differ > 10, "{differ} points where α* ≠ α*_box");
}

/// Every metric of the registry, on the two networks with infeasible
/// points and a torque box: `taut verify --all` recomputes each with the
/// metric's own independent reference and every field passes, each with
/// points actually compared. A metric added to the registry is verified
/// here without editing this test.
#[test]
fn every_registered_metric_verifies_against_its_reference() {
    let all: Vec<String> = taut::metric::Metric::all()
        .map(|m| format!("{:?}", m.name()))
        .collect();
    let text = STUDY.replacen(
        r#"metrics = ["s_inf", "s_ls", "ratio", "margin", "worst_case", "alpha", "bound_ls"]"#,
        &format!("metrics = [{}]", all.join(", ")),
        1,
    );
    assert!(text.contains("ls_spread"), "the study lists the registry");
    let tmp = tempfile::tempdir().unwrap();
    let out = run_study(tmp.path(), &text, &["--backend", "cpu"]);
    let (code, json, err) = verify(&out, &["--all", "--json"]);
    assert_eq!(code, 0, "{json}{err}");
    let r = report(&json);
    let fields = r["fields"].as_array().unwrap();
    assert_eq!(fields.len(), all.len());
    for f in fields {
        assert_eq!(f["passed"], true, "{f}");
        assert_eq!(f["unverified"], 0, "{f}");
        assert_eq!(f["mask_disagreements"], 0, "{f}");
        assert!(f["compared"].as_u64().unwrap() >= 40, "{f}");
    }
}
