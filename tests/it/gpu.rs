//! The GPU backend (f32 WGSL) against the CPU f64 reference. Runs on any
//! wgpu adapter, lavapipe included; without one the tests skip with a notice,
//! unless `TAUT_REQUIRE_GPU=1` (set by `.ci/run`) makes that a failure.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use taut::engine::gpu::GpuBackend;
use taut::engine::{chunks, cpu, Backend};
use taut::model::*;
use taut::saturation::Prepared;
use taut::study::Study;

pub fn gpu() -> Option<GpuBackend> {
    match GpuBackend::open() {
        Ok(g) => Some(g),
        Err(e) if std::env::var("TAUT_REQUIRE_GPU").as_deref() == Ok("1") => {
            panic!("TAUT_REQUIRE_GPU=1 but {e} (install mesa-vulkan-drivers for lavapipe)")
        }
        Err(e) => {
            eprintln!("notice: skipping GPU test: {e}");
            None
        }
    }
}

fn random_network(rg: &mut ChaCha8Rng, n: usize, m: usize) -> Network {
    crate::common::random_network(rg, n, m, 0.25)
}

/// Fields of `study` on a backend, chunk by chunk, in internal order.
fn fields(study: &Study, b: &dyn Backend) -> Vec<Vec<f64>> {
    let mut out = vec![Vec::new(); study.fields.len()];
    for c in chunks(study) {
        let r = b.eval_chunk(study, c).unwrap();
        for (o, f) in out.iter_mut().zip(r.fields) {
            o.extend((0..f.len()).map(|i| f.get(i)));
        }
    }
    out
}

/// Points of `study` that the kernel's documented rules send to the f64
/// host path, decided here independently in f64 (`geometry.wgsl` flags
/// the geometry, `points.wgsl`'s `to_cpu` hands its points over;
/// `crates/gpu/src/lib.rs`):
/// - the model at the point is invalid (a parameter drove a bar length or a
///   yield to ≤ 0, …): `point_model` fails; the kernel's `usable` test;
/// - a straight tendon is shorter than `LEN_RTOL` × the network size
///   (`coupling`);
/// - `G` is rank deficient: here by the f64 SVD ([`Prepared`]'s rank), in the
///   kernel by its f32 Gram–Schmidt test `lq` at `RANK_RTOL`;
/// - no facet with `h > 0` (`write_facets`): only for a `G` without full
///   rank, so covered by the previous rule (not reproduced separately: the
///   equality asserted by the tests would fail if it fired alone).
///
/// Returns `(host, near)`: the points the rules send to the host, and the
/// points whose f64 margin to a rule's threshold is within 10× of it, where
/// f32 rounding may decide either way; the tests assert `near == 0` on their
/// grids, so the host count they assert is exact.
pub fn host_points(study: &Study) -> (u64, u64) {
    use taut::engine::gpu::encode::{LEN_RTOL, RANK_RTOL};
    use taut::engine::Odometer;
    use taut::study::AxisClass;
    let (len_rtol, rank_rtol) = (LEN_RTOL as f64, RANK_RTOL as f64);
    // Tables the host computes (3-D, n > 4, m > 16, …) decide in f64 by the
    // reference's own rank: exactly, no point is near a threshold.
    let on_device = taut::engine::gpu::encode::encode(study)
        .map(|e| e.device_pass1.is_ok())
        .unwrap_or(false);
    let user: Vec<usize> = (0..study.axes.len()).collect();
    // The rules depend on the geometry only: one verdict per geometry.
    let mut cache: std::collections::HashMap<Vec<u64>, (bool, bool)> = Default::default();
    let (mut host, mut near) = (0u64, 0u64);
    for flat in 0..study.points() {
        let od = Odometer::new(&study.axes, &user, flat);
        let key: Vec<u64> = (0..study.axes.len())
            .filter(|&a| study.axes[a].class != AxisClass::Torque)
            .map(|a| od.axis_index(a))
            .collect();
        let (h, nr) = *cache.entry(key).or_insert_with(|| {
            if !on_device {
                let (_, model) = taut::engine::point::point_model(study, &od);
                let Ok((net, q)) = model else {
                    return (true, false);
                };
                let Ok(g) = net.coupling(&q) else {
                    return (true, false);
                };
                return (Prepared::new(&g, &net.yields()).rank < study.n, false);
            }
            let (_, model) = taut::engine::point::point_model(study, &od);
            let Ok((AnyNetwork::Planar(net), q)) = model else {
                return (true, false);
            };
            let size = net.size();
            let mut near = false;
            let pos = net.node_positions(&q);
            for t in &net.tendons {
                if let TendonKind::Straight { from, to } = t.kind {
                    let r = (pos[from][0] - pos[to][0]).hypot(pos[from][1] - pos[to][1]) / size;
                    if r <= len_rtol {
                        return (true, false);
                    }
                    near |= r <= 10.0 * len_rtol;
                }
            }
            let Ok(g) = net.coupling(&q) else {
                return (true, false);
            };
            let deficient = Prepared::new(&g, &net.yields()).rank < study.n;
            // the kernel's test in f64: rows of G by modified Gram–Schmidt,
            // the smallest of (residual / row norm, row norm / size)
            let (n, m) = g.shape();
            let mut rows: Vec<Vec<f64>> = (0..n)
                .map(|i| (0..m).map(|j| g[(i, j)]).collect())
                .collect();
            let mut margin = f64::INFINITY;
            for i in 0..n {
                let norm0 = rows[i].iter().map(|x| x * x).sum::<f64>().sqrt();
                let (done, rest) = rows.split_at_mut(i);
                for _ in 0..2 {
                    for prev in done.iter() {
                        let d: f64 = rest[0].iter().zip(prev).map(|(x, p)| x * p).sum();
                        for (x, p) in rest[0].iter_mut().zip(prev) {
                            *x -= d * p;
                        }
                    }
                }
                let nr = rows[i].iter().map(|x| x * x).sum::<f64>().sqrt();
                margin = margin.min((nr / norm0).min(norm0 / size));
                if nr > 0.0 {
                    rows[i].iter_mut().for_each(|x| *x /= nr);
                }
            }
            let margin = if margin.is_nan() { 0.0 } else { margin };
            if deficient {
                // f64 rank lost: the kernel must see it below RANK_RTOL
                (true, near || margin > rank_rtol / 10.0)
            } else {
                (false, near || margin <= 10.0 * rank_rtol)
            }
        });
        host += u64::from(h);
        near += u64::from(nr);
    }
    (host, near)
}

