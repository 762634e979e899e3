//! `taut slurm` against a real one-node SLURM cluster (slurmctld + slurmd +
//! munge on 127.0.0.1), started by the test and torn down after it. Without
//! SLURM (not root, packages missing) the cluster test skips with a notice,
//! unless `TAUT_REQUIRE_SLURM=1` (set by `.ci/run`) makes that a failure.
//! The dry-run and `--shard slurm` tests need no cluster.

use super::common::{taut, write_file};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

/// A one-node cluster: its daemons are stopped when this is dropped.
struct Cluster {
    dir: tempfile::TempDir,
    conf: PathBuf,
    /// The munged we started (left alone if one was running already).
    munged_pid: Option<PathBuf>,
}

fn sh(cmd: &str) -> std::process::Output {
    Command::new("sh").arg("-c").arg(cmd).output().unwrap()
}

/// Two distinct free ports (both held while the second is found).
fn free_ports() -> (u16, u16) {
    let a = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let b = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    (
        a.local_addr().unwrap().port(),
        b.local_addr().unwrap().port(),
    )
}

impl Cluster {
    /// Starts the cluster, or says why it cannot (`Err`).
    fn start() -> Result<Cluster, String> {
        for tool in [
            "slurmctld",
            "slurmd",
            "sbatch",
            "squeue",
            "scancel",
            "munged",
        ] {
            if !sh(&format!("command -v {tool} || test -x /usr/sbin/{tool}"))
                .status
                .success()
            {
                return Err(format!(
                    "`{tool}` is not installed (apt-get install slurm-wlm munge)"
                ));
            }
        }
        if !sh("test \"$(id -u)\" = 0").status.success() {
            return Err("starting slurmd and munged needs root".into());
        }
        let munged_pid = Self::start_munge()?;
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        for sub in ["state", "spool"] {
            std::fs::create_dir_all(d.join(sub)).unwrap();
        }
        let host = String::from_utf8(sh("hostname -s").stdout)
            .unwrap()
            .trim()
            .to_string();
        let conf = d.join("slurm.conf");
        let (ctld_port, slurmd_port) = free_ports();
        let p = |name: &str| d.join(name).display().to_string();
        std::fs::write(
            &conf,
            format!(
                "ClusterName=taut-test\n\
                 SlurmctldHost={host}(127.0.0.1)\n\
                 SlurmUser=root\n\
                 AuthType=auth/munge\n\
                 ProctrackType=proctrack/linuxproc\n\
                 TaskPlugin=task/none\n\
                 SelectType=select/cons_tres\n\
                 SelectTypeParameters=CR_CPU\n\
                 SchedulerType=sched/backfill\n\
                 MpiDefault=none\n\
                 ReturnToService=2\n\
                 SlurmctldPort={}\n\
                 SlurmdPort={}\n\
                 StateSaveLocation={}\n\
                 SlurmdSpoolDir={}\n\
                 SlurmctldPidFile={}\n\
                 SlurmdPidFile={}\n\
                 SlurmctldLogFile={}\n\
                 SlurmdLogFile={}\n\
                 NodeName={host} NodeAddr=127.0.0.1 CPUs=2 State=UNKNOWN\n\
                 PartitionName=test Nodes=ALL Default=YES MaxTime=INFINITE State=UP\n",
                ctld_port,
                slurmd_port,
                p("state"),
                p("spool"),
                p("slurmctld.pid"),
                p("slurmd.pid"),
                p("slurmctld.log"),
                p("slurmd.log"),
            ),
        )
        .unwrap();
        let cluster = Cluster {
            dir,
            conf,
            munged_pid,
        };
        for daemon in ["slurmctld", "slurmd"] {
            let out = Command::new(daemon)
                .env("SLURM_CONF", &cluster.conf)
                .output()
                .map_err(|e| format!("{daemon}: {e}"))?;
            if !out.status.success() {
                return Err(format!(
                    "{daemon} did not start: {}",
                    String::from_utf8_lossy(&out.stderr)
                ));
            }
        }
        let t0 = Instant::now();
        loop {
            let out = cluster
                .cmd("sinfo")
                .args(["-h", "-o", "%T"])
                .output()
                .unwrap();
            if String::from_utf8_lossy(&out.stdout).trim() == "idle" {
                return Ok(cluster);
            }
            if t0.elapsed() > Duration::from_secs(60) {
                return Err(format!(
                    "the node did not come up in 60 s; slurmctld log:\n{}",
                    std::fs::read_to_string(cluster.dir.path().join("slurmctld.log"))
                        .unwrap_or_default()
                ));
            }
            std::thread::sleep(Duration::from_millis(200));
        }
    }

