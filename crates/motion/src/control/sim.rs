//! Closed-loop simulation: the plant under the control law, integrated by
//! classical RK4 with a fixed step or by Dormand–Prince 5(4) with an adaptive
//! step, and the report of MATH.md §9.
//!
//! The state is `(q, q̇)`; the law is evaluated at every stage (a continuous
//! controller, so the fixed-step error is RK4's `O(h⁴)` while the law is
//! smooth). The log holds one sample per fixed step (at its start), or per
//! `output_step` for the adaptive integrator, plus the final state; clips,
//! saturation events, `S` and the terms of the gain condition (5) are taken
//! at the samples. A saturation event is a maximal run of samples with at
//! least one clipped tendon; its duration runs from its first sample to the
//! sample after its last.

use super::{diagnose, Controller, LawError, Plant, RefPoint, Reference};
use crate::trajectory::PathError;
use nalgebra::DVector;

/// Which integrator.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
#[serde(rename_all = "kebab-case", tag = "kind")]
pub enum Integrator {
    /// Classical RK4 with step `step` (s).
    Rk4 { step: f64 },
    /// Dormand–Prince 5(4): local error per step ≤ `atol + rtol·|x|` (max norm);
    /// samples every `output_step` (s).
    Adaptive {
        rtol: f64,
        atol: f64,
        output_step: f64,
        max_step: f64,
    },
}

/// Simulation settings.
#[derive(Clone, Debug, PartialEq)]
pub struct SimConfig {
    pub integrator: Integrator,
    /// Simulated time after the reference comes to rest (s).
    pub hold: f64,
    /// `q(0) − q_d(0)` (rad).
    pub initial_error: Vec<f64>,
}

#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SimError {
    #[error("reference: {0}")]
    Reference(#[from] PathError),
    #[error("at t = {t:.6} s: {source}")]
    Law { t: f64, source: LawError },
    #[error("at t = {t:.6} s the mass matrix is singular (a bar with no mass and no inertia)")]
    Singular { t: f64 },
    #[error("the simulation diverged at t = {t:.6} s (non-finite state)")]
    Diverged { t: f64 },
    #[error("the adaptive step fell below {h:.3e} s at t = {t:.6} s; loosen rtol/atol, use a boundary layer instead of sgn, or use the fixed-step rk4")]
    StepTooSmall { t: f64, h: f64 },
    #[error("{0}")]
    Invalid(String),
}

/// One logged sample.
#[derive(Clone, Debug)]
pub struct Sample {
    pub time: f64,
    pub q: Vec<f64>,
    pub qdot: Vec<f64>,
    pub q_ref: Vec<f64>,
    pub z: Vec<f64>,
    pub r: Vec<f64>,
    pub tau: Vec<f64>,
    pub t_cmd: Vec<f64>,
    pub t_applied: Vec<f64>,
    pub clipped: Vec<bool>,
    pub s_cmd: f64,
    pub lambda: Vec<f64>,
    pub d_w: Vec<f64>,
    pub d_t: Vec<f64>,
    /// `‖E‖∞ = ‖I − G Ĝ⁺‖∞`.
    pub e_norm: f64,
    /// `‖G(t_a − t)‖∞`.
    pub clip_torque: f64,
    pub out_of_range: bool,
}

impl Sample {
    pub fn z_norm(&self) -> f64 {
        self.z.iter().map(|v| v.abs()).fold(0.0, f64::max)
    }
    pub fn dt_norm(&self) -> f64 {
        self.d_t.iter().map(|v| v.abs()).fold(0.0, f64::max)
    }
    /// `‖d_t‖∞ / (1 − ‖E‖∞)` at this sample (∞ when `‖E‖∞ ≥ 1`).
    pub fn kd_required(&self) -> f64 {
        if self.e_norm < 1.0 {
            self.dt_norm() / (1.0 - self.e_norm)
        } else {
            f64::INFINITY
        }
    }
}

/// Rounding allowance of the gain condition, relative to the torque scale.
pub const CONDITION_ATOL: f64 = 1e-10;

/// A maximal run of clipped samples.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Event {
    pub start: f64,
    pub end: f64,
    pub duration: f64,
    /// Tendon indices clipped at some sample of the event.
    pub tendons: Vec<usize>,
    /// Largest `S(t_cmd)` in the event.
    pub s_max: f64,
}

