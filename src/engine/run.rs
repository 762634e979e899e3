//! Running a study into a result directory:
//!
//! ```text
//! DIR/plan.json          what the chunks are (written first)
//! DIR/chunks/*.bin       finished chunks (removed once the result is assembled)
//! DIR/shard-K-of-N.json  what a shard run did (shard runs only)
//! DIR/<metric>.npy       dense fields, user axis order, NaN = infeasible
//! DIR/<metric>_over_<axes>.csv   reductions
//! DIR/manifest.json      axes, fields, dtype, shape, counts, timings, backend
//! ```
//!
//! Chunks are numbered; shard `K/N` (1 ≤ K ≤ N) owns the chunks with
//! `index mod N = K − 1`. `--resume` keeps every complete chunk file.
//! Reductions are merged in chunk order, so sharded, resumed and plain runs
//! give identical bytes.

use super::{chunks, kept_of, Agg, Backend, Chunk, Odometer};
use crate::output::{chunkfile, npy, AxisEntry, FieldEntry, Manifest, Plan, ReductionEntry};
use crate::study::{AxisClass, Dtype, Op, Study};
use crate::util::write_atomic;
use anyhow::{anyhow, bail, Context, Result};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// Largest number of cells one reduction may keep.
pub const MAX_REDUCTION_CELLS: u64 = 1 << 24;

#[derive(Clone, Debug)]
pub struct RunOptions {
    pub out: PathBuf,
    /// `(K, N)`, 1-based.
    pub shard: Option<(u64, u64)>,
    pub resume: bool,
    pub quiet: bool,
    pub max_points: u64,
    pub threads: Option<usize>,
    /// Keep `chunks/` after assembling (for later merges or inspection).
    pub keep_chunks: bool,
}

/// What a run did.
#[derive(Clone, Debug)]
pub struct RunSummary {
    pub complete: bool,
    pub chunks_computed: u64,
    pub chunks_reused: u64,
    pub eval_seconds: f64,
    pub manifest: Option<Manifest>,
}

/// Checks limits that do not need the file system.
pub fn check_limits(study: &Study, max_points: u64) -> Result<()> {
    let points = study.points();
    if points > max_points {
        bail!(
            "the grid has {points} points, more than --max-points {max_points}; \
             use fewer steps or raise --max-points"
        );
    }
    let field_bytes = points.saturating_mul(study.dtype.size() as u64);
    if !study.fields.is_empty() && field_bytes > (1u64 << 34) {
        bail!(
            "each dense field would take {:.1} GiB; set `fields = []` and use [[reduce]] for sweeps this large",
            field_bytes as f64 / (1u64 << 30) as f64
        );
    }
    for r in &study.reductions {
        let cells: u64 = kept_of(study.axes.len(), &r.over)
            .iter()
            .map(|&a| study.axes[a].len() as u64)
            .product();
        if cells > MAX_REDUCTION_CELLS {
            bail!(
                "reduction of `{}` keeps {cells} cells (more than {MAX_REDUCTION_CELLS}); reduce over more axes",
                r.metric.name()
            );
        }
    }
    Ok(())
}

fn read_plan(dir: &Path) -> Result<Option<Plan>> {
    let p = dir.join("plan.json");
    if !p.exists() {
        return Ok(None);
    }
    let text = std::fs::read_to_string(&p).with_context(|| format!("reading {}", p.display()))?;
    Ok(Some(serde_json::from_str(&text).with_context(|| {
        format!("{} is not a taut plan", p.display())
    })?))
}

/// Prepares `dir`: creates it, checks it is writable and holds no other result.
fn prepare_dir(dir: &Path, plan: &Plan, resume: bool) -> Result<()> {
    std::fs::create_dir_all(dir.join("chunks"))
        .with_context(|| format!("cannot create output directory {}", dir.display()))?;
    let probe = dir.join(".taut-write-test");
    std::fs::write(&probe, b"")
        .with_context(|| format!("output directory {} is not writable", dir.display()))?;
    let _ = std::fs::remove_file(&probe);
    match read_plan(dir)? {
        Some(old) if !old.same_work(plan) => bail!(
            "{} holds a result of another study (or other chunking); choose a new --out",
            dir.display()
        ),
        Some(_) if !resume => bail!(
            "{} already holds a run of this study; pass --resume to continue it, or choose a new --out",
            dir.display()
        ),
        _ => {}
    }
    // Leftovers of a killed run: temporary files never renamed.
    for e in std::fs::read_dir(dir.join("chunks"))?.flatten() {
        if e.file_name().to_string_lossy().contains(".tmp") {
            let _ = std::fs::remove_file(e.path());
        }
    }
    write_atomic(
        &dir.join("plan.json"),
        serde_json::to_string_pretty(plan)?.as_bytes(),
    )?;
    Ok(())
}

