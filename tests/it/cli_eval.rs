//! `taut eval`, `taut plants` and network-file errors through the real binary.

use crate::common::taut;

#[test]
fn eval_json_has_the_documented_keys() {
    let out = taut()
        .args([
            "eval",
            "single-link-tensegrity",
            "--q",
            "60deg",
            "--tau",
            "10",
            "--fy",
            "100",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for k in ["G", "s_inf", "s_ls", "t_inf", "t_ls", "feasible"] {
        assert!(v.get(k).is_some(), "missing key {k}");
    }
    // the closed forms of Fig. 2 at θ = 60°, τ = 10, f_y = 100
    let (a, b) = (3f64.sqrt() / 2.0, 0.5);
    let e = b / a;
    let th = 60f64.to_radians();
    let c1 = 1.0 + e * e + 2.0 * e * th.cos();
    let c2 = c1 - 4.0 * e * th.cos();
    let g = [a * e * th.sin() / c1.sqrt(), -a * e * th.sin() / c2.sqrt()];
    let row = v["G"][0].as_array().unwrap();
    assert!((row[0].as_f64().unwrap() - g[0]).abs() < 1e-12);
    assert!((row[1].as_f64().unwrap() - g[1]).abs() < 1e-12);
    // S∞ = |b| / Σ|ĝ| for n = 1
    let s = (10.0 - 50.0 * (g[0] + g[1])).abs() / (50.0 * (g[0].abs() + g[1].abs()));
    assert!((v["s_inf"].as_f64().unwrap() - s).abs() < 1e-12);
    assert_eq!(v["feasible"], true);
}

#[test]
fn eval_reports_infeasible_torque_as_a_state() {
    // plant1 with tendons removed is not needed: two-link-pulley has rank 2, so use a TOML
    // network whose G has rank 1 (both tendons on bar 0 of a 2-bar chain).
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("net.toml");
    std::fs::write(
        &p,
        r#"
[[chains]]
name = "arm"
[[chains.bars]]
name = "l1"
length = 1.0
[[chains.bars]]
name = "l2"
length = 1.0
[[tendons]]
name = "a"
chain = "arm"
radii = [0.1, 0.0]
[[tendons]]
name = "b"
chain = "arm"
radii = [-0.1, 0.0]
"#,
    )
    .unwrap();
    let out = taut()
        .args([
            "eval",
            p.to_str().unwrap(),
            "--q",
            "0,0",
            "--tau",
            "1,1",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["feasible"], false);
    assert!(v["s_inf"].is_null());
    assert!(v["infeasible"].as_str().unwrap().contains("range"));
}

fn bad_network(body: &str, expect: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bad.toml");
    std::fs::write(&p, body).unwrap();
    let out = taut()
        .args(["eval", p.to_str().unwrap(), "--q", "0", "--tau", "0"])
        .output()
        .unwrap();
    assert!(!out.status.success(), "accepted:\n{body}");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    for e in expect {
        assert!(err.contains(e), "message {err:?} lacks {e:?}");
    }
}

const GOOD_HEAD: &str = r#"
[[chains]]
name = "arm"
[[chains.bars]]
name = "link"
length = 1.0
[[nodes]]
name = "left"
base = [-0.5, 0.0]
[[nodes]]
name = "tip"
bar = "link"
along_fraction = 1.0
"#;

#[test]
fn bad_networks_name_the_field() {
    // missing field
    bad_network("[[chains]]\nname = \"arm\"\n[[chains.bars]]\nname = \"l\"\n[[tendons]]\nname = \"t\"\nchain = \"arm\"\nradii = [0.1]\n", &["length"]);
    // unknown field
    bad_network(&format!("{GOOD_HEAD}[[tendons]]\nname = \"t\"\nfrom = \"left\"\nto = \"tip\"\ncolour = \"red\"\n"), &["colour", "line"]);
    // a tendon to a node that does not exist
    bad_network(
        &format!("{GOOD_HEAD}[[tendons]]\nname = \"t\"\nfrom = \"left\"\nto = \"tipp\"\n"),
        &["tendons[0].to", "tipp", "line 17", "did you mean `tip`"],
    );
    // a zero-length tendon
    bad_network(
        &format!("{GOOD_HEAD}[[tendons]]\nname = \"t\"\nfrom = \"tip\"\nto = \"tip\"\n"),
        &["tendons[0].to", "zero-length"],
    );
    // a negative yield
    bad_network(
        &format!(
            "{GOOD_HEAD}[[tendons]]\nname = \"t\"\nfrom = \"left\"\nto = \"tip\"\nyield = -5.0\n"
        ),
        &["tendons[0].yield", "> 0", "line"],
    );
    // not a network at all
    bad_network("this is not toml = = =", &["network file"]);
}

#[test]
fn unknown_network_suggests_a_builtin() {
    let out = taut()
        .args(["eval", "plant2x", "--q", "0", "--tau", "0"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("plant1"));
}

#[test]
fn plants_lists_the_builtins_and_round_trips_as_toml() {
    let out = taut().arg("plants").output().unwrap();
    let s = String::from_utf8_lossy(&out.stdout);
    for p in [
        "single-link-pulley",
        "single-link-tensegrity",
        "two-link-pulley",
        "plant1",
    ] {
        assert!(s.contains(p));
        let t = taut().args(["plants", "--toml", p]).output().unwrap();
        let net = taut::model::file::parse_network(&String::from_utf8_lossy(&t.stdout), "x", "x")
            .unwrap();
        assert_eq!(net, taut::model::builtin::by_name(p).unwrap());
    }
}

#[test]
fn eval_plant2_reports_rank_nullspace_and_solver() {
    let out = taut()
        .args(["eval", "plant2", "--q", "home", "--tau", "zero", "--json"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["rank"], 21);
    assert_eq!(v["nullspace_dim"], 3);
    assert_eq!(v["solver"], "chebyshev");
    assert_eq!(v["G"].as_array().unwrap().len(), 21);
    let s = v["s_inf"].as_f64().unwrap();
    // the same value from Clarabel on the same G
    let rows: Vec<Vec<f64>> = serde_json::from_value(v["G"].clone()).unwrap();
    let g = nalgebra::DMatrix::from_fn(21, 24, |i, j| rows[i][j]);
    let taut::lp::LpOutcome::Solved { s_inf, .. } = taut::lp::s_inf(&g, &[100.0; 24], &[0.0; 21])
    else {
        panic!("Clarabel failed")
    };
    assert!((s - s_inf).abs() < 1e-7, "{s} vs {s_inf}");
    // bad input: a clear message, exit 2, no panic
    let out = taut()
        .args(["eval", "plant2", "--q", "1,2", "--tau", "zero"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("21 coordinates"), "{err}");
    let out = taut().args(["plants"]).output().unwrap();
    assert!(String::from_utf8_lossy(&out.stdout).contains("plant2"));
}