/// Asserts that the kernel handed exactly the points [`host_points`] names
/// to the host (`cpu_points` of the run just measured).
fn assert_host_count(what: &str, study: &Study, cpu_points: u64) -> u64 {
    let (want, near) = host_points(study);
    assert_eq!(
        near, 0,
        "{what}: {near} points lie within 10× of a host rule's threshold; the grid cannot pin the host count"
    );
    assert_eq!(
        cpu_points, want,
        "{what}: the kernel handed {cpu_points} points to the f64 host, its rules name {want}"
    );
    want
}

/// What [`compare`] saw.
struct Compared {
    compared: u64,
    masked: u64,
    host: u64,
    worst: f64,
}

/// Fields of `study` on both backends: masks equal, values within
/// `1e-4·max(1, |cpu|)`, infinities equal, and the host path given exactly
/// the points [`host_points`] names.
fn compare(what: &str, study: &Study, cpu_b: &dyn Backend, g: &GpuBackend) -> Compared {
    let a = fields(study, cpu_b);
    g.reset_timings();
    let b = fields(study, g);
    let host = assert_host_count(what, study, g.timings().cpu_points);
    let mut c = Compared {
        compared: 0,
        masked: 0,
        host,
        worst: 0.0,
    };
    for (fa, fb) in a.iter().zip(&b) {
        for (x, y) in fa.iter().zip(fb) {
            if x.is_nan() || y.is_nan() {
                assert!(
                    x.is_nan() && y.is_nan(),
                    "{what}: infeasible masks differ: cpu {x} gpu {y}"
                );
                c.masked += 1;
                continue;
            }
            if x.is_infinite() || y.is_infinite() {
                assert_eq!(x, y, "{what}");
                continue;
            }
            let err = (x - y).abs() / x.abs().max(1.0);
            c.worst = c.worst.max(err);
            assert!(err <= 1e-4, "{what}: cpu {x} gpu {y}");
            c.compared += 1;
        }
    }
    c
}

