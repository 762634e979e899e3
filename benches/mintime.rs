//! Minimum-time solve (TOPP-RA, exact 2-variable LPs) on the Fig. 7 problem
//! (two-link pulley arm, 5 ≤ t ≤ 95 N, x = 4(s − 0.5)³, y = s + 0.25), for
//! N = 100 and 1000 grid intervals and both constraint sets, and a co-design
//! sweep of 1000 designs (link-2 length × pulley radius, N = 100 each, rayon
//! over designs). Prints milliseconds measured in this process:
//! `cargo bench --bench mintime`.

use std::hint::black_box;
use std::time::Instant;
use taut::model::builtin;
use taut::trajectory::{
    metric, solve, Config, Method, MinTimeError, Path, Problem, TensionBounds, FIG7_CURVE,
};

fn problem(a2: f64, r: f64) -> Result<Problem, MinTimeError> {
    let net = builtin::two_link_pulley(builtin::A, a2, r, 100.0);
    let path = Path::tip(&net, FIG7_CURVE, 1.0, None)?;
    let m = net.m();
    Problem::new(net, [0.0, 0.0], path, TensionBounds::uniform(m, 5.0, 95.0))
}

/// Median milliseconds of `reps` runs of `f`.
fn median_ms(reps: usize, mut f: impl FnMut()) -> f64 {
    f();
    let mut v: Vec<f64> = (0..reps)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    v.sort_by(f64::total_cmp);
    v[reps / 2]
}

fn main() {
    let p = problem(builtin::A, builtin::R).unwrap();
    println!("threads: {}", rayon::current_num_threads());
    for method in [Method::Lambda2, Method::LambdaFree] {
        for n in [100, 1000] {
            let cfg = Config {
                method,
                intervals: n,
                ..Config::default()
            };
            let ms = median_ms(21, || {
                black_box(solve(black_box(&p), &cfg).unwrap().total_time);
            });
            let t = solve(&p, &cfg).unwrap().total_time;
            println!(
                "solve {:12} N = {n:5}: {ms:8.3} ms   (T = {t:.6} s)",
                method.name()
            );
        }
    }
    let designs: Vec<(f64, f64)> = (0..40)
        .flat_map(|i| {
            (0..25).map(move |j| (0.7 + 0.3 * i as f64 / 39.0, 0.05 + 0.15 * j as f64 / 24.0))
        })
        .collect();
    assert_eq!(designs.len(), 1000);
    let cfg = Config {
        method: Method::Lambda2,
        intervals: 100,
        ..Config::default()
    };
    let mut times = Vec::new();
    let ms = median_ms(5, || {
        times = metric::min_times_with(&designs, &cfg, |&(a2, r)| problem(a2, r));
    });
    let order = metric::rank(&times);
    let best = designs[order[0]];
    println!(
        "sweep 1000 designs (path + IK + solve, N = 100, lambda2): {ms:8.1} ms   ({} feasible; fastest a2 = {:.3} m, r = {:.3} m, T = {:.6} s)",
        order.len(),
        best.0,
        best.1,
        times[order[0]].as_ref().unwrap()
    );
}
