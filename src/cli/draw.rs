//! `taut draw`: a network at a configuration, tendons coloured by tension.

use super::args::{parse_q, parse_q_spatial, parse_tau, parse_tau_spatial};
use anyhow::Result;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args, Debug)]
pub struct DrawArgs {
    /// A built-in plant name or a network TOML file.
    pub network: String,
    /// Bar angles, comma-separated (absolute angles; `60deg`, `1.05rad`, bare = rad);
    /// for a 3-D network as `taut eval --q` (`home`, `twist:<angle>` or its coordinates).
    #[arg(long, allow_hyphen_values = true)]
    pub q: String,
    /// Generalized forces τ (N·m; `zero` for a 3-D network): colour the tendons by their S∞-optimal tensions.
    #[arg(long, allow_hyphen_values = true)]
    pub tau: Option<String>,
    /// Yield force of every tendon (N); default: the network's own.
    #[arg(long)]
    pub fy: Option<f64>,
    /// Output .svg or .png.
    #[arg(long)]
    pub out: PathBuf,
    #[arg(long, default_value_t = 900)]
    pub width: u32,
    #[arg(long, default_value_t = 720)]
    pub height: u32,
}

impl DrawArgs {
    pub fn run(self) -> Result<ExitCode> {
        let mut net = crate::model::file::resolve_any(&self.network, None)?;
        if let Some(fy) = self.fy {
            crate::numeric::positive("--fy", fy)?;
            net.set_uniform_yield(fy);
        }
        crate::plot::check_size(self.width, self.height).map_err(anyhow::Error::msg)?;
        let size = (self.width, self.height);
        let d = match &net {
            crate::model::AnyNetwork::Planar(net) => {
                let q = parse_q(&self.q, net)?;
                let tau = self.tau.as_deref().map(|t| parse_tau(t, net)).transpose()?;
                crate::plot::draw::draw_network(net, &q, tau.as_deref(), &self.out, size)?
            }
            crate::model::AnyNetwork::Spatial(net) => {
                let q = parse_q_spatial(&self.q, net)?;
                let tau = self
                    .tau
                    .as_deref()
                    .map(|t| parse_tau_spatial(t, net))
                    .transpose()?;
                crate::plot::draw3d::draw_spatial(net, &q, tau.as_deref(), &self.out, size)?
            }
            crate::model::AnyNetwork::Bodies(b) => anyhow::bail!(
                "`{}` is a multibody network (a CASPR model); taut draw draws planar and 3-D bar networks only",
                b.name
            ),
        };
        let what = match &d.evaluation {
            None => String::new(),
            Some(Ok(e)) => format!(
                "; S∞ = {:.2} %, t∞ = [{}] N",
                100.0 * e.s_inf,
                e.t_inf
                    .iter()
                    .map(|t| format!("{t:.3}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            Some(Err(why)) => format!("; infeasible: {why}"),
        };
        println!(
            "wrote {} ({}×{} px){what}",
            d.file.display(),
            self.width,
            self.height
        );
        Ok(ExitCode::SUCCESS)
    }
}
