//! The mesh the method works on (METHOD.md's manifold triangle mesh) and how a user's file
//! becomes one: [`Mesh`] with its edges, one-rings and components (`topology`), the repair on
//! load and the maps back to the file (`repair`, `origin`), the vertex normals (METHOD.md 1), the
//! shortest paths along edges (`dijkstra`), parts as submeshes (`part`) and generated test
//! shapes (`shapes`).

pub(crate) mod dijkstra;
pub mod normals;
pub mod origin;
pub(crate) mod part;
pub mod repair;
pub mod shapes;
pub mod topology;

pub use normals::vertex_normals;
pub use origin::{LoadOptions, Origin, RepairReport, NONE};
pub use repair::{repair, COLLAPSE_RATIO};
pub use topology::{face_areas, norm_of, Mesh, NO_FACE};
pub(crate) use topology::{cross, dot, norm, sub};
pub(crate) use dijkstra::{distances, nearest_source, shortest_path_in, RadixHeap, Workspace};
pub(crate) use part::{mesh_bytes, PartKey, Region};
