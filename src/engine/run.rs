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

use super::{chunks, kept_of, Agg, Backend, BackendError, Chunk};
use crate::output::fields::{runs, FieldFiles};
use crate::output::journal::{self, FieldSum, Record};
use crate::output::{AxisEntry, FieldEntry, Manifest, Plan, ReductionEntry};
use crate::study::{AxisClass, Dtype, Op, Study};
use crate::util::write_atomic;
use anyhow::{anyhow, bail, Context, Result};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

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
    let plan: Plan = serde_json::from_str(&text)
        .with_context(|| format!("{} is not a taut plan", p.display()))?;
    plan.check()
        .map_err(|why| anyhow!("{} is damaged or was edited: {why}", p.display()))?;
    Ok(Some(plan))
}

/// An exclusive lock on a result directory for as long as it lives
/// (`DIR/.taut.lock`, an OS file lock, so it is released when the process
/// ends, kill -9 included). A second `run`, `--resume` or `merge` into the
/// same directory is refused with the holder's process id.
pub struct DirLock {
    _file: std::fs::File,
}

impl DirLock {
    pub fn acquire(dir: &Path) -> Result<DirLock> {
        use std::io::{Read, Seek};
        let path = dir.join(LOCK_FILE);
        let mut f = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .with_context(|| format!("cannot create {}", path.display()))?;
        match f.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                let mut pid = String::new();
                let _ = f.read_to_string(&mut pid);
                bail!(
                    "{} is in use by process {} (another taut run, --resume or merge); wait for it or choose another --out",
                    dir.display(),
                    pid.trim()
                );
            }
            Err(std::fs::TryLockError::Error(e)) => {
                bail!("cannot lock {}: {e}", path.display())
            }
        }
        f.set_len(0)?;
        f.rewind()?;
        write!(f, "{}", std::process::id())?;
        Ok(DirLock { _file: f })
    }
}

/// Prepares `dir`: creates it, checks it is writable and holds no other result.
/// The lock file of a result directory.
const LOCK_FILE: &str = ".taut.lock";

/// taut's own scratch names in a result directory: the lock, the write
/// probe and temporary files of [`write_atomic`] not yet renamed.
fn is_scratch(name: &str) -> bool {
    name == LOCK_FILE
        || name == ".taut-write-test"
        || (name.starts_with('.') && name.contains(".tmp"))
}

/// The plan of the result already in the output directory `dir`, if any;
/// an error when `dir` holds another study's result, or is not empty and
/// holds no taut result at all (so nothing of someone else's is mixed with
/// or overwritten by a result).
fn check_out_dir(dir: &Path, plan: &Plan) -> Result<Option<Plan>> {
    match read_plan(dir)? {
        Some(old) if !old.same_work(plan) => bail!(
            "{} holds a result of another study ({}); choose a new --out",
            dir.display(),
            old.difference(plan)
        ),
        Some(old) => Ok(Some(old)),
        None => {
            let mut other: Vec<String> = std::fs::read_dir(dir)
                .with_context(|| format!("reading {}", dir.display()))?
                .flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| !is_scratch(n))
                .collect();
            if other.is_empty() {
                return Ok(None);
            }
            other.sort();
            bail!(
                "{} is not empty and holds no taut result (it has {}{}); choose an empty or new --out",
                dir.display(),
                other
                    .iter()
                    .take(3)
                    .map(|n| format!("`{n}`"))
                    .collect::<Vec<_>>()
                    .join(", "),
                if other.len() > 3 { ", …" } else { "" }
            )
        }
    }
}

fn prepare_dir(dir: &Path, plan: &Plan, resume: bool) -> Result<DirLock> {
    if dir.is_dir() {
        // Before the lock file is created: refusing a directory of someone
        // else's leaves nothing in it. Checked again under the lock.
        check_out_dir(dir, plan)?;
    }
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create output directory {}", dir.display()))?;
    let lock = DirLock::acquire(dir)?;
    let probe = dir.join(".taut-write-test");
    std::fs::write(&probe, b"")
        .with_context(|| format!("output directory {} is not writable", dir.display()))?;
    let _ = std::fs::remove_file(&probe);
    match check_out_dir(dir, plan)? {
        Some(_) if !resume => bail!(
            "{} already holds a run of this study; pass --resume to continue it, or choose a new --out",
            dir.display()
        ),
        _ => {}
    }
    // Leftovers of a killed run: temporary files never renamed.
    for e in std::fs::read_dir(dir)?.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if name.starts_with('.') && name.contains(".tmp") {
            let _ = std::fs::remove_file(e.path());
        }
    }
    write_atomic(
        &dir.join("plan.json"),
        serde_json::to_string_pretty(plan)?.as_bytes(),
    )?;
    Ok(lock)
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

