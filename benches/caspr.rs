//! The wrench-feasible workspace of a 6-DoF, 8-cable CDPR
//! (`studies/models/cdpr8`) under gravity with a 64-vertex wrench box
//! (`cargo bench --bench caspr [-- POSES_PER_SIDE]`, default 100: 10⁶
//! poses), CPU backend in memory, against a Clarabel baseline in the same
//! process: per pose, the worst case over the box by 64 LPs (the form a
//! LP-based tool evaluates it in). Prints poses/s for both and their ratio;
//! best of 3 (all 3 printed; this machine's timings vary ~2×).

use rayon::prelude::*;
use std::time::Instant;
use taut::engine::{chunks, cpu};
use taut::study::Study;

fn study(side: usize) -> Study {
    let text = format!(
        r#"
title = "cdpr8 wrench-feasible workspace (bench)"
network = "studies/models/cdpr8"
gravity = [0.0, 0.0, -9.81]
metrics = ["worst_case"]
fields = []
q = [0.0, 0.0, 1.25, 0.0, 0.0, 0.0]
[torque_box]
lo = [-40.0, -40.0, -40.0, -4.0, -4.0, -4.0]
hi = [40.0, 40.0, 40.0, 4.0, 4.0, 4.0]
[[axes]]
name = "x"
bind = "q.0"
range = [-1.9, 1.9]
steps = {side}
unit = "m"
[[axes]]
name = "y"
bind = "q.1"
range = [-1.4, 1.4]
steps = {side}
unit = "m"
[[axes]]
name = "z"
bind = "q.2"
range = [0.2, 2.3]
steps = {side}
unit = "m"
[[reduce]]
metric = "worst_case"
over = ["x", "y", "z"]
ops = ["feasible_fraction", "max", "min"]
"#
    );
    Study::parse(&text, Some(std::path::Path::new("."))).expect("the bench study parses")
}

fn best_of_3(mut f: impl FnMut() -> f64) -> (f64, Vec<f64>) {
    let v: Vec<f64> = (0..3).map(|_| f()).collect();
    (v.iter().copied().fold(f64::INFINITY, f64::min), v)
}

fn main() {
    let side: usize = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(100);
    let s = study(side);
    let poses = s.points();
    let threads = rayon::current_num_threads();
    let (t, all) = best_of_3(|| {
        let t = Instant::now();
        let n: usize = chunks(&s)
            .par_iter()
            .map(|c| {
                std::hint::black_box(cpu::eval_chunk(&s, *c))
                    .reductions
                    .len()
            })
            .sum();
        std::hint::black_box(n);
        t.elapsed().as_secs_f64()
    });
    let engine_rate = poses as f64 / t;
    println!(
        "taut CPU engine ({threads} threads): {poses} poses, worst case over 64 vertices under gravity: {t:.2} s ({engine_rate:.3e} poses/s); runs {}",
        all.iter().map(|x| format!("{x:.2}")).collect::<Vec<_>>().join(", ")
    );
    // Clarabel: the LP S∞ at each of the 64 vertices, for a sample of poses
    // spread over the grid (the same G, force ranges and torques).
    let sample: Vec<u64> = (0..40).map(|i| i * (poses / 40)).collect();
    let (tl, lall) = best_of_3(|| {
        let t = Instant::now();
        sample.par_iter().for_each(|&flat| {
            let Ok(p) = taut::engine::point::point_inputs(&s, flat) else {
                return;
            };
            let b = s.torque_box.as_ref().unwrap();
            let mut worst = 0.0f64;
            for v in 0..64usize {
                let tau: Vec<f64> = (0..6)
                    .map(|k| {
                        p.tau[k]
                            + b.center[k]
                            + if v >> k & 1 == 1 {
                                b.half[k]
                            } else {
                                -b.half[k]
                            }
                    })
                    .collect();
                if let taut::lp::LpOutcome::Solved { s_inf, .. } =
                    taut::lp::s_inf_range(&p.g, &p.f_min, &p.f_max, &tau)
                {
                    worst = worst.max(s_inf);
                }
            }
            std::hint::black_box(worst);
        });
        t.elapsed().as_secs_f64()
    });
    let lp_rate = sample.len() as f64 / tl;
    println!(
        "Clarabel LP baseline ({threads} threads): {} poses × 64 LPs: {tl:.3} s ({lp_rate:.3e} poses/s, {:.1} ms per pose); runs {}",
        sample.len(),
        1e3 * threads as f64 / lp_rate,
        lall.iter().map(|x| format!("{x:.3}")).collect::<Vec<_>>().join(", ")
    );
    println!(
        "ratio: the engine evaluates {:.0}× as many poses per second as the LP baseline",
        engine_rate / lp_rate
    );
}
