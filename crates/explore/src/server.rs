//! The explorer over HTTP (axum on tokio): one page, shipped inside the
//! binary, and four JSON endpoints.
//!
//! ```text
//! GET  /                 the page (HTML, JS and CSS in one document)
//! GET  /api/study        Explorer::describe
//! POST /api/map          MapRequest → u32 LE length of a JSON MapHead, the head,
//!                        zero padding to 8 bytes, then nx·ny values (f32 or
//!                        f64 LE, row-major: y rows of x values; NaN = infeasible)
//! POST /api/point        PointRequest → PointInfo (JSON)
//! POST /api/export       MapRequest → the view as a study TOML
//! POST /api/network      MapRequest → the view's (edited) network as a network TOML
//! ```
//!
//! Every request must carry the token printed with the URL (`?token=` or
//! the `x-taut-token` header), as Jupyter does: anything else on the
//! machine cannot drive the engine or read the study through the port.
//! Bodies are capped at 64 KiB, grids at `Limits::max_points`, evaluation
//! at [`MAX_IN_FLIGHT`] concurrent requests (429 beyond). A map request
//! carries `panel` and `seq`: a newer `seq` of the same panel makes the
//! older one stop between chunks (409), so a moving slider never queues
//! stale maps.

use super::point::PointRequest;
use super::{ExploreError, Explorer, MapRequest};
use axum::body::Body;
use axum::extract::{DefaultBodyLimit, Request, State};
use axum::http::{header, HeaderValue, StatusCode};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::{Json, Router};
use std::collections::HashMap;
use std::future::IntoFuture;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

/// Evaluations (maps and points) running at once.
pub const MAX_IN_FLIGHT: usize = 4;
/// Largest request body.
pub const MAX_BODY: usize = 64 << 10;

const PAGE: &str = include_str!("page.html");

pub struct AppState {
    pub explorer: Explorer,
    pub token: String,
    slots: Arc<tokio::sync::Semaphore>,
    latest: Mutex<HashMap<u32, u64>>,
    /// Set on Ctrl-C: every evaluation stops at its next chunk.
    stopping: AtomicBool,
}

impl AppState {
    pub fn new(explorer: Explorer, token: String) -> Arc<AppState> {
        Arc::new(AppState {
            explorer,
            token,
            slots: Arc::new(tokio::sync::Semaphore::new(MAX_IN_FLIGHT)),
            latest: Mutex::new(HashMap::new()),
            stopping: AtomicBool::new(false),
        })
    }

    /// Asks every evaluation to stop between chunks (the server is going down).
    pub fn stop(&self) {
        self.stopping.store(true, Ordering::Relaxed);
    }
}

/// Trips its flag when dropped: held by a request's future, so a client
/// that closes its connection (axum drops the future) stops the evaluation.
struct TripOnDrop(Arc<AtomicBool>);

impl Drop for TripOnDrop {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Relaxed);
    }
}

/// A random token: 128 bits from the OS.
pub fn new_token() -> String {
    let mut b = [0u8; 16];
    let ok = std::fs::File::open("/dev/urandom")
        .and_then(|mut f| std::io::Read::read_exact(&mut f, &mut b))
        .is_ok();
    if !ok {
        // No /dev/urandom: hash what differs between processes and moments.
        use sha2::Digest;
        let t = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap_or_default();
        let h = sha2::Sha256::digest(format!("{:?}{}{:p}", t, std::process::id(), &b));
        b.copy_from_slice(&h[..16]);
    }
    b.iter().map(|x| format!("{x:02x}")).collect()
}

fn text(status: u16, msg: impl Into<String>) -> Response {
    (
        StatusCode::from_u16(status).unwrap_or(StatusCode::BAD_REQUEST),
        [(header::CONTENT_TYPE, "text/plain; charset=utf-8")],
        msg.into(),
    )
        .into_response()
}

impl IntoResponse for ExploreError {
    fn into_response(self) -> Response {
        text(self.status(), self.to_string())
    }
}

/// Constant-time comparison of the token.
fn same(a: &str, b: &str) -> bool {
    a.len() == b.len() && a.bytes().zip(b.bytes()).fold(0u8, |d, (x, y)| d | (x ^ y)) == 0
}

async fn require_token(State(st): State<Arc<AppState>>, req: Request, next: Next) -> Response {
    let from_query = req.uri().query().and_then(|q| {
        q.split('&')
            .find_map(|kv| kv.strip_prefix("token="))
            .map(str::to_string)
    });
    let from_header = req
        .headers()
        .get("x-taut-token")
        .and_then(|v| v.to_str().ok())
        .map(str::to_string);
    match from_header.or(from_query) {
        Some(t) if same(&t, &st.token) => next.run(req).await,
        Some(_) => text(401, "wrong token: open the URL taut explore printed"),
        None => text(
            401,
            "missing token: open the URL taut explore printed (it ends in ?token=…)",
        ),
    }
}

pub fn router(state: Arc<AppState>) -> Router {
    Router::new()
        .route("/", get(page))
        .route("/api/study", get(study))
        .route("/api/map", post(map))
        .route("/api/point", post(point))
        .route("/api/export", post(export))
        .route("/api/network", post(network))
        .fallback(|| async {
            text(
                404,
                "no such page; the explorer serves / and /api/{study,map,point,export,network}",
            )
        })
        .layer(axum::middleware::from_fn_with_state(
            state.clone(),
            require_token,
        ))
        .layer(DefaultBodyLimit::max(MAX_BODY))
        .with_state(state)
}

