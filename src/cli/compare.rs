//! `taut compare A B`: two networks on the same grid. The grid is
//! a study made from the command line (`networks = [A, B]` and two axes), run
//! by the engine into `--out`; the command draws both `S∞` maps side by side
//! and their difference `S∞(A) − S∞(B)`, and prints which network sustains
//! more torque where, and by how much (`summary.csv` holds the same table).

use crate::model::AnyNetwork;
use crate::run::{run_study, RunOptions};
use crate::study::file::{AxisFile, BindFile, NumberOrText, StudyFile, TorqueBoxFile};
use crate::study::Study;
use anyhow::{bail, Context, Result};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args, Debug)]
pub struct CompareArgs {
    /// First network: a built-in name or a network TOML file.
    pub a: String,
    /// Second network.
    pub b: String,
    /// First grid axis: `BIND=LO..HI:STEPS`, e.g. `q.0=30deg..150deg:121`.
    #[arg(long, allow_hyphen_values = true)]
    pub x: String,
    /// Second grid axis, e.g. `tau.0=-40..40:161`.
    #[arg(long, allow_hyphen_values = true)]
    pub y: String,
    /// Configuration for coordinates no axis binds (comma-separated angles).
    #[arg(long, allow_hyphen_values = true)]
    pub q: Option<String>,
    /// Torque for components no axis binds (N·m, comma-separated).
    #[arg(long, allow_hyphen_values = true)]
    pub tau: Option<String>,
    /// Yield force of every tendon (N).
    #[arg(long, default_value_t = 100.0)]
    pub fy: f64,
    /// Half-width of a torque box around each point (N·m, one per coordinate):
    /// adds `α*`, the sustainable scale of that box, to the comparison.
    #[arg(long, allow_hyphen_values = true)]
    pub r#box: Option<String>,
    #[arg(long)]
    pub out: PathBuf,
    #[arg(long, value_enum, default_value = "cpu")]
    pub backend: super::args::BackendArg,
}

/// `BIND=LO..HI:STEPS` as a study axis; bare ends are in the SI unit of
/// what `q.K` or `tau.K` is in `net` (so figures label the axis `rad`,
/// `m`, `Nm` or `N`), a parameter's in none.
fn axis_file(name: &str, spec: &str, net: &AnyNetwork) -> Result<AxisFile> {
    let bad = || {
        anyhow::anyhow!(
            "--{name} `{spec}`: write BIND=LO..HI:STEPS, e.g. q.0=30deg..150deg:121 or tau.0=-40..40:161"
        )
    };
    let (bind, rest) = spec.split_once('=').ok_or_else(bad)?;
    let (range, steps) = rest.rsplit_once(':').ok_or_else(bad)?;
    let (lo, hi) = range.split_once("..").ok_or_else(bad)?;
    let steps: i64 = steps.trim().parse().map_err(|_| bad())?;
    // The ends' unit suffix (`30deg`, `-40Nm`, `0.1m`) becomes the axis's
    // unit, which the study checks against what the binding drives; bare
    // numbers are in internal units (rad, m, N, N·m).
    let (lo, lo_unit) = crate::model::units::split_unit(lo);
    let (hi, hi_unit) = crate::model::units::split_unit(hi);
    let si = || {
        let index = |p: &str| bind.trim().strip_prefix(p)?.parse::<usize>().ok();
        match (index("q."), index("tau.")) {
            (Some(k), _) if k < net.n() => net.coordinate_kind(k).si(),
            (_, Some(k)) if k < net.n() => net.force_kind(k).si(),
            _ => "",
        }
    };
    let unit = match (lo_unit, hi_unit) {
        (None, None) => si(),
        (Some((u, _)), None) | (None, Some((u, _))) => u,
        (Some((a, _)), Some((b, _))) if a == b => a,
        (Some((a, _)), Some((b, _))) => {
            bail!("--{name} `{spec}`: the ends are in different units ({a}, {b})")
        }
    };
    let num = |s: &str| -> Result<f64> {
        s.parse::<f64>()
            .map_err(|_| anyhow::anyhow!("--{name}: `{s}` is not a number"))
    };
    let bind = bind.trim().to_string();
    Ok(AxisFile {
        name: bind.clone(),
        bind: BindFile::One(bind),
        range: Some(vec![num(lo)?, num(hi)?]),
        steps: Some(steps),
        values: None,
        unit: Some(unit.to_string()),
        transform: None,
        label: None,
    })
}

