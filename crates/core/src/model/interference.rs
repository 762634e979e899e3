//! Tendon interference: where a tendon passes through a bar or two tendons
//! cross, the layout cannot be built (issue 32).
//!
//! **Segments.** Every part of a network is drawn as a straight segment at
//! the configuration `q`:
//! - planar networks ([`Network`]): each bar from its joint to its tip (as
//!   [`Network::bar_endpoints`]), each *straight* tendon between its two
//!   nodes (as [`Network::node_positions`]). Pulley tendons
//!   ([`TendonKind::Pulley`]) run over the joints' pulleys along their chain,
//!   not along a segment: they are not checked;
//! - 3-D networks ([`SpatialNetwork`]): each bar between its two ends (as
//!   [`SpatialNetwork::bar_endpoints`]), each tendon between its two nodes
//!   (as [`SpatialNetwork::node_positions`]);
//! - multibody networks (CASPR's models, [`AnyNetwork::Bodies`]) are not
//!   checked: they give no hits (their cables run over attachment points in
//!   body frames with no bar geometry to test against).
//!
//! A tendon whose two nodes coincide at `q` (length ≤
//! [`ZERO_LENGTH_RTOL`] × size, the engine's own test) is degenerate — the
//! engine treats the configuration as infeasible — and is skipped.
//!
//! **Pairs.** Tendon–bar and tendon–tendon pairs are checked, never bar–bar
//! (bars of one chain meet at their joints by construction). Hits come in
//! this order: for each tendon `j` (file order), its bars (chain after
//! chain, bar after bar) with `a = Tendon(j)`, `b = Bar {..}`, then the
//! tendons `k > j` with `a = Tendon(j)`, `b = Tendon(k)`.
//!
//! **Rule.** Radii are [`Clearance::bar_radius`] for bars and
//! [`Clearance::tendon_radius`] for tendons; `r = r_a + r_b` for a pair.
//! With `d` the minimum distance between the two segments ([`segment_distance`]
//! in 3-D, [`segment_distance_2d`] in the plane, 0 when they cross), the pair
//! interferes when `d < r`, or when `d ≤ ε` with `ε = TOUCH_RTOL × size`
//! (`1e-9` × the network's size, [`Network::size`]): with zero radii only a
//! crossing or a touch counts, and a touch is decided to within `ε` rather than
//! by rounding. The same rule holds in 3-D, where with zero radii it only
//! catches exact touches.
//!
//! **Layers** (planar only). Chains (all their bars) and tendons carry a
//! `layer` (default 0, the `layer = K` key of network files and layout
//! candidates): parts on different layers are in different planes and never
//! interfere; the attachment exclusions below hold on any layer.
//!
//! **Attachments.** Two parts that are attached to each other touch at the
//! attachment; that contact is not interference. Because the distance
//! between two straight segments is a convex function of the positions
//! along them, the set of positions where the two are within clearance is
//! convex: a contact region containing the attachment *is* the attachment,
//! and no other contact exists. So a straight tendon attached to the middle
//! of a bar leaves it and cannot pass through that bar elsewhere (it would
//! have to bend), and excluding the whole pair excludes exactly the contact
//! at the attachment:
//! - two tendons that share a node (the same node, or two nodes at the same
//!   point within `ε` at `q`) are excluded as a pair;
//! - a tendon with a node on a bar is excluded against that bar: a planar
//!   node `NodeAt::Bar` of that chain and bar that lies on the bar (within
//!   `ε` of its axis segment: `across = 0`, `along` on the bar), any 3-D
//!   node on that bar, and any node (on the base, on another bar) within `ε`
//!   of the bar's joint or tip at `q` — a node at the elbow is attached to
//!   both bars that meet there, an anchor at a pivot to the bar pinned there;
//! - a planar node of a bar that lies *off* it (`across ≠ 0`, or `along`
//!   beyond its ends) sits on a standoff. If it lies within the pair's
//!   clearance `r` of the bar, the
//!   contact there is the attachment, and the tendon interferes with that
//!   bar only if it crosses the bar's axis, i.e. passes through the bar to
//!   its other side (a [`Hit`] with distance 0); a node farther off than `r`
//!   explains no contact, so the usual rule applies.
//!
//! [`interferes`] is the hot path of a co-design search: it stops at the
//! first hit and allocates nothing for networks of up to 16 bars and 32
//! nodes (the segments live on the stack; larger networks use one buffer
//! per call).

use super::spatial::{direction, Mount, SpatialNetwork, SpatialNodeAt};
use super::{AnyNetwork, Network, NodeAt, TendonKind, ZERO_LENGTH_RTOL};
use glam::DVec3;

/// The touch tolerance `ε` relative to the network's size (module docs).
pub const TOUCH_RTOL: f64 = 1e-9;

/// Radii of the interference check (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Clearance {
    pub bar_radius: f64,
    pub tendon_radius: f64,
}

/// A part of a network drawn as a segment. For 3-D networks `chain` is 0
/// and `bar` the bar's index.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Part {
    Bar { chain: usize, bar: usize },
    Tendon(usize),
}

/// Two parts that interfere at a configuration; `distance` is the minimum
/// distance between their segments' axes (m; 0 where they cross).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    pub a: Part,
    pub b: Part,
    pub distance: f64,
}

/// Every interfering pair (tendon–bar, tendon–tendon; never bar–bar) of
/// `net` at `q`, in the order of the module docs.
///
/// Panics when `q` does not have the network's `n` entries.
pub fn interferences(net: &AnyNetwork, q: &[f64], c: &Clearance) -> Vec<Hit> {
    let mut out = Vec::new();
    scan(net, q, c, &mut |h| {
        out.push(h);
        true
    });
    out
}

/// Whether any pair interferes (the rule of [`interferences`]); stops at the
/// first hit.
///
/// Panics when `q` does not have the network's `n` entries.
pub fn interferes(net: &AnyNetwork, q: &[f64], c: &Clearance) -> bool {
    let mut any = false;
    scan(net, q, c, &mut |_| {
        any = true;
        false
    });
    any
}

/// Minimum distance between the 3-D segments `a[0]–a[1]` and `b[0]–b[1]`
/// (either may be a point).
///
/// The minimum of the (convex) distance over `(s, t) ∈ [0, 1]²` is on an
/// edge of the square — an end of one segment against the other segment,
/// four point–segment distances — or inside it, at the foot on `a` of the
/// lines' common perpendicular: `s = ((b₀ − a₀) × v)·n / |n|²` with
/// `n = u × v` the cross product of the directions (its rounding error grows
/// like `1/sin θ` of their angle, not like the `1/sin² θ` of the normal
/// equations), clamped to `[0, 1]`; that candidate is the distance from the
/// point `s` of `a` to the segment `b`. Every candidate is the distance from
/// an actual point of one segment to the other, so none is below the
/// minimum, and an error `δs` of the foot costs only about `δs |u| sin θ`
/// (the distance of a point of `a` from the line of `b` changes that slowly
/// along `a`), so nearly parallel segments lose nothing. (Taking the other
/// foot `t` from its own formula instead would cost `|δs u − δt v|`, the
/// errors' full size: 1e-11 relative for lines 1e-10 rad apart.) Parallel
/// and degenerate segments (`n = 0`) have their minimum at an end.
pub fn segment_distance(a: [DVec3; 2], b: [DVec3; 2]) -> f64 {
    let d = point_segment(a[0], b)
        .min(point_segment(a[1], b))
        .min(point_segment(b[0], a))
        .min(point_segment(b[1], a));
    let u = a[1] - a[0];
    let n = u.cross(b[1] - b[0]);
    let nn = n.length_squared();
    if !(nn > 0.0 && nn.is_finite()) {
        return d;
    }
    let s = (b[0] - a[0]).cross(b[1] - b[0]).dot(n) / nn;
    if !s.is_finite() {
        return d;
    }
    d.min(point_segment(a[0] + s.clamp(0.0, 1.0) * u, b))
}

