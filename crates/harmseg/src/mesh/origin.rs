//! Where a repaired mesh came from: the file's arrays and the maps both ways ([`Origin`]), what
//! the repair changed ([`RepairReport`]) and how the file was read ([`LoadOptions`]). Every label
//! or stroke a user gives or gets addresses the file; [`super::Mesh`] crosses with these maps.

/// No counterpart (a file vertex no operator face uses, a set-aside file triangle).
pub const NONE: usize = usize::MAX;

/// How a file becomes a [`super::Mesh`] (a session records them, docs/SESSION.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct LoadOptions {
    /// Refuse every defect instead of repairing it (today's validation, [`super::Mesh::new`]).
    pub strict: bool,
    /// Weld vertices at exactly the same position, in every format (default true). Off keeps
    /// the file's topology: vertices the file keeps apart stay apart.
    pub weld: bool,
}

impl Default for LoadOptions {
    fn default() -> Self {
        LoadOptions { strict: false, weld: true }
    }
}

impl LoadOptions {
    /// Today's refusals, with welding: `LoadOptions { strict: true, weld: true }`.
    pub fn strict() -> Self {
        LoadOptions { strict: true, weld: true }
    }
}

/// What the repair changed, one count per kind of repair.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub struct RepairReport {
    /// File vertices merged into an earlier vertex at exactly the same position.
    pub welded_vertices: usize,
    /// Short sides of degenerate triangles collapsed (their two nearly coincident ends merged, as
    /// welding merges equal ones), so that the surface stays closed around the triangle.
    pub collapsed_edges: usize,
    /// File vertices (not welded into another) that no triangle of the repaired mesh uses:
    /// unreferenced in the file, or used only by set-aside triangles. Dropped.
    pub unreferenced_vertices: usize,
    /// Triangles repeating a vertex or of (numerically) zero area: kept out of the operator,
    /// labelled from a neighbour.
    pub degenerate_faces: usize,
    /// Triangles with the same vertices as an earlier one: kept out, labelled as that one.
    pub duplicate_faces: usize,
    /// Edges shared by more than two triangles, split into manifold sheets.
    pub non_manifold_edges: usize,
    /// Vertices where several fans of triangles meet, split into one copy per fan (beyond
    /// the copies that the edge splits make).
    pub non_manifold_vertices: usize,
    /// Triangles re-oriented to agree with their neighbours.
    pub flipped_faces: usize,
    /// Components that cannot be oriented consistently (left as they are).
    pub non_orientable_components: usize,
    /// Edge-connected components of the repaired mesh.
    pub components: usize,
}

impl RepairReport {
    /// Whether anything was changed (welding, dropping, setting aside, splitting or flipping).
    pub fn changed(&self) -> bool {
        self.welded_vertices
            + self.collapsed_edges
            + self.unreferenced_vertices
            + self.degenerate_faces
            + self.duplicate_faces
            + self.non_manifold_edges
            + self.non_manifold_vertices
            + self.flipped_faces
            > 0
    }

    /// `(name, count)` for every repair, in the order of the module docs.
    pub fn entries(&self) -> [(&'static str, usize); 10] {
        [
            ("welded_vertices", self.welded_vertices),
            ("collapsed_edges", self.collapsed_edges),
            ("unreferenced_vertices", self.unreferenced_vertices),
            ("degenerate_faces", self.degenerate_faces),
            ("duplicate_faces", self.duplicate_faces),
            ("non_manifold_edges", self.non_manifold_edges),
            ("non_manifold_vertices", self.non_manifold_vertices),
            ("flipped_faces", self.flipped_faces),
            ("non_orientable_components", self.non_orientable_components),
            ("components", self.components),
        ]
    }
}

impl std::fmt::Display for RepairReport {
    /// `"nothing repaired"` or the non-zero repairs, e.g. `"2 duplicate faces, 1 flipped face"`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut parts = Vec::new();
        for (name, n) in self.entries() {
            if n > 0 && name != "components" {
                let name = name.replace('_', " ");
                let name = if n == 1 { name.replacen("vertices", "vertex", 1).replacen("faces", "face", 1).replacen("edges", "edge", 1).replacen("components", "component", 1) } else { name };
                parts.push(format!("{n} {name}"));
            }
        }
        if parts.is_empty() {
            write!(f, "nothing repaired")
        } else {
            write!(f, "{}", parts.join(", "))
        }
    }
}

/// The file a [`super::Mesh`] was made from, and the maps between the two.
///
/// "File triangles" are the file's faces fan-triangulated in file order (a k-gon
/// `(v0..vk-1)` gives `(v0, vi, vi+1)`, k-2 triangles); "file vertices" are the file's vertices in
/// file order. Every label array a user sees has one entry per file triangle.
#[derive(Debug, Clone, PartialEq)]
pub struct Origin {
    /// The file's vertices, in file order.
    pub file_vertices: Vec<[f64; 3]>,
    /// The file's triangles, in file order, with file vertex ids.
    pub file_faces: Vec<[usize; 3]>,
    /// File vertex -> mesh vertex ([`NONE`] when dropped; the first copy when split).
    pub vertex_to_mesh: Vec<usize>,
    /// Mesh vertex -> file vertex.
    pub vertex_to_file: Vec<usize>,
    /// File triangle -> mesh face ([`NONE`] when set aside).
    pub face_to_mesh: Vec<usize>,
    /// Mesh face -> file triangle.
    pub face_to_file: Vec<usize>,
    /// File triangle -> the mesh face whose label it takes: itself, or for a set-aside triangle
    /// its neighbour ([`NONE`] for an isolated set-aside triangle, which takes label 0).
    pub label_source: Vec<usize>,
    pub report: RepairReport,
}

impl Origin {
    /// One label per file triangle from one label per mesh face.
    pub fn labels_to_file(&self, labels: &[usize]) -> Vec<usize> {
        self.label_source.iter().map(|&f| if f == NONE { 0 } else { labels.get(f).copied().unwrap_or(0) }).collect()
    }
}
