//! Plant 2 of the paper (§8, Fig. 6), a two-stage three-bar tensegrity
//! tower, its proportions and its home and twisted configurations.

use super::{angles, Mount, SpatialBar, SpatialNetwork, SpatialNode, SpatialNodeAt, SpatialTendon};
use crate::model::Along;
use glam::DVec3;

/// Plant 2 (Fig. 6): a two-stage, three-bar tensegrity tower.
///
/// The paper draws the bars and names the nodes but lists no tendons; this is
/// the network taut uses, the classic Snelson-type tower of two twisted
/// three-bar prisms stacked with overlap and joined by saddle tendons:
///
/// - **bars**: stage 1, `bar_i1` (i = 1..3), pinned at `p_i11` on the ground
///   circle of radius `R = 0.3` m at azimuth `120°(i−1)`, upper end `p_i12`;
///   stage 2, `bar_i2`, free, from `p_i21` to `p_i22`. Every bar is 1 m long,
///   1 kg, centre of mass at mid-length, `I = m a²/12`. `n = 3·2 + 3·5 = 21`.
/// - **home configuration** ([`plant2_home`]): each stage is a twisted prism
///   (a bar rises from azimuth `ϑ` to `ϑ + 160°` at radius `R`), stage 2's
///   lower ends 55° past stage 1's upper ends in azimuth and 0.2 of a stage
///   height below them. These proportions were picked by a grid search
///   (the ignored test `search_prestressable_plant2`) so that the home
///   configuration is prestressable: `S∞(τ = 0) ≈ 0.67 < 1`, i.e. a self-stress
///   keeps every tendon taut and below yield (with the first guess, twist 150°
///   and offset 60°, only the stage-1 tendons could carry prestress: `S∞(0) = 1`).
/// - **tendons** (m = 24, indices mod 3, `u_i = p_i12`, `l_i = p_i21`, `w_i = p_i22`,
///   `g_i` the ground node at the pin `p_i11`):
///   `vert1_i`: `g_i – u_{i−1}` (stage-1 verticals, the prism's sides);
///   `ring1_i`: `u_i – u_{i+1}` (stage-1 upper triangle);
///   `saddle_i_a`: `u_i – l_i`, `saddle_i_b`: `u_i – l_{i−1}` (the saddle hexagon
///   where the stages overlap);
///   `diag_i`: `l_i – g_{i−1}` (stage-2 lower ends to the ground);
///   `vert2_i`: `l_i – w_{i−1}` (stage-2 verticals);
///   `link_i`: `u_i – w_{i+1}` (stage-1 upper ends to stage-2 upper ends);
///   `top_i`: `w_i – w_{i+1}` (the top triangle).
///   The ground triangle joins fixed nodes only and drops out of `G`.
///
/// At the home configuration `G` has full rank 21, so `k = m − 21 = 3` free
/// tension parameters (checked by the tests and printed by `taut eval plant2`).
pub fn plant2(fy: f64) -> SpatialNetwork {
    plant2_with(&Plant2Shape::default(), fy)
}

/// The proportions of Plant 2's home configuration ([`plant2`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plant2Shape {
    /// Radius of the circles the bar ends lie on (m).
    pub radius: f64,
    /// Azimuth a bar advances from its lower to its upper end (deg).
    pub twist_deg: f64,
    /// Azimuth of stage 2's lower ends past stage 1's upper ends (deg).
    pub offset_deg: f64,
    /// How far stage 2 starts below stage 1's top, as a fraction of a stage height.
    pub overlap: f64,
}

impl Default for Plant2Shape {
    fn default() -> Self {
        Plant2Shape {
            radius: PLANT2_RADIUS,
            twist_deg: PLANT2_TWIST_DEG,
            offset_deg: PLANT2_OFFSET_DEG,
            overlap: PLANT2_OVERLAP,
        }
    }
}

