//! Running a study into a result directory:
//!
//! ```text
//! DIR/plan.json          what the chunks are (written first)
//! DIR/<metric>.npy       dense fields, user axis order, NaN = infeasible:
//!                        created at full size when the run starts, each
//!                        chunk written in place (output::fields)
//! DIR/journal.bin        finished chunks: checksums of their bytes and their
//!                        reduction partials (output::journal)
//! DIR/shard-K-of-N.json  what a shard run did (shard runs only)
//! DIR/<metric>_over_<axes>.csv   reductions
//! DIR/manifest.json      axes, fields, dtype, shape, counts, timings, backend
//! ```
//!
//! Chunks are numbered; shard `K/N` (1 ≤ K ≤ N) owns the chunks with
//! `index mod N = K − 1`. A chunk is finished when the journal has a record
//! for it whose checksums match its bytes in the field files; `--resume`
//! computes every other chunk. Reductions are merged in chunk order, so
//! sharded, resumed and plain runs give identical bytes.
//!
//! **Durability**, as a database orders it: a chunk's bytes are written,
//! the field files synced, and only then its record appended to the journal;
//! syncs come in batches ([`COMMIT_EVERY`], [`COMMIT_BYTES`]), once more at the end. A kill
//! at any moment leaves chunks that are either recorded and intact, or
//! recomputed by `--resume`.

mod dir;
mod error;
mod finish;
mod merge;
mod status;

use dir::{check_out_dir, prepare_dir, read_plan};
pub use dir::{journal_path, DirLock, CLUSTER_DIR, CLUSTER_JOB_FILE, SHARDS_DIR};
pub use error::{FoldProblem, IoOp, LimitError, RunError};
pub use finish::{finalize, RunInfo};
use finish::{reduction_texts, repair_reductions};
pub use merge::merge;
use status::chunk_range;
pub use status::{
    check_complete, chunk_status, shard_chunks, shard_progress, ChunkStatus, Fold, ShardProgress,
};

use crate::engine::{chunks, kept_of, Agg, Backend, BackendError, Chunk, FieldSink};
use crate::output::fields::{runs, FieldFiles};
use crate::output::journal::{self, FieldSum, Record};
use crate::output::{AxisEntry, FieldEntry, Manifest, Plan, ReductionEntry};
use crate::study::{AxisClass, Dtype, Op, Study};
use crate::util::write_atomic;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// The runner's results: a [`RunError`] unless another error is named.
type Result<T, E = RunError> = std::result::Result<T, E>;

/// How often finished chunks are made durable: the field files synced,
/// then their journal records appended (one sync per batch, not per chunk).
pub const COMMIT_EVERY: Duration = Duration::from_secs(1);

/// ... or as soon as this many bytes of records wait (reductions that keep
/// many cells make large records; they must not pile up in memory).
pub const COMMIT_BYTES: usize = 8 << 20;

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
pub fn check_limits(study: &Study, max_points: u64) -> Result<(), LimitError> {
    let points = study.points();
    if points > max_points {
        return Err(LimitError::TooManyPoints {
            points,
            max: max_points,
        });
    }
    let field_bytes = points.saturating_mul(study.dtype.size() as u64);
    if !study.fields.is_empty() && field_bytes > (1u64 << 34) {
        return Err(LimitError::FieldTooLarge {
            gib: field_bytes as f64 / (1u64 << 30) as f64,
        });
    }
    for r in &study.reductions {
        let cells: u64 = kept_of(study.axes.len(), &r.over)
            .iter()
            .map(|&a| study.axes[a].len() as u64)
            .product();
        if cells > MAX_REDUCTION_CELLS {
            return Err(LimitError::TooManyCells {
                metric: r.metric.name().to_string(),
                cells,
                max: MAX_REDUCTION_CELLS,
            });
        }
    }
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

/// The sink of one chunk in `taut run`: each block goes straight to its
/// place in the field files, and the chunk's checksums and NaN counts are
/// accumulated on the way (the bytes are never read back).
struct ChunkWriter<'a> {
    files: &'a FieldFiles,
    runs: crate::output::fields::Runs,
    /// Values written so far, per field.
    written: Vec<u64>,
    crc: Vec<crc32fast::Hasher>,
    nan: Vec<u64>,
}

