//! `taut eval`: one configuration and torque — `S∞`, `S₂`, both tension
//! vectors, the margin.

use super::args::{parse_q, parse_q_spatial, parse_tau, parse_tau_spatial};
use crate::saturation::{self, Infeasible};
use anyhow::Result;
use std::process::ExitCode;

#[derive(clap::Args, Debug)]
pub struct EvalArgs {
    /// A built-in plant name, a network TOML file, or a CASPR model (the
    /// folder holding NAME_bodies.xml and NAME_cables.xml, or the bodies file).
    pub network: String,
    /// Bar angles, comma-separated (absolute angles; `60deg`, `1.05rad`, bare = rad).
    /// For a 3-D network: its coordinates (2 angles per pinned bar; x, y, z in
    /// metres and 2 angles per free bar), or `home` (its home pose), or
    /// `twist:<angle>` (the home pose with every free bar turned about the
    /// world z axis: plant2's upper stage). For a CASPR model: its joint
    /// coordinates (angles, lengths in m), or `initial` (its q_initial).
    #[arg(long, allow_hyphen_values = true)]
    pub q: String,
    /// Generalized forces τ, comma-separated (N·m; N for a free bar's x, y, z),
    /// or `zero`; for a CASPR model also `gravity` (what holds the pose).
    #[arg(long, allow_hyphen_values = true)]
    pub tau: String,
    /// A CASPR model's cable set (its id; default: the cables file's default).
    #[arg(long)]
    pub cable_set: Option<String>,
    /// Yield force of every tendon (N; a cable's f_max); default: the network's own.
    #[arg(long)]
    pub fy: Option<f64>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: EvalArgs) -> Result<ExitCode> {
    let (net, _) =
        crate::model::file::resolve_network(&args.network, None, args.cable_set.as_deref())?;
    let mut net = match net {
        crate::model::AnyNetwork::Planar(n) => n,
        crate::model::AnyNetwork::Spatial(n) => return eval_spatial(args, n),
        crate::model::AnyNetwork::Bodies(n) => return eval_bodies(args, n),
    };
    if let Some(fy) = args.fy {
        crate::numeric::positive("--fy", fy)?;
        net.set_uniform_yield(fy);
    }
    let q = parse_q(&args.q, &net)?;
    let tau = parse_tau(&args.tau, &net)?;
    let fy = net.yields();
    if args.json {
        let v = saturation::report::eval_json(&net.clone().into(), &q, &tau);
        println!("{}", serde_json::to_string_pretty(&v)?);
        return Ok(ExitCode::SUCCESS);
    }
    let g = net.coupling(&q).map_err(Infeasible::from);
    let outcome = g.clone().and_then(|g| saturation::evaluate(&g, &fy, &tau));
    let rows: Option<Vec<Vec<f64>>> = g.as_ref().ok().map(|g| {
        (0..g.nrows())
            .map(|i| g.row(i).iter().copied().collect())
            .collect()
    });
    println!("network {}  (n={}, m={})", net.name, net.n(), net.m());
    if let Some(rows) = &rows {
        println!("G =");
        for r in rows {
            let cells: Vec<String> = r.iter().map(|v| format!("{v:>10.6}")).collect();
            println!("  [{}]", cells.join(" "));
        }
    }
    match outcome {
        Ok(e) => {
            println!("rank G      {}", e.rank);
            print_evaluation(&e);
        }
        Err(why) => println!("infeasible  {why}"),
    }
    Ok(ExitCode::SUCCESS)
}