/// Progress on stderr: a bar on a terminal, a line every few seconds otherwise.
struct Progress {
    bar: Option<indicatif::ProgressBar>,
    plain: bool,
    total: u64,
    done: AtomicU64,
    start: Instant,
    last: Mutex<Instant>,
}

impl Progress {
    fn new(total_points: u64, quiet: bool) -> Progress {
        use std::io::IsTerminal;
        let tty = std::io::stderr().is_terminal();
        let bar = (!quiet && tty).then(|| {
            let b = indicatif::ProgressBar::new(total_points);
            b.set_style(
                indicatif::ProgressStyle::with_template(
                    "{bar:40} {percent:>3}% {human_pos}/{human_len} points  {per_sec}  eta {eta}",
                )
                .expect("valid template"),
            );
            b
        });
        Progress {
            bar,
            plain: !quiet && !tty,
            total: total_points,
            done: AtomicU64::new(0),
            start: Instant::now(),
            last: Mutex::new(Instant::now()),
        }
    }

    fn add(&self, points: u64) {
        let done = self.done.fetch_add(points, Ordering::Relaxed) + points;
        if let Some(b) = &self.bar {
            b.set_position(done);
        } else if self.plain {
            let mut last = self.last.lock().expect("progress lock");
            if last.elapsed().as_secs_f64() >= 3.0 || done == self.total {
                *last = Instant::now();
                let t = self.start.elapsed().as_secs_f64();
                let rate = done as f64 / t.max(1e-9);
                let eta = (self.total - done) as f64 / rate.max(1e-9);
                eprintln!(
                    "progress: {done}/{} points ({:.1} %), {rate:.3e} points/s, eta {eta:.0} s",
                    self.total,
                    100.0 * done as f64 / self.total.max(1) as f64
                );
            }
        }
    }

    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

/// Runs `study` on `backend` into `opts.out`; assembles the result when every
/// chunk of the study is present.
pub fn run_study(study: &Study, backend: &dyn Backend, opts: &RunOptions) -> Result<RunSummary> {
    let wall = Instant::now();
    check_limits(study, opts.max_points)?;
    if let Some((k, n)) = opts.shard {
        if n == 0 || k == 0 || k > n {
            bail!("--shard {k}/{n}: K must be in 1..=N");
        }
    }
    let plan = Plan::of(study);
    prepare_dir(&opts.out, &plan, opts.resume)?;
    if opts.resume && opts.shard.is_none() {
        if let Ok(text) = std::fs::read_to_string(opts.out.join("manifest.json")) {
            if let Ok(m) = serde_json::from_str::<Manifest>(&text) {
                if m.study_hash == plan.study_hash {
                    return Ok(RunSummary {
                        complete: true,
                        chunks_computed: 0,
                        chunks_reused: m.chunks,
                        eval_seconds: 0.0,
                        manifest: Some(m),
                    });
                }
            }
        }
    }
    if let Some(src) = &study.source {
        if let Ok(text) = std::fs::read(src) {
            write_atomic(&opts.out.join("study.toml"), &text)?;
        }
    }

    let all = chunks(study);
    let mine: Vec<Chunk> = all
        .iter()
        .copied()
        .filter(|c| opts.shard.is_none_or(|(k, n)| c.index % n == k - 1))
        .collect();
    let (todo, reused): (Vec<Chunk>, Vec<Chunk>) = mine.into_iter().partition(|c| {
        !(opts.resume
            && chunkfile::load(
                &chunkfile::path(&opts.out, c.index),
                &study.hash,
                study.dtype,
            )
            .is_ok())
    });
    let todo_points: u64 = todo.iter().map(|c| c.end - c.start).sum();
    let progress = Progress::new(todo_points, opts.quiet);
    // After a backend failure (validation error, device loss, out of memory)
    // every remaining chunk runs on the CPU; finished chunks stay.
    let failed = std::sync::atomic::AtomicBool::new(false);
    let fallback_notice = std::sync::Once::new();
    let threads = opts.threads.unwrap_or_else(rayon::current_num_threads);
    let cpu = super::cpu::CpuBackend { threads };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("cannot start worker threads")?;
    let t_eval = Instant::now();
    pool.install(|| {
        todo.par_iter().try_for_each(|c| -> Result<()> {
            let attempt = if failed.load(Ordering::Relaxed) {
                None
            } else {
                Some(backend.eval_chunk(study, *c))
            };
            let result = match attempt {
                Some(Ok(r)) => r,
                None => cpu.eval_chunk(study, *c).map_err(|e| anyhow!("{e}"))?,
                Some(Err(e)) => {
                    failed.store(true, Ordering::Relaxed);
                    fallback_notice.call_once(|| {
                        eprintln!(
                            "notice: {} failed ({e}); finishing the study on the CPU",
                            backend.name()
                        )
                    });
                    cpu.eval_chunk(study, *c).map_err(|e| anyhow!("{e}"))?
                }
            };
            let bytes = chunkfile::encode(&study.hash, study.dtype, &result);
            write_atomic(&chunkfile::path(&opts.out, c.index), &bytes)
                .with_context(|| format!("writing chunk {}", c.index))?;
            progress.add(c.end - c.start);
            Ok(())
        })
    })?;
    progress.finish();
    let eval_seconds = t_eval.elapsed().as_secs_f64();

    let mut summary = RunSummary {
        complete: false,
        chunks_computed: todo.len() as u64,
        chunks_reused: reused.len() as u64,
        eval_seconds,
        manifest: None,
    };
    let sources: Vec<PathBuf> = all
        .iter()
        .map(|c| chunkfile::path(&opts.out, c.index))
        .collect();
    let missing = sources.iter().filter(|p| !p.exists()).count();
    let info = RunInfo {
        backend: backend.name().to_string(),
        backend_detail: if failed.load(Ordering::Relaxed) {
            format!(
                "{}; failed, remaining chunks on the CPU",
                backend.describe()
            )
        } else {
            backend.describe()
        },
        chunks_computed: summary.chunks_computed,
        chunks_reused: summary.chunks_reused,
        eval_seconds,
        evaluated_points: todo_points,
    };
    if let Some((k, n)) = opts.shard {
        let v = serde_json::json!({
            "shard": format!("{k}/{n}"), "backend": info.backend, "backend_detail": info.backend_detail,
            "chunks_computed": info.chunks_computed, "chunks_reused": info.chunks_reused,
            "eval_seconds": eval_seconds, "points": todo_points,
        });
        write_atomic(
            &opts.out.join(format!("shard-{k}-of-{n}.json")),
            serde_json::to_string_pretty(&v)?.as_bytes(),
        )?;
    }
    if missing == 0 {
        let m = finalize(&plan, &opts.out, &sources, &info, wall)?;
        if !opts.keep_chunks && opts.shard.is_none() {
            let _ = std::fs::remove_dir_all(opts.out.join("chunks"));
        }
        summary.complete = true;
        summary.manifest = Some(m);
    }
    Ok(summary)
}

/// How the chunks were produced, for the manifest.
#[derive(Clone, Debug)]
pub struct RunInfo {
    pub backend: String,
    pub backend_detail: String,
    pub chunks_computed: u64,
    pub chunks_reused: u64,
    pub eval_seconds: f64,
    pub evaluated_points: u64,
}

/// Assembles fields and reductions from the chunk files `sources` (one per
/// chunk, in order) into `dir`, and writes the manifest.
pub fn finalize(
    plan: &Plan,
    dir: &Path,
    sources: &[PathBuf],
    info: &RunInfo,
    wall: Instant,
) -> Result<Manifest> {
    let t_write = Instant::now();
    let dsize = plan.dtype.size();
    let points = plan.points as usize;
    let mut fields: Vec<Vec<u8>> = plan
        .fields
        .iter()
        .map(|_| vec![0u8; points * dsize])
        .collect();
    let kept: Vec<Vec<usize>> = plan
        .reductions
        .iter()
        .map(|r| kept_of(plan.axes.len(), &r.over))
        .collect();
    let mut cells: Vec<Vec<Agg>> = kept
        .iter()
        .map(|k| {
            let n: u64 = k.iter().map(|&a| plan.axes[a].len() as u64).product();
            (0..n).map(Agg::new).collect()
        })
        .collect();
    let all_axes: Vec<usize> = (0..plan.axes.len()).collect();
    let identity_order = plan.internal_order == all_axes;
    for (ci, src) in sources.iter().enumerate() {
        let chunk = chunkfile::load(src, &plan.study_hash, plan.dtype).map_err(|e| anyhow!(e))?;
        if chunk.index != ci as u64
            || chunk.fields.len() != fields.len()
            || chunk.reductions.len() != cells.len()
        {
            bail!(
                "{}: does not match the plan (index or contents)",
                src.display()
            );
        }
        let start = ci as u64 * plan.chunk_points;
        for (fi, data) in chunk.fields.iter().enumerate() {
            if identity_order {
                let at = start as usize * dsize;
                fields[fi][at..at + data.len()].copy_from_slice(data);
            } else {
                let mut od = Odometer::new(&plan.axes, &plan.internal_order, start);
                for v in data.chunks_exact(dsize) {
                    let at = od.flat_in(&plan.axes, &all_axes) as usize * dsize;
                    fields[fi][at..at + dsize].copy_from_slice(v);
                    od.advance(1);
                }
            }
        }
        for (ri, aggs) in chunk.reductions.iter().enumerate() {
            for a in aggs {
                let c = cells[ri]
                    .get_mut(a.cell as usize)
                    .ok_or_else(|| anyhow!("{}: reduction cell out of range", src.display()))?;
                c.merge(a);
            }
        }
    }

    let mut field_entries = Vec::new();
    for (fi, m) in plan.fields.iter().enumerate() {
        let file = Plan::field_file(*m);
        let infeasible = count_nan(&fields[fi], plan.dtype);
        write_atomic(
            &dir.join(&file),
            &npy::file_bytes(plan.dtype, &plan.shape(), &fields[fi]),
        )?;
        field_entries.push(FieldEntry {
            name: m.name().to_string(),
            file,
            dtype: match plan.dtype {
                Dtype::F32 => "float32".into(),
                Dtype::F64 => "float64".into(),
            },
            shape: plan.shape(),
            axes: plan.axes.iter().map(|a| a.name.clone()).collect(),
            infeasible,
        });
    }
    let mut red_entries = Vec::new();
    for (ri, r) in plan.reductions.iter().enumerate() {
        let file = plan.reduction_file(r);
        let csv = reduction_csv(plan, &kept[ri], &r.ops, &cells[ri]);
        write_atomic(&dir.join(&file), csv.as_bytes())?;
        red_entries.push(ReductionEntry {
            metric: r.metric.name().to_string(),
            over: r.over.iter().map(|&a| plan.axes[a].name.clone()).collect(),
            ops: r.ops.iter().map(|o| o.name().to_string()).collect(),
            file,
            infeasible: cells[ri].iter().map(|c| c.points - c.numeric).sum(),
        });
    }
    let write_seconds = t_write.elapsed().as_secs_f64();
    let manifest = Manifest {
        taut_version: plan.taut_version.clone(),
        title: plan.title.clone(),
        study_path: plan.study_path.clone(),
        study_hash: plan.study_hash.clone(),
        backend: info.backend.clone(),
        backend_detail: info.backend_detail.clone(),
        networks: plan.networks.clone(),
        axes: plan
            .axes
            .iter()
            .map(|a| AxisEntry {
                name: a.name.clone(),
                unit: a.unit.clone(),
                bind: a.bind.clone(),
                values: a.values.clone(),
                labels: (a.class == AxisClass::Network).then(|| plan.networks.clone()),
            })
            .collect(),
        fields: field_entries,
        reductions: red_entries,
        points: plan.points,
        chunks: plan.chunks,
        chunk_points: plan.chunk_points,
        chunks_computed: info.chunks_computed,
        chunks_reused: info.chunks_reused,
        eval_seconds: info.eval_seconds,
        write_seconds,
        wall_seconds: wall.elapsed().as_secs_f64(),
        points_per_second: info.evaluated_points as f64 / info.eval_seconds.max(1e-12),
        verify: None,
    };
    write_atomic(
        &dir.join("manifest.json"),
        serde_json::to_string_pretty(&manifest)?.as_bytes(),
    )?;
    Ok(manifest)
}

fn count_nan(bytes: &[u8], dtype: Dtype) -> u64 {
    match dtype {
        Dtype::F32 => bytes
            .chunks_exact(4)
            .filter(|c| f32::from_le_bytes((*c).try_into().unwrap()).is_nan())
            .count() as u64,
        Dtype::F64 => bytes
            .chunks_exact(8)
            .filter(|c| f64::from_le_bytes((*c).try_into().unwrap()).is_nan())
            .count() as u64,
    }
}

/// The CSV of one reduction: kept axis values (network names for the network
/// axis), the requested ops, then `points` and `infeasible` per cell.
/// Empty cells (no numeric value) print `nan` for max/min/mean.
fn reduction_csv(plan: &Plan, kept: &[usize], ops: &[Op], cells: &[Agg]) -> String {
    let mut s = String::new();
    let mut head: Vec<String> = kept.iter().map(|&a| plan.axes[a].name.clone()).collect();
    head.extend(ops.iter().map(|o| o.name().to_string()));
    head.push("points".into());
    head.push("infeasible".into());
    s.push_str(&head.join(","));
    s.push('\n');
    let dims: Vec<usize> = kept.iter().map(|&a| plan.axes[a].len()).collect();
    for c in cells {
        let mut row = Vec::new();
        let mut r = c.cell as usize;
        let mut idx = vec![0; dims.len()];
        for k in (0..dims.len()).rev() {
            idx[k] = r % dims[k];
            r /= dims[k];
        }
        for (k, &a) in kept.iter().enumerate() {
            let ax = &plan.axes[a];
            row.push(if ax.class == AxisClass::Network {
                plan.networks[idx[k]].clone()
            } else {
                format!("{}", ax.values[idx[k]])
            });
        }
        for o in ops {
            let v = match o {
                Op::Max if c.numeric > 0 => c.max,
                Op::Min if c.numeric > 0 => c.min,
                Op::Mean if c.numeric > 0 => c.sum / c.numeric as f64,
                Op::FeasibleFraction => c.feasible as f64 / c.points.max(1) as f64,
                _ => f64::NAN,
            };
            row.push(format!("{v}"));
        }
        row.push(c.points.to_string());
        row.push((c.points - c.numeric).to_string());
        s.push_str(&row.join(","));
        s.push('\n');
    }
    s
}

/// Joins shard directories into `out`: every chunk must be present in one of them.
pub fn merge(dirs: &[PathBuf], out: &Path, keep_chunks: bool) -> Result<Manifest> {
    let wall = Instant::now();
    let first = dirs
        .first()
        .ok_or_else(|| anyhow!("taut merge needs at least one directory"))?;
    let plan = read_plan(first)?
        .ok_or_else(|| anyhow!("{} is not a taut result (no plan.json)", first.display()))?;
    let mut eval_seconds = 0.0;
    let mut computed = 0;
    let mut backends = Vec::new();
    for d in dirs {
        let p = read_plan(d)?
            .ok_or_else(|| anyhow!("{} is not a taut result (no plan.json)", d.display()))?;
        if !p.same_work(&plan) {
            bail!(
                "{} holds another study than {}",
                d.display(),
                first.display()
            );
        }
        for e in std::fs::read_dir(d)?.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if name.starts_with("shard-") && name.ends_with(".json") {
                let v: serde_json::Value =
                    serde_json::from_str(&std::fs::read_to_string(e.path())?)?;
                eval_seconds += v["eval_seconds"].as_f64().unwrap_or(0.0);
                computed += v["chunks_computed"].as_u64().unwrap_or(0);
                if let Some(b) = v["backend"].as_str() {
                    if !backends.contains(&b.to_string()) {
                        backends.push(b.to_string());
                    }
                }
            }
        }
    }
    let mut sources = Vec::new();
    let mut missing = Vec::new();
    for c in 0..plan.chunks {
        match dirs
            .iter()
            .map(|d| chunkfile::path(d, c))
            .find(|p| p.exists())
        {
            Some(p) => sources.push(p),
            None => missing.push(c),
        }
    }
    if !missing.is_empty() {
        let show: Vec<String> = missing.iter().take(10).map(|c| c.to_string()).collect();
        bail!(
            "{} of {} chunks are missing (e.g. {}); run the remaining shards first",
            missing.len(),
            plan.chunks,
            show.join(", ")
        );
    }
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    write_atomic(
        &out.join("plan.json"),
        serde_json::to_string_pretty(&plan)?.as_bytes(),
    )?;
    if let Ok(text) = std::fs::read(first.join("study.toml")) {
        write_atomic(&out.join("study.toml"), &text)?;
    }
    let info = RunInfo {
        backend: if backends.is_empty() {
            "unknown".into()
        } else {
            backends.join("+")
        },
        backend_detail: format!("merged from {} directories", dirs.len()),
        chunks_computed: computed,
        chunks_reused: 0,
        eval_seconds,
        evaluated_points: plan.points,
    };
    let m = finalize(&plan, out, &sources, &info, wall)?;
    if keep_chunks {
        for (c, src) in sources.iter().enumerate() {
            let dst = chunkfile::path(out, c as u64);
            if src != &dst {
                std::fs::create_dir_all(dst.parent().unwrap())?;
                std::fs::copy(src, dst)?;
            }
        }
    }
    Ok(m)
}
