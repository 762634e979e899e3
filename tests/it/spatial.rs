//! 3-D networks through every layer: the network TOML format,
//! studies over Plant 2 on the engine (against direct evaluation and
//! Clarabel), 3-D parameters and `turn_z`, layouts on a 3-D base with the
//! base's tendons kept, the ranking of them, `taut draw` and the GPU notice.

use crate::common::taut;
use std::path::{Path, PathBuf};
use taut::model::file::{parse_any, spatial_to_toml};
use taut::model::spatial::{self, Mount, SpatialNetwork};
use taut::model::AnyNetwork;
use taut::output::npy;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("taut-spatial-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `taut run STUDY --out DIR/out --quiet`, which must succeed; the result directory.
fn run_quiet(study: &Path, dir: &Path) -> PathBuf {
    let out = dir.join("out");
    let o = taut()
        .args(["run", study.to_str().unwrap(), "--out"])
        .arg(&out)
        .arg("--quiet")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    out
}

fn spatial_of(n: AnyNetwork) -> SpatialNetwork {
    match n {
        AnyNetwork::Spatial(s) => s,
        other => panic!("`{}` parsed as {}", other.name(), other.kind()),
    }
}

fn max_diff(a: &nalgebra::DMatrix<f64>, b: &nalgebra::DMatrix<f64>) -> f64 {
    (a - b).amax()
}

/// One pinned and one free bar written by hand; the same network built in
/// code from its definitions (pivot, lengths, home pose) must give the same G.
const TWO_BARS: &str = r#"
name = "two"
yield = 80.0

[[bars]]
name = "post"
mount = "pinned"
ends = [[0.0, 0.0, 0.0], [0.0, 0.6, 0.8]]      # length 1, elevation atan2(0.8, 0.6)
mass = 2.0

[[bars]]
name = "float"
mount = "free"
ends = [[0.5, 0.0, 0.2], [0.5, 0.0, 1.2]]      # vertical would be singular: tilt it
ends_note = 0
"#;

#[test]
fn hand_written_3d_network_matches_its_definition() {
    // (the `ends_note` line above is an unknown field: refused, with its name)
    let e = parse_any(TWO_BARS, "two.toml", "two")
        .unwrap_err()
        .to_string();
    assert!(e.contains("ends_note"), "{e}");

    let src = r#"
name = "two"
yield = 80.0

[[bars]]
name = "post"
mount = "pinned"
ends = [[0.0, 0.0, 0.0], [0.0, 0.6, 0.8]]
mass = 2.0

[[bars]]
name = "float"
mount = "free"
ends = [[0.5, 0.0, 0.2], [0.9, 0.3, 1.2]]
com = 0.4

[[nodes]]
name = "g"
base = [1.0, -0.5, 0.0]
[[nodes]]
name = "top"
bar = "post"
along_fraction = 1.0
[[nodes]]
name = "lo"
bar = "float"
along = 0.0
[[nodes]]
name = "hi"
bar = "float"
along_fraction = 1.0

[[tendons]]
name = "a"
from = "g"
to = "lo"
[[tendons]]
name = "b"
from = "top"
to = "hi"
yield = 50.0
[[tendons]]
name = "c"
from = "top"
to = "lo"
"#;
    let net = spatial_of(parse_any(src, "two.toml", "two").unwrap());
    assert_eq!(net.n(), 7);
    assert_eq!(net.m(), 3);
    assert_eq!(net.yields(), vec![80.0, 50.0, 80.0]);
    assert_eq!(net.bars[0].mount, Mount::Pinned { pivot: [0.0; 3] });
    assert!((net.bars[0].length - 1.0).abs() < 1e-15);
    assert!((net.bars[0].inertia - 2.0 / 12.0).abs() < 1e-15);
    let len1 = (0.16f64 + 0.09 + 1.0).sqrt();
    assert!((net.bars[1].length - len1).abs() < 1e-15);
    // The home pose puts every bar end where the file says.
    let home = net.home.clone().unwrap();
    let ends = net.bar_endpoints(&home);
    let want = [
        [[0.0, 0.0, 0.0], [0.0, 0.6, 0.8]],
        [[0.5, 0.0, 0.2], [0.9, 0.3, 1.2]],
    ];
    for (b, e) in ends.iter().enumerate() {
        for k in 0..2 {
            for c in 0..3 {
                assert!((e[k][c] - want[b][k][c]).abs() < 1e-12, "bar {b} end {k}");
            }
        }
    }
    // Tendon columns: unit vectors along the tendons, by virtual work, checked
    // against the node positions directly (the pulled end moves towards the other).
    let g = net.coupling(&home).unwrap();
    let pos = net.node_positions(&home);
    let off_free = 2; // the free bar's x, y, z
    let u = |a: usize, b: usize| {
        let d: Vec<f64> = (0..3).map(|c| pos[a][c] - pos[b][c]).collect();
        let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        [d[0] / l, d[1] / l, d[2] / l]
    };
    // tendon a pulls node lo (on the free bar) towards g: its force on the
    // free bar's centre-of-mass coordinates is u(g, lo).
    let ua = u(0, 2);
    for c in 0..3 {
        assert!((g[(off_free + c, 0)] - ua[c]).abs() < 1e-12);
        assert_eq!(g[(c.min(1), 0)], 0.0, "tendon a does not touch the post");
    }
    // Round trip through the writer.
    let back = spatial_of(parse_any(&spatial_to_toml(&net).unwrap(), "x", "x").unwrap());
    assert!(max_diff(&back.coupling(&home).unwrap(), &g) < 1e-12);
    assert_eq!(back.yields(), net.yields());
}

#[test]
fn plant2_round_trips_through_toml_and_the_cli() {
    let t = taut()
        .args(["plants", "--toml", "plant2"])
        .output()
        .unwrap();
    assert!(t.status.success(), "{}", String::from_utf8_lossy(&t.stderr));
    let text = String::from_utf8_lossy(&t.stdout).to_string();
    let back = spatial_of(parse_any(&text, "plant2.toml", "x").unwrap());
    let p2 = spatial::plant2(100.0);
    assert_eq!(back.name, "plant2");
    assert_eq!((back.n(), back.m()), (21, 24));
    for tw in [0.0f64, 0.1, -0.3] {
        let q = spatial::plant2_twisted(tw);
        let d = max_diff(&back.coupling(&q).unwrap(), &p2.coupling(&q).unwrap());
        assert!(d < 1e-12, "twist {tw}: G differs by {d}");
    }
    let home = back.home.clone().unwrap();
    let h2 = spatial::plant2_home();
    assert!(home.iter().zip(&h2).all(|(a, b)| (a - b).abs() < 1e-12));

    // `taut eval` on the written file prints the same S∞ as on the built-in.
    let dir = tmp("roundtrip");
    let f = dir.join("plant2.toml");
    std::fs::write(&f, &text).unwrap();
    let s_of = |net: &str| -> f64 {
        let o = taut()
            .args(["eval", net, "--q", "twist:12deg", "--tau", "zero", "--json"])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        v["s_inf"].as_f64().unwrap()
    };
    let (a, b) = (s_of("plant2"), s_of(f.to_str().unwrap()));
    assert!((a - b).abs() < 1e-12, "{a} vs {b}");

    // `taut compare` takes 3-D networks: the built-in against its own
    // export (renamed) at their shared home pose, which the file holds to
    // rounding, gives the same S∞ everywhere.
    let g = dir.join("copy.toml");
    std::fs::write(&g, text.replacen("name = \"plant2\"", "name = \"copy\"", 1)).unwrap();
    let out = dir.join("cmp");
    let o = taut()
        .args(["compare", "plant2", g.to_str().unwrap()])
        .args(["--x", "tau.8=-40..40:11", "--y", "tau.13=-40..40:11"])
        .args(["--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    let row = |k: &str| -> Vec<String> {
        let line = csv
            .lines()
            .find(|l| l.starts_with(k))
            .unwrap_or_else(|| panic!("{k}: {csv}"));
        line.split(',').skip(1).map(str::to_string).collect()
    };
    let (mean, max) = (row("mean S∞"), row("max S∞"));
    assert_eq!(mean[0], mean[1], "{csv}");
    assert_eq!(max[0], max[1], "{csv}");
    assert_eq!(row("points"), vec!["121", "121"], "{csv}");
}

#[test]
fn bad_3d_network_files_say_what_and_where() {
    let head = "[[bars]]\nname = \"b\"\nmount = \"pinned\"\nends = [[0, 0, 0], [0, 0.6, 0.8]]\n";
    let node = "[[nodes]]\nname = \"g\"\nbase = [1.0, 0.0, 0.0]\n[[nodes]]\nname = \"t\"\nbar = \"b\"\nalong_fraction = 1.0\n";
    let tendon = "[[tendons]]\nname = \"x\"\nfrom = \"g\"\nto = \"t\"\n";
    let cases: Vec<(String, Vec<&str>)> = vec![
        (
            head.replace("pinned", "hinged") + node + tendon,
            vec!["bars[0].mount", "hinged", "line 3"],
        ),
        (
            head.replace("[0, 0.6, 0.8]", "[0, 0, 0]") + node + tendon,
            vec!["bars[0].ends", "coincide"],
        ),
        (
            head.to_string() + "length = 2.0\n" + node + tendon,
            vec!["bars[0].length", "apart"],
        ),
        (
            head.to_string() + &node.replace("[1.0, 0.0, 0.0]", "[1.0, 0.0]") + tendon,
            vec!["nodes[0].base", "[x, y, z]", "line"],
        ),
        (
            head.to_string() + node + &tendon.replace("\"t\"", "\"tt\""),
            vec!["tendons[0].to", "tt", "did you mean `t`", "line"],
        ),
        (
            head.to_string() + node + "[[tendons]]\nname = \"p\"\nchain = \"c\"\nradii = [0.1]\n",
            vec!["tendons[0]", "pulley routings are planar"],
        ),
        (
            head.to_string() + node + &tendon.replace("name = \"x\"", "name = \"x\"\nyield = 0.0"),
            vec!["tendons[0].yield", "> 0"],
        ),
        (
            "[[chains]]\nname = \"arm\"\n[[chains.bars]]\nname = \"l\"\nlength = 1.0\n".to_string()
                + head
                + tendon,
            vec!["not both"],
        ),
        (
            head.to_string()
                + &node.replace("along_fraction = 1.0", "along_fraction = 1.0\nacross = 0.1")
                + tendon,
            vec!["across", "planar only"],
        ),
    ];
    for (src, want) in cases {
        let e = parse_any(&src, "bad.toml", "bad").unwrap_err().to_string();
        for w in want {
            assert!(e.contains(w), "`{w}` not in: {e}\n--- for:\n{src}");
        }
    }
}

/// A small Plant 2 study: twist of the upper stage × vertical load, plus a
/// parameter axis (a ground pin's height) so the 3-D parameters are driven too.
fn plant2_study(dir: &Path) -> PathBuf {
    let text = r#"
title = "plant2 small"
network = "plant2"
metrics = ["s_inf", "s_ls", "margin"]
dtype = "f64"
chunk_points = 7

[[axes]]
name = "pin_z"
bind = "node.p111.z"
values = [0.0, 0.02]
unit = "m"

[[axes]]
name = "twist"
bind = [
  { param = "turn_z.bar12" },
  { param = "turn_z.bar22" },
  { param = "turn_z.bar32" },
]
range = [-20.0, 20.0]
steps = 5
unit = "deg"

[[axes]]
name = "load"
bind = [{ param = "tau.8" }, { param = "tau.13" }, { param = "tau.18" }]
range = [-30.0, 30.0]
steps = 7
unit = "N"
"#;
    let p = dir.join("study.toml");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn plant2_study_equals_direct_evaluation_and_clarabel() {
    let dir = tmp("study");
    let study = plant2_study(&dir);
    let out = run_quiet(&study, &dir);
    let (shape, s_inf) = npy::read(&std::fs::read(out.join("s_inf.npy")).unwrap()).unwrap();
    let (_, s_ls) = npy::read(&std::fs::read(out.join("s_ls.npy")).unwrap()).unwrap();
    assert_eq!(shape, vec![2, 5, 7]);
    let mut lp_checked = 0;
    let mut infeasible = 0;
    for (i, pin_z) in [0.0, 0.02].into_iter().enumerate() {
        // The network with the pin's node moved (the node p111 is the ground
        // anchor of tendon vert1_1; the bar's own pivot stays).
        let mut net = spatial::plant2(100.0);
        let k = net.find_node("p111").unwrap();
        if let spatial::SpatialNodeAt::Base(p) = &mut net.nodes[k].at {
            p[2] = pin_z;
        }
        for (j, tw) in [-20.0f64, -10.0, 0.0, 10.0, 20.0].into_iter().enumerate() {
            let q = spatial::plant2_twisted(tw.to_radians());
            let g = net.coupling(&q).unwrap();
            for (l, load) in (0..7).map(|l| (l, -30.0 + 10.0 * l as f64)) {
                let mut tau = vec![0.0; 21];
                for c in [8, 13, 18] {
                    tau[c] = load;
                }
                let flat = (i * 5 + j) * 7 + l;
                let ev = taut::saturation::evaluate(&g, &net.yields(), &tau).unwrap();
                assert!(
                    (s_inf[flat] - ev.s_inf).abs() < 1e-12,
                    "S∞ at pin {pin_z} twist {tw} load {load}: {} vs {}",
                    s_inf[flat],
                    ev.s_inf
                );
                assert!((s_ls[flat] - ev.s_ls).abs() < 1e-12);
                if ev.s_inf >= 1.0 {
                    infeasible += 1;
                }
                if flat % 3 == 0 {
                    let taut::lp::LpOutcome::Solved { s_inf: lp, .. } =
                        taut::lp::s_inf(&g, &net.yields(), &tau)
                    else {
                        panic!("Clarabel failed")
                    };
                    assert!(
                        (lp - s_inf[flat]).abs() < 1e-7,
                        "LP {lp} vs {}",
                        s_inf[flat]
                    );
                    lp_checked += 1;
                }
            }
        }
    }
    assert!(lp_checked >= 20);
    // The grid reaches past saturation (twist ±20° with loads ±30 N), so
    // the comparison covers both sides of S∞ = 1.
    assert!(infeasible > 0 && infeasible < 70, "{infeasible}");
}

/// A 3-D network runs on the GPU engine with its geometry table computed
/// on the host (`tests/it/gpu.rs` compares the values); `auto` on a
/// software adapter still runs it on the CPU.
#[test]
fn gpu_engine_takes_3d_networks_with_host_tables() {
    let dir = tmp("gpu");
    let study = plant2_study(&dir);
    let o = taut()
        .args([
            "run",
            study.to_str().unwrap(),
            "--out",
            dir.join("out").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // enough torques per geometry for the dual-facet tables to pay
    let text = std::fs::read_to_string(&study)
        .unwrap()
        .replace("steps = 7", "steps = 161");
    let s = taut::study::Study::parse(&text, None).unwrap();
    assert!(taut::engine::gpu::GpuBackend::supports(&s).is_ok());
    let why = taut::engine::gpu::encode::encode(&s)
        .unwrap()
        .device_pass1
        .unwrap_err();
    assert!(why.contains("3-D"), "{why}");
}

#[test]
fn turn_z_and_3d_parameters_are_checked_against_the_network() {
    let base = |bind: &str, unit: &str| {
        format!(
            "title = \"t\"\nnetwork = \"NET\"\nmetrics = [\"s_inf\"]\n[[axes]]\nname = \"a\"\nbind = \"{bind}\"\nvalues = [0.0, 1.0]\nunit = \"{unit}\"\n"
        )
    };
    let err = |text: String| {
        taut::study::Study::parse(&text, None)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default()
    };
    let ok = |text: String| {
        taut::study::Study::parse(&text, None)
            .map(|_| ())
            .map_err(|e| e.to_string())
    };
    // planar networks have no turn_z
    let e = err(base("turn_z.link", "deg").replace("NET", "single-link-pulley"));
    assert!(e.contains("planar"), "{e}");
    // unknown bar: the list of bars
    let e = err(base("turn_z.bar99", "deg").replace("NET", "plant2"));
    assert!(e.contains("bar12") && e.contains("bar99"), "{e}");
    // a misspelt 3-D parameter: the nearest name
    let e = err(base("node.p111.zz", "m").replace("NET", "plant2"));
    assert!(e.contains("did you mean"), "{e}");
    // degrees suit turns, not loads
    let e = err(base("tau.3", "deg").replace("NET", "plant2"));
    assert!(e.contains("is an angle, and this is a torque"), "{e}");
    for (bind, unit) in [
        ("turn_z.bar11", "deg"),
        ("bar.bar11.x", "m"),
        ("bar.bar12.length", "m"),
        // p122 sits on a bar at a fraction of its length: a plain number
        ("node.p122.x", ""),
        ("tendon.top_1.yield", "N"),
        ("yield", "N"),
    ] {
        ok(base(bind, unit)
            .replace("NET", "plant2")
            .replace("0.0, 1.0", "0.9, 1.0"))
        .unwrap_or_else(|e| panic!("{bind}: {e}"));
    }
    let e = err(base("node.p122.x", "m").replace("NET", "plant2"));
    assert!(e.contains("this is a plain number"), "{e}");
    // A free bar's pin has no pivot to move.
    let e = err(base("bar.bar12.x", "m").replace("NET", "plant2"));
    assert!(e.contains("unknown binding"), "{e}");
}

#[test]
fn layouts_on_a_3d_base_keep_its_tendons_and_rank_by_alpha() {
    let dir = tmp("layouts");
    let text = r#"
title = "extra tendons"
metrics = ["s_inf"]
fields = []

[layouts]
base = "plant2"
with_base_tendons = true
sizes = [0, 1]
candidates = [
  { name = "ring2_1", from = "p121", to = "p221" },
  { name = "spine_1", from = "p112", to = "p122" },
  { name = "lift_2", from = "p211", to = "p221" },
]

[torque_box]
lo = [0, 0, 0, 0, 0, 0, -5, 0, 0, 0, 0, -5, 0, 0, 0, 0, -5, 0, 0, 0, 0]
hi = [0, 0, 0, 0, 0, 0, 5, 0, 0, 0, 0, 5, 0, 0, 0, 0, 5, 0, 0, 0, 0]

[[axes]]
name = "twist"
bind = [{ param = "turn_z.bar12" }, { param = "turn_z.bar22" }, { param = "turn_z.bar32" }]
values = [-5.0, 5.0]
unit = "deg"

[[axes]]
name = "load"
bind = [{ param = "tau.8" }, { param = "tau.13" }, { param = "tau.18" }]
values = [-10.0, 10.0]
unit = "N"

[rank]
objective = "alpha"
top = 2
map = ["twist", "load"]
"#;
    let path = dir.join("sets.toml");
    std::fs::write(&path, text).unwrap();
    let s = taut::study::Study::load(&path).unwrap();
    let names: Vec<&str> = s.networks.iter().map(|n| n.name()).collect();
    assert_eq!(
        names,
        [
            "plant2",
            "plant2+ring2_1",
            "plant2+spine_1",
            "plant2+lift_2"
        ]
    );
    for (i, n) in s.networks.iter().enumerate() {
        assert_eq!(n.m(), 24 + usize::from(i > 0));
        assert_eq!(
            &n.tendon_names()[..24],
            &spatial::plant2(100.0)
                .tendons
                .iter()
                .map(|t| t.name.as_str())
                .collect::<Vec<_>>()[..]
        );
    }

    let out = run_quiet(&path, &dir);
    assert!(out.join("ranking-top.png").exists());
    let csv = std::fs::read_to_string(out.join("ranking.csv")).unwrap();
    // `#` lines define the columns; then the header: rank, tie, tie_size,
    // layout, tendons, status, alpha_min, …
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .filter(|l| !l.starts_with('#'))
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.len(), 4);
    let alphas: Vec<f64> = rows.iter().map(|r| r[6].parse().unwrap()).collect();
    // best first, compared to 10 significant digits (ties fall through)
    let k = taut::rank::key;
    assert!(alphas.windows(2).all(|w| k(w[0]) >= k(w[1])), "{alphas:?}");
    // α* of every layout, independently: α* scales the whole required
    // torque (the point's load and the box around it, MATH.md §6); at
    // 0.999·α* every vertex of every workspace point's box is feasible
    // (Clarabel), at 1.01·α* some vertex of some point is not.
    for r in &rows {
        let alpha: f64 = r[6].parse().unwrap();
        assert!(alpha.is_finite() && alpha > 0.0, "{r:?}");
        let net = s.networks.iter().find(|n| n.name() == r[3]).unwrap();
        let worst = |scale: f64| -> f64 {
            let mut worst: f64 = 0.0;
            for tw in [-5.0f64, 5.0] {
                let q = spatial::plant2_twisted(tw.to_radians());
                let g = net.coupling(&q).unwrap();
                for load in [-10.0, 10.0] {
                    for v in 0..8 {
                        let mut tau = vec![0.0; 21];
                        for c in [8, 13, 18] {
                            tau[c] = load * scale;
                        }
                        for (b, c) in [6, 11, 16].into_iter().enumerate() {
                            tau[c] = if v >> b & 1 == 1 { 5.0 } else { -5.0 } * scale;
                        }
                        let taut::lp::LpOutcome::Solved { s_inf, .. } =
                            taut::lp::s_inf(&g, &net.yields(), &tau)
                        else {
                            panic!("Clarabel failed")
                        };
                        worst = worst.max(s_inf);
                    }
                }
            }
            worst
        };
        let (below, above) = (worst(0.999 * alpha), worst(1.01 * alpha));
        assert!(
            below < 1.0 && above > 1.0,
            "{}: α* {alpha}: S∞ {below} / {above}",
            r[3]
        );
    }
}

#[test]
fn layouts_refuse_pulleys_on_3d_bases_and_repeats_of_kept_tendons() {
    let head = "title = \"t\"\nmetrics = [\"s_inf\"]\n[[axes]]\nname = \"l\"\nbind = \"tau.8\"\nvalues = [0.0]\nunit = \"N\"\n[layouts]\nbase = \"plant2\"\n";
    let err = |tail: &str| {
        taut::study::Study::parse(&format!("{head}{tail}"), None)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default()
    };
    let e = err("size = 1\ncandidates = [{ chain = \"x\", radii = [0.1] }]\n");
    assert!(e.contains("straight tendons"), "{e}");
    // vert1_1 joins p111 and p312: the same pair, reversed, repeats it
    let e = err(
        "with_base_tendons = true\nsize = 1\ncandidates = [{ from = \"p312\", to = \"p111\" }]\n",
    );
    assert!(e.contains("repeats the base's tendon `vert1_1`"), "{e}");
    let e = err("size = 0\ncandidates = [{ from = \"p121\", to = \"p221\" }]\n");
    assert!(e.contains("with_base_tendons"), "{e}");
    // layers separate tendons in the plane only
    let e = err("size = 1\ncandidates = [{ from = \"p121\", to = \"p221\", layer = 1 }]\n");
    assert!(e.contains("`layer` separates tendons in the plane"), "{e}");
}

#[test]
fn draw_plant2_with_tensions() {
    let dir = tmp("draw");
    let f = dir.join("plant2.png");
    let o = taut()
        .args([
            "draw",
            "plant2",
            "--q",
            "twist:10deg",
            "--tau",
            "zero",
            "--out",
            f.to_str().unwrap(),
            "--width",
            "640",
            "--height",
            "560",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = String::from_utf8_lossy(&o.stdout);
    assert!(s.contains("S∞ = 80.60 %"), "{s}");
    let png = std::fs::read(&f).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    let (w, h) = (
        u32::from_be_bytes(png[16..20].try_into().unwrap()),
        u32::from_be_bytes(png[20..24].try_into().unwrap()),
    );
    assert_eq!((w, h), (640, 560));
    // The view keeps z up: a higher point is drawn higher.
    let (_, lo) = taut::plot::draw3d::project(glam::DVec3::new(0.3, 0.2, 0.0));
    let (_, hi) = taut::plot::draw3d::project(glam::DVec3::new(0.3, 0.2, 1.0));
    assert!(hi > lo);
}
