//! 3-D networks from their file shape: bars, nodes, tendons.

use super::read_planar::{no_bar, straight_ends};
use super::*;

/// The 3-D side of [`parse_any`]: `[[bars]]` with their home-pose ends,
/// nodes on the base (`[x, y, z]`) or on a bar's axis, straight tendons.
pub(super) fn spatial_network(
    file: NetworkFile,
    ctx: &Ctx,
    default_name: &str,
    default_yield: f64,
) -> Result<SpatialNetwork, NetworkError> {
    let mut unique = Unique::default();
    let mut bars = Vec::new();
    let mut home = Vec::new();
    for (bi, b) in file.bars.iter().enumerate() {
        unique.check(ctx, "bar", &b.name)?;
        bars.push(spatial_bar(ctx, bi, b, &mut home)?);
    }
    let nodes = spatial_nodes(&file.nodes, &bars, ctx, &mut unique)?;
    let tendons = spatial_tendons(&file, &nodes, ctx, &mut unique, default_yield)?;
    let net = SpatialNetwork {
        name: network_name(file.name, default_name),
        bars,
        nodes,
        tendons,
        home: Some(home),
    };
    net.validate()
        .map_err(|m| ctx.invalid(None, m.to_string()))?;
    Ok(net)
}

/// 3-D bar `bi` from its home-pose ends; appends its home coordinates
/// (`θ, φ` for a pinned bar, its centre of mass and `θ, φ` for a free one)
/// to `home`.
fn spatial_bar(
    ctx: &Ctx,
    bi: usize,
    b: &Bar3File,
    home: &mut Vec<f64>,
) -> Result<SpatialBar, NetworkError> {
    let [e0, e1] = *b.ends.get_ref();
    if !e0.iter().chain(&e1).all(|v| v.is_finite()) {
        return Err(ctx.invalid(ctx.at(&b.ends), format!("bars[{bi}].ends: must be finite")));
    }
    let d = [e1[0] - e0[0], e1[1] - e0[1], e1[2] - e0[2]];
    let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    if !(len > 0.0) {
        return Err(ctx.invalid(
            ctx.at(&b.ends),
            format!("bars[{bi}].ends: the two ends of `{}` coincide", b.name),
        ));
    }
    let length = match b.length {
        Some(l) if (l - len).abs() > 1e-6 * len => {
            return Err(ctx.invalid(
                ctx.at(&b.ends),
                format!("bars[{bi}].length = {l} but its ends are {len} apart"),
            ))
        }
        Some(l) => l,
        None => len,
    };
    let (com, mass, inertia) = inertials(length, b.com, b.mass, b.inertia);
    let (theta, phi) =
        crate::model::spatial::angles(glam::DVec3::from_array(e0), glam::DVec3::from_array(e1));
    let mount = match b.mount.get_ref().as_str() {
        "pinned" => {
            home.extend([theta, phi]);
            Mount::Pinned { pivot: e0 }
        }
        "free" => {
            let c: Vec<f64> = (0..3).map(|k| e0[k] + com * d[k] / len).collect();
            home.extend([c[0], c[1], c[2], theta, phi]);
            Mount::Free
        }
        other => {
            return Err(ctx.invalid(
                ctx.at(&b.mount),
                format!("bars[{bi}].mount: `{other}` is not `pinned` or `free`"),
            ))
        }
    };
    Ok(SpatialBar {
        name: b.name.clone(),
        mount,
        length,
        com,
        mass,
        inertia,
    })
}

/// The 3-D nodes, in file order.
fn spatial_nodes(
    files: &[NodeFile],
    bars: &[SpatialBar],
    ctx: &Ctx,
    unique: &mut Unique,
) -> Result<Vec<SpatialNode>, NetworkError> {
    let mut nodes = Vec::new();
    for (i, nd) in files.iter().enumerate() {
        unique.check(ctx, "node", &nd.name)?;
        nodes.push(SpatialNode {
            name: nd.name.clone(),
            at: spatial_node_at(ctx, i, nd, bars)?,
        });
    }
    Ok(nodes)
}

/// Where 3-D node `i` sits: on the base or on the axis of one of `bars`.
fn spatial_node_at(
    ctx: &Ctx,
    i: usize,
    nd: &NodeFile,
    bars: &[SpatialBar],
) -> Result<SpatialNodeAt, NetworkError> {
    if nd.across.is_some() {
        return Err(ctx.invalid(
            None,
            format!(
                "nodes[{i}] (`{}`): 3-D nodes sit on a bar's axis; `across` is planar only",
                nd.name
            ),
        ));
    }
    match (&nd.base, &nd.bar) {
        (Some(p), None) => {
            let v = p.get_ref();
            if v.len() != 3 {
                return Err(ctx.invalid(
                    ctx.at(p),
                    format!(
                        "nodes[{i}].base: a 3-D node has [x, y, z], got {} numbers",
                        v.len()
                    ),
                ));
            }
            if nd.along.is_some() || nd.along_fraction.is_some() {
                return Err(ctx.invalid(
                    ctx.at(p),
                    format!(
                        "nodes[{i}] (`{}`): `along` belongs to nodes on a bar, not base nodes",
                        nd.name
                    ),
                ));
            }
            Ok(SpatialNodeAt::Base([v[0], v[1], v[2]]))
        }
        (None, Some(bar)) => {
            let b = bars
                .iter()
                .position(|b| b.name == *bar.get_ref())
                .ok_or_else(|| no_bar(ctx, i, bar, bars.iter().map(|b| b.name.as_str())))?;
            Ok(SpatialNodeAt::Bar {
                bar: b,
                along: along_of(ctx, i, nd, bar)?,
            })
        }
        _ => Err(ctx.invalid(
            None,
            format!(
                "nodes[{i}] (`{}`): give exactly one of `base = [x, y, z]` or `bar = \"NAME\"`",
                nd.name
            ),
        )),
    }
}

/// The 3-D tendons (straight only), in file order.
fn spatial_tendons(
    file: &NetworkFile,
    nodes: &[SpatialNode],
    ctx: &Ctx,
    unique: &mut Unique,
    default_yield: f64,
) -> Result<Vec<SpatialTendon>, NetworkError> {
    let names: Vec<&str> = nodes.iter().map(|n| n.name.as_str()).collect();
    let mut tendons = Vec::new();
    for (i, t) in file.tendons.iter().enumerate() {
        unique.check(ctx, "tendon", &t.name)?;
        if let Some(l) = &t.layer {
            return Err(ctx.invalid(
                ctx.at(l),
                format!("tendons[{i}] (`{}`): `layer` is for planar networks; 3-D interference is decided by distances", t.name),
            ));
        }
        let (Some(a), Some(b), None, None) = (&t.from, &t.to, &t.chain, &t.radii) else {
            return Err(ctx.invalid(
                None,
                format!("tendons[{i}] (`{}`): a 3-D tendon is straight, `from` and `to` (pulley routings are planar)", t.name),
            ));
        };
        let (from, to) = straight_ends(ctx, &names, i, a, b)?;
        tendons.push(SpatialTendon {
            name: t.name.clone(),
            from,
            to,
            yield_force: ctx.tendon_yield(i, t, default_yield)?,
        });
    }
    Ok(tendons)
}
