//! One point of a view: `S∞`, `S₂`, `μ`, both tension vectors (the same
//! f64 maths as `taut eval`), the network drawn there with its tendons
//! coloured by tension (the `taut draw` view), and the admissible torque
//! set `G·[0, f_y]` around the point's `τ` with the required torque box.

use super::view::{slice, At, Held, Limits};
use super::ExploreError;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use taut_core::engine::point::{point_model, point_torque};
use taut_core::engine::Odometer;
use taut_core::saturation::{self, Infeasible, Prepared};
use taut_core::study::{AxisClass, Study};
use taut_plot::levels::level_curves;
use taut_plot::schema::AxisView;
use taut_plot::slice::Grid2;

/// `POST /api/point`.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointRequest {
    /// Every axis (missing ones as in a map: the middle value, network 0).
    #[serde(default)]
    pub at: BTreeMap<String, At>,
    /// The two torque components of the admissible-set slice (n ≥ 2);
    /// default: the torque components the study sweeps, else 0 and 1.
    #[serde(default)]
    pub plane: Option<[usize; 2]>,
    /// Width and height of the `taut draw` picture in `svg` (px); none
    /// drawn without it.
    #[serde(default)]
    pub draw: Option<[u32; 2]>,
    /// The network edited, as in a map request.
    #[serde(default)]
    pub edit: super::edit::Edit,
}

/// The admissible torque set at a point: `{G t : 0 ≤ t ≤ f_y}` — for
/// n = 1 an interval; for n ≥ 2 its slice through `τ` in the plane of
/// torque components `i`, `j` (the whole zonotope when n = 2), as the
/// curve `S∞ = 1` (`S∞ ≤ 1` exactly when a tension in `[0, f_y]` gives the
/// torque, MATH.md §2).
#[derive(Clone, Debug, Serialize)]
pub struct Admissible {
    /// Torque components shown (one for n = 1).
    pub components: Vec<usize>,
    /// Per shown component: the projection of the whole set,
    /// `[Σ min(0, G_ik f_k), Σ max(0, G_ik f_k)]` (exact).
    pub bounds: Vec<[f64; 2]>,
    /// n ≥ 2: the boundary of the slice, polylines of `(τ_i, τ_j)`.
    pub paths: Vec<Vec<[f64; 2]>>,
    /// The point's torque in the shown components.
    pub tau: Vec<f64>,
    /// The required torque box around it, per shown component (`worst_case`, `alpha`).
    pub torque_box: Option<Vec<[f64; 2]>>,
}

#[derive(Clone, Debug, Serialize)]
pub struct PointInfo {
    pub held: Vec<Held>,
    pub network: String,
    /// The network at this point (axis parameters applied), as a network
    /// TOML file: `taut eval` of it with `q`, `tau` gives these numbers.
    pub network_toml: String,
    pub q: Vec<f64>,
    pub tau: Vec<f64>,
    pub fy: Vec<f64>,
    pub rank: Option<usize>,
    pub s_inf: Option<f64>,
    pub s_ls: Option<f64>,
    pub margin: Option<f64>,
    pub t_inf: Option<Vec<f64>>,
    pub t_ls: Option<Vec<f64>>,
    pub feasible: bool,
    /// Why there is no value (the point is infeasible), if so.
    pub infeasible: Option<String>,
    pub tendons: Vec<String>,
    /// The network drawn at this configuration as `taut draw` does (SVG,
    /// when the request gives `draw`).
    pub svg: String,
    /// The network at this configuration as data, with its drag handles
    /// (what the page draws; `None` for a multibody network).
    pub scene: Option<super::scene::Scene>,
    pub admissible: Option<Admissible>,
}