/// A comma-separated list as study entries, each text with its unit (the
/// study reads each by the kind of what it sets: `60deg`, `0.1m`, `3Nm`).
fn entries(s: &str) -> Vec<NumberOrText> {
    s.split(',')
        .map(|v| NumberOrText::Text(v.trim().to_string()))
        .collect()
}

/// Per-network statistics of one metric over the grid.
struct Side {
    feasible: usize,
    mean: f64,
    max: f64,
    values: usize,
}

fn side(v: &[f64], feasible: impl Fn(f64) -> bool) -> Side {
    let vals: Vec<f64> = v.iter().copied().filter(|x| !x.is_nan()).collect();
    Side {
        feasible: v.iter().filter(|x| feasible(**x)).count(),
        mean: vals.iter().sum::<f64>() / vals.len().max(1) as f64,
        max: vals.iter().copied().fold(f64::NAN, f64::max),
        values: vals.len(),
    }
}

impl CompareArgs {
    pub fn run(self) -> Result<ExitCode> {
        crate::numeric::positive("--fy", self.fy)?;
        let na = crate::model::file::resolve_any(&self.a, None)?;
        let nb = crate::model::file::resolve_any(&self.b, None)?;
        let text = self.study_text(&na, &nb)?;
        let (na, nb) = (na.name(), nb.name());
        let study = Study::parse(&text, None)?;
        let rs = self.run_study(&study, &text)?;
        let (r1, r2) = self.draw_maps(&rs, &study, na, nb)?;
        let rows = self.summary_rows(&rs)?;
        let w = rows.iter().map(|r| r.0.chars().count()).max().unwrap_or(0);
        println!("{:w$}  {:>24}  {:>24}", "", na, nb);
        let mut csv = format!("quantity,{na},{nb}\n");
        for (k, a, b) in &rows {
            let pad = w - k.chars().count();
            println!("{k}{:pad$}  {a:>24}  {b:>24}", "");
            csv.push_str(&format!("{},{a},{b}\n", k.trim()));
        }
        crate::util::write_atomic(&self.out.join("summary.csv"), csv.as_bytes())?;
        println!(
            "wrote {}, {}, {}",
            r1.file.display(),
            r2.file.display(),
            self.out.join("summary.csv").display()
        );
        Ok(ExitCode::SUCCESS)
    }

