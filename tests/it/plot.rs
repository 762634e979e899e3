//! Figures: files of the requested size that are not blank, level curves
//! checked against the saturation maths, and requests for what a result
//! does not hold failing with a list of what it does.

use crate::common::taut;
use std::collections::HashSet;
use std::path::{Path, PathBuf};
use taut::model::{builtin, TendonKind};
use taut::plot::{level_curves, Fix, FixValue, ResultSet};

fn run_study(dir: &Path, name: &str, text: &str) -> PathBuf {
    let study = dir.join(name);
    std::fs::write(&study, text).unwrap();
    let out = dir.join(name.trim_end_matches(".toml"));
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
    out
}

/// The image's size and its set of distinct colours.
fn decode(path: &Path) -> (u32, u32, HashSet<[u8; 3]>) {
    let img = image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgb8();
    let colours = img.pixels().map(|p| p.0).collect();
    (img.width(), img.height(), colours)
}

fn grid_study(network: &str, theta: (f64, f64, usize), tau: (f64, f64, usize)) -> String {
    format!(
        r#"
network = "{network}"
metrics = ["s_inf", "s_ls"]
yield = 100.0
[[axes]]
name = "theta"
bind = "q.0"
range = [{}, {}]
steps = {}
unit = "deg"
[[axes]]
name = "tau"
bind = "tau.0"
range = [{}, {}]
steps = {}
unit = "Nm"
"#,
        theta.0, theta.1, theta.2, tau.0, tau.1, tau.2
    )
}

#[test]
fn paper_fig3_study_draws_its_three_panel_figure() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("fig3");
    taut()
        .args([
            "run",
            "studies/paper-fig3.toml",
            "--out",
            out.to_str().unwrap(),
        ])
        .assert()
        .success()
        .stderr(predicates::str::contains(
            "fig3.png (1800×640 px, 3 panels)",
        ));
    let (w, h, colours) = decode(&out.join("fig3.png"));
    assert_eq!((w, h), (1800, 640));
    // A colour map over three panels, not a blank or flat picture.
    assert!(colours.len() > 500, "{} colours", colours.len());
    let (w, h, colours) = decode(&out.join("fig3-ratio.png"));
    assert!(w > 0 && h > 0 && colours.len() > 100);
}

#[test]
fn taut_plot_writes_png_and_svg_of_the_requested_size() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = run_study(
        tmp.path(),
        "both.toml",
        &grid_study(
            "single-link-tensegrity",
            (30.0, 150.0, 31),
            (-40.0, 40.0, 41),
        )
        .replace(
            "network = \"single-link-tensegrity\"",
            "networks = [\"single-link-pulley\", \"single-link-tensegrity\"]",
        ),
    );
    let png = tmp.path().join("maps.png");
    taut()
        .args(["plot", dir.to_str().unwrap(), "--metric", "s_inf,s_ls"])
        .args([
            "--out",
            png.to_str().unwrap(),
            "--width",
            "1000",
            "--height",
            "700",
        ])
        .assert()
        .success()
        .stdout(predicates::str::contains("4 panels"));
    let (w, h, colours) = decode(&png);
    assert_eq!((w, h), (1000, 700));
    assert!(colours.len() > 200, "{} colours", colours.len());

    let svg = tmp.path().join("maps.svg");
    taut()
        .args([
            "plot",
            dir.to_str().unwrap(),
            "--fix",
            "network=single-link-tensegrity",
        ])
        .args([
            "--out",
            svg.to_str().unwrap(),
            "--width",
            "640",
            "--height",
            "480",
        ])
        .assert()
        .success();
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(
        text.contains("<svg") && text.contains("width=\"640\"") && text.contains("height=\"480\"")
    );
    // The map is an embedded raster, the level curves and labels are vectors.
    assert!(text.contains("<image"), "no raster in the SVG");
    assert!(text.contains("<polyline") || text.contains("<path"));
    assert!(text.contains("100 %"));

    // Comparisons: a difference between networks and the S₂/S∞ ratio.
    for args in [
        vec![
            "--kind",
            "difference",
            "--metric",
            "s_inf@network=single-link-tensegrity",
            "--vs",
            "s_inf@network=single-link-pulley",
        ],
        vec!["--kind", "ratio", "--metric", "s_ls", "--vs", "s_inf"],
        vec![
            "--kind",
            "line",
            "--x",
            "tau",
            "--metric",
            "s_inf,s_ls",
            "--fix",
            "theta=90",
        ],
    ] {
        let f = tmp.path().join(format!("{}.png", args[1]));
        taut()
            .arg("plot")
            .arg(&dir)
            .args(&args)
            .args([
                "--out",
                f.to_str().unwrap(),
                "--width",
                "800",
                "--height",
                "400",
            ])
            .assert()
            .success();
        let (w, h, colours) = decode(&f);
        assert_eq!((w, h), (800, 400), "{args:?}");
        assert!(colours.len() > 20, "{args:?}: {} colours", colours.len());
    }
}

