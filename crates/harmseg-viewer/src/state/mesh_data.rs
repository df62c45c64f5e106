//! A loaded mesh with what the viewer precomputes for it (BVH, normals).

use crate::bvh::{Bvh, Hit};
use glam::Vec3;
use harmseg::Mesh;
use std::path::PathBuf;
use std::sync::Arc;

/// A loaded mesh with what the viewer precomputes for it.
pub struct MeshData {
    pub mesh: Arc<Mesh>,
    pub bvh: Arc<Bvh>,
    pub normals: Vec<[f32; 3]>,
    /// File name (or "sample teddy").
    pub name: String,
    /// The file it came from (made absolute when it was read); `None` for the generated sample.
    pub path: Option<PathBuf>,
    /// SHA-256 of that file when it was read (what a saved session records).
    pub sha256: Option<String>,
    pub center: Vec3,
    pub radius: f32,
}

impl MeshData {
    pub fn new(mesh: Mesh, name: String, path: Option<PathBuf>) -> MeshData {
        MeshData::from_arc(Arc::new(mesh), name, path)
    }

    /// [`MeshData::new`] for a mesh that is already shared (a replayed session's).
    pub fn from_arc(mesh: Arc<Mesh>, name: String, path: Option<PathBuf>) -> MeshData {
        let bvh = Bvh::new(mesh.vertices(), mesh.faces());
        let normals = harmseg::vertex_normals(&mesh)
            .iter()
            .map(|n| n.map(|c| c as f32))
            .collect();
        let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
        for p in mesh.vertices() {
            let p = Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32);
            lo = lo.min(p);
            hi = hi.max(p);
        }
        let center = 0.5 * (lo + hi);
        let radius = (0.5 * (hi - lo).length()).max(1e-6);
        MeshData {
            mesh,
            bvh: Arc::new(bvh),
            normals,
            name,
            path,
            sha256: None,
            center,
            radius,
        }
    }

    /// The mesh vertex nearest to a hit (the face's corner with the largest weight).
    pub fn hit_vertex(&self, hit: &Hit) -> usize {
        let t = self.mesh.faces()[hit.face];
        let k = (0..3).max_by(|&a, &b| hit.bary[a].total_cmp(&hit.bary[b])).unwrap_or(0);
        t[k]
    }
}
