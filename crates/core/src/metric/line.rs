//! What a metric's f64 evaluation reads: one torque line of one geometry.

use crate::saturation::Prepared;

/// The torque box around a point's torque: `τ + center ± half`.
#[derive(Clone, Copy, Debug)]
pub struct BoxRef<'a> {
    pub center: &'a [f64],
    pub half: &'a [f64],
}

/// One torque line of one geometry, `τ_j = base + values_j · dir`, with
/// the lines every metric may read ([`super::Needs`]).
pub struct Line<'a> {
    /// The geometry's `G(q)`, prepared.
    pub p: &'a Prepared,
    pub base: &'a [f64],
    pub dir: &'a [f64],
    pub values: &'a [f64],
    /// `S∞` of each point (empty unless some evaluated metric needs it).
    pub s_inf: &'a [f64],
    /// `S₂` of each point (empty unless some evaluated metric needs it).
    pub s_ls: &'a [f64],
    /// The study's torque box (`None` when it has none).
    pub torque_box: Option<BoxRef<'a>>,
}

/// Coordinates held on the stack (more go to the heap, once per line).
const STACK_N: usize = 16;

impl Line<'_> {
    /// Points on the line.
    pub fn len(&self) -> usize {
        self.values.len()
    }

    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// `f(j, τ_j)` for each point, `τ_j[k] = base[k] + values[j]·dir[k]`.
    pub fn for_each_tau(&self, mut f: impl FnMut(usize, &[f64])) {
        let n = self.base.len();
        let mut stack = [0.0; STACK_N];
        let mut heap = Vec::new();
        let tau: &mut [f64] = if n <= STACK_N {
            &mut stack[..n]
        } else {
            heap.resize(n, 0.0);
            &mut heap
        };
        for (j, v) in self.values.iter().enumerate() {
            for ((t, b), d) in tau.iter_mut().zip(self.base).zip(self.dir) {
                *t = b + v * d;
            }
            f(j, tau);
        }
    }

    /// `f(j, τ_j + center, half)` for each point: the torque box around
    /// each point's torque. Panics without a box (the study refuses a box
    /// metric without one).
    pub fn for_each_box(&self, mut f: impl FnMut(usize, &[f64], &[f64])) {
        let b = self
            .torque_box
            .expect("validated: the metric needs a torque box");
        let n = self.base.len();
        let mut stack = [0.0; STACK_N];
        let mut heap = Vec::new();
        let center: &mut [f64] = if n <= STACK_N {
            &mut stack[..n]
        } else {
            heap.resize(n, 0.0);
            &mut heap
        };
        self.for_each_tau(|j, tau| {
            for ((o, t), c) in center.iter_mut().zip(tau).zip(b.center) {
                *o = t + c;
            }
            f(j, center, b.half);
        });
    }
}