#[test]
fn pulley_full_saturation_curve_is_at_r_times_fy() {
    let tmp = tempfile::tempdir().unwrap();
    let (lo, hi, steps) = (-40.0, 40.0, 81);
    let dir = run_study(
        tmp.path(),
        "pulley.toml",
        &grid_study("single-link-pulley", (30.0, 150.0, 13), (lo, hi, steps)),
    );
    let net = builtin::by_name("single-link-pulley").unwrap();
    let r = match &net.tendons[0].kind {
        TendonKind::Pulley { radii, .. } => radii[0].abs(),
        _ => unreachable!(),
    };
    let fy = 100.0;
    let step = (hi - lo) / (steps - 1) as f64;
    let rs = ResultSet::open(&dir).unwrap();
    let g = rs.grid_of("s_inf", "theta", "tau", &[]).unwrap();
    let curves = level_curves(&g, &[1.0]);
    let pts: Vec<[f64; 2]> = curves[0].points().copied().collect();
    assert!(pts.len() >= 20, "{} points", pts.len());
    for p in &pts {
        assert!(
            (p[1].abs() - r * fy).abs() <= step,
            "point {p:?}: |τ| should be r·f_y = {}",
            r * fy
        );
    }
    // Both branches τ = ±r·f_y, across the whole θ range.
    assert!(pts.iter().any(|p| p[1] > 0.0) && pts.iter().any(|p| p[1] < 0.0));
    let (tmin, tmax) = pts
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p[0]), b.max(p[0])));
    assert!(
        tmin <= 30.0 + 1e-9 && tmax >= 150.0 - 1e-9,
        "θ ∈ [{tmin}, {tmax}]"
    );
}

#[test]
fn tensegrity_level_curve_points_have_the_level_saturation() {
    let tmp = tempfile::tempdir().unwrap();
    let (lo, hi, steps) = (-40.0, 40.0, 81);
    let dir = run_study(
        tmp.path(),
        "tens.toml",
        &grid_study("single-link-tensegrity", (30.0, 150.0, 61), (lo, hi, steps)),
    )
    .to_path_buf();
    let mut net = builtin::by_name("single-link-tensegrity").unwrap();
    net.set_uniform_yield(100.0);
    let fy = net.yields();
    let s_inf = |theta_deg: f64, tau: f64| {
        let g = net.coupling(&[theta_deg.to_radians()]).unwrap();
        taut::saturation::evaluate(&g, &fy, &[tau]).unwrap().s_inf
    };
    let step = (hi - lo) / (steps - 1) as f64;
    let rs = ResultSet::open(&dir).unwrap();
    let g = rs.grid_of("s_inf", "theta", "tau", &[]).unwrap();
    let levels = [0.2, 0.6, 1.0];
    for c in level_curves(&g, &levels) {
        let pts: Vec<[f64; 2]> = c.points().copied().collect();
        assert!(pts.len() > 30, "level {}: {} points", c.level, pts.len());
        let mut worst: f64 = 0.0;
        let mut shifted_off = 0;
        for p in &pts {
            let err = (s_inf(p[0], p[1]) - c.level).abs();
            worst = worst.max(err);
            // Moving one grid step in τ leaves the level by far more than
            // the tolerance: the check below can fail.
            if (s_inf(p[0], p[1] + step) - c.level).abs() > 0.01 {
                shifted_off += 1;
            }
        }
        // S∞ is piecewise linear in τ and smooth in θ: linear interpolation
        // on a 2° × 1 N·m grid stays well within 1 % saturation.
        assert!(worst < 0.01, "level {}: |S − level| up to {worst}", c.level);
        assert!(shifted_off * 10 >= pts.len() * 9, "level {}", c.level);
    }
    // An axis cannot be both plotted and fixed.
    let fix = [Fix {
        axis: "theta".into(),
        value: FixValue::Value(90.0),
    }];
    assert!(rs.grid_of("s_inf", "theta", "tau", &fix).is_err());
}

