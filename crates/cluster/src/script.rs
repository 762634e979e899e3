//! The files of a cluster run, and the batch scripts written into them.
//!
//! ```text
//! DIR/slurm/job.json          what was asked and every submission (job ids)
//! DIR/slurm/array.sh          the array job: task K runs shard K/N into DIR/shards/K
//! DIR/slurm/merge.sh          the merge job: DIR/shards/* joined into DIR, then its figures
//! DIR/slurm/submit.sh         the exact sbatch lines of the first submission (runnable)
//! DIR/slurm/resume-R.sh       ... of resubmission R
//! DIR/slurm/logs/             shard-K-jobJ.log, merge-jobJ.log
//! DIR/shards/K/               shard K's result directory (`taut run --shard K/N`)
//! DIR/                        the merged result (`taut merge`)
//! ```

use super::ClusterError;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use taut_core::run::{CLUSTER_DIR, CLUSTER_JOB_FILE, SHARDS_DIR};

/// What the user asked of the scheduler (`taut slurm` options).
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct SlurmOptions {
    pub partition: Option<String>,
    /// SLURM's `--time` (e.g. `2:00:00`), for every task and the merge.
    pub time: Option<String>,
    pub cpus_per_task: Option<u32>,
    pub gpus_per_task: Option<u32>,
    /// Passed to every `sbatch` as they are (e.g. `--account=lab`).
    pub sbatch_args: Vec<String>,
    /// `taut run --backend` of the tasks: auto, cpu or gpu.
    pub backend: String,
}

/// One submission: the array of some shards and the merge after them.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Submission {
    /// The array job's id (`None` when no shard needed to run).
    pub array_job: Option<String>,
    /// The shards (= array indices) it runs.
    pub shards: Vec<u64>,
    /// The merge job's id (`None` if its submission failed).
    pub merge_job: Option<String>,
    /// Tasks of earlier submissions still live that the merge also waits for (`J_K`).
    pub also_after: Vec<String>,
    /// Unix time of the submission.
    pub at: u64,
}

/// `DIR/slurm/job.json`: the study, the shard count and every submission.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Job {
    /// The study file, absolute.
    pub study: PathBuf,
    /// The result directory, absolute.
    pub out: PathBuf,
    /// Shards = array tasks.
    pub tasks: u64,
    /// Chunks of the study (each shard owns every N-th).
    pub chunks: u64,
    /// The taut binary the scripts run.
    pub taut: PathBuf,
    pub options: SlurmOptions,
    pub submissions: Vec<Submission>,
}

/// The paths of a cluster run in `out`.
pub struct Layout {
    pub out: PathBuf,
}

impl Layout {
    pub fn new(out: &Path) -> Layout {
        Layout {
            out: out.to_path_buf(),
        }
    }
    pub fn dir(&self) -> PathBuf {
        self.out.join(CLUSTER_DIR)
    }
    pub fn job_file(&self) -> PathBuf {
        self.dir().join(CLUSTER_JOB_FILE)
    }
    pub fn logs(&self) -> PathBuf {
        self.dir().join("logs")
    }
    pub fn array_script(&self) -> PathBuf {
        self.dir().join("array.sh")
    }
    pub fn merge_script(&self) -> PathBuf {
        self.dir().join("merge.sh")
    }
    /// The sbatch lines of submission `r` (0: the first).
    pub fn submit_script(&self, r: usize) -> PathBuf {
        if r == 0 {
            self.dir().join("submit.sh")
        } else {
            self.dir().join(format!("resume-{r}.sh"))
        }
    }
    pub fn shards(&self) -> PathBuf {
        self.out.join(SHARDS_DIR)
    }
    pub fn shard(&self, k: u64) -> PathBuf {
        self.shards().join(k.to_string())
    }
}

/// A word for the shell, single-quoted unless it needs no quoting.
pub fn quote(s: &str) -> String {
    if !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "/._-=:,+@%".contains(c))
    {
        return s.to_string();
    }
    format!("'{}'", s.replace('\'', r"'\''"))
}

