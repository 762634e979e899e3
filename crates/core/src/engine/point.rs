//! The model of one grid point, backend-neutral: its network with the axis
//! parameters applied, its configuration `q`, its torque, `G(q)` prepared
//! ([`prepare_point`]), and the inputs an independent re-check takes
//! ([`point_inputs`]). The CPU engine's line loop ([`super::line`]) and the
//! GPU engine's host tables ([`super::gpu::table`]) both build on it.

use super::Odometer;
use crate::model::params::Param;
use crate::saturation::{Infeasible, Prepared};
use crate::study::{AxisClass, Study, Target};

/// The network index and the model of one grid point: its network with
/// the axis parameters applied, and its configuration `q`.
pub fn point_model(
    study: &Study,
    od: &Odometer,
) -> (
    usize,
    Result<(crate::model::AnyNetwork, Vec<f64>), Infeasible>,
) {
    let mut q = vec![0.0; study.n];
    let mut set = PointSet::default();
    let ni = point_settings(study, od, &mut q, &mut set);
    let net = match set.network(study, ni) {
        Ok(std::borrow::Cow::Owned(net)) => net,
        Ok(std::borrow::Cow::Borrowed(net)) => net.clone(),
        Err(e) => return (ni, Err(e)),
    };
    set.turn(&net, &mut q);
    (ni, Ok((net, q)))
}

/// What the axes set at a grid point besides `q`: model parameters and
/// `turn_z` angles (empty for the usual configuration-only point, so
/// nothing is allocated).
#[derive(Default)]
struct PointSet {
    params: Vec<(Param, f64)>,
    turns: Vec<(usize, f64)>,
}

impl PointSet {
    /// The point's network: the study's own when no parameter moves
    /// (borrowed: no clone per point), else a copy with the parameters
    /// applied and validated.
    fn network<'s>(
        &self,
        study: &'s Study,
        ni: usize,
    ) -> Result<std::borrow::Cow<'s, crate::model::AnyNetwork>, Infeasible> {
        let base = &study.networks[ni];
        if self.params.is_empty() {
            // `Study::parse` validated every network it made (files,
            // built-ins and layouts are checked; `yield` is checked > 0), so
            // only a parameter can make one invalid.
            debug_assert!(base.validate().is_ok());
            return Ok(std::borrow::Cow::Borrowed(base));
        }
        let mut net = base.clone();
        for (p, v) in &self.params {
            p.apply_any(&mut net, *v);
        }
        // A parameter value the model cannot take (e.g. a negative length) is a
        // point without a value, like a degenerate tendon.
        match net.validate() {
            Ok(()) => Ok(std::borrow::Cow::Owned(net)),
            Err(e) => Err(Infeasible::InvalidModel(e)),
        }
    }

    /// Turns act on the configuration the `q.K` terms made (Target::TurnZ).
    fn turn(&self, net: &crate::model::AnyNetwork, q: &mut [f64]) {
        if let crate::model::AnyNetwork::Spatial(sn) = net {
            for &(b, angle) in &self.turns {
                sn.turn_z(q, b, angle);
            }
        }
    }
}

/// The network index of the odometer's point; writes its configuration
/// into `q` (`study.n` entries) and its parameters and turns into `set`.
fn point_settings(study: &Study, od: &Odometer, q: &mut [f64], set: &mut PointSet) -> usize {
    let net_axis = study
        .axes
        .iter()
        .position(|a| a.class == AxisClass::Network);
    let ni = net_axis.map(|a| od.axis_index(a) as usize).unwrap_or(0);
    q.copy_from_slice(&study.q0);
    let nq = q.len();
    // Coordinates bound by an axis start from 0 (the first 64 tracked in a
    // bit set, any others in a vector).
    let mut bound_small = 0u64;
    let mut bound_big: Vec<bool> = Vec::new();
    let mut first_bind = |k: usize| -> bool {
        if k < 64 {
            let new = bound_small & (1 << k) == 0;
            bound_small |= 1 << k;
            new
        } else {
            if bound_big.is_empty() {
                bound_big = vec![false; nq];
            }
            !std::mem::replace(&mut bound_big[k], true)
        }
    };
    for (a, terms) in study.terms[ni].iter().enumerate() {
        if study.axes[a].class == AxisClass::Network {
            continue;
        }
        let v = study.axes[a].internal[od.axis_index(a) as usize];
        for t in terms {
            match t.target {
                Target::Q(k) => {
                    if first_bind(k) {
                        q[k] = 0.0;
                    }
                    q[k] += t.factor * v;
                }
                Target::Param(p) => match set.params.iter_mut().find(|(pp, _)| *pp == p) {
                    Some((_, acc)) => *acc += t.factor * v,
                    None => set.params.push((p, t.factor * v)),
                },
                Target::TurnZ(b) => set.turns.push((b, t.factor * v)),
                Target::Tau(_) => {}
            }
        }
    }
    ni
}

