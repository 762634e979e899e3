//! Tendon layouts as a study axis: a `[layouts]` table names a base
//! network (its bars and nodes; its own tendons only with
//! `with_base_tendons = true`) and candidate
//! tendons, and asks for every network of `size` of them (`C(K, m)` for `K`
//! candidates), every size in `sizes = [lo, hi]`, or the hand-picked `sets`.
//! The base may be planar or 3-D (then candidates are straight tendons);
//! with `with_base_tendons` every layout is the base's tendons plus the
//! chosen candidates, named `BASE+c1+c4` (which extra tendons help most).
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

use crate::model::spatial::SpatialTendon;
use crate::model::{AnyNetwork, Network, Tendon, TendonKind};
use serde::{Deserialize, Serialize};

/// Largest number of layouts an exhaustive ranking lists (each is a network
/// in memory, a few KiB, and the 735 471 of `studies/codesign-arm-large.toml`
/// listed took over 4.9 GB and minutes before a point was evaluated; larger
/// spaces are the bounded search's, which streams them).
pub const MAX_LAYOUTS: u64 = 200_000;

#[derive(Debug, Deserialize, Serialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct LayoutsFile {
    /// The base network (built-in name or network TOML) the candidates are added to.
    pub base: String,
    /// Candidate tendons (`[[layouts.candidates]]`).
    #[serde(default)]
    pub candidates: Vec<CandidateFile>,
    /// Every layout of exactly `size` candidates.
    pub size: Option<usize>,
    /// Every layout of `sizes[0]` to `sizes[1]` candidates.
    pub sizes: Option<[usize; 2]>,
    /// Explicit layouts, each a list of candidate names.
    pub sets: Option<Vec<Vec<String>>>,
    /// Keep the base network's own tendons in every layout (default false).
    #[serde(default)]
    pub with_base_tendons: bool,
    /// A symmetry of the base, `"mirror-x"` (`x ↦ −x`): the bounded search
    /// bounds each mirror pair of layouts from one of them
    /// (`crate::study::symmetry`; needs `size`/`sizes`, straight candidates
    /// and a workspace that is its own mirror image).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub symmetry: Option<String>,
}

