//! Feedback control of an uncertain tendon-driven robot (MATH.md §9, the
//! paper's §6).
//!
//! **Plant** (the true robot, [`Plant`]): `M q̈ + V q̇ + g + d_w = G t_a`, with
//! its own masses and lengths, its own coupling `G(q)` (the true network's,
//! column `j` scaled by `1 + ε_j`: tendon gain errors) and an external
//! disturbance `d_w` ([`Disturbance`]). The applied tensions are the
//! commanded ones clipped to `[t_min, t_max]`, as a real tendon would
//! (a slack tendon pushes nothing); every clip is counted.
//!
//! **Controller** ([`Controller`], on the *model*: `M̂`, `V̂`, `ĝ`, `Ĝ`):
//! - `z = q − q_d`, filtered error `r = ż + Λz`;
//! - `Y(·) = M(Λż − q̈_d) + V(q, q̇)(Λz − q̇_d) − g`, nominal `τ = −Ŷ − K_r r`;
//! - robust input `u_r = −k_d Ĝ⁺ ψ(r)`, `ψ = sgn` or, with a boundary layer
//!   `φ`, the saturation function `ψ_i = clamp(r_i/φ, −1, 1)`;
//! - tensions `t = Ĝ⁺τ + Ĝ⊥λ + u_r = Ĝ⁺τ_c + Ĝ⊥λ` with `τ_c = τ − k_d ψ(r)`;
//!   `λ` by the **min-max** rule (`λ∞`: the `S∞`-optimal tensions of `τ_c`
//!   under `Ĝ`, MATH.md §4, from the facet machinery of
//!   [`taut_core::saturation::evaluate`]) or the **least-squares** rule
//!   (`λ₂ = Ĝ⊥ᵀ t_mid`, Corollary 2), both on the bounds shifted to
//!   `[0, t_max − t_min]` as in [`crate::trajectory::TensionBounds`].
//!
//! **Closed loop.** With `E = I − G Ĝ⁺` (the pseudoinverse error seen through
//! the true `G`; `E = G ΔG⁺` when `G` has full row rank) and the commanded
//! nullspace part `Ĝ⊥λ = t − Ĝ⁺τ_c`,
//!
//! `M ṙ = −K_r r − V r − d_t + G u_r + G (t_a − t)`,
//! `d_t = d_w − (Y − Ŷ) + E τ − G Ĝ⊥λ`
//!
//! (the paper's total disturbance, with the standard model error `Y − Ŷ`
//! folded in). Since `G u_r = −k_d ψ + k_d E ψ`, and `|rᵀ E sgn r| ≤ ‖r‖₁‖E‖∞`,
//! `V̇₁ ≤ −rᵀK_r r + ‖r‖₁(‖d_t‖∞ − k_d(1 − ḡ))` for the Lyapunov function
//! `V₁ = ½ rᵀ M r` while no tension is clipped, with `ḡ = sup ‖E‖∞` (the
//! induced ∞-norm, the bound the proof uses). Hence the gain condition (5):
//! `k_d ≥ ‖d_t‖∞ / (1 − ḡ)`, which [`sim`] evaluates along the run from the
//! actual `Ĝ⁺` error and disturbance.

pub mod output;
pub mod plot;
pub mod reference;
pub mod sim;
pub mod study;

use crate::trajectory::TensionBounds;
use nalgebra::{DMatrix, DVector};
pub use reference::{RefPoint, Reference};
pub use sim::{simulate, Integrator, SimConfig, SimError, Simulation, Summary};
use taut_core::model::{AnyDynamics, AnyNetwork};
use taut_core::saturation::{self, Decomposition};

/// How the robust input shapes `r`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Robust {
    /// `ψ = sgn(r)` (infinite bandwidth: chatters).
    Sign,
    /// `ψ_i = clamp(r_i / φ, −1, 1)` with boundary layer `φ > 0` (rad/s).
    Saturation { boundary_layer: f64 },
}