/// What a run reports (MATH.md §9, the "Report").
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Summary {
    pub samples: usize,
    pub duration: f64,
    pub reference_duration: f64,
    /// `max_t ‖z‖∞`, `‖z(T)‖∞`, RMS of `‖z‖₂` over the samples (rad).
    pub z_max: f64,
    pub z_end: f64,
    pub z_rms: f64,
    /// `‖r(T)‖∞` (rad/s).
    pub r_end: f64,
    /// Largest `S(t_cmd)`.
    pub s_max: f64,
    /// Samples with at least one clipped tendon, and (sample, tendon) clips.
    pub clipped_samples: usize,
    pub clips: usize,
    pub clips_per_tendon: Vec<usize>,
    pub events: Vec<Event>,
    pub saturated_time: f64,
    /// `max ‖G(t_a − t)‖∞` (N·m): what clipping took from the commanded torque.
    pub clip_torque_max: f64,
    /// Samples where `τ_c ∉ range(Ĝ)`.
    pub out_of_range_samples: usize,
    /// Gain condition (5) along the run: `ḡ = max ‖E‖∞`, `max ‖d_t‖∞`,
    /// `k_required = max‖d_t‖∞ / (1 − ḡ)` (None when `ḡ ≥ 1`: no gain works);
    /// `condition_holds` allows [`CONDITION_ATOL`]` · (1 + max‖τ‖∞)` for the
    /// rounding of `d_t` (with an exact model `d_t` is rounding noise, not 0).
    pub g_bar: f64,
    pub dt_max: f64,
    pub dw_bound: f64,
    pub k_d: f64,
    pub k_required: Option<f64>,
    pub condition_holds: bool,
    /// Integrator work.
    pub steps: usize,
    pub rejected_steps: usize,
    pub rhs_evaluations: usize,
}

/// A finished run.
#[derive(Clone, Debug)]
pub struct Simulation {
    pub samples: Vec<Sample>,
    pub summary: Summary,
}

struct Loop<'a> {
    plant: &'a Plant,
    ctl: &'a Controller,
    reference: &'a Reference,
    n: usize,
    evals: usize,
}

impl Loop<'_> {
    fn reference_at(&self, t: f64) -> Result<RefPoint, SimError> {
        Ok(self.reference.eval(t)?)
    }

    /// `ẋ = (q̇, q̈)` of the closed loop.
    fn rhs(&mut self, t: f64, x: &[f64]) -> Result<Vec<f64>, SimError> {
        self.evals += 1;
        let n = self.n;
        let (q, qd) = x.split_at(n);
        let rp = self.reference_at(t)?;
        let cmd = self
            .ctl
            .command(q, qd, &rp)
            .map_err(|source| SimError::Law { t, source })?;
        let g = self.plant.coupling(q).map_err(|e| SimError::Law {
            t,
            source: e.into(),
        })?;
        let d_w = self.plant.disturbance.eval(t, &cmd.r);
        let tau =
            &g * DVector::from_column_slice(&cmd.t_applied) - DVector::from_column_slice(&d_w);
        let acc = self
            .plant
            .dynamics
            .acceleration(q, qd, tau.as_slice())
            .ok_or(SimError::Singular { t })?;
        let mut out = qd.to_vec();
        out.extend(acc.iter());
        Ok(out)
    }

    fn sample(&self, t: f64, x: &[f64]) -> Result<Sample, SimError> {
        let n = self.n;
        let (q, qd) = x.split_at(n);
        let rp = self.reference_at(t)?;
        let law = |source| SimError::Law { t, source };
        let cmd = self.ctl.command(q, qd, &rp).map_err(law)?;
        let d = diagnose(self.plant, self.ctl, t, q, qd, &rp, &cmd).map_err(law)?;
        Ok(Sample {
            time: t,
            q: q.to_vec(),
            qdot: qd.to_vec(),
            q_ref: rp.q,
            z: cmd.z,
            r: cmd.r,
            tau: cmd.tau,
            t_cmd: cmd.t_cmd,
            t_applied: cmd.t_applied,
            clipped: cmd.clipped,
            s_cmd: cmd.s_cmd,
            lambda: cmd.lambda,
            d_w: d.d_w,
            d_t: d.d_t,
            e_norm: d.e_norm,
            clip_torque: d.clip_torque.iter().map(|v| v.abs()).fold(0.0, f64::max),
            out_of_range: cmd.out_of_range,
        })
    }
}

