//! `taut import caspr DIR --out NAME.toml`: a CASPR model as taut network
//! TOML (`model::bodies_file`), which every command then reads like any
//! network file.

use anyhow::{Context, Result};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Subcommand, Debug)]
pub enum ImportCommand {
    /// A CASPR model (the folder holding NAME_bodies.xml and
    /// NAME_cables.xml, or the bodies file), one cable set of it.
    Caspr(CasprArgs),
}

#[derive(clap::Args, Debug)]
pub struct CasprArgs {
    /// The model folder or its NAME_bodies.xml.
    pub model: PathBuf,
    /// The cable set (its id; default: the cables file's default).
    #[arg(long)]
    pub cable_set: Option<String>,
    /// The network TOML file to write (not overwritten unless --force).
    #[arg(long)]
    pub out: PathBuf,
    /// Overwrite --out if it exists.
    #[arg(long)]
    pub force: bool,
}

pub fn run(cmd: ImportCommand) -> Result<ExitCode> {
    let ImportCommand::Caspr(a) = cmd;
    let net = crate::model::bodies::BodyNetwork::load(&a.model, a.cable_set.as_deref())?;
    let text = crate::model::bodies_file::to_toml(&net).map_err(anyhow::Error::msg)?;
    if a.out.exists() && !a.force {
        anyhow::bail!("{} exists (pass --force to overwrite it)", a.out.display());
    }
    crate::util::write_atomic(&a.out, text.as_bytes())
        .with_context(|| format!("writing {}", a.out.display()))?;
    println!(
        "wrote {}: `{}`, {} links, {} coordinates, {} cables (set `{}`)",
        a.out.display(),
        net.name,
        net.model.links().len(),
        net.n(),
        net.m(),
        net.model.cable_set.id
    );
    Ok(ExitCode::SUCCESS)
}