pub fn point(
    study: &Study,
    req: &PointRequest,
    limits: &Limits,
) -> Result<PointInfo, ExploreError> {
    super::view::check_at(&req.at, study.axes.len())?;
    req.edit.check()?;
    let sl = slice(study, [None, None], &req.at, &req.edit, limits)?;
    let s = &sl.study;
    let user: Vec<usize> = (0..s.axes.len()).collect();
    let od = Odometer::new(&s.axes, &user, 0);
    let (ni, model) = point_model(s, &od);
    let net_name = s.networks[0].name().to_string();
    let tendons: Vec<String> = s.networks[0]
        .tendon_names()
        .into_iter()
        .map(String::from)
        .collect();
    let (net, q) = match model {
        Ok(m) => m,
        Err(why) => {
            return Ok(PointInfo {
                held: sl.held,
                network: net_name,
                network_toml: String::new(),
                q: Vec::new(),
                tau: Vec::new(),
                fy: Vec::new(),
                rank: None,
                s_inf: None,
                s_ls: None,
                margin: None,
                t_inf: None,
                t_ls: None,
                feasible: false,
                infeasible: Some(why.to_string()),
                tendons,
                svg: String::new(),
                scene: None,
                admissible: None,
            })
        }
    };
    // What `point_inputs` gives, from the model already built here.
    let tau = point_torque(s, ni, &od, &net, &q);
    let (fy, f_min) = (net.yields(), net.force_min());
    let eval = net
        .coupling(&q)
        .map_err(Infeasible::from)
        .and_then(|g| saturation::evaluate_range(&g, &f_min, &fy, &tau));
    // The `taut draw` picture only when asked for (the page draws the
    // scene); multibody networks are not drawn.
    let svg = match (&net, req.draw) {
        (taut_core::model::AnyNetwork::Bodies(_), _) | (_, None) => String::new(),
        (_, Some(size)) => {
            taut_plot::check_size(size[0], size[1])
                .map_err(|e| ExploreError::BadSize(e.to_string()))?;
            draw_svg(&net, &q, &tau, size)?
        }
    };
    let admissible = match &eval {
        Ok(e) => Some(admissible(study, s, &e.g, (&f_min, &fy), &tau, req.plane)?),
        Err(_) => None,
    };
    let network_toml = taut_core::model::file::any_to_toml(&net).unwrap_or_default();
    let settable = super::edit::parameters(s);
    let settable: Vec<&str> = settable.iter().map(|p| p.path.as_str()).collect();
    let t_inf = eval.as_ref().ok().map(|e| e.t_inf.as_slice());
    let scene = super::scene::scene(&net, &q, t_inf, &settable);
    let (e, why) = match eval {
        Ok(e) => (Some(e), None),
        Err(w) => (None, Some(w.to_string())),
    };
    Ok(PointInfo {
        held: sl.held,
        network: net_name,
        network_toml,
        q,
        tau,
        fy,
        rank: e.as_ref().map(|e| e.rank),
        s_inf: e.as_ref().map(|e| e.s_inf),
        s_ls: e.as_ref().map(|e| e.s_ls),
        margin: e.as_ref().map(|e| e.margin),
        t_inf: e.as_ref().map(|e| e.t_inf.clone()),
        t_ls: e.as_ref().map(|e| e.t_ls.clone()),
        feasible: e.as_ref().is_some_and(|e| e.feasible),
        infeasible: why,
        tendons,
        svg,
        scene,
        admissible,
    })
}

fn draw_svg(
    net: &taut_core::model::AnyNetwork,
    q: &[f64],
    tau: &[f64],
    size: [u32; 2],
) -> Result<String, ExploreError> {
    use plotters::prelude::*;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (size[0], size[1])).into_drawing_area();
        root.fill(&WHITE)
            .map_err(|e| ExploreError::Draw(e.to_string()))?;
        taut_plot::draw_any_on(&root, &root, net, q, Some(tau), None)
            .map_err(|e| ExploreError::Draw(e.to_string()))?;
        root.present()
            .map_err(|e| ExploreError::Draw(e.to_string()))?;
    }
    Ok(svg)
}

