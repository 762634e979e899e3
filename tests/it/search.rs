//! The bounded search (`rank::search`) against the exhaustive ranking of the
//! same study: the same top rows — layouts, every metric to the bit,
//! statuses, ranks and ties — on the shipped layout studies and on random
//! layout spaces (planar and 3-D bases, random candidates, sizes, boxes,
//! objectives, torque axes and chunk sizes that cut layouts apart).

use std::path::{Path, PathBuf};
use taut::engine::cpu::CpuBackend;
use taut::rank::search::search;
use taut::rank::Row;
use taut::run::{run_study, RunOptions};
use taut::study::rank::Search;
use taut::study::Study;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A quiet, whole run into `out` on `threads` threads.
fn run_options(out: &Path, threads: usize) -> RunOptions {
    RunOptions {
        out: out.to_path_buf(),
        shard: None,
        resume: false,
        quiet: true,
        max_points: u64::MAX,
        threads: Some(threads),
    }
}

/// Every row of the exhaustive ranking (a CPU run and `ranking.csv`).
fn exhaustive(study: &Study) -> Vec<Row> {
    let dir = tempfile::tempdir().unwrap();
    let opts = run_options(dir.path(), 2);
    assert!(
        run_study(study, &CpuBackend { threads: 2 }, &opts)
            .unwrap()
            .complete
    );
    taut::rank::write_ranking(study, study.rank.as_ref().unwrap(), dir.path())
        .unwrap()
        .rows
}

fn bits(x: f64) -> u64 {
    if x.is_nan() {
        u64::MAX
    } else {
        x.to_bits()
    }
}

/// The fields of a row the ranking publishes (not `network`, a position).
fn published(r: &Row) -> Vec<u64> {
    vec![
        r.cell as u64,
        r.status as u64,
        r.rank as u64,
        r.tie as u64,
        r.tie_size as u64,
        r.points,
        r.infeasible,
        bits(r.alpha_min),
        bits(r.worst_case_max),
        bits(r.feasible_fraction),
        bits(r.s_inf_mean),
        bits(r.s_inf_max),
        bits(r.bound_ls_max),
        bits(r.interference),
    ]
}

/// Bounded = the exhaustive top K, with the coarse pass through the layout
/// kernel and without it; returns the search's counts and the status of the
/// last published row.
fn check(study: &Study, what: &str) -> (taut::output::SearchStats, Option<taut::rank::Status>) {
    let spec = study.rank.as_ref().unwrap();
    assert_eq!(spec.search, Search::Bounded, "{what}");
    let all = exhaustive(study);
    let found = search(study, spec, true).unwrap();
    let own = taut::rank::search::search_per_layout(study, spec, true).unwrap();
    assert_eq!(own.stats.coarse_kernel, 0, "{what}");
    assert_eq!(
        found.rows.iter().map(published).collect::<Vec<_>>(),
        own.rows.iter().map(published).collect::<Vec<_>>(),
        "{what}: the layout kernel's search and the per-layout one"
    );
    let k = taut::rank::recheck::recheck_k(spec).min(all.len());
    assert_eq!(found.rows.len(), k, "{what}");
    for (i, (b, e)) in found.rows.iter().zip(&all).enumerate() {
        assert_eq!(
            published(b),
            published(e),
            "{what}: row {}: bounded {b:?}\nexhaustive {e:?}",
            i + 1
        );
        // the row names its layout through the result study's order
        assert_eq!(found.layouts[b.network], b.cell as u64, "{what}");
    }
    (found.stats.clone(), found.rows.last().map(|r| r.status))
}

