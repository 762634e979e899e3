//! Results a user can trust: every number guarded at the boundary, result
//! directories protected, `verify` checking all it reads, no crash on any
//! input. One test per way `main` once gave a wrong result without a word
//! or crashed.

use crate::common::{taut, write_file};
use std::path::Path;

/// A small study of the single-link tensegrity with a field and reductions.
const SMALL: &str = r#"
network = "single-link-tensegrity"
metrics = ["s_inf", "s_ls"]
yield = 100.0
chunk_points = 50

[[axes]]
name = "theta"
bind = "q.0"
range = [30.0, 150.0]
steps = 13
unit = "deg"

[[axes]]
name = "tau"
bind = "tau.0"
range = [-40.0, 40.0]
steps = 17
unit = "Nm"

[[reduce]]
metric = "s_inf"
over = ["tau"]
ops = ["max", "min", "mean", "feasible_fraction"]
"#;

fn run_ok(study: &Path, out: &Path) {
    let o = taut()
        .args(["run", "-q", "--backend", "cpu", "--out"])
        .arg(out)
        .arg(study)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// Runs `args` and returns (exit code, stderr), asserting it did not panic.
fn code_and_err(args: &[&str]) -> (i32, String) {
    let o = taut().args(args).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(!err.contains("panicked"), "{err}");
    (o.status.code().unwrap_or(-1), err)
}

fn eval_json(args: &[&str]) -> serde_json::Value {
    let o = taut()
        .arg("eval")
        .args(args)
        .arg("--json")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

#[test]
fn a_nan_torque_in_a_study_is_refused_with_its_name() {
    let tmp = tempfile::tempdir().unwrap();
    let study = write_file(tmp.path(), "nan.toml", &format!("tau = [nan]\n{SMALL}"));
    let out = tmp.path().join("out");
    let (code, err) = code_and_err(&[
        "run",
        study.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("tau[0] = NaN is not a finite number"), "{err}");
    assert!(err.contains("nan.toml"), "{err}");
    assert!(!out.exists());
}

#[test]
fn numbers_beyond_the_guarded_range_are_refused_everywhere() {
    // the command line
    let (code, err) = code_and_err(&[
        "eval",
        "single-link-tensegrity",
        "--q",
        "0",
        "--tau",
        "1e155",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("1e155") && err.contains("1e12"), "{err}");
    let (code, err) = code_and_err(&[
        "eval",
        "single-link-tensegrity",
        "--q",
        "30deg",
        "--tau",
        "1",
        "--fy",
        "1e155",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--fy = 1e155"), "{err}");
    // a study's yield and axis range
    let tmp = tempfile::tempdir().unwrap();
    for (name, text, expect) in [
        (
            "fy.toml",
            SMALL.replace("yield = 100.0", "yield = 1e155"),
            "yield = 1e155",
        ),
        (
            "range.toml",
            SMALL.replace("[-40.0, 40.0]", "[-1e200, 40.0]"),
            "axes[1].range[0] = -1e200",
        ),
    ] {
        let study = write_file(tmp.path(), name, &text);
        let out = tmp.path().join(name.replace(".toml", ""));
        let (code, err) = code_and_err(&[
            "run",
            study.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, 2, "{err}");
        assert!(err.contains(expect), "{err} lacks {expect}");
    }
    // a network file
    let o = taut()
        .args(["plants", "--toml", "single-link-tensegrity"])
        .output()
        .unwrap();
    let text = String::from_utf8(o.stdout)
        .unwrap()
        .replace("length = 0.8660254037844386", "length = 1e300");
    assert!(text.contains("1e300"));
    let net = write_file(tmp.path(), "net.toml", &text);
    let (code, err) = code_and_err(&["eval", net.to_str().unwrap(), "--q", "30deg", "--tau", "1"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("length = 1e300") && err.contains("net.toml"),
        "{err}"
    );
}

/// The f32 kernel takes a study only when every number it is given fits
/// its safe range; the CPU engine takes the rest.
#[test]
fn the_gpu_engine_keeps_numbers_beyond_f32s_safe_range_off_the_device() {
    let ok = taut::study::Study::parse(SMALL, None).unwrap();
    assert!(taut::engine::gpu::GpuBackend::supports(&ok).is_ok());
    // A torque beyond the range: pass 2 cannot hold it, the study is refused.
    let study =
        taut::study::Study::parse(&SMALL.replace("[-40.0, 40.0]", "[-4e7, 4e7]"), None).unwrap();
    let why = taut::engine::gpu::GpuBackend::supports(&study).unwrap_err();
    assert!(why.contains("f32 kernel"), "{why}");
    // A yield below it: pass 1 is not run on the device (its f32 products
    // would overflow); the host computes the table in f64, pass 2 still runs.
    let study =
        taut::study::Study::parse(&SMALL.replace("yield = 100.0", "yield = 1e-7"), None).unwrap();
    assert!(taut::engine::gpu::GpuBackend::supports(&study).is_ok());
    let why = taut::engine::gpu::encode::encode(&study)
        .unwrap()
        .device_pass1
        .unwrap_err();
    assert!(why.contains("f32 kernel"), "{why}");
    // `auto` then runs it on the CPU, with the reason.
    let tmp = tempfile::tempdir().unwrap();
    let study = write_file(
        tmp.path(),
        "s.toml",
        &SMALL.replace("[-40.0, 40.0]", "[-4e7, 4e7]"),
    );
    let out = tmp.path().join("out");
    let (code, err) = code_and_err(&[
        "run",
        study.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("f32 kernel") && err.contains("running on the CPU"),
        "{err}"
    );
}

/// `S∞` and `S₂` are dimensionless: scaling every force (yields and torque)
/// by `k` leaves them unchanged, and the tensions scale by `k` — for `k`
/// from 1e-9 to 1e9, i.e. yields from 1e-7 to 1e11 N, where squaring the
/// torque or yield in an unscaled norm would have lost or overflowed it.
#[test]
fn forces_far_apart_in_magnitude_evaluate_correctly() {
    let base = eval_json(&[
        "single-link-tensegrity",
        "--q",
        "60deg",
        "--tau",
        "10",
        "--fy",
        "100",
    ]);
    let s0 = base["s_inf"].as_f64().unwrap();
    let l0 = base["s_ls"].as_f64().unwrap();
    assert!(s0 > 0.05 && s0 < 1.0, "{s0}");
    for k in [1e-9, 1e-4, 1e4, 1e9] {
        let v = eval_json(&[
            "single-link-tensegrity",
            "--q",
            "60deg",
            "--tau",
            &format!("{:e}", 10.0 * k),
            "--fy",
            &format!("{:e}", 100.0 * k),
        ]);
        let s = v["s_inf"].as_f64().unwrap();
        let l = v["s_ls"].as_f64().unwrap();
        assert!((s - s0).abs() < 1e-12, "k = {k}: S∞ {s} vs {s0}");
        assert!((l - l0).abs() < 1e-12, "k = {k}: S₂ {l} vs {l0}");
        // G t∞ = τ: the tensions produce the torque, at the scale k
        let g: Vec<f64> = v["G"][0]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        let t: Vec<f64> = v["t_inf"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        let tau: f64 = g.iter().zip(&t).map(|(a, b)| a * b).sum();
        assert!(
            (tau - 10.0 * k).abs() <= 1e-9 * 10.0 * k,
            "k = {k}: G t = {tau}"
        );
    }
    // A torque 1e11 where G vanishes (θ = 0: both tendons along the link)
    // is outside range(G), not a perfect saturation of 0.
    let v = eval_json(&["single-link-tensegrity", "--q", "0", "--tau", "1e11"]);
    assert_eq!(v["feasible"], false);
    assert!(
        v["infeasible"]
            .as_str()
            .unwrap()
            .contains("outside range(G)"),
        "{v}"
    );
}

#[test]
fn a_worst_case_over_a_box_with_too_many_vertices_is_an_error() {
    let tmp = tempfile::tempdir().unwrap();
    let lo: Vec<String> = (0..21)
        .map(|i| if i < 13 { "-1".into() } else { "0".into() })
        .collect();
    let hi: Vec<String> = (0..21)
        .map(|i| if i < 13 { "1".into() } else { "0".into() })
        .collect();
    let text = format!(
        r#"
network = "plant2"
metrics = ["worst_case"]
yield = 100.0

[torque_box]
lo = [{}]
hi = [{}]

[[axes]]
name = "load"
bind = "tau.8"
range = [-1.0, 1.0]
steps = 2
unit = "N"
"#,
        lo.join(", "),
        hi.join(", ")
    );
    let study = write_file(tmp.path(), "box.toml", &text);
    let out = tmp.path().join("out");
    let (code, err) = code_and_err(&[
        "run",
        study.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("13 non-zero widths") && err.contains("plant2"),
        "{err}"
    );
    assert!(!out.exists());
}

#[test]
fn run_and_merge_refuse_a_directory_that_holds_something_else() {
    let tmp = tempfile::tempdir().unwrap();
    let study = write_file(tmp.path(), "s.toml", SMALL);
    let foreign = tmp.path().join("photos");
    std::fs::create_dir(&foreign).unwrap();
    std::fs::write(foreign.join("holiday.jpg"), b"not ours").unwrap();
    let (code, err) = code_and_err(&[
        "run",
        study.to_str().unwrap(),
        "--out",
        foreign.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("not empty") && err.contains("holiday.jpg"),
        "{err}"
    );
    // merge: a finished shard set into the same foreign directory
    let a = tmp.path().join("a");
    let o = taut()
        .args(["run", "-q", "--backend", "cpu", "--shard", "1/1", "--out"])
        .arg(&a)
        .arg(&study)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (code, err) = code_and_err(&[
        "merge",
        a.to_str().unwrap(),
        "--out",
        foreign.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("not empty"), "{err}");
    assert!(!foreign.join("manifest.json").exists());
    assert_eq!(
        std::fs::read_dir(&foreign).unwrap().count(),
        1,
        "only the photo stays"
    );
}

#[test]
fn resume_restores_every_listed_file_of_a_finished_result() {
    let tmp = tempfile::tempdir().unwrap();
    let study = write_file(tmp.path(), "s.toml", SMALL);
    let out = tmp.path().join("out");
    run_ok(&study, &out);
    let field = std::fs::read(out.join("s_inf.npy")).unwrap();
    let csv_name = "s_inf_over_tau.csv";
    let csv = std::fs::read(out.join(csv_name)).unwrap();
    let resume = || {
        let o = taut()
            .args(["run", "--resume", "--backend", "cpu", "--out"])
            .arg(&out)
            .arg(&study)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr).into_owned();
        assert!(o.status.success(), "{err}");
        err
    };
    // Every chunk intact, a reduction edited: rewritten from the journal.
    std::fs::write(out.join(csv_name), b"theta,max\n1,2\n").unwrap();
    let err = resume();
    assert_eq!(std::fs::read(out.join(csv_name)).unwrap(), csv, "{err}");
    assert!(err.contains(csv_name), "{err}");
    // A field deleted: its chunks are recomputed.
    std::fs::remove_file(out.join("s_inf.npy")).unwrap();
    std::fs::remove_file(out.join(csv_name)).unwrap();
    let err = resume();
    assert_eq!(
        std::fs::read(out.join("s_inf.npy")).unwrap(),
        field,
        "{err}"
    );
    assert_eq!(std::fs::read(out.join(csv_name)).unwrap(), csv, "{err}");
    let (code, err) = code_and_err(&["verify", out.to_str().unwrap(), "--samples", "5"]);
    assert_eq!(code, 0, "{err}");
}

#[test]
fn a_failing_plot_leaves_a_valid_result_and_says_so() {
    let tmp = tempfile::tempdir().unwrap();
    // Planned fine, fails when drawn: its folder would be the file
    // `study.toml` the run copies into the result.
    let text = format!(
        "{SMALL}\n[[plot]]\nfile = \"study.toml/fig.png\"\nmetric = \"s_inf\"\nx = \"theta\"\ny = \"tau\"\n"
    );
    let study = write_file(tmp.path(), "s.toml", &text);
    let out = tmp.path().join("out");
    let (code, err) = code_and_err(&[
        "run",
        "--backend",
        "cpu",
        study.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 4, "{err}");
    assert!(err.contains("complete and valid"), "{err}");
    assert!(
        !err.contains("done:"),
        "success reported before the plot: {err}"
    );
    let (code, err) = code_and_err(&["verify", out.to_str().unwrap(), "--samples", "5"]);
    assert_eq!(code, 0, "{err}");
}

fn edit_json(path: &Path, f: impl FnOnce(&mut serde_json::Value)) {
    let mut v: serde_json::Value = serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap();
    f(&mut v);
    std::fs::write(path, serde_json::to_vec_pretty(&v).unwrap()).unwrap();
}

#[test]
fn verify_checks_axis_values_and_reductions() {
    let tmp = tempfile::tempdir().unwrap();
    let study = write_file(tmp.path(), "s.toml", SMALL);
    let out = tmp.path().join("out");
    run_ok(&study, &out);
    let (code, err) = code_and_err(&["verify", out.to_str().unwrap(), "--samples", "5"]);
    assert_eq!(code, 0, "{err}");

    // An edited axis value in the manifest.
    let axes = tmp.path().join("axes");
    copy_dir(&out, &axes);
    edit_json(&axes.join("manifest.json"), |v| {
        v["axes"][0]["values"][3] = 61.5.into()
    });
    let (code, err) = code_and_err(&["verify", axes.to_str().unwrap(), "--samples", "5"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("axis `theta`") && err.contains("value [3]"),
        "{err}"
    );

    // An edited reduction value.
    let red = tmp.path().join("red");
    copy_dir(&out, &red);
    let p = red.join("s_inf_over_tau.csv");
    let text = std::fs::read_to_string(&p).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let mut cols: Vec<String> = lines[2].split(',').map(String::from).collect();
    cols[1] = "0.5".into(); // the max of the second θ
    lines[2] = cols.join(",");
    std::fs::write(&p, lines.join("\n") + "\n").unwrap();
    let o = taut()
        .args(["verify"])
        .arg(&red)
        .args(["--samples", "5"])
        .output()
        .unwrap();
    let report = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{report}");
    assert!(
        report.contains("s_inf_over_tau.csv") && report.contains("DIFFERS"),
        "{report}"
    );
    assert!(report.contains("cells that disagree: 1"), "{report}");
}

/// A worst case over a box of 2¹³ vertices on the facet path is computed
/// exactly but cannot be checked by LP (more than 4096 LPs per point):
/// verify says so and exits 3, as documented, not 0.
#[test]
fn verify_exits_3_when_a_field_is_not_checkable() {
    let tmp = tempfile::tempdir().unwrap();
    // 13 pulley joints on one chain, 14 pulley tendons: facets (C(14, 12) subsets).
    let mut net = String::from(
        "name = \"snake\"\nyield = 100.0\n\n[[chains]]\nname = \"c\"\nbase = [0.0, 0.0]\n",
    );
    for i in 0..13 {
        net += &format!("[[chains.bars]]\nname = \"b{i}\"\nlength = 0.1\ncom = 0.05\nmass = 0.1\ninertia = 0.001\n");
    }
    for j in 0..14 {
        let radii: Vec<String> = (0..13)
            .map(|i| {
                format!(
                    "{:.3}",
                    0.01 * (1.0 + ((i * 7 + j * 3) % 5) as f64)
                        * if (i + j) % 2 == 0 { 1.0 } else { -1.0 }
                )
            })
            .collect();
        net += &format!(
            "\n[[tendons]]\nname = \"t{j}\"\nchain = \"c\"\nradii = [{}]\n",
            radii.join(", ")
        );
    }
    write_file(tmp.path(), "snake.toml", &net);
    let ones = vec!["0.01"; 13].join(", ");
    let text = format!(
        "network = \"snake.toml\"\nmetrics = [\"worst_case\"]\n\n[torque_box]\nlo = [{}]\nhi = [{ones}]\n\n[[axes]]\nname = \"tau0\"\nbind = \"tau.0\"\nvalues = [0.0, 0.01]\nunit = \"Nm\"\n",
        ones.replace("0.01", "-0.01")
    );
    let study = write_file(tmp.path(), "s.toml", &text);
    let out = tmp.path().join("out");
    run_ok(&study, &out);
    let o = taut().args(["verify"]).arg(&out).output().unwrap();
    let report = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        o.status.code(),
        Some(3),
        "{report}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(report.contains("not checkable"), "{report}");
}

#[test]
fn huge_grids_are_refused_before_anything_is_allocated() {
    let tmp = tempfile::tempdir().unwrap();
    for (steps, expect) in [
        ("1000000000000", "more than one axis may have"),
        ("100000000", "more than one axis may have"),
    ] {
        let study = write_file(
            tmp.path(),
            "big.toml",
            &SMALL.replace("steps = 17", &format!("steps = {steps}")),
        );
        let out = tmp.path().join("out");
        let (code, err) = code_and_err(&[
            "run",
            study.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, 2, "{err}");
        assert!(err.contains(expect), "{err}");
    }
    // four axes of 2²² each: 2⁸⁸ points, refused from the sizes alone
    let mut text = SMALL
        .replace("steps = 17", "steps = 4194304")
        .replace("steps = 13", "steps = 4194304");
    text += "\n[[axes]]\nname = \"f\"\nbind = \"yield\"\nrange = [1.0, 2.0]\nsteps = 4194304\n";
    let study = write_file(tmp.path(), "grid.toml", &text);
    let (code, err) = code_and_err(&[
        "run",
        study.to_str().unwrap(),
        "--out",
        tmp.path().join("o").to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("more than taut evaluates"), "{err}");
}

#[test]
fn picture_sizes_are_capped_with_a_clear_error() {
    let tmp = tempfile::tempdir().unwrap();
    let study = write_file(tmp.path(), "s.toml", SMALL);
    let out = tmp.path().join("out");
    run_ok(&study, &out);
    let png = tmp.path().join("big.png");
    let (code, err) = code_and_err(&[
        "plot",
        out.to_str().unwrap(),
        "--metric",
        "s_inf",
        "--x",
        "theta",
        "--y",
        "tau",
        "--width",
        "100000",
        "--height",
        "100000",
        "--out",
        png.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("too large"), "{err}");
    assert!(!png.exists());
    let (code, err) = code_and_err(&[
        "draw",
        "plant1",
        "--q",
        "0,0,0,0",
        "--width",
        "100000",
        "--height",
        "100000",
        "--out",
        png.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("too large"), "{err}");
}

/// `taut eval` on a network of 1000 tendons takes the engine's solver
/// (facets need no nullspace basis) and agrees with the closed form of a
/// rank-1 network: `S∞ = |τ − ĝ·1| / Σ|ĝ_j|` with `ĝ_j = g_j f_y/2`.
#[test]
fn eval_handles_a_thousand_tendons() {
    let tmp = tempfile::tempdir().unwrap();
    let mut net = String::from(
        "name = \"thousand\"\nyield = 100.0\n\n[[chains]]\nname = \"arm\"\nbase = [0.0, 0.0]\n[[chains.bars]]\nname = \"link\"\nlength = 1.0\ncom = 0.5\nmass = 1.0\ninertia = 0.08\n\n[[nodes]]\nname = \"tip\"\nbar = \"link\"\nalong_fraction = 1.0\nacross = 0.0\n",
    );
    for i in 0..1000 {
        let a = 2.0 * std::f64::consts::PI * i as f64 / 1000.0 + 0.001;
        net += &format!(
            "\n[[nodes]]\nname = \"b{i}\"\nbase = [{}, {}]\n",
            2.0 * a.cos(),
            2.0 * a.sin()
        );
    }
    for i in 0..1000 {
        net += &format!("\n[[tendons]]\nname = \"t{i}\"\nfrom = \"b{i}\"\nto = \"tip\"\n");
    }
    let path = write_file(tmp.path(), "thousand.toml", &net);
    // Ran for more than 10 minutes on `main` (an O(m⁴) nullspace basis);
    // a timeout turns a return of that into a failure, not a hang.
    let o = taut()
        .args([
            "eval",
            path.to_str().unwrap(),
            "--q",
            "30deg",
            "--tau",
            "40",
            "--json",
        ])
        .timeout(std::time::Duration::from_secs(120))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let g: Vec<f64> = v["G"][0]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!(g.len(), 1000);
    let ghat: Vec<f64> = g.iter().map(|x| x * 50.0).collect();
    let b = 40.0 - ghat.iter().sum::<f64>();
    let expect = b.abs() / ghat.iter().map(|x| x.abs()).sum::<f64>();
    let s = v["s_inf"].as_f64().unwrap();
    assert!((s - expect).abs() < 1e-12, "S∞ {s}, closed form {expect}");
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap().flatten() {
        if e.file_type().unwrap().is_file() {
            std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
        }
    }
}

/// Names go into CSV cells, generated TOML and comments: a name with a
/// newline, a carriage return, a comma or a double quote is refused where
/// the network is read (file or built-in edited in code), with the item
/// named; before, a tendon name "a\nb" split a CSV row in two.
#[test]
fn names_cannot_leave_their_cell() {
    use taut::model::file::{any_to_toml, resolve_any};
    for bad in ["a\nb", "a\rb", "a,b", "a\"b", "a\u{2028}b", "a\u{0}b"] {
        let mut net = resolve_any("single-link-tensegrity", None).unwrap();
        if let taut::model::AnyNetwork::Planar(n) = &mut net {
            n.tendons[0].name = bad.to_string();
        }
        let e = net.validate().unwrap_err().to_string();
        assert!(
            e.contains("tendon") && e.contains("may not hold"),
            "{bad:?}: {e}"
        );
        // And from a file: the TOML writer quotes it, the reader refuses it.
        let text = any_to_toml(&net).unwrap();
        let tmp = tempfile::tempdir().unwrap();
        let f = write_file(tmp.path(), "n.toml", &text);
        let e = resolve_any(f.to_str().unwrap(), None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("may not hold"), "{bad:?}: {e}");
    }
    // What a name may hold (non-ASCII, combining marks, spaces) round-trips.
    let mut net = resolve_any("single-link-tensegrity", None).unwrap();
    if let taut::model::AnyNetwork::Planar(n) = &mut net {
        n.tendons[0].name = "te\u{301}ndon 1 / \\ '#".to_string();
    }
    net.validate().unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let f = write_file(tmp.path(), "n.toml", &any_to_toml(&net).unwrap());
    let back = resolve_any(f.to_str().unwrap(), None).unwrap();
    assert_eq!(back.tendon_names(), net.tendon_names());
}

/// `taut compare --tau` text reaches the generated study as numbers only: a
/// value that tries to close the array and add a table is refused.
#[test]
fn compare_tau_cannot_add_study_lines() {
    let tmp = tempfile::tempdir().unwrap();
    let o = taut()
        .args([
            "compare",
            "single-link-tensegrity",
            "single-link-pulley",
            "--x",
            "q.0=30deg..150deg:5",
            "--y",
            "tau.0=-10..10:5",
            "--tau",
            "0]\n[[plot]]\nfile = \"x.png\"\nmetrics = [\"s_inf\"",
            "--out",
        ])
        .arg(tmp.path().join("c"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    // the whole text is one entry of `tau`, which is not a torque
    assert!(
        !o.status.success() && err.contains("tau[0]") && err.contains("is not a torque"),
        "{err}"
    );
    assert!(!tmp.path().join("c").join("x.png").exists());
}

/// Plant 2's home pose written with a unit on every entry: its angles in
/// degrees, a free bar's x, y, z in metres (`AnyNetwork::coordinate_kind`).
fn plant2_home_with_units(length_unit: &str, angle_unit: &str) -> String {
    let net = taut::model::AnyNetwork::Spatial(taut::model::spatial::plant2(100.0));
    taut::model::spatial::plant2_home()
        .iter()
        .enumerate()
        .map(|(k, v)| match net.coordinate_kind(k) {
            taut::model::units::Kind::Angle if angle_unit == "deg" => {
                format!("{:?}deg", v.to_degrees())
            }
            taut::model::units::Kind::Angle => format!("{v:?}{angle_unit}"),
            _ => format!("{v:?}{length_unit}"),
        })
        .collect::<Vec<_>>()
        .join(",")
}

#[test]
fn a_unit_must_fit_what_it_measures_on_the_command_line() {
    // every entry in a unit of its kind: the home pose itself
    let home = eval_json(&["plant2", "--q", "home", "--tau", "zero"]);
    let q = plant2_home_with_units("m", "deg");
    let same = eval_json(&["plant2", "--q", &q, "--tau", "zero"]);
    let s = |v: &serde_json::Value| v["s_inf"].as_f64().unwrap();
    assert!((s(&home) - s(&same)).abs() < 1e-9, "{home} vs {same}");
    // degrees on a free bar's x (coordinate 6, bar12.x): refused, named
    let q = plant2_home_with_units("deg", "deg");
    let (code, err) = code_and_err(&["eval", "plant2", "--q", &q, "--tau", "zero"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--q entry 6") && err.contains("is an angle, and this is a length"),
        "{err}"
    );
    // metres on an angle
    let q = plant2_home_with_units("m", "m");
    let (code, err) = code_and_err(&["eval", "plant2", "--q", &q, "--tau", "zero"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--q entry 0") && err.contains("is a length, and this is an angle"),
        "{err}"
    );
    // a force on a torque, a torque on a force
    let mut tau = vec!["0"; 21];
    tau[0] = "3N";
    let (code, err) = code_and_err(&["eval", "plant2", "--q", "home", "--tau", &tau.join(",")]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--tau entry 0") && err.contains("this is a torque"),
        "{err}"
    );
    tau[0] = "0";
    tau[8] = "3Nm";
    let (code, err) = code_and_err(&["eval", "plant2", "--q", "home", "--tau", &tau.join(",")]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--tau entry 8") && err.contains("this is a force"),
        "{err}"
    );
    tau[8] = "3N";
    let loaded = eval_json(&["plant2", "--q", "home", "--tau", &tau.join(",")]);
    tau[8] = "3";
    let bare = eval_json(&["plant2", "--q", "home", "--tau", &tau.join(",")]);
    assert_eq!(s(&loaded), s(&bare));
    // planar: degrees yes, metres no
    let (code, err) = code_and_err(&[
        "eval",
        "single-link-tensegrity",
        "--q",
        "0.5m",
        "--tau",
        "1",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("this is an angle"), "{err}");
}

/// One axis `bind`/`unit` on `network`, parsed.
fn one_axis(network: &str, bind: &str, unit: &str) -> Result<taut::study::Study, String> {
    let text = format!(
        "network = \"{network}\"\nmetrics = [\"s_inf\"]\nyield = 100.0\n\n[[axes]]\nname = \"a\"\nbind = \"{bind}\"\nrange = [0.0, 0.1]\nsteps = 2\nunit = \"{unit}\"\n"
    );
    taut::study::Study::parse(&text, None).map_err(|e| e.to_string())
}

#[test]
fn a_study_axis_unit_must_fit_its_binding() {
    for (network, bind, unit, kind) in [
        ("plant2", "q.6", "deg", "a length"),
        ("plant2", "q.6", "rad", "a length"),
        ("plant2", "q.0", "m", "an angle"),
        ("plant2", "tau.8", "Nm", "a force"),
        ("plant2", "tau.8", "m", "a force"),
        ("plant2", "tau.0", "N", "a torque"),
        ("single-link-tensegrity", "tau.0", "m", "a torque"),
        ("single-link-tensegrity", "tau.0", "N", "a torque"),
        ("single-link-tensegrity", "yield", "Nm", "a force"),
        ("plant2", "bar.bar11.length", "deg", "a length"),
        ("plant2", "bar.bar11.mass", "m", "a mass"),
    ] {
        let e = one_axis(network, bind, unit).err().unwrap_or_default();
        assert!(
            e.contains(&format!("this is {kind}")) && e.contains(bind),
            "{network} {bind} {unit}: {e}"
        );
    }
    for (network, bind, unit) in [
        ("plant2", "q.6", "m"),
        ("plant2", "q.6", ""),
        ("plant2", "q.3", "deg"),
        ("plant2", "tau.8", "N"),
        ("plant2", "tau.3", "Nm"),
        ("plant2", "bar.bar11.mass", "kg"),
        ("single-link-tensegrity", "tau.0", "Nm"),
        ("single-link-tensegrity", "yield", "N"),
    ] {
        one_axis(network, bind, unit).unwrap_or_else(|e| panic!("{network} {bind} {unit}: {e}"));
    }
    // a length coordinate's axis is named by it, in m, not θ₇
    let s = one_axis("plant2", "q.6", "").unwrap();
    let axis = &s.axes[0];
    assert_eq!(
        (axis.label.as_deref(), axis.unit.as_str()),
        (Some("bar12.x"), "m")
    );
    let s = one_axis("plant2", "q.3", "deg").unwrap();
    assert_eq!(s.axes[0].label, None);
    // a study's own `q` takes the units of its entries' kinds
    let base = "network = \"plant2\"\nmetrics = [\"s_inf\"]\nyield = 100.0\n";
    let q: Vec<String> = plant2_home_with_units("m", "deg")
        .split(',')
        .map(|v| format!("\"{v}\""))
        .collect();
    let text = format!("{base}q = [{}]\n", q.join(", "));
    let s = taut::study::Study::parse(&text, None).unwrap();
    let home = taut::model::spatial::plant2_home();
    let got = &s.q0;
    assert!(
        got.iter().zip(&home).all(|(a, b)| (a - b).abs() < 1e-12),
        "{got:?}"
    );
    let q: Vec<String> = plant2_home_with_units("deg", "deg")
        .split(',')
        .map(|v| format!("\"{v}\""))
        .collect();
    let text = format!("{base}q = [{}]\n", q.join(", "));
    let e = taut::study::Study::parse(&text, None)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("q[6]") && e.contains("this is a length"), "{e}");
}

/// `taut compare` axis ends without a unit are in the SI unit of what the
/// binding is (so figures label them): `rad` for an angle, `Nm` for its torque.
#[test]
fn compare_bare_axis_ends_take_the_bindings_unit() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("c");
    let o = taut()
        .args([
            "compare",
            "single-link-tensegrity",
            "single-link-pulley",
            "--x",
            "q.0=0.5..2.5:5",
            "--y",
            "tau.0=-10..10:5",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let doc: toml::Table = std::fs::read_to_string(out.join("study.toml"))
        .unwrap()
        .parse()
        .unwrap();
    let units: Vec<&str> = doc["axes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a["unit"].as_str().unwrap())
        .collect();
    assert_eq!(units, ["rad", "Nm"]);
}