fn qpath(p: &Path) -> String {
    quote(&p.display().to_string())
}

/// Whether `c` may stand in a generated script: no control character (a
/// newline or carriage return would end a comment or a `#SBATCH` line and
/// start a line of the text's choosing; others confuse terminals and
/// editors) and no Unicode line or paragraph separator.
fn script_safe(c: char) -> bool {
    !c.is_control() && c != '\u{2028}' && c != '\u{2029}'
}

/// `text` for a comment line of a generated script: every character that
/// could end the line (or is otherwise a control character) written as an
/// escape, so that whatever a path holds it stays inside its comment.
fn comment_text(text: &str) -> String {
    text.chars()
        .map(|c| {
            if script_safe(c) {
                c.to_string()
            } else {
                c.escape_unicode().to_string()
            }
        })
        .collect()
}

/// Checks one string a generated script carries (`what` names it in the error).
fn check_script_text(what: &str, text: &str) -> Result<(), ClusterError> {
    match text.chars().find(|&c| !script_safe(c)) {
        None => Ok(()),
        Some(c) => Err(ClusterError::BadScriptText {
            what: what.to_string(),
            text: comment_text(text),
            why: format!(
                "it holds the control character {}, which a batch script cannot carry safely",
                c.escape_unicode()
            ),
        }),
    }
}

/// A path a generated script carries: UTF-8 (the script would otherwise
/// name another file) and script-safe.
fn check_script_path(what: &str, p: &Path) -> Result<(), ClusterError> {
    let s = p.to_str().ok_or_else(|| ClusterError::BadScriptText {
        what: what.to_string(),
        text: comment_text(&p.to_string_lossy()),
        why: "it is not UTF-8, which the generated scripts cannot name exactly".into(),
    })?;
    check_script_text(what, s)
}

/// Checks every string of `job` that goes into `array.sh`, `merge.sh`,
/// `submit.sh` and `resume-R.sh` (paths, options, sbatch arguments, the
/// backend): the script writers call it, so no script is written from a
/// job record that could leave its token or comment (a `job.json` edited by
/// hand included).
pub fn check_job(job: &Job) -> Result<(), ClusterError> {
    check_script_path("the study path", &job.study)?;
    check_directive_path(&job.out)?;
    check_script_path("the taut binary", &job.taut)?;
    let o = &job.options;
    for (option, v) in [("--partition", &o.partition), ("--time", &o.time)] {
        if let Some(v) = v {
            check_script_text(option, v)?;
            check_directive_value(option, v).map_err(|why| ClusterError::BadScriptText {
                what: option.to_string(),
                text: comment_text(v),
                why,
            })?;
        }
    }
    for a in &o.sbatch_args {
        check_script_text("an --sbatch argument", a)?;
    }
    if !["auto", "cpu", "gpu"].contains(&o.backend.as_str()) {
        return Err(ClusterError::BadScriptText {
            what: "--backend".into(),
            text: comment_text(&o.backend),
            why: "the backend is auto, cpu or gpu".into(),
        });
    }
    Ok(())
}

/// Checks that `p` can stand in an `#SBATCH` line (which sbatch splits at
/// white space and expands `%` and `\` in).
pub fn check_directive_path(p: &Path) -> Result<(), ClusterError> {
    let s = p.to_str().ok_or(ClusterError::BadPath {
        path: p.to_path_buf(),
        why: "the path is not UTF-8, which #SBATCH lines cannot carry",
    })?;
    if s.chars()
        .any(|c| c.is_whitespace() || c.is_control() || "%\\\"'".contains(c))
    {
        return Err(ClusterError::BadPath {
            path: p.to_path_buf(),
            why: "--out must not contain white space, quotes, `%` or `\\` (SLURM's #SBATCH --output cannot carry them); choose another folder",
        });
    }
    Ok(())
}

