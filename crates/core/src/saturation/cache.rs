//! Prepared geometries kept across evaluations ([`PreparedCache`]): the
//! explorer asks for the same geometries again whenever only a torque moves
//! (a torque slider, a map with the same geometry axes), and a geometry's
//! preparation (`G`, its decomposition, facets or nullspace form) is most of
//! a point's cost. An entry is the very [`Prepared`] the engine would make,
//! so a map from the cache has the bits of one without it.
//!
//! The key is the caller's: the engine uses its view id and the bits of
//! every value that shapes the geometry (the network index, every
//! non-torque axis value). Bounded by [`PreparedCache::new`]'s byte budget:
//! when an insertion would pass it, the cache starts over (the working set
//! is one map's geometries, which a view asks for together).

use super::{Infeasible, Prepared};
use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

/// One prepared geometry: the network index, `G` prepared (or why not),
/// and the torque the geometry adds (gravity; empty without).
pub type PreparedPoint = (usize, Result<Prepared, Infeasible>, Vec<f64>);

#[derive(Default)]
struct Inner {
    map: HashMap<Vec<u64>, Arc<PreparedPoint>>,
    bytes: usize,
}

pub struct PreparedCache {
    inner: Mutex<Inner>,
    budget: usize,
    hits: AtomicU64,
    misses: AtomicU64,
}

impl std::fmt::Debug for PreparedCache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (entries, bytes) = self.size();
        write!(
            f,
            "PreparedCache({entries} entries, {bytes} B of {})",
            self.budget
        )
    }
}

/// About how many bytes an entry holds (its vectors and matrices).
fn footprint(p: &PreparedPoint) -> usize {
    let f = 8;
    let base = 96 + f * p.2.len();
    match &p.1 {
        Err(_) => base + 64,
        Ok(pr) => {
            let nf = pr.nullspace.as_ref().map_or(0, |nf| {
                nf.a.len() + nf.dpinv.len() + nf.pinv.len() + nf.null.len() + nf.fy.len()
            });
            base + 256
                + f * (pr.facets.normals.len()
                    + pr.facets.offsets.len()
                    + pr.ls_offset.len()
                    + pr.ls_matrix.len()
                    + pr.perp.len()
                    + nf)
        }
    }
}

impl PreparedCache {
    /// A cache of at most about `budget` bytes.
    pub fn new(budget: usize) -> PreparedCache {
        PreparedCache {
            inner: Mutex::new(Inner::default()),
            budget,
            hits: AtomicU64::new(0),
            misses: AtomicU64::new(0),
        }
    }

    /// The entry of `key`, prepared by `make` (outside the lock) when absent.
    pub fn get_or_prepare(
        &self,
        key: Vec<u64>,
        make: impl FnOnce() -> PreparedPoint,
    ) -> Arc<PreparedPoint> {
        if let Some(p) = self.inner.lock().expect("not poisoned").map.get(&key) {
            self.hits.fetch_add(1, Ordering::Relaxed);
            return p.clone();
        }
        self.misses.fetch_add(1, Ordering::Relaxed);
        let p = Arc::new(make());
        let size = footprint(&p) + 8 * key.len();
        if size <= self.budget {
            let mut inner = self.inner.lock().expect("not poisoned");
            if inner.bytes + size > self.budget {
                inner.map.clear();
                inner.bytes = 0;
            }
            if inner.map.insert(key, p.clone()).is_none() {
                inner.bytes += size;
            }
        }
        p
    }

    /// Forgets every entry (the counts stay).
    pub fn clear(&self) {
        let mut inner = self.inner.lock().expect("not poisoned");
        inner.map.clear();
        inner.bytes = 0;
    }

    /// `(entries, bytes)` held now.
    pub fn size(&self) -> (usize, usize) {
        let inner = self.inner.lock().expect("not poisoned");
        (inner.map.len(), inner.bytes)
    }

    /// Lookups answered from the cache and prepared anew, since it was made.
    pub fn counts(&self) -> (u64, u64) {
        (
            self.hits.load(Ordering::Relaxed),
            self.misses.load(Ordering::Relaxed),
        )
    }
}

/// A study's handle on a cache: the cache and the view id that separates
/// its geometries from another view's (another network, another edit).
#[derive(Clone, Debug)]
pub struct CacheView {
    pub cache: Arc<PreparedCache>,
    pub view: u64,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entry(n: usize) -> PreparedPoint {
        (
            0,
            Err(Infeasible::OutOfRange { residual: 0.0 }),
            vec![0.0; n],
        )
    }

    #[test]
    fn the_budget_bounds_the_bytes_held_and_misses_prepare_once() {
        let one = footprint(&entry(10)) + 8 * 2;
        let cache = PreparedCache::new(3 * one);
        let mut made = 0;
        for round in 0..2 {
            for i in 0..3u64 {
                cache.get_or_prepare(vec![7, i], || {
                    made += 1;
                    entry(10)
                });
            }
            assert_eq!(made, 3, "round {round}: each key prepared once");
        }
        assert_eq!(cache.counts(), (3, 3));
        assert_eq!(cache.size(), (3, 3 * one));
        // A fourth entry would pass the budget: the cache starts over.
        cache.get_or_prepare(vec![7, 3], || entry(10));
        assert_eq!(cache.size(), (1, one));
        // An entry beyond the whole budget is handed out, not kept.
        let big = cache.get_or_prepare(vec![8], || entry(10_000));
        assert_eq!(big.2.len(), 10_000);
        assert_eq!(cache.size(), (1, one));
        cache.clear();
        assert_eq!(cache.size(), (0, 0));
    }
}