/// `DIR/journal.bin`.
pub fn journal_path(dir: &Path) -> PathBuf {
    dir.join("journal.bin")
}

/// What a result directory holds of its plan's chunks.
#[derive(Debug, Default)]
pub struct ChunkStatus {
    /// Finished chunks, sorted by index, with their journal records.
    pub good: Vec<Record>,
    /// Chunks whose record exists but whose bytes (or record) are damaged,
    /// with why.
    pub damaged: Vec<(u64, String)>,
    /// Byte ranges of the journal that held no readable record.
    pub torn: usize,
}

/// Reads `dir`'s journal and checks every record against the bytes in
/// `files`: which chunks are finished and intact. A missing journal holds
/// no chunks; a journal of another study is an error.
pub fn chunk_status(dir: &Path, plan: &Plan, files: &FieldFiles) -> Result<ChunkStatus> {
    let path = journal_path(dir);
    let bytes = match std::fs::read(&path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(ChunkStatus::default()),
        Err(e) => return Err(anyhow!("{}: {e}", path.display())),
    };
    let contents = journal::decode(&bytes, &plan.identity())
        .map_err(|e| anyhow!("{}: {e}", path.display()))?;
    let mut status = ChunkStatus {
        torn: contents.damaged.len(),
        ..Default::default()
    };
    let mut seen = vec![false; plan.chunks as usize];
    let mut buf = Vec::new();
    for rec in contents.records {
        let Some(slot) = seen.get_mut(rec.index as usize) else {
            status.damaged.push((
                rec.index,
                "the journal names a chunk the plan does not have".into(),
            ));
            continue;
        };
        if *slot {
            continue; // a later duplicate of a finished chunk
        }
        if rec.reductions.len() != plan.reductions.len() {
            status.damaged.push((
                rec.index,
                "the journal record does not match the plan's reductions".into(),
            ));
            continue;
        }
        let (start, end) = chunk_range(plan, rec.index);
        match files.check(&runs(plan, start, end), &rec.fields, &mut buf) {
            None => {
                *slot = true;
                status.good.push(rec);
            }
            Some(why) => status.damaged.push((rec.index, why)),
        }
    }
    status.good.sort_by_key(|r| r.index);
    // A chunk damaged once but recorded intact later is finished.
    status
        .damaged
        .retain(|(i, _)| !seen.get(*i as usize).copied().unwrap_or(false));
    Ok(status)
}

/// Internal flat range of chunk `index`.
fn chunk_range(plan: &Plan, index: u64) -> (u64, u64) {
    let start = index * plan.chunk_points;
    (start, (start + plan.chunk_points).min(plan.points))
}

/// The reductions and infeasible counts of a result, folded from chunk
/// records in chunk order whatever order they arrive in: a record waits
/// until every chunk before it is folded. Chunks are handed out in order, so
/// only about one record per worker waits, and memory does not grow with the
/// number of chunks.
pub struct Fold {
    next: u64,
    chunks: u64,
    pending: std::collections::BTreeMap<u64, Record>,
    cells: Vec<Vec<Agg>>,
    infeasible: Vec<u64>,
}

impl Fold {
    pub fn new(plan: &Plan) -> Fold {
        let cells = plan
            .reductions
            .iter()
            .map(|r| {
                let n: u64 = kept_of(plan.axes.len(), &r.over)
                    .iter()
                    .map(|&a| plan.axes[a].len() as u64)
                    .product();
                (0..n).map(Agg::new).collect()
            })
            .collect();
        Fold {
            next: 0,
            chunks: plan.chunks,
            pending: Default::default(),
            cells,
            infeasible: vec![0; plan.fields.len()],
        }
    }

