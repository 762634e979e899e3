//! Level curves `{(x, y) : f(x, y) = c}` of a gridded field, in axis units.
//!
//! Marching squares with linear interpolation along cell edges (the
//! `contour` crate, a port of d3-contour). d3 pads the grid with −∞ so that
//! every curve closes around the region `f ≥ c`; where that region meets the
//! grid's edge the ring runs half a cell outside the data. Those pieces are
//! not level curves, so each ring is clipped to the data rectangle. A NaN
//! (infeasible) point compares below every level, which would trace the
//! border of the infeasible region: segments in a cell with a NaN corner are
//! dropped too. What is left lies where the bilinear-on-edges interpolant of
//! the data equals `c`, so a curve point is within one grid step of the
//! true level set of a smooth field.

use super::slice::Grid2;

/// The level curves of one level: polylines of `(x, y)` in axis units.
#[derive(Clone, Debug, PartialEq)]
pub struct LevelCurve {
    pub level: f64,
    pub paths: Vec<Vec<[f64; 2]>>,
}

impl LevelCurve {
    pub fn points(&self) -> impl Iterator<Item = &[f64; 2]> {
        self.paths.iter().flatten()
    }
}

/// Clips the segment `p → q` to `[lo, hi]²` (Liang–Barsky): the kept part
/// and whether its end is `q` itself; `None` if the segment is outside.
fn clip(
    p: [f64; 2],
    q: [f64; 2],
    lo: [f64; 2],
    hi: [f64; 2],
) -> Option<([f64; 2], [f64; 2], bool)> {
    let d = [q[0] - p[0], q[1] - p[1]];
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for k in 0..2 {
        // den < 0: the segment enters through this side at t; den > 0: it leaves.
        for (num, den) in [(p[k] - lo[k], -d[k]), (hi[k] - p[k], d[k])] {
            if den == 0.0 {
                if num < 0.0 {
                    return None;
                }
            } else {
                let t = num / den;
                if den < 0.0 {
                    t0 = t0.max(t);
                } else {
                    t1 = t1.min(t);
                }
            }
        }
    }
    if t0 > t1 {
        return None;
    }
    let at = |t: f64| [p[0] + t * d[0], p[1] + t * d[1]];
    let a = if t0 == 0.0 { p } else { at(t0) };
    let b = if t1 == 1.0 { q } else { at(t1) };
    Some((a, b, t1 == 1.0))
}

