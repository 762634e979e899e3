//! Columns of `G(q)` shared between networks that share their bars and
//! nodes: the layouts of a `[layouts]` study are one base network
//! with different subsets of the candidate tendons, and a sweep visits
//! every configuration once per layout, so each candidate's column at each
//! configuration is the same numbers thousands of times.
//!
//! A straight tendon's column depends on the chains (bases, bar lengths),
//! the placements of its two nodes, the network's size (which depends on
//! the same data) and `q` — nothing else (see [`Network::coupling_into`]).
//! [`ColumnCache`] keys its columns by those: the chains' and nodes' numbers
//! (bit for bit, compared on every use, so a network that differs in any of
//! them is never given another's columns), `q` (bit for bit) and the node
//! pair. A column taken from the cache was computed by the same code on the
//! same inputs, so `G` is the same bits as [`Network::coupling_into`] gives.
//! Pulley columns (a few subtractions) are always computed.

use super::{Along, Degenerate, Network, NodeAt, TendonKind};
use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hash, Hasher};

/// Most coordinates the cache serves (the key holds `q` inline).
pub const MAX_N: usize = 4;
/// Most cached columns (configurations × node pairs) before it starts over:
/// at most 16 MiB of columns per thread (n = 4); a 64² workspace of 15
/// candidates needs 61 440.
const MAX_ENTRIES: usize = 1 << 19;
/// Most nodes of a network the cache serves (the pair table is nodes²).
const MAX_NODES: usize = 64;

/// `q` as bits, the configuration key.
#[derive(Clone, Copy, PartialEq, Eq)]
struct QKey([u64; MAX_N]);

impl Hash for QKey {
    fn hash<H: Hasher>(&self, h: &mut H) {
        for w in self.0 {
            h.write_u64(w);
        }
    }
}

/// A multiply–rotate hash of whole words (the keys are a few f64's bits).
#[derive(Default)]
pub(crate) struct WordHasher(u64);

impl Hasher for WordHasher {
    fn write(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.write_u64(u64::from(*b));
        }
    }
    fn write_u64(&mut self, x: u64) {
        self.0 = (self.0.rotate_left(5) ^ x).wrapping_mul(0x517c_c1b7_2722_0a95);
    }
    fn finish(&self) -> u64 {
        self.0
    }
}

/// Calls `f` with every number `G`'s straight columns depend on besides
/// `q` and the tendon's nodes' indices: chain bases and bar lengths, node
/// placements (as bits, with the counts and variants), in a fixed order;
/// stops at the first `false`.
fn signature_words(net: &Network, mut f: impl FnMut(u64) -> bool) -> bool {
    let mut go = |w: u64| f(w);
    if !go(net.chains.len() as u64) {
        return false;
    }
    for c in &net.chains {
        if !(go(c.base[0].to_bits()) && go(c.base[1].to_bits()) && go(c.bars.len() as u64)) {
            return false;
        }
        for b in &c.bars {
            if !go(b.length.to_bits()) {
                return false;
            }
        }
    }
    if !go(net.nodes.len() as u64) {
        return false;
    }
    for nd in &net.nodes {
        let ok = match nd.at {
            NodeAt::Base { x, y } => go(0) && go(x.to_bits()) && go(y.to_bits()),
            NodeAt::Bar {
                chain,
                bar,
                along,
                across,
            } => {
                let (kind, v) = match along {
                    Along::Metres(v) => (1, v),
                    Along::Fraction(v) => (2, v),
                };
                go(kind)
                    && go(chain as u64)
                    && go(bar as u64)
                    && go(v.to_bits())
                    && go(across.to_bits())
            }
        };
        if !ok {
            return false;
        }
    }
    true
}

