//! `ls_spread`: how unevenly the least-squares tensions load the tendons,
//! `max_i t₂,i/f_y,i − min_i t₂,i/f_y,i` — half the spread of
//! `D t₂ − e` (MATH.md §3), so 0 when every tendon carries the same share
//! of its yield and at most 1 while `S₂ ≤ 1`.
//!
//! Added as the registry's worked example (docs/ARCHITECTURE.md, "Adding a
//! metric"): this file, `shaders/metrics/ls_spread.wgsl` and the test below
//! are all it took.

use super::{FeasibleRule, Line, MetricDef, Needs, Ref, RefPoint, Shown};

pub struct LsSpread;

impl MetricDef for LsSpread {
    fn name(&self) -> &'static str {
        "ls_spread"
    }
    fn summary(&self) -> &'static str {
        "spread of the least-squares tensions, `max − min` of `t₂,i / f_y,i`"
    }
    fn shown(&self) -> Shown {
        Shown::percent("spread of t₂/f_y")
    }
    fn feasible_rule(&self) -> FeasibleRule {
        FeasibleRule::Never
    }
    fn needs(&self) -> Needs {
        Needs {
            ls_rows: true,
            ..Needs::default()
        }
    }
    /// `D t₂ − e = ls_offset + ls_matrix·τ` per tendon; half its max − min.
    fn eval_line(&self, line: &Line, out: &mut [f64]) {
        let p = line.p;
        let n = p.n;
        line.for_each_tau(|j, tau| {
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for i in 0..p.m {
                let row = &p.ls_matrix[i * n..(i + 1) * n];
                let r = p.ls_offset[i] + row.iter().zip(tau).map(|(a, b)| a * b).sum::<f64>();
                lo = lo.min(r);
                hi = hi.max(r);
            }
            out[j] = 0.5 * (hi - lo);
        });
    }
    fn reference(&self, point: &RefPoint) -> Ref {
        point.with_ls(|t2, _| {
            let shares = t2.iter().zip(point.fy.iter()).map(|(t, f)| t / f);
            let hi = shares.clone().fold(f64::NEG_INFINITY, f64::max);
            let lo = shares.fold(f64::INFINITY, f64::min);
            hi - lo
        })
    }
    fn reference_method(&self, _nverts: usize) -> String {
        "max − min of t₂,i/f_y,i, t₂ = t_d + G⁺(τ − G t_d) with the QR G⁺, f64".into()
    }
    fn wgsl(&self) -> Option<&'static str> {
        Some(include_str!("../../../../shaders/metrics/ls_spread.wgsl"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metric::Metric;
    use crate::saturation::Prepared;
    use nalgebra::DMatrix;

    /// On random networks (wide, square, rank-deficient) the line
    /// evaluation equals the independent QR reference at every torque, and
    /// the spread is 0 for equal shares.
    #[test]
    fn ls_spread_equals_the_independent_reference() {
        let mut rnd = crate::util::test_rng(29u64);
        for trial in 0..300 {
            let n = 1 + trial % 4;
            let m = n + trial % 5;
            let rank_deficient = trial % 7 == 0 && n > 1;
            let mut g = DMatrix::from_fn(n, m, |_, _| rnd());
            if rank_deficient {
                let r0 = g.row(0).into_owned();
                g.row_mut(n - 1).copy_from(&(r0 * 2.0));
            }
            let fy: Vec<f64> = (0..m).map(|_| 50.0 + 100.0 * rnd().abs()).collect();
            let p = Prepared::new(&g, &fy);
            // a torque in range(G): G t for a random t
            let t = nalgebra::DVector::from_fn(m, |_, _| 40.0 * rnd());
            let base: Vec<f64> = (&g * &t).iter().copied().collect();
            let dir = vec![0.0; n];
            let values = [0.0];
            let line = Line {
                p: &p,
                base: &base,
                dir: &dir,
                values: &values,
                s_inf: &[],
                s_ls: &[],
                torque_box: None,
            };
            let mut out = [f64::NAN];
            Metric::LS_SPREAD.def().eval_line(&line, &mut out);
            let rp = RefPoint::new(&g, &fy, &base, None);
            let Ref::Value(want) = Metric::LS_SPREAD.def().reference(&rp) else {
                panic!("trial {trial}: no reference");
            };
            assert!(
                (out[0] - want).abs() <= 1e-9 * want.abs().max(1.0),
                "trial {trial}: {} vs {want}",
                out[0]
            );
            assert!(out[0] >= 0.0);
        }
        // equal shares: one tendon pair pulling against itself, t_d only
        let g = DMatrix::from_row_slice(1, 2, &[1.0, -1.0]);
        let p = Prepared::new(&g, &[80.0, 80.0]);
        let line = Line {
            p: &p,
            base: &[0.0],
            dir: &[0.0],
            values: &[0.0],
            s_inf: &[],
            s_ls: &[],
            torque_box: None,
        };
        let mut out = [f64::NAN];
        LsSpread.eval_line(&line, &mut out);
        assert!(out[0].abs() < 1e-15, "{}", out[0]);
    }
}
