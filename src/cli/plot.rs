//! `taut plot` (figures from a result directory) and `taut draw` (a network
//! at a configuration).

use super::args::numbers;
use crate::plot::{Fix, Operand, PlotKind, PlotRequest, ResultSet};
use anyhow::{bail, Result};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args, Debug)]
pub struct PlotArgs {
    /// A result directory written by `taut run` (or `taut merge`).
    pub dir: PathBuf,
    /// heatmap, difference (A − B), ratio (A / B), line, or bounds (S∞, S₂ and the §4 bound along --x).
    #[arg(long, default_value = "heatmap", value_parser = PlotKind::parse)]
    pub kind: PlotKind,
    /// Field(s) to plot, comma-separated; each may carry its own selections:
    /// `s_inf@network=single-link-pulley`. Default: the first field.
    #[arg(long, value_delimiter = ',')]
    pub metric: Vec<String>,
    /// The second operand of difference/ratio, e.g. `s_inf` or `s_inf@network=NAME`.
    #[arg(long)]
    pub vs: Option<String>,
    /// Axis along x (default: the first axis with several values).
    #[arg(long)]
    pub x: Option<String>,
    /// Axis along y (maps only; default: the next such axis).
    #[arg(long)]
    pub y: Option<String>,
    /// Hold an axis: AXIS=VALUE (nearest grid value, axis unit), AXIS=#INDEX,
    /// or network=NAME. Repeat for several axes. Unfixed axes sit at their middle index.
    #[arg(long)]
    pub fix: Vec<String>,
    /// Level curves, comma-separated, in display units (percent for saturations;
    /// default 20,60,100 for them). `--levels ''` draws none.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub levels: Option<Vec<String>>,
    /// Colour (or value) range LO,HI in display units.
    #[arg(long, allow_hyphen_values = true)]
    pub range: Option<String>,
    /// Figure title (default: the study's).
    #[arg(long)]
    pub title: Option<String>,
    /// What the values are, for the colour bar or value axis (default: the
    /// metric's symbol and unit, e.g. `S∞ (%)`).
    #[arg(long)]
    pub label: Option<String>,
    /// Output .png or .svg (default DIR/plot-KIND.png).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Width in pixels (default 600 per panel column).
    #[arg(long)]
    pub width: Option<u32>,
    /// Height in pixels.
    #[arg(long)]
    pub height: Option<u32>,
}

impl PlotArgs {
    pub fn request(&self) -> Result<PlotRequest> {
        let metrics = self
            .metric
            .iter()
            .map(|m| Operand::parse(m).map_err(anyhow::Error::msg))
            .collect::<Result<Vec<_>>>()?;
        let vs = self
            .vs
            .as_deref()
            .map(Operand::parse)
            .transpose()
            .map_err(anyhow::Error::msg)?;
        let fix = self
            .fix
            .iter()
            .map(|f| Fix::parse(f).map_err(|e| anyhow::anyhow!("--fix {e}")))
            .collect::<Result<Vec<_>>>()?;
        let levels = self
            .levels
            .as_ref()
            .map(|l| numbers("--levels", l))
            .transpose()?;
        let range = match &self.range {
            None => None,
            Some(r) => {
                let v = numbers(
                    "--range",
                    &r.split(',').map(String::from).collect::<Vec<_>>(),
                )?;
                if v.len() != 2 {
                    bail!("--range takes LO,HI, got `{r}`");
                }
                Some([v[0], v[1]])
            }
        };
        let file = self
            .out
            .clone()
            .unwrap_or_else(|| self.dir.join(format!("plot-{}.png", self.kind.name())));
        Ok(PlotRequest {
            kind: self.kind,
            metrics,
            vs,
            panels: Vec::new(),
            x: self.x.clone(),
            y: self.y.clone(),
            fix,
            levels,
            range,
            title: self.title.clone(),
            value_label: self.label.clone(),
            width: self.width,
            height: self.height,
            file,
        })
    }

    pub fn run(self) -> Result<ExitCode> {
        let req = self.request()?;
        let rs = ResultSet::open(&self.dir)?;
        let r = crate::plot::render(&rs, &req)?;
        println!("{}", r.describe());
        Ok(ExitCode::SUCCESS)
    }
}