/// Every registered metric that needs no torque box, as a TOML list's
/// entries: a metric added to the registry is compared here at once.
fn boxless_metrics() -> String {
    taut::metric::Metric::all()
        .filter(|m| !m.needs().torque_box)
        .map(|m| format!("{:?}", m.name()))
        .collect::<Vec<_>>()
        .join(", ")
}

#[test]
fn gpu_equals_cpu_on_random_planar_networks() {
    let Some(g) = gpu() else { return };
    let cpu_b = cpu::CpuBackend { threads: 1 };
    let tmp = tempfile::tempdir().unwrap();
    let mut rg = ChaCha8Rng::seed_from_u64(44);
    let (mut worst, mut compared, mut masked, mut host) = (0.0f64, 0u64, 0u64, 0u64);
    let (mut cases, mut points) = (0, 0u64);
    for n in 1..=4usize {
        for m in n + 1..=12 {
            let net = random_network(&mut rg, n, m);
            let path = tmp.path().join(format!("{}.toml", net.name));
            std::fs::write(&path, taut::model::file::to_toml(&net)).unwrap();
            let lo: f64 = rg.gen_range(-180.0..150.0);
            let mut text = format!(
                "network = {:?}\nmetrics = [{}]\nchunk_points = 61\nq = [{}]\n",
                path.display().to_string(),
                boxless_metrics(),
                (0..n)
                    .map(|_| format!("{}", rg.gen_range(-3.0..3.0)))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
            text += &format!("[[axes]]\nname = \"a\"\nbind = \"q.0\"\nrange = [{lo}, {}]\nsteps = 7\nunit = \"deg\"\n", lo + 30.0);
            if n > 1 {
                text += "[[axes]]\nname = \"b\"\nbind = \"q.1\"\nvalues = [0.3, 1.7, 2.9]\n";
            }
            let k = rg.gen_range(0..n);
            let scale = rg.gen_range(1.0..40.0);
            text += &format!("[[axes]]\nname = \"t\"\nbind = \"tau.{k}\"\nrange = [{}, {scale}]\nsteps = 9\nunit = \"Nm\"\n", -scale);
            let study = Study::parse(&text, None).unwrap();
            let what = format!("{} n={n} m={m}", net.name);
            let c = compare(&what, &study, &cpu_b, &g);
            host += c.host;
            masked += c.masked;
            compared += c.compared;
            worst = worst.max(c.worst);
            points += study.points();
            cases += 1;
        }
    }
    eprintln!(
        "{cases} random networks: {compared} values compared, {masked} infeasible on both, {host} points handed to the f64 host; largest error {worst:.2e} of max(1, S)"
    );
    assert!(compared > 10_000);
    // The values must come from the kernel: each case asserted above that
    // the host path got exactly the points the rules name (a kernel that
    // handed work to the CPU fails there), and those are few.
    assert!(
        host * 10 <= points,
        "{host} of {points} points were evaluated on the host, not by the GPU kernel"
    );
}

#[test]
fn gpu_worst_case_and_alpha_match_on_plant1() {
    let Some(g) = gpu() else { return };
    let text = std::fs::read_to_string("studies/plant1-workspace.toml")
        .unwrap()
        .replace("steps = 21", "steps = 5")
        .replace(r#""alpha"]"#, r#""alpha", "alpha_box"]"#);
    assert_eq!(text.matches("alpha_box").count(), 2, "metrics and fields");
    let study = Study::parse(&text, None).unwrap();
    let a = fields(&study, &cpu::CpuBackend { threads: 1 });
    g.reset_timings();
    let b = fields(&study, &g);
    assert_host_count("plant1", &study, g.timings().cpu_points);
    let mut worst = 0.0f64;
    for (fa, fb) in a.iter().zip(&b) {
        for (x, y) in fa.iter().zip(fb) {
            let err = (x - y).abs() / x.abs().max(1.0);
            worst = worst.max(err);
            assert!(
                err <= 1e-4 || (x.is_infinite() && x == y),
                "cpu {x} gpu {y}"
            );
        }
    }
    eprintln!("plant1 worst_case/alpha/alpha_box: largest error {worst:.2e}");
}

/// CSV rows as (label columns, numbers).
fn csv_rows(path: &std::path::Path) -> Vec<Vec<String>> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| l.split(',').map(String::from).collect())
        .collect()
}

