//! S∞ per point: facet enumeration (MATH.md §4) against the Clarabel LP on the
//! same points, n = 1, 2, 4. Prints points/s and the speed-ups, measured in
//! this process: `cargo bench --bench saturation`.

use nalgebra::DMatrix;
use std::hint::black_box;
use taut::model::builtin;
use taut::saturation::Prepared;

#[path = "common/timing.rs"]
mod timing;
use timing::time_per_call;

fn main() {
    let cases: Vec<(&str, taut::model::Network, Vec<f64>)> = vec![
        (
            "n=1 single-link-tensegrity",
            builtin::by_name("single-link-tensegrity").unwrap(),
            vec![1.0],
        ),
        (
            "n=2 two-link-pulley",
            builtin::by_name("two-link-pulley").unwrap(),
            vec![0.3, 1.2],
        ),
        (
            "n=4 plant1",
            builtin::by_name("plant1").unwrap(),
            vec![0.357, 4.196, 3.493, 2.433],
        ),
    ];
    println!(
        "{:28} {:>14} {:>14} {:>14} {:>10} {:>10}",
        "case", "facets+prep/s", "facets/s", "LP/s", "prep÷LP", "facets÷LP"
    );
    for (name, net, q) in cases {
        let g: DMatrix<f64> = net.coupling(&q).unwrap();
        let fy = net.yields();
        let n = net.n();
        let taus: Vec<Vec<f64>> = (0..256)
            .map(|i| {
                (0..n)
                    .map(|k| ((i * 7 + k * 13) % 41) as f64 / 41.0 * 8.0 - 4.0)
                    .collect()
            })
            .collect();
        let p = Prepared::new(&g, &fy);
        let t_facets = time_per_call(200_000, |i| {
            black_box(p.s_inf(black_box(&taus[i % 256])).ok());
        });
        let t_prep = time_per_call(20_000, |i| {
            let p = Prepared::new(black_box(&g), &fy);
            black_box(p.s_inf(&taus[i % 256]).ok());
        });
        let t_lp = time_per_call(200, |i| {
            black_box(taut::lp::s_inf(&g, &fy, &taus[i % 256]));
        });
        println!(
            "{name:28} {:>14.3e} {:>14.3e} {:>14.3e} {:>9.0}× {:>9.0}×",
            1.0 / t_prep,
            1.0 / t_facets,
            1.0 / t_lp,
            t_lp / t_prep,
            t_lp / t_facets
        );
    }
}