    /// munged with a key (Debian's package makes one; made here if not).
    fn start_munge() -> Result<Option<PathBuf>, String> {
        if sh("munge -n >/dev/null 2>&1").status.success() {
            return Ok(None);
        }
        let setup = sh("set -e; mkdir -p /run/munge /var/log/munge /var/lib/munge /etc/munge; \
             test -s /etc/munge/munge.key || dd if=/dev/urandom of=/etc/munge/munge.key bs=1 count=1024 2>/dev/null; \
             chown -R munge:munge /run/munge /var/log/munge /var/lib/munge /etc/munge; \
             chmod 400 /etc/munge/munge.key; chmod 755 /run/munge; \
             su -s /bin/sh munge -c /usr/sbin/munged");
        if !setup.status.success() {
            return Err(format!(
                "munged did not start: {}",
                String::from_utf8_lossy(&setup.stderr)
            ));
        }
        let t0 = Instant::now();
        while !sh("munge -n >/dev/null 2>&1").status.success() {
            if t0.elapsed() > Duration::from_secs(10) {
                return Err("munged started but `munge -n` fails".into());
            }
            std::thread::sleep(Duration::from_millis(100));
        }
        Ok(Some(PathBuf::from("/run/munge/munged.pid")))
    }

    /// A SLURM (or taut) command talking to this cluster.
    fn cmd(&self, program: &str) -> Command {
        let mut c = Command::new(program);
        c.env("SLURM_CONF", &self.conf);
        c
    }

    fn taut(&self) -> assert_cmd::Command {
        let mut c = taut();
        c.env("SLURM_CONF", &self.conf);
        c
    }

    /// `squeue -t all` lines `INDEX|STATE` of job `id`.
    fn states(&self, id: &str) -> Vec<(String, String)> {
        let out = self
            .cmd("squeue")
            .args(["-h", "-r", "-t", "all", "-j", id, "-o", "%K|%T"])
            .output()
            .unwrap();
        String::from_utf8_lossy(&out.stdout)
            .lines()
            .filter_map(|l| l.split_once('|'))
            .map(|(a, b)| (a.to_string(), b.to_string()))
            .collect()
    }

    /// Waits until no task of job `id` is pending or running; its states.
    fn wait_ended(&self, id: &str, limit: Duration) -> Vec<(String, String)> {
        let t0 = Instant::now();
        loop {
            let s = self.states(id);
            let live = s.iter().any(|(_, st)| {
                matches!(
                    st.as_str(),
                    "PENDING" | "RUNNING" | "COMPLETING" | "CONFIGURING"
                )
            });
            if !s.is_empty() && !live {
                return s;
            }
            assert!(
                t0.elapsed() < limit,
                "job {id} still not ended after {limit:?}: {s:?}\nslurmctld log:\n{}",
                std::fs::read_to_string(self.dir.path().join("slurmctld.log")).unwrap_or_default()
            );
            std::thread::sleep(Duration::from_millis(200));
        }
    }

