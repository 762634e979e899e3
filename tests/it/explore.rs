//! `taut explore` at the HTTP level: every endpoint through the router (no
//! socket), the maps against `taut run` of the same study, the token, the
//! limits; and the binary on a real port. The browser test is
//! `tests/browser/test_explore.py` (Chromium, run by `.ci/run`).

use super::common::{taut, write_file};
use axum::body::Body;
use axum::http::{Request, StatusCode};
use http_body_util::BodyExt;
use std::path::Path;
use std::sync::Arc;
use taut::explore::server::{router, AppState};
use taut::explore::{Explorer, Limits};
use tower::ServiceExt;

fn repo(p: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

pub(crate) const TOKEN: &str = "0123456789abcdef0123456789abcdef";

/// Fig. 3's two networks on a coarser grid, with a design axis (the yield).
const STUDY: &str = r#"
title = "explorer test"
networks = ["single-link-pulley", "single-link-tensegrity"]
metrics = ["s_inf", "s_ls", "margin"]
yield = 100.0
[[axes]]
name = "theta"
bind = "q.0"
range = [30.0, 150.0]
steps = 61
unit = "deg"
[[axes]]
name = "tau"
bind = "tau.0"
range = [-40.0, 40.0]
steps = 41
unit = "Nm"
[[axes]]
name = "fy"
bind = "yield"
values = [60.0, 100.0, 140.0]
unit = "N"
"#;

pub(crate) fn explorer(dir: &Path) -> (Arc<AppState>, std::path::PathBuf) {
    let path = write_file(dir, "study.toml", STUDY);
    let text = std::fs::read_to_string(&path).unwrap();
    let backend = Box::new(taut::engine::cpu::CpuBackend { threads: 2 });
    let ex = Explorer::new(text, Some(&path), backend, 2, Limits::default()).unwrap();
    (AppState::new(ex, TOKEN.into()), path)
}

pub(crate) async fn call(
    st: &Arc<AppState>,
    method: &str,
    uri: &str,
    body: Option<serde_json::Value>,
    token: Option<&str>,
) -> (StatusCode, Vec<u8>) {
    let mut b = Request::builder().method(method).uri(uri);
    if let Some(t) = token {
        b = b.header("x-taut-token", t);
    }
    let req = match body {
        Some(v) => b
            .header("content-type", "application/json")
            .body(Body::from(v.to_string()))
            .unwrap(),
        None => b.body(Body::empty()).unwrap(),
    };
    let r = router(st.clone()).oneshot(req).await.unwrap();
    let status = r.status();
    (
        status,
        r.into_body().collect().await.unwrap().to_bytes().to_vec(),
    )
}

/// The head and values of a `/api/map` body.
pub(crate) fn decode_map(b: &[u8]) -> (serde_json::Value, Vec<f64>) {
    let n = u32::from_le_bytes(b[..4].try_into().unwrap()) as usize;
    let head: serde_json::Value = serde_json::from_slice(&b[4..4 + n]).unwrap();
    let mut off = 4 + n;
    off += (8 - off % 8) % 8;
    let vals = match head["dtype"].as_str().unwrap() {
        "f32" => b[off..]
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes(c.try_into().unwrap()) as f64)
            .collect(),
        _ => b[off..]
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
            .collect(),
    };
    (head, vals)
}

/// `taut run STUDY --out OUT --backend cpu` and its field `metric`: the
/// shape and the values.
pub(crate) fn run_field(study: &Path, out: &Path, metric: &str) -> (Vec<usize>, Vec<f64>) {
    taut()
        .arg("run")
        .arg(study)
        .arg("--out")
        .arg(out)
        .args(["--backend", "cpu", "-q"])
        .assert()
        .success();
    taut::output::npy::read(&std::fs::read(out.join(format!("{metric}.npy"))).unwrap()).unwrap()
}

pub(crate) fn same_bits(a: f64, b: f64) -> bool {
    (a.is_nan() && b.is_nan()) || a.to_bits() == b.to_bits()
}

pub(crate) fn rt() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap()
}

#[test]
fn a_map_is_the_slice_of_taut_run_to_the_bit() {
    let tmp = tempfile::tempdir().unwrap();
    let (st, path) = explorer(tmp.path());
    let out = tmp.path().join("run");
    let (shape, field) = run_field(&path, &out, "s_inf");
    assert_eq!(shape, [2, 61, 41, 3]);
    let rt = rt();
    for (net, fy) in [(0usize, 1usize), (1, 0), (1, 2)] {
        let body = serde_json::json!({
            "x": "theta", "y": "tau", "metric": "s_inf",
            "at": {"network": {"index": net}, "fy": {"index": fy}},
        });
        let (status, b) = rt.block_on(call(&st, "POST", "/api/map", Some(body), Some(TOKEN)));
        assert_eq!(status, StatusCode::OK, "{}", String::from_utf8_lossy(&b));
        let (head, vals) = decode_map(&b);
        assert_eq!(
            (head["nx"].as_u64(), head["ny"].as_u64()),
            (Some(61), Some(41))
        );
        for iy in 0..41 {
            for ix in 0..61 {
                let want = field[((net * 61 + ix) * 41 + iy) * 3 + fy];
                let got = vals[iy * 61 + ix];
                assert!(
                    same_bits(want, got),
                    "network {net}, fy {fy}, ({ix}, {iy}): {got} ≠ {want}"
                );
            }
        }
        // A held value given by value on the grid is that grid point too.
        let value = [60.0, 100.0, 140.0][fy];
        let body = serde_json::json!({
            "x": "theta", "y": "tau",
            "at": {"network": {"index": net}, "fy": {"value": value}},
        });
        let (_, b2) = rt.block_on(call(&st, "POST", "/api/map", Some(body), Some(TOKEN)));
        assert_eq!(decode_map(&b2).1.len(), vals.len());
        assert!(decode_map(&b2)
            .1
            .iter()
            .zip(&vals)
            .all(|(a, b)| same_bits(*a, *b)));
    }
    // The map axes may be any two: fy × theta at a held torque.
    let body = serde_json::json!({"x": "fy", "y": "theta", "at": {"network": {"index": 1}, "tau": {"index": 30}}});
    let (status, b) = rt.block_on(call(&st, "POST", "/api/map", Some(body), Some(TOKEN)));
    assert_eq!(status, StatusCode::OK);
    let (_, vals) = decode_map(&b);
    for ix in 0..3 {
        for iy in 0..61 {
            let want = field[((61 + iy) * 41 + 30) * 3 + ix];
            assert!(same_bits(want, vals[iy * 3 + ix]));
        }
    }
}