impl<'a> ChunkWriter<'a> {
    fn new(files: &'a FieldFiles, plan: &Plan, c: &Chunk) -> ChunkWriter<'a> {
        let nf = plan.fields.len();
        ChunkWriter {
            files,
            runs: runs(plan, c.start, c.end),
            written: vec![0; nf],
            crc: vec![crc32fast::Hasher::new(); nf],
            nan: vec![0; nf],
        }
    }

    /// The journal record, once every field holds the chunk's `len` values.
    fn record(self, index: u64, len: u64, reductions: Vec<Vec<Agg>>) -> Result<Record> {
        if self.written.iter().any(|&w| w != len) {
            return Err(RunError::WrongFieldSize { chunk: index });
        }
        Ok(Record {
            index,
            fields: self
                .crc
                .into_iter()
                .zip(self.nan)
                .map(|(h, nan)| FieldSum {
                    crc: h.finalize(),
                    nan,
                })
                .collect(),
            reductions,
        })
    }
}

impl FieldSink for ChunkWriter<'_> {
    fn put(
        &mut self,
        fi: usize,
        block: &crate::engine::FieldData,
    ) -> Result<(), crate::engine::BackendError> {
        let bytes = block.bytes();
        self.files
            .write_from(fi, &self.runs, self.written[fi], bytes)
            .map_err(|e| crate::engine::BackendError::Output(e.to_string()))?;
        self.crc[fi].update(bytes);
        self.nan[fi] += block.nan_count();
        self.written[fi] += block.len() as u64;
        Ok(())
    }
}

/// Makes finished chunks durable in batches: receives the records of
/// chunks whose bytes are written, and every [`COMMIT_EVERY`] syncs the
/// field files, then appends the records. At the end (all senders gone) it
/// syncs the fields, appends the rest and syncs the journal. Records are
/// folded into `fold` as they come.
fn commit_loop(
    rx: std::sync::mpsc::Receiver<Record>,
    files: &FieldFiles,
    mut journal: std::fs::File,
    path: &Path,
    mut fold: Option<&mut Fold>,
) -> Result<()> {
    use std::sync::mpsc::RecvTimeoutError;
    let mut pending: Vec<u8> = Vec::new();
    let mut last = Instant::now();
    let mut commit = |pending: &mut Vec<u8>| -> Result<()> {
        files.sync()?;
        journal
            .write_all(pending)
            .map_err(RunError::io(IoOp::Append, path))?;
        pending.clear();
        Ok(())
    };
    loop {
        match rx.recv_timeout(COMMIT_EVERY.saturating_sub(last.elapsed())) {
            Ok(rec) => {
                pending.extend(journal::encode(&rec));
                if let Some(f) = fold.as_deref_mut() {
                    f.add(rec)?;
                }
            }
            Err(RecvTimeoutError::Timeout) => {}
            Err(RecvTimeoutError::Disconnected) => break,
        }
        if last.elapsed() >= COMMIT_EVERY || pending.len() >= COMMIT_BYTES {
            if !pending.is_empty() {
                commit(&mut pending)?;
            }
            last = Instant::now();
        }
    }
    commit(&mut pending)?;
    journal.sync_data().map_err(RunError::io(IoOp::Sync, path))
}

/// Runs `study` on `backend` into `opts.out`; assembles the result when every
/// chunk of the study is present.
pub fn run_study(study: &Study, backend: &dyn Backend, opts: &RunOptions) -> Result<RunSummary> {
    run_study_cancellable(study, backend, opts, None)
}