/// The key of a grid point's geometry in a [`crate::saturation::cache::PreparedCache`]:
/// the view id, then the bits of every value that shapes the geometry (the
/// network axis' index, every geometry axis' internal value; torque axes
/// do not enter).
pub fn geometry_key(study: &Study, od: &Odometer, view: u64) -> Vec<u64> {
    let mut key = Vec::with_capacity(study.axes.len() + 1);
    key.push(view);
    for (a, axis) in study.axes.iter().enumerate() {
        let i = od.axis_index(a) as usize;
        match axis.class {
            AxisClass::Network => key.push(i as u64),
            AxisClass::Geometry => key.push(axis.internal[i].to_bits()),
            AxisClass::Torque => {}
        }
    }
    key
}

/// The geometry of one grid point: the network index, `G` prepared or why not.
///
/// Allocation-light: the network is borrowed unless a parameter moves,
/// `q` lives on the stack, and a planar `G` of a small network is built
/// into a stack buffer and prepared by [`crate::saturation::small`] (the
/// same numbers as `Prepared::new` on `Network::coupling`).
/// The third value is what the geometry adds to every point's torque:
/// `g(q)` of the study's `gravity` (empty without one).
pub fn prepare_point(
    study: &Study,
    od: &Odometer,
) -> (usize, Result<Prepared, Infeasible>, Vec<f64>) {
    const STACK_Q: usize = 16;
    let mut q_stack = [0.0; STACK_Q];
    let mut q_heap = Vec::new();
    let q: &mut [f64] = if study.n <= STACK_Q {
        &mut q_stack[..study.n]
    } else {
        q_heap.resize(study.n, 0.0);
        &mut q_heap
    };
    let mut set = PointSet::default();
    let ni = point_settings(study, od, q, &mut set);
    let mut gravity = Vec::new();
    let prepared = set.network(study, ni).and_then(|net| {
        set.turn(&net, q);
        if let Some(g) = &study.gravity {
            gravity = net.gravity_torque(q, g);
        }
        let own = matches!(net, std::borrow::Cow::Borrowed(_));
        // A layout of a space with the layout kernel: its facets from the
        // configuration's candidate table where the kernel answers.
        if let (Some(lc), true) = (&study.layout_columns, own) {
            if let Some(p) = lc.kernel.prepare(&lc.columns[ni], q) {
                return Ok(p);
            }
        }
        // Several networks, this one the study's own: they may share bars
        // and nodes (a `[layouts]` study), and then columns of G.
        let shared = study.networks.len() > 1 && own;
        prepare_network(&net, q, shared)
    });
    (ni, prepared, gravity)
}

thread_local! {
    /// G columns shared between the layouts a worker thread evaluates.
    static COLUMNS: std::cell::RefCell<crate::model::columns::ColumnCache> =
        Default::default();
}

/// `G(q)` of `net` prepared; `shared`: take straight-tendon columns from
/// the thread's [`crate::model::columns::ColumnCache`] (the same numbers).
fn prepare_network(
    net: &crate::model::AnyNetwork,
    q: &[f64],
    shared: bool,
) -> Result<Prepared, Infeasible> {
    use crate::model::columns::ColumnCache;
    use crate::saturation::small;
    let (n, m) = (net.n(), net.m());
    match net {
        crate::model::AnyNetwork::Planar(p) if small::fits(n, m) => {
            let mut g = [0.0; small::MAX_N * small::MAX_M];
            if shared && ColumnCache::serves(p) {
                COLUMNS.with_borrow_mut(|c| c.coupling(p, q, &mut g[..n * m]))?;
            } else {
                p.coupling_into(q, &mut g[..n * m])?;
            }
            let mut fy = [0.0; small::MAX_M];
            for (f, t) in fy.iter_mut().zip(&p.tendons) {
                *f = t.yield_force;
            }
            Ok(Prepared::from_col_major(&g[..n * m], n, m, &fy[..m]))
        }
        // cables with force ranges [f_min, f_max] (MATH.md §1.1)
        crate::model::AnyNetwork::Bodies(b) => net
            .coupling(q)
            .map(|g| Prepared::with_range(&g, &b.force_min(), &b.yields()))
            .map_err(Infeasible::from),
        _ => net
            .coupling(q)
            .map(|g| Prepared::new(&g, &net.yields()))
            .map_err(Infeasible::from),
    }
}