/// Checks a value of an `#SBATCH` line (`--partition`, `--time`).
pub fn check_directive_value(option: &str, v: &str) -> Result<(), String> {
    if v.is_empty() || v.chars().any(|c| c.is_whitespace() || c.is_control()) {
        return Err(format!("{option} {v:?}: must be one word"));
    }
    Ok(())
}

fn job_name(job: &Job) -> String {
    let stem = job
        .study
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let stem: String = stem
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "_.-".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect();
    format!("taut-{stem}")
}

fn header(job: &Job, what: &str) -> String {
    format!(
        "#!/usr/bin/env bash\n\
         # Written by `taut slurm` (taut {}): {what}\n\
         # of the study {}\n\
         # into {} ({} shards of {} chunks).\n\
         # `taut slurm --status {}` shows where it stands; `--resume` resubmits failed shards.\n",
        env!("CARGO_PKG_VERSION"),
        comment_text(&job.study.display().to_string()),
        comment_text(&job.out.display().to_string()),
        job.tasks,
        job.chunks,
        comment_text(&job.out.display().to_string()),
    )
}

fn common_directives(job: &Job, s: &mut String) {
    if let Some(p) = &job.options.partition {
        s.push_str(&format!("#SBATCH --partition={p}\n"));
    }
    if let Some(t) = &job.options.time {
        s.push_str(&format!("#SBATCH --time={t}\n"));
    }
}

/// `array.sh`: task K evaluates shard K/N into `DIR/shards/K`, always with
/// `--resume`, so a resubmitted task keeps the chunks a killed one finished.
/// N is written out (not read from `SLURM_ARRAY_TASK_COUNT`) so that a
/// resubmission of some indices (`--array=2,4`) still runs shards of N.
pub fn array_script(job: &Job) -> Result<String, ClusterError> {
    check_job(job)?;
    let lay = Layout::new(&job.out);
    let mut s = header(job, "the array of shard tasks");
    s.push_str(&format!("#SBATCH --job-name={}\n", job_name(job)));
    s.push_str(&format!("#SBATCH --array=1-{}\n", job.tasks));
    s.push_str(&format!(
        "#SBATCH --output={}/shard-%a-job%A.log\n",
        lay.logs().display()
    ));
    common_directives(job, &mut s);
    if let Some(c) = job.options.cpus_per_task {
        s.push_str(&format!("#SBATCH --cpus-per-task={c}\n"));
    }
    if let Some(g) = job.options.gpus_per_task {
        s.push_str(&format!("#SBATCH --gpus-per-task={g}\n"));
    }
    s.push_str("set -euo pipefail\n");
    s.push_str(&format!(
        "exec {} run {} --out {}/\"$SLURM_ARRAY_TASK_ID\" --shard \"$SLURM_ARRAY_TASK_ID/{}\" --resume --backend {} --threads \"${{SLURM_CPUS_PER_TASK:-1}}\"\n",
        qpath(&job.taut),
        qpath(&job.study),
        qpath(&lay.shards()),
        job.tasks,
        quote(&job.options.backend),
    ));
    Ok(s)
}

/// `merge.sh`: joins every shard into `DIR`, then draws the study's figures
/// and ranking from the merged result (`taut run --resume` on a complete
/// result recomputes nothing).
pub fn merge_script(job: &Job) -> Result<String, ClusterError> {
    check_job(job)?;
    let lay = Layout::new(&job.out);
    let mut s = header(job, "the merge of the shards");
    s.push_str(&format!("#SBATCH --job-name={}-merge\n", job_name(job)));
    s.push_str(&format!(
        "#SBATCH --output={}/merge-job%j.log\n",
        lay.logs().display()
    ));
    common_directives(job, &mut s);
    s.push_str("set -euo pipefail\n");
    s.push_str("shards=()\n");
    s.push_str(&format!(
        "for k in $(seq 1 {}); do shards+=({}/\"$k\"); done\n",
        job.tasks,
        qpath(&lay.shards())
    ));
    s.push_str(&format!(
        "{} merge \"${{shards[@]}}\" --out {}\n",
        qpath(&job.taut),
        qpath(&job.out)
    ));
    s.push_str("# The study's figures and ranking, from the merged result:\n");
    s.push_str(&format!(
        "exec {} run {} --out {} --resume --backend cpu --threads \"${{SLURM_CPUS_PER_TASK:-1}}\"\n",
        qpath(&job.taut),
        qpath(&job.study),
        qpath(&job.out)
    ));
    Ok(s)
}

