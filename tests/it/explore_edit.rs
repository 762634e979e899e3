//! The explorer's network editing (`edit` of a map or point request):
//! parameters as sliders, tendons out and in, the drag handles of the scene,
//! the exported network and study against `taut run` and `taut eval`, and a
//! 3-D network explored without a study.

use super::common::{taut, write_file};
use super::explore::{call, decode_map, explorer, rt, run_field, same_bits, TOKEN};
use axum::http::StatusCode;
use serde_json::{json, Value};
use std::sync::Arc;
use taut::explore::server::AppState;
use taut::explore::{network_study, Explorer, Limits};

fn network_explorer(spec: &str) -> Arc<AppState> {
    let text = network_study(spec).unwrap();
    let backend = Box::new(taut::engine::cpu::CpuBackend { threads: 2 });
    let ex = Explorer::new(text, None, backend, 2, Limits::default()).unwrap();
    AppState::new(ex, TOKEN.into())
}

fn post(st: &Arc<AppState>, uri: &str, body: Value) -> (StatusCode, Vec<u8>) {
    rt().block_on(call(st, "POST", uri, Some(body), Some(TOKEN)))
}

fn ok(st: &Arc<AppState>, uri: &str, body: Value) -> Vec<u8> {
    let (status, b) = post(st, uri, body);
    assert_eq!(
        status,
        StatusCode::OK,
        "{uri}: {}",
        String::from_utf8_lossy(&b)
    );
    b
}

fn refused(st: &Arc<AppState>, uri: &str, body: Value) -> String {
    let (status, b) = post(st, uri, body);
    assert_eq!(status, StatusCode::BAD_REQUEST, "{uri}");
    String::from_utf8(b).unwrap()
}