/// [`run_study`] that stops early once `cancel` is set (a Ctrl-C in the
/// Python module): each worker checks it before it starts a chunk, so the
/// run ends within about one chunk's time with [`RunError::Interrupted`].
/// Nothing is left half written: the chunks finished before are written,
/// synced and recorded in the journal as at the end of a run (`--resume`
/// reuses them and completes the result to the bytes of an uninterrupted
/// run), and neither the manifest nor a shard report is written.
pub fn run_study_cancellable(
    study: &Study,
    backend: &dyn Backend,
    opts: &RunOptions,
    cancel: Option<&AtomicBool>,
) -> Result<RunSummary> {
    let cancelled = || cancel.is_some_and(|c| c.load(Ordering::Relaxed));
    let wall = Instant::now();
    check_limits(study, opts.max_points)?;
    if study.streamed() {
        return Err(RunError::Streamed {
            count: study.layouts.as_ref().map_or(0, |l| l.count),
        });
    }
    if let Some((k, n)) = opts.shard {
        if n == 0 || k == 0 || k > n {
            return Err(RunError::BadShard { k, n });
        }
    }
    let plan = Plan::of(study);
    let _lock = prepare_dir(&opts.out, &plan, opts.resume)?;
    let jpath = journal_path(&opts.out);
    let fresh = !opts.resume || !jpath.exists();
    let files = FieldFiles::open(&opts.out, &plan, fresh)?;
    let status = if fresh {
        ChunkStatus::default()
    } else {
        chunk_status(&opts.out, &plan, &files)?
    };
    if !opts.quiet {
        report_damage(&status);
    }
    let all = chunks(study);
    let mine: Vec<Chunk> = all
        .iter()
        .copied()
        .filter(|c| opts.shard.is_none_or(|(k, n)| c.index % n == k - 1))
        .collect();
    let mut have = vec![false; all.len()];
    for r in &status.good {
        have[r.index as usize] = true;
    }
    let (reused, todo): (Vec<Chunk>, Vec<Chunk>) =
        mine.into_iter().partition(|c| have[c.index as usize]);
    if opts.resume && opts.shard.is_none() && todo.is_empty() && status.damaged.is_empty() {
        if let Some(done) = finished_result(&plan, opts, &status)? {
            return Ok(done);
        }
    }
    // The text the study was parsed from (not the file again, which may
    // have changed since, or be another study: a bounded search's result
    // is the study of its top layouts, `rank::search::window_text`).
    if let (Some(_), Some(text)) = (&study.source, &study.text) {
        write_atomic(&opts.out.join("study.toml"), text.as_bytes())?;
    }
    let jfile = restart_journal(&jpath, &plan, &status.good)?;
    // A run that will hold every chunk folds the reductions as chunks finish.
    let mut fold = (reused.len() + todo.len() == all.len()).then(|| Fold::new(&plan));
    if let Some(f) = fold.as_mut() {
        for r in status.good {
            f.add(r)?;
        }
    }
    let todo_points: u64 = todo.iter().map(|c| c.end - c.start).sum();
    let t_eval = Instant::now();
    let chunks_run = ChunkRun {
        study,
        backend,
        plan: &plan,
        files: &files,
        jpath: &jpath,
        threads: opts.threads.unwrap_or_else(rayon::current_num_threads),
        cancel,
    };
    let failed = chunks_run.evaluate(
        &todo,
        jfile,
        fold.as_mut(),
        Progress::new(todo_points, opts.quiet),
    )?;
    let eval_seconds = t_eval.elapsed().as_secs_f64();
    if cancelled() {
        // Every chunk is recorded, but the caller has gone: `--resume`
        // assembles the result.
        return Err(RunError::Interrupted);
    }

    let mut summary = RunSummary {
        complete: false,
        chunks_computed: todo.len() as u64,
        chunks_reused: reused.len() as u64,
        eval_seconds,
        manifest: None,
    };
    let info = RunInfo {
        backend: backend.name().to_string(),
        backend_detail: if failed {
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
        write_shard_report(&opts.out, k, n, &info)?;
    }
    if let Some(f) = fold.as_ref().filter(|f| f.complete()) {
        let m = finalize(&plan, &opts.out, f, &info, wall)?;
        summary.complete = true;
        summary.manifest = Some(m);
    }
    Ok(summary)
}

/// The notice of a resume that found damaged chunks or torn records.
fn report_damage(status: &ChunkStatus) {
    if status.damaged.is_empty() && status.torn == 0 {
        return;
    }
    let show: Vec<String> = status
        .damaged
        .iter()
        .take(5)
        .map(|(i, why)| format!("chunk {i}: {why}"))
        .collect();
    eprintln!(
        "notice: {} chunks are damaged and {} journal records unreadable; recomputing them{}{}",
        status.damaged.len(),
        status.torn,
        if show.is_empty() { "" } else { ": " },
        show.join("; ")
    );
}

/// `--resume` of a result whose every chunk is intact: it stays as it is
/// (its manifest keeps the backend and timings of the run that made it),
/// but every reduction CSV it lists is checked against the journal and
/// rewritten where it differs. `None` when there is no manifest of this
/// study to keep (then the run goes on and writes one).
fn finished_result(
    plan: &Plan,
    opts: &RunOptions,
    status: &ChunkStatus,
) -> Result<Option<RunSummary>> {
    // a manifest that cannot be read is one the run rewrites
    let Ok(Some(m)) = Manifest::read(&opts.out) else {
        return Ok(None);
    };
    if m.study_hash != plan.study_hash {
        return Ok(None);
    }
    let mut fold = Fold::new(plan);
    for r in &status.good {
        fold.add(r.clone())?;
    }
    let fixed = repair_reductions(plan, &opts.out, &fold)?;
    if !fixed.is_empty() && !opts.quiet {
        eprintln!(
            "notice: rewrote {} from the journal (missing or changed)",
            fixed.join(", ")
        );
    }
    Ok(Some(RunSummary {
        complete: true,
        chunks_computed: 0,
        chunks_reused: m.chunks,
        eval_seconds: 0.0,
        manifest: Some(m),
    }))
}

/// Starts the journal over with the intact records only (a damaged or torn
/// record never survives a resume) and opens it for appending.
fn restart_journal(jpath: &Path, plan: &Plan, good: &[Record]) -> Result<std::fs::File> {
    let mut jbytes = journal::header(&plan.identity());
    for r in good {
        jbytes.extend(journal::encode(r));
    }
    write_atomic(jpath, &jbytes).map_err(RunError::io(IoOp::Write, jpath))?;
    std::fs::OpenOptions::new()
        .append(true)
        .open(jpath)
        .map_err(RunError::io(IoOp::Open, jpath))
}

/// `DIR/shard-K-of-N.json`: what a shard run did (`taut merge` sums them).
fn write_shard_report(out: &Path, k: u64, n: u64, info: &RunInfo) -> Result<()> {
    let v = serde_json::json!({
        "shard": format!("{k}/{n}"), "backend": info.backend, "backend_detail": info.backend_detail,
        "chunks_computed": info.chunks_computed, "chunks_reused": info.chunks_reused,
        "eval_seconds": info.eval_seconds, "points": info.evaluated_points,
    });
    write_atomic(
        &out.join(format!("shard-{k}-of-{n}.json")),
        serde_json::to_string_pretty(&v)?.as_bytes(),
    )?;
    Ok(())
}

/// What the workers of one run share.
struct ChunkRun<'a> {
    study: &'a Study,
    backend: &'a dyn Backend,
    plan: &'a Plan,
    files: &'a FieldFiles,
    jpath: &'a Path,
    threads: usize,
    /// Set: start no further chunk ([`run_study_cancellable`]).
    cancel: Option<&'a AtomicBool>,
}