#[test]
fn fig3_reductions_agree_on_both_backends() {
    let Some(g) = gpu() else { return };
    let study = Study::load(std::path::Path::new("studies/paper-fig3.toml")).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let run = |b: &dyn Backend, dir: &str| {
        let opts = taut::run::RunOptions {
            out: tmp.path().join(dir),
            shard: None,
            resume: false,
            quiet: true,
            max_points: u64::MAX,
            threads: Some(2),
        };
        taut::run::run_study(&study, b, &opts)
            .unwrap()
            .manifest
            .unwrap()
    };
    let mc = run(&cpu::CpuBackend { threads: 2 }, "cpu");
    g.reset_timings();
    let mg = run(&g, "gpu");
    assert_eq!(g.timings().points, study.points());
    assert_host_count("fig. 3", &study, g.timings().cpu_points);
    assert_eq!(mg.backend, "gpu");
    assert!(mg.backend_detail.contains("gpu: "), "{}", mg.backend_detail);
    for (rc, rg) in mc.reductions.iter().zip(&mg.reductions) {
        let a = csv_rows(&tmp.path().join("cpu").join(&rc.file));
        let b = csv_rows(&tmp.path().join("gpu").join(&rg.file));
        assert_eq!(a.len(), b.len());
        assert_eq!(a[0], b[0]);
        let ncols = a[0].len();
        for (ra, rb) in a.iter().zip(&b).skip(1) {
            for c in 0..ncols {
                let head = &a[0][c];
                match (ra[c].parse::<f64>(), rb[c].parse::<f64>()) {
                    (Ok(x), Ok(y)) if head == "feasible_fraction" => {
                        assert!((x - y).abs() <= 1e-3, "{head}: {x} vs {y}")
                    }
                    (Ok(x), Ok(y)) => assert!(
                        (x - y).abs() <= 1e-4 * x.abs().max(1.0),
                        "{}: {head}: {x} vs {y}",
                        rc.file
                    ),
                    _ => assert_eq!(ra[c], rb[c]),
                }
            }
        }
    }
}

#[test]
fn rank_deficient_points_take_the_reference_path() {
    let Some(g) = gpu() else { return };
    let tmp = tempfile::tempdir().unwrap();
    // rank 1 for n = 2: both tendons act on bar 0 only
    let net = tmp.path().join("rank1.toml");
    std::fs::write(
        &net,
        "[[chains]]\nname = \"arm\"\n[[chains.bars]]\nname = \"l1\"\nlength = 1.0\n[[chains.bars]]\nname = \"l2\"\nlength = 1.0\n\
         [[tendons]]\nname = \"a\"\nchain = \"arm\"\nradii = [0.1, 0.0]\n[[tendons]]\nname = \"b\"\nchain = \"arm\"\nradii = [-0.1, 0.0]\n",
    )
    .unwrap();
    let studies = [
        // θ = 0 and 180°: the tensegrity's tendons lie along the bar, G = 0
        "network = \"single-link-tensegrity\"\nmetrics = [\"s_inf\", \"s_ls\"]\n\
         [[axes]]\nname = \"theta\"\nbind = \"q.0\"\nvalues = [0.0, 45.0, 180.0]\nunit = \"deg\"\n\
         [[axes]]\nname = \"tau\"\nbind = \"tau.0\"\nvalues = [-1.0, 0.0, 1.0]\n"
            .to_string(),
        format!(
            "network = {:?}\nmetrics = [\"s_inf\", \"s_ls\"]\n\
             [[axes]]\nname = \"t1\"\nbind = \"tau.1\"\nvalues = [-1.0, 0.0, 2.0]\n\
             [[axes]]\nname = \"t0\"\nbind = \"tau.0\"\nrange = [-5.0, 5.0]\nsteps = 11\n",
            net.display().to_string()
        ),
    ];
    for text in &studies {
        let study = Study::parse(text, None).unwrap();
        let a = fields(&study, &cpu::CpuBackend { threads: 1 });
        g.reset_timings();
        let b = fields(&study, &g);
        let host = assert_host_count("rank-deficient study", &study, g.timings().cpu_points);
        assert!(host > 0, "no point reached the host path");
        let mut nan = 0;
        for (fa, fb) in a.iter().zip(&b) {
            for (x, y) in fa.iter().zip(fb) {
                assert_eq!(x.is_nan(), y.is_nan(), "masks differ: {x} vs {y}");
                nan += usize::from(x.is_nan());
                if !x.is_nan() {
                    assert!((x - y).abs() <= 1e-4 * x.abs().max(1.0), "{x} vs {y}");
                }
            }
        }
        assert!(nan > 0, "the study has no infeasible point");
    }
}

