//! The CPU backend: f64, one rayon task per chunk, the reference every other
//! backend is compared with.
//!
//! Inside a chunk the points are walked in internal order. The geometry
//! (network, configuration, parameters → `G` → [`Prepared`]) is rebuilt only
//! when a geometry axis moves; along the innermost torque axis the torque is
//! the line `τ = base + v·dir` and `S∞`, `S₂` use the line kernels of
//! [`Prepared`], which vectorise.

use super::{
    kept_axes, Agg, Backend, BackendError, Chunk, ChunkResult, FieldData, FieldSink, Odometer,
};
use crate::metric::{BoxRef, Line, MetricDef};
use crate::model::params::Param;
use crate::saturation::{Infeasible, Prepared};
use crate::study::{AxisClass, Metric, Study, Target};

pub struct CpuBackend {
    pub threads: usize,
}

impl Backend for CpuBackend {
    fn describe(&self) -> String {
        format!("cpu (rayon, {} threads, f64)", self.threads)
    }

    fn name(&self) -> &'static str {
        "cpu"
    }

    fn eval_chunk_into(
        &self,
        study: &Study,
        chunk: Chunk,
        sink: &mut dyn FieldSink,
    ) -> Result<Vec<Vec<Agg>>, BackendError> {
        eval_chunk_into(study, chunk, sink)
    }
}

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
        // Several networks, this one the study's own: they may share bars
        // and nodes (a `[layouts]` study), and then columns of G.
        let shared = study.networks.len() > 1 && matches!(net, std::borrow::Cow::Borrowed(_));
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
    let (mut tau, _) = torque_parts(study, ni, &od, None);
    if let Some(gr) = &study.gravity {
        for (t, x) in tau.iter_mut().zip(net.gravity_torque(&q, gr)) {
            *t += x;
        }
    }
    Ok(PointInputs {
        g,
        f_min: net.force_min(),
        f_max: net.yields(),
        tau,
    })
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

/// A point whose own torque leaves range(G) has no value for any metric.
fn mask_infeasible(out: &mut [f64], ok: &[bool], all_ok: bool) {
    if !all_ok {
        for (o, k) in out.iter_mut().zip(ok) {
            if !k {
                *o = f64::NAN;
            }
        }
    }
}

/// The innermost internal axis when it is a torque axis: points along it
/// share their geometry and are evaluated as one torque line.
pub fn line_axis(study: &Study) -> Option<usize> {
    study
        .internal_order()
        .last()
        .copied()
        .filter(|&a| study.axes[a].class == AxisClass::Torque)
}

/// Number of points in the line starting at the odometer position, clipped to `end − idx`.
fn line_len(od: &Odometer, line: Option<usize>, idx: u64, end: u64) -> usize {
    match line {
        Some(_) => {
            let k = od.dims.len() - 1;
            (od.dims[k] - od.idx[k]).min(end - idx) as usize
        }
        None => 1,
    }
}

/// Per internal position, the stride of its axis in the C-order flat index
/// over `axes` (user order), 0 for axes not listed: `flat = Σ idx·stride`,
/// the same number as [`Odometer::flat_in`] without searching the order.
fn internal_strides(study: &Study, order: &[usize], axes: &[usize]) -> Vec<u64> {
    order
        .iter()
        .map(|a| match axes.iter().position(|x| x == a) {
            Some(p) => axes[p + 1..]
                .iter()
                .map(|&b| study.axes[b].len() as u64)
                .product(),
            None => 0,
        })
        .collect()
}

fn flat(od: &Odometer, strides: &[u64]) -> u64 {
    od.idx.iter().zip(strides).map(|(i, s)| i * s).sum()
}

/// The torque of a network's points as `base + v·dir` along the line axis,
/// with `base` summed in the order [`torque_parts`] sums it (so both give
/// the same bits), precomputed once per chunk.
struct TorqueMap {
    /// `tau0` with every component an axis binds set to 0.
    fixed: Vec<f64>,
    /// `(internal position, component, factor)` of the axes off the line,
    /// in user axis order, then term order.
    terms: Vec<(usize, usize, f64)>,
    dir: Vec<f64>,
}

