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
) -> (usize, Result<(crate::model::Network, Vec<f64>), Infeasible>) {
    let net_axis = study
        .axes
        .iter()
        .position(|a| a.class == AxisClass::Network);
    let ni = net_axis.map(|a| od.axis_index(a) as usize).unwrap_or(0);
    let mut q = study.q0.clone();
    let mut q_bound = vec![false; study.n];
    let mut params: Vec<(Param, f64)> = Vec::new();
    for (a, terms) in study.terms[ni].iter().enumerate() {
        if study.axes[a].class == AxisClass::Network {
            continue;
        }
        let v = study.axes[a].internal[od.axis_index(a) as usize];
        for t in terms {
            match t.target {
                Target::Q(k) => {
                    if !q_bound[k] {
                        q_bound[k] = true;
                        q[k] = 0.0;
                    }
                    q[k] += t.factor * v;
                }
                Target::Param(p) => match params.iter_mut().find(|(pp, _)| *pp == p) {
                    Some((_, acc)) => *acc += t.factor * v,
                    None => params.push((p, t.factor * v)),
                },
                Target::Tau(_) => {}
            }
        }
    }
    let mut net = study.networks[ni].clone();
    for (p, v) in &params {
        p.apply(&mut net, *v);
    }
    // A parameter value the model cannot take (e.g. a negative length) is a
    // point without a value, like a degenerate tendon.
    match net.validate() {
        Ok(()) => (ni, Ok((net, q))),
        Err(e) => (ni, Err(Infeasible::InvalidModel(e))),
    }
}

/// The geometry of one grid point: the network index, `G` prepared or why not.
pub fn prepare_point(study: &Study, od: &Odometer) -> (usize, Result<Prepared, Infeasible>) {
    let (ni, model) = point_model(study, od);
    let prepared = model.and_then(|(net, q)| {
        net.coupling(&q)
            .map(|g| Prepared::new(&g, &net.yields()))
            .map_err(Infeasible::from)
    });
    (ni, prepared)
}

