//! Networks written back as network TOML (what `taut draw --toml`, the
//! explorer's export and `taut.Network.to_toml` give), reading back to
//! the same network.

use super::*;

/// Writes a network back as TOML in the file shape above (for `taut plants --toml`).
/// Names are written by [`toml_string`] (Rust's `{:?}` escapes some
/// characters in a form TOML does not read, e.g. `\u{301}`).
pub fn to_toml(net: &Network) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let fy = net
        .tendons
        .first()
        .map(|t| t.yield_force)
        .unwrap_or(DEFAULT_YIELD);
    let _ = writeln!(s, "name = {}\nyield = {fy:?}\n", toml_string(&net.name));
    for c in &net.chains {
        let _ = writeln!(
            s,
            "[[chains]]\nname = {}\nbase = [{:?}, {:?}]",
            toml_string(&c.name),
            c.base[0],
            c.base[1]
        );
        if c.layer != 0 {
            let _ = writeln!(s, "layer = {}", c.layer);
        }
        for b in &c.bars {
            let _ = writeln!(
                s,
                "[[chains.bars]]\nname = {}\nlength = {:?}\ncom = {:?}\nmass = {:?}\ninertia = {:?}",
                toml_string(&b.name), b.length, b.com, b.mass, b.inertia
            );
        }
        s.push('\n');
    }
    for nd in &net.nodes {
        let _ = writeln!(s, "[[nodes]]\nname = {}", toml_string(&nd.name));
        match &nd.at {
            NodeAt::Base { x, y } => {
                let _ = writeln!(s, "base = [{x:?}, {y:?}]");
            }
            NodeAt::Bar {
                chain,
                bar,
                along,
                across,
            } => {
                let _ = writeln!(
                    s,
                    "bar = {}",
                    toml_string(&net.chains[*chain].bars[*bar].name)
                );
                let _ = match along {
                    Along::Metres(v) => writeln!(s, "along = {v:?}"),
                    Along::Fraction(f) => writeln!(s, "along_fraction = {f:?}"),
                };
                let _ = writeln!(s, "across = {across:?}");
            }
        }
        s.push('\n');
    }
    for t in &net.tendons {
        let _ = writeln!(s, "[[tendons]]\nname = {}", toml_string(&t.name));
        match &t.kind {
            TendonKind::Straight { from, to } => {
                let _ = writeln!(
                    s,
                    "from = {}\nto = {}",
                    toml_string(&net.nodes[*from].name),
                    toml_string(&net.nodes[*to].name)
                );
            }
            TendonKind::Pulley { chain, radii } => {
                let r: Vec<String> = radii.iter().map(|r| format!("{r:?}")).collect();
                let _ = writeln!(
                    s,
                    "chain = {}\nradii = [{}]",
                    toml_string(&net.chains[*chain].name),
                    r.join(", ")
                );
            }
        }
        if t.layer != 0 {
            let _ = writeln!(s, "layer = {}", t.layer);
        }
        let _ = writeln!(s, "yield = {:?}\n", t.yield_force);
    }
    s
}

/// Writes a network of either kind as TOML ([`to_toml`], [`spatial_to_toml`]).
pub fn any_to_toml(net: &AnyNetwork) -> Result<String, ModelError> {
    match net {
        AnyNetwork::Planar(n) => Ok(to_toml(n)),
        AnyNetwork::Spatial(n) => spatial_to_toml(n),
        AnyNetwork::Bodies(n) => crate::model::bodies_file::to_toml(n)
            .map_err(|e| ModelError::Bodies(format!("`{}`: {e}", n.name))),
    }
}

/// Writes a 3-D network as TOML: bars by their ends in the home pose (an
/// error when the network has none), base nodes, nodes on bars, tendons.
pub fn spatial_to_toml(net: &SpatialNetwork) -> Result<String, ModelError> {
    use std::fmt::Write;
    let home = net
        .home
        .as_ref()
        .ok_or_else(|| ModelError::NoHomePose(net.name.clone()))?;
    let ends = net.bar_endpoints(home);
    let fy = net
        .tendons
        .first()
        .map(|t| t.yield_force)
        .unwrap_or(DEFAULT_YIELD);
    let mut s = String::new();
    let _ = writeln!(s, "name = {}\nyield = {fy:?}\n", toml_string(&net.name));
    let p = |v: glam::DVec3| format!("[{:?}, {:?}, {:?}]", v.x, v.y, v.z);
    for (b, e) in net.bars.iter().zip(&ends) {
        let mount = match b.mount {
            Mount::Pinned { .. } => "pinned",
            Mount::Free => "free",
        };
        let _ = writeln!(
            s,
            "[[bars]]\nname = {}\nmount = {mount:?}\nends = [{}, {}]\nlength = {:?}\ncom = {:?}\nmass = {:?}\ninertia = {:?}\n",
            toml_string(&b.name),
            p(e[0]),
            p(e[1]),
            b.length,
            b.com,
            b.mass,
            b.inertia
        );
    }
    for nd in &net.nodes {
        let _ = writeln!(s, "[[nodes]]\nname = {}", toml_string(&nd.name));
        let _ = match nd.at {
            SpatialNodeAt::Base(v) => writeln!(s, "base = {}", p(glam::DVec3::from_array(v))),
            SpatialNodeAt::Bar { bar, along } => {
                let _ = writeln!(s, "bar = {}", toml_string(&net.bars[bar].name));
                match along {
                    Along::Metres(v) => writeln!(s, "along = {v:?}"),
                    Along::Fraction(f) => writeln!(s, "along_fraction = {f:?}"),
                }
            }
        };
        s.push('\n');
    }
    for t in &net.tendons {
        let _ = writeln!(
            s,
            "[[tendons]]\nname = {}\nfrom = {}\nto = {}\nyield = {:?}\n",
            toml_string(&t.name),
            toml_string(&net.nodes[t.from].name),
            toml_string(&net.nodes[t.to].name),
            t.yield_force
        );
    }
    Ok(s)
}
