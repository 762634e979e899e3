//! `taut explore`: the explorer's web server (library side: `crate::explore`).

use crate::engine::select::select_backend;
use crate::explore::server::{new_token, serve, AppState};
use crate::explore::{network_study, Explorer, Limits};
use anyhow::{Context, Result};
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args, Debug)]
pub struct ExploreArgs {
    /// A study TOML file, or a network (built-in name or network TOML file).
    pub target: String,
    /// Address to listen on (127.0.0.1: this machine only).
    #[arg(long, default_value = "127.0.0.1")]
    pub host: String,
    /// Port (0: any free one).
    #[arg(long, default_value_t = 0)]
    pub port: u16,
    #[arg(long, value_enum, default_value = "cpu")]
    pub backend: super::args::BackendArg,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Most grid points one map may have.
    #[arg(long, default_value_t = 1 << 20)]
    pub max_points: u64,
}

pub fn run(a: ExploreArgs) -> Result<ExitCode> {
    let path = PathBuf::from(&a.target);
    let is_study = path.is_file()
        && std::fs::read_to_string(&path)
            .map(|t| t.contains("[[axes]]"))
            .unwrap_or(false);
    let (text, source) = if is_study {
        let t = std::fs::read_to_string(&path)
            .with_context(|| format!("reading {}", path.display()))?;
        (t, Some(path.as_path()))
    } else {
        (network_study(&a.target)?, None)
    };
    let threads = a.threads.unwrap_or_else(rayon::current_num_threads).max(1);
    let study = crate::study::Study::parse(&text, source)?;
    let backend = select_backend(a.backend.into(), &study, threads, false)
        .map_err(|e| anyhow::anyhow!("--backend gpu: {e}"))?;
    let limits = Limits {
        max_points: a.max_points,
        ..Limits::default()
    };
    let explorer = Explorer::new(text, source, backend, threads, limits)?;
    let token = new_token();
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("starting the async runtime")?;
    rt.block_on(async move {
        let listener = tokio::net::TcpListener::bind((a.host.as_str(), a.port))
            .await
            .with_context(|| format!("listening on {}:{}", a.host, a.port))?;
        let addr = listener.local_addr()?;
        let host = if addr.ip().is_ipv6() {
            format!("[{}]", addr.ip())
        } else {
            addr.ip().to_string()
        };
        println!("http://{host}:{}/?token={token}", addr.port());
        std::io::stdout().flush()?;
        eprintln!(
            "taut explore: {} ({}); open the URL above; Ctrl-C stops",
            explorer.study.title,
            explorer.backend.describe()
        );
        if !addr.ip().is_loopback() {
            eprintln!("notice: listening on {} — reachable from other machines (the token is still required)", addr.ip());
        }
        let ctrl_c = async {
            let _ = tokio::signal::ctrl_c().await;
        };
        serve(listener, AppState::new(explorer, token), ctrl_c).await?;
        anyhow::Ok(())
    })?;
    // An evaluation still inside a chunk is not waited for (the process ends).
    rt.shutdown_timeout(std::time::Duration::from_millis(100));
    Ok(ExitCode::SUCCESS)
}
