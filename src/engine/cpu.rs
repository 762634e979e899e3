//! The CPU backend: f64, one rayon task per chunk, the reference every other
//! backend is compared with.
//!
//! Inside a chunk the points are walked in internal order. The geometry
//! (network, configuration, parameters → `G` → [`Prepared`]) is rebuilt only
//! when a geometry axis moves; along the innermost torque axis the torque is
//! the line `τ = base + v·dir` and `S∞`, `S₂` use the line kernels of
//! [`Prepared`], which vectorise.

use super::{kept_axes, Agg, Backend, BackendError, Chunk, ChunkResult, Odometer};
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

    fn eval_chunk(&self, study: &Study, chunk: Chunk) -> Result<ChunkResult, BackendError> {
        Ok(eval_chunk(study, chunk))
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
pub fn prepare_point(study: &Study, od: &Odometer) -> (usize, Result<Prepared, Infeasible>) {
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
    let prepared = set.network(study, ni).and_then(|net| {
        set.turn(&net, q);
        // Several networks, this one the study's own: they may share bars
        // and nodes (a `[layouts]` study), and then columns of G.
        let shared = study.networks.len() > 1 && matches!(net, std::borrow::Cow::Borrowed(_));
        prepare_network(&net, q, shared)
    });
    (ni, prepared)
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
        _ => net
            .coupling(q)
            .map(|g| Prepared::new(&g, &net.yields()))
            .map_err(Infeasible::from),
    }
}

/// `(G, yields, τ)` of one grid point.
pub type PointInputs = (nalgebra::DMatrix<f64>, Vec<f64>, Vec<f64>);

/// The inputs of the saturation maths at grid point `flat` (C order over the
/// study's axes): `G`, the yields and `τ`; for checks that re-evaluate a
/// point independently (`taut verify`, tests).
pub fn point_inputs(study: &Study, flat: u64) -> Result<PointInputs, Infeasible> {
    let user: Vec<usize> = (0..study.axes.len()).collect();
    let od = Odometer::new(&study.axes, &user, flat);
    let (ni, model) = point_model(study, &od);
    let (net, q) = model?;
    let g = net.coupling(&q)?;
    let (tau, _) = torque_parts(study, ni, &od, None);
    Ok((g, net.yields(), tau))
}

/// The torque at the odometer's point without the contribution of axis
/// `skip` (the line axis), and the direction that axis moves it in.
pub fn torque_parts(
    study: &Study,
    ni: usize,
    od: &Odometer,
    skip: Option<usize>,
) -> (Vec<f64>, Vec<f64>) {
    let n = study.n;
    let mut tau = study.tau0.clone();
    let mut dir = vec![0.0; n];
    // Components bound by any axis start from 0 instead of `tau0`.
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
        for t in terms {
            if let Target::Tau(k) = t.target {
                if Some(a) == skip {
                    dir[k] += t.factor;
                } else {
                    tau[k] += t.factor * study.axes[a].internal[od.axis_index(a) as usize];
                }
            }
        }
    }
    (tau, dir)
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

