//! Planar networks from their file shape: chains, nodes, tendons.

use super::*;

/// The planar side of [`parse_any`]: `[[chains]]` of bars, nodes on the
/// base (`[x, y]`) or on a bar, straight or pulley tendons.
pub(super) fn planar_network(
    file: NetworkFile,
    ctx: &Ctx,
    default_name: &str,
    default_yield: f64,
) -> Result<Network, NetworkError> {
    let mut unique = Unique::default();
    let chains = planar_chains(&file.chains, ctx, &mut unique)?;
    let nodes = planar_nodes(&file.nodes, &chains, ctx, &mut unique)?;
    let tendons = planar_tendons(&file, &chains, &nodes, ctx, &mut unique, default_yield)?;
    let net = Network {
        name: network_name(file.name, default_name),
        chains,
        nodes,
        tendons,
    };
    net.validate()
        .map_err(|m| ctx.invalid(None, m.to_string()))?;
    Ok(net)
}

/// The planar chains and their bars, in file order.
fn planar_chains(
    files: &[ChainFile],
    ctx: &Ctx,
    unique: &mut Unique,
) -> Result<Vec<Chain>, NetworkError> {
    let mut chains = Vec::new();
    for (ci, c) in files.iter().enumerate() {
        unique.check(ctx, "chain", &c.name)?;
        let mut bars = Vec::new();
        for (bi, b) in c.bars.iter().enumerate() {
            unique.check(ctx, "bar", &b.name)?;
            if !(b.length.is_finite() && b.length > 0.0) {
                return Err(ctx.invalid(
                    None,
                    format!(
                        "chains[{ci}].bars[{bi}].length: must be > 0, got {}",
                        b.length
                    ),
                ));
            }
            let (com, mass, inertia) = inertials(b.length, b.com, b.mass, b.inertia);
            bars.push(Bar {
                name: b.name.clone(),
                length: b.length,
                com,
                mass,
                inertia,
            });
        }
        chains.push(Chain {
            name: c.name.clone(),
            base: c.base,
            bars,
            layer: c.layer.unwrap_or(0),
        });
    }
    Ok(chains)
}

/// The planar nodes, in file order.
fn planar_nodes(
    files: &[NodeFile],
    chains: &[Chain],
    ctx: &Ctx,
    unique: &mut Unique,
) -> Result<Vec<Node>, NetworkError> {
    let mut nodes = Vec::new();
    for (i, nd) in files.iter().enumerate() {
        unique.check(ctx, "node", &nd.name)?;
        nodes.push(Node {
            name: nd.name.clone(),
            at: planar_node_at(ctx, i, nd, chains)?,
        });
    }
    Ok(nodes)
}

/// Where planar node `i` sits: on the base or on a bar of `chains`.
fn planar_node_at(
    ctx: &Ctx,
    i: usize,
    nd: &NodeFile,
    chains: &[Chain],
) -> Result<NodeAt, NetworkError> {
    match (&nd.base, &nd.bar) {
        (Some(p), None) => {
            if p.get_ref().len() != 2 {
                return Err(ctx.invalid(
                    ctx.at(p),
                    format!(
                        "nodes[{i}].base: a planar node has [x, y], got {} numbers",
                        p.get_ref().len()
                    ),
                ));
            }
            let p = p.get_ref();
            if nd.along.is_some() || nd.along_fraction.is_some() || nd.across.is_some() {
                return Err(ctx.invalid(
                    None,
                    format!("nodes[{i}] (`{}`): `along`/`across` belong to nodes on a bar, not base nodes", nd.name),
                ));
            }
            Ok(NodeAt::Base { x: p[0], y: p[1] })
        }
        (None, Some(bar)) => {
            let found = chains.iter().enumerate().find_map(|(ci, c)| {
                c.bars
                    .iter()
                    .position(|b| b.name == *bar.get_ref())
                    .map(|bi| (ci, bi))
            });
            let (chain, bi) = found.ok_or_else(|| {
                let names = chains
                    .iter()
                    .flat_map(|c| c.bars.iter().map(|b| b.name.as_str()));
                no_bar(ctx, i, bar, names)
            })?;
            let along = along_of(ctx, i, nd, bar)?;
            Ok(NodeAt::Bar {
                chain,
                bar: bi,
                along,
                across: nd.across.unwrap_or(0.0),
            })
        }
        _ => Err(ctx.invalid(
            None,
            format!(
                "nodes[{i}] (`{}`): give exactly one of `base = [x, y]` or `bar = \"NAME\"`",
                nd.name
            ),
        )),
    }
}