    fn status(&self, out: &Path) -> serde_json::Value {
        let o = self
            .taut()
            .args(["slurm", "--json", "--status"])
            .arg(out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_slice(&o.stdout).unwrap()
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let mut pids: Vec<PathBuf> = ["slurmd.pid", "slurmctld.pid"]
            .iter()
            .map(|p| self.dir.path().join(p))
            .collect();
        pids.extend(self.munged_pid.clone());
        for p in pids {
            if let Ok(pid) = std::fs::read_to_string(&p) {
                let _ = sh(&format!("kill {}", pid.trim()));
            }
        }
        // The daemons write into the folder until they are gone.
        std::thread::sleep(Duration::from_millis(500));
    }
}

fn require_cluster() -> Option<Cluster> {
    match Cluster::start() {
        Ok(c) => Some(c),
        Err(e) if std::env::var("TAUT_REQUIRE_SLURM").as_deref() == Ok("1") => {
            panic!("TAUT_REQUIRE_SLURM=1 but SLURM cannot be started here: {e}")
        }
        Err(e) => {
            eprintln!("notice: skipping SLURM test: {e}");
            None
        }
    }
}

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

/// Every `.npy` and `.csv` of `reference` is byte for byte in `merged`.
fn assert_same_result(reference: &Path, merged: &Path) {
    let mut n = 0;
    for e in std::fs::read_dir(reference).unwrap().flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if name.ends_with(".npy") || name.ends_with(".csv") {
            let a = std::fs::read(e.path()).unwrap();
            let b = std::fs::read(merged.join(&name))
                .unwrap_or_else(|e| panic!("{name} is missing from the merged result: {e}"));
            assert!(
                a == b,
                "{name} differs between the unsharded and the SLURM run"
            );
            n += 1;
        }
    }
    assert!(n >= 3, "compared only {n} files");
}

/// `--status` says every shard done and the result merged, and the merged
/// result is byte for byte an unsharded `taut run` of `study` (into `reference`).
fn assert_merged_equals_a_plain_run(c: &Cluster, study: &Path, out: &Path, reference: &Path) {
    let st = c.status(out);
    assert_eq!(shard_states(&st), ["done"; 4]);
    assert_eq!(st["merge"], "merged");
    taut()
        .arg("run")
        .arg(study)
        .arg("--out")
        .arg(reference)
        .arg("-q")
        .assert()
        .success();
    assert_same_result(reference, out);
}

