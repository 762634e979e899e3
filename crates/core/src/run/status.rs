//! Which chunks a result directory holds intact (the journal against the
//! field files), and the in-order fold of their reduction partials.

use super::*;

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
        Err(e) => return Err(RunError::io(IoOp::Access, &path)(e)),
    };
    let contents =
        journal::decode(&bytes, &plan.identity()).map_err(|why| RunError::Journal { path, why })?;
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

/// How far shard `K/N` of a study is in its directory.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ShardProgress {
    /// Chunks the shard owns that are finished and intact.
    pub done: u64,
    /// Chunks the shard owns (`index mod N = K − 1`).
    pub owned: u64,
}

impl ShardProgress {
    pub fn complete(&self) -> bool {
        self.done == self.owned
    }
}

/// How many of `chunks` chunks shard `K/N` owns (`index mod N = K − 1`).
pub fn shard_chunks(chunks: u64, k: u64, n: u64) -> u64 {
    chunks / n + u64::from(k - 1 < chunks % n)
}

/// The progress of shard `K/N` of `plan` in `dir`: `None` when `dir` holds
/// no plan yet (the task never started); an error when it holds another
/// study's, or a journal that is not this plan's.
pub fn shard_progress(dir: &Path, plan: &Plan, k: u64, n: u64) -> Result<Option<ShardProgress>> {
    if n == 0 || k == 0 || k > n {
        return Err(RunError::BadShard { k, n });
    }
    let Some(have) = read_plan(dir)? else {
        return Ok(None);
    };
    if !have.same_work(plan) {
        return Err(RunError::OtherStudy {
            dir: dir.to_path_buf(),
            why: have.difference(plan),
        });
    }
    let owned = shard_chunks(plan.chunks, k, n);
    // The plan is written before the field files are created: a task killed
    // in between has finished nothing.
    let files = match FieldFiles::open_read(dir, plan) {
        Ok(f) => f,
        Err(_) if !journal_path(dir).exists() => return Ok(Some(ShardProgress { done: 0, owned })),
        Err(e) => return Err(e.into()),
    };
    let done = chunk_status(dir, plan, &files)?
        .good
        .iter()
        .filter(|r| r.index % n == k - 1)
        .count() as u64;
    Ok(Some(ShardProgress { done, owned }))
}

/// Internal flat range of chunk `index`.
pub(super) fn chunk_range(plan: &Plan, index: u64) -> (u64, u64) {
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
    pub(super) cells: Vec<Vec<Agg>>,
    pub(super) infeasible: Vec<u64>,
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
            return Err(RunError::Fold {
                chunk: rec.index,
                problem: FoldProblem::TwiceOrOutside,
            });
        }
        self.pending.insert(rec.index, rec);
        while let Some(rec) = self.pending.remove(&self.next) {
            if rec.fields.len() != self.infeasible.len() || rec.reductions.len() != self.cells.len()
            {
                return Err(RunError::Fold {
                    chunk: rec.index,
                    problem: FoldProblem::RecordMismatch,
                });
            }
            for (fi, f) in rec.fields.iter().enumerate() {
                self.infeasible[fi] += f.nan;
            }
            for (ri, aggs) in rec.reductions.iter().enumerate() {
                for a in aggs {
                    let c = self.cells[ri]
                        .get_mut(a.cell as usize)
                        .ok_or(RunError::Fold {
                            chunk: rec.index,
                            problem: FoldProblem::CellOutOfRange,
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

/// Checks that `dir` holds every chunk of its plan intact (journal records
/// whose checksums match the field files): `taut verify` refuses anything
/// else, naming the chunks. Returns each reduction's file name and the CSV
/// the journal's partials give (what the file must hold).
pub fn check_complete(dir: &Path) -> Result<Vec<(String, String)>> {
    let plan = read_plan(dir)?.ok_or_else(|| RunError::NotATautResult {
        dir: dir.to_path_buf(),
    })?;
    let files = FieldFiles::open_read(dir, &plan)?;
    let status = chunk_status(dir, &plan, &files)?;
    if let Some((i, why)) = status.damaged.first() {
        return Err(RunError::Damaged {
            dir: dir.to_path_buf(),
            count: status.damaged.len(),
            first: *i,
            why: why.clone(),
        });
    }
    if (status.good.len() as u64) < plan.chunks {
        let mut have = vec![false; plan.chunks as usize];
        for r in &status.good {
            have[r.index as usize] = true;
        }
        let first = have.iter().position(|h| !h).unwrap_or(0);
        return Err(RunError::MissingChunks {
            dir: dir.to_path_buf(),
            missing: plan.chunks - status.good.len() as u64,
            total: plan.chunks,
            first: first as u64,
        });
    }
    let mut fold = Fold::new(&plan);
    for r in status.good {
        fold.add(r)?;
    }
    Ok(reduction_texts(&plan, &fold))
}
