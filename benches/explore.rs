//! `taut explore`'s server-side latency, request to last byte, for 256²
//! maps on the CPU backend (`cargo bench --bench explore`), each against
//! the engine alone on the same points in the same process (the view's
//! study evaluated chunk by chunk, no HTTP, no level curves, no encoding):
//!
//! - Fig. 3's networks (θ × τ, S∞), target ≤ 20 ms;
//! - a drag of Fig. 3's bar length (each request another length), ≤ 20 ms;
//! - Plant 1 (θ₁ × θ₂ at the middle of θ₃, θ₄; worst case over its ±5 N·m box), target ≤ 80 ms;
//! - Plant 2 (twist × load, S∞), target ≤ 150 ms;
//! - a torque slider moving over Plant 1 (network mode) and Plant 2 after
//!   another metric: the geometries from the prepared-geometry cache, against
//!   the same requests with it emptied before each.
//!
//! Each is timed 7 times through the axum router (a `tower` oneshot:
//! routing, token check, JSON parse, evaluation on the blocking pool,
//! level curves, encoding, the body collected); the median, the spread
//! (min–max) and the median's ratio to the engine's median are printed.

use axum::body::Body;
use axum::http::Request;
use http_body_util::BodyExt;
use std::path::Path;
use std::time::Instant;
use taut::explore::server::{router, AppState};
use taut::explore::{Explorer, Limits, MapRequest};
use tower::ServiceExt;

const TOKEN: &str = "bench";
const REPS: usize = 7;

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

