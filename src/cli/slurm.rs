//! `taut slurm`: a study as a SLURM job array, submitted, followed and
//! recovered (the library side is `crate::cluster`).

use crate::cluster::{self, Resumed, Slurm, SlurmOptions};
use crate::study::{Study, DEFAULT_MAX_POINTS};
use anyhow::{Context, Result};
use clap::ValueEnum;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args, Debug)]
#[command(group(clap::ArgGroup::new("mode").args(["study", "status", "resume"]).required(true)))]
pub struct SlurmArgs {
    /// The study TOML file to submit.
    #[arg(requires_all = ["out", "tasks"])]
    pub study: Option<PathBuf>,
    /// The result directory: the merged result, with `slurm/` (scripts, logs,
    /// job ids) and `shards/K/` (one result per task) beside it.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Array tasks = shards (at most the study's chunk count).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    pub tasks: Option<u64>,
    /// `sbatch --partition` of every job.
    #[arg(long, value_parser = one_word("--partition"))]
    pub partition: Option<String>,
    /// `sbatch --time` of every job (e.g. 2:00:00).
    #[arg(long, value_parser = one_word("--time"))]
    pub time: Option<String>,
    /// `sbatch --cpus-per-task` of the array tasks (each runs that many threads).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub cpus_per_task: Option<u32>,
    /// `sbatch --gpus-per-task` of the array tasks (use with --backend gpu).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub gpus_per_task: Option<u32>,
    /// Passed to every sbatch as is (repeatable), e.g. `--sbatch-arg=--account=lab`.
    #[arg(long = "sbatch-arg", value_name = "ARG", allow_hyphen_values = true)]
    pub sbatch_args: Vec<String>,
    /// `taut run --backend` of the tasks.
    #[arg(long, value_enum, default_value = "auto")]
    pub backend: super::args::BackendArg,
    /// Write the scripts and the sbatch lines (`DIR/slurm/submit.sh`) only.
    #[arg(long)]
    pub dry_run: bool,
    /// Per shard: done, running, pending, failed or missing; and the merge.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["study", "resume"])]
    pub status: Option<PathBuf>,
    /// Resubmit the failed and missing shards of DIR (keeping their finished
    /// chunks) and the merge after them.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["study", "status"])]
    pub resume: Option<PathBuf>,
    /// With --status: as JSON.
    #[arg(long, requires = "status")]
    pub json: bool,
    /// Refuse grids with more points than this.
    #[arg(long, default_value_t = DEFAULT_MAX_POINTS)]
    pub max_points: u64,
}

fn one_word(option: &'static str) -> impl Fn(&str) -> Result<String, String> + Clone {
    move |s| cluster::script::check_directive_value(option, s).map(|_| s.to_string())
}

fn taut_exe() -> Result<PathBuf> {
    std::env::current_exe().context("finding the taut binary the tasks should run")
}

fn how_to_follow(out: &std::path::Path, ids: &[&str]) {
    let ids = ids.join(",");
    eprintln!(
        "  follow:  squeue -j {ids}   or   taut slurm --status {}",
        out.display()
    );
    eprintln!("  after:   sacct -j {ids}   (where accounting is enabled)");
    eprintln!(
        "  a task failed or was cancelled: taut slurm --resume {}",
        out.display()
    );
}

pub fn run(a: SlurmArgs) -> Result<ExitCode> {
    if let Some(dir) = &a.status {
        let st = cluster::status(dir, &Slurm)?;
        if a.json {
            println!("{}", serde_json::to_string_pretty(&st)?);
        } else {
            print!("{}", st.render());
        }
        return Ok(ExitCode::SUCCESS);
    }
    if let Some(dir) = &a.resume {
        match cluster::resume(dir, &Slurm, &taut_exe()?, a.dry_run)? {
            Resumed::Complete => {
                eprintln!(
                    "{}: the merged result is complete; nothing to resubmit",
                    dir.display()
                )
            }
            Resumed::StillRunning { status } => {
                eprint!("{}", status.render());
                eprintln!("no shard failed; the merge job waits for the running ones");
            }
            Resumed::Submitted {
                status,
                cancelled_merge,
                shards,
                also_after,
                submission,
                script,
            } => {
                eprint!("{}", status.render());
                if let Some(m) = cancelled_merge {
                    eprintln!("cancelled merge job {m} (it waited on a failed shard)");
                }
                let list = cluster::scheduler::index_list(&shards);
                match submission {
                    None => eprintln!(
                        "dry run: would resubmit shards [{list}]; the sbatch lines are in {}",
                        script.display()
                    ),
                    Some(sub) => {
                        let merge = sub.merge_job.as_deref().unwrap_or("?");
                        match &sub.array_job {
                            Some(arr) => eprintln!(
                                "resubmitted shards [{list}] as array job {arr}; merge job {merge} after them{}",
                                if also_after.is_empty() { String::new() } else { format!(" and after {}", also_after.join(", ")) }
                            ),
                            None => eprintln!("every shard is done; submitted merge job {merge}"),
                        }
                        let mut ids: Vec<&str> = sub.array_job.iter().map(String::as_str).collect();
                        ids.push(merge);
                        how_to_follow(dir, &ids);
                    }
                }
            }
        }
        return Ok(ExitCode::SUCCESS);
    }
    let (Some(study_path), Some(out), Some(tasks)) = (&a.study, &a.out, a.tasks) else {
        unreachable!("clap requires --out and --tasks with STUDY");
    };
    let study = Study::load(study_path)?;
    crate::plot::check_study(&study)
        .map_err(|e| anyhow::anyhow!("study {}: {e}", study_path.display()))?;
    crate::run::check_limits(&study, a.max_points)?;
    let options = SlurmOptions {
        partition: a.partition.clone(),
        time: a.time.clone(),
        cpus_per_task: a.cpus_per_task,
        gpus_per_task: a.gpus_per_task,
        sbatch_args: a.sbatch_args.clone(),
        backend: a
            .backend
            .to_possible_value()
            .expect("no skipped variants")
            .get_name()
            .to_string(),
    };
    let mut job = cluster::prepare(study_path, &study, out, tasks, options, &taut_exe()?)?;
    let lay = cluster::Layout::new(&job.out);
    eprintln!(
        "{}: {} points in {} chunks, {} shards (each {}–{} chunks)",
        study.title,
        study.points(),
        job.chunks,
        tasks,
        job.chunks / tasks,
        job.chunks.div_ceil(tasks)
    );
    eprintln!(
        "wrote {}, {} and {}",
        lay.array_script().display(),
        lay.merge_script().display(),
        lay.submit_script(0).display()
    );
    if a.dry_run {
        eprintln!(
            "dry run: nothing submitted; submit with `bash {}`, or with `taut slurm --resume {}` (which records the job ids for --status)",
            lay.submit_script(0).display(),
            job.out.display()
        );
        return Ok(ExitCode::SUCCESS);
    }
    let sub = cluster::submit(&mut job, &Slurm)?;
    let arr = sub.array_job.as_deref().unwrap_or("?");
    let merge = sub.merge_job.as_deref().unwrap_or("?");
    println!("{arr} {merge}");
    eprintln!("submitted array job {arr} (tasks 1-{tasks}) and merge job {merge} (starts when every task succeeded)");
    how_to_follow(&job.out, &[arr, merge]);
    Ok(ExitCode::SUCCESS)
}
