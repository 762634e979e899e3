//! Dense fields written in place: each `DIR/<metric>.npy` is created at its
//! final size (header, then the data, unwritten values read as 0) when a run
//! starts, and every chunk writes its values straight to their offsets with
//! positioned writes. No copy of a whole field is ever held in memory.
//!
//! A chunk is a range of the *internal* flat index (geometry axes outside
//! torque axes, [`crate::study::Study::internal_order`]); the files are in
//! the user's axis order. [`runs`] maps one onto the other: where both
//! orders agree (every shipped study) a chunk is one contiguous run;
//! otherwise it is a list of runs, each written by one positioned write.

use super::{journal::FieldSum, Plan};
use crate::engine::Odometer;
use std::fs::File;
use std::os::unix::fs::FileExt;
use std::path::{Path, PathBuf};

/// A file error with the path it happened on.
#[derive(Debug, thiserror::Error)]
#[error("{}: {source}", path.display())]
pub struct FileError {
    pub path: PathBuf,
    #[source]
    pub source: std::io::Error,
}

fn at(path: &Path) -> impl FnOnce(std::io::Error) -> FileError + '_ {
    move |source| FileError {
        path: path.to_path_buf(),
        source,
    }
}

/// Where a chunk's values lie in a field: `(first element, length)` runs in
/// the chunk's (internal) order.
pub type Runs = Vec<(u64, u64)>;

/// The runs of internal points `start..end` of `plan`'s grid.
pub fn runs(plan: &Plan, start: u64, end: u64) -> Runs {
    let all: Vec<usize> = (0..plan.axes.len()).collect();
    if plan.internal_order == all {
        return vec![(start, end - start)];
    }
    let mut od = Odometer::new(&plan.axes, &plan.internal_order, start);
    let mut out: Runs = Vec::new();
    for _ in start..end {
        let at = od.flat_in(&plan.axes, &all);
        match out.last_mut() {
            Some((s, n)) if *s + *n == at => *n += 1,
            _ => out.push((at, 1)),
        }
        od.advance(1);
    }
    out
}

/// The field files of one result directory, open for positioned I/O.
pub struct FieldFiles {
    files: Vec<(PathBuf, File)>,
    /// Byte offset of the data (the `.npy` header length).
    data_at: u64,
    dsize: u64,
    /// Bytes of data per file.
    data_len: u64,
}

impl FieldFiles {
    /// Opens (creating where absent) `dir`'s field files of `plan`, each with
    /// the plan's header and its final length. An existing file keeps its
    /// data; a wrong header is rewritten and a wrong length fixed, and the
    /// chunks that this damaged then fail their checksums
    /// ([`FieldFiles::check`]), so they are recomputed, never trusted.
    /// With `fresh`, existing files are emptied first (a new run must not
    /// inherit another run's bytes, even where it writes none: a shard's
    /// files hold only its own chunks).
    pub fn open(dir: &Path, plan: &Plan, fresh: bool) -> Result<FieldFiles, FileError> {
        let header = super::npy::header(plan.dtype, &plan.shape());
        let dsize = plan.dtype.size() as u64;
        let data_len = plan.points * dsize;
        let mut files = Vec::new();
        for m in &plan.fields {
            let path = dir.join(Plan::field_file(*m));
            let f = std::fs::OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(fresh)
                .open(&path)
                .map_err(at(&path))?;
            let mut head = vec![0u8; header.len()];
            if f.read_exact_at(&mut head, 0).is_err() || head != header {
                f.write_all_at(&header, 0).map_err(at(&path))?;
            }
            let want = header.len() as u64 + data_len;
            if f.metadata().map_err(at(&path))?.len() != want {
                f.set_len(want).map_err(at(&path))?;
            }
            files.push((path, f));
        }
        Ok(FieldFiles {
            files,
            data_at: header.len() as u64,
            dsize,
            data_len,
        })
    }