impl Robust {
    pub fn psi(&self, r: f64) -> f64 {
        match *self {
            Robust::Sign => {
                if r > 0.0 {
                    1.0
                } else if r < 0.0 {
                    -1.0
                } else {
                    0.0
                }
            }
            Robust::Saturation { boundary_layer } => (r / boundary_layer).clamp(-1.0, 1.0),
        }
    }
}

/// How the free tensions `λ` are chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum TensionRule {
    /// `λ∞`: minimal percent saturation `S∞` (MATH.md §3–§4).
    MinMax,
    /// `λ₂ = Ĝ⊥ᵀ t_mid`: least squares about mid-range (Corollary 2).
    LeastSquares,
}

impl TensionRule {
    pub fn name(self) -> &'static str {
        match self {
            TensionRule::MinMax => "min-max",
            TensionRule::LeastSquares => "least-squares",
        }
    }
}

/// Controller gains (diagonal `Λ`, `K_r`).
#[derive(Clone, Debug, PartialEq)]
pub struct Gains {
    /// `Λ` (1/s), one per coordinate, > 0.
    pub lambda: Vec<f64>,
    /// `K_r` (N·m·s), one per coordinate, > 0.
    pub k_r: Vec<f64>,
    /// Robust gain `k_d` (N·m), ≥ 0.
    pub k_d: f64,
    pub robust: Robust,
    pub rule: TensionRule,
}

impl Gains {
    pub fn validate(&self, n: usize) -> Result<(), String> {
        for (what, v) in [("lambda", &self.lambda), ("k_r", &self.k_r)] {
            if v.len() != n {
                return Err(format!(
                    "controller.{what} lists {} values, the robot has {n} coordinates",
                    v.len()
                ));
            }
            if let Some(x) = v.iter().find(|x| !(x.is_finite() && **x > 0.0)) {
                return Err(format!("controller.{what} must be > 0, got {x}"));
            }
        }
        if !(self.k_d.is_finite() && self.k_d >= 0.0) {
            return Err(format!("controller.k_d must be ≥ 0, got {}", self.k_d));
        }
        if let Robust::Saturation { boundary_layer } = self.robust {
            if !(boundary_layer.is_finite() && boundary_layer > 0.0) {
                return Err(format!(
                    "controller.boundary_layer must be > 0, got {boundary_layer}"
                ));
            }
        }
        Ok(())
    }
}

/// What the controller believes: the nominal robot and the tension bounds.
#[derive(Clone, Debug)]
pub struct Model {
    pub net: AnyNetwork,
    pub dynamics: AnyDynamics,
    pub bounds: TensionBounds,
}

impl Model {
    /// `net` (planar or 3-D) in the gravity field `gravity` (m/s²: two
    /// components for a planar network, three for a 3-D one).
    pub fn new(
        net: impl Into<AnyNetwork>,
        gravity: impl AsRef<[f64]>,
        bounds: TensionBounds,
    ) -> Result<Self, taut_core::model::ModelError> {
        let net = net.into();
        let dynamics = AnyDynamics::new(&net, gravity.as_ref())?;
        Ok(Model {
            net,
            dynamics,
            bounds,
        })
    }
}

/// The external disturbance `d_w` (generalized forces, N·m).
#[derive(Clone, Debug, PartialEq, Default)]
pub enum Disturbance {
    #[default]
    None,
    /// `d_w(t) = c + a ⊙ sin(2π f t + φ)`.
    Signal {
        constant: Vec<f64>,
        amplitude: Vec<f64>,
        frequency: f64,
        phase: f64,
    },
    /// `d_w = −δ ⊙ sgn(r)`: the worst bounded disturbance for the robust
    /// term, pushing the filtered error away from 0 (it uses the true state
    /// and the reference, which a simulation knows).
    Opposing { magnitude: Vec<f64> },
}

impl Disturbance {
    /// `d_w` at time `t` with filtered error `r`.
    pub fn eval(&self, t: f64, r: &[f64]) -> Vec<f64> {
        let n = r.len();
        match self {
            Disturbance::None => vec![0.0; n],
            Disturbance::Signal {
                constant,
                amplitude,
                frequency,
                phase,
            } => {
                let s = (2.0 * std::f64::consts::PI * frequency * t + phase).sin();
                (0..n).map(|i| constant[i] + amplitude[i] * s).collect()
            }
            Disturbance::Opposing { magnitude } => (0..n)
                .map(|i| -magnitude[i] * Robust::Sign.psi(r[i]))
                .collect(),
        }
    }