#[test]
fn an_exported_view_runs_into_the_same_map() {
    let tmp = tempfile::tempdir().unwrap();
    let (st, _) = explorer(tmp.path());
    let rt = rt();
    // A finer grid than the study's, a held value between grid points.
    let view = serde_json::json!({
        "x": "theta", "y": "tau", "metric": "s_ls", "nx": 50, "ny": 33,
        "at": {"network": {"index": 1}, "fy": {"value": 87.5}},
    });
    let (status, b) = rt.block_on(call(
        &st,
        "POST",
        "/api/map",
        Some(view.clone()),
        Some(TOKEN),
    ));
    assert_eq!(status, StatusCode::OK, "{}", String::from_utf8_lossy(&b));
    let (head, vals) = decode_map(&b);
    assert_eq!(head["held"][1]["value"], 87.5);
    let (status, toml) = rt.block_on(call(&st, "POST", "/api/export", Some(view), Some(TOKEN)));
    assert_eq!(status, StatusCode::OK);
    let exported = write_file(tmp.path(), "view.toml", std::str::from_utf8(&toml).unwrap());
    let out = tmp.path().join("view");
    let (shape, field) = run_field(&exported, &out, "s_ls");
    assert_eq!(shape, [50, 33, 1]);
    for iy in 0..33 {
        for ix in 0..50 {
            assert!(
                same_bits(field[ix * 33 + iy], vals[iy * 50 + ix]),
                "({ix}, {iy})"
            );
        }
    }
    assert!(
        out.join("explore.png").is_file(),
        "the export draws the map too"
    );
}

#[test]
fn a_point_is_what_taut_eval_says() {
    let tmp = tempfile::tempdir().unwrap();
    let (st, _) = explorer(tmp.path());
    let body = serde_json::json!({"at": {"network": {"index": 1}, "theta": {"value": 60.0}, "tau": {"value": 10.0}, "fy": {"value": 120.0}}, "draw": [420, 360]});
    let (status, b) = rt().block_on(call(&st, "POST", "/api/point", Some(body), Some(TOKEN)));
    assert_eq!(status, StatusCode::OK, "{}", String::from_utf8_lossy(&b));
    let p: serde_json::Value = serde_json::from_slice(&b).unwrap();
    let net = write_file(tmp.path(), "net.toml", p["network_toml"].as_str().unwrap());
    let o = taut()
        .arg("eval")
        .arg(&net)
        .args(["--q", "60deg", "--tau", "10", "--json"])
        .output()
        .unwrap();
    let e: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for k in ["s_inf", "s_ls", "margin"] {
        let (a, b) = (p[k].as_f64().unwrap(), e[k].as_f64().unwrap());
        assert!((a - b).abs() <= 1e-12, "{k}: explorer {a}, eval {b}");
    }
    assert_eq!(
        p["fy"],
        serde_json::json!([120.0, 120.0]),
        "the held yield is applied"
    );
    assert_eq!(p["t_inf"], e["t_inf"]);
    assert!(
        p["svg"].as_str().unwrap().starts_with("<svg"),
        "drawn when asked"
    );
    // The page's drawing: both tendons with the tensions of the table.
    let tendons = p["scene"]["tendons"].as_array().unwrap();
    assert_eq!(tendons.len(), 2);
    for (j, t) in tendons.iter().enumerate() {
        assert_eq!(t["tension"], p["t_inf"][j]);
    }
    let adm = &p["admissible"];
    let [lo, hi] = [
        adm["bounds"][0][0].as_f64().unwrap(),
        adm["bounds"][0][1].as_f64().unwrap(),
    ];
    // n = 1: the interval Σ min(0, g f), Σ max(0, g f) of G·[0, f_y].
    let g: Vec<f64> = e["G"][0]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let want_lo: f64 = g.iter().map(|x| (x * 120.0).min(0.0)).sum();
    let want_hi: f64 = g.iter().map(|x| (x * 120.0).max(0.0)).sum();
    assert!((lo - want_lo).abs() < 1e-12 && (hi - want_hi).abs() < 1e-12);
}

