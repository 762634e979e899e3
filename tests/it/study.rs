//! Studies through the real binary: shards, resume after SIGKILL, values
//! against `taut eval`, and bad study files.

use crate::common::taut;
use std::path::{Path, PathBuf};
use taut::output::npy;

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

/// The chunks of the result in `dir` that its journal records intact.
fn finished_chunks(dir: &Path) -> Vec<u64> {
    use taut::output::{fields::FieldFiles, Plan};
    let Ok(text) = std::fs::read_to_string(dir.join("plan.json")) else {
        return Vec::new();
    };
    let plan: Plan = serde_json::from_str(&text).unwrap();
    let Ok(files) = FieldFiles::open_read(dir, &plan) else {
        return Vec::new();
    };
    taut::run::chunk_status(dir, &plan, &files)
        .map(|s| s.good.iter().map(|r| r.index).collect())
        .unwrap_or_default()
}

/// A Plant 1 study of 40⁴ points in 4096-point chunks (several seconds on
/// one thread), with fields and a reduction.
const P1: &str = r#"
network = "plant1"
metrics = ["s_inf", "worst_case", "alpha"]
fields = ["s_inf", "alpha"]
chunk_points = 4096
[torque_box]
lo = [-5.0, -5.0, -5.0, -5.0]
hi = [5.0, 5.0, 5.0, 5.0]
[[axes]]
name = "t1"
bind = "q.0"
range = [5.0, 35.0]
steps = 40
unit = "deg"
[[axes]]
name = "t2"
bind = "q.1"
range = [225.0, 255.0]
steps = 40
unit = "deg"
[[axes]]
name = "t3"
bind = "q.2"
range = [185.0, 215.0]
steps = 40
unit = "deg"
[[axes]]
name = "t4"
bind = "q.3"
range = [125.0, 155.0]
steps = 40
unit = "deg"
[[reduce]]
metric = "s_inf"
over = ["t3", "t4"]
ops = ["max", "mean", "feasible_fraction"]
"#;