#[derive(Debug, Deserialize, Serialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct CandidateFile {
    /// The candidate's name (default `FROM-TO`, or `CHAIN:R1/R2/…` for a pulley).
    pub name: Option<String>,
    /// A straight candidate's first node.
    pub from: Option<String>,
    /// A straight candidate's second node.
    pub to: Option<String>,
    /// A pulley candidate's chain (with `radii`).
    pub chain: Option<String>,
    /// A pulley candidate's signed radius at each joint of its chain (m).
    pub radii: Option<Vec<f64>>,
    /// Its yield force (N; default the base network's).
    #[serde(rename = "yield")]
    pub yield_force: Option<f64>,
    /// Interference layer of a planar candidate (default 0,
    /// `crate::model::interference`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub layer: Option<u32>,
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
    base: &AnyNetwork,
    file: &LayoutsFile,
    default_yield: f64,
) -> Result<Vec<Tendon>, String> {
    if file.candidates.is_empty() {
        return Err("[layouts] lists no `[[layouts.candidates]]`".into());
    }
    if let AnyNetwork::Bodies(b) = base {
        return Err(format!(
            "[layouts]: `{}` is a multibody network (a CASPR model); its cables are chosen by `cable_set`, not by layouts",
            b.name
        ));
    }
    let node_names: Vec<String> = base.node_names().iter().map(|n| n.to_string()).collect();
    let kept = if file.with_base_tendons {
        base_tendons(base)
    } else {
        Vec::new()
    };
    let mut out: Vec<Tendon> = Vec::new();
    for (i, c) in file.candidates.iter().enumerate() {
        let at = format!("layouts.candidates[{i}]");
        let node = |n: &str| -> Result<usize, String> {
            base.find_node(n).ok_or_else(|| {
                format!(
                    "{at}: unknown node `{n}` in base network `{}` (nodes: {}){}",
                    base.name(),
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
                let base = base.planar().ok_or_else(|| {
                    format!(
                        "{at}: `{}` is 3-D; its candidates are straight tendons (`from`, `to`)",
                        base.name()
                    )
                })?;
                let chain_names: Vec<String> =
                    base.chains.iter().map(|c| c.name.clone()).collect();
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
        crate::model::check_name("tendon", &name).map_err(|e| format!("{at}: {e}"))?;
        if c.layer.is_some() && base.planar().is_none() {
            return Err(format!(
                "{at}: `layer` separates tendons in the plane; `{}` is 3-D, where the interference check measures distances (`[rank] bar_radius`, `tendon_radius`)",
                base.name()
            ));
        }
        let fy = c.yield_force.unwrap_or(default_yield);
        let t = Tendon {
            name,
            kind,
            yield_force: fy,
            layer: c.layer.unwrap_or(0),
        };
        if let Some(k) = kept.iter().find(|o| same_tendon(o, &t) || o.name == t.name) {
            return Err(format!(
                "{at}: candidate `{}` repeats the base's tendon `{}` (kept by `with_base_tendons`)",
                t.name, k.name
            ));
        }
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

/// Same straight node pair (either direction) or same pulley routing, on
/// the same interference layer (the same route on another layer is another
/// design: it changes which tendons may cross).
fn same_tendon(a: &Tendon, b: &Tendon) -> bool {
    if a.layer != b.layer {
        return false;
    }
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

/// Which candidate subsets a `[layouts]` table asks for.
#[derive(Clone, Debug, PartialEq)]
pub enum Subsets {
    /// Every subset of each size, by size, then lexicographic.
    Sizes(Vec<usize>),
    /// The hand-picked `sets`, in the file's order (each in its own order).
    Listed(Vec<Vec<usize>>),
}

/// Every layout a `[layouts]` table describes, without holding them: the
/// base, the candidates and which subsets; layout `i` is made on demand
/// ([`LayoutSpace::subset`], [`LayoutSpace::network`]) or streamed in order
/// ([`LayoutSpace::iter_from`]), so a bounded search over 10⁷ layouts never
/// lists them.
#[derive(Clone, Debug)]
pub struct LayoutSpace {
    pub base: AnyNetwork,
    pub candidates: Vec<Tendon>,
    pub subsets: Subsets,
    pub with_base_tendons: bool,
    /// Number of layouts.
    pub count: u64,
    /// The declared symmetry's map (`[layouts] symmetry`).
    pub mirror: Option<crate::study::symmetry::Mirror>,
}

/// Above this many layouts a bounded search streams them: the study lists
/// only the first, and only `taut run` takes it.
pub const STREAM_ABOVE: u64 = 20_000;

/// Largest number of layouts a bounded search streams.
pub const MAX_SEARCH_LAYOUTS: u64 = 100_000_000;

impl LayoutSpace {
    /// The layouts `file` asks for on `base` with the checked candidates
    /// `cands`; `limit` is the most layouts the caller will evaluate
    /// ([`MAX_LAYOUTS`] listed, [`MAX_SEARCH_LAYOUTS`] streamed).
    pub fn new(
        base: AnyNetwork,
        file: &LayoutsFile,
        cands: Vec<Tendon>,
        limit: u64,
    ) -> Result<LayoutSpace, String> {
        let subsets = plan(file, &cands, limit)?;
        let k = cands.len() as u64;
        let count = match &subsets {
            Subsets::Sizes(sizes) => sizes
                .iter()
                .fold(0u64, |t, &m| t.saturating_add(binomial(k, m as u64))),
            Subsets::Listed(sets) => sets.len() as u64,
        };
        let mirror = match file.symmetry.as_deref() {
            None => None,
            Some("mirror-x") if matches!(subsets, Subsets::Listed(_)) => {
                return Err("`symmetry` needs `size` or `sizes` (`sets` are few: list them)".into())
            }
            Some("mirror-x") => Some(crate::study::symmetry::mirror_x(
                &base,
                &cands,
                file.with_base_tendons,
            )?),
            Some(other) => {
                return Err(format!(
                    "unknown `symmetry = \"{other}\"` (known: \"mirror-x\")"
                ))
            }
        };
        Ok(LayoutSpace {
            base,
            candidates: cands,
            subsets,
            with_base_tendons: file.with_base_tendons,
            count,
            mirror,
        })
    }

    /// The candidate indices of layout `i` (`i < count`).
    pub fn subset(&self, i: u64) -> Vec<usize> {
        match &self.subsets {
            Subsets::Listed(sets) => sets[i as usize].clone(),
            Subsets::Sizes(sizes) => {
                let k = self.candidates.len();
                let mut r = i;
                for &m in sizes {
                    let c = binomial(k as u64, m as u64);
                    if r < c {
                        return unrank(k, m, r);
                    }
                    r -= c;
                }
                panic!("layout {i} of {}", self.count)
            }
        }
    }

    /// The index of the layout of candidate subset `s` (ascending), where
    /// the space has it (sizes only: listed sets are not searched by index).
    pub fn index_of(&self, s: &[usize]) -> Option<u64> {
        let Subsets::Sizes(sizes) = &self.subsets else {
            return None;
        };
        let k = self.candidates.len();
        let mut offset = 0u64;
        for &m in sizes {
            if m == s.len() {
                return Some(offset + rank_lex(k, s));
            }
            offset += binomial(k as u64, m as u64);
        }
        None
    }

    /// The index of layout `i`'s mirror image under the declared symmetry
    /// (`i` itself without one, or where the layout is its own image).
    pub fn mirror_of(&self, i: u64) -> u64 {
        match &self.mirror {
            None => i,
            Some(m) => self
                .index_of(&m.subset(&self.subset(i)))
                .expect("a mirror image has the same size"),
        }
    }

    /// Layouts `start..` in order, each as its candidate indices.
    pub fn iter_from(&self, start: u64) -> impl Iterator<Item = Vec<usize>> + '_ {
        let k = self.candidates.len();
        let mut next: Option<Vec<usize>> = (start < self.count).then(|| self.subset(start));
        let mut i = start;
        std::iter::from_fn(move || {
            let cur = next.take()?;
            i += 1;
            if i < self.count {
                next = Some(match &self.subsets {
                    Subsets::Listed(sets) => sets[i as usize].clone(),
                    // the next subset of the same size, else the first of the next size
                    Subsets::Sizes(_) => {
                        next_combination(k, &cur).unwrap_or_else(|| (0..cur.len() + 1).collect())
                    }
                });
            }
            Some(cur)
        })
    }

    /// The network of layout `i`.
    pub fn network(&self, i: u64) -> AnyNetwork {
        self.network_of(&self.subset(i))
    }

    /// The network of the candidate subset `s`: the base's bars and nodes
    /// with the chosen tendons (after the base's own with
    /// `with_base_tendons`), named `c1+c2+…` (`BASE+c1+c2+…`).
    pub fn network_of(&self, s: &[usize]) -> AnyNetwork {
        layout_network(&self.base, self.with_base_tendons, &self.candidates, s)
    }

    /// The network with every candidate (after the base's own tendons with
    /// `with_base_tendons`): each layout's tendons are some of its, in its
    /// order ([`LayoutSpace::columns_of`]), so its `G` holds every layout's
    /// columns (the layout kernel, `crate::saturation::layout`).
    pub fn full_network(&self) -> AnyNetwork {
        let all: Vec<usize> = (0..self.candidates.len()).collect();
        self.network_of(&all)
    }

    /// The columns of [`LayoutSpace::full_network`]'s `G` that layout subset
    /// `s` has, in its network's tendon order (ascending).
    pub fn columns_of(&self, s: &[usize]) -> Vec<usize> {
        // the base's own tendons first (`layout_network`), then the chosen
        let b = if self.with_base_tendons {
            self.base.m()
        } else {
            0
        };
        (0..b).chain(s.iter().map(|&c| b + c)).collect()
    }

    /// The tendons every layout has, in the first layout's order (none for
    /// fewer than two layouts): what `rank::shared_tendons` gives for the
    /// listed networks.
    pub fn shared_tendons(&self) -> Vec<String> {
        if self.count < 2 {
            return Vec::new();
        }
        let first = self.subset(0);
        let in_all = |c: usize| match &self.subsets {
            Subsets::Sizes(sizes) => sizes.iter().all(|&m| m == self.candidates.len()),
            Subsets::Listed(sets) => sets.iter().all(|s| s.contains(&c)),
        };
        let mut v: Vec<String> = if self.with_base_tendons {
            base_tendons(&self.base)
                .into_iter()
                .map(|t| t.name)
                .collect()
        } else {
            Vec::new()
        };
        v.extend(
            first
                .into_iter()
                .filter(|&c| in_all(c))
                .map(|c| self.candidates[c].name.clone()),
        );
        v
    }

    /// The candidate names of layout subset `s`, as `sets` lists them.
    pub fn names_of(&self, s: &[usize]) -> Vec<String> {
        s.iter().map(|&i| self.candidates[i].name.clone()).collect()
    }
}

/// Subset `r` (lexicographic) of the `m`-subsets of `0..k`.
pub fn unrank(k: usize, m: usize, mut r: u64) -> Vec<usize> {
    let mut out = Vec::with_capacity(m);
    let mut c = 0;
    for j in 0..m {
        loop {
            // subsets whose j-th element is c: choose the rest from c+1..k
            let with_c = binomial((k - c - 1) as u64, (m - j - 1) as u64);
            if r < with_c {
                break;
            }
            r -= with_c;
            c += 1;
        }
        out.push(c);
        c += 1;
    }
    out
}

/// The lexicographic rank of the ascending subset `s` among the
/// `|s|`-subsets of `0..k` (the inverse of [`unrank`]).
pub fn rank_lex(k: usize, s: &[usize]) -> u64 {
    let m = s.len();
    let mut r = 0u64;
    let mut c = 0;
    for (j, &x) in s.iter().enumerate() {
        // the subsets that agree before position j and have a smaller j-th element
        for v in c..x {
            r += binomial((k - v - 1) as u64, (m - j - 1) as u64);
        }
        c = x + 1;
    }
    r
}

/// The `m`-subset after `c` in lexicographic order (`None` after the last).
pub fn next_combination(k: usize, c: &[usize]) -> Option<Vec<usize>> {
    let m = c.len();
    let i = (0..m).rev().find(|&i| c[i] < k - m + i)?;
    let mut n = c.to_vec();
    n[i] += 1;
    for j in i + 1..m {
        n[j] = n[j - 1] + 1;
    }
    Some(n)
}

/// Which subsets the file asks for, checked; at most `limit` layouts.
fn plan(file: &LayoutsFile, cands: &[Tendon], limit: u64) -> Result<Subsets, String> {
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
            let mut seen: std::collections::HashMap<Vec<usize>, usize> = Default::default();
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
                // the base alone: a layout only when it keeps its tendons
                if idx.is_empty() && !file.with_base_tendons {
                    return Err(format!(
                        "[layouts] sets[{si}] is empty (the base alone is a layout with `with_base_tendons = true`)"
                    ));
                }
                let mut sorted = idx.clone();
                sorted.sort_unstable();
                if let Some(j) = seen.get(&sorted) {
                    return Err(format!(
                        "[layouts] sets[{si}] repeats sets[{j}] (the same tendons)"
                    ));
                }
                seen.insert(sorted, si);
                out.push(idx);
            }
            return Ok(Subsets::Listed(out));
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
        // Size 0 is the base network alone, a layout only when it keeps its tendons.
        let lo = usize::from(!file.with_base_tendons);
        if m < lo || m > k {
            return Err(format!(
                "[layouts]: size {m} needs {lo} ≤ size ≤ {k} (the number of candidates{})",
                if lo == 0 {
                    ""
                } else {
                    "; size 0 with `with_base_tendons = true`"
                }
            ));
        }
        total = total.saturating_add(binomial(k as u64, m as u64));
    }
    if total > limit {
        return Err(if limit < MAX_SEARCH_LAYOUTS {
            format!(
                "[layouts]: {total} layouts (more than {limit} listed for an exhaustive ranking); \
                 use fewer candidates or sizes, or rank with the bounded search (`[rank] search = \"bounded\"`, \
                 objectives alpha, worst_case, max_s_inf; up to {MAX_SEARCH_LAYOUTS} layouts)"
            )
        } else {
            format!("[layouts]: {total} layouts (more than {limit}); use fewer candidates or sizes")
        });
    }
    Ok(Subsets::Sizes(sizes))
}

/// The base's own tendons as candidates (3-D ones as straight tendons).
fn base_tendons(base: &AnyNetwork) -> Vec<Tendon> {
    match base {
        AnyNetwork::Bodies(_) => unreachable!("candidates() refuses a multibody base"),
        AnyNetwork::Planar(n) => n.tendons.clone(),
        AnyNetwork::Spatial(n) => n
            .tendons
            .iter()
            .map(|t| Tendon {
                name: t.name.clone(),
                kind: TendonKind::Straight {
                    from: t.from,
                    to: t.to,
                },
                yield_force: t.yield_force,
                layer: 0,
            })
            .collect(),
    }
}

/// The network of one layout: `base`'s bars and nodes with the tendons
/// `cands[s]` (after the base's own with `with_base`), named `c1+c2+…`
/// (`BASE+c1+c2+…`).
fn layout_network(base: &AnyNetwork, with_base: bool, cands: &[Tendon], s: &[usize]) -> AnyNetwork {
    let chosen: Vec<Tendon> = s.iter().map(|&i| cands[i].clone()).collect();
    let mut parts: Vec<&str> = chosen.iter().map(|t| t.name.as_str()).collect();
    let mut tendons = Vec::new();
    if with_base {
        parts.insert(0, base.name());
        tendons = base_tendons(base);
    }
    let name = parts.join("+");
    tendons.extend(chosen.iter().cloned());
    match base {
        AnyNetwork::Planar(b) => AnyNetwork::Planar(Network {
            name,
            chains: b.chains.clone(),
            nodes: b.nodes.clone(),
            tendons,
        }),
        AnyNetwork::Spatial(b) => {
            let mut net = b.clone();
            net.name = name;
            net.tendons = tendons
                .into_iter()
                .map(|t| match t.kind {
                    TendonKind::Straight { from, to } => SpatialTendon {
                        name: t.name,
                        from,
                        to,
                        yield_force: t.yield_force,
                    },
                    TendonKind::Pulley { .. } => {
                        unreachable!("candidates() refuses pulleys on a 3-D base")
                    }
                })
                .collect();
            AnyNetwork::Spatial(net)
        }
        AnyNetwork::Bodies(_) => unreachable!("candidates() refuses a multibody base"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unrank_rank_and_next_walk_the_combinations_in_order() {
        for k in 1..9 {
            for m in 1..=k {
                let all = combinations(k, m);
                for (r, c) in all.iter().enumerate() {
                    assert_eq!(&unrank(k, m, r as u64), c, "{k} {m} {r}");
                    assert_eq!(rank_lex(k, c), r as u64, "{k} {m} {c:?}");
                    assert_eq!(next_combination(k, c).as_ref(), all.get(r + 1));
                }
            }
        }
    }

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