/// The saturation lines of `taut eval` (planar and 3-D).
fn print_evaluation(e: &saturation::Evaluation) {
    let fmt = |t: &[f64]| {
        t.iter()
            .map(|v| format!("{v:.4}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    println!("S∞          {:.6}  ({:.2} %)", e.s_inf, 100.0 * e.s_inf);
    println!("S₂          {:.6}  ({:.2} %)", e.s_ls, 100.0 * e.s_ls);
    println!("t∞ (N)      [{}]", fmt(&e.t_inf));
    println!("t₂ (N)      [{}]", fmt(&e.t_ls));
    println!("margin μ    {:.4} N", e.margin);
    println!(
        "feasible    {}",
        if e.feasible {
            "yes (S∞ < 1: every tendon can stay taut and below yield)"
        } else {
            "no (S∞ ≥ 1: some tendon slackens or yields)"
        }
    );
}

/// `taut eval` for a 3-D network: rank and nullspace of `G`, the solver
/// used, `S∞`, `S₂` and both tension vectors.
/// `taut eval` of a multibody network (a CASPR model): cable force ranges
/// `[f_min, f_max]` (MATH.md §1.1).
fn eval_bodies(args: EvalArgs, mut net: crate::model::bodies::BodyNetwork) -> Result<ExitCode> {
    if let Some(fy) = args.fy {
        crate::numeric::positive("--fy", fy)?;
        net.set_uniform_yield(fy);
        net.validate()?;
    }
    let q = crate::cli::args::parse_q_bodies(&args.q, &net)?;
    let tau = crate::cli::args::parse_tau_bodies(&args.tau, &net, &q)?;
    let any: crate::model::AnyNetwork = net.clone().into();
    if args.json {
        let v = saturation::report::eval_json(&any, &q, &tau);
        println!("{}", serde_json::to_string_pretty(&v)?);
        return Ok(ExitCode::SUCCESS);
    }
    let (lo, hi) = (net.force_min(), net.yields());
    let g = net.coupling(&q).map_err(Infeasible::from);
    let dec = g.as_ref().ok().map(saturation::Decomposition::new);
    let outcome = g
        .clone()
        .and_then(|g| saturation::evaluate_range(&g, &lo, &hi, &tau));
    println!(
        "network {}  (multibody, n={}, m={}, {} links; {})",
        net.name,
        net.n(),
        net.m(),
        net.model.links().len(),
        net.source.display()
    );
    println!("coordinates {}", net.coordinate_names().join(", "));
    if let Some(d) = &dec {
        println!("rank G      {}", d.rank);
        println!(
            "S∞ solver   {}",
            saturation::report::method_name(saturation::choose_method(net.m(), d.rank))
        );
    }
    match outcome {
        Ok(e) => print_evaluation(&e),
        Err(why) => println!("infeasible  {why}"),
    }
    Ok(ExitCode::SUCCESS)
}

fn eval_spatial(
    args: EvalArgs,
    mut net: crate::model::spatial::SpatialNetwork,
) -> Result<ExitCode> {
    if let Some(fy) = args.fy {
        crate::numeric::positive("--fy", fy)?;
        net.set_uniform_yield(fy);
    }
    let n = net.n();
    let q = parse_q_spatial(&args.q, &net)?;
    let tau = parse_tau_spatial(&args.tau, &net)?;
    if args.json {
        let v = saturation::report::eval_json(&net.clone().into(), &q, &tau);
        println!("{}", serde_json::to_string_pretty(&v)?);
        return Ok(ExitCode::SUCCESS);
    }
    let fy = net.yields();
    let g = net.coupling(&q).map_err(Infeasible::from);
    let dec = g.as_ref().ok().map(saturation::Decomposition::new);
    let method = dec
        .as_ref()
        .map(|d| saturation::choose_method(net.m(), d.rank));
    let outcome = g.clone().and_then(|g| saturation::evaluate(&g, &fy, &tau));
    let method_name = saturation::report::method_name;
    println!(
        "network {}  (3-D, n={n}, m={}, {} bars)",
        net.name,
        net.m(),
        net.bars.len()
    );
    if let (Some(d), Some(m)) = (&dec, method) {
        println!("rank G      {}", d.rank);
        println!("null(G)     dimension k = {}", d.null.ncols());
        println!("S∞ solver   {}", method_name(m));
    }
    match outcome {
        Ok(e) => {
            print_evaluation(&e);
        }
        Err(why) => println!("infeasible  {why}"),
    }
    Ok(ExitCode::SUCCESS)
}