#[test]
fn auto_never_picks_a_software_adapter_and_gpu_still_runs_on_it() {
    use taut::engine::gpu::OpenError;
    let Some(any) = gpu() else { return };
    let software = any.adapter().contains("Cpu");
    drop(any);
    match GpuBackend::open_with(false) {
        Err(OpenError::SoftwareOnly(name)) => assert!(software, "{name}"),
        Ok(g) => {
            assert!(!g.adapter().contains(", Cpu,"), "{}", g.adapter());
            eprintln!("notice: a hardware adapter is present ({}); the software-only case is not exercised here", g.adapter());
            return;
        }
        Err(e) => panic!("an adapter opened with software allowed, not without: {e}"),
    }
    // Only software: `auto` runs on the CPU engine and says so in one line;
    // `gpu` runs on the software adapter. Neither prints the loader's
    // display-probing lines.
    let tmp = tempfile::tempdir().unwrap();
    let study = tmp.path().join("s.toml");
    std::fs::write(
        &study,
        "network = \"single-link-tensegrity\"\nmetrics = [\"s_inf\"]\n[[axes]]\nname = \"theta\"\nbind = \"q.0\"\nrange = [30.0, 150.0]\nsteps = 9\nunit = \"deg\"\n",
    )
    .unwrap();
    for (backend, want) in [("auto", "cpu"), ("gpu", "gpu")] {
        let out = tmp.path().join(backend);
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_taut"))
            .args([
                "run",
                study.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ])
            .args(["--backend", backend])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{err}");
        let m: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap())
                .unwrap();
        assert_eq!(m["backend"], want, "--backend {backend}: {err}");
        assert!(!err.contains("XDG_RUNTIME_DIR"), "{err}");
        if backend == "auto" {
            let notices: Vec<&str> = err
                .lines()
                .filter(|l| l.contains("software renderer"))
                .collect();
            assert_eq!(notices.len(), 1, "{err}");
        }
    }
}

/// Issue #15, Deliver 4: a ranking computed on the GPU publishes the CPU's
/// top K (order and values, bit for bit in `ranking.csv`), because near-ties
/// of the f32 result are re-evaluated in f64 (`rank::recheck`). The study is
/// a reduced copy of `studies/codesign-two-link-layouts.toml`: its 5005
/// layouts on a 6² grid.
#[test]
fn gpu_ranking_publishes_the_cpu_top_k() {
    let Some(g) = gpu() else { return };
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let full =
        std::fs::read_to_string(root.join("studies/codesign-two-link-layouts.toml")).unwrap();
    let text = full.clone();
    let text = text
        .replace(
            "base = \"two-link-arm.toml\"",
            &format!(
                "base = {:?}",
                root.join("studies/two-link-arm.toml").display().to_string()
            ),
        )
        .replace("steps = 16", "steps = 6")
        .replace("top = 4", "top = 0");
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("codesign-small.toml");
    std::fs::write(&path, &text).unwrap();
    let study = Study::load(&path).unwrap();
    assert_eq!(study.networks.len(), 5005);
    let spec = study.rank.clone().unwrap();
    let k = taut::rank::recheck::recheck_k(&spec);
    let run = |b: &dyn Backend, dir: &str| {
        let out = tmp.path().join(dir);
        let opts = taut::run::RunOptions {
            out: out.clone(),
            shard: None,
            resume: false,
            quiet: true,
            max_points: u64::MAX,
            threads: Some(2),
        };
        assert!(taut::run::run_study(&study, b, &opts).unwrap().complete);
        let r = taut::rank::finish(&study, &spec, &out, true).unwrap();
        let csv = std::fs::read_to_string(out.join("ranking.csv")).unwrap();
        let m: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap())
                .unwrap();
        (r, csv, m)
    };
    let (rc, csv_c, mc) = run(&cpu::CpuBackend { threads: 2 }, "cpu");
    let (rg, csv_g, mg) = run(&g, "gpu");
    assert_eq!(mc["ranking"]["rechecked_f64"], 0);
    assert_eq!(mg["ranking"]["rechecked_top"], k);
    let n = mg["ranking"]["rechecked_f64"].as_u64().unwrap() as usize;
    assert_eq!(n, rg.rechecked_f64);
    assert!(n >= k && n < study.networks.len(), "{n} layouts re-checked");
    // the published top K: the same rows, the same numbers, in the same order
    let top = |csv: &str| {
        csv.lines()
            .take(k + 1)
            .map(String::from)
            .collect::<Vec<_>>()
    };
    assert_eq!(top(&csv_g), top(&csv_c));
    assert_eq!(rg.rows[..k], rc.rows[..k]);
    eprintln!(
        "GPU ranking: {n} of {} layouts re-checked in f64; top {k} equals the CPU's",
        study.networks.len()
    );
}

