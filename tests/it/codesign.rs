//! Co-design: layouts as an axis, rankings, ratio sweeps.
//! Every expected value is computed here independently of the engine: with
//! `saturation::Prepared` (the f64 reference) point by point, or from the
//! closed forms of G₁, G₂ (MATH.md §7).

use std::path::{Path, PathBuf};
use taut::engine::cpu::CpuBackend;
use taut::rank::{Ranking, Status};
use taut::run::{run_study, RunOptions};
use taut::saturation::Prepared;
use taut::study::{AxisClass, Study};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn axis<'a>(study: &'a Study, name: &str) -> &'a [f64] {
    &study.axes.iter().find(|a| a.name == name).unwrap().values
}

fn run(study: &Study, out: &Path) -> Ranking {
    let opts = RunOptions {
        out: out.to_path_buf(),
        shard: None,
        resume: false,
        quiet: true,
        max_points: u64::MAX,
        threads: Some(2),
    };
    let s = run_study(study, &CpuBackend { threads: 2 }, &opts).unwrap();
    assert!(s.complete);
    taut::rank::finish(study, study.rank.as_ref().unwrap(), out, true).unwrap()
}

const CANDIDATES: &str = r#"
candidates = [
  { from = "bl", to = "e" },
  { from = "br", to = "e" },
  { from = "bll", to = "m1l" },
  { from = "brr", to = "m1r" },
  { from = "m1l", to = "tip2" },
  { from = "m1r", to = "tip2" },
  { from = "bll", to = "w2l" },
  { from = "brr", to = "w2r" },
]
"#;

fn layout_study(choose: &str, candidates: &str, steps: usize) -> Result<Study, String> {
    let text = format!(
        r#"
metrics = ["s_inf"]
fields = []
yield = 100.0
[layouts]
base = "two-link-arm.toml"
{choose}
{candidates}
[torque_box]
lo = [-2.0, -1.0]
hi = [2.0, 1.0]
[[axes]]
name = "theta1"
bind = "q.0"
range = [60.0, 120.0]
steps = {steps}
unit = "deg"
[[axes]]
name = "theta2"
bind = "q.1"
range = [50.0, 130.0]
steps = {steps}
unit = "deg"
[[axes]]
name = "tau1"
bind = "tau.1"
values = [-3.0, 0.0, 2.5]
unit = "Nm"
[rank]
top = 0
"#
    );
    // The study sits in studies/ so `base` resolves to studies/two-link-arm.toml.
    Study::parse(&text, Some(&root().join("studies/inline.toml"))).map_err(|e| e.to_string())
}

#[test]
fn enumeration_counts_binomial() {
    for (choose, want) in [
        ("size = 3", 56),
        ("size = 5", 56),
        ("sizes = [2, 4]", 28 + 56 + 70),
    ] {
        let s = layout_study(choose, CANDIDATES, 3).unwrap();
        assert_eq!(s.networks.len(), want, "{choose}");
        let ax = &s.axes[0];
        assert_eq!((ax.name.as_str(), ax.class), ("layout", AxisClass::Network));
        assert_eq!(ax.len(), want);
        // Every layout distinct, named by its tendons.
        let mut names: Vec<&str> = s.networks.iter().map(|n| n.name()).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), want);
        for n in &s.networks {
            let t: Vec<&str> = n.tendon_names();
            assert_eq!(n.name(), t.join("+"));
        }
    }
    assert_eq!(taut::study::layouts::binomial(15, 6), 5005);
    let s = layout_study(
        r#"sets = [["bl-e", "br-e", "bll-m1l"], ["m1l-tip2", "m1r-tip2", "bl-e", "br-e"]]"#,
        CANDIDATES,
        3,
    )
    .unwrap();
    assert_eq!(s.networks.len(), 2);
    assert_eq!(s.networks[1].name(), "m1l-tip2+m1r-tip2+bl-e+br-e");
}