fn axpy(x: &[f64], terms: &[(f64, &[f64])]) -> Vec<f64> {
    let mut out = x.to_vec();
    for (c, k) in terms {
        for (o, v) in out.iter_mut().zip(k.iter()) {
            *o += c * v;
        }
    }
    out
}

fn finite(x: &[f64], t: f64) -> Result<(), SimError> {
    if x.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(SimError::Diverged { t })
    }
}

fn rk4(lp: &mut Loop, t: f64, x: &[f64], h: f64) -> Result<Vec<f64>, SimError> {
    let k1 = lp.rhs(t, x)?;
    let k2 = lp.rhs(t + h / 2.0, &axpy(x, &[(h / 2.0, &k1)]))?;
    let k3 = lp.rhs(t + h / 2.0, &axpy(x, &[(h / 2.0, &k2)]))?;
    let k4 = lp.rhs(t + h, &axpy(x, &[(h, &k3)]))?;
    Ok(axpy(
        x,
        &[
            (h / 6.0, &k1),
            (h / 3.0, &k2),
            (h / 3.0, &k3),
            (h / 6.0, &k4),
        ],
    ))
}

// Dormand–Prince 5(4) tableau.
const A21: f64 = 1.0 / 5.0;
const A3: [f64; 2] = [3.0 / 40.0, 9.0 / 40.0];
const A4: [f64; 3] = [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0];
const A5: [f64; 4] = [
    19372.0 / 6561.0,
    -25360.0 / 2187.0,
    64448.0 / 6561.0,
    -212.0 / 729.0,
];
const A6: [f64; 5] = [
    9017.0 / 3168.0,
    -355.0 / 33.0,
    46732.0 / 5247.0,
    49.0 / 176.0,
    -5103.0 / 18656.0,
];
const B5: [f64; 6] = [
    35.0 / 384.0,
    0.0,
    500.0 / 1113.0,
    125.0 / 192.0,
    -2187.0 / 6784.0,
    11.0 / 84.0,
];
const B4: [f64; 7] = [
    5179.0 / 57600.0,
    0.0,
    7571.0 / 16695.0,
    393.0 / 640.0,
    -92097.0 / 339200.0,
    187.0 / 2100.0,
    1.0 / 40.0,
];
const C: [f64; 6] = [0.0, 0.2, 0.3, 0.8, 8.0 / 9.0, 1.0];

/// One Dormand–Prince attempt: the 5th-order solution and the error estimate.
fn dopri(lp: &mut Loop, t: f64, x: &[f64], h: f64) -> Result<(Vec<f64>, f64), SimError> {
    let k1 = lp.rhs(t, x)?;
    let k2 = lp.rhs(t + C[1] * h, &axpy(x, &[(h * A21, &k1)]))?;
    let k3 = lp.rhs(
        t + C[2] * h,
        &axpy(x, &[(h * A3[0], &k1), (h * A3[1], &k2)]),
    )?;
    let k4 = lp.rhs(
        t + C[3] * h,
        &axpy(x, &[(h * A4[0], &k1), (h * A4[1], &k2), (h * A4[2], &k3)]),
    )?;
    let k5 = lp.rhs(
        t + C[4] * h,
        &axpy(
            x,
            &[
                (h * A5[0], &k1),
                (h * A5[1], &k2),
                (h * A5[2], &k3),
                (h * A5[3], &k4),
            ],
        ),
    )?;
    let k6 = lp.rhs(
        t + C[5] * h,
        &axpy(
            x,
            &[
                (h * A6[0], &k1),
                (h * A6[1], &k2),
                (h * A6[2], &k3),
                (h * A6[3], &k4),
                (h * A6[4], &k5),
            ],
        ),
    )?;
    let x5 = axpy(
        x,
        &[
            (h * B5[0], &k1),
            (h * B5[2], &k3),
            (h * B5[3], &k4),
            (h * B5[4], &k5),
            (h * B5[5], &k6),
        ],
    );
    let k7 = lp.rhs(t + h, &x5)?;
    let x4 = axpy(
        x,
        &[
            (h * B4[0], &k1),
            (h * B4[2], &k3),
            (h * B4[3], &k4),
            (h * B4[4], &k5),
            (h * B4[5], &k6),
            (h * B4[6], &k7),
        ],
    );
    let err = x5
        .iter()
        .zip(&x4)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    Ok((x5, err))
}