/// Evaluates internal points `start..end`: one vector per metric of
/// `study.evaluated()`, NaN where infeasible.
pub fn eval_values(study: &Study, start: u64, end: u64) -> Vec<Vec<f64>> {
    let evaluated = study.evaluated();
    let order = study.internal_order();
    let line = line_axis(study);
    let t_count: u64 = order
        .iter()
        .filter(|&&a| study.axes[a].class == AxisClass::Torque)
        .map(|&a| study.axes[a].len() as u64)
        .product();
    let len = (end - start) as usize;
    let mut values: Vec<Vec<f64>> = evaluated.iter().map(|_| Vec::with_capacity(len)).collect();
    let needs = |m: Metric| evaluated.contains(&m);
    let need_s_inf = needs(Metric::SInf) || needs(Metric::Ratio) || needs(Metric::Margin);
    let need_s_ls = needs(Metric::SLs) || needs(Metric::Ratio);

    let mut od = Odometer::new(&study.axes, &order, start);
    let mut geo_key = u64::MAX;
    let mut geo: (usize, Result<Prepared, Infeasible>) =
        (0, Err(Infeasible::OutOfRange { residual: 0.0 }));
    let (mut s_inf, mut s_ls, mut ok, mut vals) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut tau = vec![0.0; study.n];

    let mut idx = start;
    while idx < end {
        let line_len = line_len(&od, line, idx, end);
        let gk = idx / t_count;
        if gk != geo_key {
            geo = prepare_point(study, &od);
            geo_key = gk;
        }
        let (ni, prepared) = (&geo.0, &geo.1);
        let (base, dir) = torque_parts(study, *ni, &od, line);
        vals.clear();
        match line {
            Some(la) => {
                let i0 = od.idx[od.dims.len() - 1] as usize;
                vals.extend_from_slice(&study.axes[la].internal[i0..i0 + line_len]);
            }
            None => vals.push(0.0),
        }
        // This line's values go straight into the tails of `values`.
        let at = values.first().map_or(0, Vec::len);
        for v in values.iter_mut() {
            v.resize(at + line_len, f64::NAN);
        }
        if let Ok(p) = prepared {
            ok.resize(line_len, true);
            p.range_mask_line(&base, &dir, &vals, &mut ok);
            if need_s_inf {
                s_inf.resize(line_len, 0.0);
                p.s_inf_line(&base, &dir, &vals, &mut s_inf);
            }
            if need_s_ls {
                s_ls.resize(line_len, 0.0);
                p.s_ls_line(&base, &dir, &vals, &mut s_ls);
            }
            let all_ok = ok.iter().all(|&o| o);
            for (mi, m) in evaluated.iter().enumerate() {
                let out = &mut values[mi][at..];
                match m {
                    Metric::SInf => out.copy_from_slice(&s_inf),
                    Metric::SLs => out.copy_from_slice(&s_ls),
                    Metric::Ratio => {
                        for (o, (a, b)) in out.iter_mut().zip(s_inf.iter().zip(&s_ls)) {
                            *o = if *a == 0.0 {
                                if *b == 0.0 {
                                    1.0
                                } else {
                                    f64::INFINITY
                                }
                            } else {
                                b / a
                            };
                        }
                    }
                    Metric::Margin => {
                        for (o, a) in out.iter_mut().zip(&s_inf) {
                            *o = p.margin(*a);
                        }
                    }
                    Metric::WorstCase | Metric::Alpha | Metric::BoundLs => {
                        for j in 0..line_len {
                            for k in 0..study.n {
                                tau[k] = base[k] + vals[j] * dir[k];
                            }
                            out[j] = match m {
                                Metric::BoundLs => p.ls_bound(&tau),
                                _ => {
                                    let b = study.torque_box.as_ref().expect("validated");
                                    // The box centre τ + c, on the stack for small n.
                                    let mut stack = [0.0; 16];
                                    let mut heap = Vec::new();
                                    let center: &mut [f64] = if study.n <= stack.len() {
                                        &mut stack[..study.n]
                                    } else {
                                        heap.resize(study.n, 0.0);
                                        &mut heap
                                    };
                                    for ((o, t), c) in center.iter_mut().zip(&tau).zip(&b.center) {
                                        *o = t + c;
                                    }
                                    if *m == Metric::WorstCase {
                                        p.worst_case(center, &b.half).unwrap_or(f64::NAN)
                                    } else {
                                        p.alpha(center, &b.half)
                                    }
                                }
                            };
                        }
                    }
                }
                mask_infeasible(out, &ok, all_ok);
            }
        }
        od.advance(line_len as u64);
        idx += line_len as u64;
    }
    values
}

