//! The main job, measured as a user runs it, against the machine's limits,
//! in one process (`cargo bench --bench study [-- STEPS]`, default 4096):
//!
//! Fig. 3 at STEPS² × 2 networks (S∞ and S₂ as float32 `.npy`, CPU backend):
//! - (a) in-memory evaluation (every chunk evaluated, fields and reduction
//!   partials built, nothing written): points/s;
//! - (b) the full `taut run` path (`run_study`: field files written in place,
//!   journal, syncs, reductions, manifest): seconds and peak resident memory;
//! - (c) a write roofline: the same number of bytes written to a file in the
//!   same directory by a plain loop of 1 MiB `write`s, then one `fsync`
//!   (the durability (b) gives its files);
//!
//! and prints (a) and (b) as fractions of (c). Then the Plant 1 workspace
//! study (worst case and α* over a 16-vertex box): geometries/s in memory
//! and end to end. Each measurement is the best of 3 (this machine's timings
//! vary ~2× run to run; all 3 are printed).

use rayon::prelude::*;
use std::io::Write;
use std::time::Instant;
use taut::engine::{chunks, cpu};
use taut::run::{run_study, RunOptions};
use taut::study::Study;

/// Peak resident set since the last reset, in MiB (Linux; 0 elsewhere).
fn peak_rss_mib() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1).map(str::to_string))
        })
        .and_then(|kb| kb.parse::<f64>().ok())
        .map_or(0.0, |kb| kb / 1024.0)
}

/// Resets the peak resident set to the current one (Linux ≥ 4.0).
fn reset_peak_rss() {
    let _ = std::fs::write("/proc/self/clear_refs", "5");
}

fn best_of_3(mut f: impl FnMut() -> f64) -> (f64, Vec<f64>) {
    let v: Vec<f64> = (0..3).map(|_| f()).collect();
    (v.iter().copied().fold(f64::INFINITY, f64::min), v)
}

fn show(v: &[f64]) -> String {
    v.iter()
        .map(|t| format!("{t:.3}"))
        .collect::<Vec<_>>()
        .join(", ")
}

fn in_memory(study: &Study) -> f64 {
    let t = Instant::now();
    let n: usize = chunks(study)
        .par_iter()
        .map(|c| {
            std::hint::black_box(cpu::eval_chunk(study, *c))
                .fields
                .len()
        })
        .sum();
    std::hint::black_box(n);
    t.elapsed().as_secs_f64()
}

/// (b): one `run_study` into a fresh directory; seconds and peak RSS (MiB).
fn full_run(study: &Study, dir: &std::path::Path) -> (f64, f64) {
    let _ = std::fs::remove_dir_all(dir);
    let opts = RunOptions {
        out: dir.to_path_buf(),
        shard: None,
        resume: false,
        quiet: true,
        max_points: u64::MAX,
        threads: None,
    };
    let backend = cpu::CpuBackend {
        threads: rayon::current_num_threads(),
    };
    reset_peak_rss();
    let t = Instant::now();
    let s = run_study(study, &backend, &opts).unwrap();
    let secs = t.elapsed().as_secs_f64();
    assert!(s.complete);
    (secs, peak_rss_mib())
}

/// (c): `bytes` written to a new file in `dir` by 1 MiB writes, then fsync.
fn roofline(dir: &std::path::Path, bytes: u64) -> f64 {
    std::fs::create_dir_all(dir).unwrap();
    let path = dir.join("roofline.bin");
    let block = vec![0x3fu8; 1 << 20];
    let t = Instant::now();
    let mut f = std::fs::File::create(&path).unwrap();
    let mut left = bytes;
    while left > 0 {
        let n = left.min(block.len() as u64) as usize;
        f.write_all(&block[..n]).unwrap();
        left -= n as u64;
    }
    f.sync_data().unwrap();
    let secs = t.elapsed().as_secs_f64();
    drop(f);
    let _ = std::fs::remove_file(&path);
    secs
}

fn study_from(path: &str, edit: impl Fn(String) -> String) -> Study {
    let text = edit(
        std::fs::read_to_string(path)
            .expect("run from the crate root")
            .split("[[plot]]")
            .next()
            .unwrap()
            .to_string(),
    );
    Study::parse(&text, Some(std::path::Path::new(path))).unwrap()
}

fn main() {
    let steps: usize = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(4096);
    let threads = rayon::current_num_threads();
    // In the target directory: the same file system as a user's --out.
    let base = std::path::Path::new("target").join(format!("bench-study-{}", std::process::id()));

    let study = study_from("studies/paper-fig3.toml", |t| {
        t.replace("steps = 481", &format!("steps = {steps}"))
            .replace("steps = 321", &format!("steps = {steps}"))
    });
    let points = study.points();
    let bytes = points * 4 * study.fields.len() as u64;
    println!(
        "Fig. 3 grid {steps}×{steps} × 2 networks = {points} points, {threads} threads, {} chunks, {} MiB of .npy",
        chunks(&study).len(),
        bytes >> 20
    );
    let (a, av) = best_of_3(|| in_memory(&study));
    let mut rss = 0.0f64;
    let (b, bv) = best_of_3(|| {
        let (s, r) = full_run(&study, &base.join("fig3"));
        rss = rss.max(r);
        s
    });
    let (c, cv) = best_of_3(|| roofline(&base, bytes));
    println!(
        "(a) in memory:        {a:.3} s ({}), {:.3e} points/s",
        show(&av),
        points as f64 / a
    );
    println!(
        "(b) taut run path:    {b:.3} s ({}), {:.3e} points/s, peak RSS {rss:.0} MiB",
        show(&bv),
        points as f64 / b
    );
    println!(
        "(c) write roofline:   {c:.3} s ({}), {:.0} MiB/s",
        show(&cv),
        bytes as f64 / c / (1u64 << 20) as f64
    );
    println!(
        "(a)/(c) = {:.0} %   (b)/(c) = {:.0} % of the roofline's speed (time (c) ÷ time (b))",
        100.0 * c / a,
        100.0 * c / b
    );

    let p1 = study_from("studies/plant1-workspace.toml", |t| t);
    let geos = p1.points();
    let (pa, pav) = best_of_3(|| in_memory(&p1));
    let (pb, pbv) = best_of_3(|| full_run(&p1, &base.join("plant1")).0);
    println!("Plant 1 workspace: {geos} geometries, worst case + α* over 16 box vertices");
    println!(
        "(a) in memory:        {pa:.3} s ({}), {:.3e} geometries/s",
        show(&pav),
        geos as f64 / pa
    );
    println!(
        "(b) taut run path:    {pb:.3} s ({}), {:.3e} geometries/s",
        show(&pbv),
        geos as f64 / pb
    );

    // The LP on a sample of the Fig. 3 points: what the engine replaces.
    let nets = &study.networks;
    let sample = 200;
    let t = Instant::now();
    for i in 0..sample {
        let net = &nets[i % 2];
        let th = (30.0 + 120.0 * (i as f64 / sample as f64)).to_radians();
        let tau = -40.0 + 80.0 * ((i * 37) % sample) as f64 / sample as f64;
        let g = net.coupling(&[th]).unwrap();
        std::hint::black_box(taut::lp::s_inf(&g, &net.yields(), &[tau]));
    }
    let lp_rate = sample as f64 / t.elapsed().as_secs_f64();
    println!(
        "Clarabel LP (S∞ only): {lp_rate:.3e} points/s; engine in memory ÷ LP = {:.0}×",
        points as f64 / a / lp_rate
    );
    let _ = std::fs::remove_dir_all(&base);
}