/// The torque components a study sweeps (its torque axes' bindings), in order.
fn swept_components(study: &Study) -> Vec<usize> {
    let mut out = Vec::new();
    for a in study.axes.iter().filter(|a| a.class == AxisClass::Torque) {
        for part in a
            .bind
            .split(|c: char| !(c.is_ascii_alphanumeric() || c == '.' || c == '_'))
        {
            if let Some(k) = part
                .strip_prefix("tau.")
                .and_then(|k| k.parse::<usize>().ok())
            {
                if k < study.n && !out.contains(&k) {
                    out.push(k);
                }
            }
        }
    }
    out
}

fn admissible(
    full: &Study,
    s: &Study,
    g: &nalgebra::DMatrix<f64>,
    (f_min, fy): (&[f64], &[f64]),
    tau: &[f64],
    plane: Option<[usize; 2]>,
) -> Result<Admissible, ExploreError> {
    let n = g.nrows();
    // each tendon adds G_ik·[f_min, f_max] (for [0, f_y]: 0 to G_ik f_y)
    let bound = |i: usize| {
        let (mut lo, mut hi) = (0.0, 0.0);
        for k in 0..g.ncols() {
            let (a, b) = (g[(i, k)] * f_min[k], g[(i, k)] * fy[k]);
            lo += a.min(b);
            hi += a.max(b);
        }
        [lo, hi]
    };
    let boxed = |i: usize| {
        s.torque_box.as_ref().map(|b| {
            [
                tau[i] + b.center[i] - b.half[i],
                tau[i] + b.center[i] + b.half[i],
            ]
        })
    };
    if n == 1 {
        return Ok(Admissible {
            components: vec![0],
            bounds: vec![bound(0)],
            paths: Vec::new(),
            tau: vec![tau[0]],
            torque_box: boxed(0).map(|b| vec![b]),
        });
    }
    let [i, j] = match plane {
        Some(p) => p,
        None => {
            let mut c = swept_components(full);
            for k in 0..n {
                if !c.contains(&k) {
                    c.push(k);
                }
            }
            [c[0], c[1]]
        }
    };
    if i == j || i >= n || j >= n {
        return Err(ExploreError::BadPlane { i, j, n });
    }
    let prepared = Prepared::with_range(g, f_min, fy);
    let (bi, bj) = (bound(i), bound(j));
    // The grid spans the projection, the point and its box, with a margin.
    let span = |b: [f64; 2], t: f64, bx: Option<[f64; 2]>| {
        let (mut lo, mut hi) = (b[0].min(t), b[1].max(t));
        if let Some(bx) = bx {
            lo = lo.min(bx[0]);
            hi = hi.max(bx[1]);
        }
        let pad = 0.06 * (hi - lo).max(1e-9);
        [lo - pad, hi + pad]
    };
    let (ri, rj) = (span(bi, tau[i], boxed(i)), span(bj, tau[j], boxed(j)));
    let k = if g.ncols() > 16 { 49 } else { 97 };
    let axis = |r: [f64; 2], name: &str| AxisView {
        name: name.into(),
        unit: String::new(),
        values: (0..k)
            .map(|t| r[0] + (r[1] - r[0]) * t as f64 / (k - 1) as f64)
            .collect(),
        labels: None,
        bind: String::new(),
        display: None,
    };
    let (xv, yv) = (axis(ri, "i"), axis(rj, "j"));
    let mut z = Vec::with_capacity(k * k);
    let mut t = tau.to_vec();
    for &b in &yv.values {
        for &a in &xv.values {
            t[i] = a;
            t[j] = b;
            z.push(prepared.s_inf(&t).unwrap_or(f64::INFINITY).min(1e6));
        }
    }
    let grid = Grid2 { x: xv, y: yv, z };
    let paths = level_curves(&grid, &[1.0]).remove(0).paths;
    Ok(Admissible {
        components: vec![i, j],
        bounds: vec![bi, bj],
        paths,
        tau: vec![tau[i], tau[j]],
        torque_box: match (boxed(i), boxed(j)) {
            (Some(a), Some(b)) => Some(vec![a, b]),
            _ => None,
        },
    })
}