#[test]
fn runs_killed_at_random_moments_resume_to_the_clean_bytes() {
    let tmp = tempfile::tempdir().unwrap();
    let study = write_study(tmp.path(), "p1.toml", P1);
    let total_chunks = (40u64 * 40 * 40 * 40).div_ceil(4096);
    let clean = tmp.path().join("clean");
    taut()
        .args([
            "run",
            study.to_str().unwrap(),
            "--out",
            clean.to_str().unwrap(),
        ])
        .args(["-q", "--threads", "1"])
        .assert()
        .success();

    // Kill -9 at moments spread over the run (seeded), resuming each time;
    // the last resume runs to the end.
    let out = tmp.path().join("killed");
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut killed_partial = 0;
    for round in 0..4 {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        let frac = (seed % 1000) as f64 / 1000.0;
        let before = finished_chunks(&out);
        let mut cmd = std::process::Command::new(bin());
        cmd.args([
            "run",
            study.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .args(["-q", "--threads", "1"]);
        if round > 0 {
            cmd.arg("--resume");
        }
        let mut child = cmd.spawn().unwrap();
        // 0.3–2.5 s after the start: inside the run (which takes several
        // seconds) and, past the first second, after a commit or two.
        std::thread::sleep(std::time::Duration::from_secs_f64(0.3 + 2.2 * frac));
        let _ = child.kill(); // SIGKILL (a no-op when it already finished)
        child.wait().unwrap();
        let after = finished_chunks(&out);
        // What was finished stays finished.
        assert!(before.iter().all(|c| after.contains(c)), "round {round}");
        if !out.join("manifest.json").exists() {
            killed_partial += 1;
        }
    }
    assert!(killed_partial > 0, "every run finished before its kill");
    let reused = finished_chunks(&out).len() as u64;
    let was_complete = out.join("manifest.json").exists();
    taut()
        .args([
            "run",
            study.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .args(["-q", "--resume"])
        .assert()
        .success();
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    if !was_complete {
        // Exactly the chunks not recorded were computed.
        assert_eq!(m["chunks_reused"].as_u64().unwrap(), reused);
        assert_eq!(
            m["chunks_computed"].as_u64().unwrap(),
            total_chunks - reused
        );
    }
    assert_eq!(result_files(&out), result_files(&clean));
    let mut a = finished_chunks(&out);
    a.sort();
    assert_eq!(a, (0..total_chunks).collect::<Vec<_>>());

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

/// Byte offset of internal point `flat` of field `file` (f32, identity order).
fn data_offset(dir: &Path, file: &str, flat: u64) -> u64 {
    let bytes = std::fs::read(dir.join(file)).unwrap();
    let hlen = u16::from_le_bytes([bytes[8], bytes[9]]) as u64;
    10 + hlen + 4 * flat
}

fn flip_byte(path: &Path, at: u64) {
    let mut b = std::fs::read(path).unwrap();
    b[at as usize] ^= 0x10;
    std::fs::write(path, b).unwrap();
}

#[test]
fn corrupted_chunks_are_recomputed_by_resume_and_refused_by_merge_and_verify() {
    let tmp = tempfile::tempdir().unwrap();
    // MIXED with the torque axis last: internal order = file order, so the
    // chunk of a byte is its offset / chunk size.
    let text = MIXED.replace(
        "[[axes]]\nname = \"tau\"\nbind = \"tau.0\"\nrange = [-30.0, 30.0]\nsteps = 13\nunit = \"Nm\"\n",
        "",
    ) + "[[axes]]\nname = \"tau\"\nbind = \"tau.0\"\nrange = [-30.0, 30.0]\nsteps = 13\nunit = \"Nm\"\n";
    assert!(text.find("name = \"tau\"") > text.find("name = \"fy\""));
    let study = write_study(tmp.path(), "ordered.toml", &text);
    let run = |out: &Path, extra: &[&str]| {
        taut()
            .args([
                "run",
                study.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
                "-q",
            ])
            .args(extra)
            .output()
            .unwrap()
    };
    let clean = tmp.path().join("clean");
    assert!(run(&clean, &[]).status.success());
    let reference = result_files(&clean);
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(clean.join("manifest.json")).unwrap())
            .unwrap();
    let chunk_points = m["chunk_points"].as_u64().unwrap();
    let chunks = m["chunks"].as_u64().unwrap();
    assert!(chunks >= 3, "the study needs several chunks");
    let field = m["fields"][0]["file"].as_str().unwrap().to_string();
    let copy = |name: &str| {
        let d = tmp.path().join(name);
        std::fs::create_dir_all(&d).unwrap();
        for e in std::fs::read_dir(&clean).unwrap().flatten() {
            std::fs::copy(e.path(), d.join(e.file_name())).unwrap();
        }
        d
    };

    // 1. One flipped data byte in chunk 1: verify refuses it naming the
    //    chunk; resume recomputes exactly that chunk and restores the bytes.
    let d = copy("flip");
    flip_byte(&d.join(&field), data_offset(&d, &field, chunk_points + 5));
    let v = taut()
        .args(["verify", d.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(v.status.code(), Some(2));
    let err = String::from_utf8_lossy(&v.stderr);
    assert!(
        err.contains("chunk 1:") && err.contains("checksum"),
        "{err}"
    );
    let o = run(&d, &["--resume"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(m["chunks_computed"], 1);
    assert_eq!(result_files(&d), reference);

    // 2. A truncated field file: the chunks it cut are recomputed.
    let d = copy("trunc");
    let f = std::fs::OpenOptions::new()
        .write(true)
        .open(d.join(&field))
        .unwrap();
    f.set_len(data_offset(&d, &field, chunk_points * (chunks - 1) - 3))
        .unwrap();
    drop(f);
    assert!(run(&d, &["--resume"]).status.success());
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(m["chunks_computed"], 2);
    assert_eq!(result_files(&d), reference);

    // 3. A corrupted journal record (and garbage appended): that chunk is
    //    recomputed, the others kept; nothing panics.
    let d = copy("journal");
    let jpath = d.join("journal.bin");
    let mut j = std::fs::read(&jpath).unwrap();
    let at = j.len() / 2;
    j[at] ^= 0xff;
    j.extend_from_slice(b"CHNK\xff\xff\xff\xff garbage");
    std::fs::write(&jpath, &j).unwrap();
    let o = run(&d, &["--resume"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(m["chunks_computed"], 1);
    assert_eq!(result_files(&d), reference);

    // 4. merge refuses a shard whose chunk bytes were flipped, naming it.
    let s1 = tmp.path().join("s1");
    let s2 = tmp.path().join("s2");
    assert!(run(&s1, &["--shard", "1/2"]).status.success());
    assert!(run(&s2, &["--shard", "2/2"]).status.success());
    flip_byte(&s2.join(&field), data_offset(&s2, &field, chunk_points + 1));
    let o = taut()
        .args(["merge", s1.to_str().unwrap(), s2.to_str().unwrap()])
        .args(["--out", tmp.path().join("m").to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("chunk 1 does not match its checksum"), "{err}");
    // ... and `--resume` on that shard repairs it, so the merge then succeeds.
    assert!(run(&s2, &["--shard", "2/2", "--resume"]).status.success());
    let merged = tmp.path().join("m2");
    taut()
        .args(["merge", s1.to_str().unwrap(), s2.to_str().unwrap()])
        .args(["--out", merged.to_str().unwrap()])
        .assert()
        .success();
    assert_eq!(result_files(&merged), reference);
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
    fn eval_chunk_into(
        &self,
        study: &taut::study::Study,
        chunk: taut::engine::Chunk,
        sink: &mut dyn taut::engine::FieldSink,
    ) -> Result<Vec<Vec<taut::engine::Agg>>, taut::engine::BackendError> {
        if chunk.index < self.ok_chunks {
            taut::engine::cpu::eval_chunk_into(study, chunk, sink)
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
    let opts = |dir: &str| taut::run::RunOptions {
        out: tmp.path().join(dir),
        shard: None,
        resume: false,
        quiet: true,
        max_points: u64::MAX,
        threads: Some(1),
    };
    let s = taut::run::run_study(&study, &Failing { ok_chunks: 3 }, &opts("failing")).unwrap();
    let m = s.manifest.unwrap();
    assert!(
        m.backend_detail.contains("remaining chunks on the CPU"),
        "{}",
        m.backend_detail
    );
    assert_eq!(m.chunks_computed, m.chunks);
    let clean = taut::run::run_study(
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

#[test]
fn the_avx2_and_baseline_kernels_give_the_same_bytes() {
    // Every metric along torque lines, a torque box, reductions: the study
    // run with the AVX2 copies of the hot loops (where the CPU has AVX2) and
    // with the baseline copies (TAUT_NO_AVX2=1).
    let tmp = tempfile::tempdir().unwrap();
    let text = MIXED.replace(
        "metrics = [\"s_inf\", \"s_ls\", \"ratio\", \"margin\"]",
        "metrics = [\"s_inf\", \"s_ls\", \"ratio\", \"margin\", \"worst_case\", \"alpha\", \"bound_ls\"]",
    ) + "[torque_box]\nlo = [-3.0]\nhi = [3.0]\n";
    let study = write_study(tmp.path(), "all.toml", &text);
    let mut results = Vec::new();
    for no_avx2 in [false, true] {
        let out = tmp.path().join(format!("r{no_avx2}"));
        let mut cmd = taut();
        cmd.args([
            "run",
            study.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "-q",
        ]);
        if no_avx2 {
            cmd.env("TAUT_NO_AVX2", "1");
        } else {
            cmd.env_remove("TAUT_NO_AVX2");
        }
        cmd.assert().success();
        results.push(result_files(&out));
    }
    assert_eq!(results[0].len(), 7 + 2);
    assert_eq!(results[0], results[1]);
}

#[test]
fn a_result_directory_in_use_is_refused_with_the_holder() {
    let tmp = tempfile::tempdir().unwrap();
    let study = write_study(tmp.path(), "p1.toml", P1);
    let out = tmp.path().join("busy");
    let mut first = std::process::Command::new(bin())
        .args([
            "run",
            study.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .args(["-q", "--threads", "1"])
        .spawn()
        .unwrap();
    // Until the first run holds the lock (its plan is written under it).
    let t0 = std::time::Instant::now();
    while !out.join("plan.json").exists() {
        assert!(t0.elapsed().as_secs() < 60);
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    for extra in [&["--resume"][..], &[]] {
        let o = taut()
            .args([
                "run",
                study.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
                "-q",
            ])
            .args(extra)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success());
        assert!(
            err.contains(&format!("is in use by process {}", first.id())),
            "{err}"
        );
    }
    let o = taut()
        .args([
            "merge",
            out.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(!o.status.success());
    first.kill().unwrap();
    first.wait().unwrap();
    // Released with its process.
    assert!(taut::run::DirLock::acquire(&out).is_ok());
}

#[test]
fn network_files_are_read_beside_the_study_and_pinned_by_their_bytes() {
    let tmp = tempfile::tempdir().unwrap();
    let net = String::from_utf8(
        taut()
            .args(["plants", "--toml", "single-link-tensegrity"])
            .output()
            .unwrap()
            .stdout,
    )
    .unwrap();
    assert!(net.contains("yield = 100.0"));
    // The study's directory holds arm.toml; the directory it is run from
    // holds another arm.toml (yields 50 N), which must not be read.
    let sdir = tmp.path().join("study");
    let cwd = tmp.path().join("elsewhere");
    std::fs::create_dir_all(&sdir).unwrap();
    std::fs::create_dir_all(&cwd).unwrap();
    std::fs::write(sdir.join("arm.toml"), &net).unwrap();
    std::fs::write(
        cwd.join("arm.toml"),
        net.replace("yield = 100.0", "yield = 50.0"),
    )
    .unwrap();
    let study = write_study(
        &sdir,
        "s.toml",
        r#"
network = "arm.toml"
metrics = ["s_inf"]
chunk_points = 8
[[axes]]
name = "theta"
bind = "q.0"
range = [30.0, 150.0]
steps = 9
unit = "deg"
[[axes]]
name = "tau"
bind = "tau.0"
range = [-20.0, 20.0]
steps = 5
unit = "Nm"
"#,
    );
    let run = |out: &Path, extra: &[&str]| {
        taut()
            .current_dir(&cwd)
            .args([
                "run",
                study.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
                "-q",
            ])
            .args(extra)
            .output()
            .unwrap()
    };
    let full = tmp.path().join("full");
    assert!(run(&full, &[]).status.success());
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(full.join("manifest.json")).unwrap())
            .unwrap();
    let pinned = m["inputs"][0]["path"].as_str().unwrap().to_string();
    assert!(pinned.ends_with("study/arm.toml"), "{pinned}");
    assert_eq!(m["inputs"].as_array().unwrap().len(), 1);
    // The same study run from its own directory: the same result.
    let here = tmp.path().join("here");
    taut()
        .current_dir(&sdir)
        .args(["run", "s.toml", "--out", here.to_str().unwrap(), "-q"])
        .assert()
        .success();
    assert_eq!(result_files(&here), result_files(&full));

    // Shard 1 of 2, then the network file is edited, then shard 2.
    let (s1, s2) = (tmp.path().join("s1"), tmp.path().join("s2"));
    assert!(run(&s1, &["--shard", "1/2"]).status.success());
    std::fs::write(
        sdir.join("arm.toml"),
        net.replace("yield = 100.0", "yield = 90.0"),
    )
    .unwrap();
    assert!(run(&s2, &["--shard", "2/2"]).status.success());
    let o = taut()
        .args(["merge", s1.to_str().unwrap(), s2.to_str().unwrap()])
        .args(["--out", tmp.path().join("m").to_str().unwrap()])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(err.contains("arm.toml has changed since the run"), "{err}");
    // --resume and verify of the first result name the file too.
    let o = run(&s1, &["--shard", "1/2", "--resume"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(err.contains("arm.toml has changed since the run"), "{err}");
    let o = taut()
        .args(["verify", full.to_str().unwrap()])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("arm.toml has changed since the run"), "{err}");
}