/// The inputs of the saturation maths at grid point `flat` (C order over the
/// study's axes): `G`, the yields and `τ`; for checks that re-evaluate a
/// point independently (`taut verify`, tests).
pub fn point_inputs(
    study: &Study,
    flat: u64,
) -> Result<(nalgebra::DMatrix<f64>, Vec<f64>, Vec<f64>), Infeasible> {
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

struct ReduceState {
    kept: Vec<usize>,
    /// Stride of the line axis in the kept-cell index (0 when it is reduced).
    line_stride: u64,
    out: Vec<Agg>,
    cur: Option<Agg>,
}

/// Evaluates one chunk in f64.
pub fn eval_chunk(study: &Study, chunk: Chunk) -> ChunkResult {
    let evaluated = study.evaluated();
    let order = study.internal_order();
    let line_axis = order
        .last()
        .copied()
        .filter(|&a| study.axes[a].class == AxisClass::Torque);
    let t_count: u64 = order
        .iter()
        .filter(|&&a| study.axes[a].class == AxisClass::Torque)
        .map(|&a| study.axes[a].len() as u64)
        .product();
    let len = (chunk.end - chunk.start) as usize;
    let mut fields: Vec<Vec<f64>> = study
        .fields
        .iter()
        .map(|_| Vec::with_capacity(len))
        .collect();
    let mut reds: Vec<ReduceState> = study
        .reductions
        .iter()
        .map(|r| {
            let kept = kept_axes(study, &r.over);
            let line_stride = match line_axis {
                Some(la) if kept.contains(&la) => kept
                    .iter()
                    .filter(|&&a| a > la)
                    .map(|&a| study.axes[a].len() as u64)
                    .product(),
                _ => 0,
            };
            ReduceState {
                kept,
                line_stride,
                out: Vec::new(),
                cur: None,
            }
        })
        .collect();

    let needs = |m: Metric| evaluated.contains(&m);
    let need_s_inf = needs(Metric::SInf) || needs(Metric::Ratio) || needs(Metric::Margin);
    let need_s_ls = needs(Metric::SLs) || needs(Metric::Ratio);

    let mut od = Odometer::new(&study.axes, &order, chunk.start);
    let mut geo_key = u64::MAX;
    let mut geo: (usize, Result<Prepared, Infeasible>) =
        (0, Err(Infeasible::OutOfRange { residual: 0.0 }));
    let (mut s_inf, mut s_ls, mut ok, mut vals) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut per_metric: Vec<Vec<f64>> = vec![Vec::new(); evaluated.len()];
    let mut tau = vec![0.0; study.n];

    let mut idx = chunk.start;
    while idx < chunk.end {
        let line_len = match line_axis {
            Some(_) => {
                let k = od.dims.len() - 1;
                (od.dims[k] - od.idx[k]).min(chunk.end - idx)
            }
            None => 1,
        } as usize;
        let gk = idx / t_count;
        if gk != geo_key {
            geo = prepare_point(study, &od);
            geo_key = gk;
        }
        let (ni, prepared) = (&geo.0, &geo.1);
        let (base, dir) = torque_parts(study, *ni, &od, line_axis);
        vals.clear();
        match line_axis {
            Some(la) => {
                let i0 = od.idx[od.dims.len() - 1] as usize;
                vals.extend_from_slice(&study.axes[la].internal[i0..i0 + line_len]);
            }
            None => vals.push(0.0),
        }
        for pm in per_metric.iter_mut() {
            pm.clear();
            pm.resize(line_len, f64::NAN);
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
                let out = &mut per_metric[mi];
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
                                    let center: Vec<f64> =
                                        tau.iter().zip(&b.center).map(|(t, c)| t + c).collect();
                                    if *m == Metric::WorstCase {
                                        p.worst_case(&center, &b.half).unwrap_or(f64::NAN)
                                    } else {
                                        p.alpha(&center, &b.half)
                                    }
                                }
                            };
                        }
                    }
                }
                mask_infeasible(out, &ok, all_ok);
            }
        }
        for (fi, f) in study.fields.iter().enumerate() {
            let mi = evaluated
                .iter()
                .position(|m| m == f)
                .expect("field is evaluated");
            fields[fi].extend_from_slice(&per_metric[mi]);
        }
        for (ri, r) in study.reductions.iter().enumerate() {
            let st = &mut reds[ri];
            let mi = evaluated
                .iter()
                .position(|m| *m == r.metric)
                .expect("reduced metric is evaluated");
            let cell0 = od.flat_in(&study.axes, &st.kept);
            let vs = &per_metric[mi];
            if st.line_stride == 0 {
                // The whole line falls in one cell.
                match &mut st.cur {
                    Some(c) if c.cell == cell0 => c.push_slice(r.metric, vs),
                    cur => {
                        if let Some(done) = cur.take() {
                            st.out.push(done);
                        }
                        let mut a = Agg::new(cell0);
                        a.push_slice(r.metric, vs);
                        *cur = Some(a);
                    }
                }
                continue;
            }
            for (j, &v) in vs.iter().enumerate() {
                let cell = cell0 + j as u64 * st.line_stride;
                match &mut st.cur {
                    Some(c) if c.cell == cell => c.push(r.metric, v),
                    cur => {
                        if let Some(done) = cur.take() {
                            st.out.push(done);
                        }
                        let mut a = Agg::new(cell);
                        a.push(r.metric, v);
                        *cur = Some(a);
                    }
                }
            }
        }
        od.advance(line_len as u64);
        idx += line_len as u64;
    }
    let reductions = reds
        .into_iter()
        .map(|mut st| {
            if let Some(c) = st.cur.take() {
                st.out.push(c);
            }
            st.out
        })
        .collect();
    ChunkResult {
        index: chunk.index,
        fields,
        reductions,
    }
}