#[test]
fn bounded_equals_exhaustive_on_the_shipped_layout_studies() {
    for name in super::oracle::LAYOUTS {
        let study = Study::load(&root().join(format!("studies/{name}.toml"))).unwrap();
        let (st, _) = check(&study, name);
        let (done, all) = (st.evaluations, st.exhaustive_evaluations);
        // up to four coordinates (the planar arms; not Plant 2) the layout
        // kernel answers nearly all of the coarse pass
        let coarse = st.coarse_evaluations();
        let served = study.n <= taut::saturation::layout::MAX_N;
        assert!(
            (st.coarse_kernel * 10 > coarse * 9) == served,
            "{name}: the kernel answered {} of {coarse} coarse evaluations",
            st.coarse_kernel
        );
        // 5005 layouts: the search evaluates a fraction (46 layouts × 45
        // points: the coarse pass costs about what it saves)
        if *name == "codesign-two-link-layouts" {
            assert!(done * 4 < all, "{name}: {done} of {all} evaluations");
        }
    }
}

/// A small deterministic generator (xorshift).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Distinct node pairs, not both fixed (a tendon between fixed nodes is a
/// zero column), none of `taken` (the base's own tendons).
fn candidates(
    rng: &mut Rng,
    nodes: &[&str],
    fixed: &[&str],
    taken: &[(String, String)],
    n: usize,
) -> String {
    let mut pairs: Vec<(usize, usize)> = Vec::new();
    while pairs.len() < n {
        let (a, b) = (
            rng.below(nodes.len() as u64) as usize,
            rng.below(nodes.len() as u64) as usize,
        );
        let (a, b) = (a.min(b), a.max(b));
        let base = taken
            .iter()
            .any(|(f, t)| (f == nodes[a] && t == nodes[b]) || (f == nodes[b] && t == nodes[a]));
        if a == b
            || base
            || (fixed.contains(&nodes[a]) && fixed.contains(&nodes[b]))
            || pairs.contains(&(a, b))
        {
            continue;
        }
        pairs.push((a, b));
    }
    pairs
        .iter()
        .map(|&(a, b)| format!("  {{ from = \"{}\", to = \"{}\" }},\n", nodes[a], nodes[b]))
        .collect()
}