impl ChunkRun<'_> {
    /// Evaluates `todo` on `threads` workers taking chunks in order from one
    /// counter (so records reach the fold nearly in order), while one thread
    /// commits them (fields synced, then records appended to `jfile`, folded
    /// into `fold`). The first error stops every worker. After a backend
    /// failure (validation error, device loss, out of memory) every
    /// remaining chunk runs on the CPU; finished chunks stay. Once `cancel`
    /// is set no worker starts another chunk and the run ends with
    /// [`RunError::Interrupted`] after the finished ones are committed.
    /// Returns whether the backend failed.
    fn evaluate(
        &self,
        todo: &[Chunk],
        jfile: std::fs::File,
        fold: Option<&mut Fold>,
        progress: Progress,
    ) -> Result<bool> {
        let failed = std::sync::atomic::AtomicBool::new(false);
        let fallback_notice = std::sync::Once::new();
        let cpu = crate::engine::cpu::CpuBackend {
            threads: self.threads,
        };
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(self.threads)
            .build()
            .map_err(|error| RunError::Threads { error })?;
        let (tx, rx) = std::sync::mpsc::channel::<Record>();
        let next = AtomicU64::new(0);
        let error: Mutex<Option<RunError>> = Mutex::new(None);
        let (study, plan, files, backend) = (self.study, self.plan, self.files, self.backend);
        let cancel = self.cancel;
        let eval_one = |c: &Chunk| -> Result<Record> {
            // A device failure falls back to the CPU, which rewrites the chunk
            // from its start; an output failure ends the run.
            if !failed.load(Ordering::Relaxed) {
                let mut w = ChunkWriter::new(files, plan, c);
                match backend.eval_chunk_into(study, *c, &mut w) {
                    Ok(reductions) => return w.record(c.index, c.end - c.start, reductions),
                    Err(BackendError::Output(e)) => {
                        return Err(RunError::Backend {
                            chunk: c.index,
                            error: BackendError::Output(e),
                        })
                    }
                    Err(BackendError::Device(e)) => {
                        failed.store(true, Ordering::Relaxed);
                        fallback_notice.call_once(|| {
                            eprintln!(
                                "notice: {} failed ({e}); finishing the study on the CPU",
                                backend.name()
                            )
                        });
                    }
                }
            }
            let mut w = ChunkWriter::new(files, plan, c);
            let reductions =
                cpu.eval_chunk_into(study, *c, &mut w)
                    .map_err(|error| RunError::Backend {
                        chunk: c.index,
                        error,
                    })?;
            w.record(c.index, c.end - c.start, reductions)
        };
        let jpath = self.jpath;
        let committed = std::thread::scope(|s| {
            let committer = s.spawn(|| commit_loop(rx, files, jfile, jpath, fold));
            pool.scope(|ps| {
                for _ in 0..self.threads {
                    let tx = tx.clone();
                    let (next, error, eval_one, progress) = (&next, &error, &eval_one, &progress);
                    ps.spawn(move |_| loop {
                        let i = next.fetch_add(1, Ordering::Relaxed) as usize;
                        let Some(c) = todo.get(i) else { break };
                        if error.lock().expect("error lock").is_some() {
                            break;
                        }
                        if cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
                            error
                                .lock()
                                .expect("error lock")
                                .get_or_insert(RunError::Interrupted);
                            break;
                        }
                        match eval_one(c) {
                            Ok(rec) => {
                                // The committer has gone only if it failed; its error is reported.
                                let _ = tx.send(rec);
                                progress.add(c.end - c.start);
                            }
                            Err(e) => {
                                error.lock().expect("error lock").get_or_insert(e);
                                break;
                            }
                        }
                    });
                }
            });
            drop(tx);
            committer.join().expect("the commit thread does not panic")
        });
        if let Some(e) = error.into_inner().expect("error lock") {
            return Err(e);
        }
        committed?;
        progress.finish();
        Ok(failed.load(Ordering::Relaxed))
    }
}
