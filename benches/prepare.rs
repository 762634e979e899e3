//! Geometry preparation per grid point (`G(q)` → [`Prepared`]): the small
//! stack path against the general nalgebra path on the same configurations,
//! for Plant 1 (n = 4, m = 6) and a two-link layout (n = 2, m = 6).
//! `cargo bench --bench prepare`.

use std::hint::black_box;
use taut::model::{builtin, Network};
use taut::saturation::Prepared;

#[path = "common/timing.rs"]
mod timing;
use timing::time_per_call;

fn main() {
    let two_link = {
        let text = std::fs::read_to_string("studies/codesign-two-link-layouts.toml")
            .expect("run from the crate root");
        let study = taut::study::Study::parse(
            &text,
            Some(std::path::Path::new(
                "studies/codesign-two-link-layouts.toml",
            )),
        )
        .unwrap();
        study.networks[0].planar().unwrap().clone()
    };
    let cases: Vec<(&str, Network, Vec<f64>, f64)> = vec![
        (
            "n=4 m=6 plant1",
            builtin::by_name("plant1").unwrap(),
            vec![0.357, 4.196, 3.493, 2.433],
            0.26,
        ),
        ("n=2 m=6 two-link layout", two_link, vec![1.6, 1.6], 0.5),
    ];
    println!(
        "{:26} {:>12} {:>12} {:>12} {:>12}",
        "case", "G ns", "small ns", "general ns", "G+small ns"
    );
    for (name, net, q0, span) in cases {
        let n = net.n();
        let m = net.m();
        let fy = net.yields();
        let qs: Vec<Vec<f64>> = (0..1024)
            .map(|i| {
                (0..n)
                    .map(|k| q0[k] + span * (((i * 37 + k * 101) % 97) as f64 / 97.0 - 0.5))
                    .collect()
            })
            .collect();
        let gs: Vec<nalgebra::DMatrix<f64>> = qs.iter().map(|q| net.coupling(q).unwrap()).collect();
        let mut buf = vec![0.0; n * m];
        let t_g = time_per_call(100_000, |i| {
            net.coupling_into(black_box(&qs[i % 1024]), &mut buf)
                .unwrap();
            black_box(&buf);
        });
        let t_small = time_per_call(100_000, |i| {
            black_box(Prepared::from_col_major(gs[i % 1024].as_slice(), n, m, &fy));
        });
        let t_general = time_per_call(20_000, |i| {
            black_box(Prepared::new_general(&gs[i % 1024], &fy));
        });
        let t_both = time_per_call(100_000, |i| {
            net.coupling_into(black_box(&qs[i % 1024]), &mut buf)
                .unwrap();
            black_box(Prepared::from_col_major(&buf, n, m, &fy));
        });
        println!(
            "{name:26} {:>12.0} {:>12.0} {:>12.0} {:>12.0}",
            t_g * 1e9,
            t_small * 1e9,
            t_general * 1e9,
            t_both * 1e9
        );
    }
}