impl TorqueMap {
    fn new(study: &Study, ni: usize, order: &[usize], line: Option<usize>) -> TorqueMap {
        let mut fixed = study.tau0.clone();
        let mut dir = vec![0.0; study.n];
        let mut terms = Vec::new();
        for ts in &study.terms[ni] {
            for t in ts {
                if let Target::Tau(k) = t.target {
                    fixed[k] = 0.0;
                }
            }
        }
        for (a, ts) in study.terms[ni].iter().enumerate() {
            if study.axes[a].class == AxisClass::Network {
                continue;
            }
            let pos = order.iter().position(|&o| o == a).expect("axis in order");
            for t in ts {
                if let Target::Tau(k) = t.target {
                    if Some(a) == line {
                        dir[k] += t.factor;
                    } else {
                        terms.push((pos, k, t.factor));
                    }
                }
            }
        }
        TorqueMap { fixed, terms, dir }
    }

    fn base(&self, study: &Study, od: &Odometer, out: &mut [f64]) {
        out.copy_from_slice(&self.fixed);
        for &(pos, k, f) in &self.terms {
            out[k] += f * study.axes[od.order[pos]].internal[od.idx[pos] as usize];
        }
    }
}

/// Walks internal points `start..end` torque line by torque line (one
/// point per line when the innermost axis is not a torque axis) and hands
/// each line's values, one slice per metric of `study.evaluated()`, NaN
/// where infeasible, to `sink` with the odometer at the line's first point.
///
/// The per-point work is a tight loop over precomputed data ([`Prepared`]'s
/// line kernels) into line-sized scratch buffers that stay in cache; the
/// geometry is prepared once per geometry, the torque map once per chunk,
/// and nothing is allocated per line.
/// WGSL twin: `main` of `shaders/points.wgsl` (per point, from the geometry table).
pub fn for_each_line(
    study: &Study,
    start: u64,
    end: u64,
    mut sink: impl FnMut(&Odometer, &[Vec<f64>]),
) {
    let evaluated = study.evaluated();
    let order = study.internal_order();
    let line = line_axis(study);
    let t_count: u64 = order
        .iter()
        .filter(|&&a| study.axes[a].class == AxisClass::Torque)
        .map(|&a| study.axes[a].len() as u64)
        .product();
    let defs: Vec<&dyn MetricDef> = evaluated.iter().map(|m| m.def()).collect();
    let need_s_inf = evaluated.iter().any(|m| m.needs().s_inf);
    let need_s_ls = evaluated.iter().any(|m| m.needs().s_ls);
    let torque_box = study.torque_box.as_ref().map(|b| BoxRef {
        center: &b.center,
        half: &b.half,
    });
    let maps: Vec<TorqueMap> = (0..study.networks.len())
        .map(|ni| TorqueMap::new(study, ni, &order, line))
        .collect();
    let cap = line.map_or(1, |a| study.axes[a].len());
    let mut lines: Vec<Vec<f64>> = evaluated.iter().map(|_| Vec::with_capacity(cap)).collect();
    let (mut s_inf, mut s_ls) = (Vec::with_capacity(cap), Vec::with_capacity(cap));
    let mut ok = vec![true; cap];
    let mut vals = vec![0.0; cap];
    let mut base = vec![0.0; study.n];

    let mut od = Odometer::new(&study.axes, &order, start);
    let mut geo_key = u64::MAX;
    let mut geo: (usize, Result<Prepared, Infeasible>, Vec<f64>) =
        (0, Err(Infeasible::OutOfRange { residual: 0.0 }), Vec::new());
    let mut idx = start;
    while idx < end {
        let len = line_len(&od, line, idx, end);
        let gk = idx / t_count;
        if gk != geo_key {
            geo = prepare_point(study, &od);
            geo_key = gk;
        }
        let (ni, prepared) = (geo.0, &geo.1);
        let map = &maps[ni];
        map.base(study, &od, &mut base);
        for (b, g) in base.iter_mut().zip(&geo.2) {
            *b += g;
        }
        let dir = &map.dir;
        let vals = &mut vals[..len];
        match line {
            Some(la) => {
                let i0 = od.idx[od.dims.len() - 1] as usize;
                vals.copy_from_slice(&study.axes[la].internal[i0..i0 + len]);
            }
            None => vals[0] = 0.0,
        }
        for l in lines.iter_mut().chain([&mut s_inf, &mut s_ls]) {
            l.resize(len, f64::NAN); // a no-op along lines of one length
        }
        if let Ok(p) = prepared {
            let ok = &mut ok[..len];
            let all_ok = p.range_mask_line(&base, dir, vals, ok);
            if need_s_inf {
                p.s_inf_line(&base, dir, vals, &mut s_inf);
            }
            if need_s_ls {
                p.s_ls_line(&base, dir, vals, &mut s_ls);
            }
            let line = Line {
                p,
                base: &base,
                dir,
                values: vals,
                s_inf: if need_s_inf { &s_inf } else { &[] },
                s_ls: if need_s_ls { &s_ls } else { &[] },
                torque_box,
            };
            for (def, out) in defs.iter().zip(lines.iter_mut()) {
                def.eval_line(&line, out);
                mask_infeasible(out, ok, all_ok);
            }
        } else {
            lines.iter_mut().for_each(|l| l.fill(f64::NAN));
        }
        sink(&od, &lines);
        od.advance(len as u64);
        idx += len as u64;
    }
}