/// A random layout study: planar (two-link arm) or 3-D (Plant 2 with its
/// own tendons kept).
fn random_study(seed: u64) -> (String, Study) {
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15 ^ (seed + 1).wrapping_mul(0x2545_F491_4F6C_DD1D));
    for _ in 0..4 {
        rng.next();
    }
    let objective = ["alpha", "worst_case", "max_s_inf"][rng.below(3) as usize];
    let top = rng.below(13);
    let chunk = 5 + rng.below(300);
    let planar = seed % 3 != 2;
    let text = if planar {
        let nodes = [
            "bl", "br", "bll", "brr", "m1l", "m1r", "e", "w2l", "w2r", "tip2",
        ];
        let k = 5 + rng.below(5) as usize;
        let cands = candidates(&mut rng, &nodes, &["bl", "br", "bll", "brr"], &[], k);
        let choose = if rng.below(2) == 0 {
            format!("size = {}", 2 + rng.below(3))
        } else {
            let lo = 2 + rng.below(2);
            format!("sizes = [{lo}, {}]", lo + 1 + rng.below(2))
        };
        let h1 = 0.2 + 4.0 * rng.unit();
        let h2 = 0.2 + 4.0 * rng.unit();
        let lo1 = 40.0 + 40.0 * rng.unit();
        let lo2 = 40.0 + 40.0 * rng.unit();
        let tau = if rng.below(2) == 0 {
            "[[axes]]\nname = \"tau2\"\nbind = \"tau.1\"\nvalues = [-1.5, 0.0, 2.0]\nunit = \"Nm\"\n"
        } else {
            ""
        };
        format!(
            r#"metrics = ["s_inf"]
fields = []
yield = 100.0
chunk_points = {chunk}
[layouts]
base = "two-link-arm.toml"
{choose}
candidates = [
{cands}]
[torque_box]
lo = [{:.3}, {:.3}]
hi = [{h1:.3}, {h2:.3}]
[[axes]]
name = "theta1"
bind = "q.0"
range = [{lo1:.2}, {:.2}]
steps = {}
unit = "deg"
[[axes]]
name = "theta2"
bind = "q.1"
range = [{lo2:.2}, {:.2}]
steps = {}
unit = "deg"
{tau}
[rank]
objective = "{objective}"
top = {top}
"#,
            -h1 * (0.5 + rng.unit()),
            -h2 * (0.5 + rng.unit()),
            lo1 + 10.0 + 50.0 * rng.unit(),
            3 + rng.below(7),
            lo2 + 10.0 + 50.0 * rng.unit(),
            3 + rng.below(7),
        )
    } else {
        let mut nodes = Vec::new();
        for i in 1..=3 {
            for e in ["11", "12", "21", "22"] {
                nodes.push(format!("p{i}{e}"));
            }
        }
        let names: Vec<&str> = nodes.iter().map(String::as_str).collect();
        let p2 = taut::model::spatial::plant2(100.0);
        let taken: Vec<(String, String)> = p2
            .tendons
            .iter()
            .map(|t| (p2.nodes[t.from].name.clone(), p2.nodes[t.to].name.clone()))
            .collect();
        let k = 4 + rng.below(4) as usize;
        let cands = candidates(&mut rng, &names, &["p111", "p211", "p311"], &taken, k);
        let load = 1.0 + 8.0 * rng.unit();
        let mut lo = vec!["0".to_string(); 21];
        let mut hi = lo.clone();
        for i in [6, 11, 16] {
            lo[i] = format!("{:.2}", -load);
            hi[i] = format!("{load:.2}");
        }
        format!(
            r#"metrics = ["s_inf"]
fields = []
yield = 100.0
chunk_points = {chunk}
[layouts]
base = "plant2"
with_base_tendons = true
sizes = [0, {}]
candidates = [
{cands}]
[torque_box]
lo = [{}]
hi = [{}]
[[axes]]
name = "twist"
bind = [{{ param = "turn_z.bar12" }}, {{ param = "turn_z.bar22" }}, {{ param = "turn_z.bar32" }}]
range = [-{:.1}, {:.1}]
steps = {}
unit = "deg"
[[axes]]
name = "load"
bind = [{{ param = "tau.8" }}, {{ param = "tau.13" }}]
values = [-6.0, 0.0, 4.0]
unit = "N"
[rank]
objective = "{objective}"
top = {top}
"#,
            1 + rng.below(2),
            lo.join(", "),
            hi.join(", "),
            5.0 + 10.0 * rng.unit(),
            5.0 + 10.0 * rng.unit(),
            2 + rng.below(4),
        )
    };
    // interference checked in some spaces: marked, or excluded
    let text = match seed % 4 {
        1 => text.replace("[rank]\n", "[rank]\ninterference = \"mark\"\n"),
        3 => text.replace(
            "[rank]\n",
            "[rank]\ninterference = \"exclude\"\nbar_radius = 0.02\ntendon_radius = 0.005\n",
        ),
        _ => text,
    };
    let study = Study::parse(&text, Some(&root().join("studies/inline.toml")))
        .unwrap_or_else(|e| panic!("random study {seed}: {e}\n{text}"));
    (text, study)
}

#[test]
fn bounded_equals_exhaustive_on_random_layout_spaces() {
    let mut last = Vec::new();
    for seed in 0..20 {
        let (text, study) = random_study(seed);
        last.push(check(&study, &format!("random study {seed}:\n{text}")).1);
    }
    // The spaces reach both kinds of boundary: an `ok` K-th row (objectives
    // compared) and a slack or rank-deficient one (statuses decide).
    use taut::rank::Status;
    assert!(last.contains(&Some(Status::Ok)), "{last:?}");
    assert!(
        last.iter().any(|s| s.is_some_and(|s| s != Status::Ok)),
        "{last:?}"
    );
}

fn taut(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_taut"))
        .args(args)
        .output()
        .unwrap()
}