/// Plant 2's bars, nodes and tendons with the pins placed for `shape`.
pub fn plant2_with(shape: &Plant2Shape, fy: f64) -> SpatialNetwork {
    let g = plant2_geometry(shape);
    let bar = |name: String, mount: Mount| SpatialBar {
        name,
        mount,
        length: PLANT2_BAR,
        com: PLANT2_BAR / 2.0,
        mass: 1.0,
        inertia: PLANT2_BAR * PLANT2_BAR / 12.0,
    };
    let mut bars = Vec::new();
    for i in 0..3 {
        bars.push(bar(
            format!("bar{}1", i + 1),
            Mount::Pinned {
                pivot: g.ground[i].to_array(),
            },
        ));
    }
    for i in 0..3 {
        bars.push(bar(format!("bar{}2", i + 1), Mount::Free));
    }
    let mut nodes = Vec::new();
    for i in 0..3 {
        nodes.push(SpatialNode {
            name: format!("p{}11", i + 1),
            at: SpatialNodeAt::Base(g.ground[i].to_array()),
        });
    }
    let on = |name: String, bar: usize, f: f64| SpatialNode {
        name,
        at: SpatialNodeAt::Bar {
            bar,
            along: Along::Fraction(f),
        },
    };
    for i in 0..3 {
        nodes.push(on(format!("p{}12", i + 1), i, 1.0)); // u_i: 3 + i
    }
    for i in 0..3 {
        nodes.push(on(format!("p{}21", i + 1), 3 + i, 0.0)); // l_i: 6 + i
    }
    for i in 0..3 {
        nodes.push(on(format!("p{}22", i + 1), 3 + i, 1.0)); // w_i: 9 + i
    }
    let (gn, u, l, w) = (
        |i: usize| i % 3,
        |i: usize| 3 + i % 3,
        |i: usize| 6 + i % 3,
        |i: usize| 9 + i % 3,
    );
    let mut tendons = Vec::new();
    let mut add = |name: String, from: usize, to: usize| {
        tendons.push(SpatialTendon {
            name,
            from,
            to,
            yield_force: fy,
        })
    };
    for i in 0..3 {
        add(format!("vert1_{}", i + 1), gn(i), u(i + 2));
    }
    for i in 0..3 {
        add(format!("ring1_{}", i + 1), u(i), u(i + 1));
    }
    for i in 0..3 {
        add(format!("saddle{}_a", i + 1), u(i), l(i));
        add(format!("saddle{}_b", i + 1), u(i), l(i + 2));
    }
    for i in 0..3 {
        add(format!("diag_{}", i + 1), l(i), gn(i + 2));
    }
    for i in 0..3 {
        add(format!("vert2_{}", i + 1), l(i), w(i + 2));
    }
    for i in 0..3 {
        add(format!("link_{}", i + 1), u(i), w(i + 1));
    }
    for i in 0..3 {
        add(format!("top_{}", i + 1), w(i), w(i + 1));
    }
    SpatialNetwork {
        name: "plant2".into(),
        bars,
        nodes,
        tendons,
        home: Some(plant2_home_with(shape)),
    }
}

/// Plant 2's bar length (m), ground radius (m), prism twist and stage overlap.
pub const PLANT2_BAR: f64 = 1.0;
pub const PLANT2_RADIUS: f64 = 0.3;
pub const PLANT2_TWIST_DEG: f64 = 160.0;
pub const PLANT2_OVERLAP: f64 = 0.2;
pub const PLANT2_OFFSET_DEG: f64 = 55.0;

struct Plant2Geometry {
    ground: [DVec3; 3],
    upper1: [DVec3; 3],
    lower2: [DVec3; 3],
    upper2: [DVec3; 3],
}

fn plant2_geometry(shape: &Plant2Shape) -> Plant2Geometry {
    let r = shape.radius;
    let tw = shape.twist_deg.to_radians();
    let chord = 2.0 * r * (tw / 2.0).sin();
    let h = (PLANT2_BAR * PLANT2_BAR - chord * chord).sqrt();
    let at = |deg: f64, z: f64| {
        let a = deg.to_radians();
        DVec3::new(r * a.cos(), r * a.sin(), z)
    };
    let tw_deg = shape.twist_deg;
    let z2 = h * (1.0 - shape.overlap);
    let mut g = Plant2Geometry {
        ground: [DVec3::ZERO; 3],
        upper1: [DVec3::ZERO; 3],
        lower2: [DVec3::ZERO; 3],
        upper2: [DVec3::ZERO; 3],
    };
    for i in 0..3 {
        let a = 120.0 * i as f64;
        g.ground[i] = at(a, 0.0);
        g.upper1[i] = at(a + tw_deg, h);
        g.lower2[i] = at(a + tw_deg + shape.offset_deg, z2);
        g.upper2[i] = at(a + 2.0 * tw_deg + shape.offset_deg, z2 + h);
    }
    g
}

/// Plant 2's home configuration (the geometry of [`plant2`]'s docs):
/// `q = (θ₁₁, φ₁₁, θ₂₁, φ₂₁, θ₃₁, φ₃₁, x, y, z, θ, φ of bar12, … bar32)`.
pub fn plant2_home() -> Vec<f64> {
    plant2_home_with(&Plant2Shape::default())
}