/// A random 3-D tensegrity-like network: `pinned` bars on spherical pivots
/// (2 coordinates each), `free` bars (5 each), four ground nodes, one
/// tendon per coordinate plus `extra` (`m = n + extra`); as a network file.
fn random_spatial(rg: &mut ChaCha8Rng, pinned: usize, free: usize, extra: usize) -> String {
    let mut t = String::from("name = \"rand3d\"\nyield = 100.0\n");
    let mut nodes: Vec<(String, usize)> = Vec::new(); // (name, body; 0 = ground)
    let p3 = |rg: &mut ChaCha8Rng, z0: f64| {
        [
            rg.gen_range(-1.0..1.0),
            rg.gen_range(-1.0..1.0),
            z0 + rg.gen_range(0.0..0.3),
        ]
    };
    for k in 0..4 {
        let g = p3(rg, 0.0);
        t += &format!(
            "[[nodes]]\nname = \"g{k}\"\nbase = [{}, {}, 0.0]\n",
            g[0], g[1]
        );
        nodes.push((format!("g{k}"), 0));
    }
    let mut dofs = vec![0usize];
    for b in 0..pinned + free {
        let (a, e) = (p3(rg, 0.0), p3(rg, 0.8));
        let mount = if b < pinned { "pinned" } else { "free" };
        t += &format!(
            "[[bars]]\nname = \"b{b}\"\nmount = \"{mount}\"\nends = [[{}, {}, {}], [{}, {}, {}]]\n",
            a[0], a[1], a[2], e[0], e[1], e[2]
        );
        dofs.push(if b < pinned { 2 } else { 5 });
        for (k, f) in [0.0, 0.5, 1.0].iter().enumerate() {
            if b < pinned && k == 0 {
                continue; // the pivot does not move
            }
            t += &format!("[[nodes]]\nname = \"b{b}n{k}\"\nbar = \"b{b}\"\nalong_fraction = {f}\n");
            nodes.push((format!("b{b}n{k}"), b + 1));
        }
    }
    // one tendon per coordinate of each body (to the ground or another
    // body), plus `extra`: m = n + extra, every body held by at least as
    // many tendons as it has coordinates
    let bodies = dofs.len();
    let mut pairs: Vec<(usize, usize)> = Vec::new();
    for (b, &d) in dofs.iter().enumerate().skip(1) {
        for _ in 0..d {
            let other = if bodies > 2 && rg.gen_bool(0.4) {
                let o = rg.gen_range(1..bodies - 1);
                if o >= b {
                    o + 1
                } else {
                    o
                }
            } else {
                0
            };
            pairs.push((b, other));
        }
    }
    for _ in 0..extra {
        pairs.push((rg.gen_range(1..bodies), 0));
    }
    // distinct node pairs (a repeated tendon is a repeated column of G)
    let mut used = std::collections::HashSet::new();
    for (i, (a, b)) in pairs.into_iter().enumerate() {
        let pick = |rg: &mut ChaCha8Rng, body: usize| {
            let on: Vec<&String> = nodes.iter().filter(|n| n.1 == body).map(|n| &n.0).collect();
            on[rg.gen_range(0..on.len())].clone()
        };
        let (mut x, mut y) = (pick(rg, a), pick(rg, b));
        for _ in 0..50 {
            if !used.contains(&(x.clone(), y.clone())) {
                break;
            }
            (x, y) = (pick(rg, a), pick(rg, b));
        }
        used.insert((x.clone(), y.clone()));
        t += &format!("[[tendons]]\nname = \"t{i}\"\nfrom = \"{x}\"\nto = \"{y}\"\n");
    }
    t
}