    /// `sup_t ‖d_w‖∞` (known a priori for every kind).
    pub fn bound(&self) -> f64 {
        match self {
            Disturbance::None => 0.0,
            Disturbance::Signal {
                constant,
                amplitude,
                ..
            } => constant
                .iter()
                .zip(amplitude)
                .map(|(c, a)| c.abs() + a.abs())
                .fold(0.0, f64::max),
            Disturbance::Opposing { magnitude } => {
                magnitude.iter().map(|m| m.abs()).fold(0.0, f64::max)
            }
        }
    }

    pub fn validate(&self, n: usize) -> Result<(), String> {
        let check = |what: &str, v: &[f64]| -> Result<(), String> {
            if v.len() != n {
                return Err(format!(
                    "disturbance.{what} lists {} values, the robot has {n} coordinates",
                    v.len()
                ));
            }
            if !v.iter().all(|x| x.is_finite()) {
                return Err(format!("disturbance.{what} must be finite"));
            }
            Ok(())
        };
        match self {
            Disturbance::None => Ok(()),
            Disturbance::Signal {
                constant,
                amplitude,
                frequency,
                phase,
            } => {
                check("constant", constant)?;
                check("amplitude", amplitude)?;
                if !(frequency.is_finite() && *frequency >= 0.0 && phase.is_finite()) {
                    return Err("disturbance.frequency must be ≥ 0 and phase finite".into());
                }
                Ok(())
            }
            Disturbance::Opposing { magnitude } => check("magnitude", magnitude),
        }
    }
}

/// The true robot.
#[derive(Clone, Debug)]
pub struct Plant {
    pub net: AnyNetwork,
    pub dynamics: AnyDynamics,
    /// `1 + ε_j`: column `j` of the true `G` is the true network's times this.
    pub tendon_scale: Vec<f64>,
    pub disturbance: Disturbance,
}

impl Plant {
    pub fn new(
        net: impl Into<AnyNetwork>,
        gravity: impl AsRef<[f64]>,
        tendon_scale: Vec<f64>,
        disturbance: Disturbance,
    ) -> Result<Self, taut_core::model::ModelError> {
        let net = net.into();
        let dynamics = AnyDynamics::new(&net, gravity.as_ref())?;
        Ok(Plant {
            net,
            dynamics,
            tendon_scale,
            disturbance,
        })
    }

    /// The model itself, with no disturbance: a perfect plant.
    pub fn exact(model: &Model) -> Self {
        Plant {
            net: model.net.clone(),
            dynamics: model.dynamics.clone(),
            tendon_scale: vec![1.0; model.net.m()],
            disturbance: Disturbance::None,
        }
    }

    /// The true `G(q)`.
    pub fn coupling(&self, q: &[f64]) -> Result<DMatrix<f64>, taut_core::model::Degenerate> {
        let mut g = self.net.coupling(q)?;
        for (j, s) in self.tendon_scale.iter().enumerate() {
            g.column_mut(j).scale_mut(*s);
        }
        Ok(g)
    }
}

/// `Y(·) = M(Λż − q̈_d) + V(q, q̇)(Λz − q̇_d) − g` of a dynamics model.
pub fn regressor(
    dynamics: &AnyDynamics,
    lambda: &[f64],
    q: &[f64],
    qd: &[f64],
    z: &[f64],
    zd: &[f64],
    reference: &RefPoint,
) -> DVector<f64> {
    let n = q.len();
    let a = DVector::from_fn(n, |i, _| lambda[i] * zd[i] - reference.qdd[i]);
    let b = DVector::from_fn(n, |i, _| lambda[i] * z[i] - reference.qd[i]);
    dynamics.mass_matrix(q) * a + dynamics.coriolis(q, qd) * b - dynamics.gravity_torque(q)
}