/// The home configuration for `shape`.
pub fn plant2_home_with(shape: &Plant2Shape) -> Vec<f64> {
    let g = plant2_geometry(shape);
    let mut q = Vec::with_capacity(21);
    for i in 0..3 {
        let (t, p) = angles(g.ground[i], g.upper1[i]);
        q.extend([t, p]);
    }
    for i in 0..3 {
        let (a, b) = (g.lower2[i], g.upper2[i]);
        let (t, p) = angles(a, b);
        q.extend([
            (a.x + b.x) / 2.0,
            (a.y + b.y) / 2.0,
            (a.z + b.z) / 2.0,
            t,
            p,
        ]);
    }
    q
}

/// Plant 2 with the upper stage turned by `twist` (rad) about the tower's
/// vertical axis, the lower stage held at home: a one-parameter family of
/// configurations for studies ([`SpatialNetwork::turn_z`] of every free bar).
pub fn plant2_twisted(twist: f64) -> Vec<f64> {
    let net = plant2(crate::model::builtin::FY);
    let mut q = plant2_home();
    for b in 0..net.bars.len() {
        if net.bars[b].mount == Mount::Free {
            net.turn_z(&mut q, b, twist);
        }
    }
    q
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    #[ignore = "a form-finding search, run by hand"]
    fn search_prestressable_plant2() {
        let mut best = (f64::INFINITY, Plant2Shape::default());
        for tw in (0..=12).map(|i| 120.0 + 5.0 * i as f64) {
            for off in (0..=12).map(|i| 5.0 * i as f64) {
                for ov in [0.1, 0.2, 0.3, 0.4, 0.5] {
                    for r in [0.2, 0.3, 0.4] {
                        let shape = Plant2Shape {
                            radius: r,
                            twist_deg: tw,
                            offset_deg: off,
                            overlap: ov,
                        };
                        let net = plant2_with(&shape, 100.0);
                        let Ok(g) = net.coupling(&plant2_home_with(&shape)) else {
                            continue;
                        };
                        let Ok(e) = crate::saturation::evaluate(&g, &net.yields(), &[0.0; 21])
                        else {
                            continue;
                        };
                        if e.s_inf < best.0 {
                            best = (e.s_inf, shape);
                            eprintln!("S∞(0) = {:.6} rank {} at {shape:?}", e.s_inf, e.rank);
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn plant2_shape_zero_pattern_and_rank() {
        let net = plant2(100.0);
        net.validate().unwrap();
        assert_eq!((net.n(), net.m()), (21, 24));
        let q = plant2_home();
        // The home configuration puts the nodes where the geometry says.
        let p = net.node_positions(&q);
        let geo = plant2_geometry(&Plant2Shape::default());
        for i in 0..3 {
            for (node, want) in [
                (3 + i, geo.upper1[i]),
                (6 + i, geo.lower2[i]),
                (9 + i, geo.upper2[i]),
            ] {
                assert!((p[node] - want).length() < 1e-12, "node {node}");
            }
        }
        let mut rnd = crate::util::test_rng(1u64);
        for trial in 0..10 {
            let q: Vec<f64> = if trial == 0 {
                q.clone()
            } else {
                plant2_home().iter().map(|v| v + 0.05 * rnd()).collect()
            };
            let g = net.coupling(&q).unwrap();
            for j in 0..net.m() {
                let touched = net.tendon_bars(j);
                for k in 0..net.n() {
                    let b = net.bar_of_coordinate(k).unwrap();
                    if !touched.contains(&b) {
                        assert_eq!(g[(k, j)], 0.0, "G[{k},{j}] off the tendon's bars");
                    }
                }
                // …and not identically zero on them (no tendon is colinear with a bar).
                assert!(g.column(j).amax() > 1e-3, "tendon {j} has a zero column");
            }
            let dec = crate::saturation::Decomposition::new(&g);
            assert_eq!(dec.rank, 21, "trial {trial}");
            assert_eq!(dec.null.ncols(), 3);
        }
        // Prestressable at home: S∞(0) < 1, the exchange agreeing with Clarabel.
        let g = net.coupling(&plant2_home()).unwrap();
        let e = crate::saturation::evaluate(&g, &net.yields(), &[0.0; 21]).unwrap();
        let crate::lp::LpOutcome::Solved { s_inf, .. } =
            crate::lp::s_inf(&g, &net.yields(), &[0.0; 21])
        else {
            panic!("Clarabel failed")
        };
        assert!((e.s_inf - s_inf).abs() < 1e-7, "{} vs {s_inf}", e.s_inf);
        assert!(e.s_inf < 0.7, "S∞(0) = {}", e.s_inf);
        assert!(e.t_inf.iter().all(|&t| t > 0.0 && t < 100.0));
    }
}
