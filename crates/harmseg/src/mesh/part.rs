//! A part of a mesh as a submesh of its own: the key that names it (its sorted faces) and the
//! maps between its vertices and the full mesh's. The Segmenter cuts parts; a cut on a part maps
//! its labels and strokes through these.

use super::topology::Mesh;
use std::hash::Hash;
use std::sync::Arc;

/// A connected piece of a part: its faces (full-mesh ids, sorted), with a hash computed once
/// (a million faces would otherwise be rehashed at every lookup).
#[derive(Debug, Clone)]
pub(crate) struct PartKey {
    faces: Arc<[usize]>,
    hash: u64,
}

impl PartKey {
    pub(crate) fn new(faces: Vec<usize>) -> Self {
        // FNV-1a-style mixing over whole words: fast, and collisions only cost a comparison.
        let mut h: u64 = 0xcbf2_9ce4_8422_2325 ^ faces.len() as u64;
        for &f in &faces {
            h = (h ^ f as u64).wrapping_mul(0x0000_0100_0000_01b3).rotate_left(5);
        }
        PartKey { faces: faces.into(), hash: h }
    }
    pub(crate) fn faces(&self) -> &[usize] {
        &self.faces
    }
    /// The faces, shared (a proposal's context keeps them without a copy).
    pub(crate) fn faces_shared(&self) -> Arc<[usize]> {
        self.faces.clone()
    }
}

impl PartialEq for PartKey {
    fn eq(&self, other: &Self) -> bool {
        self.hash == other.hash && (Arc::ptr_eq(&self.faces, &other.faces) || self.faces == other.faces)
    }
}
impl Eq for PartKey {}
impl Hash for PartKey {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        state.write_u64(self.hash);
    }
}

/// A connected piece of one part, as a submesh (its solvers are cached on their own).
#[derive(Debug)]
pub(crate) struct Region {
    pub(crate) key: PartKey,
    pub(crate) mesh: Arc<Mesh>,
    /// Submesh vertex id -> full mesh vertex id.
    pub(crate) to_full: Vec<usize>,
    /// (full id, submesh id) sorted by full id; `None` when the region is the whole mesh.
    pub(crate) from_full: Option<Vec<(usize, usize)>>,
}

impl Region {
    pub(crate) fn faces(&self) -> &[usize] {
        self.key.faces()
    }
    /// The submesh id of full-mesh vertex `v`, if it is on this region.
    pub(crate) fn to_sub(&self, v: usize) -> Option<usize> {
        match &self.from_full {
            None => (v < self.to_full.len()).then_some(v),
            Some(pairs) => pairs.binary_search_by_key(&v, |p| p.0).ok().map(|i| pairs[i].1),
        }
    }
    /// Approximate heap size in bytes (a submesh of the full mesh, or only the maps when it is the
    /// full mesh itself).
    pub(crate) fn bytes(&self, full: &Arc<Mesh>) -> usize {
        let own = 8 * (self.key.faces().len() + self.to_full.len())
            + self.from_full.as_ref().map_or(0, |p| 16 * p.len());
        if Arc::ptr_eq(&self.mesh, full) {
            own
        } else {
            own + mesh_bytes(&self.mesh)
        }
    }
}

/// Approximate heap size of a mesh: vertices, faces, edges, one-rings and their maps.
pub(crate) fn mesh_bytes(m: &Mesh) -> usize {
    m.n_vertices() * (24 + 8 + 8) + m.n_faces() * (24 + 24 + 8) + m.edges().len() * (16 + 16) + 2 * 16 * m.edges().len()
}

