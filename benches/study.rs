//! The Fig. 3 study at 4096² on the CPU backend: evaluation points/s (in
//! memory, S∞ and S₂ together, both networks), then the same run writing its
//! result files (timed apart), beside a per-point Clarabel LP on a sample of
//! the same points. `cargo bench --bench study [-- STEPS]`.

use rayon::prelude::*;
use std::time::Instant;
use taut::engine::{chunks, cpu};
use taut::study::Study;

fn main() {
    let steps: usize = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(4096);
    let text = std::fs::read_to_string("studies/paper-fig3.toml")
        .expect("run from the crate root")
        .split("[[plot]]")
        .next()
        .unwrap()
        .replace("steps = 481", &format!("steps = {steps}"))
        .replace("steps = 321", &format!("steps = {steps}"));
    let study = Study::parse(&text, Some(std::path::Path::new("studies/paper-fig3.toml"))).unwrap();
    let points = study.points();
    let threads = rayon::current_num_threads();
    println!(
        "Fig. 3 grid {steps}×{steps} × 2 networks = {points} points, {threads} threads, {} chunks",
        chunks(&study).len()
    );

    // 1. evaluation only, in memory
    let mut best = f64::INFINITY;
    for _ in 0..3 {
        let t = Instant::now();
        let n: usize = chunks(&study)
            .par_iter()
            .map(|c| cpu::eval_chunk(&study, *c).fields[0].len())
            .sum();
        assert_eq!(n as u64, points);
        best = best.min(t.elapsed().as_secs_f64());
    }
    let eval_rate = points as f64 / best;
    println!("evaluate (S∞ + S₂ + reductions): {best:.3} s, {eval_rate:.3e} points/s");

    // 2. the full run with files
    let dir = std::env::temp_dir().join(format!("taut-bench-{}", std::process::id()));
    let opts = taut::engine::run::RunOptions {
        out: dir.clone(),
        shard: None,
        resume: false,
        quiet: true,
        max_points: u64::MAX,
        threads: None,
    };
    let backend = cpu::CpuBackend { threads };
    let s = taut::engine::run::run_study(&study, &backend, &opts).unwrap();
    let m = s.manifest.unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    println!(
        "run with files: evaluate + chunk files {:.3} s, assemble + write fields {:.3} s ({} MiB of .npy)",
        m.eval_seconds,
        m.write_seconds,
        (m.fields.len() as u64 * points * 4) >> 20
    );

    // 3. the LP on a sample of the same points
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
        "Clarabel LP (S∞ only): {lp_rate:.3e} points/s; engine ÷ LP = {:.0}×",
        eval_rate / lp_rate
    );
}