/// Partial aggregates of `metric` over internal points `start..start+values.len()`,
/// in visit order, walking the same torque lines as [`eval_values`] so a
/// line that falls in one cell is pushed as one slice.
pub fn reduce_values(
    study: &Study,
    r: &crate::study::Reduction,
    start: u64,
    values: &[f64],
) -> Vec<Agg> {
    reduce_values_with(study, r, start, values, None)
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

/// The aggregate of each torque-line segment of `values` (internal points
/// from `start`), in visit order: what [`reduce_values`] pushes as one slice
/// when the line axis is reduced, computed once for every reduction of the
/// same metric. Merging it gives bit for bit the same cell as pushing the
/// slice ([`Agg::push_slice`] adds the slice's partial sums to the cell's).
pub fn line_aggs(study: &Study, metric: Metric, start: u64, values: &[f64]) -> Vec<Agg> {
    let order = study.internal_order();
    let line = line_axis(study);
    let end = start + values.len() as u64;
    let mut od = Odometer::new(&study.axes, &order, start);
    let mut out = Vec::new();
    let mut idx = start;
    while idx < end {
        let n = line_len(&od, line, idx, end);
        let at = (idx - start) as usize;
        let mut a = Agg::new(0);
        a.push_slice(metric, &values[at..at + n]);
        out.push(a);
        od.advance(n as u64);
        idx += n as u64;
    }
    out
}

/// [`reduce_values`], taking the line segments' aggregates from `lines`
/// ([`line_aggs`] of the same values) when the line axis is reduced.
pub fn reduce_values_with(
    study: &Study,
    r: &crate::study::Reduction,
    start: u64,
    values: &[f64],
    lines: Option<&[Agg]>,
) -> Vec<Agg> {
    let order = study.internal_order();
    let line = line_axis(study);
    let kept = kept_axes(study, &r.over);
    let line_stride = line_stride(study, r);
    let end = start + values.len() as u64;
    let mut od = Odometer::new(&study.axes, &order, start);
    let mut out: Vec<Agg> = Vec::new();
    let mut cur: Option<Agg> = None;
    // Adds a slice of values, or a segment's aggregate, to cell `cell`.
    let mut push = |cur: &mut Option<Agg>, cell: u64, vs: &[f64], seg: Option<&Agg>| {
        let add = |a: &mut Agg| match seg {
            Some(s) => a.merge(s),
            None => a.push_slice(r.metric, vs),
        };
        match cur {
            Some(c) if c.cell == cell => add(c),
            _ => {
                if let Some(done) = cur.take() {
                    out.push(done);
                }
                let mut a = Agg::new(cell);
                add(&mut a);
                *cur = Some(a);
            }
        }
    };
    let mut idx = start;
    let mut seg = 0;
    while idx < end {
        let n = line_len(&od, line, idx, end);
        let at = (idx - start) as usize;
        let vs = &values[at..at + n];
        let cell0 = od.flat_in(&study.axes, &kept);
        if line_stride == 0 {
            push(&mut cur, cell0, vs, lines.map(|l| &l[seg]));
        } else {
            for (j, v) in vs.iter().enumerate() {
                push(
                    &mut cur,
                    cell0 + j as u64 * line_stride,
                    std::slice::from_ref(v),
                    None,
                );
            }
        }
        od.advance(n as u64);
        idx += n as u64;
        seg += 1;
    }
    if let Some(c) = cur.take() {
        out.push(c);
    }
    out
}

/// Evaluates one chunk in f64.
pub fn eval_chunk(study: &Study, chunk: Chunk) -> ChunkResult {
    let evaluated = study.evaluated();
    let mut values = eval_values(study, chunk.start, chunk.end);
    let slot = |m: &Metric| evaluated.iter().position(|e| e == m).expect("evaluated");
    // Line-segment aggregates, once per metric that two or more reductions
    // reduce along the line axis (e.g. S∞ over τ and over θ × τ).
    let along: Vec<bool> = study
        .reductions
        .iter()
        .map(|r| line_stride(study, r) == 0)
        .collect();
    let mut lines: Vec<(Metric, Vec<Agg>)> = Vec::new();
    for r in &study.reductions {
        let shared = study
            .reductions
            .iter()
            .zip(&along)
            .filter(|(o, &a)| a && o.metric == r.metric)
            .count();
        if shared >= 2 && !lines.iter().any(|(m, _)| *m == r.metric) {
            let v = &values[slot(&r.metric)];
            lines.push((r.metric, line_aggs(study, r.metric, chunk.start, v)));
        }
    }
    let reductions = study
        .reductions
        .iter()
        .zip(&along)
        .map(|(r, &a)| {
            let l = lines
                .iter()
                .find(|(m, _)| *m == r.metric)
                .filter(|_| a)
                .map(|(_, a)| a.as_slice());
            reduce_values_with(study, r, chunk.start, &values[slot(&r.metric)], l)
        })
        .collect();
    // Every field is a distinct evaluated metric: move the vectors out.
    let fields = study
        .fields
        .iter()
        .map(|f| std::mem::take(&mut values[slot(f)]))
        .collect();
    ChunkResult {
        index: chunk.index,
        fields,
        reductions,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shared_line_aggregates_give_the_same_cells_as_slices() {
        // Two S∞ reductions along the torque line (over τ, and over θ × τ)
        // plus one that keeps τ; chunks that start and end inside lines.
        let text = r#"
title = "t"
networks = ["single-link-tensegrity", "single-link-pulley"]
metrics = ["s_inf"]
fields = []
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
"#;
        let study = Study::parse(text, None).unwrap();
        let total = study.points();
        let mut start = 0;
        while start < total {
            let end = (start + 37).min(total);
            let v = &eval_values(&study, start, end)[0];
            let lines = line_aggs(&study, Metric::SInf, start, v);
            for r in &study.reductions {
                let plain = reduce_values(&study, r, start, v);
                if line_stride(&study, r) == 0 {
                    let shared = reduce_values_with(&study, r, start, v, Some(&lines));
                    assert_eq!(plain, shared, "chunk at {start}");
                }
            }
            let c = eval_chunk(
                &study,
                crate::engine::Chunk {
                    index: 0,
                    start,
                    end,
                },
            );
            for (ri, r) in study.reductions.iter().enumerate() {
                assert_eq!(c.reductions[ri], reduce_values(&study, r, start, v));
            }
            start = end;
        }
    }
}
