//! The base point of a study: `q`, `tau` and the `[torque_box]` of
//! `worst_case` and `alpha`.

use super::file::{NumberOrText, StudyFile};
use super::{Metric, StudyError, TorqueBox};
use crate::model::AnyNetwork;

/// The base point every axis adds to.
pub(super) struct BasePoint {
    pub q0: Vec<f64>,
    pub tau0: Vec<f64>,
    pub torque_box: Option<TorqueBox>,
}

/// `q` (by default the shared home pose), `tau` (by default zeros) and
/// `[torque_box]` (required by `worst_case` and `alpha`), `n` entries each.
pub(super) fn base_point(
    file: &StudyFile,
    networks: &[AnyNetwork],
    n: usize,
    metrics: &[Metric],
    shown: &str,
) -> Result<BasePoint, StudyError> {
    let bad = |message: String| StudyError::invalid(shown, message);
    let number = |e| StudyError::number(shown, e);
    let q0 = q0(file, networks, n, shown)?;
    crate::numeric::signed_all("`q`", &q0).map_err(number)?;
    let tau0 = match &file.tau {
        None => vec![0.0; n],
        Some(v) if v.len() == n => quantities("tau", v, |i| networks[0].force_kind(i), shown)?,
        Some(v) => {
            return Err(bad(format!(
                "`tau` has {} entries, the network has {n} coordinates",
                v.len()
            )))
        }
    };
    crate::numeric::signed_all("`tau`", &tau0).map_err(number)?;
    let torque_box = torque_box(file, n, shown)?;
    if torque_box.is_none() {
        if let Some(m) = metrics.iter().find(|m| m.needs().torque_box) {
            return Err(bad(format!(
                "metric `{}` needs a `[torque_box]` with `lo` and `hi` ({n} entries each)",
                m.name()
            )));
        }
    }
    Ok(BasePoint {
        q0,
        tau0,
        torque_box,
    })
}

/// `q`: numbers (rad or m, by coordinate) or text with a unit of the
/// coordinate's kind (`30deg`, `0.1m`); by default the home pose.
fn q0(
    file: &StudyFile,
    networks: &[AnyNetwork],
    n: usize,
    shown: &str,
) -> Result<Vec<f64>, StudyError> {
    let bad = |message: String| StudyError::invalid(shown, message);
    match &file.q {
        // Planar: zeros; 3-D: the home pose, which networks sharing
        // their bars share (to rounding: a network written as TOML and read
        // back has its home pose from its bars' ends, to ~1e-15).
        None => {
            let q = networks[0].default_q();
            let differs = |net: &&AnyNetwork| {
                let p = net.default_q();
                p.len() != q.len()
                    || p.iter()
                        .zip(&q)
                        .any(|(a, b)| (a - b).abs() > 1e-9 * (1.0 + b.abs()))
            };
            if let Some(other) = networks.iter().find(differs) {
                return Err(bad(format!(
                    "networks `{}` and `{}` have different home poses; give `q`",
                    networks[0].name(),
                    other.name()
                )));
            }
            Ok(q)
        }
        Some(v) if v.len() == n => quantities("q", v, |i| networks[0].coordinate_kind(i), shown),
        Some(v) => Err(bad(format!(
            "`q` has {} entries, the network has {n} coordinates",
            v.len()
        ))),
    }
}

/// The entries of `what` (`q` or `tau`): numbers in internal units, or
/// text with a unit of entry `i`'s kind (`30deg`, `0.1m`, `40N`). The
/// networks of a study share their coordinates' kinds (they share `q`).
fn quantities(
    what: &str,
    v: &[NumberOrText],
    kind: impl Fn(usize) -> crate::model::units::Kind,
    shown: &str,
) -> Result<Vec<f64>, StudyError> {
    v.iter()
        .enumerate()
        .map(|(i, a)| match a {
            NumberOrText::Number(x) => Ok(*x),
            NumberOrText::Text(s) => crate::model::units::parse_quantity(s, kind(i))
                .map_err(|e| StudyError::invalid(shown, format!("{what}[{i}]: {e}"))),
        })
        .collect()
}

