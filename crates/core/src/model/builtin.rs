//! The built-in plants of the paper, built from code.
//!
//! Values the paper gives: link length `a = √3/2`, anchor half-spacing
//! `b = 1/2`, pulley radius `r = 1/10` (§4, Fig. 2). Choices the paper leaves
//! open, made here and listed by `taut plants`:
//! - every bar has mass 1 kg, centre of mass at mid-length, inertia `m a²/12`;
//! - every tendon yields at 100 N (a study or `--fy` overrides it);
//! - `two-link-pulley` (Fig. 1a): both links `a = √3/2`; tendons 1, 2 wrap the
//!   joint-0 pulley (`±r`), tendons 3, 4 wrap the joint-0 idler and the joint-1
//!   pulley with the same radius and sense (`±r` at both joints), so in absolute
//!   angles they act on bar 1 alone: `G = r[[1, −1, 0, 0], [0, 0, 1, −1]]`
//!   (this gives the symmetry `t₂ = f_y − t₁`, `t₄ = f_y − t₃` of Fig. 7);
//! - `plant1` (Fig. 5): two 2-bar arms with bars of 0.5 m, pivots `p_o1 = (0, 0)`
//!   and `p_o3 = (1, 0)`; nodes `p1..p4` at the bar tips; tendons
//!   1: `p_o1–p3`, 2: `p_o3–p1`, 3: `p1–p3`, 4: `p2–p3`, 5: `p1–p4`, 6: `p2–p4`,
//!   which is the only assignment that gives the zero pattern printed in §8.

use super::{Along, Bar, Chain, Network, Node, NodeAt, Tendon, TendonKind};

pub const A: f64 = 0.866_025_403_784_438_6; // √3/2
pub const B: f64 = 0.5;
pub const R: f64 = 0.1;
pub const FY: f64 = 100.0;

/// The built-in names with one line each, for `taut plants`.
pub const PLANTS: &[(&str, &str)] = &[
    ("single-link-pulley", "Fig. 2 system 1: one link, two pulley tendons, G₁ = r[1 −1] (n=1, m=2)"),
    (
        "single-link-tensegrity",
        "Fig. 2 system 2: one link, anchors at ±b on the base line, both tendons to the tip (n=1, m=2)",
    ),
    ("two-link-pulley", "Fig. 1a: two links, four pulley tendons (n=2, m=4)"),
    ("plant1", "Fig. 5: two 2-bar arms joined by six straight tendons (n=4, m=6)"),
];

pub fn names() -> Vec<&'static str> {
    PLANTS.iter().map(|(n, _)| *n).collect()
}

pub fn by_name(name: &str) -> Option<Network> {
    match name {
        "single-link-pulley" => Some(single_link_pulley(A, R, FY)),
        "single-link-tensegrity" => Some(single_link_tensegrity(A, B, FY)),
        "two-link-pulley" => Some(two_link_pulley(A, A, R, FY)),
        "plant1" => Some(plant1(0.5, 1.0, FY)),
        _ => None,
    }
}

fn bar(name: &str, length: f64) -> Bar {
    Bar {
        name: name.into(),
        length,
        com: length / 2.0,
        mass: 1.0,
        inertia: length * length / 12.0,
    }
}

fn tip(name: &str, chain: usize, bar: usize) -> Node {
    Node {
        name: name.into(),
        at: NodeAt::Bar {
            chain,
            bar,
            along: Along::Fraction(1.0),
            across: 0.0,
        },
    }
}

fn anchor(name: &str, x: f64, y: f64) -> Node {
    Node {
        name: name.into(),
        at: NodeAt::Base { x, y },
    }
}

fn straight(name: &str, from: usize, to: usize, fy: f64) -> Tendon {
    Tendon {
        name: name.into(),
        kind: TendonKind::Straight { from, to },
        yield_force: fy,
        layer: 0,
    }
}

fn pulley(name: &str, chain: usize, radii: &[f64], fy: f64) -> Tendon {
    Tendon {
        name: name.into(),
        kind: TendonKind::Pulley {
            chain,
            radii: radii.to_vec(),
        },
        yield_force: fy,
        layer: 0,
    }
}

/// Fig. 2 system 1: `G₁ = r[1 −1]`.
pub fn single_link_pulley(a: f64, r: f64, fy: f64) -> Network {
    Network {
        name: "single-link-pulley".into(),
        chains: vec![Chain {
            name: "arm".into(),
            base: [0.0, 0.0],
            bars: vec![bar("link", a)],
            layer: 0,
        }],
        nodes: vec![],
        tendons: vec![pulley("t1", 0, &[r], fy), pulley("t2", 0, &[-r], fy)],
    }
}

/// Fig. 2 system 2: anchors `left = (−b, 0)`, `right = (b, 0)`, both tendons to the tip.
pub fn single_link_tensegrity(a: f64, b: f64, fy: f64) -> Network {
    Network {
        name: "single-link-tensegrity".into(),
        chains: vec![Chain {
            name: "arm".into(),
            base: [0.0, 0.0],
            bars: vec![bar("link", a)],
            layer: 0,
        }],
        nodes: vec![
            anchor("left", -b, 0.0),
            anchor("right", b, 0.0),
            tip("tip", 0, 0),
        ],
        tendons: vec![straight("t1", 0, 2, fy), straight("t2", 1, 2, fy)],
    }
}

/// Fig. 1a: two links, four pulley tendons (see the module docs for the routing).
pub fn two_link_pulley(a1: f64, a2: f64, r: f64, fy: f64) -> Network {
    Network {
        name: "two-link-pulley".into(),
        chains: vec![Chain {
            name: "arm".into(),
            base: [0.0, 0.0],
            bars: vec![bar("link1", a1), bar("link2", a2)],
            layer: 0,
        }],
        nodes: vec![],
        tendons: vec![
            pulley("t1", 0, &[r, 0.0], fy),
            pulley("t2", 0, &[-r, 0.0], fy),
            pulley("t3", 0, &[r, r], fy),
            pulley("t4", 0, &[-r, -r], fy),
        ],
    }
}

/// Fig. 5: two 2-bar arms `a` long per bar, pivots `spacing` apart.
pub fn plant1(a: f64, spacing: f64, fy: f64) -> Network {
    Network {
        name: "plant1".into(),
        chains: vec![
            Chain {
                name: "left".into(),
                base: [0.0, 0.0],
                bars: vec![bar("bar1", a), bar("bar2", a)],
                layer: 0,
            },
            Chain {
                name: "right".into(),
                base: [spacing, 0.0],
                bars: vec![bar("bar3", a), bar("bar4", a)],
                layer: 0,
            },
        ],
        nodes: vec![
            anchor("po1", 0.0, 0.0),
            anchor("po3", spacing, 0.0),
            tip("p1", 0, 0),
            tip("p2", 0, 1),
            tip("p3", 1, 0),
            tip("p4", 1, 1),
        ],
        tendons: vec![
            straight("t1", 0, 4, fy),
            straight("t2", 1, 2, fy),
            straight("t3", 2, 4, fy),
            straight("t4", 3, 4, fy),
            straight("t5", 2, 5, fy),
            straight("t6", 3, 5, fy),
        ],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtins_validate() {
        for n in names() {
            let net = by_name(n).unwrap();
            net.validate().unwrap();
            assert_eq!(net.name, n);
        }
    }
}