/// What the saturation maths takes at one grid point.
#[derive(Clone, Debug)]
pub struct PointInputs {
    pub g: nalgebra::DMatrix<f64>,
    /// The tendons' force ranges `[f_min, f_max]` (`f_min` = 0 and
    /// `f_max` = the yields but for a multibody network's cables).
    pub f_min: Vec<f64>,
    pub f_max: Vec<f64>,
    pub tau: Vec<f64>,
}

/// The inputs of the saturation maths at grid point `flat` (C order over the
/// study's axes): `G`, the force ranges and `τ`; for checks that
/// re-evaluate a point independently (`taut verify`, tests).
pub fn point_inputs(study: &Study, flat: u64) -> Result<PointInputs, Infeasible> {
    let user: Vec<usize> = (0..study.axes.len()).collect();
    let od = Odometer::new(&study.axes, &user, flat);
    let (ni, model) = point_model(study, &od);
    let (net, q) = model?;
    let g = net.coupling(&q)?;
    let tau = point_torque(study, ni, &od, &net, &q);
    Ok(PointInputs {
        g,
        f_min: net.force_min(),
        f_max: net.yields(),
        tau,
    })
}

/// The whole torque at the odometer's point: the axes' part
/// ([`torque_parts`]) plus `g(q)` of the study's `gravity`, for the point's
/// network `net` at configuration `q` (what [`prepare_point`]'s third value
/// adds along a line).
pub fn point_torque(
    study: &Study,
    ni: usize,
    od: &Odometer,
    net: &crate::model::AnyNetwork,
    q: &[f64],
) -> Vec<f64> {
    let (mut tau, _) = torque_parts(study, ni, od, None);
    if let Some(gr) = &study.gravity {
        for (t, x) in tau.iter_mut().zip(net.gravity_torque(q, gr)) {
            *t += x;
        }
    }
    tau
}

/// The torque at the odometer's point without the contribution of axis
/// `skip` (the line axis), and the direction that axis moves it in.
pub fn torque_parts(
    study: &Study,
    ni: usize,
    od: &Odometer,
    skip: Option<usize>,
) -> (Vec<f64>, Vec<f64>) {
    let along: Vec<usize> = skip.into_iter().collect();
    let (tau, mut dirs) = torque_split(study, ni, od, &along);
    (tau, dirs.pop().unwrap_or_else(|| vec![0.0; study.n]))
}

/// The torque of a geometry's points as `τ_b + Σ_a v_a d_a`: `τ_b` without
/// any torque axis' contribution, and one direction `d_a` per torque axis,
/// in internal order (the GPU's geometry table, [`super::gpu::table`]).
pub fn geometry_torque(study: &Study, ni: usize, od: &Odometer) -> (Vec<f64>, Vec<Vec<f64>>) {
    let torque: Vec<usize> = study
        .internal_order()
        .into_iter()
        .filter(|&a| study.axes[a].class == AxisClass::Torque)
        .collect();
    torque_split(study, ni, od, &torque)
}

/// The torque at the odometer's point without the contributions of the
/// axes `along`, and the direction each of them moves it in (in the order
/// given). Components bound by any axis start from 0 instead of `tau0`; the
/// others are summed in user axis order, then term order.
fn torque_split(
    study: &Study,
    ni: usize,
    od: &Odometer,
    along: &[usize],
) -> (Vec<f64>, Vec<Vec<f64>>) {
    let mut tau = study.tau0.clone();
    let mut dirs = vec![vec![0.0; study.n]; along.len()];
    for terms in &study.terms[ni] {
        for t in terms {
            if let Target::Tau(k) = t.target {
                tau[k] = 0.0;
            }
        }
    }
    for (a, terms) in study.terms[ni].iter().enumerate() {
        if study.axes[a].class == AxisClass::Network {
            continue;
        }
        let on = along.iter().position(|&b| b == a);
        for t in terms {
            if let Target::Tau(k) = t.target {
                match on {
                    Some(p) => dirs[p][k] += t.factor,
                    None => tau[k] += t.factor * study.axes[a].internal[od.axis_index(a) as usize],
                }
            }
        }
    }
    (tau, dirs)
}