    /// Adds one chunk's record (any order; a chunk once).
    pub fn add(&mut self, rec: Record) -> Result<()> {
        if rec.index < self.next || rec.index >= self.chunks {
            bail!("chunk {}: folded twice or outside the plan", rec.index);
        }
        self.pending.insert(rec.index, rec);
        while let Some(rec) = self.pending.remove(&self.next) {
            if rec.fields.len() != self.infeasible.len() || rec.reductions.len() != self.cells.len()
            {
                bail!(
                    "chunk {}: its record does not match the plan (fields or reductions)",
                    rec.index
                );
            }
            for (fi, f) in rec.fields.iter().enumerate() {
                self.infeasible[fi] += f.nan;
            }
            for (ri, aggs) in rec.reductions.iter().enumerate() {
                for a in aggs {
                    let c = self.cells[ri].get_mut(a.cell as usize).ok_or_else(|| {
                        anyhow!("chunk {}: reduction cell out of range", rec.index)
                    })?;
                    c.merge(a);
                }
            }
            self.next += 1;
        }
        Ok(())
    }

    /// Whether every chunk of the plan is folded.
    pub fn complete(&self) -> bool {
        self.next == self.chunks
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
            bail!("chunk {index}: the backend returned fields of the wrong size");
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

impl super::FieldSink for ChunkWriter<'_> {
    fn put(&mut self, fi: usize, block: &super::FieldData) -> Result<(), super::BackendError> {
        let bytes = block.bytes();
        self.files
            .write_from(fi, &self.runs, self.written[fi], bytes)
            .map_err(|e| super::BackendError::Output(e.to_string()))?;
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
            .with_context(|| format!("appending to {}", path.display()))?;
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
    journal
        .sync_data()
        .with_context(|| format!("syncing {}", path.display()))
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
    let _lock = prepare_dir(&opts.out, &plan, opts.resume)?;
    let jpath = journal_path(&opts.out);
    let fresh = !opts.resume || !jpath.exists();
    let files = FieldFiles::open(&opts.out, &plan, fresh)?;
    let status = if fresh {
        ChunkStatus::default()
    } else {
        chunk_status(&opts.out, &plan, &files)?
    };
    if !opts.quiet && (!status.damaged.is_empty() || status.torn > 0) {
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
    // A finished result whose every chunk is intact stays as it is.
    if opts.resume && opts.shard.is_none() && todo.is_empty() && status.damaged.is_empty() {
        if let Ok(text) = std::fs::read_to_string(opts.out.join("manifest.json")) {
            if let Ok(m) = serde_json::from_str::<Manifest>(&text) {
                if m.study_hash == plan.study_hash {
                    let mut fold = Fold::new(&plan);
                    for r in status.good {
                        fold.add(r)?;
                    }
                    let fixed = repair_reductions(&plan, &opts.out, &fold)?;
                    if !fixed.is_empty() && !opts.quiet {
                        eprintln!(
                            "notice: rewrote {} from the journal (missing or changed)",
                            fixed.join(", ")
                        );
                    }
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
    // The journal starts over with the intact records only (a damaged or
    // torn record never survives a resume).
    let mut jbytes = journal::header(&plan.identity());
    for r in &status.good {
        jbytes.extend(journal::encode(r));
    }
    write_atomic(&jpath, &jbytes).with_context(|| format!("writing {}", jpath.display()))?;
    let jfile = std::fs::OpenOptions::new()
        .append(true)
        .open(&jpath)
        .with_context(|| format!("opening {}", jpath.display()))?;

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
    // A run that will hold every chunk folds the reductions as chunks finish.
    let mut fold = (reused.len() + todo.len() == all.len()).then(|| Fold::new(&plan));
    if let Some(f) = fold.as_mut() {
        for r in status.good {
            f.add(r)?;
        }
    }
    let (tx, rx) = std::sync::mpsc::channel::<Record>();
    // Workers take chunks in order from one counter (so records reach the
    // fold nearly in order); the first error stops them.
    let next = AtomicU64::new(0);
    let error: Mutex<Option<anyhow::Error>> = Mutex::new(None);
    let eval_one = |c: &Chunk| -> Result<Record> {
        // A device failure falls back to the CPU, which rewrites the chunk
        // from its start; an output failure ends the run.
        if !failed.load(Ordering::Relaxed) {
            let mut w = ChunkWriter::new(&files, &plan, c);
            match backend.eval_chunk_into(study, *c, &mut w) {
                Ok(reductions) => return w.record(c.index, c.end - c.start, reductions),
                Err(BackendError::Output(e)) => bail!("writing chunk {}: {e}", c.index),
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
        let mut w = ChunkWriter::new(&files, &plan, c);
        let reductions = cpu
            .eval_chunk_into(study, *c, &mut w)
            .map_err(|e| anyhow!("writing chunk {}: {e}", c.index))?;
        w.record(c.index, c.end - c.start, reductions)
    };
    let committed = std::thread::scope(|s| {
        let committer = s.spawn(|| commit_loop(rx, &files, jfile, &jpath, fold.as_mut()));
        pool.scope(|ps| {
            for _ in 0..threads {
                let tx = tx.clone();
                let (next, error, eval_one, todo, progress) =
                    (&next, &error, &eval_one, &todo, &progress);
                ps.spawn(move |_| loop {
                    let i = next.fetch_add(1, Ordering::Relaxed) as usize;
                    let Some(c) = todo.get(i) else { break };
                    if error.lock().expect("error lock").is_some() {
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
    let eval_seconds = t_eval.elapsed().as_secs_f64();

    let mut summary = RunSummary {
        complete: false,
        chunks_computed: todo.len() as u64,
        chunks_reused: reused.len() as u64,
        eval_seconds,
        manifest: None,
    };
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
    if let Some(f) = fold.as_ref().filter(|f| f.complete()) {
        let m = finalize(&plan, &opts.out, f, &info, wall)?;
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

/// Each reduction's file name and CSV text, from the fold of every chunk.
fn reduction_texts(plan: &Plan, fold: &Fold) -> Vec<(String, String)> {
    plan.reductions
        .iter()
        .enumerate()
        .map(|(ri, r)| {
            let kept = kept_of(plan.axes.len(), &r.over);
            (
                plan.reduction_file(r),
                reduction_csv(plan, &kept, &r.ops, &fold.cells[ri]),
            )
        })
        .collect()
}

/// `--resume` of a finished result: every field chunk passed its CRC, so
/// what is left to check is the other files the manifest lists. Each
/// reduction CSV is regenerated from the journal's partials and rewritten
/// where it is missing or differs; the names rewritten are returned.
fn repair_reductions(plan: &Plan, dir: &Path, fold: &Fold) -> Result<Vec<String>> {
    let mut fixed = Vec::new();
    for (file, csv) in reduction_texts(plan, fold) {
        let path = dir.join(&file);
        if std::fs::read(&path).ok().as_deref() != Some(csv.as_bytes()) {
            write_atomic(&path, csv.as_bytes())
                .with_context(|| format!("writing {}", path.display()))?;
            fixed.push(file);
        }
    }
    Ok(fixed)
}

/// Writes the reductions and the manifest of a result whose fields are in
/// place in `dir`, from the fold of every chunk's record.
pub fn finalize(
    plan: &Plan,
    dir: &Path,
    fold: &Fold,
    info: &RunInfo,
    wall: Instant,
) -> Result<Manifest> {
    let t_write = Instant::now();
    let (cells, infeasible) = (&fold.cells, &fold.infeasible);
    let mut field_entries = Vec::new();
    for (fi, m) in plan.fields.iter().enumerate() {
        field_entries.push(FieldEntry {
            name: m.name().to_string(),
            file: Plan::field_file(*m),
            dtype: match plan.dtype {
                Dtype::F32 => "float32".into(),
                Dtype::F64 => "float64".into(),
            },
            shape: plan.shape(),
            axes: plan.axes.iter().map(|a| a.name.clone()).collect(),
            infeasible: infeasible[fi],
        });
    }
    let mut red_entries = Vec::new();
    for (ri, (r, (file, csv))) in plan
        .reductions
        .iter()
        .zip(reduction_texts(plan, fold))
        .enumerate()
    {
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
        inputs: plan.inputs.clone(),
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

/// Checks that `dir` holds every chunk of its plan intact (journal records
/// whose checksums match the field files): `taut verify` refuses anything
/// else, naming the chunks. Returns each reduction's file name and the CSV
/// the journal's partials give (what the file must hold).
pub fn check_complete(dir: &Path) -> Result<Vec<(String, String)>> {
    let plan = read_plan(dir)?
        .ok_or_else(|| anyhow!("{} is not a taut result (no plan.json)", dir.display()))?;
    let files = FieldFiles::open_read(dir, &plan)?;
    let status = chunk_status(dir, &plan, &files)?;
    if let Some((i, why)) = status.damaged.first() {
        bail!(
            "{}: {} chunks fail their checksums (chunk {i}: {why}); rerun with `taut run --resume` to recompute them",
            dir.display(),
            status.damaged.len()
        );
    }
    if (status.good.len() as u64) < plan.chunks {
        let mut have = vec![false; plan.chunks as usize];
        for r in &status.good {
            have[r.index as usize] = true;
        }
        let first = have.iter().position(|h| !h).unwrap_or(0);
        bail!(
            "{}: {} of {} chunks are not in the journal (chunk {first} is the first); rerun with `taut run --resume`",
            dir.display(),
            plan.chunks - status.good.len() as u64,
            plan.chunks
        );
    }
    let mut fold = Fold::new(&plan);
    for r in status.good {
        fold.add(r)?;
    }
    Ok(reduction_texts(&plan, &fold))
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

/// Joins shard directories into `out`: every chunk must be finished and
/// intact in one of them. Each chunk's bytes are copied from its shard's
/// field files to the same offsets in `out`'s, checked against their
/// journal checksum on the way; a chunk that fails is an error naming it.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<Manifest> {
    let wall = Instant::now();
    let first = dirs
        .first()
        .ok_or_else(|| anyhow!("taut merge needs at least one directory"))?;
    let plan = read_plan(first)?
        .ok_or_else(|| anyhow!("{} is not a taut result (no plan.json)", first.display()))?;
    let mut eval_seconds = 0.0;
    let mut computed = 0;
    let mut backends = Vec::new();
    // Per chunk: the first directory whose journal records it, and the record.
    let mut source: Vec<Option<(usize, Record)>> = vec![None; plan.chunks as usize];
    let mut sources = Vec::new();
    for (di, d) in dirs.iter().enumerate() {
        let p = read_plan(d)?
            .ok_or_else(|| anyhow!("{} is not a taut result (no plan.json)", d.display()))?;
        if !p.same_work(&plan) {
            bail!(
                "{} holds another study than {} ({})",
                d.display(),
                first.display(),
                plan.difference(&p)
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
        let jpath = journal_path(d);
        let contents = match std::fs::read(&jpath) {
            Ok(b) => journal::decode(&b, &plan.identity())
                .map_err(|e| anyhow!("{}: {e}", jpath.display()))?,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Default::default(),
            Err(e) => bail!("{}: {e}", jpath.display()),
        };
        for rec in contents.records {
            if let Some(slot @ None) = source.get_mut(rec.index as usize) {
                *slot = Some((di, rec));
            }
        }
        sources.push(FieldFiles::open_read(d, &plan)?);
    }
    let missing: Vec<u64> = (0..plan.chunks)
        .filter(|&c| source[c as usize].is_none())
        .collect();
    if !missing.is_empty() {
        let show: Vec<String> = missing.iter().take(10).map(|c| c.to_string()).collect();
        bail!(
            "{} of {} chunks are missing (e.g. {}); run the remaining shards first",
            missing.len(),
            plan.chunks,
            show.join(", ")
        );
    }
    if out.is_dir() {
        check_out_dir(out, &plan)?; // before the lock file, as in `prepare_dir`
    }
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let _lock = DirLock::acquire(out)?;
    check_out_dir(out, &plan)?;
    write_atomic(
        &out.join("plan.json"),
        serde_json::to_string_pretty(&plan)?.as_bytes(),
    )?;
    if let Ok(text) = std::fs::read(first.join("study.toml")) {
        write_atomic(&out.join("study.toml"), &text)?;
    }
    let dst = FieldFiles::open(out, &plan, true)?;
    let mut fold = Fold::new(&plan);
    let mut jbytes = journal::header(&plan.identity());
    let mut buf = Vec::new();
    for (c, slot) in source.into_iter().enumerate() {
        let (di, rec) = slot.expect("no chunk is missing");
        let (start, end) = chunk_range(&plan, c as u64);
        let chunk_runs = runs(&plan, start, end);
        if rec.fields.len() != plan.fields.len() {
            bail!(
                "{}: chunk {c}'s journal record does not match the plan",
                dirs[di].display()
            );
        }
        for (fi, sum) in rec.fields.iter().enumerate() {
            sources[di].read(fi, &chunk_runs, &mut buf)?;
            if crc32fast::hash(&buf) != sum.crc {
                bail!(
                    "{}: chunk {c} does not match its checksum in {}; rerun that shard with `--resume`",
                    sources[di].path(fi).display(),
                    journal_path(&dirs[di]).display()
                );
            }
            dst.write(fi, &chunk_runs, &buf)?;
        }
        jbytes.extend(journal::encode(&rec));
        fold.add(rec)?;
    }
    dst.sync()?;
    write_atomic(&journal_path(out), &jbytes)?;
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
    finalize(&plan, out, &fold, &info, wall)
}