/// Simulates the closed loop from `q(0) = q_d(0) + initial_error`,
/// `q̇(0) = q̇_d(0)` until `reference.duration() + hold`.
pub fn simulate(
    plant: &Plant,
    ctl: &Controller,
    reference: &Reference,
    cfg: &SimConfig,
) -> Result<Simulation, SimError> {
    let n = ctl.model.net.n();
    if plant.net.n() != n || reference.dim() != n {
        return Err(SimError::Invalid(format!(
            "the plant ({}), model ({n}) and reference ({}) disagree on the number of coordinates",
            plant.net.n(),
            reference.dim()
        )));
    }
    if plant.tendon_scale.len() != ctl.model.net.m() || plant.net.m() != ctl.model.net.m() {
        return Err(SimError::Invalid(
            "the plant and the model have different tendon counts".into(),
        ));
    }
    ctl.gains.validate(n).map_err(SimError::Invalid)?;
    plant.disturbance.validate(n).map_err(SimError::Invalid)?;
    if cfg.initial_error.len() != n || !cfg.initial_error.iter().all(|v| v.is_finite()) {
        return Err(SimError::Invalid(format!(
            "initial_error needs {n} finite values"
        )));
    }
    if !(cfg.hold.is_finite() && cfg.hold >= 0.0) {
        return Err(SimError::Invalid(format!(
            "hold must be ≥ 0, got {}",
            cfg.hold
        )));
    }
    let t_end = reference.duration() + cfg.hold;
    if !(t_end.is_finite() && t_end > 0.0) {
        return Err(SimError::Invalid(
            "the simulation needs a positive duration (reference duration + hold)".into(),
        ));
    }
    let mut lp = Loop {
        plant,
        ctl,
        reference,
        n,
        evals: 0,
    };
    let r0 = lp.reference_at(0.0)?;
    let mut x: Vec<f64> = (0..n).map(|i| r0.q[i] + cfg.initial_error[i]).collect();
    x.extend_from_slice(&r0.qd);
    let mut samples = Vec::new();
    let (mut steps, mut rejected) = (0usize, 0usize);
    match cfg.integrator {
        Integrator::Rk4 { step } => {
            if !(step.is_finite() && step > 0.0) {
                return Err(SimError::Invalid(format!("step must be > 0, got {step}")));
            }
            let count = (t_end / step).ceil() as usize;
            if count > 100_000_000 {
                return Err(SimError::Invalid(format!(
                    "{count} steps of {step} s: raise the step"
                )));
            }
            let h = t_end / count as f64;
            for k in 0..count {
                let t = k as f64 * h;
                samples.push(lp.sample(t, &x)?);
                x = rk4(&mut lp, t, &x, h)?;
                finite(&x, t + h)?;
                steps += 1;
            }
            samples.push(lp.sample(t_end, &x)?);
        }
        Integrator::Adaptive {
            rtol,
            atol,
            output_step,
            max_step,
        } => {
            for (what, v) in [
                ("rtol", rtol),
                ("atol", atol),
                ("output_step", output_step),
                ("max_step", max_step),
            ] {
                if !(v.is_finite() && v > 0.0) {
                    return Err(SimError::Invalid(format!("{what} must be > 0, got {v}")));
                }
            }
            let count = (t_end / output_step).ceil() as usize;
            let dt_out = t_end / count as f64;
            let mut h = dt_out.min(max_step) / 4.0;
            let h_min = 1e-14 * t_end.max(1.0);
            let mut t = 0.0;
            for k in 0..count {
                samples.push(lp.sample(t, &x)?);
                let t_next = (k + 1) as f64 * dt_out;
                while t < t_next - 1e-15 * t_end {
                    let hh = h.min(t_next - t).min(max_step);
                    let (xn, err) = dopri(&mut lp, t, &x, hh)?;
                    let scale = x
                        .iter()
                        .zip(&xn)
                        .map(|(a, b)| atol + rtol * a.abs().max(b.abs()))
                        .fold(f64::INFINITY, f64::min);
                    let ratio = err / scale;
                    if ratio <= 1.0 && ratio.is_finite() {
                        t += hh;
                        x = xn;
                        finite(&x, t)?;
                        steps += 1;
                    } else {
                        rejected += 1;
                    }
                    let factor = if ratio.is_finite() && ratio > 0.0 {
                        (0.9 * ratio.powf(-0.2)).clamp(0.2, 5.0)
                    } else if ratio == 0.0 {
                        5.0
                    } else {
                        0.2
                    };
                    h = hh * factor;
                    if h < h_min {
                        return Err(SimError::StepTooSmall { t, h });
                    }
                }
                t = t_next;
            }
            samples.push(lp.sample(t_end, &x)?);
        }
    }
    let summary = summarize(
        &samples,
        reference.duration(),
        ctl,
        plant,
        steps,
        rejected,
        lp.evals,
    );
    Ok(Simulation { samples, summary })
}

