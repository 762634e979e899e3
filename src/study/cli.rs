//! `taut run` and `taut merge`.

use crate::engine::run::{merge, run_study, RunOptions};
use crate::study::{Study, DEFAULT_MAX_POINTS};
use anyhow::{bail, Context, Result};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Subcommand, Debug)]
pub enum StudyCommand {
    /// Run a study file into a result directory (fields, reductions, manifest).
    Run(RunArgs),
    /// Join the directories of sharded runs into one result.
    Merge(MergeArgs),
}

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum BackendChoice {
    /// f64 on all cores (rayon): the reference.
    Cpu,
}

#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// The study TOML file.
    pub study: PathBuf,
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
    #[arg(long, value_enum, default_value = "cpu")]
    pub backend: BackendChoice,
    /// Evaluate only shard K of N (1 ≤ K ≤ N); join shards with `taut merge`.
    #[arg(long, value_parser = parse_shard)]
    pub shard: Option<(u64, u64)>,
    /// Continue a killed or partial run in --out, keeping its finished chunks.
    #[arg(long)]
    pub resume: bool,
    /// No progress output.
    #[arg(long, short)]
    pub quiet: bool,
    /// Refuse grids with more points than this.
    #[arg(long, default_value_t = DEFAULT_MAX_POINTS)]
    pub max_points: u64,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Keep the chunk files after assembling the result.
    #[arg(long)]
    pub keep_chunks: bool,
}

#[derive(clap::Args, Debug)]
pub struct MergeArgs {
    /// Shard output directories.
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Where to write the merged result.
    #[arg(long)]
    pub out: PathBuf,
    /// Copy the chunk files into --out as well.
    #[arg(long)]
    pub keep_chunks: bool,
}

fn parse_shard(s: &str) -> Result<(u64, u64), String> {
    let (k, n) = s
        .split_once('/')
        .ok_or_else(|| format!("`{s}`: write K/N, e.g. 2/8"))?;
    let k: u64 = k
        .trim()
        .parse()
        .map_err(|_| format!("`{s}`: K is not a number"))?;
    let n: u64 = n
        .trim()
        .parse()
        .map_err(|_| format!("`{s}`: N is not a number"))?;
    if n == 0 || k == 0 || k > n {
        return Err(format!("`{s}`: need 1 ≤ K ≤ N"));
    }
    Ok((k, n))
}

impl StudyCommand {
    pub fn run(self) -> Result<ExitCode> {
        match self {
            StudyCommand::Run(a) => {
                let study = Study::load(&a.study)?;
                let threads = a.threads.unwrap_or_else(rayon::current_num_threads).max(1);
                let backend = match a.backend {
                    BackendChoice::Cpu => crate::engine::cpu::CpuBackend { threads },
                };
                let opts = RunOptions {
                    out: a.out.clone(),
                    shard: a.shard,
                    resume: a.resume,
                    quiet: a.quiet,
                    max_points: a.max_points,
                    threads: Some(threads),
                    keep_chunks: a.keep_chunks,
                };
                if !a.quiet {
                    eprintln!(
                        "{}: {} points, {} chunks, backend {}",
                        study.title,
                        study.points(),
                        study.points().div_ceil(study.chunk_points),
                        crate::engine::Backend::describe(&backend)
                    );
                }
                let s = run_study(&study, &backend, &opts)?;
                if let Some(m) = &s.manifest {
                    if !a.quiet {
                        eprintln!(
                            "done: {} points in {:.3} s ({:.3e} points/s), files written in {:.3} s; {} chunks computed, {} reused",
                            m.points, m.eval_seconds, m.points_per_second, m.write_seconds, m.chunks_computed, m.chunks_reused
                        );
                        for f in &m.fields {
                            eprintln!(
                                "  {}  {:?} {}  ({} infeasible)",
                                a.out.join(&f.file).display(),
                                f.shape,
                                f.dtype,
                                f.infeasible
                            );
                        }
                        for r in &m.reductions {
                            eprintln!("  {}", a.out.join(&r.file).display());
                        }
                    }
                    if !study.plots.is_empty() {
                        let rs = crate::plot::ResultSet::with_manifest(&a.out, m.clone());
                        for p in &study.plots {
                            let mut req = p.clone();
                            req.file = a.out.join(&p.file);
                            let r = crate::plot::render(&rs, &req).with_context(|| {
                                format!("drawing [[plot]] `{}`", p.file.display())
                            })?;
                            if !a.quiet {
                                eprintln!("  {}", crate::plot::cli::describe(&r));
                            }
                        }
                    }
                } else if !a.quiet {
                    let (k, n) = a.shard.unwrap_or((1, 1));
                    eprintln!(
                        "shard {k}/{n}: {} chunks computed, {} reused in {:.3} s; join the shards with `taut merge DIR... --out OUT`",
                        s.chunks_computed, s.chunks_reused, s.eval_seconds
                    );
                }
                Ok(ExitCode::SUCCESS)
            }
            StudyCommand::Merge(a) => {
                if a.dirs.iter().any(|d| d == &a.out) {
                    bail!("--out must differ from the shard directories");
                }
                let m = merge(&a.dirs, &a.out, a.keep_chunks)?;
                eprintln!("merged {} chunks into {}", m.chunks, a.out.display());
                Ok(ExitCode::SUCCESS)
            }
        }
    }
}