/// Minimum distance between two segments of the x–y plane (`z` ignored):
/// exactly 0 when they properly cross (orientation predicates), else the
/// smallest of the four end–segment distances (two segments of the plane
/// that do not cross are closest at an end of one of them).
pub fn segment_distance_2d(a: [DVec3; 2], b: [DVec3; 2]) -> f64 {
    let (a, b) = (flat(a), flat(b));
    if crosses(a, b, 0.0) {
        return 0.0;
    }
    point_segment(a[0], b)
        .min(point_segment(a[1], b))
        .min(point_segment(b[0], a))
        .min(point_segment(b[1], a))
}

fn flat(s: [DVec3; 2]) -> [DVec3; 2] {
    s.map(|p| DVec3::new(p.x, p.y, 0.0))
}

/// Distance from `p` to the segment `s[0]–s[1]` (a point when its ends coincide).
fn point_segment(p: DVec3, s: [DVec3; 2]) -> f64 {
    let d = s[1] - s[0];
    let dd = d.length_squared();
    let t = if dd > 0.0 {
        ((p - s[0]).dot(d) / dd).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (s[0] + t * d - p).length()
}

/// `(q − p) × (r − p)` in the x–y plane: twice the signed area, `|q − p|`
/// times the signed distance of `r` from the line `pq` (left positive).
fn orient(p: DVec3, q: DVec3, r: DVec3) -> f64 {
    (q.x - p.x) * (r.y - p.y) - (q.y - p.y) * (r.x - p.x)
}

/// Whether the planar segments properly cross: each has its ends strictly
/// on both sides of the other's line, by more than `tol` (m).
fn crosses(a: [DVec3; 2], b: [DVec3; 2], tol: f64) -> bool {
    let split = |s: [DVec3; 2], p: DVec3, q: DVec3| {
        let m = tol * (s[1] - s[0]).truncate().length();
        let (o1, o2) = (orient(s[0], s[1], p), orient(s[0], s[1], q));
        (o1 > m && o2 < -m) || (o1 < -m && o2 > m)
    };
    split(a, b[0], b[1]) && split(b, a[0], a[1])
}

/// A bar at `q`: its ends and how points along it are placed
/// (`origin + (s − s0) dir` for a point `s` metres from its joint / first end).
#[derive(Clone, Copy)]
struct BarSeg {
    ends: [DVec3; 2],
    origin: DVec3,
    dir: DVec3,
    s0: f64,
    part: Part,
    layer: u32,
}

const NO_BAR: usize = usize::MAX;

/// A node at `q`, and the bar it is on (global bar index, [`NO_BAR`] for a
/// base node).
#[derive(Clone, Copy)]
struct NodePt {
    p: DVec3,
    bar: usize,
}

/// Runs `f` on `len` scratch entries: on the stack up to `N`, else in a buffer.
fn with_buf<T: Copy, R, const N: usize>(len: usize, fill: T, f: impl FnOnce(&mut [T]) -> R) -> R {
    if len <= N {
        let mut a = [fill; N];
        f(&mut a[..len])
    } else {
        let mut v = vec![fill; len];
        f(&mut v)
    }
}

const STACK_BARS: usize = 16;
const STACK_NODES: usize = 32;

const BAR_FILL: BarSeg = BarSeg {
    ends: [DVec3::ZERO; 2],
    origin: DVec3::ZERO,
    dir: DVec3::ZERO,
    s0: 0.0,
    part: Part::Tendon(0),
    layer: 0,
};
const NODE_FILL: NodePt = NodePt {
    p: DVec3::ZERO,
    bar: NO_BAR,
};

/// Calls `on_hit` for each hit until it returns false.
fn scan(net: &AnyNetwork, q: &[f64], c: &Clearance, on_hit: &mut dyn FnMut(Hit) -> bool) {
    match net {
        AnyNetwork::Planar(n) => scan_planar(n, q, c, on_hit),
        AnyNetwork::Spatial(n) => scan_spatial(n, q, c, on_hit),
        AnyNetwork::Bodies(_) => {}
    }
}

fn scan_planar(net: &Network, q: &[f64], c: &Clearance, on_hit: &mut dyn FnMut(Hit) -> bool) {
    let n = net.n();
    assert_eq!(
        q.len(),
        n,
        "configuration has {} entries, network has {n} coordinates",
        q.len()
    );
    let size = net.size();
    with_buf::<_, _, STACK_BARS>(n, BAR_FILL, |bars| {
        with_buf::<_, _, STACK_NODES>(net.nodes.len(), NODE_FILL, |nodes| {
            // Bars as `Network::bar_endpoints`, nodes as `node_kinematics`
            // (the same operations, so the same positions).
            let mut k = 0;
            for (ci, ch) in net.chains.iter().enumerate() {
                let mut p = ch.base;
                for (bi, b) in ch.bars.iter().enumerate() {
                    let (s, co) = q[k].sin_cos();
                    let tip = [p[0] + b.length * co, p[1] + b.length * s];
                    let joint = DVec3::new(p[0], p[1], 0.0);
                    bars[k] = BarSeg {
                        ends: [joint, DVec3::new(tip[0], tip[1], 0.0)],
                        origin: joint,
                        dir: DVec3::new(co, s, 0.0),
                        s0: 0.0,
                        part: Part::Bar { chain: ci, bar: bi },
                        layer: ch.layer,
                    };
                    p = tip;
                    k += 1;
                }
            }
            for (nd, out) in net.nodes.iter().zip(nodes.iter_mut()) {
                *out = match nd.at {
                    NodeAt::Base { x, y } => NodePt {
                        p: DVec3::new(x, y, 0.0),
                        bar: NO_BAR,
                    },
                    NodeAt::Bar {
                        chain,
                        bar,
                        along: a,
                        across,
                    } => {
                        let off: usize = net.chains[..chain].iter().map(|c| c.bars.len()).sum();
                        let b = &bars[off + bar];
                        let x = a.metres(net.chains[chain].bars[bar].length);
                        let (co, s) = (b.dir.x, b.dir.y);
                        NodePt {
                            p: DVec3::new(
                                b.origin.x + (x * co - across * s),
                                b.origin.y + (x * s + across * co),
                                0.0,
                            ),
                            bar: off + bar,
                        }
                    }
                };
            }
            let tendons = |j: usize| match net.tendons[j].kind {
                TendonKind::Straight { from, to } => Some((from, to, net.tendons[j].layer)),
                TendonKind::Pulley { .. } => None,
            };
            let sc = Scene {
                planar: true,
                bars,
                nodes,
                touch: TOUCH_RTOL * size,
                zero: ZERO_LENGTH_RTOL * size,
                c: *c,
            };
            sc.pairs(net.tendons.len(), tendons, on_hit);
        })
    })
}

fn scan_spatial(
    net: &SpatialNetwork,
    q: &[f64],
    c: &Clearance,
    on_hit: &mut dyn FnMut(Hit) -> bool,
) {
    let n = net.n();
    assert_eq!(
        q.len(),
        n,
        "configuration has {} entries, network has {n} coordinates",
        q.len()
    );
    let size = net.size();
    with_buf::<_, _, STACK_BARS>(net.bars.len(), BAR_FILL, |bars| {
        with_buf::<_, _, STACK_NODES>(net.nodes.len(), NODE_FILL, |nodes| {
            // As `SpatialNetwork::point_on_bar`: a point `s` along a pinned
            // bar is `pivot + s ψ`, along a free one `p_c + (s − a_c) ψ`.
            let mut o = 0;
            for (bi, (b, out)) in net.bars.iter().zip(bars.iter_mut()).enumerate() {
                let (origin, dir, s0) = match b.mount {
                    Mount::Pinned { pivot } => {
                        (DVec3::from_array(pivot), direction(q[o], q[o + 1])[0], 0.0)
                    }
                    Mount::Free => (
                        DVec3::new(q[o], q[o + 1], q[o + 2]),
                        direction(q[o + 3], q[o + 4])[0],
                        b.com,
                    ),
                };
                *out = BarSeg {
                    ends: [origin + (0.0 - s0) * dir, origin + (b.length - s0) * dir],
                    origin,
                    dir,
                    s0,
                    part: Part::Bar { chain: 0, bar: bi },
                    layer: 0,
                };
                o += b.dofs();
            }
            for (nd, out) in net.nodes.iter().zip(nodes.iter_mut()) {
                *out = match nd.at {
                    SpatialNodeAt::Base(p) => NodePt {
                        p: DVec3::from_array(p),
                        bar: NO_BAR,
                    },
                    SpatialNodeAt::Bar { bar, along: a } => {
                        let b = &bars[bar];
                        let s = a.metres(net.bars[bar].length);
                        NodePt {
                            p: b.origin + (s - b.s0) * b.dir,
                            bar,
                        }
                    }
                };
            }
            let tendons = |j: usize| {
                let t = &net.tendons[j];
                Some((t.from, t.to, 0))
            };
            let sc = Scene {
                planar: false,
                bars,
                nodes,
                touch: TOUCH_RTOL * size,
                zero: ZERO_LENGTH_RTOL * size,
                c: *c,
            };
            sc.pairs(net.tendons.len(), tendons, on_hit);
        })
    })
}

/// How a tendon is attached to a bar (module docs), weakest first.
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Attach {
    /// Not attached: the usual rule.
    None,
    /// On a standoff within clearance: only a crossing of the axis counts.
    CrossOnly,
    /// On the axis or at an end: never interferes.
    Excluded,
}

/// The segments of a network at `q` and the rule's constants.
struct Scene<'a> {
    planar: bool,
    bars: &'a [BarSeg],
    nodes: &'a [NodePt],
    /// `ε` (m).
    touch: f64,
    /// Tendons no longer than this are degenerate (m).
    zero: f64,
    c: Clearance,
}

