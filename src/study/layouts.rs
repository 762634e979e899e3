//! Tendon layouts as a study axis (issue 6): a `[layouts]` table names a base
//! network (its bars and nodes; its own tendons are not used) and candidate
//! tendons, and asks for every network of `size` of them (`C(K, m)` for `K`
//! candidates), every size in `sizes = [lo, hi]`, or the hand-picked `sets`.
//! Each layout becomes one network of [`super::Study::networks`], one index of
//! the `layout` axis ([`super::AxisClass::Network`]), so every backend
//! evaluates it unchanged. A layout is named by its tendons, `c1+c4+c7`.
//!
//! ```toml
//! [layouts]
//! base = "plant1"                 # built-in or network TOML (relative to the study)
//! size = 3                        # or sizes = [3, 4], or sets = [["a", "b", "c"], ...]
//! [[layouts.candidates]]
//! from = "po1"                    # a straight tendon between two nodes of the base
//! to = "p3"
//! [[layouts.candidates]]
//! name = "elbow"                  # optional; default `FROM-TO` or `CHAIN:r0/r1/…`
//! chain = "left"                  # a pulley routing: signed radius per joint
//! radii = [0.1, 0.0]
//! yield = 80.0                    # optional; else the study's or base's yield
//! ```

use crate::model::{Network, Tendon, TendonKind};
use serde::{Deserialize, Serialize};

/// Largest number of layouts one study may generate.
pub const MAX_LAYOUTS: u64 = 1_000_000;

#[derive(Debug, Deserialize, Serialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct LayoutsFile {
    pub base: String,
    #[serde(default)]
    pub candidates: Vec<CandidateFile>,
    pub size: Option<usize>,
    pub sizes: Option<[usize; 2]>,
    pub sets: Option<Vec<Vec<String>>>,
}

#[derive(Debug, Deserialize, Serialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct CandidateFile {
    pub name: Option<String>,
    pub from: Option<String>,
    pub to: Option<String>,
    pub chain: Option<String>,
    pub radii: Option<Vec<f64>>,
    #[serde(rename = "yield")]
    pub yield_force: Option<f64>,
}

/// `C(k, m)` (saturating).
pub fn binomial(k: u64, m: u64) -> u64 {
    if m > k {
        return 0;
    }
    let m = m.min(k - m);
    let mut c: u128 = 1;
    for i in 0..m {
        c = c * (k - i) as u128 / (i + 1) as u128;
        if c > u64::MAX as u128 {
            return u64::MAX;
        }
    }
    c as u64
}

/// Every `m`-subset of `0..k` in lexicographic order.
pub fn combinations(k: usize, m: usize) -> Vec<Vec<usize>> {
    let mut out = Vec::new();
    if m > k {
        return out;
    }
    let mut c: Vec<usize> = (0..m).collect();
    loop {
        out.push(c.clone());
        // The rightmost index that can still move right.
        let Some(i) = (0..m).rev().find(|&i| c[i] < k - m + i) else {
            return out;
        };
        c[i] += 1;
        for j in i + 1..m {
            c[j] = c[j - 1] + 1;
        }
    }
}

fn fmt_radius(r: f64) -> String {
    let s = format!("{r}");
    s.trim_end_matches(".0").to_string()
}

fn nearest_note(name: &str, options: &[String]) -> String {
    match crate::util::nearest(name, options.iter().map(String::as_str)) {
        Some(n) => format!("; did you mean `{n}`?"),
        None => String::new(),
    }
}

/// The candidate tendons of `file` on `base`, checked: every node and chain
/// exists, no candidate repeats another (same name, same node pair in either
/// direction, or same pulley routing).
pub fn candidates(
    base: &Network,
    file: &LayoutsFile,
    default_yield: f64,
) -> Result<Vec<Tendon>, String> {
    if file.candidates.is_empty() {
        return Err("[layouts] lists no `[[layouts.candidates]]`".into());
    }
    let node_names: Vec<String> = base.nodes.iter().map(|n| n.name.clone()).collect();
    let chain_names: Vec<String> = base.chains.iter().map(|c| c.name.clone()).collect();
    let mut out: Vec<Tendon> = Vec::new();
    for (i, c) in file.candidates.iter().enumerate() {
        let at = format!("layouts.candidates[{i}]");
        let node = |n: &str| -> Result<usize, String> {
            base.find_node(n).ok_or_else(|| {
                format!(
                    "{at}: unknown node `{n}` in base network `{}` (nodes: {}){}",
                    base.name,
                    node_names.join(", "),
                    nearest_note(n, &node_names)
                )
            })
        };
        let (kind, default_name) = match (&c.from, &c.to, &c.chain, &c.radii) {
            (Some(f), Some(t), None, None) => {
                let (a, b) = (node(f)?, node(t)?);
                if a == b {
                    return Err(format!(
                        "{at}: `from` and `to` are both `{f}`, a zero-length tendon"
                    ));
                }
                (TendonKind::Straight { from: a, to: b }, format!("{f}-{t}"))
            }
            (None, None, Some(ch), Some(r)) => {
                let ci = base.find_chain(ch).ok_or_else(|| {
                    format!(
                        "{at}: unknown chain `{ch}` in base network `{}` (chains: {}){}",
                        base.name,
                        chain_names.join(", "),
                        nearest_note(ch, &chain_names)
                    )
                })?;
                let name = format!(
                    "{ch}:{}",
                    r.iter()
                        .map(|v| fmt_radius(*v))
                        .collect::<Vec<_>>()
                        .join("/")
                );
                (
                    TendonKind::Pulley {
                        chain: ci,
                        radii: r.clone(),
                    },
                    name,
                )
            }
            _ => {
                return Err(format!(
                    "{at}: give `from` and `to` (a straight tendon) or `chain` and `radii` (a pulley routing)"
                ))
            }
        };
        let name = c.name.clone().unwrap_or(default_name);
        if name.is_empty() || name.contains(['+', ',']) {
            return Err(format!(
                "{at}: tendon name `{name}` must be non-empty, without `+` or `,`"
            ));
        }
        let fy = c.yield_force.unwrap_or(default_yield);
        let t = Tendon {
            name,
            kind,
            yield_force: fy,
        };
        if let Some(j) = out
            .iter()
            .position(|o| same_tendon(o, &t) || o.name == t.name)
        {
            return Err(format!(
                "{at}: duplicate candidate `{}`: it repeats candidate {j} (`{}`){}",
                t.name,
                out[j].name,
                if out[j].name == t.name {
                    " by name"
                } else {
                    ", the same tendon"
                }
            ));
        }
        out.push(t);
    }
    Ok(out)
}

