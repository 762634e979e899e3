//! Co-design sweep: every 6-tendon network of 15 candidate tendons
//! on the two-link arm (C(15, 6) = 5005 layouts) over a 64² configuration grid
//! with a torque box, ranked by α*; the same study on the CPU (f64) and the
//! GPU (f32, wgpu) in one run, each end to end (`run_study` + `ranking.csv`).
//! `cargo bench --bench codesign [-- STEPS]` (STEPS per angle, default 64).
//! The GPU ranking re-checks its near-ties in f64 (`rank::recheck`); the
//! bench prints how many layouts that took, how long, and whether the top K
//! (K = max(top, 10)) of both backends agree in order and values.
//!
//! First, in the same process, the default bounded search
//! (`rank::search`, CPU) end to end (search, the run of the top layouts,
//! `ranking.csv`) against the exhaustive CPU ranking as the baseline: the
//! ratio of the two wall times, the layout × point evaluations of each, and
//! whether the bounded top K equals the exhaustive top K to the bit.
//!
//! Last, the coarse pass of the bounded search on
//! `studies/codesign-arm-large.toml` (735 471 layouts, half of them bounded
//! from their mirror image, the rest at 5² points, CPU)
//! through the layout kernel (`saturation::layout`) against the same search
//! preparing every layout's own `G` (`search_per_layout`), in the same
//! process: the ratio of the two search times and whether their top K agree
//! to the bit.

use std::time::Instant;
use taut::engine::cpu::CpuBackend;
use taut::engine::gpu::GpuBackend;
use taut::engine::Backend;
use taut::run::{run_study, RunOptions};
use taut::study::Study;

fn main() {
    let steps: usize = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(64);
    let path = "studies/codesign-two-link-layouts.toml";
    let text = std::fs::read_to_string(path)
        .expect("run from the crate root")
        .replace("steps = 16", &format!("steps = {steps}"))
        .replace("top = 4", "top = 0");
    let study = Study::parse(&text, Some(std::path::Path::new(path))).unwrap();
    println!(
        "{} layouts × {steps}² configurations = {} points, torque box ±2 N·m",
        study.networks.len(),
        study.points()
    );
    let threads = rayon::current_num_threads();
    let mut backends: Vec<Box<dyn Backend>> = vec![Box::new(CpuBackend { threads })];
    match GpuBackend::open() {
        Ok(g) => {
            println!("gpu adapter: {}", g.adapter());
            backends.push(Box::new(g));
        }
        Err(e) => println!("no GPU adapter ({e}); CPU only"),
    }
    let mut tops = Vec::new();
    let k = taut::rank::recheck::recheck_k(study.rank.as_ref().unwrap());
    let opts_in = |dir: &std::path::Path| RunOptions {
        out: dir.to_path_buf(),
        shard: None,
        resume: false,
        quiet: true,
        max_points: u64::MAX,
        threads: Some(threads),
    };
    let bounded_dir = tempfile::tempdir().unwrap();
    let t = Instant::now();
    let cpu = CpuBackend { threads };
    let (_, _, found) =
        taut::rank::search::run_bounded(&study, &cpu, &opts_in(bounded_dir.path()), None).unwrap();
    let bounded_s = t.elapsed().as_secs_f64();
    let st = &found.stats;
    println!(
        "{:40} total {bounded_s:8.2} s  {:.3e} of {:.3e} layout × point evaluations ({:.2} %), {} layouts evaluated at every point",
        "bounded search (cpu, exact top K)",
        st.evaluations as f64,
        st.exhaustive_evaluations as f64,
        100.0 * st.evaluations as f64 / st.exhaustive_evaluations as f64,
        st.refined
    );
    for b in &backends {
        let dir = tempfile::tempdir().unwrap();
        let opts = opts_in(dir.path());
        let t = Instant::now();
        let s = run_study(&study, b.as_ref(), &opts).unwrap();
        let spec = study.rank.as_ref().unwrap();
        let t_rank = Instant::now();
        let r = taut::rank::write_ranking(&study, spec, dir.path()).unwrap();
        let rank_s = t_rank.elapsed().as_secs_f64();
        let wall = t.elapsed().as_secs_f64();
        println!(
            "{:40} eval {:8.2} s  total {:8.2} s  {:.3e} points/s  ({} ok, {} slack, {} rank-deficient)",
            b.describe(),
            s.eval_seconds,
            wall,
            study.points() as f64 / s.eval_seconds,
            r.count(taut::rank::Status::Ok),
            r.count(taut::rank::Status::Slack),
            r.count(taut::rank::Status::RankDeficient)
        );
        println!(
            "{:40} ranking {rank_s:.2} s, {} layouts re-checked in f64",
            "", r.rechecked_f64
        );
        tops.push(r.rows[..k.min(r.rows.len())].to_vec());
        if tops.len() == 1 {
            let same = found.rows.len() == tops[0].len()
                && found.rows.iter().zip(&tops[0]).all(|(b, e)| {
                    let mut b = b.clone();
                    b.network = e.network; // a position in the result study
                    b == *e
                });
            println!(
                "{:40} exhaustive / bounded wall time = {:.1}×; bounded top {k} = exhaustive top {k}: {}",
                "",
                wall / bounded_s,
                if same { "yes" } else { "NO" }
            );
        }
    }
    large_coarse_pass();
    let names = |rows: &[taut::rank::Row]| {
        rows.iter()
            .take(5)
            .map(|r| study.networks[r.network].name().to_string())
            .collect::<Vec<_>>()
            .join(" | ")
    };
    println!("top 5 (cpu): {}", names(&tops[0]));
    if let Some(g) = tops.get(1) {
        println!("top 5 (gpu): {}", names(g));
        let order = tops[0].iter().map(|r| r.cell).eq(g.iter().map(|r| r.cell));
        println!(
            "top {k} orders agree: {}; values agree: {}",
            if order { "yes" } else { "NO" },
            if tops[0] == *g { "yes" } else { "NO" }
        );
    }
}

/// The bounded search of `codesign-arm-large` with and without the layout
/// kernel (module docs).
fn large_coarse_pass() {
    let path = std::path::Path::new("studies/codesign-arm-large.toml");
    let study = Study::load(path).unwrap();
    let spec = study.rank.as_ref().unwrap();
    let t = Instant::now();
    let kernel = taut::rank::search::search(&study, spec, true).unwrap();
    let kernel_s = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let own = taut::rank::search::search_per_layout(&study, spec, true).unwrap();
    let own_s = t.elapsed().as_secs_f64();
    let st = &kernel.stats;
    println!(
        "{:40} search {kernel_s:8.2} s with the layout kernel ({:.1} % of {:.3e} coarse evaluations), {own_s:8.2} s preparing each layout: {:.2}×; same top {}: {}",
        "codesign-arm-large (cpu)",
        100.0 * st.coarse_kernel as f64 / st.coarse_evaluations() as f64,
        st.coarse_evaluations() as f64,
        own_s / kernel_s,
        kernel.rows.len(),
        if kernel.rows == own.rows { "yes" } else { "NO" }
    );
}
