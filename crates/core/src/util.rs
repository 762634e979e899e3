//! Small helpers shared by the input parsers.

use std::io::Write;
use std::path::Path;

/// Levenshtein distance between two strings (by chars).
pub fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != *cb);
            cur[j + 1] = sub.min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

/// The candidate closest to `word` by edit distance, if any is reasonably close
/// (at most half the word's length, and at least 1 edit apart is allowed).
pub fn nearest<'a>(word: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let limit = (word.chars().count() / 2).max(2);
    candidates
        .into_iter()
        .map(|c| (edit_distance(word, c), c))
        .filter(|(d, _)| *d <= limit)
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}

/// `s` as a one-line TOML basic string: `"`, `\\` and every control
/// character escaped (`toml`'s own writer picks a multi-line string for
/// text with a newline, which cannot stand in a comment or one line).
pub fn toml_string(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            c if c.is_control() || matches!(c, '\u{2028}' | '\u{2029}') => {
                out.push_str(&format!("\\u{:04X}", c as u32))
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// Parses a comma-separated list with `item`.
pub fn parse_list<T>(s: &str, item: impl Fn(&str) -> Result<T, String>) -> Result<Vec<T>, String> {
    s.split(',')
        .filter(|p| !p.trim().is_empty())
        .map(item)
        .collect()
}

/// Writes `bytes` to `path` atomically: a temporary file in the same
/// directory, flushed and synced, then renamed over the target.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    write_renamed(path, bytes, true)
}

/// [`write_atomic`] without the sync: the file appears whole (renamed into
/// place) but may still sit in the page cache; call [`sync_files`] on the
/// set before reporting it written. For commands that write several small
/// files at the end (`taut mintime`): their syncs then overlap instead of
/// queueing one after another.
pub fn write_unsynced(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    write_renamed(path, bytes, false)
}

/// Appends `v` to `out` in its shortest round-trip form (`ryu`): parsing it
/// gives the same `f64` back, and no `String` is made per number (what
/// `format!("{v:e}")` costs in a CSV of a hundred thousand numbers).
/// Non-finite values are `NaN`, `inf`, `-inf`.
pub fn push_float(out: &mut String, v: f64) {
    out.push_str(ryu::Buffer::new().format(v));
}

/// `v` as its own `String`, in [`push_float`]'s form (for the odd field
/// that is not written into a row).
pub fn float_text(v: f64) -> String {
    ryu::Buffer::new().format(v).to_string()
}

/// Appends `,v` for every `v` of `values` ([`push_float`]).
pub fn push_floats(out: &mut String, values: impl IntoIterator<Item = f64>) {
    for v in values {
        out.push(',');
        push_float(out, v);
    }
}

/// Syncs every file of `paths` (and the directories holding them) to disk,
/// all at once (one thread each): a journalling file system commits them
/// together, in about the time of one sync.
pub fn sync_files(paths: &[std::path::PathBuf]) -> std::io::Result<()> {
    let mut dirs: Vec<&Path> = paths.iter().filter_map(|p| p.parent()).collect();
    dirs.sort();
    dirs.dedup();
    std::thread::scope(|s| {
        let jobs: Vec<_> = paths
            .iter()
            .map(|p| p.as_path())
            .chain(dirs.iter().copied().filter(|d| !d.as_os_str().is_empty()))
            .map(|p| s.spawn(move || std::fs::File::open(p)?.sync_all()))
            .collect();
        jobs.into_iter().try_for_each(|j| {
            j.join()
                .unwrap_or_else(|_| Err(std::io::Error::other("sync thread panicked")))
        })
    })
}

fn write_renamed(path: &Path, bytes: &[u8], sync: bool) -> std::io::Result<()> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        if sync {
            f.sync_all()?;
        }
    }
    std::fs::rename(&tmp, path).inspect_err(|_| {
        let _ = std::fs::remove_file(&tmp);
    })
}

/// A small deterministic generator for unit tests (of this crate and the
/// crates above it): uniform in [−1, 1) (a 64-bit LCG, its top 53 bits).
#[doc(hidden)]
pub fn test_rng(mut seed: u64) -> impl FnMut() -> f64 {
    move || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_finds_typos() {
        assert_eq!(nearest("q.O", ["q.0", "tau.0"]), Some("q.0"));
        assert_eq!(
            nearest("node.lft.x", ["node.left.x", "node.right.x"]),
            Some("node.left.x")
        );
        assert_eq!(nearest("zzzzzzzzzz", ["q.0"]), None);
    }
}
