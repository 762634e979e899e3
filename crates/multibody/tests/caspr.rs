//! Checks on CASPR's own models, which are not in this repository:
//!
//! ```text
//! CASPR_MODELS=/path/to/CASPR/data/model_config/models \
//!     cargo test --test caspr -- --ignored --nocapture
//! ```
//!
//! Every model that loads gets its length Jacobian and gravity force
//! checked against central differences at q_initial and at random
//! configurations within its limits (infinite limits clamped to ±1).

mod common;

use common::{central, Rng};
use std::path::{Path, PathBuf};
use taut_multibody::Model;

fn find(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return;
    };
    for p in rd.filter_map(|e| e.ok().map(|e| e.path())) {
        if p.is_dir() {
            find(&p, out);
        } else if p.to_string_lossy().ends_with("_bodies.xml") {
            out.push(p);
        }
    }
}

#[test]
#[ignore = "needs CASPR's models: set CASPR_MODELS"]
fn caspr_models_derivatives() {
    let root = PathBuf::from(std::env::var("CASPR_MODELS").expect("set CASPR_MODELS"));
    let mut files = Vec::new();
    find(&root, &mut files);
    files.sort();
    assert!(!files.is_empty(), "no models under {}", root.display());
    let mut checked = 0;
    for f in &files {
        let Ok(m) = Model::from_caspr_bodies(f, None) else {
            continue;
        };
        let mut rng = Rng(7);
        let (lo, hi) = (m.q_min(), m.q_max());
        let mut configs = vec![m.q_initial()];
        for _ in 0..5 {
            configs.push(
                lo.iter()
                    .zip(&hi)
                    .map(|(&a, &b)| rng.range(a.max(-1.0), b.min(1.0).max(a.max(-1.0))))
                    .collect(),
            );
        }
        let mut worst: f64 = 0.0;
        for q in &configs {
            let ck = m.cable_kinematics(q);
            let g = m.gravity_force(q);
            for i in 0..m.num_q() {
                let fd = central(|x| m.cable_lengths(x).as_slice().to_vec(), q, i, 1e-6);
                for (c, d) in fd.iter().enumerate() {
                    let a = ck.jacobian[(c, i)];
                    worst = worst.max((a - d).abs() / a.abs().max(1.0));
                }
                let dv = central(|x| vec![m.potential_energy(x)], q, i, 1e-6)[0];
                worst = worst.max((g[i] + dv).abs() / g[i].abs().max(1.0));
            }
        }
        println!(
            "{:40} n_q {:3} m {:3} worst rel. diff {worst:.2e}",
            m.name,
            m.num_q(),
            m.num_cables()
        );
        assert!(worst < 1e-6, "{}: {worst}", m.name);
        checked += 1;
    }
    println!("{checked} models checked");
}
