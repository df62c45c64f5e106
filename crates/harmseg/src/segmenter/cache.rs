//! Typed caches of what a part needs for its strokes (its submesh, the symbolic analysis, the
//! numeric factor), with a byte budget and least-recently-used eviction (issue 8, item 3).
//!
//! Keys derive `Hash` and hold exactly what the cached value depends on: a part is its sorted list
//! of full-mesh faces; the symbolic analysis depends on the part and the formulation's kind (METHOD.md
//! 4: the pattern of `L^T L` or `L'` does not depend on the weights); the numeric factor on the
//! part, the weight kind (with sigma) and the formulation's kind. The least-squares weight W is in
//! no key: the factor of `L^T L + mu sum e_r e_r^T` does not depend on it (see `field/solver.rs`).

use crate::field::{FormulationKind, WeightKind};
use std::collections::HashMap;
use std::hash::Hash;
use crate::mesh::PartKey;

/// A weight kind as a hashable key (sigma by its bits).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) enum WeightKey {
    Uniform,
    Cotangent,
    Concavity { sigma_bits: u64 },
}

impl From<WeightKind> for WeightKey {
    fn from(k: WeightKind) -> Self {
        match k {
            WeightKind::Uniform => WeightKey::Uniform,
            WeightKind::Cotangent => WeightKey::Cotangent,
            // +0.0 and -0.0 are one key.
            WeightKind::Concavity { sigma } => WeightKey::Concavity { sigma_bits: (sigma + 0.0).to_bits() },
        }
    }
}

/// What the Segmenter caches, by what it depends on.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub(crate) enum CacheKey {
    /// The part's submesh and vertex maps.
    Region(PartKey),
    /// Pattern and symbolic Cholesky analysis.
    Symbolic(PartKey, FormulationKind),
    /// Assembled values and numeric factor.
    Solver(PartKey, WeightKey, FormulationKind),
    /// The one-ring route's factor (least squares only, `field::SolveMethod::OneRing`).
    OneRing(PartKey, WeightKey),
    /// The part's face graph for the snapping cut (`cut/snap.rs`).
    FaceGraph(PartKey),
    /// The part's coarse proxy for previews and its factor (`field/proxy.rs`), by its size.
    Proxy(PartKey, WeightKey, FormulationKind, usize),
}

struct Entry<V> {
    value: V,
    bytes: usize,
    last_used: u64,
}

/// A map with a byte budget: inserting or growing an entry evicts the least recently used ones
/// until the total is within the budget (the entry just used goes last, and goes too if it alone
/// exceeds the budget: the caller keeps its own `Arc` for the work at hand).
pub(crate) struct LruCache<K, V> {
    map: HashMap<K, Entry<V>>,
    budget: usize,
    bytes: usize,
    tick: u64,
}

impl<K: Hash + Eq + Clone, V: Clone> LruCache<K, V> {
    pub fn new(budget: usize) -> Self {
        LruCache { map: HashMap::new(), budget, bytes: 0, tick: 0 }
    }

    /// The value for `key`, marked as just used.
    pub fn get(&mut self, key: &K) -> Option<V> {
        self.tick += 1;
        let t = self.tick;
        self.map.get_mut(key).map(|e| {
            e.last_used = t;
            e.value.clone()
        })
    }

    /// Inserts (or replaces) `key` with its size, then evicts down to the budget.
    pub fn insert(&mut self, key: K, value: V, bytes: usize) {
        self.tick += 1;
        if let Some(old) = self.map.insert(key, Entry { value, bytes, last_used: self.tick }) {
            self.bytes -= old.bytes;
        }
        self.bytes += bytes;
        self.evict();
    }

    /// Records a new size for `key` (a solver grows once factored), marks it as just used, then
    /// evicts down to the budget.
    pub fn resize(&mut self, key: &K, bytes: usize) {
        self.tick += 1;
        if let Some(e) = self.map.get_mut(key) {
            e.last_used = self.tick;
            self.bytes = self.bytes - e.bytes + bytes;
            e.bytes = bytes;
        }
        self.evict();
    }

    pub fn set_budget(&mut self, budget: usize) {
        self.budget = budget;
        self.evict();
    }
    pub fn budget(&self) -> usize {
        self.budget
    }
    /// Total bytes of the entries held.
    pub fn bytes(&self) -> usize {
        self.bytes
    }
    pub fn len(&self) -> usize {
        self.map.len()
    }
    #[cfg(test)]
    pub fn is_empty(&self) -> bool {
        self.map.is_empty()
    }
    #[cfg(test)]
    pub fn contains(&self, key: &K) -> bool {
        self.map.contains_key(key)
    }
    pub fn clear(&mut self) {
        self.map.clear();
        self.bytes = 0;
    }

    fn evict(&mut self) {
        while self.bytes > self.budget {
            let Some(k) = self.map.iter().min_by_key(|(_, e)| e.last_used).map(|(k, _)| k.clone()) else {
                break;
            };
            if let Some(e) = self.map.remove(&k) {
                self.bytes -= e.bytes;
            }
        }
    }
}

/// The default cache budget: a quarter of the machine's memory (`MemTotal` in /proc/meminfo),
/// 2 GiB where that cannot be read.
pub fn default_budget() -> usize {
    let total = std::fs::read_to_string("/proc/meminfo").ok().and_then(|s| {
        s.lines()
            .find(|l| l.starts_with("MemTotal:"))
            .and_then(|l| l.split_whitespace().nth(1).and_then(|k| k.parse::<usize>().ok()))
            .map(|kib| kib.saturating_mul(1024))
    });
    match total {
        Some(b) if b > 0 => b / 4,
        _ => 2 << 30,
    }
}

#[cfg(test)]
mod tests {
    use super::LruCache;

    #[test]
    fn lru_evicts_the_least_recently_used() {
        let mut c: LruCache<&str, u32> = LruCache::new(30);
        c.insert("a", 1, 10);
        c.insert("b", 2, 10);
        c.insert("c", 3, 10);
        assert_eq!(c.get(&"a"), Some(1));
        c.insert("d", 4, 10); // over 30: b is the least recently used
        assert!(!c.contains(&"b") && c.contains(&"a") && c.contains(&"c") && c.contains(&"d"));
        assert_eq!(c.bytes(), 30);
        c.resize(&"a", 25); // a grows: c and d go, a stays (it fits alone)
        assert!(c.contains(&"a") && c.len() == 1 && c.bytes() == 25);
        c.resize(&"a", 40); // alone over the budget: it goes too
        assert!(c.is_empty() && c.bytes() == 0);
    }
}