/// Plant 1 (n = 4): the admissible set's slice through τ is where S∞ = 1.
#[test]
fn the_admissible_slice_is_the_unit_level_of_s_inf() {
    let text = std::fs::read_to_string(repo("studies/plant1-workspace.toml")).unwrap();
    let backend = Box::new(taut::engine::cpu::CpuBackend { threads: 2 });
    let ex = Explorer::new(
        text,
        Some(&repo("studies/plant1-workspace.toml")),
        backend,
        2,
        Limits::default(),
    )
    .unwrap();
    let p = ex
        .point(&taut::explore::point::PointRequest::default())
        .unwrap();
    let a = p.admissible.expect("a feasible point");
    assert_eq!(a.components.len(), 2);
    assert!(a.torque_box.is_some(), "plant1-workspace has a torque box");
    let g = taut::model::file::any_to_toml(
        &taut::study::Study::parse(&ex.text, None).unwrap().networks[0],
    )
    .unwrap();
    assert!(!g.is_empty());
    // Every boundary point has S∞ ≈ 1 (within the grid's interpolation).
    let taut::engine::point::PointInputs {
        g: gm,
        f_max: fy,
        tau,
        ..
    } = taut::engine::point::point_inputs(&ex.study, {
        // the middle of every axis, as the point request's default
        let dims: Vec<u64> = ex.study.axes.iter().map(|a| a.len() as u64).collect();
        let mut flat = 0u64;
        for d in &dims {
            flat = flat * d + d / 2;
        }
        flat
    })
    .unwrap();
    let prepared = taut::saturation::Prepared::new(&gm, &fy);
    let n = a.paths.iter().map(|p| p.len()).sum::<usize>();
    assert!(n > 20, "a closed curve: {n} points");
    let mut t = tau.clone();
    for pt in a.paths.iter().flatten() {
        t[a.components[0]] = pt[0];
        t[a.components[1]] = pt[1];
        let s = prepared.s_inf(&t).unwrap();
        assert!((s - 1.0).abs() < 0.05, "S∞ = {s} on the boundary");
    }
}

#[test]
fn bad_requests_get_a_4xx_with_a_message() {
    let tmp = tempfile::tempdir().unwrap();
    let (st, _) = explorer(tmp.path());
    let rt = rt();
    let map = serde_json::json!({"x": "theta", "y": "tau"});
    // The token, on every path.
    for uri in ["/", "/api/study"] {
        let (s, b) = rt.block_on(call(&st, "GET", uri, None, None));
        assert_eq!(s, StatusCode::UNAUTHORIZED, "{uri}");
        assert!(String::from_utf8_lossy(&b).contains("token"));
        let (s, _) = rt.block_on(call(&st, "GET", uri, None, Some("nope")));
        assert_eq!(s, StatusCode::UNAUTHORIZED);
    }
    let (s, _) = rt.block_on(call(&st, "POST", "/api/map", Some(map.clone()), None));
    assert_eq!(s, StatusCode::UNAUTHORIZED);
    let (s, b) = rt.block_on(call(&st, "GET", &format!("/?token={TOKEN}"), None, None));
    assert_eq!(s, StatusCode::OK);
    let page = String::from_utf8(b).unwrap();
    assert!(page.contains(TOKEN) && page.contains("<canvas id=\"admissible\""));
    assert!(
        !page.contains("src=\"http") && !page.contains("<link") && !page.contains("@import"),
        "no CDN: the page works offline"
    );
    let (s, b) = rt.block_on(call(&st, "GET", "/api/study", None, Some(TOKEN)));
    assert_eq!(s, StatusCode::OK);
    let d: serde_json::Value = serde_json::from_slice(&b).unwrap();
    assert_eq!(
        (d["x"].as_str(), d["y"].as_str()),
        (Some("theta"), Some("tau"))
    );
    let cases = [
        (
            serde_json::json!({"x": "thetta", "y": "tau"}),
            400,
            "the axes are network, theta, tau, fy",
        ),
        (
            serde_json::json!({"x": "theta", "y": "theta"}),
            400,
            "two different axes",
        ),
        (
            serde_json::json!({"x": "theta", "y": "tau", "nx": 2000, "ny": 2000}),
            413,
            "at most 1048576",
        ),
        (
            serde_json::json!({"x": "theta", "y": "tau", "nx": 1}),
            400,
            "resolution 1",
        ),
        (
            serde_json::json!({"x": "theta", "y": "tau", "metric": "alpha"}),
            400,
            "its metrics are s_inf, s_ls, margin",
        ),
        (
            serde_json::json!({"x": "theta", "y": "tau", "at": {"fy": {"value": 500.0}}}),
            400,
            "outside its range",
        ),
        (
            serde_json::json!({"x": "theta", "y": "tau", "at": {"network": {"index": 7}}}),
            400,
            "outside 0..2",
        ),
        (
            serde_json::json!({"x": "theta", "y": "tau", "at": {"network": {"value": 1.0}}}),
            400,
            "by index",
        ),
        (
            serde_json::json!({"x": "theta", "y": "tau", "at": {"b": {"index": 0}}}),
            400,
            "no axis `b`",
        ),
        (
            serde_json::json!({"x": "theta", "y": "tau", "bogus": 1}),
            422,
            "unknown field",
        ),
        (serde_json::json!({"x": 3}), 422, "invalid type"),
    ];
    for (body, code, want) in cases {
        let (s, b) = rt.block_on(call(
            &st,
            "POST",
            "/api/map",
            Some(body.clone()),
            Some(TOKEN),
        ));
        let msg = String::from_utf8_lossy(&b);
        assert_eq!(s.as_u16(), code, "{body}: {msg}");
        assert!(msg.contains(want), "{body}: `{msg}` lacks `{want}`");
    }
    let (s, b) = rt.block_on(call(
        &st,
        "POST",
        "/api/point",
        Some(serde_json::json!({"at": {"x": {"index": 0}}})),
        Some(TOKEN),
    ));
    assert_eq!(
        s,
        StatusCode::BAD_REQUEST,
        "{}",
        String::from_utf8_lossy(&b)
    );
    // A drawing size beyond the picture cap is the request's fault: 400, with the reason.
    let (s, b) = rt.block_on(call(
        &st,
        "POST",
        "/api/point",
        Some(serde_json::json!({"at": {}, "draw": [100000, 10]})),
        Some(TOKEN),
    ));
    let msg = String::from_utf8_lossy(&b);
    assert_eq!(s, StatusCode::BAD_REQUEST, "{msg}");
    assert!(msg.contains("draw"), "{msg}");
    // Bodies beyond 64 KiB.
    let big = serde_json::json!({"x": "theta", "y": "tau", "levels": vec![0.5; 20000]});
    let (s, _) = rt.block_on(call(&st, "POST", "/api/map", Some(big), Some(TOKEN)));
    assert_eq!(s, StatusCode::PAYLOAD_TOO_LARGE);
    let (s, b) = rt.block_on(call(&st, "GET", "/etc/passwd", None, Some(TOKEN)));
    assert_eq!(s, StatusCode::NOT_FOUND, "{}", String::from_utf8_lossy(&b));
    // A request superseded by a newer one of its panel is dropped.
    let ex = &st.explorer;
    let req: taut::explore::MapRequest = serde_json::from_value(map).unwrap();
    assert!(matches!(
        ex.map(&req, &|| true),
        Err(taut::explore::ExploreError::Stale)
    ));
    let (s, _) = rt.block_on(call(
        &st,
        "POST",
        "/api/map",
        Some(serde_json::json!({"x": "theta", "y": "tau", "seq": 5})),
        Some(TOKEN),
    ));
    assert_eq!(s, StatusCode::OK);
    let (s, _) = rt.block_on(call(
        &st,
        "POST",
        "/api/map",
        Some(serde_json::json!({"x": "theta", "y": "tau", "seq": 4})),
        Some(TOKEN),
    ));
    assert_eq!(
        s,
        StatusCode::CONFLICT,
        "an older seq than one already seen"
    );
}