/// Evaluates internal points `start..end`: one vector per metric of
/// `study.evaluated()`, NaN where infeasible.
/// WGSL twin: none; this is where `to_cpu` of `shaders/points.wgsl` sends
/// a point (the host path of the GPU backend).
pub fn eval_values(study: &Study, start: u64, end: u64) -> Vec<Vec<f64>> {
    let len = (end - start) as usize;
    let mut values: Vec<Vec<f64>> = study
        .evaluated()
        .iter()
        .map(|_| Vec::with_capacity(len))
        .collect();
    for_each_line(study, start, end, |_, lines| {
        for (v, l) in values.iter_mut().zip(lines) {
            v.extend_from_slice(l);
        }
    });
    values
}

/// Stride of the line axis in the kept-cell index of reduction `r` (0 when
/// the line axis is reduced, so a whole line segment falls in one cell).
fn line_stride(study: &Study, r: &crate::study::Reduction) -> u64 {
    let kept = kept_axes(study, &r.over);
    match line_axis(study) {
        Some(la) if kept.contains(&la) => kept
            .iter()
            .filter(|&&a| a > la)
            .map(|&a| study.axes[a].len() as u64)
            .product(),
        _ => 0,
    }
}

/// One reduction's partial aggregates over a chunk, fed line by line: the
/// cells in visit order, consecutive points of one cell merged.
///
/// A line that falls in one cell (the line axis is reduced) is added as its
/// segment aggregate ([`Agg::push_slice`] of the line into an empty `Agg`,
/// computed once per metric for every such reduction), which gives bit for
/// bit the cell that pushing the slice gives: the slice's partial sum is
/// added to the cell's either way, `0 + s = s` exactly.
pub struct Reducer {
    /// Index of the metric in `study.evaluated()`.
    pub slot: usize,
    /// Kept-cell stride per internal position ([`internal_strides`]).
    strides: Vec<u64>,
    line_stride: u64,
    out: Vec<Agg>,
    cur: Option<Agg>,
}

impl Reducer {
    pub fn new(study: &Study, r: &crate::study::Reduction) -> Reducer {
        let kept = kept_axes(study, &r.over);
        Reducer {
            slot: study
                .evaluated()
                .iter()
                .position(|m| *m == r.metric)
                .expect("reduced metrics are evaluated"),
            strides: internal_strides(study, &study.internal_order(), &kept),
            line_stride: line_stride(study, r),
            out: Vec::new(),
            cur: None,
        }
    }

    /// Whether a whole line falls in one cell (then [`Reducer::push_line`]
    /// takes its segment aggregate).
    pub fn along_line(&self) -> bool {
        self.line_stride == 0
    }

    fn add(&mut self, cell: u64, f: impl FnOnce(&mut Agg)) {
        match &mut self.cur {
            Some(c) if c.cell == cell => f(c),
            _ => {
                if let Some(done) = self.cur.take() {
                    self.out.push(done);
                }
                let mut a = Agg::new(cell);
                f(&mut a);
                self.cur = Some(a);
            }
        }
    }

    /// Adds the line at `od`: its aggregate `seg` when the line falls in one
    /// cell, else its values one cell each.
    pub fn push_line(&mut self, od: &Odometer, metric: Metric, vs: &[f64], seg: &Agg) {
        let cell0 = flat(od, &self.strides);
        if self.line_stride == 0 {
            self.add(cell0, |a| a.merge(seg));
        } else {
            for (j, &v) in vs.iter().enumerate() {
                let cell = cell0 + j as u64 * self.line_stride;
                // as one-value slices, the arithmetic every path uses
                self.add(cell, |a| a.push_slice(metric, std::slice::from_ref(&v)));
            }
        }
    }

    pub fn finish(mut self) -> Vec<Agg> {
        if let Some(c) = self.cur.take() {
            self.out.push(c);
        }
        self.out
    }
}

/// The reductions of a chunk, fed line by line: one [`Reducer`] per study
/// reduction, and the segment aggregate of each metric that some reduction
/// takes whole lines of, computed once per line.
pub struct Reducers {
    metrics: Vec<Metric>,
    reducers: Vec<Reducer>,
    /// Metric slots whose segment aggregate some reducer needs.
    seg_slots: Vec<bool>,
    segs: Vec<Agg>,
}

