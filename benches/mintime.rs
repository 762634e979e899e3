//! Minimum-time solve (TOPP-RA, exact 2-variable LPs) on the Fig. 7 problem
//! (two-link pulley arm, 5 ≤ t ≤ 95 N, x = 4(s − 0.5)³, y = s + 0.25), for
//! N = 100 and 1000 grid intervals and both constraint sets, and a co-design
//! sweep of 1000 designs (link-2 length × pulley radius, N = 100 each, rayon
//! over designs); the cost of a whole `taut mintime` run (study file to
//! files, no plots) split into the solve, the replay and the fixed cost
//! (parse, set-up, files); and the smooth (rate-limited) solve. Prints
//! milliseconds measured in this process, each the median of repeated runs
//! with the spread (min–max): `cargo bench --bench mintime`.

use std::hint::black_box;
use std::time::Instant;
use taut::model::builtin;
use taut::trajectory::replay::replay;
use taut::trajectory::smooth::{self, SmoothConfig};
use taut::trajectory::{
    metric, output, solve, study, Config, Method, MinTimeError, Path, Problem, TensionBounds,
    FIG7_CURVE,
};

fn problem(a2: f64, r: f64) -> Result<Problem, MinTimeError> {
    let net = builtin::two_link_pulley(builtin::A, a2, r, 100.0);
    let path = Path::tip(&net, FIG7_CURVE, 1.0, None)?;
    let m = net.m();
    Problem::new(net, [0.0, 0.0], path, TensionBounds::uniform(m, 5.0, 95.0))
}

/// Median milliseconds of `reps` runs of `f`.
fn median_ms(reps: usize, f: impl FnMut()) -> f64 {
    spread_ms(reps, f).1
}

/// `(min, median, max)` milliseconds of `reps` runs of `f` (after one warm-up).
fn spread_ms(reps: usize, mut f: impl FnMut()) -> (f64, f64, f64) {
    f();
    let mut v: Vec<f64> = (0..reps)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    v.sort_by(f64::total_cmp);
    (v[0], v[reps / 2], v[reps - 1])
}

fn show(what: &str, (lo, med, hi): (f64, f64, f64)) {
    println!("{what:58} {med:9.3} ms  (min {lo:.3}, max {hi:.3})");
}

/// The whole command's cost apart, on `studies/paper-fig7.toml` at N = 1000
/// (both methods, as the study asks), and the smooth solve.
fn command_costs() {
    let path = std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/studies/paper-fig7.toml"
    ));
    let st = study::load(path).unwrap();
    let p = st.problem(&st.net).unwrap();
    let dir = std::env::temp_dir().join(format!("taut-bench-mintime-{}", std::process::id()));
    let reps = 11;
    let whole = spread_ms(reps, || {
        let st = study::load(path).unwrap();
        black_box(output::run(&st, &dir, Some(1000), false).unwrap());
    });
    let cfgs: Vec<Config> = st
        .methods
        .iter()
        .map(|&method| Config {
            method,
            intervals: 1000,
            ..st.config
        })
        .collect();
    let solve_t = spread_ms(reps, || {
        for c in &cfgs {
            black_box(solve(&p, c).unwrap());
        }
    });
    let sols: Vec<_> = cfgs.iter().map(|c| solve(&p, c).unwrap()).collect();
    let replay_t = spread_ms(reps, || {
        for s in &sols {
            black_box(replay(&p, s, output::REPLAY_SUBSTEPS).unwrap());
        }
    });
    for k in [1, 2, 4, 8] {
        let r = replay(&p, &sols[0], k).unwrap();
        let t = spread_ms(reps, || {
            black_box(replay(&p, &sols[0], k).unwrap());
        });
        show(
            &format!(
                "replay lambda2 {k} RK4 steps per grid step (tip error {:.3e} m)",
                r.tip_error_max
            ),
            t,
        );
    }
    show(
        "taut mintime paper-fig7 N = 1000 (no plots), whole run",
        whole,
    );
    show("  of which: solve (both methods)", solve_t);
    show("  of which: replay (both methods)", replay_t);
    println!(
        "  the command solves and replays the methods on parallel cores, so it can take less than solve + replay in a row"
    );
    println!(
        "  whole − solve − replay = {:.3} ms; whole / solve = {:.2} (medians), {:.2} (minima), {:.2} (maxima)",
        whole.1 - solve_t.1 - replay_t.1,
        whole.1 / solve_t.1,
        whole.0 / solve_t.0,
        whole.2 / solve_t.2
    );
    let _ = std::fs::remove_dir_all(&dir);
    for n in [50, 100] {
        let c = SmoothConfig {
            intervals: n,
            ..SmoothConfig::default()
        };
        let t = spread_ms(3, || {
            black_box(smooth::solve(&p, &c, &[1000.0; 4], None).unwrap());
        });
        show(&format!("smooth solve lambda2 R = 1000 N/s, N = {n}"), t);
    }
}

fn main() {
    let p = problem(builtin::A, builtin::R).unwrap();
    println!("threads: {}", rayon::current_num_threads());
    command_costs();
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