/// The binary on a real port: it prints the URL, serves the page with the
/// token, refuses without it.
#[test]
fn the_binary_serves_the_page_on_localhost() {
    use std::io::{BufRead, Read, Write};
    let bin = assert_cmd::cargo::cargo_bin("taut");
    let mut child = std::process::Command::new(bin)
        .args(["explore", "single-link-tensegrity"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    struct Kill(std::process::Child);
    impl Drop for Kill {
        fn drop(&mut self) {
            let _ = self.0.kill();
            let _ = self.0.wait();
        }
    }
    let mut line = String::new();
    std::io::BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let _guard = Kill(child);
    let url = line.trim();
    let rest = url
        .strip_prefix("http://127.0.0.1:")
        .expect("binds 127.0.0.1 by default");
    let (port, query) = rest.split_once('/').unwrap();
    let token = query.strip_prefix("?token=").unwrap();
    assert_eq!(token.len(), 32);
    let get = |path: &str| {
        let mut s =
            std::net::TcpStream::connect(("127.0.0.1", port.parse::<u16>().unwrap())).unwrap();
        write!(
            s,
            "GET {path} HTTP/1.1\r\nHost: localhost\r\nConnection: close\r\n\r\n"
        )
        .unwrap();
        let mut r = String::new();
        s.read_to_string(&mut r).unwrap();
        r
    };
    let ok = get(&format!("/?token={token}"));
    assert!(
        ok.starts_with("HTTP/1.1 200"),
        "{}",
        &ok[..ok.len().min(200)]
    );
    assert!(ok.contains("taut explore"));
    let no = get("/");
    assert!(
        no.starts_with("HTTP/1.1 401"),
        "{}",
        &no[..no.len().min(200)]
    );
    let study = get(&format!("/api/study?token={token}"));
    assert!(
        study.contains("\"q0\"") && study.contains("\"tau0\""),
        "a network's default study"
    );
}

/// Every list and name of a request body has a cap, checked before any work,
/// and a 4xx names the field and its limit. Before the caps, one 25 KB body
/// with 5000 contour levels took 9–13 s and answered 60 MB.
#[test]
fn request_fields_are_capped_before_any_work() {
    let tmp = tempfile::tempdir().unwrap();
    let (st, _) = explorer(tmp.path());
    let rt = rt();
    let levels: Vec<f64> = (0..5000).map(|i| i as f64 / 5000.0).collect();
    let long = "x".repeat(10_000);
    let cases = [
        (
            serde_json::json!({"x": "theta", "y": "tau", "levels": levels}),
            "`levels`: 5000 given, at most 32",
        ),
        (
            serde_json::json!({"x": "theta", "y": "tau", "panel": 4_000_000_000u32}),
            "`panel`",
        ),
        (
            serde_json::json!({"x": long, "y": "tau"}),
            "`x: name length`: 10000 given, at most 256",
        ),
        (
            serde_json::json!({"x": "theta", "y": "tau", "metric": long}),
            "`metric: name length`",
        ),
    ];
    for (body, want) in cases {
        for uri in ["/api/map", "/api/export"] {
            let t0 = std::time::Instant::now();
            let (status, b) = rt.block_on(call(&st, "POST", uri, Some(body.clone()), Some(TOKEN)));
            let text = String::from_utf8_lossy(&b);
            assert_eq!(status, StatusCode::BAD_REQUEST, "{uri} {want}: {text}");
            assert!(text.contains(want), "{uri}: {text}");
            assert!(
                t0.elapsed().as_secs_f64() < 1.0,
                "{uri} {want}: checked late"
            );
        }
    }
    let at: serde_json::Map<String, serde_json::Value> = (0..100)
        .map(|i| (format!("a{i}"), serde_json::json!({"index": 0})))
        .collect();
    let (status, b) = rt.block_on(call(
        &st,
        "POST",
        "/api/point",
        Some(serde_json::json!({ "at": at })),
        Some(TOKEN),
    ));
    let text = String::from_utf8_lossy(&b);
    assert_eq!(status, StatusCode::BAD_REQUEST, "{text}");
    assert!(text.contains("`at`: 100 given, at most 4"), "{text}");
    // The levels a page asks for still work.
    let (status, _) = rt.block_on(call(
        &st,
        "POST",
        "/api/map",
        Some(serde_json::json!({"x": "theta", "y": "tau", "levels": [0.2, 0.6, 1.0]})),
        Some(TOKEN),
    ));
    assert_eq!(status, StatusCode::OK);
}

/// A study file whose path holds a newline exports as a study whose header
/// comment keeps it (quoted), so nothing of the path becomes a TOML line.
#[test]
fn an_exported_view_quotes_its_source_path() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("a\n[[plot]]\nfile = \"evil.png\"\nb");
    std::fs::create_dir_all(&dir).unwrap();
    let path = write_file(&dir, "study.toml", STUDY);
    let backend = Box::new(taut::engine::cpu::CpuBackend { threads: 1 });
    let ex = Explorer::new(STUDY.into(), Some(&path), backend, 1, Limits::default()).unwrap();
    let req: taut::explore::MapRequest =
        serde_json::from_value(serde_json::json!({"x": "theta", "y": "tau"})).unwrap();
    let text = ex.export_toml(&req).unwrap();
    let doc: toml::Table = text.parse().unwrap();
    let plots = doc["plot"].as_array().unwrap();
    assert_eq!(plots.len(), 1, "{text}");
    assert_eq!(plots[0]["file"].as_str(), Some("explore.png"));
    assert!(text.lines().next().unwrap().starts_with("# Exported"));
}

/// The explorer binary on a real port with Plant 2's twist study, where a
/// 1024² map takes seconds.
struct Server {
    child: std::process::Child,
    port: u16,
    token: String,
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Server {
    fn start(target: &Path) -> Server {
        use std::io::BufRead;
        let mut child = std::process::Command::new(assert_cmd::cargo::cargo_bin("taut"))
            .args(["explore", "--threads", "2", "--backend", "cpu"])
            .arg(target)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        let mut line = String::new();
        std::io::BufReader::new(child.stdout.take().unwrap())
            .read_line(&mut line)
            .unwrap();
        let rest = line.trim().strip_prefix("http://127.0.0.1:").unwrap();
        let (port, query) = rest.split_once('/').unwrap();
        Server {
            port: port.parse().unwrap(),
            token: query.strip_prefix("?token=").unwrap().to_string(),
            child,
        }
    }

    /// Sends a map request; returns the open stream (the answer unread).
    fn send_map(&self, body: &str) -> std::net::TcpStream {
        use std::io::Write;
        let mut s = std::net::TcpStream::connect(("127.0.0.1", self.port)).unwrap();
        write!(
            s,
            "POST /api/map HTTP/1.1\r\nHost: localhost\r\nx-taut-token: {}\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
            self.token,
            body.len()
        )
        .unwrap();
        s
    }

    /// CPU seconds the process has used (utime + stime from /proc).
    fn cpu_seconds(&self) -> f64 {
        let stat = std::fs::read_to_string(format!("/proc/{}/stat", self.child.id())).unwrap();
        let rest = &stat[stat.rfind(')').unwrap() + 2..];
        let f: Vec<&str> = rest.split(' ').collect();
        // Fields 14 and 15 of stat (utime, stime), after the name: 12 and 13.
        let ticks: f64 = f[11].parse::<f64>().unwrap() + f[12].parse::<f64>().unwrap();
        ticks / 100.0
    }
}

const BIG_MAP: &str = r#"{"x": "twist", "y": "load", "nx": 1024, "ny": 1024, "panel": 7}"#;

/// Abandoned requests stop: twelve 1024² requests whose clients close their
/// connections leave the process's CPU time flat within a second, and a
/// normal request right after answers promptly. Before, each abandoned
/// evaluation ran to its end (a normal 21² request then took 23 s).
#[test]
fn abandoned_requests_stop_and_free_their_slot() {
    if !cfg!(target_os = "linux") {
        eprintln!("notice: the CPU-time check reads /proc; skipped off Linux");
        return;
    }
    use std::io::Read;
    let srv = Server::start(&repo("studies/plant2-twist.toml"));
    for i in 0..12 {
        // Requests of several panels (a newer seq of the same panel would
        // also stop the older one) and connections closed 100 ms in.
        let body = BIG_MAP.replace("\"panel\": 7", &format!("\"panel\": {i}"));
        let s = srv.send_map(&body);
        std::thread::sleep(std::time::Duration::from_millis(100));
        drop(s);
    }
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let c0 = srv.cpu_seconds();
    std::thread::sleep(std::time::Duration::from_millis(1000));
    let grew = srv.cpu_seconds() - c0;
    assert!(
        grew < 0.3,
        "the process used {grew:.2} CPU s in a second after every client left"
    );
    let t0 = std::time::Instant::now();
    let mut s = srv.send_map(r#"{"x": "twist", "y": "load", "nx": 21, "ny": 21}"#);
    let mut answer = Vec::new();
    s.read_to_end(&mut answer).unwrap();
    let took = t0.elapsed().as_secs_f64();
    assert!(
        answer.starts_with(b"HTTP/1.1 200"),
        "{}",
        String::from_utf8_lossy(&answer[..answer.len().min(300)])
    );
    assert!(
        took < 2.0,
        "a 21² map took {took:.2} s after abandoned ones"
    );
}

/// Ctrl-C stops the server within a second, even with evaluations running.
#[test]
fn ctrl_c_stops_the_server_within_a_second() {
    if !cfg!(unix) {
        return;
    }
    let mut srv = Server::start(&repo("studies/plant2-twist.toml"));
    let _open: Vec<_> = (0..4)
        .map(|i| srv.send_map(&BIG_MAP.replace("\"panel\": 7", &format!("\"panel\": {i}"))))
        .collect();
    std::thread::sleep(std::time::Duration::from_millis(500));
    let t0 = std::time::Instant::now();
    let ok = std::process::Command::new("kill")
        .args(["-INT", &srv.child.id().to_string()])
        .status()
        .unwrap();
    assert!(ok.success());
    let status = loop {
        if let Some(st) = srv.child.try_wait().unwrap() {
            break st;
        }
        assert!(
            t0.elapsed().as_secs_f64() < 3.0,
            "still running 3 s after Ctrl-C"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    let took = t0.elapsed().as_secs_f64();
    assert!(took < 1.0, "Ctrl-C took {took:.2} s");
    assert!(status.success(), "{status:?}");
}

mod http_properties {
    //! The HTTP API under random bodies, through the router: JSON of any
    //! shape (random keys, deep nesting, huge numbers, long lists), bodies
    //! of the right shape with random values, bytes that are not JSON. Each
    //! gets an answer below 500, no panic, within a bounded time and with a
    //! bounded body. The explorer has small map limits (64 values a side,
    //! 4096 points) so that a case that passes every check is cheap; the
    //! default limits' worst case is `request_fields_are_capped_before_any_work`.
    use super::*;
    use proptest::prelude::*;
    use serde_json::{json, Map, Value};
    use std::sync::OnceLock;

    fn small_explorer() -> Arc<AppState> {
        let backend = Box::new(taut::engine::cpu::CpuBackend { threads: 2 });
        let limits = Limits {
            max_points: 4096,
            max_side: 64,
        };
        let ex = Explorer::new(STUDY.into(), None, backend, 2, limits).unwrap();
        AppState::new(ex, TOKEN.into())
    }

    /// The explorer the random bodies share (their `panel`/`seq` pairs may
    /// make each other stale, and they run four at a time: 409 and 429 are
    /// answers like any other below 500).
    fn state() -> &'static Arc<AppState> {
        static ST: OnceLock<Arc<AppState>> = OnceLock::new();
        ST.get_or_init(small_explorer)
    }

    /// Numbers that break careless code: extremes, negative zero, subnormals,
    /// integers past u32 and u64, fractions where integers are expected.
    fn number() -> impl Strategy<Value = Value> {
        prop_oneof![
            any::<i64>().prop_map(Value::from),
            any::<u64>().prop_map(Value::from),
            any::<f64>()
                .prop_filter("JSON has no NaN or inf", |v| v.is_finite())
                .prop_map(Value::from),
            prop::sample::select(vec![
                0.0,
                -0.0,
                0.5,
                -1.0,
                1e308,
                -1e308,
                5e-324,
                4294967296.0,
                1.8446744073709552e19,
                1e30,
            ])
            .prop_map(Value::from),
        ]
    }

    /// Names the API knows (so random bodies hit real paths) and others.
    fn word() -> impl Strategy<Value = String> {
        prop_oneof![
            prop::sample::select(vec![
                "x", "y", "metric", "at", "nx", "ny", "levels", "panel", "seq", "index", "value",
                "plane", "draw", "theta", "tau", "fy", "network", "s_inf", "s_ls", "margin", "",
            ])
            .prop_map(String::from),
            "[a-zA-Z_.]{1,12}",
            "\\PC{0,8}",
        ]
    }

    fn leaf() -> impl Strategy<Value = Value> {
        prop_oneof![
            Just(Value::Null),
            any::<bool>().prop_map(Value::from),
            number(),
            word().prop_map(Value::from),
        ]
    }

    /// Any JSON value up to 8 levels deep.
    fn any_json() -> impl Strategy<Value = Value> {
        leaf().prop_recursive(8, 128, 8, |inner| {
            prop_oneof![
                prop::collection::vec(inner.clone(), 0..8).prop_map(Value::Array),
                prop::collection::vec((word(), inner), 0..8)
                    .prop_map(|kv| Value::Object(kv.into_iter().collect::<Map<_, _>>())),
            ]
        })
    }

    /// Mostly a value of the right type and range (so that cases reach the
    /// evaluation), sometimes anything.
    fn mostly(valid: impl Strategy<Value = Value> + 'static) -> BoxedStrategy<Value> {
        prop_oneof![14 => valid, 1 => number(), 1 => any_json()].boxed()
    }

    fn axis() -> BoxedStrategy<Value> {
        mostly(prop::sample::select(vec!["theta", "tau", "fy", "network"]).prop_map(Value::from))
    }

    fn held() -> impl Strategy<Value = Value> {
        let at = mostly(prop_oneof![
            (0u64..4).prop_map(|i| json!({ "index": i })),
            any::<u64>().prop_map(|i| json!({ "index": i })),
            (-200.0f64..200.0).prop_map(|v| json!({ "value": v })),
            number().prop_map(|v| json!({ "value": v })),
        ]);
        let name = prop_oneof![
            6 => prop::sample::select(vec!["theta", "tau", "fy", "network"]).prop_map(String::from),
            1 => word(),
        ];
        prop::collection::vec((name, at), 0..5)
            .prop_map(|kv| Value::Object(kv.into_iter().collect()))
    }

    fn size() -> BoxedStrategy<Value> {
        mostly(prop_oneof![
            (0u64..80).prop_map(Value::from),
            (0u64..100_000).prop_map(Value::from)
        ])
    }

    /// A map (or export) request of the right shape, random values, fields
    /// left out at random.
    fn map_body() -> impl Strategy<Value = Value> {
        (
            (
                axis(),
                axis(),
                prop::option::of(mostly(
                    prop::sample::select(vec!["s_inf", "s_ls", "margin"]).prop_map(Value::from),
                )),
                prop::option::of(held()),
            ),
            (prop::option::of(size()), prop::option::of(size())),
            prop::option::of(mostly(prop_oneof![
                prop::collection::vec(-0.5f64..2.0, 0..6).prop_map(Value::from),
                prop::collection::vec(number(), 0..40).prop_map(Value::Array),
                prop::collection::vec(number(), 0..2000).prop_map(Value::Array),
            ])),
            (
                prop::option::of(mostly((0u64..1100).prop_map(Value::from))),
                prop::option::of(mostly(any::<u64>().prop_map(Value::from))),
            ),
        )
            .prop_map(|((x, y, metric, at), (nx, ny), levels, (panel, seq))| {
                let mut m = Map::new();
                m.insert("x".into(), x);
                m.insert("y".into(), y);
                for (k, v) in [
                    ("metric", metric),
                    ("at", at),
                    ("nx", nx),
                    ("ny", ny),
                    ("levels", levels),
                    ("panel", panel),
                    ("seq", seq),
                ] {
                    if let Some(v) = v {
                        m.insert(k.into(), v);
                    }
                }
                Value::Object(m)
            })
    }

    fn point_body() -> impl Strategy<Value = Value> {
        (
            prop::option::of(held()),
            prop::option::of(mostly(prop_oneof![
                (0u64..3, 0u64..3).prop_map(|(i, j)| json!([i, j])),
                prop::collection::vec(number(), 0..4).prop_map(Value::Array),
            ])),
            prop::option::of(mostly(prop_oneof![
                (1u64..900, 1u64..900).prop_map(|(w, h)| json!([w, h])),
                (number(), number()).prop_map(|(w, h)| json!([w, h])),
            ])),
        )
            .prop_map(|(at, plane, draw)| {
                let mut m = Map::new();
                for (k, v) in [("at", at), ("plane", plane), ("draw", draw)] {
                    if let Some(v) = v {
                        m.insert(k.into(), v);
                    }
                }
                Value::Object(m)
            })
    }

    /// A map request every field of which is valid: two distinct map axes,
    /// sizes within the limits, held values on or off the grid, any finite
    /// levels (a network axis takes no resolution: it has its networks).
    /// Every one must be answered 200 (so the evaluation itself,
    /// not only the checks before it, meets random input).
    fn valid_map_body() -> impl Strategy<Value = Value> {
        let axes = ["theta", "tau", "fy", "network"];
        (
            (0usize..4, 1usize..4),
            prop::sample::select(vec!["s_inf", "s_ls", "margin"]),
            (2usize..=64, 2usize..=64),
            prop::collection::vec(-0.5f64..2.0, 0..6),
            (0u64..3, 30.0f64..150.0, -40.0f64..40.0, 0u64..2),
            any::<bool>(),
        )
            .prop_map(
                move |((i, d), metric, (nx, ny), levels, (fi, th, ta, ni), on_grid)| {
                    let (x, y) = (axes[i], axes[(i + d) % 4]);
                    let held = [
                        (
                            "theta",
                            if on_grid {
                                json!({ "index": 30 })
                            } else {
                                json!({ "value": th })
                            },
                        ),
                        (
                            "tau",
                            if on_grid {
                                json!({ "index": 0 })
                            } else {
                                json!({ "value": ta })
                            },
                        ),
                        ("fy", json!({ "index": fi })),
                        ("network", json!({ "index": ni })),
                    ];
                    let at: Map<String, Value> = held
                        .into_iter()
                        .filter(|(k, _)| *k != x && *k != y)
                        .map(|(k, v)| (k.to_string(), v))
                        .collect();
                    let mut body =
                        json!({ "x": x, "y": y, "metric": metric, "at": at, "levels": levels });
                    // a network axis has its own values, no resolution
                    for (k, axis, n) in [("nx", x, nx), ("ny", y, ny)] {
                        if axis != "network" {
                            body[k] = n.into();
                        }
                    }
                    body
                },
            )
    }

    /// One raw request; its status, body length and time.
    fn send(uri: &str, content_type: &str, body: Vec<u8>) -> (StatusCode, usize, f64) {
        let req = Request::builder()
            .method("POST")
            .uri(uri)
            .header("x-taut-token", TOKEN)
            .header("content-type", content_type)
            .body(Body::from(body))
            .unwrap();
        let t0 = std::time::Instant::now();
        let (status, len) = rt().block_on(async {
            let r = router(state().clone()).oneshot(req).await.unwrap();
            let status = r.status();
            let body = r.into_body().collect().await.unwrap().to_bytes();
            (status, body.len())
        });
        (status, len, t0.elapsed().as_secs_f64())
    }

    /// Under 500, at most 2 s, at most 1 MiB back (the largest map the
    /// limits allow is 4096 values plus its head and level curves).
    fn check(uri: &str, content_type: &str, body: Vec<u8>) -> Result<(), TestCaseError> {
        let shown = String::from_utf8_lossy(&body[..body.len().min(300)]).into_owned();
        let (status, len, secs) = send(uri, content_type, body);
        prop_assert!(status.as_u16() < 500, "{uri} {shown}: {status}");
        prop_assert!(secs < 2.0, "{uri} {shown}: {secs:.2} s");
        prop_assert!(len < 1 << 20, "{uri} {shown}: {len} bytes");
        Ok(())
    }

    const ENDPOINTS: [&str; 3] = ["/api/map", "/api/point", "/api/export"];

    proptest! {
        #![proptest_config(ProptestConfig { cases: 96, failure_persistence: None, ..ProptestConfig::default() })]

        #[test]
        fn any_json_body_is_answered_below_500(body in any_json(), e in 0usize..3) {
            check(ENDPOINTS[e], "application/json", body.to_string().into_bytes())?;
        }

        #[test]
        fn map_shaped_bodies_are_answered_below_500(body in map_body(), export in any::<bool>()) {
            let uri = if export { "/api/export" } else { "/api/map" };
            check(uri, "application/json", body.to_string().into_bytes())?;
        }

        #[test]
        fn valid_map_bodies_are_answered_200(body in valid_map_body(), export in any::<bool>()) {
            let uri = if export { "/api/export" } else { "/api/map" };
            // its own explorer, one request at a time, each with a newer `seq`
            static ST: OnceLock<Arc<AppState>> = OnceLock::new();
            static SEQ: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);
            let st = ST.get_or_init(small_explorer).clone();
            let mut body = body;
            body["seq"] = SEQ.fetch_add(1, std::sync::atomic::Ordering::Relaxed).into();
            let text = body.to_string();
            let t0 = std::time::Instant::now();
            let (status, answer) = rt().block_on(call(&st, "POST", uri, Some(body), Some(TOKEN)));
            let (len, secs) = (answer.len(), t0.elapsed().as_secs_f64());
            prop_assert_eq!(status, StatusCode::OK, "{} {}: {}", uri, text, String::from_utf8_lossy(&answer));
            prop_assert!(secs < 2.0, "{uri} {text}: {secs:.2} s");
            prop_assert!(len < 1 << 20, "{uri} {text}: {len} bytes");
        }

        #[test]
        fn point_shaped_bodies_are_answered_below_500(body in point_body()) {
            check("/api/point", "application/json", body.to_string().into_bytes())?;
        }

        #[test]
        fn bytes_that_are_not_json_are_answered_below_500(
            body in prop::collection::vec(any::<u8>(), 0..512),
            e in 0usize..3,
            ct in prop::sample::select(vec!["application/json", "text/plain", ""]),
        ) {
            check(ENDPOINTS[e], ct, body)?;
        }
    }

    /// Nesting far past serde_json's recursion limit, lists as long as the
    /// body limit allows, and a body past it: 4xx, quickly.
    #[test]
    fn deep_and_long_bodies_are_refused_quickly() {
        let deep = |d: usize| format!("{}{}", "[".repeat(d), "]".repeat(d));
        let cases: Vec<(String, &str)> = vec![
            (deep(20_000), "deep array"),
            (
                format!("{{\"x\":{}", "{\"a\":".repeat(10_000)) + &"}".repeat(10_001),
                "deep object",
            ),
            (
                format!(
                    "{{\"x\":\"theta\",\"y\":\"tau\",\"levels\":[{}]}}",
                    vec!["1e308"; 10_000].join(",")
                ),
                "10 000 levels",
            ),
            (
                format!(
                    "{{\"x\":\"theta\",\"y\":\"tau\",\"nx\":{}}}",
                    "9".repeat(5000)
                ),
                "a 5000-digit number",
            ),
            ("[".repeat(1 << 20), "a body past the limit"),
        ];
        for (body, what) in cases {
            for uri in ENDPOINTS {
                let (status, len, secs) = send(uri, "application/json", body.clone().into_bytes());
                assert!(status.is_client_error(), "{uri} {what}: {status}");
                assert!(
                    secs < 1.0 && len < 4096,
                    "{uri} {what}: {secs:.2} s, {len} bytes"
                );
            }
        }
    }
}

/// A CASPR model's study in the explorer (studies/point-xz-workspace.toml,
/// under gravity with force ranges): the map is `taut run`'s field to the
/// bit, and a point has the tensions inside the cables' ranges and no
/// drawing.
#[test]
fn a_caspr_study_explores_like_any_other() {
    let tmp = tempfile::tempdir().unwrap();
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/point-xz-workspace.toml");
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replace("steps = 191", "steps = 21");
    let study = write_file(tmp.path(), "pxz.toml", &text);
    // the model beside the copied study
    let models = tmp.path().join("models");
    std::fs::create_dir(&models).unwrap();
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/models/point_xz");
    std::fs::create_dir(models.join("point_xz")).unwrap();
    for f in ["point_xz_bodies.xml", "point_xz_cables.xml"] {
        std::fs::copy(src.join(f), models.join("point_xz").join(f)).unwrap();
    }
    let out = tmp.path().join("run");
    let (shape, field) = run_field(&study, &out, "s_inf");
    assert_eq!(shape, [21, 21]);
    let backend = Box::new(taut::engine::cpu::CpuBackend { threads: 2 });
    let ex = Explorer::new(text, Some(&study), backend, 2, Limits::default()).unwrap();
    let st = AppState::new(ex, TOKEN.into());
    let rt = rt();
    let body = serde_json::json!({"x": "x", "y": "z", "metric": "s_inf"});
    let (status, b) = rt.block_on(call(&st, "POST", "/api/map", Some(body), Some(TOKEN)));
    assert_eq!(status, StatusCode::OK, "{}", String::from_utf8_lossy(&b));
    let (_, vals) = decode_map(&b);
    for iz in 0..21 {
        for ix in 0..21 {
            assert!(
                same_bits(field[ix * 21 + iz], vals[iz * 21 + ix]),
                "({ix}, {iz})"
            );
        }
    }
    let body = serde_json::json!({"at": {"x": {"index": 10}, "z": {"index": 10}}});
    let (status, b) = rt.block_on(call(&st, "POST", "/api/point", Some(body), Some(TOKEN)));
    assert_eq!(status, StatusCode::OK, "{}", String::from_utf8_lossy(&b));
    let p: serde_json::Value = serde_json::from_slice(&b).unwrap();
    let t: Vec<f64> = p["t_inf"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert!(
        t.iter().all(|&x| (5.0 - 1e-9..=100.0 + 1e-9).contains(&x)),
        "{t:?}"
    );
    assert_eq!(p["svg"], "");
    // the point is f64, the field f32
    assert!((p["s_inf"].as_f64().unwrap() - field[10 * 21 + 10]).abs() < 1e-6);
}