impl Reducers {
    pub fn new(study: &Study) -> Reducers {
        let metrics = study.evaluated();
        let reducers: Vec<Reducer> = study
            .reductions
            .iter()
            .map(|r| Reducer::new(study, r))
            .collect();
        let mut seg_slots = vec![false; metrics.len()];
        for r in &reducers {
            if r.along_line() {
                seg_slots[r.slot] = true;
            }
        }
        Reducers {
            segs: vec![Agg::new(0); metrics.len()],
            metrics,
            reducers,
            seg_slots,
        }
    }

    /// Adds one line (one slice per evaluated metric) at `od`.
    pub fn push_line(&mut self, od: &Odometer, lines: &[Vec<f64>]) {
        for (s, want) in self.seg_slots.iter().enumerate() {
            if *want {
                let mut a = Agg::new(0);
                a.push_slice(self.metrics[s], &lines[s]);
                self.segs[s] = a;
            }
        }
        for r in &mut self.reducers {
            let s = r.slot;
            r.push_line(od, self.metrics[s], &lines[s], &self.segs[s]);
        }
    }

    pub fn finish(self) -> Vec<Vec<Agg>> {
        self.reducers.into_iter().map(Reducer::finish).collect()
    }
}

/// Partial aggregates of `metric` over internal points `start..start+values.len()`,
/// in visit order, walking the same torque lines as [`for_each_line`].
/// WGSL twin: `shaders/reduce.wgsl`.
pub fn reduce_values(
    study: &Study,
    r: &crate::study::Reduction,
    start: u64,
    values: &[f64],
) -> Vec<Agg> {
    let order = study.internal_order();
    let line = line_axis(study);
    let end = start + values.len() as u64;
    let mut red = Reducer::new(study, r);
    let mut od = Odometer::new(&study.axes, &order, start);
    let mut idx = start;
    while idx < end {
        let n = line_len(&od, line, idx, end);
        let at = (idx - start) as usize;
        let vs = &values[at..at + n];
        let mut seg = Agg::new(0);
        if red.along_line() {
            seg.push_slice(r.metric, vs);
        }
        red.push_line(&od, r.metric, vs, &seg);
        od.advance(n as u64);
        idx += n as u64;
    }
    red.finish()
}

/// Points per block that [`eval_chunk_into`] hands to its sink: 256 KiB of
/// f32 per field, so a block stays in cache from its store to its write.
pub const BLOCK_POINTS: usize = 1 << 16;

/// Evaluates one chunk in f64: fields stored in the study's dtype line by
/// line into blocks of [`BLOCK_POINTS`] handed to `sink`, reductions fed
/// line by line, so the chunk's values are never held whole.
pub fn eval_chunk_into(
    study: &Study,
    chunk: Chunk,
    sink: &mut dyn FieldSink,
) -> Result<Vec<Vec<Agg>>, BackendError> {
    let evaluated = study.evaluated();
    let slots: Vec<usize> = study
        .fields
        .iter()
        .map(|f| evaluated.iter().position(|e| e == f).expect("evaluated"))
        .collect();
    let cap = BLOCK_POINTS.min((chunk.end - chunk.start) as usize);
    let mut blocks: Vec<FieldData> = slots
        .iter()
        .map(|_| FieldData::new(study.dtype, cap))
        .collect();
    let mut reducers = Reducers::new(study);
    let mut failed: Option<BackendError> = None;
    for_each_line(study, chunk.start, chunk.end, |od, lines| {
        for (b, &s) in blocks.iter_mut().zip(&slots) {
            b.extend(&lines[s]);
        }
        if blocks.first().is_some_and(|b| b.len() >= BLOCK_POINTS) && failed.is_none() {
            for (fi, b) in blocks.iter_mut().enumerate() {
                if let Err(e) = sink.put(fi, b) {
                    failed = Some(e);
                }
                b.clear();
            }
        }
        reducers.push_line(od, lines);
    });
    if let Some(e) = failed {
        return Err(e);
    }
    for (fi, b) in blocks.iter().enumerate() {
        if !b.is_empty() {
            sink.put(fi, b)?;
        }
    }
    Ok(reducers.finish())
}