/// The straight-tendon columns of the networks with one signature, by
/// configuration and node pair.
#[derive(Default)]
pub struct ColumnCache {
    /// [`signature_words`] of the networks the columns belong to.
    signature: Vec<u64>,
    n: usize,
    nodes: usize,
    /// Configuration → its index.
    configs: HashMap<QKey, u32, BuildHasherDefault<WordHasher>>,
    /// Node pair `from · nodes + to` → its index (`u16::MAX`: none yet).
    pair_index: Vec<u16>,
    /// Per pair: the columns (`n` entries per configuration index) and
    /// which configurations hold one.
    columns: Vec<(Vec<f64>, Vec<bool>)>,
    entries: usize,
}

impl ColumnCache {
    pub fn new() -> Self {
        Self::default()
    }

    /// Whether `net` has the cached signature.
    fn matches(&self, net: &Network) -> bool {
        let mut i = 0;
        let sig = &self.signature;
        signature_words(net, |w| {
            let ok = sig.get(i) == Some(&w);
            i += 1;
            ok
        }) && i == sig.len()
    }

    /// Empties the cache and keys it to `net`.
    fn reset(&mut self, net: &Network) {
        self.signature.clear();
        let sig = &mut self.signature;
        signature_words(net, |w| {
            sig.push(w);
            true
        });
        self.n = net.n();
        self.nodes = net.nodes.len();
        self.configs.clear();
        self.pair_index.clear();
        self.pair_index.resize(self.nodes * self.nodes, u16::MAX);
        self.columns.clear();
        self.entries = 0;
    }

    /// Whether [`ColumnCache::coupling`] serves `net` (planar, `n ≤`
    /// [`MAX_N`], at most 64 nodes).
    pub fn serves(net: &Network) -> bool {
        (1..=MAX_N).contains(&net.n()) && net.nodes.len() <= MAX_NODES
    }

    /// [`Network::coupling_into`] (the same bits), straight columns taken
    /// from the cache when computed before for the same chains, nodes, `q`
    /// and node pair, and kept for later otherwise. `net` must satisfy
    /// [`ColumnCache::serves`].
    pub fn coupling(&mut self, net: &Network, q: &[f64], g: &mut [f64]) -> Result<(), Degenerate> {
        let n = net.n();
        assert!(Self::serves(net) && q.len() == n && g.len() == n * net.m());
        if !self.matches(net) || self.entries.max(self.configs.len()) > MAX_ENTRIES {
            self.reset(net);
        }
        let mut key = [0u64; MAX_N];
        for (k, v) in key.iter_mut().zip(q) {
            *k = v.to_bits();
        }
        let next = self.configs.len() as u32;
        let config = *self.configs.entry(QKey(key)).or_insert(next) as usize;
        // sin/cos and the size only when a column has to be computed.
        let mut trig = [(0.0, 0.0); MAX_N];
        let mut size = None;
        let (mut ja, mut jb) = ([[0.0; 2]; MAX_N], [[0.0; 2]; MAX_N]);
        for (j, t) in net.tendons.iter().enumerate() {
            let col = &mut g[j * n..(j + 1) * n];
            let TendonKind::Straight { from, to } = t.kind else {
                net.tendon_column(j, &trig[..n], 0.0, &mut ja[..n], &mut jb[..n], col)?;
                continue;
            };
            let slot = &mut self.pair_index[from * self.nodes + to];
            if *slot == u16::MAX {
                *slot = self.columns.len() as u16;
                self.columns.push((Vec::new(), Vec::new()));
            }
            let (data, have) = &mut self.columns[*slot as usize];
            if have.get(config) == Some(&true) {
                col.copy_from_slice(&data[config * n..(config + 1) * n]);
                continue;
            }
            let size = *size.get_or_insert_with(|| {
                for (t, v) in trig.iter_mut().zip(q) {
                    *t = v.sin_cos();
                }
                net.size()
            });
            net.tendon_column(j, &trig[..n], size, &mut ja[..n], &mut jb[..n], col)?;
            if have.len() <= config {
                have.resize(config + 1, false);
                data.resize((config + 1) * n, 0.0);
            }
            data[config * n..(config + 1) * n].copy_from_slice(col);
            have[config] = true;
            self.entries += 1;
        }
        Ok(())
    }
}