fn submit(c: &Cluster, study: &Path, out: &Path) -> (String, String) {
    let o = c
        .taut()
        .arg("slurm")
        .arg(study)
        .arg("--out")
        .arg(out)
        .args(["--tasks", "4"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let ids = String::from_utf8(o.stdout).unwrap();
    let mut w = ids.split_whitespace().map(String::from);
    (w.next().unwrap(), w.next().unwrap())
}

fn shard_states(st: &serde_json::Value) -> Vec<String> {
    st["shards"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["state"].as_str().unwrap().to_string())
        .collect()
}

#[test]
fn a_study_runs_as_a_job_array_merges_and_recovers_a_cancelled_task() {
    let Some(c) = require_cluster() else { return };
    let tmp = tempfile::tempdir().unwrap();
    let limit = Duration::from_secs(300);

    // 1. plant1-workspace as a 4-task array, merged by the dependent job.
    let study = repo("studies/plant1-workspace.toml");
    let out = tmp.path().join("plant1");
    let (array, merge) = submit(&c, &study, &out);
    let tasks = c.wait_ended(&array, limit);
    assert_eq!(tasks.len(), 4, "{tasks:?}");
    assert!(tasks.iter().all(|(_, s)| s == "COMPLETED"), "{tasks:?}");
    let m = c.wait_ended(&merge, limit);
    assert_eq!(m[0].1, "COMPLETED", "merge job: {m:?}");
    assert_merged_equals_a_plain_run(&c, &study, &out, &tmp.path().join("plant1-ref"));

    // 2. A task cancelled while it runs: --status says so, --resume completes
    // the result (the cancelled shard keeps its finished chunks).
    let big = write_file(
        tmp.path(),
        "plant1-dense.toml",
        &std::fs::read_to_string(&study)
            .unwrap()
            .replace("steps = 21", "steps = 51"),
    );
    let out = tmp.path().join("dense");
    let (array, merge) = submit(&c, &big, &out);
    let t0 = Instant::now();
    // A task that runs and has most of its chunks still to do (a task in
    // its last moments could finish before the signal reaches it, and then
    // nothing would be cancelled).
    let victim = loop {
        let st = c.status(&out);
        let running = st["shards"].as_array().unwrap().iter().find(|s| {
            s["state"] == "running"
                && 2 * s["chunks_done"].as_u64().unwrap() < s["chunks"].as_u64().unwrap()
        });
        if let Some(s) = running {
            break s["shard"].as_u64().unwrap().to_string();
        }
        assert!(
            shard_states(&st).iter().any(|s| s != "done"),
            "every task finished before one could be cancelled: {st}"
        );
        assert!(t0.elapsed() < limit, "no task of {array} started");
        std::thread::sleep(Duration::from_millis(50));
    };
    let o = c
        .cmd("scancel")
        .arg(format!("{array}_{victim}"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let tasks = c.wait_ended(&array, limit);
    let cancelled: Vec<_> = tasks.iter().filter(|(_, s)| s == "CANCELLED").collect();
    assert_eq!(cancelled.len(), 1, "{tasks:?}");
    let st = c.status(&out);
    let k: usize = victim.parse().unwrap();
    let states = shard_states(&st);
    for (i, s) in states.iter().enumerate() {
        let want = if i + 1 == k { "failed" } else { "done" };
        assert_eq!(s, want, "shard {}: {states:?}", i + 1);
    }
    assert_eq!(st["shards"][k - 1]["scheduler"], "CANCELLED");
    assert_eq!(
        st["merge"], "failed",
        "the merge waits on a cancelled task: {st}"
    );
    let text = c
        .taut()
        .args(["slurm", "--status"])
        .arg(&out)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&text.stdout);
    assert!(
        text.contains(&format!("shard    {k}/4  failed")) && text.contains("taut slurm --resume"),
        "{text}"
    );

    let o = c
        .taut()
        .args(["slurm", "--resume"])
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains(&format!("cancelled merge job {merge}")),
        "{err}"
    );
    assert!(err.contains(&format!("resubmitted shards [{k}]")), "{err}");
    let job: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("slurm/job.json")).unwrap()).unwrap();
    let again = &job["submissions"][1];
    assert_eq!(again["shards"], serde_json::json!([k]));
    let new_merge = again["merge_job"].as_str().unwrap().to_string();
    let m = c.wait_ended(&new_merge, limit);
    assert_eq!(m[0].1, "COMPLETED", "merge job after --resume: {m:?}");
    assert_merged_equals_a_plain_run(&c, &big, &out, &tmp.path().join("dense-ref"));
    // Nothing left to do.
    let o = c
        .taut()
        .args(["slurm", "--resume"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&o.stderr).contains("nothing to resubmit"));
}

