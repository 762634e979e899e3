//! GPU vs CPU on the same studies in one process: points/s of the Fig. 3
//! study, of the Plant 1 workspace study and of the Plant 2 twist study
//! (tables from the host), the GPU time split into kernel dispatch,
//! upload+readback and the host's tables. `cargo bench --bench gpu [-- STEPS]`
//! (STEPS overrides the Fig. 3 grid, default 1024²).

use rayon::prelude::*;
use std::time::Instant;
use taut::engine::gpu::GpuBackend;
use taut::engine::{chunks, cpu, Backend};
use taut::study::Study;

fn load(path: &str, replace: &[(&str, String)]) -> Study {
    // plots are not part of the evaluation being timed
    let mut text = std::fs::read_to_string(path)
        .expect("run from the crate root")
        .split("[[plot]]")
        .next()
        .unwrap()
        .to_string();
    for (a, b) in replace {
        text = text.replace(a, b);
    }
    Study::parse(&text, Some(std::path::Path::new(path))).unwrap()
}

fn main() {
    let steps: usize = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(1024);
    let gpu = match GpuBackend::open() {
        Ok(g) => g,
        Err(e) => {
            println!("no GPU adapter ({e}); nothing to compare");
            return;
        }
    };
    println!("adapter: {}", gpu.adapter());
    // passes and reductions timed apart (one more wait per dispatch)
    gpu.split_timings(true);
    let studies = [
        (
            "fig3",
            load(
                "studies/paper-fig3.toml",
                &[
                    ("steps = 481", format!("steps = {steps}")),
                    ("steps = 321", format!("steps = {steps}")),
                ],
            ),
        ),
        ("fig3 reductions only", {
            let t = std::fs::read_to_string("studies/paper-fig3.toml")
                .unwrap()
                .split("[[plot]]")
                .next()
                .unwrap()
                .replace("steps = 481", &format!("steps = {steps}"))
                .replace("steps = 321", &format!("steps = {steps}"))
                .replace(
                    "metrics = [\"s_inf\", \"s_ls\"]",
                    "metrics = [\"s_inf\", \"s_ls\"]\nfields = []",
                );
            Study::parse(&t, Some(std::path::Path::new("studies/paper-fig3.toml"))).unwrap()
        }),
        (
            "plant1 workspace",
            load("studies/plant1-workspace.toml", &[]),
        ),
        // 3-D (n = 21, m = 24): the host computes the dual-facet tables
        ("plant2 twist", load("studies/plant2-twist.toml", &[])),
    ];
    let cpu_backend = cpu::CpuBackend {
        threads: rayon::current_num_threads(),
    };
    for (name, study) in &studies {
        let ch = chunks(study);
        let points = study.points() as f64;
        let t = Instant::now();
        ch.par_iter().for_each(|c| {
            std::hint::black_box(cpu_backend.eval_chunk(study, *c).unwrap());
        });
        let cpu_s = t.elapsed().as_secs_f64();
        // warm-up (kernel compile, buffers), then timed
        gpu.eval_chunk(study, ch[0]).unwrap();
        gpu.reset_timings();
        let t = Instant::now();
        for c in &ch {
            std::hint::black_box(gpu.eval_chunk(study, *c).unwrap());
        }
        let gpu_s = t.elapsed().as_secs_f64();
        let tm = gpu.timings();
        println!(
            "{name:22} {points:>10.0} points  cpu {:>10.3e}/s  gpu {:>10.3e}/s (total)  dispatch {:>10.3e}/s  (passes {:.3} s, reductions {:.3} s)  upload+readback {:.3} s  host {:.3} s  host tables {:.3} s ({} geometries)  ({} points on the host)  gpu÷cpu {:.2}  dispatch÷cpu {:.2}",
            points / cpu_s,
            points / gpu_s,
            points / tm.dispatch_seconds,
            tm.pass_seconds,
            tm.reduce_seconds,
            tm.transfer_seconds,
            tm.host_seconds,
            tm.table_seconds,
            tm.host_tables,
            tm.cpu_points,
            cpu_s / gpu_s,
            cpu_s / tm.dispatch_seconds
        );
    }
}