/// One evaluation of the control law.
#[derive(Clone, Debug)]
pub struct Command {
    pub z: Vec<f64>,
    pub zd: Vec<f64>,
    /// Filtered error `r = ż + Λz`.
    pub r: Vec<f64>,
    /// Nominal `τ = −Ŷ − K_r r`.
    pub tau: Vec<f64>,
    /// `τ_c = τ − k_d ψ(r)` (what `Ĝ` is asked to produce: `Ĝ t = τ_c`).
    pub tau_c: Vec<f64>,
    /// Commanded tensions `t = Ĝ⁺τ_c + Ĝ⊥λ` (N), before clipping.
    pub t_cmd: Vec<f64>,
    /// Applied tensions, clipped to the bounds (N).
    pub t_applied: Vec<f64>,
    /// Which tendons were clipped (by more than [`CLIP_RTOL`] of their range).
    pub clipped: Vec<bool>,
    /// `S(t_cmd)` on the shifted bounds: `‖D'(t − t_min) − e‖∞`; > 1 ⇔ clipped.
    pub s_cmd: f64,
    /// `λ = Ĝ⊥ᵀ t_cmd`.
    pub lambda: Vec<f64>,
    /// `Ĝ` and `Ĝ⁺` at `q`.
    pub g_model: DMatrix<f64>,
    pub g_pinv: DMatrix<f64>,
    /// `τ_c ∉ range(Ĝ)` (rank-deficient model): the min-max rule fell back to
    /// least squares, which cannot produce `τ_c` either.
    pub out_of_range: bool,
}

/// A commanded tension beyond its bound by more than this fraction of
/// `t_max − t_min` counts as a clip (smaller excesses are the rounding of
/// a trajectory planned on the bounds).
pub const CLIP_RTOL: f64 = 1e-9;

/// Why the control law cannot be evaluated.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum LawError {
    #[error(transparent)]
    Degenerate(#[from] taut_core::model::Degenerate),
}

/// The control law of the module docs, on a [`Model`].
#[derive(Clone, Debug)]
pub struct Controller {
    pub model: Model,
    pub gains: Gains,
}