    /// The study the comparison runs: both networks, the two axes, `S∞`
    /// (and `α*` with `--box`), as the typed study file (no text of the
    /// command line is formatted into TOML), and its text as `toml`
    /// writes it: what `Study::parse` reads and the result keeps.
    fn study_text(&self, net_a: &AnyNetwork, net_b: &AnyNetwork) -> Result<String> {
        let (a, b) = (net_a.name(), net_b.name());
        if a == b {
            bail!("both networks are called `{a}`; give one of them another `name`");
        }
        let mut metrics = vec!["s_inf".to_string()];
        if self.r#box.is_some() {
            metrics.push("alpha".into());
        }
        let torque_box = match &self.r#box {
            None => None,
            Some(b) => {
                let h: Vec<f64> = crate::util::parse_list(b, |s| {
                    s.trim()
                        .parse::<f64>()
                        .map_err(|_| format!("--box: `{s}` is not a number"))
                })
                .map_err(anyhow::Error::msg)?;
                Some(TorqueBoxFile {
                    lo: h.iter().map(|v| -v.abs()).collect(),
                    hi: h.iter().map(|v| v.abs()).collect(),
                })
            }
        };
        let file = StudyFile {
            title: Some(format!("{a} vs {b}")),
            network: None,
            networks: Some(vec![self.a.clone(), self.b.clone()]),
            cable_set: None,
            gravity: None,
            metrics,
            fields: None,
            yield_force: Some(self.fy),
            dtype: None,
            chunk_points: None,
            q: self.q.as_deref().map(entries),
            tau: self.tau.as_deref().map(entries),
            torque_box,
            axes: vec![
                axis_file("x", &self.x, net_a)?,
                axis_file("y", &self.y, net_a)?,
            ],
            reduce: Vec::new(),
            plot: Vec::new(),
            layouts: None,
            rank: None,
        };
        toml::to_string(&file).context("writing the comparison study")
    }

    /// Runs the comparison study into `--out` (the study text is kept
    /// beside the result, as `taut run` keeps its study file).
    fn run_study(&self, study: &Study, text: &str) -> Result<crate::plot::ResultSet> {
        let threads = rayon::current_num_threads();
        let backend = super::run::select_backend(self.backend.into(), study, threads, false)
            .map_err(|e| anyhow::anyhow!("--backend gpu: {e}"))?;
        let opts = RunOptions {
            out: self.out.clone(),
            shard: None,
            resume: false,
            quiet: true,
            max_points: crate::study::DEFAULT_MAX_POINTS,
            threads: Some(threads),
        };
        let s = run_study(study, backend.as_ref(), &opts)?;
        let m = s.manifest.context("the comparison run did not complete")?;
        crate::util::write_atomic(&self.out.join("study.toml"), text.as_bytes())
            .with_context(|| format!("writing {}", self.out.display()))?;
        Ok(crate::plot::ResultSet::with_manifest(&self.out, m))
    }

    /// Both `S∞` maps side by side, and their difference.
    fn draw_maps(
        &self,
        rs: &crate::plot::ResultSet,
        study: &Study,
        a: &str,
        b: &str,
    ) -> Result<(crate::plot::Rendered, crate::plot::Rendered)> {
        let (xn, yn) = (study.axes[1].name.clone(), study.axes[2].name.clone());
        let mut maps = crate::plot::PlotRequest::heatmap(&["s_inf"], self.out.join("maps.png"));
        maps.x = Some(xn.clone());
        maps.y = Some(yn.clone());
        maps.title = Some(format!("S∞: {a} | {b}"));
        let r1 = crate::plot::render(rs, &maps)?;
        let mut diff = crate::plot::PlotRequest::heatmap(&[], self.out.join("difference.png"));
        diff.kind = crate::plot::PlotKind::Difference;
        diff.metrics = vec![crate::plot::Operand::parse(&format!("s_inf@network={a}"))
            .map_err(anyhow::Error::msg)?];
        diff.vs = Some(
            crate::plot::Operand::parse(&format!("s_inf@network={b}"))
                .map_err(anyhow::Error::msg)?,
        );
        diff.x = Some(xn);
        diff.y = Some(yn);
        diff.title = Some(format!(
            "S∞({a}) − S∞({b}): < 0 where {a} is less saturated"
        ));
        let r2 = crate::plot::render(rs, &diff)?;
        Ok((r1, r2))
    }

    /// The summary table: per quantity, network A's and B's value.
    fn summary_rows(&self, rs: &crate::plot::ResultSet) -> Result<Vec<(String, String, String)>> {
        let s_inf = rs.field("s_inf")?;
        let half = s_inf.len() / 2;
        let (va, vb) = (&s_inf[..half], &s_inf[half..]);
        let (sa, sb) = (side(va, |v| v < 1.0), side(vb, |v| v < 1.0));
        let both = va
            .iter()
            .zip(vb)
            .filter(|(a, b)| !a.is_nan() && !b.is_nan());
        let (mut a_better, mut b_better, mut gain_a, mut gain_b) = (0usize, 0usize, 0.0, 0.0);
        let (mut max_a, mut max_b) = (0.0f64, 0.0f64);
        for (a, b) in both {
            if a < b {
                a_better += 1;
                gain_a += b - a;
                max_a = max_a.max(b - a);
            } else if b < a {
                b_better += 1;
                gain_b += a - b;
                max_b = max_b.max(a - b);
            }
        }
        let only_a = va
            .iter()
            .zip(vb)
            .filter(|(a, b)| **a < 1.0 && !(**b < 1.0))
            .count();
        let only_b = va
            .iter()
            .zip(vb)
            .filter(|(a, b)| **b < 1.0 && !(**a < 1.0))
            .count();
        let total = half;
        let pct = |k: usize| 100.0 * k as f64 / total.max(1) as f64;
        let mut rows = vec![
            ("points".to_string(), total.to_string(), total.to_string()),
            (
                "feasible (S∞ < 1)".into(),
                format!("{} ({:.1} %)", sa.feasible, pct(sa.feasible)),
                format!("{} ({:.1} %)", sb.feasible, pct(sb.feasible)),
            ),
            (
                "feasible only here".into(),
                format!("{only_a} ({:.1} %)", pct(only_a)),
                format!("{only_b} ({:.1} %)", pct(only_b)),
            ),
            (
                "infeasible (no value)".into(),
                (total - sa.values).to_string(),
                (total - sb.values).to_string(),
            ),
            (
                "mean S∞ (%)".into(),
                format!("{:.2}", 100.0 * sa.mean),
                format!("{:.2}", 100.0 * sb.mean),
            ),
            (
                "max S∞ (%)".into(),
                format!("{:.2}", 100.0 * sa.max),
                format!("{:.2}", 100.0 * sb.max),
            ),
            (
                "less saturated at".into(),
                format!("{a_better} ({:.1} %)", pct(a_better)),
                format!("{b_better} ({:.1} %)", pct(b_better)),
            ),
            (
                "  by mean / max ΔS∞ (%)".into(),
                format!(
                    "{:.2} / {:.2}",
                    100.0 * gain_a / a_better.max(1) as f64,
                    100.0 * max_a
                ),
                format!(
                    "{:.2} / {:.2}",
                    100.0 * gain_b / b_better.max(1) as f64,
                    100.0 * max_b
                ),
            ),
        ];
        if self.r#box.is_some() {
            let al = rs.field("alpha")?;
            let (aa, ab) = (&al[..half], &al[half..]);
            let (ta, tb) = (side(aa, |v| v >= 1.0), side(ab, |v| v >= 1.0));
            let (mut more_a, mut more_b) = (0usize, 0usize);
            let mut ratios = Vec::new();
            for (a, b) in aa.iter().zip(ab) {
                if a.is_nan() || b.is_nan() {
                    continue;
                }
                more_a += usize::from(a > b);
                more_b += usize::from(b > a);
                if *b > 0.0 && a.is_finite() && b.is_finite() {
                    ratios.push(a / b);
                }
            }
            ratios.sort_by(f64::total_cmp);
            let median = ratios.get(ratios.len() / 2).copied().unwrap_or(f64::NAN);
            rows.push((
                "sustains the whole box (α* ≥ 1)".into(),
                format!("{} ({:.1} %)", ta.feasible, pct(ta.feasible)),
                format!("{} ({:.1} %)", tb.feasible, pct(tb.feasible)),
            ));
            rows.push((
                "larger α* at".into(),
                format!("{more_a} ({:.1} %)", pct(more_a)),
                format!("{more_b} ({:.1} %)", pct(more_b)),
            ));
            rows.push((
                "median α*(A)/α*(B)".into(),
                format!("{median:.3}"),
                String::new(),
            ));
        }
        Ok(rows)
    }
}
