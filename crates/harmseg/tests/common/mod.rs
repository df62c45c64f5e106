//! Shared by the integration tests: the PSB benchmark folder and generated meshes.
#![allow(dead_code)] // each test binary uses its own part of it

use harmseg::mesh::shapes::{grid_plane, tube};
use harmseg::Mesh;
use std::path::PathBuf;

/// The PSB benchmark folder (`$HARMSEG_PSB`, else `../shared/data/psb` beside the repository),
/// or `None` with the reason printed when it holds no `off/161.off`. Under `CI=true`, where the
/// data is there, its absence fails the calling test `test` instead of skipping it.
pub fn psb(test: &str) -> Option<PathBuf> {
    let root = std::env::var_os("HARMSEG_PSB")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data/psb")));
    if root.join("off/161.off").exists() {
        return Some(root);
    }
    assert!(
        std::env::var("CI").as_deref() != Ok("true"),
        "{test}: PSB data not found at {} under CI=true (set HARMSEG_PSB)",
        root.display()
    );
    eprintln!("{test}: PSB data not found at {} (set HARMSEG_PSB): its PSB part is skipped", root.display());
    None
}

/// Two components in one mesh: a tube (16 x 20 vertices) and, 5 to the side, a 13 x 13 plane;
/// with the id of the plane's first vertex.
pub fn two_components() -> (Mesh, usize) {
    let a = tube(16, 20, 2.0, true, |_| 1.0);
    let b = grid_plane(12, 12, 1.0, 1.0);
    let off = a.n_vertices();
    let mut verts = a.vertices().to_vec();
    verts.extend(b.vertices().iter().map(|p| [p[0] + 5.0, p[1], p[2]]));
    let mut faces = a.faces().to_vec();
    faces.extend(b.faces().iter().map(|t| [t[0] + off, t[1] + off, t[2] + off]));
    (Mesh::new(verts, faces).unwrap(), off)
}

/// Shuffles `items` in place (Fisher-Yates) with a xorshift generator started at `seed`
/// (nonzero): a fixed pseudo-random order, the same on every run.
pub fn shuffle<T>(items: &mut [T], seed: u64) {
    let mut s = seed;
    for i in (1..items.len()).rev() {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        items.swap(i, (s % (i as u64 + 1)) as usize);
    }
}
