//! What `taut eval --json` prints for one configuration and torque, as a
//! value: the command line prints it, and the Python module
//! (`taut.evaluate`) returns it as a dict, so both give the same keys.

use super::{choose_method, Decomposition, Evaluation, Infeasible, Method};
use crate::model::AnyNetwork;
use serde_json::{json, Map, Value};

/// The name of a solver as `taut eval --json` writes it.
pub fn method_name(m: Method) -> &'static str {
    match m {
        Method::Facets => "facets",
        Method::Chebyshev => "chebyshev",
    }
}

/// `G` as a list of rows.
fn rows(g: &nalgebra::DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..g.nrows())
        .map(|i| g.row(i).iter().copied().collect())
        .collect()
}

/// The saturation keys: the values of `outcome`, or nulls and why.
fn outcome_keys(outcome: &Result<Evaluation, Infeasible>) -> Value {
    match outcome {
        Ok(e) => json!({
            "s_inf": e.s_inf, "s_ls": e.s_ls, "t_inf": e.t_inf, "t_ls": e.t_ls,
            "margin": e.margin, "feasible": e.feasible, "infeasible": null,
        }),
        Err(why) => json!({
            "s_inf": null, "s_ls": null, "t_inf": null, "t_ls": null,
            "margin": null, "feasible": false, "infeasible": why.to_string(),
        }),
    }
}

/// One object with the keys of `taut eval --json` for `net` at `q` and `tau`
/// (lengths `n`, checked by the caller): `network`, `q`, `tau`, `fy`, `G`
/// (rows, or null when `G(q)` is degenerate), `s_inf`, `s_ls`, `t_inf`,
/// `t_ls`, `margin`, `feasible`, `infeasible` (null, or why there is no
/// value), and `rank`; a 3-D network adds `nullspace_dim` and `solver`.
pub fn eval_json(net: &AnyNetwork, q: &[f64], tau: &[f64]) -> Value {
    let (fy, f_min) = (net.yields(), net.force_min());
    let g = net.coupling(q).map_err(Infeasible::from);
    let outcome = g
        .clone()
        .and_then(|g| super::evaluate_range(&g, &f_min, &fy, tau));
    let mut v = json!({
        "network": net.name(), "q": q, "tau": tau, "fy": fy,
        "G": g.as_ref().ok().map(rows),
    });
    if let AnyNetwork::Bodies(_) = net {
        // a multibody network's cables have ranges [f_min, f_max = fy]
        v.as_object_mut()
            .expect("an object")
            .insert("f_min".into(), json!(f_min));
    }
    let o = v.as_object_mut().expect("an object");
    match net {
        AnyNetwork::Planar(_) => {
            if let Ok(e) = &outcome {
                o.insert("rank".into(), json!(e.rank));
            }
        }
        AnyNetwork::Spatial(_) | AnyNetwork::Bodies(_) => {
            let dec = g.as_ref().ok().map(Decomposition::new);
            let method = dec
                .as_ref()
                .map(|d| method_name(choose_method(net.m(), d.rank)));
            o.insert("rank".into(), json!(dec.as_ref().map(|d| d.rank)));
            o.insert(
                "nullspace_dim".into(),
                json!(dec.as_ref().map(|d| d.null.ncols())),
            );
            o.insert("solver".into(), json!(method));
        }
    }
    if let Value::Object(extra) = outcome_keys(&outcome) {
        let extra: Map<String, Value> = extra;
        o.extend(extra);
    }
    v
}