#[test]
fn dry_run_writes_scripts_bash_accepts_and_submits_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("dry");
    taut()
        .args([
            "slurm",
            "--dry-run",
            "--tasks",
            "3",
            "--partition",
            "short",
            "--time",
            "0:30:00",
        ])
        .args(["--cpus-per-task", "2", "--sbatch-arg=--account=it's mine"])
        .arg(repo("studies/paper-fig3.toml"))
        .arg("--out")
        .arg(&out)
        // No scheduler on PATH: a submission would fail.
        .env("PATH", "/nonexistent")
        .assert()
        .success();
    let dir = out.join("slurm");
    for s in ["array.sh", "merge.sh", "submit.sh"] {
        let p = dir.join(s);
        let o = Command::new("bash").arg("-n").arg(&p).output().unwrap();
        assert!(
            o.status.success(),
            "bash -n {s}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    let array = std::fs::read_to_string(dir.join("array.sh")).unwrap();
    for line in [
        "#SBATCH --array=1-3",
        "#SBATCH --partition=short",
        "#SBATCH --time=0:30:00",
        "#SBATCH --cpus-per-task=2",
        "--shard \"$SLURM_ARRAY_TASK_ID/3\" --resume",
    ] {
        assert!(array.contains(line), "array.sh lacks `{line}`:\n{array}");
    }
    let submit = std::fs::read_to_string(dir.join("submit.sh")).unwrap();
    assert!(submit.contains(r"'--account=it'\''s mine'"), "{submit}");
    assert!(
        submit.contains("\"--dependency=afterok:$array\""),
        "{submit}"
    );
    let job: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("job.json")).unwrap()).unwrap();
    assert_eq!(job["submissions"], serde_json::json!([]));
    assert_eq!(job["tasks"], 3);
    // A second `taut slurm` into the same folder points to --status/--resume.
    let o = taut()
        .args(["slurm", "--dry-run", "--tasks", "3"])
        .arg(repo("studies/paper-fig3.toml"))
        .arg("--out")
        .arg(&out)
        .assert()
        .failure()
        .get_output()
        .clone();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("already holds a cluster run") && err.contains("--resume"),
        "{err}"
    );
    // Without sbatch, --status still reads the shard directories.
    let o = taut()
        .args(["slurm", "--status"])
        .arg(&out)
        .env("PATH", "/nonexistent")
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let missing = text
        .lines()
        .filter(|l| l.trim_start().starts_with("shard") && l.contains(" missing "))
        .count();
    assert_eq!(missing, 3, "{text}");
}

#[test]
fn bad_requests_are_refused_with_a_reason() {
    let tmp = tempfile::tempdir().unwrap();
    let fig3 = repo("studies/paper-fig3.toml");
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec!["--tasks".into(), "100000".into()],
            "the study has only",
        ),
        (
            vec!["--tasks".into(), "2".into(), "--time".into(), "1 h".into()],
            "must be one word",
        ),
    ];
    for (args, want) in cases {
        let o = taut()
            .args(["slurm", "--dry-run"])
            .arg(&fig3)
            .arg("--out")
            .arg(tmp.path().join("x"))
            .args(&args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains(want), "{args:?}: {err}");
    }
    let spaced = tmp.path().join("with space");
    let o = taut()
        .args(["slurm", "--dry-run", "--tasks", "2"])
        .arg(&fig3)
        .arg("--out")
        .arg(&spaced)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("white space"), "{err}");
    let busy = tmp.path().join("busy");
    write_file(
        &std::fs::create_dir_all(&busy)
            .map(|_| busy.clone())
            .unwrap(),
        "notes.txt",
        "mine",
    );
    let o = taut()
        .args(["slurm", "--dry-run", "--tasks", "2"])
        .arg(&fig3)
        .arg("--out")
        .arg(&busy)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("notes.txt"), "{err}");
    let o = taut()
        .args(["slurm", "--status"])
        .arg(tmp.path())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("not a cluster run"),
        "{err}"
    );
}