/// The level curves of `grid` at each of `levels` (in the field's stored
/// units, e.g. `S = 0.2`), in axis units. A grid with fewer than two values
/// along an axis has no curves.
pub fn level_curves(grid: &Grid2, levels: &[f64]) -> Vec<LevelCurve> {
    let (nx, ny) = (grid.nx(), grid.ny());
    if nx < 2 || ny < 2 {
        return levels
            .iter()
            .map(|&level| LevelCurve {
                level,
                paths: Vec::new(),
            })
            .collect();
    }
    let lines = contour::ContourBuilder::new(nx, ny, true)
        .lines(&grid.z, levels)
        .expect("the grid has nx·ny values");
    // In the crate's coordinates, data point (i, j) sits at (i + ½, j + ½).
    let lo = [0.5, 0.5];
    let hi = [nx as f64 - 0.5, ny as f64 - 0.5];
    let finite_cell = |m: [f64; 2]| {
        let i = ((m[0] - 0.5).floor().max(0.0) as usize).min(nx - 2);
        let j = ((m[1] - 0.5).floor().max(0.0) as usize).min(ny - 2);
        [(i, j), (i + 1, j), (i, j + 1), (i + 1, j + 1)]
            .iter()
            .all(|&(a, b)| grid.at(a, b).is_finite())
    };
    let to_axes = |p: [f64; 2]| [grid.x.at_frac(p[0] - 0.5), grid.y.at_frac(p[1] - 0.5)];
    lines
        .into_iter()
        .map(|line| {
            let (geom, level) = line.into_inner();
            let mut paths: Vec<Vec<[f64; 2]>> = Vec::new();
            for ring in geom.0 {
                let pts: Vec<[f64; 2]> = ring.0.iter().map(|c| [c.x, c.y]).collect();
                let mut cur: Vec<[f64; 2]> = Vec::new();
                for w in pts.windows(2) {
                    let (p, q) = (w[0], w[1]);
                    let ok = p.iter().chain(q.iter()).all(|v| v.is_finite())
                        && finite_cell([(p[0] + q[0]) / 2.0, (p[1] + q[1]) / 2.0]);
                    let seg = if ok { clip(p, q, lo, hi) } else { None };
                    match seg {
                        Some((a, b, whole)) if a != b => {
                            let a_ax = to_axes(a);
                            if cur.last() != Some(&a_ax) {
                                if cur.len() > 1 {
                                    paths.push(std::mem::take(&mut cur));
                                }
                                cur.clear();
                                cur.push(a_ax);
                            }
                            cur.push(to_axes(b));
                            // A clipped end leaves the data: the path stops there.
                            if !whole {
                                paths.push(std::mem::take(&mut cur));
                            }
                        }
                        Some(_) => {}
                        None => {
                            if cur.len() > 1 {
                                paths.push(std::mem::take(&mut cur));
                            }
                            cur.clear();
                        }
                    }
                }
                if cur.len() > 1 {
                    paths.push(cur);
                }
            }
            paths.retain(|p| p.len() > 1);
            LevelCurve { level, paths }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::AxisView;

    fn axis(name: &str, lo: f64, hi: f64, n: usize) -> AxisView {
        AxisView {
            name: name.into(),
            unit: String::new(),
            values: (0..n)
                .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
                .collect(),
            labels: None,
            bind: String::new(),
            display: None,
        }
    }

    fn grid(f: impl Fn(f64, f64) -> f64) -> Grid2 {
        let (x, y) = (axis("x", -2.0, 2.0, 41), axis("y", -1.0, 3.0, 33));
        let mut z = Vec::new();
        for &yv in &y.values {
            for &xv in &x.values {
                z.push(f(xv, yv));
            }
        }
        Grid2 { x, y, z }
    }

    #[test]
    fn circle_points_lie_on_the_circle() {
        let g = grid(|x, y| (x * x + (y - 1.0) * (y - 1.0)).sqrt());
        let c = &level_curves(&g, &[1.0])[0];
        assert_eq!(c.paths.len(), 1);
        let n = c.points().count();
        assert!(n > 40, "{n} points");
        for p in c.points() {
            let r = (p[0] * p[0] + (p[1] - 1.0) * (p[1] - 1.0)).sqrt();
            assert!((r - 1.0).abs() < 0.01, "r = {r} at {p:?}");
        }
    }

    #[test]
    fn curves_stop_at_the_grid_edge_and_at_nan() {
        // f = y: the level y = 1 is a straight line across the grid, never
        // along its border.
        let g = grid(|_, y| y);
        let c = &level_curves(&g, &[1.05])[0];
        assert_eq!(c.paths.len(), 1);
        let xs: Vec<f64> = c.points().map(|p| p[0]).collect();
        assert!(c.points().all(|p| (p[1] - 1.05).abs() < 1e-9));
        let (lo, hi) = xs
            .iter()
            .fold((9.0f64, -9.0f64), |(l, h), &v| (l.min(v), h.max(v)));
        assert!(
            (lo + 2.0).abs() < 1e-9 && (hi - 2.0).abs() < 1e-9,
            "{lo} {hi}"
        );
        // A NaN column at x > 1 cuts the line and adds no curve around it.
        let g = grid(|x, y| if x > 1.0 { f64::NAN } else { y });
        let c = &level_curves(&g, &[1.05])[0];
        assert!(c
            .points()
            .all(|p| (p[1] - 1.05).abs() < 1e-9 && p[0] <= 1.0 + 1e-9));
        assert!(c.points().any(|p| p[0] > 0.8));
    }
}