/// `nodes[i].bar` names no bar of `names`.
pub(super) fn no_bar<'a>(
    ctx: &Ctx,
    i: usize,
    bar: &Spanned<String>,
    names: impl Iterator<Item = &'a str>,
) -> NetworkError {
    let names: Vec<&str> = names.collect();
    ctx.invalid(
        ctx.at(bar),
        format!(
            "nodes[{i}].bar: no bar named `{}` (bars: {})",
            bar.get_ref(),
            names.join(", ")
        ),
    )
}

/// The node indices of straight tendon `i` from `a` to `b`, two distinct
/// nodes of `names`.
pub(super) fn straight_ends(
    ctx: &Ctx,
    names: &[&str],
    i: usize,
    a: &Spanned<String>,
    b: &Spanned<String>,
) -> Result<(usize, usize), NetworkError> {
    let from = ctx.node(names, "from", i, a)?;
    let to = ctx.node(names, "to", i, b)?;
    if from == to {
        return Err(ctx.invalid(
            ctx.at(b),
            format!(
                "tendons[{i}].to: same node as `from` (`{}`), a zero-length tendon",
                b.get_ref()
            ),
        ));
    }
    Ok((from, to))
}

/// The planar tendons, in file order.
fn planar_tendons(
    file: &NetworkFile,
    chains: &[Chain],
    nodes: &[Node],
    ctx: &Ctx,
    unique: &mut Unique,
    default_yield: f64,
) -> Result<Vec<Tendon>, NetworkError> {
    let names: Vec<&str> = nodes.iter().map(|n| n.name.as_str()).collect();
    let mut tendons = Vec::new();
    for (i, t) in file.tendons.iter().enumerate() {
        unique.check(ctx, "tendon", &t.name)?;
        let kind = planar_tendon_kind(ctx, i, t, chains, &names)?;
        let yield_force = ctx.tendon_yield(i, t, default_yield)?;
        tendons.push(Tendon {
            name: t.name.clone(),
            kind,
            yield_force,
            layer: t.layer.as_ref().map_or(0, |l| *l.get_ref()),
        });
    }
    Ok(tendons)
}

/// Planar tendon `i`: straight between two of the nodes `names`, or a
/// pulley routing along one of `chains`.
fn planar_tendon_kind(
    ctx: &Ctx,
    i: usize,
    t: &TendonFile,
    chains: &[Chain],
    names: &[&str],
) -> Result<TendonKind, NetworkError> {
    match (&t.from, &t.to, &t.chain, &t.radii) {
        (Some(a), Some(b), None, None) => {
            let (from, to) = straight_ends(ctx, names, i, a, b)?;
            Ok(TendonKind::Straight { from, to })
        }
        (None, None, Some(c), Some(radii)) => {
            let chain = chains
                .iter()
                .position(|ch| ch.name == *c.get_ref())
                .ok_or_else(|| {
                    ctx.invalid(
                        ctx.at(c),
                        format!("tendons[{i}].chain: no chain named `{}`", c.get_ref()),
                    )
                })?;
            if radii.len() != chains[chain].bars.len() {
                return Err(ctx.invalid(
                    ctx.at(c),
                    format!(
                        "tendons[{i}].radii: {} entries, chain `{}` has {} joints",
                        radii.len(),
                        c.get_ref(),
                        chains[chain].bars.len()
                    ),
                ));
            }
            Ok(TendonKind::Pulley {
                chain,
                radii: radii.clone(),
            })
        }
        _ => Err(ctx.invalid(
            None,
            format!(
                "tendons[{i}] (`{}`): a tendon is either straight (`from` and `to`) or a pulley (`chain` and `radii`)",
                t.name
            ),
        )),
    }
}