/// `--shard slurm` maps the array variables to K/N: outside SLURM a clear
/// error; inside an array task (its variables set) the same shard as K/N.
#[test]
fn shard_slurm_reads_the_array_task_or_says_why_not() {
    let tmp = tempfile::tempdir().unwrap();
    let study = repo("studies/plant1-workspace.toml");
    let mut cmd = taut();
    for (k, _) in std::env::vars() {
        if k.starts_with("SLURM_") {
            cmd.env_remove(k);
        }
    }
    let o = cmd
        .arg("run")
        .arg(&study)
        .arg("--out")
        .arg(tmp.path().join("a"))
        .args(["--shard", "slurm"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("not inside a SLURM job") && err.contains("--shard K/N"),
        "{err}"
    );
    assert!(!tmp.path().join("a").exists(), "nothing may be written");

    let by_env = tmp.path().join("env");
    taut()
        .arg("run")
        .arg(&study)
        .arg("--out")
        .arg(&by_env)
        .args(["--shard", "slurm", "-q"])
        .env("SLURM_JOB_ID", "7")
        .env("SLURM_ARRAY_TASK_ID", "3")
        .env("SLURM_ARRAY_TASK_MIN", "1")
        .env("SLURM_ARRAY_TASK_MAX", "4")
        .env("SLURM_ARRAY_TASK_COUNT", "4")
        .assert()
        .success();
    assert!(by_env.join("shard-3-of-4.json").is_file());
    let by_hand = tmp.path().join("hand");
    taut()
        .arg("run")
        .arg(&study)
        .arg("--out")
        .arg(&by_hand)
        .args(["--shard", "3/4", "-q"])
        .assert()
        .success();
    for f in ["worst_case.npy", "alpha.npy"] {
        assert_eq!(
            std::fs::read(by_env.join(f)).unwrap(),
            std::fs::read(by_hand.join(f)).unwrap(),
            "{f}"
        );
    }
}

/// A scheduler that records submissions and reports the states it is told.
#[derive(Default)]
struct FakeScheduler {
    submitted: std::cell::RefCell<Vec<(Vec<String>, PathBuf)>>,
    cancelled: std::cell::RefCell<Vec<String>>,
    states: std::collections::HashMap<String, Vec<taut::cluster::scheduler::TaskState>>,
}

impl taut::cluster::Scheduler for FakeScheduler {
    fn submit(
        &self,
        args: &[String],
        script: &Path,
    ) -> Result<String, taut::cluster::ClusterError> {
        let mut s = self.submitted.borrow_mut();
        s.push((args.to_vec(), script.to_path_buf()));
        Ok((100 + s.len()).to_string())
    }
    fn tasks(
        &self,
        id: &str,
    ) -> Result<Option<Vec<taut::cluster::scheduler::TaskState>>, taut::cluster::ClusterError> {
        Ok(self.states.get(id).cloned())
    }
    fn cancel(&self, id: &str) -> Result<(), taut::cluster::ClusterError> {
        self.cancelled.borrow_mut().push(id.to_string());
        Ok(())
    }
}

/// The bookkeeping without a cluster: a shard is done by its journal, not
/// by the scheduler's word, and --resume resubmits exactly the shards that
/// are not, with the merge after them and after the ones still running.
#[test]
fn shard_state_comes_from_the_journal_and_resume_resubmits_only_the_rest() {
    use taut::cluster::{self, scheduler::TaskState, MergeState, ShardState};
    let tmp = tempfile::tempdir().unwrap();
    let study_path = repo("studies/plant1-workspace.toml");
    let study = taut::study::Study::load(&study_path).unwrap();
    let out = tmp.path().join("run");
    let fake = FakeScheduler::default();
    let mut job = cluster::prepare(
        &study_path,
        &study,
        &out,
        4,
        cluster::SlurmOptions {
            backend: "cpu".into(),
            ..Default::default()
        },
        Path::new("/usr/local/bin/taut"),
    )
    .unwrap();
    let sub = cluster::submit(&mut job, &fake).unwrap();
    assert_eq!(sub.array_job.as_deref(), Some("101"));
    assert_eq!(sub.merge_job.as_deref(), Some("102"));
    {
        let s = fake.submitted.borrow();
        assert_eq!(s[0].0, ["--array=1-4"]);
        assert_eq!(s[1].0, ["--dependency=afterok:101"]);
    }
    // Shard 1 finished, shard 2 half (a chunk recorded), 3 never started, 4 running.
    let lay = cluster::Layout::new(&job.out);
    let cpu = taut::engine::cpu::CpuBackend { threads: 1 };
    let run = |k: u64| taut::run::RunOptions {
        out: lay.shard(k),
        shard: Some((k, 4)),
        resume: true,
        quiet: true,
        max_points: u64::MAX,
        threads: Some(1),
    };
    taut::run::run_study(&study, &cpu, &run(1)).unwrap();
    taut::run::run_study(&study, &cpu, &run(2)).unwrap();
    // Shard 2 loses all but its first chunk's record: the journal is cut.
    let j = lay.shard(2).join("journal.bin");
    let bytes = std::fs::read(&j).unwrap();
    std::fs::write(&j, &bytes[..bytes.len() / 3]).unwrap();
    let states = |v: &[(u64, &str)]| {
        v.iter()
            .map(|(k, s)| TaskState {
                index: Some(*k),
                state: s.to_string(),
            })
            .collect::<Vec<_>>()
    };
    let mut fake = FakeScheduler::default();
    fake.states.insert(
        "101".into(),
        states(&[
            (1, "COMPLETED"),
            (2, "COMPLETED"),
            (3, "CANCELLED"),
            (4, "RUNNING"),
        ]),
    );
    fake.states.insert(
        "102".into(),
        vec![TaskState {
            index: None,
            state: "PENDING".into(),
        }],
    );
    let st = cluster::status(&job.out, &fake).unwrap();
    let got: Vec<_> = st.shards.iter().map(|s| s.state).collect();
    assert_eq!(
        got,
        [
            ShardState::Done,
            ShardState::Failed,
            ShardState::Failed,
            ShardState::Running
        ],
        "{}",
        st.render()
    );
    assert!(st.shards[1].chunks_done < st.shards[1].chunks);
    assert_eq!(st.merge, MergeState::Failed, "its afterok can never be met");
    // Shard 3 was cancelled before it started: failed too; both are resubmitted.
    let r = cluster::resume(&job.out, &fake, Path::new("/opt/taut"), false).unwrap();
    let cluster::Resumed::Submitted {
        shards,
        also_after,
        cancelled_merge,
        ..
    } = r
    else {
        panic!("expected a resubmission, got {r:?}")
    };
    assert_eq!(shards, [2, 3]);
    assert_eq!(also_after, ["101_4"]);
    assert_eq!(cancelled_merge.as_deref(), Some("102"));
    assert_eq!(*fake.cancelled.borrow(), ["102"]);
    let s = fake.submitted.borrow();
    assert_eq!(s[0].0, ["--array=2-3"]);
    assert_eq!(s[1].0, ["--dependency=afterok:101:101_4"]);
    let array = std::fs::read_to_string(lay.array_script()).unwrap();
    assert!(
        array.contains("exec /opt/taut run"),
        "the scripts run the current binary:\n{array}"
    );
    let job = cluster::load_job(&out).unwrap();
    assert_eq!(job.submissions.len(), 2);
    assert!(lay.submit_script(1).is_file());
}

/// A study file name holding a newline (and the `#SBATCH`/command lines an
/// attacker would put after it) is refused before anything is written: no
/// script, no folder. Before the guard, the name went unescaped into the
/// header comments of array.sh, merge.sh and submit.sh.
#[test]
fn a_study_name_with_a_newline_never_reaches_a_script() {
    let tmp = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(repo("studies/paper-fig3.toml")).unwrap();
    for name in [
        "fig3\n#SBATCH --wrap=touch pwned\n.toml",
        "fig3\rtouch pwned\r.toml",
        "fig3\u{2028}x.toml",
        "fig3\u{7}.toml",
    ] {
        let study = tmp.path().join(name);
        std::fs::write(&study, &text).unwrap();
        let out = tmp.path().join("out");
        let o = taut()
            .args(["slurm", "--dry-run", "--tasks", "2"])
            .arg(&study)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            !o.status.success() && err.contains("control character"),
            "{name:?}: {err}"
        );
        assert!(!out.exists(), "{name:?}: --out was created");
        std::fs::remove_file(&study).unwrap();
    }
}