/// The `sbatch` options of the array job running `shards`.
pub fn array_args(job: &Job, shards: &[u64]) -> Vec<String> {
    let mut a = vec![format!("--array={}", super::scheduler::index_list(shards))];
    a.extend(job.options.sbatch_args.iter().cloned());
    a
}

/// The `sbatch` options of the merge job, after the array `array` (its id,
/// or `$array` in a script) and the live tasks `also_after`.
pub fn merge_args(job: &Job, array: Option<&str>, also_after: &[String]) -> Vec<String> {
    let mut after: Vec<String> = array.map(String::from).into_iter().collect();
    after.extend(also_after.iter().cloned());
    let mut a = Vec::new();
    if !after.is_empty() {
        a.push(format!("--dependency=afterok:{}", after.join(":")));
    }
    a.extend(job.options.sbatch_args.iter().cloned());
    a
}

/// The exact sbatch lines of one submission, as a runnable script (with
/// `--dry-run`, what the user runs instead of taut).
pub fn submit_script(
    job: &Job,
    shards: &[u64],
    also_after: &[String],
) -> Result<String, ClusterError> {
    check_job(job)?;
    for id in also_after {
        check_script_text("a job id", id)?;
    }
    let lay = Layout::new(&job.out);
    let mut s = header(job, "the sbatch lines of one submission");
    s.push_str("set -euo pipefail\n");
    let line = |args: &[String], script: &Path| {
        let mut w = vec!["sbatch".to_string(), "--parsable".to_string()];
        w.extend(args.iter().map(|a| quote(a)));
        w.push(qpath(script));
        w.join(" ")
    };
    let array = if shards.is_empty() {
        None
    } else {
        s.push_str(&format!(
            "array=$({})\narray=${{array%%;*}}\n",
            line(&array_args(job, shards), &lay.array_script())
        ));
        Some("$array")
    };
    // `$array` is expanded by the shell: that word goes in double quotes.
    let word = |a: &String| {
        if a.contains("$array") {
            format!("\"{a}\"")
        } else {
            quote(a)
        }
    };
    let mut m = vec!["sbatch".to_string(), "--parsable".to_string()];
    m.extend(merge_args(job, array, also_after).iter().map(word));
    m.push(qpath(&lay.merge_script()));
    s.push_str(&format!("merge=$({})\nmerge=${{merge%%;*}}\n", m.join(" ")));
    if array.is_some() {
        s.push_str("echo \"array job $array, merge job $merge\"\n");
    } else {
        s.push_str("echo \"merge job $merge\"\n");
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quoting_survives_the_shell() {
        assert_eq!(quote("/a/b-c_1.toml"), "/a/b-c_1.toml");
        assert_eq!(quote("it's a b"), r"'it'\''s a b'");
        assert_eq!(quote(""), "''");
        assert_eq!(quote("$HOME"), "'$HOME'");
    }

    #[test]
    fn directive_paths_refuse_what_sbatch_mangles() {
        assert!(check_directive_path(Path::new("/scratch/run 1")).is_err());
        assert!(check_directive_path(Path::new("/scratch/100%")).is_err());
        assert!(check_directive_path(Path::new("/scratch/run-1")).is_ok());
        assert!(check_directive_value("--time", "1:00:00").is_ok());
        assert!(check_directive_value("--partition", "a b").is_err());
    }
}