/// The data rows of a ranking CSV (no `#` comments).
fn data_rows(p: &Path) -> Vec<String> {
    std::fs::read_to_string(p)
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(String::from)
        .collect()
}

#[test]
fn taut_run_publishes_the_exhaustive_top_rows_and_its_result_verifies() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("b");
    let study = root().join("studies/codesign-two-link-layouts.toml");
    let o = taut(&[
        "run",
        study.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--backend",
        "cpu",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("bounded search"), "{err}");
    // the header and the top 10 rows of the exhaustive ranking (the oracle's), as text
    let want = data_rows(&root().join("tests/oracle/codesign-two-link-layouts/ranking.csv"));
    let got = data_rows(&out.join("ranking.csv"));
    assert_eq!(got.len(), 11);
    assert_eq!(got[..], want[..11]);
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    let s = &m["ranking"]["search"];
    assert_eq!(s["layouts"], 5005);
    assert!(s["evaluations"].as_u64().unwrap() < s["exhaustive_evaluations"].as_u64().unwrap());
    // the result is the study of the top layouts, kept as the text that ran
    let kept = std::fs::read_to_string(out.join("study.toml")).unwrap();
    assert!(kept.contains("sets = ["), "{kept}");
    let hash = taut::study::sha256_hex(kept.as_bytes());
    assert_eq!(m["study_hash"], hash.as_str());
    // `--search exhaustive` ranks every layout
    let out2 = tmp.path().join("e");
    let o = taut(&[
        "run",
        study.to_str().unwrap(),
        "--out",
        out2.to_str().unwrap(),
        "--backend",
        "cpu",
        "-q",
        "--search",
        "exhaustive",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(data_rows(&out2.join("ranking.csv")).len(), 5006);
}

#[test]
fn bounded_search_is_refused_where_no_subset_bounds_the_objective() {
    let text = std::fs::read_to_string(root().join("studies/codesign-two-link-layouts.toml"))
        .unwrap()
        .replace(
            "objective = \"alpha\"",
            "objective = \"mean_s_inf\"\nsearch = \"bounded\"",
        );
    let e = Study::parse(&text, Some(&root().join("studies/x.toml")))
        .unwrap_err()
        .to_string();
    assert!(e.contains("not an extreme over the workspace"), "{e}");
    // without `search`, a mean objective ranks exhaustively
    let text = text.replace("search = \"bounded\"\n", "");
    let s = Study::parse(&text, Some(&root().join("studies/x.toml"))).unwrap();
    assert_eq!(s.rank.unwrap().search, Search::Exhaustive);
}

/// Whether segments `a` and `b` of the plane cross properly (orientation
/// predicates; an independent check of `model::interference`).
fn crosses(a: [[f64; 2]; 2], b: [[f64; 2]; 2]) -> bool {
    let o = |p: [f64; 2], q: [f64; 2], r: [f64; 2]| {
        (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])
    };
    o(a[0], a[1], b[0]) * o(a[0], a[1], b[1]) < 0.0
        && o(b[0], b[1], a[0]) * o(b[0], b[1], a[1]) < 0.0
}

#[test]
fn with_interference_checked_the_best_layout_without_the_check_ranks_below_buildable_ones() {
    let path = root().join("studies/codesign-two-link-layouts.toml");
    let plain = Study::load(&path).unwrap();
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replace("[rank]\n", "[rank]\ninterference = \"mark\"\n");
    let marked = Study::parse(&text, Some(&path)).unwrap();
    let best = &search(&plain, plain.rank.as_ref().unwrap(), true)
        .unwrap()
        .rows[0];
    let net = marked.layouts.as_ref().unwrap().network(best.cell as u64);
    // Independently: two of its straight tendons cross somewhere in the workspace.
    let planar = net.planar().unwrap();
    let deg = std::f64::consts::PI / 180.0;
    let mut crossing = 0;
    for i in 0..16 {
        for j in 0..16 {
            let q = [(60.0 + 4.0 * i as f64) * deg, (60.0 + 4.0 * j as f64) * deg];
            let p = planar.node_positions(&q);
            let seg: Vec<[[f64; 2]; 2]> = planar
                .tendons
                .iter()
                .map(|t| match t.kind {
                    taut::model::TendonKind::Straight { from, to } => [p[from], p[to]],
                    _ => unreachable!("straight candidates"),
                })
                .collect();
            let any = (0..seg.len()).any(|a| (a + 1..seg.len()).any(|b| crosses(seg[a], seg[b])));
            crossing += usize::from(any);
        }
    }
    assert!(crossing > 0, "{}: no crossing found", net.name());
    // With the check it interferes there, and every published row is buildable.
    let all = exhaustive(&marked);
    let row = all.iter().find(|r| r.cell == best.cell).unwrap();
    assert_eq!(row.status, taut::rank::Status::Interferes);
    assert!(
        row.interference >= crossing as f64 / 256.0,
        "{} < {crossing}/256",
        row.interference
    );
    let found = search(&marked, marked.rank.as_ref().unwrap(), true).unwrap();
    assert_ne!(found.rows[0].cell, best.cell);
    assert!(found
        .rows
        .iter()
        .all(|r| r.status == taut::rank::Status::Ok && r.interference == 0.0));
}

#[test]
fn a_streamed_layout_space_is_taken_by_the_search_only() {
    let study = Study::load(&root().join("studies/codesign-arm-large.toml")).unwrap();
    let space = study.layouts.as_ref().unwrap();
    assert_eq!(space.count, 735_471);
    assert!(study.streamed());
    assert_eq!(study.networks.len(), 1);
    // the chunks are those of the whole space (what the exact values fold)
    assert_eq!(
        study.chunk_points,
        taut::study::default_chunk_points(735_471 * 1024)
    );
    // layouts are made from their index: the last is the last combination
    assert_eq!(space.subset(space.count - 1), (16..24).collect::<Vec<_>>());
    let dir = tempfile::tempdir().unwrap();
    let opts = run_options(dir.path(), 1);
    let e = run_study(&study, &CpuBackend { threads: 1 }, &opts)
        .unwrap_err()
        .to_string();
    assert!(e.contains("streamed by the bounded search"), "{e}");
    // an exhaustive ranking of so many layouts is refused, naming the way out
    let e = Study::load_with_search(
        &root().join("studies/codesign-arm-large.toml"),
        Search::Exhaustive,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("bounded search"), "{e}");
}

#[test]
fn the_coarse_pass_on_the_gpu_gives_the_same_top_rows() {
    // lavapipe on CI (TAUT_REQUIRE_GPU=1 makes its absence a failure)
    let Some(g) = super::gpu::gpu() else { return };
    for name in super::oracle::LAYOUTS {
        let study = Study::load(&root().join(format!("studies/{name}.toml"))).unwrap();
        let spec = study.rank.as_ref().unwrap();
        let cpu = search(&study, spec, true).unwrap();
        let on_gpu = taut::rank::search::search_on(&study, spec, Some(&g), true).unwrap();
        // Plant 2's dual-facet tables are refused by the GPU backend: the
        // coarse pass falls back to the CPU engine and says why
        if *name == "plant2-tendon-sets" {
            assert!(
                on_gpu
                    .stats
                    .coarse_backend
                    .starts_with("cpu (the GPU refused"),
                "{}",
                on_gpu.stats.coarse_backend
            );
        } else {
            assert_eq!(on_gpu.stats.coarse_backend, "gpu");
        }
        let p = |rows: &[Row]| rows.iter().map(published).collect::<Vec<_>>();
        // the f32 bounds are widened (others may be evaluated exactly), but
        // the rows are the CPU engine's exact ones
        assert_eq!(p(&on_gpu.rows), p(&cpu.rows), "{name}");
    }
}

/// `codesign-arm-large` (its `symmetry = "mirror-x"`), `size` candidates per
/// layout, `steps` per angle, the objective and interference mode given.
fn mirrored_arm(size: usize, steps: usize, objective: &str, interference: &str) -> Study {
    let path = root().join("studies/codesign-arm-large.toml");
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replace("size = 8", &format!("size = {size}"))
        .replace("steps = 32", &format!("steps = {steps}"))
        .replace(
            "objective = \"alpha\"",
            &format!("objective = \"{objective}\""),
        )
        .replace(
            "interference = \"mark\"",
            &format!("interference = \"{interference}\""),
        );
    Study::parse(&text, Some(&path)).unwrap()
}

/// With `[layouts] symmetry = "mirror-x"` the search bounds each mirror
/// pair from one of its layouts, and still publishes the exhaustive top K
/// (which ignores the symmetry): every objective, interference marked and
/// excluded, layouts of 4 of the arm's 24 mirror-paired candidates (fewer
/// are all slack: one tie; more are streamed, past the exhaustive run's
/// list). A mirror bound made pessimistic (half the image's α*) fails here.
#[test]
fn a_mirror_symmetric_space_is_bounded_by_halves_and_ranks_as_exhaustive() {
    for (size, steps, objective, interference) in [
        (4, 6, "alpha", "mark"),
        (4, 6, "worst_case", "exclude"),
        (4, 5, "max_s_inf", "ignore"),
        (4, 7, "alpha", "ignore"),
    ] {
        let study = mirrored_arm(size, steps, objective, interference);
        let what = format!("size {size}, {objective}, interference {interference}");
        let (st, _) = check(&study, &what);
        // about half the layouts are bounded from their mirror image
        assert!(
            st.mirrored * 5 > st.layouts * 2 && st.mirrored * 2 <= st.layouts,
            "{what}: {} of {} mirrored",
            st.mirrored,
            st.layouts
        );
    }
}

/// The mirror map pairs the arm's candidates left with right, is an
/// involution on the layouts, and a workspace or candidate list that is not
/// its own mirror image is refused, saying what has no image.
#[test]
fn the_mirror_map_pairs_left_with_right_and_asymmetry_is_refused() {
    let study = mirrored_arm(3, 5, "alpha", "mark");
    let space = study.layouts.as_ref().unwrap();
    let m = space.mirror.as_ref().unwrap();
    let name = |c: usize| space.candidates[c].name.as_str();
    for (a, b) in [
        ("bll-m1l", "brr-m1r"),
        ("bl-e", "br-e"),
        ("bll-tip2", "brr-tip2"),
    ] {
        let c = space.candidates.iter().position(|t| t.name == a).unwrap();
        assert_eq!(name(m.candidate[c]), b);
        assert_eq!(name(m.candidate[m.candidate[c]]), a);
    }
    for l in (0..space.count).step_by(37) {
        let image = space.mirror_of(l);
        assert_eq!(space.mirror_of(image), l);
        assert_eq!(space.index_of(&space.subset(l)), Some(l));
    }
    // a workspace of 60°–110° is not its own image under θ ↦ π − θ
    let path = root().join("studies/codesign-arm-large.toml");
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replace("size = 8", "size = 2")
        .replace("steps = 32", "steps = 5")
        .replacen("range = [60.0, 120.0]", "range = [60.0, 110.0]", 1);
    let lopsided = Study::parse(&text, Some(&path)).unwrap();
    let err = search(&lopsided, lopsided.rank.as_ref().unwrap(), true)
        .unwrap_err()
        .to_string();
    assert!(err.contains("not its own mirror image"), "{err}");
    // a candidate without its mirror image
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replace("size = 8", "size = 2")
        .replace("  { from = \"brr\", to = \"tip2\" },\n", "");
    let err = Study::parse(&text, Some(&path)).unwrap_err().to_string();
    assert!(err.contains("`bll-tip2` has no mirror image"), "{err}");
}