impl Scene<'_> {
    fn distance(&self, a: [DVec3; 2], b: [DVec3; 2]) -> f64 {
        if self.planar {
            segment_distance_2d(a, b)
        } else {
            segment_distance(a, b)
        }
    }

    /// Whether segments at distance `d` with radii summing to `r` interfere.
    fn close(&self, d: f64, r: f64) -> bool {
        d < r || d <= self.touch
    }

    /// Whether the boxes of `a` and `b` are more than `gap` apart on some
    /// axis (then so are the segments).
    fn apart(a: [DVec3; 2], b: [DVec3; 2], gap: f64) -> bool {
        let (lo_a, hi_a) = (a[0].min(a[1]), a[0].max(a[1]));
        let (lo_b, hi_b) = (b[0].min(b[1]), b[0].max(b[1]));
        let sep = (lo_b - hi_a).max(lo_a - hi_b);
        sep.max_element() > gap
    }

    /// How node `n` is attached to bar `k`, for a pair of clearance `r`.
    fn attach(&self, n: usize, k: usize, r: f64) -> Attach {
        let node = self.nodes[n];
        let bar = &self.bars[k];
        let at_end = bar
            .ends
            .iter()
            .any(|e| (node.p - *e).length() <= self.touch);
        if at_end || (node.bar == k && !self.planar) {
            return Attach::Excluded;
        }
        if node.bar != k {
            return Attach::None;
        }
        let dn = point_segment(node.p, bar.ends);
        if dn <= self.touch {
            Attach::Excluded
        } else if dn < r {
            Attach::CrossOnly
        } else {
            Attach::None
        }
    }

    /// Tendon `j`'s segment, `None` for a pulley tendon or a degenerate one.
    fn tendon(
        &self,
        j: usize,
        tendons: &impl Fn(usize) -> Option<(usize, usize, u32)>,
    ) -> Option<(usize, usize, u32, [DVec3; 2])> {
        let (a, b, layer) = tendons(j)?;
        let seg = [self.nodes[a].p, self.nodes[b].p];
        ((seg[1] - seg[0]).length() > self.zero).then_some((a, b, layer, seg))
    }

    /// Every pair of the module docs, `on_hit` for each hit until it
    /// returns false. `tendons(j)` is tendon `j`'s nodes and layer, `None`
    /// for one that is not a segment.
    fn pairs(
        &self,
        m: usize,
        tendons: impl Fn(usize) -> Option<(usize, usize, u32)>,
        on_hit: &mut dyn FnMut(Hit) -> bool,
    ) {
        let r_tb = self.c.bar_radius + self.c.tendon_radius;
        let r_tt = 2.0 * self.c.tendon_radius;
        let gap_tb = r_tb.max(self.touch);
        let gap_tt = r_tt.max(self.touch);
        for j in 0..m {
            let Some((a, b, layer, seg)) = self.tendon(j, &tendons) else {
                continue;
            };
            for (k, bar) in self.bars.iter().enumerate() {
                if bar.layer != layer {
                    continue;
                }
                let distance = match self.attach(a, k, r_tb).max(self.attach(b, k, r_tb)) {
                    Attach::Excluded => continue,
                    Attach::CrossOnly => {
                        if !crosses(seg, bar.ends, self.touch) {
                            continue;
                        }
                        0.0
                    }
                    Attach::None => {
                        if Self::apart(seg, bar.ends, gap_tb) {
                            continue;
                        }
                        let d = self.distance(seg, bar.ends);
                        if !self.close(d, r_tb) {
                            continue;
                        }
                        d
                    }
                };
                let hit = Hit {
                    a: Part::Tendon(j),
                    b: bar.part,
                    distance,
                };
                if !on_hit(hit) {
                    return;
                }
            }
            for k in j + 1..m {
                let Some((a2, b2, layer2, seg2)) = self.tendon(k, &tendons) else {
                    continue;
                };
                if layer2 != layer || a == a2 || a == b2 || b == a2 || b == b2 {
                    continue;
                }
                let shared = seg
                    .iter()
                    .any(|p| seg2.iter().any(|p2| (*p - *p2).length() <= self.touch));
                if shared || Self::apart(seg, seg2, gap_tt) {
                    continue;
                }
                let d = self.distance(seg, seg2);
                if self.close(d, r_tt) {
                    let hit = Hit {
                        a: Part::Tendon(j),
                        b: Part::Tendon(k),
                        distance: d,
                    };
                    if !on_hit(hit) {
                        return;
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::spatial::{plant2, plant2_home, SpatialBar, SpatialNode, SpatialTendon};
    use crate::model::{Along, Bar, Chain, Node, Tendon};
    use std::collections::BTreeSet;

    /// Minimum over `[0, 1]` of a convex `f` by ternary search (100 steps:
    /// the interval shrinks to `(2/3)^100 ≈ 2e-18`, below rounding), the
    /// ends included.
    fn ternary(f: impl Fn(f64) -> f64) -> f64 {
        let (mut lo, mut hi) = (0.0f64, 1.0f64);
        for _ in 0..100 {
            let m1 = lo + (hi - lo) / 3.0;
            let m2 = hi - (hi - lo) / 3.0;
            if f(m1) <= f(m2) {
                hi = m2;
            } else {
                lo = m1;
            }
        }
        f(0.5 * (lo + hi)).min(f(0.0)).min(f(1.0))
    }

    /// The minimum distance by brute force, independent of the closed
    /// forms: a 41 × 41 grid over `(s, t) ∈ [0, 1]²`, then nested ternary
    /// searches (the distance is convex in `(s, t)`, and so is its minimum
    /// over `t`, so the searches find the global minimum), which must not
    /// be worse than the grid.
    fn brute(a: [DVec3; 2], b: [DVec3; 2]) -> f64 {
        let at = |s: f64, t: f64| (a[0].lerp(a[1], s) - b[0].lerp(b[1], t)).length();
        let mut grid = f64::INFINITY;
        for i in 0..=40 {
            for j in 0..=40 {
                grid = grid.min(at(i as f64 / 40.0, j as f64 / 40.0));
            }
        }
        let v = ternary(|s| ternary(|t| at(s, t)));
        let scale = a
            .iter()
            .chain(&b)
            .map(|p| p.abs().max_element())
            .fold(1e-300, f64::max);
        assert!(
            v <= grid + 1e-14 * scale,
            "search {v} above the grid {grid}"
        );
        v
    }

    fn p3(rnd: &mut impl FnMut() -> f64) -> DVec3 {
        DVec3::new(rnd(), rnd(), rnd())
    }

    /// Random segment pairs of every awkward kind, in 3-D (`planar` false)
    /// or in the x–y plane.
    fn segment_pairs(seed: u64, planar: bool) -> Vec<(&'static str, [DVec3; 2], [DVec3; 2])> {
        let mut rnd = crate::util::test_rng(seed);
        let pt = |rnd: &mut dyn FnMut() -> f64| {
            let p = DVec3::new(rnd(), rnd(), rnd());
            if planar {
                DVec3::new(p.x, p.y, 0.0)
            } else {
                p
            }
        };
        let mut out = Vec::new();
        for i in 0..150 {
            let scale = [1.0, 1e-2, 30.0][i % 3];
            let a0 = scale * pt(&mut rnd);
            let a1 = scale * pt(&mut rnd);
            let u = a1 - a0;
            let off = scale * pt(&mut rnd);
            let eps = [1e-3, 1e-6, 1e-9, 1e-12][i % 4];
            let s = 0.5 + 0.5 * rnd();
            let w = scale * pt(&mut rnd);
            let lam = 2.0 * rnd();
            out.push((
                "generic",
                [a0, a1],
                [scale * pt(&mut rnd), scale * pt(&mut rnd)],
            ));
            // nearly parallel: the second direction turned by about `eps`,
            // overlapping or offset
            let v = lam * u + eps * scale * pt(&mut rnd);
            out.push((
                "near-parallel",
                [a0, a1],
                [a0 + 0.3 * off, a0 + 0.3 * off + v],
            ));
            out.push((
                "near-parallel crossing",
                [a0, a1],
                [a0 + s * u - 0.5 * v, a0 + s * u + 0.5 * v],
            ));
            out.push(("parallel", [a0, a1], [a0 + off, a0 + off + lam * u]));
            let (c0, c1) = (1.5 * rnd() + 0.5, 1.5 * rnd() + 0.5);
            out.push(("collinear", [a0, a1], [a0 + c0 * u, a0 + c1 * u]));
            out.push(("touching", [a0, a1], [a0 + s * u, a0 + s * u + w]));
            out.push((
                "crossing",
                [a0, a1],
                [a0 + s * u - 0.4 * w, a0 + s * u + 0.6 * w],
            ));
            let n = if planar {
                DVec3::Z.cross(u)
            } else {
                u.cross(w)
            };
            let near = 1e-7 * scale * n.normalize_or_zero();
            out.push((
                "nearly crossing",
                [a0, a1],
                [a0 + s * u - 0.4 * w + near, a0 + s * u + 0.6 * w + near],
            ));
            out.push(("end to end", [a0, a1], [a1, a1 + w]));
            out.push(("point", [a0, a0], [a1, a1 + w]));
            out.push(("point on segment", [a0 + s * u, a0 + s * u], [a0, a1]));
            out.push(("two points", [a0, a0], [a1, a1]));
        }
        out
    }

    /// Test 1: the closed-form distance equals the brute force to
    /// 1e-14 × the pair's coordinate scale (the largest coordinate; the
    /// differences seen are below 6e-16), in 3-D and in the plane (where
    /// crossing segments must give exactly 0), either way round.
    #[test]
    fn segment_distance_matches_brute_force() {
        for planar in [false, true] {
            for (kind, a, b) in segment_pairs(if planar { 12 } else { 11 }, planar) {
                let want = brute(a, b);
                let scale = a
                    .iter()
                    .chain(&b)
                    .map(|p| p.abs().max_element())
                    .fold(1e-300, f64::max);
                for (got, what) in [
                    (segment_distance(a, b), "3-D"),
                    (segment_distance(b, a), "3-D swapped"),
                    (segment_distance([a[1], a[0]], b), "3-D reversed"),
                ]
                .into_iter()
                .chain(planar.then(|| (segment_distance_2d(a, b), "2-D")))
                {
                    assert!(
                        (got - want).abs() <= 1e-14 * scale,
                        "{kind} ({what}): {got} vs brute force {want} ({a:?}, {b:?})"
                    );
                }
                if planar && kind == "crossing" {
                    assert_eq!(segment_distance_2d(a, b), 0.0, "{a:?} {b:?}");
                }
            }
        }
    }

    /// A 3-D network: a pinned bar with an anchor at its pivot, two free
    /// bars, nodes at ends and middles, base anchors, random tendons.
    fn random_spatial(rnd: &mut impl FnMut() -> f64, m: usize) -> SpatialNetwork {
        let bar = |name: &str, mount: Mount, length: f64| SpatialBar {
            name: name.into(),
            mount,
            length,
            com: 0.4 * length,
            mass: 1.0,
            inertia: 0.1,
        };
        let pivot = [0.1, -0.2, 0.0];
        let bars = vec![
            bar("pin", Mount::Pinned { pivot }, 1.0),
            bar("f1", Mount::Free, 0.9),
            bar("f2", Mount::Free, 1.2),
        ];
        let mut nodes = vec![SpatialNode {
            name: "g".into(),
            at: SpatialNodeAt::Base(pivot),
        }];
        for k in 0..3 {
            nodes.push(SpatialNode {
                name: format!("a{k}"),
                at: SpatialNodeAt::Base(p3(rnd).to_array()),
            });
        }
        for b in 0..3 {
            for (k, f) in [0.0, 0.5 + 0.4 * rnd(), 1.0].into_iter().enumerate() {
                nodes.push(SpatialNode {
                    name: format!("n{b}{k}"),
                    at: SpatialNodeAt::Bar {
                        bar: b,
                        along: Along::Fraction(f),
                    },
                });
            }
        }
        let pick = |rnd: &mut dyn FnMut() -> f64| {
            ((rnd() + 1.0) / 2.0 * nodes.len() as f64) as usize % nodes.len()
        };
        let tendons = (0..m)
            .map(|j| {
                let from = pick(rnd);
                let mut to = pick(rnd);
                while to == from {
                    to = pick(rnd);
                }
                SpatialTendon {
                    name: format!("t{j}"),
                    from,
                    to,
                    yield_force: 100.0,
                }
            })
            .collect();
        let net = SpatialNetwork {
            name: "random".into(),
            bars,
            nodes,
            tendons,
            home: None,
        };
        net.validate().unwrap();
        net
    }

    /// The pairs that must interfere and those that must not, from the
    /// public kinematics and the brute-force distance; pairs within 1e-9 m
    /// of the threshold are left out of both.
    fn expected_spatial(net: &SpatialNetwork, q: &[f64], c: &Clearance) -> Verdicts {
        let ends = net.bar_endpoints(q);
        let pos = net.node_positions(q);
        let touch = 1e-9 * net.size();
        let mut out = Verdicts::default();
        let judge = |d: f64, r: f64| ((d - r).abs() >= 1e-9).then_some(d < r || d <= touch);
        let zero = 1e-12 * net.size();
        for (j, t) in net.tendons.iter().enumerate() {
            let seg = [pos[t.from], pos[t.to]];
            if (seg[1] - seg[0]).length() <= zero {
                // degenerate: never a hit
                for k in 0..ends.len() {
                    out.put(
                        (Part::Tendon(j), Part::Bar { chain: 0, bar: k }),
                        Some(false),
                    );
                }
                for k in (0..net.tendons.len()).filter(|k| *k != j) {
                    out.put(
                        (Part::Tendon(j.min(k)), Part::Tendon(j.max(k))),
                        Some(false),
                    );
                }
                continue;
            }
            for (k, e) in ends.iter().enumerate() {
                let pair = (Part::Tendon(j), Part::Bar { chain: 0, bar: k });
                let attached = [t.from, t.to].iter().any(|&n| {
                    matches!(net.nodes[n].at, SpatialNodeAt::Bar { bar, .. } if bar == k)
                        || e.iter().any(|p| (*p - pos[n]).length() <= touch)
                });
                let v = if attached {
                    Some(false)
                } else {
                    judge(brute(seg, *e), c.bar_radius + c.tendon_radius)
                };
                out.put(pair, v);
            }
            for (k, t2) in net.tendons.iter().enumerate().skip(j + 1) {
                let pair = (Part::Tendon(j), Part::Tendon(k));
                let seg2 = [pos[t2.from], pos[t2.to]];
                let shared = [t.from, t.to].iter().any(|n| *n == t2.from || *n == t2.to)
                    || seg
                        .iter()
                        .any(|p| seg2.iter().any(|p2| (*p - *p2).length() <= touch));
                let v = if shared {
                    Some(false)
                } else {
                    judge(brute(seg, seg2), 2.0 * c.tendon_radius)
                };
                out.put(pair, v);
            }
        }
        out
    }

    /// The pairs that must interfere and those that must not.
    #[derive(Default)]
    struct Verdicts {
        yes: BTreeSet<(Part, Part)>,
        no: BTreeSet<(Part, Part)>,
    }

    impl Verdicts {
        /// Records `pair` as `v`, `None` for neither (ambiguous); `no`
        /// wins over `yes` (a degenerate tendon).
        fn put(&mut self, pair: (Part, Part), v: Option<bool>) {
            match v {
                Some(true) if !self.no.contains(&pair) => {
                    self.yes.insert(pair);
                }
                Some(false) => {
                    self.yes.remove(&pair);
                    self.no.insert(pair);
                }
                _ => {}
            }
        }
    }

    fn check(net: &AnyNetwork, q: &[f64], c: &Clearance, want: &Verdicts) -> usize {
        let hits = interferences(net, q, c);
        let got: BTreeSet<(Part, Part)> = hits.iter().map(|h| (h.a, h.b)).collect();
        assert_eq!(got.len(), hits.len(), "a pair reported twice");
        for p in &want.yes {
            assert!(
                got.contains(p),
                "{p:?} interferes but is not reported (q = {q:?}, {c:?})"
            );
        }
        for p in &want.no {
            assert!(
                !got.contains(p),
                "{p:?} reported but does not interfere (q = {q:?}, {c:?})"
            );
        }
        assert_eq!(
            interferes(net, q, c),
            !hits.is_empty(),
            "interferes disagrees with interferences"
        );
        hits.len()
    }

    /// Test 1 (pairs): random 3-D networks and plant2 near its home pose
    /// with random radii: the hits are the brute-force pairs, and
    /// `interferes` agrees with `interferences`.
    #[test]
    fn spatial_hits_match_brute_force() {
        let mut rnd = crate::util::test_rng(5);
        let (mut hits, mut pairs) = (0, 0);
        for trial in 0..60 {
            let (net, q) = if trial % 3 == 2 {
                let q: Vec<f64> = plant2_home().iter().map(|v| v + 0.3 * rnd()).collect();
                (plant2(100.0), q)
            } else {
                let net = random_spatial(&mut rnd, 8);
                let mut q = vec![0.0; net.n()];
                q.iter_mut().for_each(|v| *v = 3.0 * rnd());
                (net, q)
            };
            let c = match trial % 4 {
                0 => Clearance {
                    bar_radius: 0.0,
                    tendon_radius: 0.0,
                },
                _ => Clearance {
                    bar_radius: 0.1 * (rnd() + 1.0),
                    tendon_radius: 0.05 * (rnd() + 1.0),
                },
            };
            let want = expected_spatial(&net, &q, &c);
            pairs += want.yes.len() + want.no.len();
            hits += check(&AnyNetwork::Spatial(net), &q, &c, &want);
        }
        assert!(
            hits > 20 && hits < pairs / 2,
            "{hits} hits of {pairs} pairs: the cases test little"
        );
    }

    /// Plant 1 with extra anchors and nodes on the bars (on the axis and
    /// off it by at least 0.1 m), random straight tendons, a pulley tendon
    /// and random layers.
    fn random_planar(rnd: &mut impl FnMut() -> f64, layers: bool) -> Network {
        let mut net = crate::model::builtin::plant1(0.5, 1.0, 100.0);
        let layer = |rnd: &mut dyn FnMut() -> f64| if layers && rnd() > 0.0 { 1 } else { 0 };
        for c in &mut net.chains {
            c.layer = layer(rnd);
        }
        for k in 0..4 {
            net.nodes.push(Node {
                name: format!("a{k}"),
                at: NodeAt::Base {
                    x: 0.5 + rnd(),
                    y: rnd(),
                },
            });
        }
        for k in 0..6 {
            let across = if k % 2 == 0 {
                0.0
            } else {
                (0.1 + 0.1 * rnd().abs()).copysign(rnd())
            };
            net.nodes.push(Node {
                name: format!("b{k}"),
                at: NodeAt::Bar {
                    chain: k % 2,
                    bar: (k / 2) % 2,
                    along: Along::Fraction(0.5 + 0.45 * rnd()),
                    across,
                },
            });
        }
        let nn = net.nodes.len();
        let pick = |rnd: &mut dyn FnMut() -> f64| ((rnd() + 1.0) / 2.0 * nn as f64) as usize % nn;
        net.tendons.clear();
        for j in 0..9 {
            let from = pick(rnd);
            let mut to = pick(rnd);
            while to == from {
                to = pick(rnd);
            }
            net.tendons.push(Tendon {
                name: format!("t{j}"),
                kind: TendonKind::Straight { from, to },
                yield_force: 100.0,
                layer: layer(rnd),
            });
        }
        net.tendons.push(Tendon {
            name: "pulley".into(),
            kind: TendonKind::Pulley {
                chain: 0,
                radii: vec![0.1, -0.1],
            },
            yield_force: 100.0,
            layer: 0,
        });
        net.validate().unwrap();
        net
    }

    /// Whether two planar segments properly cross, by solving
    /// `a₀ + s (a₁ − a₀) = b₀ + t (b₁ − b₀)` (Cramer's rule): `Some(true)`
    /// for `s, t ∈ (0, 1)`, `None` where an end of one is within 1e-7 m of
    /// the other's line (nearly parallel, or an end nearly on the other).
    fn crossing_by_parameters(a: [[f64; 2]; 2], b: [[f64; 2]; 2]) -> Option<bool> {
        let da = [a[1][0] - a[0][0], a[1][1] - a[0][1]];
        let db = [b[1][0] - b[0][0], b[1][1] - b[0][1]];
        let w = [b[0][0] - a[0][0], b[0][1] - a[0][1]];
        let cross = |u: [f64; 2], v: [f64; 2]| u[0] * v[1] - u[1] * v[0];
        let den = cross(da, db);
        let la = da[0].hypot(da[1]);
        let lb = db[0].hypot(db[1]);
        if den.abs() < 1e-7 * la * lb {
            return None;
        }
        let s = cross(w, db) / den;
        let t = cross(w, da) / den;
        // An end of one segment `margin · length` along it from the lines'
        // crossing is `margin · length · sin θ` from the other line.
        let sin = den.abs() / (la * lb);
        let margin = |x: f64| x.abs().min((x - 1.0).abs());
        if margin(s) * la * sin < 1e-7 || margin(t) * lb * sin < 1e-7 {
            return None;
        }
        Some(s > 0.0 && s < 1.0 && t > 0.0 && t < 1.0)
    }

    /// The planar expectation: layers, the attachments of
    /// these networks (a node on the bar's axis, a node at a bar's end, a
    /// shared node) and else the crossing rule (zero radii) or the brute-force
    /// distance; ambiguous pairs are left out.
    fn expected_planar(net: &Network, q: &[f64], c: &Clearance) -> Verdicts {
        let chains = net.bar_endpoints(q);
        let pos = net.node_positions(q);
        let touch = 1e-9 * net.size();
        let flat = |p: [f64; 2]| DVec3::new(p[0], p[1], 0.0);
        let zero = c.bar_radius == 0.0 && c.tendon_radius == 0.0;
        let mut out = Verdicts::default();
        let judge = |a: [[f64; 2]; 2], b: [[f64; 2]; 2], r: f64| {
            if zero {
                crossing_by_parameters(a, b)
            } else {
                let d = brute(a.map(flat), b.map(flat));
                ((d - r).abs() >= 1e-9).then_some(d < r)
            }
        };
        let straight: Vec<Option<(usize, usize)>> = net
            .tendons
            .iter()
            .map(|t| match t.kind {
                TendonKind::Straight { from, to } => Some((from, to)),
                TendonKind::Pulley { .. } => None,
            })
            .collect();
        for (j, t) in net.tendons.iter().enumerate() {
            let Some((f, to)) = straight[j] else {
                for (ci, ch) in net.chains.iter().enumerate() {
                    for bi in 0..ch.bars.len() {
                        out.put(
                            (Part::Tendon(j), Part::Bar { chain: ci, bar: bi }),
                            Some(false),
                        );
                    }
                }
                continue;
            };
            let seg = [pos[f], pos[to]];
            for (ci, ch) in net.chains.iter().enumerate() {
                for bi in 0..ch.bars.len() {
                    let pair = (Part::Tendon(j), Part::Bar { chain: ci, bar: bi });
                    let e = [chains[ci][bi], chains[ci][bi + 1]];
                    let attached = [f, to].iter().any(|&n| {
                        matches!(net.nodes[n].at, NodeAt::Bar { chain, bar, across, .. } if chain == ci && bar == bi && across == 0.0)
                            || e.iter().any(|p| (p[0] - pos[n][0]).hypot(p[1] - pos[n][1]) <= touch)
                    });
                    let v = if attached || ch.layer != t.layer {
                        Some(false)
                    } else {
                        judge(seg, e, c.bar_radius + c.tendon_radius)
                    };
                    out.put(pair, v);
                }
            }
            for (k, other) in straight.iter().enumerate().skip(j + 1) {
                let pair = (Part::Tendon(j), Part::Tendon(k));
                let Some((f2, to2)) = *other else {
                    out.put(pair, Some(false));
                    continue;
                };
                let shared = [f, to].iter().any(|n| *n == f2 || *n == to2);
                let v = if shared || net.tendons[k].layer != t.layer {
                    Some(false)
                } else {
                    judge(seg, [pos[f2], pos[to2]], 2.0 * c.tendon_radius)
                };
                out.put(pair, v);
            }
        }
        out
    }

    /// Test 2: random configurations of random planar layouts: with zero
    /// radii the hits are the crossings found by solving for the crossing
    /// point, with radii the brute-force distances; layers exclude pairs.
    #[test]
    fn planar_hits_match_independent_checks() {
        let mut rnd = crate::util::test_rng(9);
        let (mut hits, mut pairs, mut layered) = (0, 0, 0);
        for trial in 0..300 {
            let net = random_planar(&mut rnd, trial % 2 == 1);
            let q: Vec<f64> = (0..net.n()).map(|_| std::f64::consts::PI * rnd()).collect();
            let c = if trial % 3 == 0 {
                Clearance {
                    bar_radius: 0.02 * (rnd() + 1.0),
                    tendon_radius: 0.01 * (rnd() + 1.0),
                }
            } else {
                Clearance {
                    bar_radius: 0.0,
                    tendon_radius: 0.0,
                }
            };
            let want = expected_planar(&net, &q, &c);
            pairs += want.yes.len() + want.no.len();
            let any = AnyNetwork::Planar(net.clone());
            hits += check(&any, &q, &c, &want);
            // one layer for everything: the pairs the layers kept apart
            // are checked again
            if trial % 2 == 1 {
                let mut flat = net.clone();
                flat.chains.iter_mut().for_each(|ch| ch.layer = 7);
                flat.tendons.iter_mut().for_each(|t| t.layer = 7);
                let want2 = expected_planar(&flat, &q, &c);
                layered += want2.yes.difference(&want.yes).count();
                check(&AnyNetwork::Planar(flat), &q, &c, &want2);
            }
        }
        assert!(
            hits > 100 && hits < pairs / 2,
            "{hits} hits of {pairs} pairs: the cases test little"
        );
        assert!(layered > 20, "layers excluded only {layered} hits");
    }

    /// A two-bar arm (base at the origin, bars of 1 m) stretched along x at
    /// `q = 0`, with the nodes `(x, y)` given (base nodes) and `bar_nodes`
    /// `(bar, along_fraction, across)`, and tendons between node indices.
    fn arm(
        base: &[(f64, f64)],
        bar_nodes: &[(usize, f64, f64)],
        tendons: &[(usize, usize, u32)],
    ) -> AnyNetwork {
        let bar = |name: &str| Bar {
            name: name.into(),
            length: 1.0,
            com: 0.5,
            mass: 1.0,
            inertia: 0.1,
        };
        let mut nodes: Vec<Node> = base
            .iter()
            .enumerate()
            .map(|(i, &(x, y))| Node {
                name: format!("a{i}"),
                at: NodeAt::Base { x, y },
            })
            .collect();
        for (i, &(b, f, across)) in bar_nodes.iter().enumerate() {
            nodes.push(Node {
                name: format!("n{i}"),
                at: NodeAt::Bar {
                    chain: 0,
                    bar: b,
                    along: Along::Fraction(f),
                    across,
                },
            });
        }
        let net = Network {
            name: "arm".into(),
            chains: vec![Chain {
                name: "arm".into(),
                base: [0.0, 0.0],
                bars: vec![bar("link1"), bar("link2")],
                layer: 0,
            }],
            nodes,
            tendons: tendons
                .iter()
                .enumerate()
                .map(|(j, &(from, to, layer))| Tendon {
                    name: format!("t{j}"),
                    kind: TendonKind::Straight { from, to },
                    yield_force: 100.0,
                    layer,
                })
                .collect(),
        };
        net.validate().unwrap();
        AnyNetwork::Planar(net)
    }

    const Q0: [f64; 2] = [0.0, 0.0];
    const ZERO: Clearance = Clearance {
        bar_radius: 0.0,
        tendon_radius: 0.0,
    };
    const THICK: Clearance = Clearance {
        bar_radius: 0.02,
        tendon_radius: 0.005,
    };
    const LINK1: Part = Part::Bar { chain: 0, bar: 0 };
    const LINK2: Part = Part::Bar { chain: 0, bar: 1 };

    fn pairs(net: &AnyNetwork, q: &[f64], c: &Clearance) -> Vec<(Part, Part)> {
        let hits = interferences(net, q, c);
        assert_eq!(interferes(net, q, c), !hits.is_empty());
        hits.iter().map(|h| (h.a, h.b)).collect()
    }

    /// Test 3: hand-built planar cases.
    #[test]
    fn planar_interference_hand_built_cases() {
        // straight across link1 at x = 0.5: a crossing, distance 0
        let across = arm(&[(0.5, -0.5), (0.5, 0.5)], &[], &[(0, 1, 0)]);
        for c in [ZERO, THICK] {
            let hits = interferences(&across, &Q0, &c);
            assert_eq!(
                hits,
                vec![Hit {
                    a: Part::Tendon(0),
                    b: LINK1,
                    distance: 0.0
                }]
            );
        }
        // the same tendon on another layer
        let other = arm(&[(0.5, -0.5), (0.5, 0.5)], &[], &[(0, 1, 1)]);
        assert_eq!(pairs(&other, &Q0, &THICK), vec![]);
        // ... unless the chain is on that layer too
        let mut same = other.clone();
        if let AnyNetwork::Planar(n) = &mut same {
            n.chains[0].layer = 1;
        }
        assert_eq!(pairs(&same, &Q0, &THICK), vec![(Part::Tendon(0), LINK1)]);
        // passing 0.02 m above link2: only with radii of more than 0.02 in sum
        let above = arm(&[(1.5, 0.02), (1.7, 0.5)], &[], &[(0, 1, 0)]);
        assert_eq!(pairs(&above, &Q0, &ZERO), vec![]);
        assert_eq!(pairs(&above, &Q0, &THICK), vec![(Part::Tendon(0), LINK2)]);
        let hits = interferences(&above, &Q0, &THICK);
        assert!((hits[0].distance - 0.02).abs() < 1e-12, "{hits:?}");
        // an anchor touching link2 (not attached to it): a touch counts
        let touch = arm(&[(1.5, 0.0), (1.7, 0.5)], &[], &[(0, 1, 0)]);
        assert_eq!(pairs(&touch, &Q0, &ZERO), vec![(Part::Tendon(0), LINK2)]);

        // an X of two tendons above the arm
        let x = arm(
            &[(0.2, 0.3), (0.8, 0.9), (0.2, 0.9), (0.8, 0.3)],
            &[],
            &[(0, 1, 0), (2, 3, 0)],
        );
        for c in [ZERO, THICK] {
            assert_eq!(pairs(&x, &Q0, &c), vec![(Part::Tendon(0), Part::Tendon(1))]);
        }
        let x_layers = arm(
            &[(0.2, 0.3), (0.8, 0.9), (0.2, 0.9), (0.8, 0.3)],
            &[],
            &[(0, 1, 0), (2, 3, 1)],
        );
        assert_eq!(pairs(&x_layers, &Q0, &THICK), vec![]);
        // two tendons from one node (a V), also with radii: attached, not crossing
        let v = arm(
            &[(0.5, 0.5), (0.2, 0.9), (0.8, 0.9)],
            &[],
            &[(0, 1, 0), (0, 2, 0)],
        );
        for c in [ZERO, THICK] {
            assert_eq!(pairs(&v, &Q0, &c), vec![]);
        }
        // a V meeting at two different nodes at the same point (the tip of
        // link1 and the joint of link2)
        let v2 = arm(
            &[(0.5, 0.5), (1.5, 0.5)],
            &[(0, 1.0, 0.0), (1, 0.0, 0.0)],
            &[(0, 2, 0), (1, 3, 0)],
        );
        assert_eq!(pairs(&v2, &Q0, &THICK), vec![]);

        // a node in the middle of link1: attached there, leaves it
        let mid = arm(&[(0.3, 0.5)], &[(0, 0.5, 0.0)], &[(0, 1, 0)]);
        assert_eq!(pairs(&mid, &Q0, &THICK), vec![]);
        // ... but a tendon from it to link2's side passes link2 when close
        let mid2 = arm(&[(1.5, 0.01)], &[(0, 0.5, 0.0)], &[(0, 1, 0)]);
        assert_eq!(pairs(&mid2, &Q0, &THICK), vec![(Part::Tendon(0), LINK2)]);
        // a node at the elbow (link1's tip) is attached to both bars
        let elbow = arm(&[(1.2, 0.4)], &[(0, 1.0, 0.0)], &[(0, 1, 0)]);
        assert_eq!(pairs(&elbow, &Q0, &THICK), vec![]);
        // an anchor at the base pivot is attached to link1
        let pivot = arm(&[(0.0, 0.0), (0.3, 0.4)], &[], &[(0, 1, 0)]);
        assert_eq!(pairs(&pivot, &Q0, &THICK), vec![]);

        // a node on a standoff 5 mm above link1 (within THICK's 25 mm):
        // leaving upwards is the attachment, crossing down through link1 is not
        let up = arm(&[(0.5, 0.5)], &[(0, 0.5, 0.005)], &[(1, 0, 0)]);
        let down = arm(&[(0.6, -0.5)], &[(0, 0.5, 0.005)], &[(1, 0, 0)]);
        for c in [ZERO, THICK] {
            assert_eq!(pairs(&up, &Q0, &c), vec![]);
            assert_eq!(pairs(&down, &Q0, &c), vec![(Part::Tendon(0), LINK1)]);
        }
        // a standoff 0.15 m off (beyond the clearance): the usual rule, so
        // a tendon running back to within 1 cm of link1 hits it
        let far = arm(&[(0.9, 0.01)], &[(0, 0.5, 0.15)], &[(1, 0, 0)]);
        assert_eq!(pairs(&far, &Q0, &ZERO), vec![]);
        assert_eq!(pairs(&far, &Q0, &THICK), vec![(Part::Tendon(0), LINK1)]);

        // a degenerate tendon (both nodes at link1's tip at q = 0) is skipped
        let degenerate = arm(
            &[(1.0, 0.0), (0.5, 0.5)],
            &[(0, 1.0, 0.0)],
            &[(0, 2, 0), (1, 2, 0)],
        );
        assert_eq!(pairs(&degenerate, &Q0, &THICK), vec![]);
        // pulley tendons are not segments
        let mut pulley = across.clone();
        if let AnyNetwork::Planar(n) = &mut pulley {
            n.tendons[0].kind = TendonKind::Pulley {
                chain: 0,
                radii: vec![0.1, 0.1],
            };
        }
        assert_eq!(pairs(&pulley, &Q0, &THICK), vec![]);
        // the arm folded back onto itself: link2 lies over link1, bars never pair
        assert_eq!(pairs(&v, &[0.0, std::f64::consts::PI], &THICK), vec![]);
    }

    /// Test 3 in 3-D: a bar pinned at the origin along x, a tendon passing
    /// it at a given height.
    #[test]
    fn spatial_interference_hand_built_cases() {
        let net = |z: f64| {
            AnyNetwork::Spatial(SpatialNetwork {
                name: "pin".into(),
                bars: vec![SpatialBar {
                    name: "b".into(),
                    mount: Mount::Pinned { pivot: [0.0; 3] },
                    length: 1.0,
                    com: 0.5,
                    mass: 1.0,
                    inertia: 0.1,
                }],
                nodes: vec![
                    SpatialNode {
                        name: "l".into(),
                        at: SpatialNodeAt::Base([0.5, -1.0, z]),
                    },
                    SpatialNode {
                        name: "r".into(),
                        at: SpatialNodeAt::Base([0.5, 1.0, z]),
                    },
                    SpatialNode {
                        name: "g".into(),
                        at: SpatialNodeAt::Base([0.0, 0.0, 0.0]),
                    },
                    SpatialNode {
                        name: "m".into(),
                        at: SpatialNodeAt::Bar {
                            bar: 0,
                            along: Along::Fraction(0.5),
                        },
                    },
                ],
                tendons: vec![
                    SpatialTendon {
                        name: "across".into(),
                        from: 0,
                        to: 1,
                        yield_force: 1.0,
                    },
                    // from the pivot and from the middle of the bar: attached
                    SpatialTendon {
                        name: "pivot".into(),
                        from: 2,
                        to: 0,
                        yield_force: 1.0,
                    },
                    SpatialTendon {
                        name: "mid".into(),
                        from: 3,
                        to: 1,
                        yield_force: 1.0,
                    },
                ],
                home: None,
            })
        };
        let bar = Part::Bar { chain: 0, bar: 0 };
        let q = [0.0, 0.0];
        let c = |r: f64| Clearance {
            bar_radius: r,
            tendon_radius: 0.0,
        };
        // through the bar: a touch even with zero radii
        // (`pivot` and `mid` share a node with `across`, and are attached
        // to the bar at its pivot and its middle)
        let hits = interferences(&net(0.0), &q, &c(0.0));
        assert_eq!(
            hits,
            vec![Hit {
                a: Part::Tendon(0),
                b: bar,
                distance: 0.0
            }]
        );
        // 0.1 m above the bar: a hit when the radii add up to more
        let hits = interferences(&net(0.1), &q, &c(0.11));
        assert_eq!(
            hits.iter().map(|h| (h.a, h.b)).collect::<Vec<_>>(),
            vec![(Part::Tendon(0), bar)]
        );
        assert!((hits[0].distance - 0.1).abs() < 1e-12);
        assert!(!interferes(&net(0.1), &q, &c(0.09)));
        // pointing the bar along y (φ = 90°), `across` runs beside it at x = 0.5
        assert!(!interferes(
            &net(0.0),
            &[0.0, std::f64::consts::FRAC_PI_2],
            &c(0.4)
        ));
        assert!(interferes(
            &net(0.0),
            &[0.0, std::f64::consts::FRAC_PI_2],
            &c(0.6)
        ));
    }

    /// The network files read and write `layer` on chains and tendons (only
    /// when non-zero), and refuse it on 3-D tendons.
    #[test]
    fn interference_layers_in_network_files() {
        use crate::model::file::{parse_any, parse_network, to_toml};
        let src = r#"
name = "layered"
[[chains]]
name = "arm"
layer = 2
[[chains.bars]]
name = "link"
length = 1.0
[[nodes]]
name = "a"
base = [0.5, -0.5]
[[nodes]]
name = "b"
base = [0.5, 0.5]
[[tendons]]
name = "t1"
from = "a"
to = "b"
layer = 3
[[tendons]]
name = "t2"
from = "a"
to = "b"
"#;
        let net = parse_network(src, "test", "x").unwrap();
        assert_eq!(net.chains[0].layer, 2);
        assert_eq!((net.tendons[0].layer, net.tendons[1].layer), (3, 0));
        let text = to_toml(&net);
        assert_eq!(text.matches("layer = ").count(), 2, "{text}");
        assert_eq!(parse_network(&text, "again", "x").unwrap(), net);
        // `t1` is on its own layer, `t2` on the chain's other: neither crosses the bar
        let any = AnyNetwork::Planar(net.clone());
        assert!(!interferes(&any, &[0.0], &ZERO));
        // the built-ins have no layers and write none
        for name in crate::model::builtin::names() {
            let b = crate::model::builtin::by_name(name).unwrap();
            assert!(!to_toml(&b).contains("layer"), "{name}");
        }
        let bad = src.replace("layer = 3", "layer = -1");
        assert!(parse_network(&bad, "neg", "x").is_err());
        let spatial = r#"
[[bars]]
name = "b"
mount = "pinned"
ends = [[0.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
[[nodes]]
name = "g"
base = [1.0, 0.0, 0.0]
[[nodes]]
name = "top"
bar = "b"
along_fraction = 1.0
[[tendons]]
name = "t"
from = "g"
to = "top"
layer = 1
"#;
        let e = parse_any(spatial, "s", "x").unwrap_err().to_string();
        assert!(e.contains("`layer` is for planar networks"), "{e}");
        assert!(parse_any(&spatial.replace("layer = 1\n", ""), "s", "x").is_ok());
    }

    /// `interferes` on plant2's home pose takes no buffer (at most 16 bars
    /// and 32 nodes live on the stack) and multibody networks give no hits.
    #[test]
    fn interference_of_builtins() {
        let net = AnyNetwork::Spatial(plant2(100.0));
        let home = plant2_home();
        let c = Clearance {
            bar_radius: 0.01,
            tendon_radius: 0.002,
        };
        // the tower stands: nothing interferes at its home pose with thin parts
        assert_eq!(interferences(&net, &home, &c), vec![]);
        assert!(!interferes(&net, &home, &c));
        for name in crate::model::builtin::names() {
            let n = crate::model::builtin::by_name(name).unwrap();
            let q = vec![1.0; n.n()];
            let any = AnyNetwork::Planar(n);
            assert_eq!(
                interferes(&any, &q, &c),
                !interferences(&any, &q, &c).is_empty()
            );
        }
    }
}
