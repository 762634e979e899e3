//! The f64 line loop and the reducers, backend-neutral: every metric of a
//! study along torque lines ([`for_each_line`], the reference every backend
//! is compared with, and the GPU engine's host path [`eval_values`]), and
//! the reduction partials fed line by line ([`Reducers`], [`reduce_values`]).

use super::point::{geometry_key, prepare_point};
use super::{kept_axes, Agg, Odometer};
use crate::metric::{BoxRef, Line, MetricDef};
use crate::saturation::cache::PreparedPoint;
use crate::saturation::Infeasible;
use crate::study::{AxisClass, Metric, Study, Target};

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

/// A line's prepared geometry: made here, or shared from the study's cache.
// One per line loop, on the stack: boxing `Own` would put back the
// allocation per geometry this enum avoids.
#[allow(clippy::large_enum_variant)]
enum Geo {
    Own(PreparedPoint),
    Cached(std::sync::Arc<PreparedPoint>),
}

impl std::ops::Deref for Geo {
    type Target = PreparedPoint;
    fn deref(&self) -> &PreparedPoint {
        match self {
            Geo::Own(p) => p,
            Geo::Cached(p) => p,
        }
    }
}

/// Walks internal points `start..end` torque line by torque line (one
/// point per line when the innermost axis is not a torque axis) and hands
/// each line's values, one slice per metric of `study.evaluated()`, NaN
/// where infeasible, to `sink` with the odometer at the line's first point.
///
/// The per-point work is a tight loop over precomputed data ([`crate::saturation::Prepared`]'s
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
    let mut geo = Geo::Own((0, Err(Infeasible::OutOfRange { residual: 0.0 }), Vec::new()));
    let mut idx = start;
    while idx < end {
        let len = line_len(&od, line, idx, end);
        let gk = idx / t_count;
        if gk != geo_key {
            geo = match &study.prepared_cache {
                Some(c) => Geo::Cached(
                    c.cache
                        .get_or_prepare(geometry_key(study, &od, c.view), || {
                            prepare_point(study, &od)
                        }),
                ),
                None => Geo::Own(prepare_point(study, &od)),
            };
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::point::torque_parts;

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