    /// Opens `dir`'s field files of `plan` read-only, as they are (for
    /// `taut merge` and `taut verify`, which never repair a source).
    pub fn open_read(dir: &Path, plan: &Plan) -> Result<FieldFiles, FileError> {
        let header = super::npy::header(plan.dtype, &plan.shape());
        let mut files = Vec::new();
        for m in &plan.fields {
            let path = dir.join(Plan::field_file(*m));
            let f = File::open(&path).map_err(at(&path))?;
            files.push((path, f));
        }
        Ok(FieldFiles {
            files,
            data_at: header.len() as u64,
            dsize: plan.dtype.size() as u64,
            data_len: plan.points * plan.dtype.size() as u64,
        })
    }

    pub fn len(&self) -> usize {
        self.files.len()
    }

    pub fn is_empty(&self) -> bool {
        self.files.is_empty()
    }

    /// Writes one chunk's bytes of field `fi` (in chunk order) to its runs.
    pub fn write(&self, fi: usize, runs: &Runs, bytes: &[u8]) -> Result<(), FileError> {
        self.write_from(fi, runs, 0, bytes)
    }

    /// Writes the chunk's values `skip..` of field `fi` (`bytes`, in chunk
    /// order, at most to the chunk's end) to where its runs put them.
    pub fn write_from(
        &self,
        fi: usize,
        runs: &Runs,
        skip: u64,
        bytes: &[u8],
    ) -> Result<(), FileError> {
        let (path, f) = &self.files[fi];
        let mut skip = skip;
        let mut from = 0usize;
        for &(start, len) in runs {
            if from == bytes.len() {
                break;
            }
            if skip >= len {
                skip -= len;
                continue;
            }
            let n = (((len - skip) * self.dsize) as usize).min(bytes.len() - from);
            f.write_all_at(
                &bytes[from..from + n],
                self.data_at + (start + skip) * self.dsize,
            )
            .map_err(at(path))?;
            from += n;
            skip = 0;
        }
        if from < bytes.len() {
            return Err(at(path)(std::io::Error::other(
                "more values than the chunk holds",
            )));
        }
        Ok(())
    }

    /// Reads one chunk's bytes of field `fi` (in chunk order) into `buf`. A
    /// file shorter than the plan says reads as an error.
    pub fn read(&self, fi: usize, runs: &Runs, buf: &mut Vec<u8>) -> Result<(), FileError> {
        let (path, f) = &self.files[fi];
        let total: u64 = runs.iter().map(|r| r.1).sum();
        buf.resize((total * self.dsize) as usize, 0);
        let mut from = 0usize;
        for &(start, len) in runs {
            let n = (len * self.dsize) as usize;
            if (start + len) * self.dsize > self.data_len {
                return Err(at(path)(std::io::Error::other(
                    "run beyond the field's size",
                )));
            }
            f.read_exact_at(&mut buf[from..from + n], self.data_at + start * self.dsize)
                .map_err(at(path))?;
            from += n;
        }
        Ok(())
    }

    /// Whether the chunk's bytes in every field still have the checksums
    /// `sums` recorded; `None` when they do, else the first field file that
    /// differs (or cannot be read) and why.
    pub fn check(&self, runs: &Runs, sums: &[FieldSum], buf: &mut Vec<u8>) -> Option<String> {
        if sums.len() != self.files.len() {
            return Some(format!(
                "the journal records {} fields, the plan has {}",
                sums.len(),
                self.files.len()
            ));
        }
        for (fi, s) in sums.iter().enumerate() {
            if let Err(e) = self.read(fi, runs, buf) {
                return Some(e.to_string());
            }
            if crc32fast::hash(buf) != s.crc {
                return Some(format!(
                    "{}: the chunk's bytes do not match their checksum",
                    self.files[fi].0.display()
                ));
            }
        }
        None
    }

    /// Flushes every file's data to the disk.
    pub fn sync(&self) -> Result<(), FileError> {
        for (path, f) in &self.files {
            f.sync_data().map_err(at(path))?;
        }
        Ok(())
    }

    /// Path of field file `fi`.
    pub fn path(&self, fi: usize) -> &Path {
        &self.files[fi].0
    }
}