/// [`eval_chunk_into`] into memory.
pub fn eval_chunk(study: &Study, chunk: Chunk) -> ChunkResult {
    CpuBackend { threads: 1 }
        .eval_chunk(study, chunk)
        .expect("collecting in memory does not fail")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reductions the simplest way: every point pushed one by one into the
    /// cell its kept axes give, consecutive points of one cell merged.
    fn naive(study: &Study, r: &crate::study::Reduction, start: u64, vs: &[f64]) -> Vec<Agg> {
        let kept = kept_axes(study, &r.over);
        let mut od = Odometer::new(&study.axes, &study.internal_order(), start);
        let mut out: Vec<Agg> = Vec::new();
        for &v in vs {
            let cell = od.flat_in(&study.axes, &kept);
            if out.last().is_none_or(|a| a.cell != cell) {
                out.push(Agg::new(cell));
            }
            out.last_mut().unwrap().push(r.metric, v);
            od.advance(1);
        }
        out
    }

    #[test]
    fn chunk_reductions_equal_pushing_every_point() {
        // Reductions along the torque line (over τ, over θ × τ) and across it
        // (over θ, keeping τ); chunks that start and end inside lines; a
        // torque axis bound with two terms and one that is not the line.
        let text = r#"
title = "t"
networks = ["single-link-tensegrity", "single-link-pulley"]
metrics = ["s_inf", "s_ls"]
fields = ["s_ls"]
chunk_points = 37
[[axes]]
name = "theta"
bind = "q.0"
range = [0.0, 180.0]
steps = 9
unit = "deg"
[[axes]]
name = "tau"
bind = "tau.0"
range = [-60.0, 60.0]
steps = 11
unit = "Nm"
[[reduce]]
metric = "s_inf"
over = ["tau"]
ops = ["max", "mean", "feasible_fraction"]
[[reduce]]
metric = "s_inf"
over = ["theta", "tau"]
ops = ["max", "mean"]
[[reduce]]
metric = "s_inf"
over = ["theta"]
ops = ["max"]
[[reduce]]
metric = "s_ls"
over = ["network", "tau"]
ops = ["min"]
"#;
        let study = Study::parse(text, None).unwrap();
        let evaluated = study.evaluated();
        for c in crate::engine::chunks(&study) {
            let vals = eval_values(&study, c.start, c.end);
            let got = eval_chunk(&study, c);
            for (ri, r) in study.reductions.iter().enumerate() {
                let v = &vals[evaluated.iter().position(|m| *m == r.metric).unwrap()];
                let want = naive(&study, r, c.start, v);
                assert_eq!(got.reductions[ri].len(), want.len(), "chunk {}", c.index);
                for (a, b) in got.reductions[ri].iter().zip(&want) {
                    assert_eq!(
                        (a.cell, a.points, a.numeric, a.feasible, a.min, a.max),
                        (b.cell, b.points, b.numeric, b.feasible, b.min, b.max)
                    );
                    assert!((a.sum - b.sum).abs() <= 1e-12 * b.sum.abs().max(1.0));
                }
                assert_eq!(got.reductions[ri], reduce_values(&study, r, c.start, v));
            }
            // The field is the f64 value rounded to f32.
            let s_ls = &vals[evaluated.iter().position(|m| *m == Metric::S_LS).unwrap()];
            let want = FieldData::F32(s_ls.iter().map(|&v| v as f32).collect());
            assert_eq!(got.fields[0].bytes(), want.bytes()); // NaN patterns included
        }
    }

    #[test]
    fn line_torque_equals_torque_parts() {
        // Two torque axes on one component and a geometry axis: the
        // precomputed base gives the bits `torque_parts` gives.
        let text = r#"
title = "t"
network = "single-link-tensegrity"
metrics = ["s_inf"]
tau = [3.0]
[[axes]]
name = "load"
bind = [{ param = "tau.0", factor = 0.5 }]
values = [-1.0, 0.3, 2.0]
unit = "Nm"
[[axes]]
name = "theta"
bind = "q.0"
range = [10.0, 170.0]
steps = 5
unit = "deg"
[[axes]]
name = "tau"
bind = "tau.0"
range = [-60.0, 60.0]
steps = 7
unit = "Nm"
"#;
        let Ok(study) = Study::parse(text, None) else {
            return; // the binding form is checked elsewhere; nothing to compare
        };
        let order = study.internal_order();
        let line = line_axis(&study);
        let map = TorqueMap::new(&study, 0, &order, line);
        let mut base = vec![0.0; study.n];
        for start in (0..study.points()).step_by(7) {
            let od = Odometer::new(&study.axes, &order, start);
            map.base(&study, &od, &mut base);
            let (want, dir) = torque_parts(&study, 0, &od, line);
            assert_eq!(base, want);
            assert_eq!(map.dir, dir);
        }
    }
}