/// Where a bench's explorer comes from: a study file or a bare network.
enum Source {
    Study(&'static str),
    Network(&'static str),
}

fn explorer(source: &Source) -> std::sync::Arc<AppState> {
    let threads = rayon::current_num_threads();
    let backend = Box::new(taut::engine::cpu::CpuBackend { threads });
    let ex = match source {
        Source::Study(study) => {
            let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(study);
            let text = std::fs::read_to_string(&path).unwrap();
            Explorer::new(text, Some(&path), backend, threads, Limits::default())
        }
        Source::Network(net) => {
            let text = taut::explore::network_study(net).unwrap();
            Explorer::new(text, None, backend, threads, Limits::default())
        }
    }
    .unwrap();
    AppState::new(ex, TOKEN.into())
}

/// One request through the router; its time (ms) and body length.
fn serve(
    st: &std::sync::Arc<AppState>,
    mut body: serde_json::Value,
    seq: u64,
    rt: &tokio::runtime::Runtime,
) -> (f64, usize) {
    body["seq"] = seq.into();
    let r = Request::builder()
        .method("POST")
        .uri("/api/map")
        .header("x-taut-token", TOKEN)
        .header("content-type", "application/json")
        .body(Body::from(body.to_string()))
        .unwrap();
    let t0 = Instant::now();
    let b = rt.block_on(async {
        let resp = router(st.clone()).oneshot(r).await.unwrap();
        assert!(resp.status().is_success(), "{}", resp.status());
        resp.into_body().collect().await.unwrap().to_bytes()
    });
    (t0.elapsed().as_secs_f64() * 1e3, b.len())
}

fn spread(v: &[f64]) -> (f64, f64) {
    (
        v.iter().copied().fold(f64::INFINITY, f64::min),
        v.iter().copied().fold(0.0, f64::max),
    )
}

fn bench(
    name: &str,
    source: Source,
    req: serde_json::Value,
    target_ms: f64,
    rt: &tokio::runtime::Runtime,
) {
    bench_each(name, source, |_| req.clone(), target_ms, rt)
}

/// Request `i` given by `req(i)` as a map of new geometries (the explorer
/// without its prepared-geometry cache: what a geometry slider or a first
/// view gets): the server against the engine alone; and the same requests
/// filling the cache (emptied before each, asked for again), its cost.
fn bench_each(
    name: &str,
    source: Source,
    req: impl Fn(usize) -> serde_json::Value,
    target_ms: f64,
    rt: &tokio::runtime::Runtime,
) {
    let mut st = explorer(&source);
    std::sync::Arc::get_mut(&mut st)
        .expect("one owner")
        .explorer
        .cache_geometries = false;
    // The engine alone: the same views evaluated, nothing else.
    let mut engine = Vec::new();
    for i in 0..REPS {
        let parsed: MapRequest = serde_json::from_value(req(i)).unwrap();
        let m = st.explorer.map(&parsed, &|| false).unwrap();
        engine.push(m.head.eval_ms);
        std::hint::black_box(m);
    }
    let mut server = Vec::new();
    let mut bytes = 0;
    for i in 0..REPS {
        let (ms, b) = serve(&st, req(i), i as u64 + 1, rt);
        server.push(ms);
        bytes = b;
    }
    let filling = {
        let st = explorer(&source);
        serve(&st, req(0), 1, rt);
        let mut v = Vec::new();
        for i in 0..REPS {
            st.explorer.prepared.clear();
            v.push(serve(&st, req(i), i as u64 + 2, rt).0);
        }
        median(&mut v)
    };
    let (lo, hi) = spread(&server);
    let (ms, eng) = (median(&mut server), median(&mut engine));
    println!(
        "{name:<34} {ms:8.1} ms median ({lo:.1}–{hi:.1}) | engine alone {eng:8.1} ms | server/engine {:.2}× | filling the cache {filling:.1} ms ({:.2}×) | {} KiB | target ≤ {target_ms} ms: {}",
        ms / eng,
        filling / ms,
        bytes / 1024,
        if ms <= target_ms { "met" } else { "MISSED" }
    );
}

/// A torque slider moving: request `i + 1` differs from request `i` in a
/// torque only, so its geometries are the cache's; timed against the same
/// requests with the cache emptied before each, in this process.
fn bench_torque_move(
    name: &str,
    source: Source,
    req: impl Fn(usize) -> serde_json::Value,
    target_ms: f64,
    rt: &tokio::runtime::Runtime,
) {
    let st = explorer(&source);
    let mut cold = Vec::new();
    for i in 1..=REPS {
        st.explorer.prepared.clear();
        cold.push(serve(&st, req(i), i as u64, rt).0);
    }
    st.explorer.prepared.clear();
    serve(&st, req(0), 100, rt);
    let mut warm = Vec::new();
    for i in 1..=REPS {
        warm.push(serve(&st, req(i), 100 + i as u64, rt).0);
    }
    let (lo, hi) = spread(&warm);
    let (w, c) = (median(&mut warm), median(&mut cold));
    println!(
        "{name:<34} {w:8.1} ms median ({lo:.1}–{hi:.1}) | geometries prepared anew {c:8.1} ms | cached/anew {:.2}× | target ≤ {target_ms} ms: {}",
        w / c,
        if w <= target_ms { "met" } else { "MISSED" }
    );
}

fn main() {
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap();
    println!(
        "taut explore, 256² maps, CPU backend, {} threads; {REPS} requests each",
        rayon::current_num_threads()
    );
    bench(
        "Fig. 3 (θ × τ, S∞, tensegrity)",
        Source::Study("studies/paper-fig3.toml"),
        serde_json::json!({"x": "theta", "y": "tau", "metric": "s_inf", "nx": 256, "ny": 256, "at": {"network": {"index": 1}}}),
        20.0,
        &rt,
    );
    bench(
        "Fig. 3 (θ × τ, S∞, pulleys)",
        Source::Study("studies/paper-fig3.toml"),
        serde_json::json!({"x": "theta", "y": "tau", "metric": "s_inf", "nx": 256, "ny": 256, "at": {"network": {"index": 0}}}),
        20.0,
        &rt,
    );
    // A drag of the bar's length (the request carries an edit; each
    // request moves it, as a drag does).
    bench_each(
        "Fig. 3 network drag (bar length)",
        Source::Study("studies/paper-fig3.toml"),
        |i| {
            serde_json::json!({"x": "theta", "y": "tau", "metric": "s_inf", "nx": 256, "ny": 256,
            "at": {"network": {"index": 1}},
            "edit": {"params": {"bar.link.length": 0.8 + 0.01 * i as f64}}})
        },
        20.0,
        &rt,
    );
    bench(
        "Plant 1 (θ₁ × θ₂, worst case)",
        Source::Study("studies/plant1-workspace.toml"),
        serde_json::json!({"x": "theta1", "y": "theta2", "metric": "worst_case", "nx": 256, "ny": 256}),
        80.0,
        &rt,
    );
    bench(
        "Plant 2 (twist × load, S∞)",
        Source::Study("studies/plant2-twist.toml"),
        serde_json::json!({"x": "twist", "y": "load", "metric": "s_inf", "nx": 256, "ny": 256}),
        150.0,
        &rt,
    );
    bench_torque_move(
        "Plant 1 network, τ₁ slider (θ₁ × θ₂)",
        Source::Network("plant1"),
        |i| {
            serde_json::json!({"x": "q0", "y": "q1", "metric": "s_inf", "nx": 256, "ny": 256,
            "at": {"tau0": {"index": 10 + i}}})
        },
        80.0,
        &rt,
    );
    bench_torque_move(
        "Plant 2 twist × load, S∞ after S₂",
        Source::Study("studies/plant2-twist.toml"),
        |i| serde_json::json!({"x": "twist", "y": "load", "metric": if i == 0 { "s_ls" } else { "s_inf" }, "nx": 256, "ny": 256}),
        150.0,
        &rt,
    );
}