async fn page(State(st): State<Arc<AppState>>) -> Response {
    let html = PAGE.replace("__TAUT_TOKEN__", &st.token);
    let mut r = html.into_response();
    r.headers_mut().insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static("text/html; charset=utf-8"),
    );
    r.headers_mut()
        .insert(header::CACHE_CONTROL, HeaderValue::from_static("no-store"));
    r
}

async fn study(State(st): State<Arc<AppState>>) -> Response {
    Json(st.explorer.describe()).into_response()
}

/// Runs `f` on a blocking thread once a slot is free (429 if none is).
/// `f` gets a `stop()` to ask between chunks: true once the request was
/// abandoned (its future dropped) or the server is stopping. The slot is
/// held by the blocking work itself, so it is free again only when the
/// work has really ended, not when the client went away.
async fn evaluate<T: Send + 'static>(
    st: &Arc<AppState>,
    f: impl FnOnce(&Explorer, &(dyn Fn() -> bool + Sync)) -> Result<T, ExploreError> + Send + 'static,
) -> Result<T, ExploreError> {
    let permit = st
        .slots
        .clone()
        .try_acquire_owned()
        .map_err(|_| ExploreError::Busy)?;
    let abandoned = Arc::new(AtomicBool::new(false));
    let _trip = TripOnDrop(abandoned.clone());
    let st2 = st.clone();
    tokio::task::spawn_blocking(move || {
        let _permit = permit;
        let stop = || abandoned.load(Ordering::Relaxed) || st2.stopping.load(Ordering::Relaxed);
        f(&st2.explorer, &stop)
    })
    .await
    .map_err(|e| ExploreError::Internal(format!("the evaluation panicked: {e}")))?
}

/// The map response body: head length, head, padding, values.
pub fn encode_map(m: &super::view::Map) -> Vec<u8> {
    let head = serde_json::to_vec(&m.head).expect("a map head serializes");
    let mut out = Vec::with_capacity(head.len() + 16 + m.values.len() * 8);
    out.extend_from_slice(&(head.len() as u32).to_le_bytes());
    out.extend_from_slice(&head);
    while out.len() % 8 != 0 {
        out.push(0);
    }
    out.extend_from_slice(&m.values.bytes());
    out
}

async fn map(State(st): State<Arc<AppState>>, Json(req): Json<MapRequest>) -> Response {
    let (panel, seq) = (req.panel, req.seq);
    // Checked here too: the table of latest seqs is written before the work.
    if let Err(e) = req.check(st.explorer.study.axes.len()) {
        return e.into_response();
    }
    {
        let mut l = st.latest.lock().expect("not poisoned");
        let e = l.entry(panel).or_insert(0);
        if seq < *e {
            return ExploreError::Stale.into_response();
        }
        *e = seq;
    }
    let st2 = st.clone();
    let r = evaluate(&st, move |ex, stop| {
        let stale = || {
            stop()
                || st2
                    .latest
                    .lock()
                    .map(|l| l.get(&panel).copied().unwrap_or(0) > seq)
                    .unwrap_or(false)
        };
        ex.map(&req, &stale)
    })
    .await;
    match r {
        Ok(m) => (
            [(header::CONTENT_TYPE, "application/octet-stream")],
            Body::from(encode_map(&m)),
        )
            .into_response(),
        Err(e) => e.into_response(),
    }
}

async fn point(State(st): State<Arc<AppState>>, Json(req): Json<PointRequest>) -> Response {
    match evaluate(&st, move |ex, _| ex.point(&req)).await {
        Ok(p) => Json(p).into_response(),
        Err(e) => e.into_response(),
    }
}

async fn export(State(st): State<Arc<AppState>>, Json(req): Json<MapRequest>) -> Response {
    match st.explorer.export_toml(&req) {
        Ok(t) => (
            [
                (header::CONTENT_TYPE, "application/toml; charset=utf-8"),
                (
                    header::CONTENT_DISPOSITION,
                    "attachment; filename=\"explore-view.toml\"",
                ),
            ],
            t,
        )
            .into_response(),
        Err(e) => e.into_response(),
    }
}

async fn network(State(st): State<Arc<AppState>>, Json(req): Json<MapRequest>) -> Response {
    match st.explorer.export_network(&req) {
        Ok(t) => (
            [
                (header::CONTENT_TYPE, "application/toml; charset=utf-8"),
                (
                    header::CONTENT_DISPOSITION,
                    "attachment; filename=\"explore-network.toml\"",
                ),
            ],
            t,
        )
            .into_response(),
        Err(e) => e.into_response(),
    }
}

/// How long Ctrl-C waits for open requests before the server returns anyway.
pub const SHUTDOWN_GRACE: std::time::Duration = std::time::Duration::from_millis(300);

/// Serves `state` on `listener` until `shutdown` completes (Ctrl-C for
/// `taut explore`): then every evaluation is told to stop at its next
/// chunk, open requests get [`SHUTDOWN_GRACE`] to finish, and it returns.
/// (The caller's runtime should also be shut down with a timeout: a
/// blocking evaluation between two chunks is not waited for.)
pub async fn serve(
    listener: tokio::net::TcpListener,
    state: Arc<AppState>,
    shutdown: impl std::future::Future<Output = ()> + Send + 'static,
) -> std::io::Result<()> {
    let (tx, rx) = tokio::sync::oneshot::channel::<()>();
    let st = state.clone();
    let server = axum::serve(listener, router(state)).with_graceful_shutdown(async move {
        shutdown.await;
        st.stop();
        let _ = tx.send(());
    });
    let server = server.into_future();
    tokio::pin!(server);
    tokio::select! {
        r = &mut server => r,
        _ = async {
            let _ = rx.await;
            tokio::time::sleep(SHUTDOWN_GRACE).await;
        } => Ok(()),
    }
}