fn numbers(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// `taut explore single-link-tensegrity`: its parameters are sliders; an
/// edited map is `taut run` of the exported study and network to the bit;
/// a point of it is `taut eval` of its network TOML.
#[test]
fn an_edited_network_maps_as_taut_run_of_its_export() {
    let tmp = tempfile::tempdir().unwrap();
    let st = network_explorer("single-link-tensegrity");
    let (status, b) = rt().block_on(call(&st, "GET", "/api/study", None, Some(TOKEN)));
    assert_eq!(status, StatusCode::OK);
    let d: Value = serde_json::from_slice(&b).unwrap();
    let params = d["parameters"].as_array().unwrap();
    let find = |path: &str| {
        params
            .iter()
            .find(|p| p["path"] == path)
            .unwrap_or_else(|| panic!("no slider {path}: {params:?}"))
    };
    for (path, unit, value) in [
        ("bar.link.length", "m", taut::model::builtin::A),
        ("node.left.x", "m", -0.5),
        ("tendon.t1.yield", "N", 100.0),
    ] {
        let p = find(path);
        assert_eq!(p["unit"], unit, "{path}");
        assert_eq!(p["value"].as_f64(), Some(value), "{path}");
        let (lo, hi) = (p["lo"].as_f64().unwrap(), p["hi"].as_f64().unwrap());
        assert!(lo < value && value < hi, "{path}: [{lo}, {hi}]");
    }
    assert!(params.len() >= 3);

    let view = |edit: Value| json!({"x": "q0", "y": "tau0", "metric": "s_inf", "edit": edit});
    let edit =
        json!({"params": {"bar.link.length": 1.2, "node.left.x": -0.7, "tendon.t2.yield": 80.0}});
    let (_, plain) = decode_map(&ok(&st, "/api/map", view(json!({}))));
    let (head, vals) = decode_map(&ok(&st, "/api/map", view(edit.clone())));
    let (nx, ny) = (
        head["nx"].as_u64().unwrap() as usize,
        head["ny"].as_u64().unwrap() as usize,
    );
    let differ = plain
        .iter()
        .zip(&vals)
        .filter(|(a, b)| !same_bits(**a, **b))
        .count();
    assert!(
        differ > nx * ny / 4,
        "the edit changed {differ} of {} values",
        nx * ny
    );

    // The exported network beside the exported study: `taut run` maps it
    // to the bit.
    let net = ok(&st, "/api/network", view(edit.clone()));
    write_file(
        tmp.path(),
        "explore-network.toml",
        std::str::from_utf8(&net).unwrap(),
    );
    let toml = ok(&st, "/api/export", view(edit.clone()));
    let toml = std::str::from_utf8(&toml).unwrap();
    assert!(
        toml.contains("network = \"explore-network.toml\""),
        "{toml}"
    );
    let study = write_file(tmp.path(), "view.toml", toml);
    let out = tmp.path().join("run");
    let (shape, field) = run_field(&study, &out, "s_inf");
    assert_eq!(shape, [nx, ny]);
    for iy in 0..ny {
        for ix in 0..nx {
            assert!(
                same_bits(field[ix * ny + iy], vals[iy * nx + ix]),
                "({ix}, {iy}): run {} ≠ explore {}",
                field[ix * ny + iy],
                vals[iy * nx + ix]
            );
        }
    }

    // A point of the edited network: its TOML through `taut eval`.
    let at = json!({"q0": {"value": 63.0}, "tau0": {"value": 7.5}});
    let p: Value =
        serde_json::from_slice(&ok(&st, "/api/point", json!({"at": at, "edit": edit}))).unwrap();
    let file = write_file(
        tmp.path(),
        "point.toml",
        p["network_toml"].as_str().unwrap(),
    );
    let list = |v: &Value| {
        numbers(v)
            .iter()
            .map(|x| format!("{x:?}"))
            .collect::<Vec<_>>()
            .join(",")
    };
    let o = taut()
        .arg("eval")
        .arg(&file)
        .args(["--q", &list(&p["q"]), "--tau", &list(&p["tau"]), "--json"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let ev: Value = serde_json::from_slice(&o.stdout).unwrap();
    let (shown, want) = (p["s_inf"].as_f64().unwrap(), ev["s_inf"].as_f64().unwrap());
    assert!(
        (shown - want).abs() <= 1e-12,
        "explore {shown}, taut eval {want}"
    );
    assert_eq!(numbers(&p["fy"]), vec![100.0, 80.0]);
}

/// A handle's `jac` says where its node goes when its parameters move:
/// the scene of the moved network has the node there.
#[test]
fn a_handle_moves_its_node_as_its_jacobian_says() {
    let st = network_explorer("single-link-tensegrity");
    let at = json!({"q0": {"value": 40.0}});
    let scene = |edit: Value| -> Value {
        let p: Value =
            serde_json::from_slice(&ok(&st, "/api/point", json!({"at": at, "edit": edit})))
                .unwrap();
        p["scene"].clone()
    };
    let s0 = scene(json!({}));
    assert_eq!(s0["space"], 2);
    let handles = s0["handles"].as_array().unwrap();
    for name in ["tip", "left", "right", "base of arm"] {
        let h = handles
            .iter()
            .find(|h| h["name"] == name)
            .unwrap_or_else(|| panic!("no handle {name}"));
        let params: Vec<String> = h["params"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| p.as_str().unwrap().to_string())
            .collect();
        assert_eq!(params.len(), 2, "{name}");
        let p0 = numbers(&h["p"]);
        let values: Vec<f64> = params
            .iter()
            .map(|path| {
                let d: Value = serde_json::from_slice(
                    &rt()
                        .block_on(call(&st, "GET", "/api/study", None, Some(TOKEN)))
                        .1,
                )
                .unwrap();
                d["parameters"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .find(|p| p["path"] == path.as_str())
                    .unwrap()["value"]
                    .as_f64()
                    .unwrap()
            })
            .collect();
        let delta = [0.13, -0.07];
        let mut edit = serde_json::Map::new();
        for (k, path) in params.iter().enumerate() {
            edit.insert(path.clone(), json!(values[k] + delta[k]));
        }
        let s1 = scene(json!({ "params": edit }));
        let moved = s1["handles"]
            .as_array()
            .unwrap()
            .iter()
            .find(|h| h["name"] == name)
            .unwrap();
        let p1 = numbers(&moved["p"]);
        for c in 0..3 {
            let predicted: f64 = p0[c]
                + (0..2)
                    .map(|k| h["jac"][k][c].as_f64().unwrap() * delta[k])
                    .sum::<f64>();
            assert!(
                (p1[c] - predicted).abs() < 1e-9,
                "{name}: coordinate {c}: {} predicted, {} drawn",
                predicted,
                p1[c]
            );
        }
        assert!(p1 != p0, "{name} did not move");
    }
}

/// Tendons taken out and added: the point's tendons, the scene and the map
/// follow; the network TOML has the new tendon.
#[test]
fn tendons_toggle_and_add_between_two_nodes() {
    let st = network_explorer("single-link-tensegrity");
    let edit = json!({"off": ["t1"], "add": [["left", "tip"], ["right", "tip"]]});
    let at = json!({"q0": {"value": 50.0}, "tau0": {"value": 3.0}});
    let p: Value =
        serde_json::from_slice(&ok(&st, "/api/point", json!({"at": at, "edit": edit}))).unwrap();
    assert_eq!(p["tendons"], json!(["t2", "left-tip", "right-tip"]));
    assert_eq!(p["scene"]["tendons"].as_array().unwrap().len(), 3);
    assert_eq!(p["scene"]["tendons"][1]["nodes"], json!(["left", "tip"]));
    assert!(p["network_toml"].as_str().unwrap().contains("left-tip"));
    let map = |edit: Value| {
        decode_map(&ok(
            &st,
            "/api/map",
            json!({"x": "q0", "y": "tau0", "edit": edit}),
        ))
        .1
    };
    let (a, b) = (map(json!({})), map(edit));
    assert!(a.iter().zip(&b).any(|(x, y)| !same_bits(*x, *y)));
}

/// What an edit cannot do is a 400 with the reason, before any evaluation.
#[test]
fn edits_that_cannot_apply_are_refused_with_a_reason() {
    let tmp = tempfile::tempdir().unwrap();
    // The explorer test's study: `yield` is an axis (fy).
    let (st, _) = explorer(tmp.path());
    let map = |edit: Value| json!({"x": "theta", "y": "tau", "edit": edit});
    for (edit, says) in [
        (
            json!({"params": {"bar.link.lenght": 1.0}}),
            "did you mean `bar.link.length`",
        ),
        (json!({"params": {"yield": 50.0}}), "driven by an axis"),
        (
            json!({"params": {"tendon.t1.yield": 50.0}}),
            "driven by an axis",
        ),
        (
            json!({"params": {"bar.link.length": -1.0}}),
            "the edited network",
        ),
        (json!({"off": ["t9"]}), "no tendon `t9`"),
        (json!({"add": [["left", "nowhere"]]}), "no node `nowhere`"),
        (json!({"add": [["tip", "tip"]]}), "two different nodes"),
    ] {
        for uri in ["/api/map", "/api/point", "/api/export", "/api/network"] {
            let body = if uri == "/api/point" {
                json!({"at": {"network": {"index": 1}}, "edit": edit})
            } else {
                let mut m = map(edit.clone());
                m["at"] = json!({"network": {"index": 1}});
                m
            };
            let msg = refused(&st, uri, body);
            assert!(msg.contains(says), "{uri} {edit}: {msg}");
        }
    }
    // Unknown fields of an edit are refused too (a typo is not ignored).
    let (status, _) = post(&st, "/api/map", map(json!({"param": {}})));
    assert!(status.is_client_error());
}

/// `taut explore plant2`: a 3-D network without a study explores over the
/// twist of its free bars and a vertical load, with a 3-D scene.
#[test]
fn a_3d_network_explores_without_a_study() {
    let st = network_explorer("plant2");
    let (_, b) = rt().block_on(call(&st, "GET", "/api/study", None, Some(TOKEN)));
    let d: Value = serde_json::from_slice(&b).unwrap();
    assert_eq!(
        (d["x"].as_str(), d["y"].as_str()),
        (Some("twist"), Some("load"))
    );
    assert_eq!(d["space"], 3);
    let (head, vals) = decode_map(&ok(&st, "/api/map", json!({"x": "twist", "y": "load"})));
    assert_eq!(
        (head["nx"].as_u64(), head["ny"].as_u64()),
        (Some(61), Some(81))
    );
    assert!(vals.iter().filter(|v| v.is_finite()).count() > vals.len() / 2);
    // The middle of the map is the home pose, unloaded: `taut eval plant2 --q home`.
    let p: Value = serde_json::from_slice(&ok(&st, "/api/point", json!({"at": {}}))).unwrap();
    let o = taut()
        .args(["eval", "plant2", "--q", "home", "--tau", "zero", "--json"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let ev: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!((p["s_inf"].as_f64().unwrap() - ev["s_inf"].as_f64().unwrap()).abs() < 1e-9);
    let sc = &p["scene"];
    assert_eq!(sc["space"], 3);
    assert_eq!(sc["bars"].as_array().unwrap().len(), 6);
    assert_eq!(sc["tendons"].as_array().unwrap().len(), 24);
    assert!(sc["handles"]
        .as_array()
        .unwrap()
        .iter()
        .any(|h| h["name"] == "pivot of bar11" && h["params"].as_array().unwrap().len() == 3));
    // A pose axis may be a map axis.
    let (head, _) = decode_map(&ok(
        &st,
        "/api/map",
        json!({"x": "q0", "y": "q1", "nx": 9, "ny": 9}),
    ));
    assert_eq!(head["nx"], 9);
}

/// A map that moves only a torque finds its geometries prepared: the
/// second map of the same geometries fills the cache, every lookup of the
/// third hits it, and its values are those of an
/// explorer that never cached, to the bit; an edit is a new view.
#[test]
fn a_torque_move_reuses_the_prepared_geometries() {
    let st = network_explorer("plant1");
    let view = |tau: usize, edit: Value| {
        json!({"x": "q0", "y": "q1", "nx": 48, "ny": 40, "metric": "s_inf",
               "at": {"tau0": {"index": tau}, "tau2": {"index": 4}}, "edit": edit})
    };
    let counts = || st.explorer.prepared.counts();
    // New geometries: no cache (a geometry slider pays nothing for it).
    decode_map(&ok(&st, "/api/map", view(10, json!({}))));
    assert_eq!(counts(), (0, 0), "a first map does not fill the cache");
    // The same geometries again: they go in.
    decode_map(&ok(&st, "/api/map", view(12, json!({}))));
    let (hits0, misses0) = counts();
    assert_eq!(
        (hits0, misses0),
        (0, 48 * 40),
        "one preparation per geometry"
    );
    let (_, cached) = decode_map(&ok(&st, "/api/map", view(15, json!({}))));
    let (hits1, misses1) = counts();
    assert_eq!((hits1 - hits0, misses1 - misses0), (48 * 40, 0));
    // The same map from a fresh explorer: the same bits.
    let fresh = network_explorer("plant1");
    let (_, want) = decode_map(&ok(&fresh, "/api/map", view(15, json!({}))));
    assert!(cached.iter().zip(&want).all(|(a, b)| same_bits(*a, *b)));
    assert!(want.iter().any(|v| v.is_finite()));
    // Another network (an edit) prepares anew, and differs.
    let edit = json!({"params": {"node.p1.y": 0.05}});
    let (_, edited) = decode_map(&ok(&st, "/api/map", view(15, edit.clone())));
    assert_eq!(counts(), (hits1, misses1), "new geometries: not cached");
    decode_map(&ok(&st, "/api/map", view(16, edit)));
    let (_, misses2) = counts();
    assert_eq!(
        misses2 - misses1,
        48 * 40,
        "the edited network's own entries"
    );
    assert!(edited.iter().zip(&want).any(|(a, b)| !same_bits(*a, *b)));
}

/// A CASPR model's cables offer their force range as sliders: raising a
/// cable's `f_min` keeps every tension inside the new range.
#[test]
fn a_cable_force_range_is_a_slider() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/point-xz-workspace.toml");
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replace("steps = 191", "steps = 11");
    let backend = Box::new(taut::engine::cpu::CpuBackend { threads: 2 });
    let ex = Explorer::new(text, Some(&path), backend, 2, Limits::default()).unwrap();
    let st = AppState::new(ex, TOKEN.into());
    let (_, b) = rt().block_on(call(&st, "GET", "/api/study", None, Some(TOKEN)));
    let d: Value = serde_json::from_slice(&b).unwrap();
    let min = d["parameters"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["path"] == "tendon.cable 1.min")
        .unwrap_or_else(|| panic!("no f_min slider: {}", d["parameters"]))
        .clone();
    assert_eq!(min["unit"], "N");
    let at = json!({"x": {"index": 5}, "z": {"index": 5}});
    let point = |edit: Value| -> Value {
        serde_json::from_slice(&ok(&st, "/api/point", json!({"at": at, "edit": edit}))).unwrap()
    };
    let p0 = point(json!({}));
    let f = min["value"].as_f64().unwrap() + 20.0;
    let p1 = point(json!({"params": {"tendon.cable 1.min": f}}));
    let t = numbers(&p1["t_inf"]);
    assert!(
        t[0] >= f - 1e-9,
        "cable 1 at {} below its new f_min {f}",
        t[0]
    );
    assert_ne!(p0["t_inf"], p1["t_inf"]);
    // f_min above f_max is not a range.
    let msg = refused(
        &st,
        "/api/point",
        json!({"at": at, "edit": {"params": {"tendon.cable 1.min": 1e6}}}),
    );
    assert!(msg.contains("edited network"), "{msg}");
}