#[test]
fn requests_for_missing_fields_and_axes_list_what_exists() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = run_study(
        tmp.path(),
        "small.toml",
        &grid_study("single-link-tensegrity", (30.0, 150.0, 9), (-40.0, 40.0, 9)),
    );
    let d = dir.to_str().unwrap();
    taut()
        .args(["plot", d, "--metric", "margin"])
        .assert()
        .code(2)
        .stderr(predicates::str::contains("no field `margin`"))
        .stderr(predicates::str::contains("fields: s_inf, s_ls"));
    taut()
        .args(["plot", d, "--x", "phi"])
        .assert()
        .code(2)
        .stderr(predicates::str::contains("no axis `phi`"))
        .stderr(predicates::str::contains(
            "theta (9 values), tau (9 values)",
        ));
    taut()
        .args(["plot", d, "--kind", "bounds", "--x", "tau"])
        .assert()
        .code(2)
        .stderr(predicates::str::contains("bound_ls"))
        .stderr(predicates::str::contains("fields: s_inf, s_ls"));
    taut()
        .args([
            "plot",
            d,
            "--kind",
            "line",
            "--x",
            "tau",
            "--fix",
            "theta=400",
        ])
        .assert()
        .code(2)
        .stderr(predicates::str::contains("outside its values [30, 150]"));
    // In a study file the same request fails before anything runs.
    let bad = grid_study("single-link-tensegrity", (30.0, 150.0, 9), (-40.0, 40.0, 9))
        + "\n[[plot]]\nmetric = \"s_lss\"\n";
    let p = tmp.path().join("bad.toml");
    std::fs::write(&p, bad).unwrap();
    taut()
        .args(["run", p.to_str().unwrap(), "--out"])
        .arg(tmp.path().join("bad"))
        .assert()
        .code(2)
        .stderr(predicates::str::contains("plot[0]: no field `s_lss`"))
        .stderr(predicates::str::contains("did you mean `s_ls`?"));
    assert!(!tmp.path().join("bad").join("manifest.json").exists());
}

#[test]
fn infeasible_points_are_hatched_and_named_in_the_legend() {
    let tmp = tempfile::tempdir().unwrap();
    // At θ = 0 the tensegrity's tendons are colinear with the bar: G = 0 and
    // every τ ≠ 0 is outside range(G).
    let dir = run_study(
        tmp.path(),
        "zero.toml",
        &grid_study("single-link-tensegrity", (0.0, 60.0, 31), (-20.0, 20.0, 21)),
    );
    let svg = tmp.path().join("z.svg");
    taut()
        .args([
            "plot",
            dir.to_str().unwrap(),
            "--out",
            svg.to_str().unwrap(),
        ])
        .assert()
        .success()
        .stdout(predicates::str::contains("20 infeasible points hatched"));
    assert!(std::fs::read_to_string(&svg)
        .unwrap()
        .contains("infeasible"));
    let png = tmp.path().join("z.png");
    taut()
        .args([
            "plot",
            dir.to_str().unwrap(),
            "--out",
            png.to_str().unwrap(),
        ])
        .assert()
        .success();
    let (_, _, colours) = decode(&png);
    let hatch = taut::plot::colors::infeasible_rgb;
    assert!(colours.contains(&hatch(0, 0)) && colours.contains(&hatch(0, 4)));
}

#[test]
fn taut_draw_colours_tendons_by_their_optimal_tension() {
    let tmp = tempfile::tempdir().unwrap();
    let png = tmp.path().join("net.png");
    taut()
        .args([
            "draw",
            "single-link-tensegrity",
            "--q",
            "60deg",
            "--tau",
            "10",
            "--fy",
            "100",
        ])
        .args([
            "--out",
            png.to_str().unwrap(),
            "--width",
            "640",
            "--height",
            "480",
        ])
        .assert()
        .success();
    let (w, h, colours) = decode(&png);
    assert_eq!((w, h), (640, 480));
    assert!(colours.len() > 50);
    // Each tendon is drawn in the colour of t∞ / f_y.
    let mut net = builtin::by_name("single-link-tensegrity").unwrap();
    net.set_uniform_yield(100.0);
    let g = net.coupling(&[60f64.to_radians()]).unwrap();
    let e = taut::saturation::evaluate(&g, &net.yields(), &[10.0]).unwrap();
    for t in &e.t_inf {
        let c = taut::plot::colors::ColorMap::Viridis.rgb(t / 100.0);
        assert!(colours.contains(&c), "no pixel of colour {c:?} for t = {t}");
    }
    let svg = tmp.path().join("plant.svg");
    taut()
        .args(["draw", "plant1", "--q", "20deg,240deg,200deg,140deg"])
        .args(["--out", svg.to_str().unwrap()])
        .assert()
        .success();
    assert!(std::fs::read_to_string(&svg).unwrap().contains("t6"));
}