#[test]
fn duplicate_and_unknown_rejected() {
    let dup = CANDIDATES.replace(
        r#"{ from = "brr", to = "w2r" },"#,
        r#"{ from = "brr", to = "w2r" }, { from = "e", to = "br" },"#,
    );
    let e = layout_study("size = 3", &dup, 3).unwrap_err();
    assert!(e.contains("duplicate candidate `e-br`"), "{e}");
    assert!(e.contains("`br-e`"), "{e}");
    // the same route on another interference layer is another candidate,
    // on the same layer (named apart) still the same tendon
    let layered = CANDIDATES.replace(
        r#"{ from = "brr", to = "w2r" },"#,
        r#"{ from = "brr", to = "w2r" }, { name = "br-e-up", from = "e", to = "br", layer = 1 },"#,
    );
    let s = layout_study("size = 1", &layered, 3).unwrap();
    assert!(s.networks.iter().any(|n| n.name() == "br-e-up"));
    let same_layer = layered.replace("layer = 1", "layer = 0");
    let e = layout_study("size = 1", &same_layer, 3).unwrap_err();
    assert!(
        e.contains("duplicate candidate `br-e-up`") && e.contains("the same tendon"),
        "{e}"
    );
    let unknown = CANDIDATES.replace(r#"to = "tip2" }"#, r#"to = "tipp2" }"#);
    let e = layout_study("size = 3", &unknown, 3).unwrap_err();
    assert!(e.contains("unknown node `tipp2`"), "{e}");
    assert!(e.contains("did you mean `tip2`"), "{e}");
    let e = layout_study(r#"sets = [["bl-e", "nope"]]"#, CANDIDATES, 3).unwrap_err();
    assert!(e.contains("unknown candidate `nope`"), "{e}");
    let e = layout_study("size = 9", CANDIDATES, 3).unwrap_err();
    assert!(e.contains("size 9"), "{e}");
}

/// Per layout: (alpha_min, worst_case_max, feasible_fraction, s_inf_mean, s_inf_max, status).
fn brute_force(study: &Study) -> Vec<(f64, f64, f64, f64, f64, Status)> {
    let deg = std::f64::consts::PI / 180.0;
    let th1: Vec<f64> = study.axes[1].values.iter().map(|v| v * deg).collect();
    let th2: Vec<f64> = study.axes[2].values.iter().map(|v| v * deg).collect();
    let taus = &study.axes[3].values;
    let b = study.torque_box.as_ref().unwrap();
    study
        .networks
        .iter()
        .map(|net| {
            let (mut amin, mut wmax, mut smax, mut ssum) = (f64::INFINITY, 0.0f64, 0.0f64, 0.0);
            let (mut feas, mut count, mut infeasible) = (0usize, 0usize, 0usize);
            for &a in &th1 {
                for &c in &th2 {
                    let g = net.coupling(&[a, c]).unwrap();
                    let p = Prepared::new(&g, &net.yields());
                    for &t in taus {
                        let tau = [0.0, t];
                        count += 1;
                        let center = [tau[0] + b.center[0], tau[1] + b.center[1]];
                        if let Ok(s) = p.s_inf(&tau) {
                            smax = smax.max(s);
                            ssum += s;
                            feas += usize::from(s < 1.0);
                        }
                        match p.worst_case(&center, &b.half) {
                            Ok(w) => {
                                wmax = wmax.max(w);
                                amin = amin.min(p.alpha(&center, &b.half));
                            }
                            Err(_) => infeasible += 1,
                        }
                    }
                }
            }
            let status = if infeasible > 0 {
                Status::RankDeficient
            } else if amin <= 0.0 {
                Status::Slack
            } else {
                Status::Ok
            };
            let n = (count - infeasible) as f64;
            (
                amin,
                wmax,
                feas as f64 / count as f64,
                ssum / n,
                smax,
                status,
            )
        })
        .collect()
}

#[test]
fn ranking_equals_brute_force() {
    let study = layout_study("size = 4", CANDIDATES, 7).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let ranking = run(&study, dir.path());
    let bf = brute_force(&study);
    assert_eq!(ranking.rows.len(), bf.len());
    // The order: status, then α* descending, then worst case ascending, then
    // mean S∞, then layout index (the documented tie-breaks).
    let mut order: Vec<usize> = (0..bf.len()).collect();
    // Keys compare to 10 significant digits (taut::rank::key).
    let k = taut::rank::key;
    order.sort_by(|&i, &j| {
        let (a, b) = (&bf[i], &bf[j]);
        a.5.cmp(&b.5)
            .then(k(b.0).total_cmp(&k(a.0)))
            .then(k(a.1).total_cmp(&k(b.1)))
            .then(k(a.3).total_cmp(&k(b.3)))
            .then(k(b.2).total_cmp(&k(a.2)))
            .then(i.cmp(&j))
    });
    let close =
        |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(1.0) || (a.is_nan() && b.is_nan());
    for (k, r) in ranking.rows.iter().enumerate() {
        let e = &bf[r.network];
        assert_eq!(r.rank, k + 1);
        assert_eq!(r.status, e.5, "{}", study.networks[r.network].name());
        if r.status != Status::RankDeficient {
            assert!(close(r.alpha_min, e.0), "{} {}", r.alpha_min, e.0);
            assert!(close(r.worst_case_max, e.1), "{} {}", r.worst_case_max, e.1);
            assert!(close(r.s_inf_mean, e.3));
            assert!(close(r.s_inf_max, e.4));
        }
        assert!(close(r.feasible_fraction, e.2));
        // Same layout at the same place, up to exact ties in every key.
        let o = &bf[order[k]];
        assert!(
            r.network == order[k] || (o.5 == e.5 && close(o.0, e.0) && close(o.1, e.1)),
            "rank {} differs: {} vs {}",
            k + 1,
            study.networks[r.network].name(),
            study.networks[order[k]].name()
        );
    }
    assert!(ranking.count(Status::Ok) > 0 && ranking.count(Status::Slack) > 0);
    let csv = std::fs::read_to_string(dir.path().join("ranking.csv")).unwrap();
    let table: Vec<&str> = csv.lines().filter(|l| !l.starts_with('#')).collect();
    assert_eq!(table.len(), bf.len() + 1);
    // the tie-break order is the column order; the layout names are the
    // tendon lists, so there is no tendons column
    assert!(table[0].starts_with(
        "rank,tie,tie_size,layout,status,alpha_min,worst_case_max,s_inf_mean,feasible_fraction,"
    ));
    // ties declared: rows of equal status and α* share `tie`, and the
    // summary's counts agree with them
    let rows: Vec<Vec<&str>> = table[1..].iter().map(|l| l.split(',').collect()).collect();
    for w in rows.windows(2) {
        let same = w[0][4] == w[1][4]
            && taut::rank::key(w[0][5].parse().unwrap())
                == taut::rank::key(w[1][5].parse().unwrap());
        assert_eq!(same, w[0][1] == w[1][1], "{:?} / {:?}", w[0], w[1]);
    }
    let slack: Vec<&Vec<&str>> = rows.iter().filter(|r| r[4] == "slack").collect();
    assert_eq!(slack.len(), ranking.count(Status::Slack));
    assert!(slack.iter().all(|r| r[2] == slack.len().to_string()));
}

/// Moment arms of the single link's tensegrity (MATH.md §7): G₂ = a[g₁ g₂].
fn g2(theta: f64, e: f64) -> (f64, f64) {
    let c1 = 1.0 + e * e + 2.0 * e * theta.cos();
    let c2 = c1 - 4.0 * e * theta.cos();
    (e * theta.sin() / c1.sqrt(), -e * theta.sin() / c2.sqrt())
}

#[test]
fn single_link_tensegrity_ranks_above_pulley() {
    let study = Study::load(&root().join("studies/codesign-single-link.toml")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let ranking = run(&study, dir.path());
    let name = |k: usize| study.networks[ranking.rows[k].network].name();
    assert_eq!(name(0), "single-link-tensegrity");
    assert_eq!(name(1), "single-link-pulley");
    // α* from the closed forms: box τ ± 5 around each grid torque, n = 1:
    // S∞(ατ) ≤ 1 ⇔ |ατ − G t_d| ≤ Σ|ĝ|, so α ≤ (Σ|ĝ| ∓ G t_d)/|τ_v| per vertex.
    let (a, r, fy) = (3f64.sqrt() / 2.0, 0.1, 100.0);
    let e = 0.5 / a;
    let alpha = |cols: (f64, f64)| {
        let (sum, gtd) = (
            fy / 2.0 * (cols.0.abs() + cols.1.abs()),
            fy / 2.0 * (cols.0 + cols.1),
        );
        let mut m = f64::INFINITY;
        for &tau in axis(&study, "tau") {
            for v in [tau - 5.0, tau + 5.0] {
                if v != 0.0 {
                    m = m.min((sum - v.signum() * gtd) / v.abs());
                }
            }
        }
        m
    };
    let mut alpha_t = f64::INFINITY;
    for &th in axis(&study, "theta") {
        let (g1, g2) = g2(th.to_radians(), e);
        alpha_t = alpha_t.min(alpha((a * g1, a * g2)));
    }
    let alpha_p = alpha((r, -r));
    assert!(
        (ranking.rows[0].alpha_min - alpha_t).abs() < 1e-9,
        "{alpha_t}"
    );
    assert!(
        (ranking.rows[1].alpha_min - alpha_p).abs() < 1e-9,
        "{alpha_p}"
    );
    assert!(alpha_t > alpha_p);
}

#[test]
fn ratio_sweep_crossover_matches_closed_form() {
    let study = Study::load(&root().join("studies/codesign-single-link-ratio.toml")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    run(&study, dir.path());
    let csv = std::fs::read_to_string(dir.path().join("crossover.csv")).unwrap();
    let ys = axis(&study, "a_over_r");
    let step = ys[1] - ys[0];
    let mut checked = 0;
    for line in csv.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let (e, cross, before): (f64, f64, f64) = (
            f[0].parse().unwrap(),
            f[1].parse().unwrap(),
            f[2].parse().unwrap(),
        );
        // α₁ = f_y r / T, α₂ = f_y a min_θ min(|g₁|, |g₂|) / T: the tensegrity
        // wins for a/r > 1 / min_θ min(|g₁|, |g₂|) (θ on the study's grid).
        let m = axis(&study, "theta")
            .iter()
            .map(|th| {
                let (g1, g2) = g2(th.to_radians(), e);
                g1.abs().min(g2.abs())
            })
            .fold(f64::INFINITY, f64::min);
        let rho = 1.0 / m;
        if rho <= ys[0] || rho >= ys[ys.len() - 1] {
            assert!(cross.is_nan(), "e = {e}: {line}");
            continue;
        }
        assert!(
            before < rho + 1e-9 && rho <= cross + 1e-9,
            "e = {e}: ρ* = {rho}, {line}"
        );
        assert!((cross - rho).abs() <= step + 1e-9);
        checked += 1;
    }
    assert!(checked > 30, "{checked}");
    assert!(dir.path().join("crossover.png").exists());
}

/// `taut compare`: both maps, their difference and the summary table, whose
/// feasible counts equal those of the two `S∞` fields the run wrote.
#[test]
fn compare_writes_maps_and_a_summary_that_matches_its_fields() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("cmp");
    let o = crate::common::taut()
        .args([
            "compare",
            "single-link-pulley",
            "single-link-tensegrity",
            "--x",
            "q.0=30deg..150deg:13",
            "--y",
            "tau.0=-40..40:17",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in [
        "maps.png",
        "difference.png",
        "summary.csv",
        "study.toml",
        "manifest.json",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    let (_, s_inf) =
        taut::output::npy::read(&std::fs::read(out.join("s_inf.npy")).unwrap()).unwrap();
    let half = s_inf.len() / 2;
    let feasible = |v: &[f64]| v.iter().filter(|x| **x < 1.0).count();
    let csv = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    let row = csv
        .lines()
        .find(|l| l.starts_with("feasible (S∞ < 1)"))
        .unwrap();
    let cols: Vec<&str> = row.split(',').collect();
    assert!(
        cols[1].starts_with(&format!("{} (", feasible(&s_inf[..half]))),
        "{row}"
    );
    assert!(
        cols[2].starts_with(&format!("{} (", feasible(&s_inf[half..]))),
        "{row}"
    );
}