/// Every network the CPU evaluates runs on the GPU engine: networks pass 1
/// cannot model on the device (3-D bars up to n = 24, planar n > 4 or
/// m > 16) get their table from the host in f64, and pass 2 still
/// evaluates every full-rank point on the device (200 torques per 3-D
/// geometry: with few, the dual facets would cost the host more than the
/// CPU engine, and the engine declines the study).
#[test]
fn gpu_evaluates_networks_beyond_the_device_pass_from_host_tables() {
    let Some(g) = gpu() else { return };
    let cpu_b = cpu::CpuBackend { threads: 1 };
    let tmp = tempfile::tempdir().unwrap();
    // (a seed whose random networks all have full rank: every point of them
    // is the device's)
    let mut rg = ChaCha8Rng::seed_from_u64(2);
    let mut studies = Vec::new();
    let metrics = format!("metrics = [{}]", boxless_metrics());
    for (pinned, free, extra) in [
        (1, 0, 1),
        (0, 1, 2),
        (2, 1, 2),
        (1, 2, 3),
        (2, 3, 2),
        (2, 4, 3),
    ] {
        let path = tmp.path().join(format!("s{pinned}{free}{extra}.toml"));
        std::fs::write(&path, random_spatial(&mut rg, pinned, free, extra)).unwrap();
        let n = 2 * pinned + 5 * free;
        let k = rg.gen_range(0..n);
        studies.push((
            format!("3-D n={n}"),
            format!(
                "network = {:?}\n{metrics}\nchunk_points = 13\n[[axes]]\nname = \"z\"\nbind = \"node.g0.z\"\nvalues = [0.0, 0.07]\n[[axes]]\nname = \"t\"\nbind = \"tau.{k}\"\nrange = [-20.0, 20.0]\nsteps = 200\n",
                path.display().to_string()
            ),
        ));
    }
    for (n, m) in [(6, 8), (2, 18), (5, 7)] {
        let net = random_network(&mut rg, n, m);
        let path = tmp.path().join(format!("{}.toml", net.name));
        std::fs::write(&path, taut::model::file::to_toml(&net)).unwrap();
        studies.push((
            format!("planar n={n} m={m}"),
            format!(
                "network = {:?}\n{metrics}\nchunk_points = 13\n[[axes]]\nname = \"a\"\nbind = \"q.0\"\nrange = [10.0, 40.0]\nsteps = 4\nunit = \"deg\"\n[[axes]]\nname = \"t\"\nbind = \"tau.0\"\nrange = [-20.0, 20.0]\nsteps = 9\n",
                path.display().to_string()
            ),
        ));
    }
    let (mut compared, mut points, mut host) = (0u64, 0u64, 0u64);
    for (what, text) in &studies {
        let study = Study::parse(text, None).unwrap_or_else(|e| panic!("{what}: {e}"));
        let enc = taut::engine::gpu::encode::encode(&study).unwrap();
        assert!(enc.device_pass1.is_err(), "{what}: expected a host table");
        let c = compare(what, &study, &cpu_b, &g);
        assert!(
            g.timings().host_tables > 0,
            "{what}: no table from the host"
        );
        eprintln!(
            "{what}: {} values within {:.1e}, {} masked, {} host points",
            c.compared, c.worst, c.masked, c.host
        );
        compared += c.compared;
        host += c.host;
        points += study.points();
    }
    assert!(compared > 10_000, "{compared}");
    assert_eq!(host, 0, "{host} of {points} points on the host");
}

