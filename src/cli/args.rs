//! Argument parsers shared by the subcommands: configurations, torques,
//! number lists, shards.

use crate::model::Network;
use anyhow::{bail, Result};

/// Parses `--q` for a network with `n` coordinates.
pub fn parse_q(s: &str, net: &Network) -> Result<Vec<f64>> {
    let q = crate::util::parse_list(s, crate::util::parse_angle).map_err(anyhow::Error::msg)?;
    if q.len() != net.n() {
        bail!(
            "--q has {} angles, network `{}` has {} bar angles",
            q.len(),
            net.name,
            net.n()
        );
    }
    Ok(q)
}

pub fn parse_tau(s: &str, net: &Network) -> Result<Vec<f64>> {
    parse_tau_n(s, net.n(), &net.name, false)
}

/// `--tau` for a network `name` with `n` generalized forces; `zero` (all
/// zeros) where `allow_zero`.
pub fn parse_tau_n(s: &str, n: usize, name: &str, allow_zero: bool) -> Result<Vec<f64>> {
    if allow_zero && s.trim() == "zero" {
        return Ok(vec![0.0; n]);
    }
    let tau = parse_numbers(s)?;
    if tau.len() != n {
        bail!(
            "--tau has {} entries, network `{name}` has {n} generalized forces{}",
            tau.len(),
            if allow_zero { " (or pass `zero`)" } else { "" }
        );
    }
    Ok(tau)
}

/// Parses `--q` for a 3-D network: `home` (its home pose), `twist:<angle>`
/// (the home pose with every free bar turned about the world z axis, as
/// the study binding `turn_z.BAR` does: plant2's upper stage), or its `n`
/// coordinates.
pub fn parse_q_spatial(s: &str, net: &crate::model::spatial::SpatialNetwork) -> Result<Vec<f64>> {
    let q = match net.pose(s) {
        Some(q) => q.map_err(|e| anyhow::anyhow!("--q: {e}"))?,
        None => crate::util::parse_list(s.trim(), crate::util::parse_angle)
            .map_err(anyhow::Error::msg)?,
    };
    net.check_q(&q)
        .map_err(|e| anyhow::anyhow!("--q: {e} (or pass `home`)"))?;
    Ok(q)
}

/// Parses `--tau` for a 3-D network: `zero` or its `n` generalized forces.
pub fn parse_tau_spatial(s: &str, net: &crate::model::spatial::SpatialNetwork) -> Result<Vec<f64>> {
    parse_tau_n(s, net.n(), &net.name, true)
}

/// A comma-separated list of finite numbers (a trailing `Nm` allowed).
pub fn parse_numbers(s: &str) -> Result<Vec<f64>> {
    crate::util::parse_list(s, |p| {
        let p = p.trim().trim_end_matches("Nm");
        let v = p
            .parse::<f64>()
            .map_err(|_| format!("`{p}` is not a number"))?;
        crate::numeric::signed("--tau entry", v).map_err(|e| e.to_string())
    })
    .map_err(anyhow::Error::msg)
}

pub fn numbers(what: &str, v: &[String]) -> Result<Vec<f64>> {
    v.iter()
        .map(|s| s.trim())
        .filter(|s| !s.is_empty())
        .map(|s| {
            s.trim_end_matches('%')
                .trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| anyhow::anyhow!("{what}: `{s}` is not a number"))
        })
        .collect()
}

/// `--shard K/N`, or `--shard slurm`: K and N from the SLURM array task
/// this process runs in (`cluster::shard_from_env`).
pub fn parse_shard(s: &str) -> Result<(u64, u64), String> {
    if s.trim() == "slurm" {
        return crate::cluster::shard_from_env(|v| std::env::var(v).ok())
            .map_err(|e| e.to_string());
    }
    let (k, n) = s
        .split_once('/')
        .ok_or_else(|| format!("`{s}`: write K/N, e.g. 2/8, or `slurm` in a SLURM array task"))?;
    let k: u64 = k
        .trim()
        .parse()
        .map_err(|_| format!("`{s}`: K is not a number"))?;
    let n: u64 = n
        .trim()
        .parse()
        .map_err(|_| format!("`{s}`: N is not a number"))?;
    if n == 0 || k == 0 || k > n {
        return Err(format!("`{s}`: need 1 ≤ K ≤ N"));
    }
    Ok((k, n))
}

/// The default output folder of a command run on `study`: `PREFIX-<study
/// file stem>` in the current folder.
pub fn default_out(prefix: &str, study: &std::path::Path) -> std::path::PathBuf {
    let stem = study
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    std::path::PathBuf::from(format!("{prefix}-{stem}"))
}
