//! `--shard slurm`: a task's shard `K/N` from the variables SLURM sets in
//! every task of a job array, so a hand-written batch script needs no
//! arithmetic.

use super::ClusterError;

/// The shard of this process from SLURM's array variables, read through
/// `var` (`std::env::var(..).ok()` in the binary):
/// `K = SLURM_ARRAY_TASK_ID − SLURM_ARRAY_TASK_MIN + 1`,
/// `N = SLURM_ARRAY_TASK_COUNT`. The array must be contiguous with step 1
/// (`--array=0-9` or `1-10`): for `--array=1,5,9` the index does not say
/// which of N shards a task is, and the message says to give `--shard K/N`.
pub fn shard_from_env(var: impl Fn(&str) -> Option<String>) -> Result<(u64, u64), ClusterError> {
    let get = |name: &str| -> Result<Option<u64>, ClusterError> {
        match var(name) {
            None => Ok(None),
            Some(v) => v
                .trim()
                .parse()
                .map(Some)
                .map_err(|_| ClusterError::NotAnArrayTask {
                    why: format!("{name}={v:?} is not a task index"),
                }),
        }
    };
    let Some(id) = get("SLURM_ARRAY_TASK_ID")? else {
        let why = if var("SLURM_JOB_ID").is_some() {
            "this SLURM job is not an array task (SLURM_ARRAY_TASK_ID is not set); submit it with `sbatch --array=1-N`, or give --shard K/N"
        } else {
            "not inside a SLURM job (SLURM_ARRAY_TASK_ID is not set); it works only in a task of `sbatch --array=…`: elsewhere give --shard K/N"
        };
        return Err(ClusterError::NotAnArrayTask { why: why.into() });
    };
    let missing = |name: &str| ClusterError::NotAnArrayTask {
        why: format!("SLURM_ARRAY_TASK_ID is set but {name} is not"),
    };
    let min = get("SLURM_ARRAY_TASK_MIN")?.ok_or_else(|| missing("SLURM_ARRAY_TASK_MIN"))?;
    let count = get("SLURM_ARRAY_TASK_COUNT")?.ok_or_else(|| missing("SLURM_ARRAY_TASK_COUNT"))?;
    let step = get("SLURM_ARRAY_TASK_STEP")?.unwrap_or(1);
    let max = get("SLURM_ARRAY_TASK_MAX")?.unwrap_or(min + count.saturating_sub(1));
    if count == 0 || id < min || id > max {
        return Err(ClusterError::NotAnArrayTask {
            why: format!("task {id} lies outside the array {min}-{max} of {count} tasks"),
        });
    }
    if step != 1 || max - min + 1 != count {
        return Err(ClusterError::NotAnArrayTask {
            why: format!(
                "the array ({count} tasks between {min} and {max}, step {step}) is not contiguous, so task {id} does not tell which shard it is; give --shard K/N"
            ),
        });
    }
    Ok((id - min + 1, count))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env<'a>(vars: &'a [(&'a str, &'a str)]) -> impl Fn(&str) -> Option<String> + 'a {
        move |k| {
            vars.iter()
                .find(|(n, _)| *n == k)
                .map(|(_, v)| v.to_string())
        }
    }

    #[test]
    fn maps_zero_and_one_based_arrays_to_one_based_shards() {
        let zero = [
            ("SLURM_ARRAY_TASK_ID", "0"),
            ("SLURM_ARRAY_TASK_MIN", "0"),
            ("SLURM_ARRAY_TASK_MAX", "7"),
            ("SLURM_ARRAY_TASK_COUNT", "8"),
        ];
        assert_eq!(shard_from_env(env(&zero)).unwrap(), (1, 8));
        let one = [
            ("SLURM_ARRAY_TASK_ID", "4"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_MAX", "4"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ];
        assert_eq!(shard_from_env(env(&one)).unwrap(), (4, 4));
    }

    #[test]
    fn refuses_outside_slurm_and_sparse_arrays() {
        let e = shard_from_env(env(&[])).unwrap_err().to_string();
        assert!(
            e.contains("not inside a SLURM job") && e.contains("--shard K/N"),
            "{e}"
        );
        let job = [("SLURM_JOB_ID", "12")];
        let e = shard_from_env(env(&job)).unwrap_err().to_string();
        assert!(e.contains("not an array task"), "{e}");
        let sparse = [
            ("SLURM_ARRAY_TASK_ID", "5"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_MAX", "9"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
        ];
        let e = shard_from_env(env(&sparse)).unwrap_err().to_string();
        assert!(e.contains("not contiguous"), "{e}");
        let bad = [
            ("SLURM_ARRAY_TASK_ID", "x"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
        ];
        let e = shard_from_env(env(&bad)).unwrap_err().to_string();
        assert!(e.contains("SLURM_ARRAY_TASK_ID=\"x\""), "{e}");
    }
}