/// Same straight node pair (either direction) or same pulley routing.
fn same_tendon(a: &Tendon, b: &Tendon) -> bool {
    match (&a.kind, &b.kind) {
        (TendonKind::Straight { from: f1, to: t1 }, TendonKind::Straight { from: f2, to: t2 }) => {
            (f1 == f2 && t1 == t2) || (f1 == t2 && t1 == f2)
        }
        (
            TendonKind::Pulley {
                chain: c1,
                radii: r1,
            },
            TendonKind::Pulley {
                chain: c2,
                radii: r2,
            },
        ) => c1 == c2 && r1 == r2,
        _ => false,
    }
}

/// The subsets of candidate indices the file asks for, in order: by size,
/// then lexicographic.
pub fn subsets(file: &LayoutsFile, cands: &[Tendon]) -> Result<Vec<Vec<usize>>, String> {
    let k = cands.len();
    let sizes: Vec<usize> = match (file.size, file.sizes, &file.sets) {
        (Some(m), None, None) => vec![m],
        (None, Some([lo, hi]), None) => {
            if lo > hi {
                return Err(format!("[layouts] sizes = [{lo}, {hi}]: write [low, high]"));
            }
            (lo..=hi).collect()
        }
        (None, None, Some(sets)) => {
            if sets.is_empty() {
                return Err("[layouts] `sets` is empty".into());
            }
            let names: Vec<String> = cands.iter().map(|c| c.name.clone()).collect();
            let mut out: Vec<Vec<usize>> = Vec::new();
            for (si, s) in sets.iter().enumerate() {
                let mut idx = Vec::new();
                for n in s {
                    let i = names.iter().position(|c| c == n).ok_or_else(|| {
                        format!(
                            "[layouts] sets[{si}]: unknown candidate `{n}` (candidates: {}){}",
                            names.join(", "),
                            nearest_note(n, &names)
                        )
                    })?;
                    if idx.contains(&i) {
                        return Err(format!(
                            "[layouts] sets[{si}]: candidate `{n}` is listed twice"
                        ));
                    }
                    idx.push(i);
                }
                if idx.is_empty() {
                    return Err(format!("[layouts] sets[{si}] is empty"));
                }
                let mut sorted = idx.clone();
                sorted.sort_unstable();
                if let Some(j) = out.iter().position(|o| {
                    let mut q = o.clone();
                    q.sort_unstable();
                    q == sorted
                }) {
                    return Err(format!(
                        "[layouts] sets[{si}] repeats sets[{j}] (the same tendons)"
                    ));
                }
                out.push(idx);
            }
            return Ok(out);
        }
        _ => {
            return Err(
                "[layouts]: give exactly one of `size = M`, `sizes = [LO, HI]` or `sets = [[...], ...]`"
                    .into(),
            )
        }
    };
    let mut total = 0u64;
    for &m in &sizes {
        if m == 0 || m > k {
            return Err(format!(
                "[layouts]: size {m} needs 1 ≤ size ≤ {k} (the number of candidates)"
            ));
        }
        total = total.saturating_add(binomial(k as u64, m as u64));
    }
    if total > MAX_LAYOUTS {
        return Err(format!(
            "[layouts]: {total} layouts (more than {MAX_LAYOUTS}); use fewer candidates or sizes"
        ));
    }
    Ok(sizes.iter().flat_map(|&m| combinations(k, m)).collect())
}

/// The networks of the layouts: the base's bars and nodes with the chosen
/// tendons, named `c1+c2+…`.
pub fn networks(base: &Network, cands: &[Tendon], sets: &[Vec<usize>]) -> Vec<Network> {
    sets.iter()
        .map(|s| {
            let tendons: Vec<Tendon> = s.iter().map(|&i| cands[i].clone()).collect();
            Network {
                name: tendons
                    .iter()
                    .map(|t| t.name.as_str())
                    .collect::<Vec<_>>()
                    .join("+"),
                chains: base.chains.clone(),
                nodes: base.nodes.clone(),
                tendons,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn combinations_count_and_order() {
        for k in 0..9 {
            for m in 0..=k {
                let c = combinations(k, m);
                assert_eq!(c.len() as u64, binomial(k as u64, m as u64), "{k} {m}");
                assert!(c.windows(2).all(|w| w[0] < w[1]));
            }
        }
        assert_eq!(binomial(15, 6), 5005);
    }
}