fn summarize(
    samples: &[Sample],
    reference_duration: f64,
    ctl: &Controller,
    plant: &Plant,
    steps: usize,
    rejected_steps: usize,
    rhs_evaluations: usize,
) -> Summary {
    let m = ctl.model.net.m();
    let last = samples.last().expect("at least one sample");
    let max = |f: &dyn Fn(&Sample) -> f64| samples.iter().map(f).fold(0.0, f64::max);
    let z_rms = (samples
        .iter()
        .map(|s| s.z.iter().map(|v| v * v).sum::<f64>())
        .sum::<f64>()
        / samples.len() as f64)
        .sqrt();
    let mut clips_per_tendon = vec![0usize; m];
    let mut events: Vec<Event> = Vec::new();
    let mut open: Option<Event> = None;
    for (i, s) in samples.iter().enumerate() {
        let any = s.clipped.iter().any(|c| *c);
        for (j, c) in s.clipped.iter().enumerate() {
            clips_per_tendon[j] += *c as usize;
        }
        let end_time = samples.get(i + 1).map_or(s.time, |n| n.time);
        if any {
            let ev = open.get_or_insert_with(|| Event {
                start: s.time,
                end: end_time,
                duration: 0.0,
                tendons: Vec::new(),
                s_max: 0.0,
            });
            ev.end = end_time;
            ev.s_max = ev.s_max.max(s.s_cmd);
            for (j, c) in s.clipped.iter().enumerate() {
                if *c && !ev.tendons.contains(&j) {
                    ev.tendons.push(j);
                }
            }
        } else if let Some(mut ev) = open.take() {
            ev.duration = ev.end - ev.start;
            ev.tendons.sort_unstable();
            events.push(ev);
        }
    }
    if let Some(mut ev) = open.take() {
        ev.duration = ev.end - ev.start;
        ev.tendons.sort_unstable();
        events.push(ev);
    }
    let g_bar = max(&|s| s.e_norm);
    let dt_max = max(&|s| s.dt_norm());
    let k_required = (g_bar < 1.0).then(|| dt_max / (1.0 - g_bar));
    let k_d = ctl.gains.k_d;
    let tau_scale = max(&|s| s.tau.iter().map(|v| v.abs()).fold(0.0, f64::max));
    Summary {
        samples: samples.len(),
        duration: last.time,
        reference_duration,
        z_max: max(&|s| s.z_norm()),
        z_end: last.z_norm(),
        z_rms,
        r_end: last.r.iter().map(|v| v.abs()).fold(0.0, f64::max),
        s_max: max(&|s| s.s_cmd),
        clipped_samples: samples
            .iter()
            .filter(|s| s.clipped.iter().any(|c| *c))
            .count(),
        clips: clips_per_tendon.iter().sum(),
        clips_per_tendon,
        saturated_time: events.iter().fold(0.0, |a, e| a + e.duration),
        events,
        clip_torque_max: max(&|s| s.clip_torque),
        out_of_range_samples: samples.iter().filter(|s| s.out_of_range).count(),
        g_bar,
        dt_max,
        dw_bound: plant.disturbance.bound(),
        k_d,
        k_required,
        condition_holds: k_required.is_some_and(|k| k_d >= k - CONDITION_ATOL * (1.0 + tau_scale)),
        steps,
        rejected_steps,
        rhs_evaluations,
    }
}
