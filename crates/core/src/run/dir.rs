//! The result directory: its plan, its lock, what may already be in it.

use super::*;

pub(super) fn read_plan(dir: &Path) -> Result<Option<Plan>> {
    let p = dir.join("plan.json");
    if !p.exists() {
        return Ok(None);
    }
    let text = std::fs::read_to_string(&p).map_err(RunError::io(IoOp::Read, &p))?;
    let plan: Plan = serde_json::from_str(&text).map_err(|error| RunError::NotAPlan {
        path: p.clone(),
        error,
    })?;
    plan.check()
        .map_err(|why| RunError::PlanDamaged { path: p, why })?;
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
            .map_err(RunError::io(IoOp::Create, &path))?;
        match f.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                let mut pid = String::new();
                let _ = f.read_to_string(&mut pid);
                return Err(RunError::InUse {
                    dir: dir.to_path_buf(),
                    pid: pid.trim().to_string(),
                });
            }
            Err(std::fs::TryLockError::Error(e)) => {
                return Err(RunError::io(IoOp::Lock, &path)(e));
            }
        }
        f.set_len(0)?;
        f.rewind()?;
        write!(f, "{}", std::process::id())?;
        Ok(DirLock { _file: f })
    }
}

/// The lock file of a result directory.
pub(super) const LOCK_FILE: &str = ".taut.lock";

/// taut's own scratch names in a result directory: the lock, the write
/// probe and temporary files of [`write_atomic`] not yet renamed.
pub(super) fn is_scratch(name: &str) -> bool {
    name == LOCK_FILE
        || name == ".taut-write-test"
        || (name.starts_with('.') && name.contains(".tmp"))
}

/// What `taut slurm` keeps beside the result it merges into its `--out`:
/// the scripts, logs and job record (`slurm/`, marked by `slurm/job.json`)
/// and the shard results (`shards/`).
pub const CLUSTER_DIR: &str = "slurm";
pub const SHARDS_DIR: &str = "shards";
/// The file that marks `DIR/slurm/` as `taut slurm`'s.
pub const CLUSTER_JOB_FILE: &str = "job.json";

/// Whether `name` in `dir` is one of `taut slurm`'s folders beside a result
/// (only where `dir/slurm/job.json` says the folder is a cluster run's).
fn is_cluster_side(dir: &Path, name: &str) -> bool {
    (name == CLUSTER_DIR || name == SHARDS_DIR)
        && dir.join(CLUSTER_DIR).join(CLUSTER_JOB_FILE).is_file()
}

/// The plan of the result already in the output directory `dir`, if any;
/// an error when `dir` holds another study's result, or is not empty and
/// holds no taut result at all (so nothing of someone else's is mixed with
/// or overwritten by a result).
pub(super) fn check_out_dir(dir: &Path, plan: &Plan) -> Result<Option<Plan>> {
    match read_plan(dir)? {
        Some(old) if !old.same_work(plan) => Err(RunError::OtherStudy {
            dir: dir.to_path_buf(),
            why: old.difference(plan),
        }),
        Some(old) => Ok(Some(old)),
        None => {
            let mut other: Vec<String> = std::fs::read_dir(dir)
                .map_err(RunError::io(IoOp::Read, dir))?
                .flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| !is_scratch(n) && !is_cluster_side(dir, n))
                .collect();
            if other.is_empty() {
                return Ok(None);
            }
            other.sort();
            Err(RunError::NotEmpty {
                dir: dir.to_path_buf(),
                files: other,
            })
        }
    }
}

pub(super) fn prepare_dir(dir: &Path, plan: &Plan, resume: bool) -> Result<DirLock> {
    if dir.is_dir() {
        // Before the lock file is created: refusing a directory of someone
        // else's leaves nothing in it. Checked again under the lock.
        check_out_dir(dir, plan)?;
    }
    std::fs::create_dir_all(dir).map_err(RunError::io(IoOp::CreateOutDir, dir))?;
    let lock = DirLock::acquire(dir)?;
    let probe = dir.join(".taut-write-test");
    std::fs::write(&probe, b"").map_err(RunError::io(IoOp::NotWritable, dir))?;
    let _ = std::fs::remove_file(&probe);
    match check_out_dir(dir, plan)? {
        Some(_) if !resume => {
            return Err(RunError::AlreadyRun {
                dir: dir.to_path_buf(),
            })
        }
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

/// `DIR/journal.bin`.
pub fn journal_path(dir: &Path) -> PathBuf {
    dir.join("journal.bin")
}