/// `[torque_box]`: `lo ≤ hi`, `n ≤ 24` entries each.
fn torque_box(file: &StudyFile, n: usize, shown: &str) -> Result<Option<TorqueBox>, StudyError> {
    let bad = |message: String| StudyError::invalid(shown, message);
    let Some(b) = &file.torque_box else {
        return Ok(None);
    };
    if b.lo.len() != n || b.hi.len() != n {
        return Err(bad(format!(
            "`torque_box`: `lo` and `hi` need {n} entries each"
        )));
    }
    crate::numeric::signed_all("`torque_box.lo`", &b.lo)
        .and_then(|_| crate::numeric::signed_all("`torque_box.hi`", &b.hi))
        .map_err(|e| StudyError::number(shown, e))?;
    if let Some(i) =
        (0..n).find(|&i| !(b.lo[i] <= b.hi[i]) || !b.lo[i].is_finite() || !b.hi[i].is_finite())
    {
        return Err(bad(format!(
            "`torque_box`: lo[{i}] = {} must be ≤ hi[{i}] = {}",
            b.lo[i], b.hi[i]
        )));
    }
    if n > 24 {
        return Err(bad("`torque_box` supports at most 24 coordinates".into()));
    }
    Ok(Some(TorqueBox {
        center: (0..n).map(|i| (b.lo[i] + b.hi[i]) / 2.0).collect(),
        half: (0..n).map(|i| (b.hi[i] - b.lo[i]) / 2.0).collect(),
    }))
}

/// Refuses a worst case or α* over a torque box with more than
/// 2^`MAX_BOX_DIMS` vertices for a network whose `S∞` may be solved by the
/// Chebyshev exchange (MATH.md §6: it enumerates the vertices; the facet
/// path needs none). The method depends on the rank of `G`, so every rank
/// the network can have is considered.
pub(super) fn check_box_vertices(
    networks: &[AnyNetwork],
    metrics: &[Metric],
    torque_box: Option<&TorqueBox>,
) -> Result<(), String> {
    use crate::saturation::{choose_method, Method, MAX_BOX_DIMS};
    let (Some(b), Some(metric)) = (torque_box, metrics.iter().find(|m| m.needs().torque_box))
    else {
        return Ok(());
    };
    let dims = b.half.iter().filter(|h| **h != 0.0).count();
    if dims <= MAX_BOX_DIMS {
        return Ok(());
    }
    for net in networks {
        let (n, m) = (net.n(), net.m());
        if (1..=n.min(m)).any(|r| choose_method(m, r) == Method::Chebyshev) {
            return Err(format!(
                "metric `{}`: the torque box has {dims} non-zero widths (2^{dims} vertices); network `{}` \
                 (n = {n}, m = {m}) is solved by the Chebyshev exchange, which enumerates the vertices, \
                 at most 2^{MAX_BOX_DIMS}: give at most {MAX_BOX_DIMS} components a non-zero width",
                metric.name(),
                net.name()
            ));
        }
    }
    Ok(())
}

/// `gravity`: finite, with as many components as every network's space
/// has (2 for planar networks, 3 otherwise).
pub(super) fn gravity(
    file: &StudyFile,
    networks: &[AnyNetwork],
    shown: &str,
) -> Result<Option<Vec<f64>>, StudyError> {
    let Some(g) = &file.gravity else {
        return Ok(None);
    };
    crate::numeric::signed_all("`gravity`", g).map_err(|e| StudyError::number(shown, e))?;
    for net in networks {
        if g.len() != net.space_dim() {
            return Err(StudyError::invalid(
                shown,
                format!(
                    "`gravity` has {} components; `{}` is a {} network and takes {} (m/s²)",
                    g.len(),
                    net.name(),
                    net.kind(),
                    net.space_dim()
                ),
            ));
        }
    }
    Ok(Some(g.clone()))
}
