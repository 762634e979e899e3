//! `taut explore`'s server-side latency, request to last byte, for 256²
//! maps on the CPU backend (`cargo bench --bench explore`), each against
//! the engine alone on the same points in the same process (the view's
//! study evaluated chunk by chunk, no HTTP, no level curves, no encoding):
//!
//! - Fig. 3's networks (θ × τ, S∞), target ≤ 20 ms;
//! - a drag of Fig. 3's bar length (each request another length), ≤ 20 ms;
//! - Plant 1 (θ₁ × θ₂ at the middle of θ₃, θ₄; worst case over its ±5 N·m box), target ≤ 80 ms;
//! - Plant 2 (twist × load, S∞), target ≤ 150 ms.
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

fn bench(
    name: &str,
    study: &str,
    req: serde_json::Value,
    target_ms: f64,
    rt: &tokio::runtime::Runtime,
) {
    bench_each(name, study, |_| req.clone(), target_ms, rt)
}

/// [`bench`] with request `i` given by `req(i)`.
fn bench_each(
    name: &str,
    study: &str,
    req: impl Fn(usize) -> serde_json::Value,
    target_ms: f64,
    rt: &tokio::runtime::Runtime,
) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(study);
    let text = std::fs::read_to_string(&path).unwrap();
    let threads = rayon::current_num_threads();
    let backend = Box::new(taut::engine::cpu::CpuBackend { threads });
    let ex = Explorer::new(text, Some(&path), backend, threads, Limits::default()).unwrap();
    let st = AppState::new(ex, TOKEN.into());
    // The engine alone: the same views evaluated, nothing else.
    let mut engine = Vec::new();
    for i in 0..REPS {
        let parsed: MapRequest = serde_json::from_value(req(i)).unwrap();
        let t0 = Instant::now();
        let m = st.explorer.map(&parsed, &|| false).unwrap();
        engine.push(m.head.eval_ms);
        std::hint::black_box((m, t0));
    }
    let mut server = Vec::new();
    let mut bytes = 0;
    for i in 0..REPS {
        let mut body = req(i);
        body["seq"] = (i as u64 + 1).into();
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
        server.push(t0.elapsed().as_secs_f64() * 1e3);
        bytes = b.len();
    }
    let (lo, hi) = (
        server.iter().copied().fold(f64::INFINITY, f64::min),
        server.iter().copied().fold(0.0, f64::max),
    );
    let (ms, eng) = (median(&mut server), median(&mut engine));
    println!(
        "{name:<34} {ms:8.1} ms median ({lo:.1}–{hi:.1}) | engine alone {eng:8.1} ms | server/engine {:.2}× | {} KiB | target ≤ {target_ms} ms: {}",
        ms / eng,
        bytes / 1024,
        if ms <= target_ms { "met" } else { "MISSED" }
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
        "studies/paper-fig3.toml",
        serde_json::json!({"x": "theta", "y": "tau", "metric": "s_inf", "nx": 256, "ny": 256, "at": {"network": {"index": 1}}}),
        20.0,
        &rt,
    );
    bench(
        "Fig. 3 (θ × τ, S∞, pulleys)",
        "studies/paper-fig3.toml",
        serde_json::json!({"x": "theta", "y": "tau", "metric": "s_inf", "nx": 256, "ny": 256, "at": {"network": {"index": 0}}}),
        20.0,
        &rt,
    );
    // A drag of the bar's length (the request carries an edit; each
    // request moves it, as a drag does).
    bench_each(
        "Fig. 3 network drag (bar length)",
        "studies/paper-fig3.toml",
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
        "studies/plant1-workspace.toml",
        serde_json::json!({"x": "theta1", "y": "theta2", "metric": "worst_case", "nx": 256, "ny": 256}),
        80.0,
        &rt,
    );
    bench(
        "Plant 2 (twist × load, S∞)",
        "studies/plant2-twist.toml",
        serde_json::json!({"x": "twist", "y": "load", "metric": "s_inf", "nx": 256, "ny": 256}),
        150.0,
        &rt,
    );
}