impl Controller {
    pub fn command(
        &self,
        q: &[f64],
        qd: &[f64],
        reference: &RefPoint,
    ) -> Result<Command, LawError> {
        let n = q.len();
        let g = &self.gains;
        let z: Vec<f64> = (0..n).map(|i| q[i] - reference.q[i]).collect();
        let zd: Vec<f64> = (0..n).map(|i| qd[i] - reference.qd[i]).collect();
        let r: Vec<f64> = (0..n).map(|i| zd[i] + g.lambda[i] * z[i]).collect();
        let y_hat = regressor(&self.model.dynamics, &g.lambda, q, qd, &z, &zd, reference);
        let tau: Vec<f64> = (0..n).map(|i| -y_hat[i] - g.k_r[i] * r[i]).collect();
        let tau_c: Vec<f64> = (0..n)
            .map(|i| tau[i] - g.k_d * g.robust.psi(r[i]))
            .collect();
        let ghat = self.model.net.coupling(q)?;
        let dec = Decomposition::new(&ghat);
        let b = &self.model.bounds;
        let m = ghat.ncols();
        let fy = b.shifted_yields();
        let tau_cv = DVector::from_column_slice(&tau_c);
        let mid = DVector::from_vec(b.mid());
        let least_squares = || -> Vec<f64> {
            (&mid + &dec.pinv * (&tau_cv - &ghat * &mid))
                .iter()
                .copied()
                .collect()
        };
        let mut out_of_range = false;
        let t_cmd = match g.rule {
            TensionRule::LeastSquares => {
                out_of_range = !dec.in_range(&tau_cv, mean(&fy));
                least_squares()
            }
            TensionRule::MinMax => {
                let shifted = tau_cv.clone() - b.torque_offset(&ghat);
                match saturation::evaluate(&ghat, &fy, shifted.as_slice()) {
                    Ok(e) => b.unshift(&e.t_inf),
                    Err(_) => {
                        out_of_range = true;
                        least_squares()
                    }
                }
            }
        };
        let mut clipped = vec![false; m];
        let t_applied: Vec<f64> = (0..m)
            .map(|j| {
                let tol = CLIP_RTOL * (b.max[j] - b.min[j]);
                if t_cmd[j] < b.min[j] - tol || t_cmd[j] > b.max[j] + tol {
                    clipped[j] = true;
                }
                t_cmd[j].clamp(b.min[j], b.max[j])
            })
            .collect();
        let s_cmd = (0..m)
            .map(|j| (2.0 * (t_cmd[j] - b.min[j]) / fy[j] - 1.0).abs())
            .fold(0.0, f64::max);
        let lambda: Vec<f64> = (dec.null.transpose() * DVector::from_column_slice(&t_cmd))
            .iter()
            .copied()
            .collect();
        Ok(Command {
            z,
            zd,
            r,
            tau,
            tau_c,
            t_cmd,
            t_applied,
            clipped,
            s_cmd,
            lambda,
            g_model: ghat,
            g_pinv: dec.pinv,
            out_of_range,
        })
    }
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

/// `‖A‖∞`, the induced ∞-norm (largest absolute row sum).
pub fn inf_norm(a: &DMatrix<f64>) -> f64 {
    (0..a.nrows())
        .map(|i| a.row(i).iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// The closed-loop terms of the module docs at one state, from the true plant.
#[derive(Clone, Debug)]
pub struct Diagnosis {
    /// `d_w`.
    pub d_w: Vec<f64>,
    /// `Y − Ŷ` (true minus model regressor).
    pub y_error: Vec<f64>,
    /// `E = I − G Ĝ⁺` and `‖E‖∞`.
    pub e: DMatrix<f64>,
    pub e_norm: f64,
    /// The total disturbance `d_t = d_w − (Y − Ŷ) + Eτ − G Ĝ⊥λ`.
    pub d_t: Vec<f64>,
    /// The clipping error `G(t_a − t)`.
    pub clip_torque: Vec<f64>,
    /// `G u_r` with `u_r = −k_d Ĝ⁺ ψ(r)`.
    pub g_ur: Vec<f64>,
    /// The true coupling at `q`.
    pub g_true: DMatrix<f64>,
}

/// Evaluates the closed-loop decomposition at `(t, q, q̇)` for `cmd`.
pub fn diagnose(
    plant: &Plant,
    ctl: &Controller,
    t: f64,
    q: &[f64],
    qd: &[f64],
    reference: &RefPoint,
    cmd: &Command,
) -> Result<Diagnosis, LawError> {
    let n = q.len();
    let gains = &ctl.gains;
    let g_true = plant.coupling(q)?;
    let d_w = plant.disturbance.eval(t, &cmd.r);
    let y = regressor(
        &plant.dynamics,
        &gains.lambda,
        q,
        qd,
        &cmd.z,
        &cmd.zd,
        reference,
    );
    let y_hat = regressor(
        &ctl.model.dynamics,
        &gains.lambda,
        q,
        qd,
        &cmd.z,
        &cmd.zd,
        reference,
    );
    let y_error = y - y_hat;
    let e = DMatrix::identity(n, n) - &g_true * &cmd.g_pinv;
    let tau = DVector::from_column_slice(&cmd.tau);
    let tau_c = DVector::from_column_slice(&cmd.tau_c);
    let t_cmd = DVector::from_column_slice(&cmd.t_cmd);
    let null_part = &t_cmd - &cmd.g_pinv * &tau_c;
    let d_t = DVector::from_column_slice(&d_w) - &y_error + &e * &tau - &g_true * null_part;
    let psi = DVector::from_iterator(n, cmd.r.iter().map(|r| gains.robust.psi(*r)));
    let g_ur = -gains.k_d * (&g_true * (&cmd.g_pinv * psi));
    let clip = &g_true * (DVector::from_column_slice(&cmd.t_applied) - t_cmd);
    Ok(Diagnosis {
        d_w,
        y_error: y_error.iter().copied().collect(),
        e_norm: inf_norm(&e),
        e,
        d_t: d_t.iter().copied().collect(),
        clip_torque: clip.iter().copied().collect(),
        g_ur: g_ur.iter().copied().collect(),
        g_true,
    })
}