/// Plant 2 (twist × load, the shipped study with 7 twists) on the GPU
/// engine: the exchange solver's geometries become dual-facet tables.
#[test]
fn gpu_evaluates_plant2_twist_and_load() {
    let Some(g) = gpu() else { return };
    let text = std::fs::read_to_string("studies/plant2-twist.toml")
        .unwrap()
        .split("[[plot]]")
        .next()
        .unwrap()
        .replace("steps = 121", "steps = 7");
    let study = Study::parse(
        &text,
        Some(std::path::Path::new("studies/plant2-twist.toml")),
    )
    .unwrap();
    let c = compare("plant2", &study, &cpu::CpuBackend { threads: 2 }, &g);
    assert_eq!(c.host, 0, "every plant2 point of this grid has full rank");
    assert_eq!(c.compared, 3 * 7 * 161);
    assert!(g.timings().host_tables >= 7);
    eprintln!(
        "plant2 twist × load: {} values, largest error {:.2e}",
        c.compared, c.worst
    );
}

/// A table larger than the adapter's storage binding (lowered here with
/// `TAUT_GPU_MAX_BINDING`) is not attempted: `--backend gpu` says which
/// limit and runs the study on the CPU; without the cap it runs on the GPU.
#[test]
fn a_table_beyond_the_binding_limit_falls_back_to_the_cpu_with_the_limit_named() {
    if gpu().is_none() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string("studies/plant2-twist.toml")
        .unwrap()
        .split("[[plot]]")
        .next()
        .unwrap()
        .replace("steps = 121", "steps = 3");
    let study = tmp.path().join("p2.toml");
    std::fs::write(&study, text).unwrap();
    let run = |cap: Option<&str>, out: &str| {
        let mut cmd = assert_cmd::Command::cargo_bin("taut").unwrap();
        cmd.args(["run", study.to_str().unwrap(), "--backend", "gpu", "--out"])
            .arg(tmp.path().join(out));
        if let Some(c) = cap {
            cmd.env(taut::engine::gpu::MAX_BINDING_VAR, c);
        }
        let o = cmd.output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let m: serde_json::Value = serde_json::from_slice(
            &std::fs::read(tmp.path().join(out).join("manifest.json")).unwrap(),
        )
        .unwrap();
        (
            m["backend"].as_str().unwrap().to_string(),
            String::from_utf8_lossy(&o.stderr).to_string(),
        )
    };
    let (backend, err) = run(Some("65536"), "capped");
    assert_eq!(backend, "cpu", "{err}");
    assert!(
        err.contains("max_storage_buffer_binding_size of 65536 bytes")
            && err.contains(taut::engine::gpu::MAX_BINDING_VAR)
            && err.contains("running on the CPU"),
        "{err}"
    );
    let (backend, err) = run(None, "free");
    assert_eq!(backend, "gpu", "{err}");
    // a cap that is not a byte count is said, not ignored
    let o = assert_cmd::Command::cargo_bin("taut")
        .unwrap()
        .args(["run", study.to_str().unwrap(), "--backend", "gpu", "--out"])
        .arg(tmp.path().join("bad"))
        .env(taut::engine::gpu::MAX_BINDING_VAR, "64k")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(taut::engine::gpu::MAX_BINDING_VAR)
            && err.contains("not a positive number of bytes"),
        "{err}"
    );
}

/// A study whose dual-facet tables would cost the host far more than the
/// CPU engine's exchange solver (one point per geometry, `k` up to 5) is
/// declined with the reason; Plant 2 twist × load (161 torques per
/// geometry) is taken. No adapter needed: the decision is the study's.
#[test]
fn host_tables_that_cost_more_than_the_cpu_engine_are_declined() {
    let load = |p: &str| Study::load(std::path::Path::new(p)).unwrap();
    let why = GpuBackend::supports(&load("studies/plant2-tendon-sets.toml")).unwrap_err();
    assert!(why.contains("would cost the host"), "{why}");
    assert!(GpuBackend::supports(&load("studies/plant2-twist.toml")).is_ok());
}
