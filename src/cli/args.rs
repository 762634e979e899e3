//! Argument parsers shared by the subcommands: configurations, torques,
//! number lists, shards.

use crate::model::units::{parse_quantity, Kind};
use crate::model::Network;
use anyhow::{bail, Result};

/// The entries of a comma-separated list, each parsed as a value of the
/// kind of its position (`kinds(k)`), with `n` entries expected:
/// `--q 30deg,0.1m` for an angle and a length coordinate. A unit that does
/// not fit the entry's kind is refused with the entry named.
fn quantities(
    option: &str,
    s: &str,
    n: usize,
    what: &str,
    name: &str,
    kinds: impl Fn(usize) -> Kind,
) -> Result<Vec<f64>> {
    let parts: Vec<&str> = s.split(',').filter(|p| !p.trim().is_empty()).collect();
    if parts.len() != n {
        bail!(
            "{option} has {} entries, network `{name}` has {n} {what}",
            parts.len()
        );
    }
    parts
        .iter()
        .enumerate()
        .map(|(k, p)| {
            parse_quantity(p, kinds(k)).map_err(|e| anyhow::anyhow!("{option} entry {k}: {e}"))
        })
        .collect()
}

/// Parses `--q` for a network with `n` coordinates (bar angles: `60deg`,
/// `1.05rad`, or radians).
pub fn parse_q(s: &str, net: &Network) -> Result<Vec<f64>> {
    quantities("--q", s, net.n(), "bar angles", &net.name, |_| Kind::Angle)
}

pub fn parse_tau(s: &str, net: &Network) -> Result<Vec<f64>> {
    quantities(
        "--tau",
        s,
        net.n(),
        "generalized forces (torques, Nm)",
        &net.name,
        |_| Kind::Torque,
    )
}

/// Parses `--q` for a multibody network: `initial` (the model's
/// `q_initial`) or one entry per joint coordinate (angles in rad or with
/// `deg`, lengths in m).
pub fn parse_q_bodies(s: &str, net: &crate::model::bodies::BodyNetwork) -> Result<Vec<f64>> {
    if s.trim() == "initial" {
        return Ok(net.model.q_initial());
    }
    quantities("--q", s, net.n(), "joint coordinates", &net.name, |k| {
        net.coordinate_kind(k)
    })
    .map_err(|e| anyhow::anyhow!("{e} (or pass `initial`)"))
}

/// Parses `--tau` for a multibody network: `zero`, `gravity` (what holds
/// the pose against gravity) or one generalized force per coordinate.
pub fn parse_tau_bodies(
    s: &str,
    net: &crate::model::bodies::BodyNetwork,
    q: &[f64],
) -> Result<Vec<f64>> {
    match s.trim() {
        "zero" => return Ok(vec![0.0; net.n()]),
        "gravity" => return Ok(net.gravity_torque(q)),
        _ => {}
    }
    quantities(
        "--tau",
        s,
        net.n(),
        "generalized forces (or pass `zero` or `gravity`)",
        &net.name,
        |k| net.coordinate_kind(k).conjugate_force(),
    )
}

/// Parses `--q` for a 3-D network: `home` (its home pose), `twist:<angle>`
/// (the home pose with every free bar turned about the world z axis, as
/// the study binding `turn_z.BAR` does: plant2's upper stage), or its `n`
/// coordinates, each in a unit of its kind (angles in deg or rad, a free
/// bar's x, y, z in m).
pub fn parse_q_spatial(s: &str, net: &crate::model::spatial::SpatialNetwork) -> Result<Vec<f64>> {
    let q = match net.pose(s) {
        Some(q) => q.map_err(|e| anyhow::anyhow!("--q: {e}"))?,
        None => quantities("--q", s, net.n(), "coordinates", &net.name, |k| {
            net.coordinate_kind(k)
        })
        .map_err(|e| anyhow::anyhow!("{e} (or pass `home`)"))?,
    };
    net.check_q(&q)
        .map_err(|e| anyhow::anyhow!("--q: {e} (or pass `home`)"))?;
    Ok(q)
}

/// Parses `--tau` for a 3-D network: `zero` or its `n` generalized forces
/// (torques in Nm for angle coordinates, forces in N for lengths).
pub fn parse_tau_spatial(s: &str, net: &crate::model::spatial::SpatialNetwork) -> Result<Vec<f64>> {
    if s.trim() == "zero" {
        return Ok(vec![0.0; net.n()]);
    }
    quantities(
        "--tau",
        s,
        net.n(),
        "generalized forces (or pass `zero`)",
        &net.name,
        |k| net.coordinate_kind(k).conjugate_force(),
    )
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

/// `--backend`: the command line's name for each
/// [`BackendChoice`](crate::engine::select::BackendChoice) (the library
/// crates have no clap).
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum BackendArg {
    /// A hardware GPU when wgpu finds one (and the study fits the kernel), else the CPU.
    Auto,
    /// wgpu compute shaders in f32, software renderers (lavapipe) included; an error when no adapter exists.
    Gpu,
    /// f64 on all cores (rayon): the reference.
    Cpu,
}

impl From<BackendArg> for crate::engine::select::BackendChoice {
    fn from(a: BackendArg) -> Self {
        use crate::engine::select::BackendChoice;
        match a {
            BackendArg::Auto => BackendChoice::Auto,
            BackendArg::Gpu => BackendChoice::Gpu,
            BackendArg::Cpu => BackendChoice::Cpu,
        }
    }
}
