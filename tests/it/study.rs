//! Studies through the real binary: shards, resume after SIGKILL, values
//! against `taut eval`, and bad study files.

use assert_cmd::Command;
use std::path::{Path, PathBuf};
use taut::output::npy;

fn taut() -> Command {
    Command::cargo_bin("taut").unwrap()
}

fn bin() -> PathBuf {
    assert_cmd::cargo::cargo_bin("taut")
}

/// A study whose axes are out of evaluation order (torque first, a parameter
/// axis driving two anchors last) so results must be permuted on assembly.
const MIXED: &str = r#"
title = "mixed"
networks = ["single-link-tensegrity", "single-link-pulley"]
metrics = ["s_inf", "s_ls", "ratio", "margin"]
chunk_points = 97

[[axes]]
name = "tau"
bind = "tau.0"
range = [-30.0, 30.0]
steps = 13
unit = "Nm"

[[axes]]
name = "theta"
bind = "q.0"
range = [0.0, 180.0]
steps = 11
unit = "deg"

[[axes]]
name = "fy"
bind = "yield"
values = [60.0, 100.0, 150.0]
unit = "N"

[[reduce]]
metric = "s_inf"
over = ["tau", "theta"]
ops = ["max", "min", "mean", "feasible_fraction"]

[[reduce]]
metric = "margin"
over = ["fy"]
ops = ["mean", "feasible_fraction"]
"#;