/// Whatever a study path holds that the guard lets through (quotes, `$`,
/// back-ticks, `;`, spaces, `#`, non-ASCII), the generated scripts keep it
/// in its token: `bash -n` parses them, every `#SBATCH` line comes before
/// the first command, and running array.sh with a stand-in `taut` passes
/// the path as one exact argument.
#[test]
fn hostile_paths_stay_in_their_token() {
    use taut::cluster::script::{array_script, merge_script, submit_script, Job};
    let tmp = tempfile::tempdir().unwrap();
    let argv = tmp.path().join("argv");
    let fake = write_file(
        tmp.path(),
        "fake-taut",
        &format!(
            "#!/bin/sh\nfor a in \"$@\"; do printf '%s\\0' \"$a\"; done > {}\n",
            argv.display()
        ),
    );
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&fake, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
    for name in [
        "a'b\"c$(touch x)`id`;d e#f.toml",
        "$HOME/*.toml",
        "\\'\\\\.toml",
        "ünï cødé.toml",
        "--help",
    ] {
        let job = Job {
            study: tmp.path().join(name),
            out: tmp.path().join("out"),
            tasks: 2,
            chunks: 4,
            taut: fake.clone(),
            options: taut::cluster::SlurmOptions {
                backend: "cpu".into(),
                sbatch_args: vec!["--comment=x'; touch y".into()],
                ..Default::default()
            },
            submissions: Vec::new(),
        };
        let scripts = [
            array_script(&job).unwrap(),
            merge_script(&job).unwrap(),
            submit_script(&job, &[1, 2], &[]).unwrap(),
        ];
        for s in &scripts {
            let f = write_file(tmp.path(), "s.sh", s);
            let o = Command::new("bash").arg("-n").arg(&f).output().unwrap();
            assert!(o.status.success(), "{name:?}: bash -n: {s}");
            // sbatch reads #SBATCH lines up to the first command.
            let first_command = s
                .lines()
                .position(|l| !l.starts_with('#') && !l.trim().is_empty())
                .unwrap();
            let lines: Vec<&str> = s.lines().collect();
            let last_directive = lines.iter().rposition(|l| l.starts_with("#SBATCH"));
            assert!(
                last_directive.is_none_or(|d| d < first_command),
                "{name:?}: {s}"
            );
        }
        let f = write_file(tmp.path(), "array.sh", &scripts[0]);
        let o = Command::new("bash")
            .arg(&f)
            .env("SLURM_ARRAY_TASK_ID", "1")
            .current_dir(tmp.path())
            .output()
            .unwrap();
        assert!(o.status.success(), "{name:?}: {o:?}");
        let args = std::fs::read(&argv).unwrap();
        let args: Vec<&[u8]> = args.split(|&b| b == 0).collect();
        assert_eq!(args[0], b"run");
        assert_eq!(
            args[1],
            tmp.path().join(name).to_str().unwrap().as_bytes(),
            "{name:?}"
        );
        assert!(!tmp.path().join("x").exists() && !tmp.path().join("y").exists());
    }
}

/// The job-record check refuses a control character in every field a script
/// carries (a `job.json` edited by hand included); the comment writer
/// escapes what it is given.
#[test]
fn every_script_field_is_checked() {
    use taut::cluster::script::{array_script, check_job, Job};
    let ok = Job {
        study: "/s/a.toml".into(),
        out: "/o".into(),
        tasks: 1,
        chunks: 1,
        taut: "/bin/taut".into(),
        options: taut::cluster::SlurmOptions {
            backend: "auto".into(),
            ..Default::default()
        },
        submissions: Vec::new(),
    };
    assert!(check_job(&ok).is_ok());
    type Edit = Box<dyn Fn(&mut Job)>;
    let bad: Vec<Edit> = vec![
        Box::new(|j| j.study = "/s/a\nb.toml".into()),
        Box::new(|j| j.out = "/o\nx".into()),
        Box::new(|j| j.taut = "/bin/ta\rut".into()),
        Box::new(|j| j.options.partition = Some("p\nq".into())),
        Box::new(|j| j.options.time = Some("1:00\u{2029}".into())),
        Box::new(|j| j.options.sbatch_args = vec!["--account=a\nb".into()]),
        Box::new(|j| j.options.backend = "cpu\necho".into()),
    ];
    for (i, f) in bad.iter().enumerate() {
        let mut j = ok.clone();
        f(&mut j);
        assert!(check_job(&j).is_err(), "case {i}");
        assert!(array_script(&j).is_err(), "case {i}");
    }
}