fn write_study(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Every result file except the manifest (which holds timings), by name.
fn result_files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .filter(|e| {
            let n = e.file_name().to_string_lossy().into_owned();
            n.ends_with(".npy") || n.ends_with(".csv")
        })
        .map(|e| {
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

#[test]
fn sharded_runs_merge_to_the_unsharded_bytes() {
    let tmp = tempfile::tempdir().unwrap();
    let study = write_study(tmp.path(), "mixed.toml", MIXED);
    let full = tmp.path().join("full");
    taut()
        .args([
            "run",
            study.to_str().unwrap(),
            "--out",
            full.to_str().unwrap(),
            "-q",
        ])
        .assert()
        .success();
    let reference = result_files(&full);
    assert_eq!(
        reference.len(),
        4 + 2,
        "{:?}",
        reference.iter().map(|r| &r.0).collect::<Vec<_>>()
    );
    for n in [1u64, 3, 7] {
        let mut dirs = Vec::new();
        for k in 1..=n {
            let d = tmp.path().join(format!("s{n}-{k}"));
            taut()
                .args([
                    "run",
                    study.to_str().unwrap(),
                    "--out",
                    d.to_str().unwrap(),
                    "-q",
                    "--shard",
                    &format!("{k}/{n}"),
                ])
                .assert()
                .success();
            dirs.push(d);
        }
        let merged = tmp.path().join(format!("merged{n}"));
        let mut args = vec!["merge".to_string()];
        args.extend(dirs.iter().map(|d| d.to_string_lossy().into_owned()));
        args.extend(["--out".into(), merged.to_string_lossy().into_owned()]);
        taut().args(&args).assert().success();
        assert_eq!(result_files(&merged), reference, "N = {n}");
        if n > 1 {
            // merging without one shard is refused and names the gap
            let out = taut()
                .args([
                    "merge",
                    dirs[0].to_str().unwrap(),
                    "--out",
                    tmp.path().join("partial").to_str().unwrap(),
                ])
                .output()
                .unwrap();
            assert!(!out.status.success());
            assert!(String::from_utf8_lossy(&out.stderr).contains("missing"));
        }
    }
}

#[test]
fn fields_equal_taut_eval_at_random_points() {
    let tmp = tempfile::tempdir().unwrap();
    let study = write_study(
        tmp.path(),
        "mixed.toml",
        &MIXED.replace("chunk_points = 97\n", "dtype = \"f64\"\n"),
    );
    let out = tmp.path().join("r");
    taut()
        .args([
            "run",
            study.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "-q",
            "--backend",
            "cpu",
        ])
        .assert()
        .success();
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(m["backend"], "cpu");
    let axes = m["axes"].as_array().unwrap();
    let names: Vec<&str> = axes.iter().map(|a| a["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["network", "tau", "theta", "fy"]);
    let values = |i: usize| -> Vec<f64> {
        axes[i]["values"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect()
    };
    let (shape, s_inf) = npy::read(&std::fs::read(out.join("s_inf.npy")).unwrap()).unwrap();
    let (_, s_ls) = npy::read(&std::fs::read(out.join("s_ls.npy")).unwrap()).unwrap();
    assert_eq!(shape, vec![2, 13, 11, 3]);
    let labels = axes[0]["labels"].as_array().unwrap();
    let mut seed = 99u64;
    for _ in 0..25 {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let flat = (seed >> 33) as usize % s_inf.len();
        let (mut r, mut idx) = (flat, [0usize; 4]);
        for k in (0..4).rev() {
            idx[k] = r % shape[k];
            r /= shape[k];
        }
        let net = labels[idx[0]].as_str().unwrap();
        let tau = values(1)[idx[1]];
        let theta = values(2)[idx[2]];
        let fy = values(3)[idx[3]];
        let o = taut()
            .args([
                "eval",
                net,
                "--q",
                &format!("{theta}deg"),
                "--tau",
                &format!("{tau}"),
                "--fy",
                &format!("{fy}"),
                "--json",
            ])
            .output()
            .unwrap();
        let e: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let want = e["s_inf"].as_f64();
        match want {
            Some(w) => {
                assert!(
                    (s_inf[flat] - w).abs() <= 1e-12 * w.max(1.0),
                    "{net} τ={tau} θ={theta} fy={fy}: {} vs {w}",
                    s_inf[flat]
                );
                let w2 = e["s_ls"].as_f64().unwrap();
                assert!((s_ls[flat] - w2).abs() <= 1e-12 * w2.max(1.0));
            }
            None => assert!(s_inf[flat].is_nan()),
        }
    }
}

#[test]
fn f32_fields_are_the_default_and_infeasible_points_are_nan_and_counted() {
    // θ = 0 puts the tensegrity's tendons along the bar: G = 0, so τ ≠ 0 is infeasible.
    let tmp = tempfile::tempdir().unwrap();
    let study = write_study(
        tmp.path(),
        "s.toml",
        r#"
network = "single-link-tensegrity"
metrics = ["s_inf"]
[[axes]]
name = "theta"
bind = "q.0"
values = [0.0, 90.0]
unit = "deg"
[[axes]]
name = "tau"
bind = "tau.0"
values = [-1.0, 0.0, 1.0]
[[reduce]]
metric = "s_inf"
over = ["tau"]
ops = ["max", "feasible_fraction"]
"#,
    );
    let out = tmp.path().join("r");
    taut()
        .args([
            "run",
            study.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "-q",
        ])
        .assert()
        .success();
    let bytes = std::fs::read(out.join("s_inf.npy")).unwrap();
    assert!(String::from_utf8_lossy(&bytes[..128]).contains("'<f4'"));
    let (_, v) = npy::read(&bytes).unwrap();
    assert!(v[0].is_nan() && v[2].is_nan() && v[1] == 0.0 && v[3..].iter().all(|x| x.is_finite()));
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(m["fields"][0]["infeasible"], 2);
    assert_eq!(m["fields"][0]["dtype"], "float32");
    let csv = std::fs::read_to_string(out.join("s_inf_over_tau.csv")).unwrap();
    let row: Vec<&str> = csv.lines().nth(1).unwrap().split(',').collect();
    // θ = 0: one feasible point (τ = 0) of three; the infeasible ones count as saturated.
    assert_eq!(row[0], "0");
    assert_eq!(row[2].parse::<f64>().unwrap(), 1.0 / 3.0);
    assert_eq!(row[4], "2");
}

#[test]
fn a_killed_run_resumes_without_recomputing_finished_chunks() {
    let tmp = tempfile::tempdir().unwrap();
    let study = write_study(
        tmp.path(),
        "p1.toml",
        r#"
network = "plant1"
metrics = ["s_inf"]
chunk_points = 4096
[[axes]]
name = "t1"
bind = "q.0"
range = [5.0, 35.0]
steps = 30
unit = "deg"
[[axes]]
name = "t2"
bind = "q.1"
range = [225.0, 255.0]
steps = 30
unit = "deg"
[[axes]]
name = "t3"
bind = "q.2"
range = [185.0, 215.0]
steps = 30
unit = "deg"
[[axes]]
name = "t4"
bind = "q.3"
range = [125.0, 155.0]
steps = 30
unit = "deg"
[[reduce]]
metric = "s_inf"
over = ["t3", "t4"]
ops = ["max", "mean", "feasible_fraction"]
"#,
    );
    let total_chunks = (30u64 * 30 * 30 * 30).div_ceil(4096);
    let out = tmp.path().join("killed");
    let mut child = std::process::Command::new(bin())
        .args([
            "run",
            study.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "-q",
            "--threads",
            "1",
            "--keep-chunks",
        ])
        .spawn()
        .unwrap();
    let chunks = out.join("chunks");
    let finished = |d: &Path| -> Vec<(String, std::time::SystemTime)> {
        let mut v: Vec<_> = std::fs::read_dir(d)
            .map(|r| {
                r.flatten()
                    .filter(|e| e.file_name().to_string_lossy().ends_with(".bin"))
                    .map(|e| {
                        (
                            e.file_name().to_string_lossy().into_owned(),
                            e.metadata().unwrap().modified().unwrap(),
                        )
                    })
                    .collect()
            })
            .unwrap_or_default();
        v.sort();
        v
    };
    let t0 = std::time::Instant::now();
    while finished(&chunks).len() < 3 {
        assert!(t0.elapsed().as_secs() < 120, "no chunk finished");
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let before = finished(&chunks);
    assert!(
        !out.join("manifest.json").exists(),
        "the run finished before it was killed"
    );
    assert!((before.len() as u64) < total_chunks);

    taut()
        .args([
            "run",
            study.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "-q",
            "--resume",
            "--keep-chunks",
        ])
        .assert()
        .success();
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(m["chunks_reused"].as_u64().unwrap(), before.len() as u64);
    assert_eq!(
        m["chunks_computed"].as_u64().unwrap(),
        total_chunks - before.len() as u64
    );
    let after = finished(&chunks);
    for (name, t) in &before {
        let (_, t2) = after
            .iter()
            .find(|(n, _)| n == name)
            .expect("finished chunk kept");
        assert_eq!(t, t2, "chunk {name} was rewritten");
    }

    let clean = tmp.path().join("clean");
    taut()
        .args([
            "run",
            study.to_str().unwrap(),
            "--out",
            clean.to_str().unwrap(),
            "-q",
        ])
        .assert()
        .success();
    assert_eq!(result_files(&out), result_files(&clean));

    // a finished result is not overwritten by accident
    let again = taut()
        .args([
            "run",
            study.to_str().unwrap(),
            "--out",
            clean.to_str().unwrap(),
            "-q",
        ])
        .output()
        .unwrap();
    assert!(!again.status.success());
    assert!(String::from_utf8_lossy(&again.stderr).contains("--resume"));
}

const GOOD: &str = r#"
network = "single-link-tensegrity"
metrics = ["s_inf"]
[[axes]]
name = "theta"
bind = "q.0"
range = [30.0, 150.0]
steps = 5
unit = "deg"
"#;

fn bad_study(text: &str, extra: &[&str], expect: &[&str]) {
    let tmp = tempfile::tempdir().unwrap();
    let study = write_study(tmp.path(), "bad.toml", text);
    let out = tmp.path().join("out");
    let mut args = vec![
        "run".to_string(),
        study.to_string_lossy().into_owned(),
        "--out".into(),
        out.to_string_lossy().into_owned(),
    ];
    args.extend(extra.iter().map(|s| s.to_string()));
    let o = taut().args(&args).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "accepted:\n{text}");
    assert!(!err.contains("panicked"), "{err}");
    for e in expect {
        assert!(err.contains(e), "message {err:?} lacks {e:?}");
    }
    assert!(!out.exists(), "left {} behind", out.display());
}

#[test]
fn bad_study_files_fail_clearly_and_leave_nothing() {
    bad_study(
        &format!("{GOOD}colour = \"red\"\n"),
        &[],
        &["unknown field", "colour"],
    );
    bad_study(
        &GOOD.replace("[30.0, 150.0]", "[150.0, 30.0]"),
        &[],
        &["axes[0]", "reversed"],
    );
    bad_study(
        &GOOD.replace("[30.0, 150.0]", "[30.0, 30.0]"),
        &[],
        &["axes[0]", "empty"],
    );
    bad_study(
        &GOOD.replace("steps = 5", "steps = 0"),
        &[],
        &["axes[0]", "steps", "≥ 1"],
    );
    bad_study(
        &GOOD.replace("q.0", "q.O"),
        &[],
        &["unknown binding", "did you mean `q.0`"],
    );
    bad_study(
        &GOOD
            .replace("bind = \"q.0\"", "bind = \"node.lefft.x\"")
            .replace("unit = \"deg\"", "unit = \"m\""),
        &[],
        &["did you mean `node.left.x`"],
    );
    bad_study(GOOD, &["--max-points", "4"], &["5 points", "--max-points"]);
    bad_study(
        &GOOD.replace("s_inf", "s_infinity"),
        &[],
        &["unknown metric", "s_inf"],
    );
    bad_study(
        &GOOD.replace("s_inf\"]", "worst_case\"]"),
        &[],
        &["torque_box"],
    );
    bad_study(
        &format!("{GOOD}[[reduce]]\nmetric = \"s_inf\"\nover = [\"tau\"]\nops = [\"max\"]\n"),
        &[],
        &["reduce[0].over", "no axis `tau`", "theta"],
    );
    bad_study(
        &GOOD.replace("single-link-tensegrity", "single-link-tensgrity"),
        &[],
        &["did you mean `single-link-tensegrity`"],
    );
}

#[test]
fn an_unwritable_output_directory_is_a_clear_error() {
    let tmp = tempfile::tempdir().unwrap();
    let study = write_study(tmp.path(), "ok.toml", GOOD);
    let blocker = tmp.path().join("file");
    std::fs::write(&blocker, b"not a directory").unwrap();
    let out = blocker.join("out");
    let o = taut()
        .args([
            "run",
            study.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("cannot create output directory"), "{err}");
}

/// A backend that fails after its first chunks, as a lost device would.
struct Failing {
    ok_chunks: u64,
}

impl taut::engine::Backend for Failing {
    fn describe(&self) -> String {
        "failing test backend".into()
    }
    fn name(&self) -> &'static str {
        "gpu"
    }
    fn eval_chunk(
        &self,
        study: &taut::study::Study,
        chunk: taut::engine::Chunk,
    ) -> Result<taut::engine::ChunkResult, taut::engine::BackendError> {
        if chunk.index < self.ok_chunks {
            Ok(taut::engine::cpu::eval_chunk(study, chunk))
        } else {
            Err(taut::engine::BackendError::Device(
                "device lost (simulated)".into(),
            ))
        }
    }
}

#[test]
fn a_failing_backend_finishes_on_the_cpu_and_keeps_finished_chunks() {
    let tmp = tempfile::tempdir().unwrap();
    let path = write_study(tmp.path(), "mixed.toml", MIXED);
    let study = taut::study::Study::load(&path).unwrap();
    let opts = |dir: &str| taut::engine::run::RunOptions {
        out: tmp.path().join(dir),
        shard: None,
        resume: false,
        quiet: true,
        max_points: u64::MAX,
        threads: Some(1),
        keep_chunks: false,
    };
    let s =
        taut::engine::run::run_study(&study, &Failing { ok_chunks: 3 }, &opts("failing")).unwrap();
    let m = s.manifest.unwrap();
    assert!(
        m.backend_detail.contains("remaining chunks on the CPU"),
        "{}",
        m.backend_detail
    );
    assert_eq!(m.chunks_computed, m.chunks);
    let clean = taut::engine::run::run_study(
        &study,
        &taut::engine::cpu::CpuBackend { threads: 1 },
        &opts("cpu"),
    )
    .unwrap();
    assert!(clean.complete);
    assert_eq!(
        result_files(&tmp.path().join("failing")),
        result_files(&tmp.path().join("cpu"))
    );
}
