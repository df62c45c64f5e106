//! The triangle mesh: validated arrays plus the topology every later step needs (edges, the
//! one-ring `N(i)` of METHOD.md's notation, edge-connected components).
//!
//! Validation rules are listed in `docs/CHOICES.md`; each failure is a
//! [`HarmsegError::InvalidMesh`] whose message names the face or vertex.

use crate::error::{HarmsegError, Result};
use super::origin::{LoadOptions, Origin, RepairReport, NONE};
use std::path::Path;
use std::sync::Arc;

/// No face on this side of an edge (a boundary edge).
pub const NO_FACE: usize = usize::MAX;

/// A validated, manifold-edged triangle mesh with its topology.
#[derive(Debug, Clone)]
pub struct Mesh {
    vertices: Vec<[f64; 3]>,
    faces: Vec<[usize; 3]>,
    /// Undirected edges `(a, b)`, `a < b`, sorted.
    edges: Vec<[usize; 2]>,
    /// The one or two faces of each edge; the second is [`NO_FACE`] on a boundary edge.
    edge_faces: Vec<[usize; 2]>,
    /// Edge ids of each face: (f0,f1), (f1,f2), (f2,f0).
    face_edges: Vec<[usize; 3]>,
    /// CSR one-ring: neighbours of `i` are `nbrs[nbr_offsets[i]..nbr_offsets[i+1]]`, sorted.
    nbr_offsets: Vec<usize>,
    nbrs: Vec<usize>,
    /// Edge id of each one-ring entry.
    nbr_edges: Vec<usize>,
    face_component: Vec<usize>,
    vertex_component: Vec<usize>,
    n_components: usize,
    /// The file this mesh was repaired from, when it differs from it (see [`super::repair`]).
    origin: Option<Arc<Origin>>,
    /// The options it was built with by [`Mesh::from_arrays`] / [`Mesh::load_with`] (`None`
    /// from [`Mesh::new`]).
    load_options: Option<LoadOptions>,
    /// The face across each of a face's edges, in [`Mesh::face_edges`]' order ([`NO_FACE_32`]
    /// on a boundary), built on first use ([`Mesh::flood_faces`], [`Mesh::face_neighbours`]).
    face_adjacency: std::sync::OnceLock<Vec<[u32; 3]>>,
}

/// Meshes with at least this many faces flood by union-find ([`Mesh::flood_faces`]).
pub const FLOOD_BY_UNION_FROM: usize = 100_000;

/// [`NO_FACE`] in the flat face adjacency.
const NO_FACE_32: u32 = u32::MAX;

impl Mesh {
    /// Builds and validates a mesh from `(n,3)` vertices and `(m,3)` faces (0-based indices).
    ///
    /// Errors: an index out of range, a non-finite coordinate, a face repeating a vertex, a face of
    /// zero area, a duplicate face, an edge shared by more than two faces, a vertex no face uses,
    /// an empty mesh.
    pub fn new(vertices: Vec<[f64; 3]>, faces: Vec<[usize; 3]>) -> Result<Self> {
        let n = vertices.len();
        let bad = |msg: String| Err(HarmsegError::InvalidMesh(msg));
        if n == 0 || faces.is_empty() {
            return bad(format!("the mesh is empty ({} vertices, {} faces)", n, faces.len()));
        }
        for (i, v) in vertices.iter().enumerate() {
            if !v.iter().all(|c| c.is_finite()) {
                return bad(format!("vertex {i} has a non-finite coordinate ({}, {}, {})", v[0], v[1], v[2]));
            }
        }
        let mut used = vec![false; n];
        // The first face that duplicates an earlier one, among those before the first face with
        // an index out of range (found by sorting the faces' keys, bucketed by lowest vertex).
        let first_out_of_range = faces.iter().position(|t| t.iter().any(|&v| v >= n)).unwrap_or(faces.len());
        let first_duplicate = {
            let (start, sorted) = bucketed(n, || {
                faces[..first_out_of_range].iter().enumerate().map(|(f, t)| {
                    let mut key = *t;
                    key.sort_unstable();
                    (key[0], (key[1], key[2], f))
                })
            });
            (0..n)
                .flat_map(|b| sorted[start[b]..start[b + 1]].windows(2))
                .filter(|w| (w[0].0, w[0].1) == (w[1].0, w[1].1))
                .map(|w| w[1].2)
                .min()
        };
        for (f, t) in faces.iter().enumerate() {
            for &v in t {
                if v >= n {
                    return bad(format!("face {f} has vertex index {v} out of range (the mesh has {n} vertices)"));
                }
            }
            if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
                return bad(format!("face {f} is degenerate: it repeats a vertex ({}, {}, {})", t[0], t[1], t[2]));
            }
            let c = cross(sub(vertices[t[1]], vertices[t[0]]), sub(vertices[t[2]], vertices[t[0]]));
            if dot(c, c) == 0.0 {
                return bad(format!("face {f} is degenerate: it has zero area (vertices {}, {}, {})", t[0], t[1], t[2]));
            }
            if first_duplicate == Some(f) {
                return bad(format!("face {f} duplicates an earlier face (vertices {}, {}, {})", t[0], t[1], t[2]));
            }
            for &v in t {
                used[v] = true;
            }
        }
        if let Some(v) = used.iter().position(|u| !u) {
            return bad(format!("vertex {v} is used by no face (unreferenced vertex); remove unreferenced vertices first"));
        }

        let table = EdgeTable::build(n, &faces).map_err(HarmsegError::InvalidMesh)?;
        Mesh::from_edge_table(vertices, faces, table)
    }

    /// The mesh of faces that passed [`Mesh::new`]'s face checks, from their [`EdgeTable`]: the
    /// one-rings and components, and the bow-tie check.
    pub(crate) fn from_edge_table(vertices: Vec<[f64; 3]>, faces: Vec<[usize; 3]>, table: EdgeTable) -> Result<Self> {
        let n = vertices.len();
        let bad = |msg: String| Err(HarmsegError::InvalidMesh(msg));
        let EdgeTable { edges, edge_faces, face_edges, .. } = table;

        // One-ring CSR, sorted by neighbour id.
        let mut deg = vec![0usize; n + 1];
        for &[a, b] in &edges {
            deg[a] += 1;
            deg[b] += 1;
        }
        let mut nbr_offsets = vec![0usize; n + 1];
        for v in 0..n {
            nbr_offsets[v + 1] = nbr_offsets[v] + deg[v];
        }
        let mut fill = nbr_offsets.clone();
        let mut nbrs = vec![0usize; 2 * edges.len()];
        let mut nbr_edges = vec![0usize; 2 * edges.len()];
        // Edges are sorted by (a, b): pushing b into a's list is sorted; a into b's list also comes
        // in increasing a. Interleave both by a stable two-pass fill.
        for (e, &[a, b]) in edges.iter().enumerate() {
            nbrs[fill[b]] = a;
            nbr_edges[fill[b]] = e;
            fill[b] += 1;
        }
        for (e, &[a, b]) in edges.iter().enumerate() {
            nbrs[fill[a]] = b;
            nbr_edges[fill[a]] = e;
            fill[a] += 1;
        }
        // Neighbours below v come first (from the first pass, increasing), then above (increasing).

        // Components: union-find over faces through shared edges.
        let mut parent: Vec<usize> = (0..faces.len()).collect();
        fn find(p: &mut [usize], mut x: usize) -> usize {
            while p[x] != x {
                p[x] = p[p[x]];
                x = p[x];
            }
            x
        }
        for ef in &edge_faces {
            if ef[1] != NO_FACE {
                let (ra, rb) = (find(&mut parent, ef[0]), find(&mut parent, ef[1]));
                if ra != rb {
                    parent[ra.max(rb)] = ra.min(rb);
                }
            }
        }
        let mut face_component = vec![usize::MAX; faces.len()];
        let mut root_id = vec![usize::MAX; faces.len()];
        let mut n_components = 0;
        for f in 0..faces.len() {
            let r = find(&mut parent, f);
            if root_id[r] == usize::MAX {
                root_id[r] = n_components;
                n_components += 1;
            }
            face_component[f] = root_id[r];
        }
        let mut vertex_component = vec![usize::MAX; n];
        for (f, t) in faces.iter().enumerate() {
            for &v in t {
                let c = face_component[f];
                if vertex_component[v] == usize::MAX {
                    vertex_component[v] = c;
                } else if vertex_component[v] != c {
                    // Two edge-connected pieces meet at a single vertex (a "bow tie").
                    return bad(format!(
                        "vertex {v} is non-manifold: pieces of the surface meet only at this vertex"
                    ));
                }
            }
        }
        Ok(Mesh {
            vertices,
            faces,
            edges,
            edge_faces,
            face_edges,
            nbr_offsets,
            nbrs,
            nbr_edges,
            face_component,
            vertex_component,
            n_components,
            origin: None,
            load_options: None,
            face_adjacency: std::sync::OnceLock::new(),
        })
    }

    /// The options [`Mesh::from_arrays`] or [`Mesh::load_with`] built this mesh with (`None`
    /// for [`Mesh::new`], which validates without repairing or welding).
    pub fn load_options(&self) -> Option<LoadOptions> {
        self.load_options
    }

    pub(crate) fn set_load_options(&mut self, opts: LoadOptions) {
        self.load_options = Some(opts);
    }

    pub(crate) fn set_origin(&mut self, origin: Origin) {
        self.origin = Some(Arc::new(origin));
    }

    /// The file this mesh was repaired from; `None` when the mesh is the file's triangles as
    /// they are (the maps are then the identity).
    pub fn origin(&self) -> Option<&Arc<Origin>> {
        self.origin.as_ref()
    }

    /// What the repair changed (all zero, but `components`, when nothing).
    pub fn repairs(&self) -> RepairReport {
        match &self.origin {
            Some(o) => o.report,
            None => RepairReport { components: self.n_components, ..Default::default() },
        }
    }

    /// Number of triangles in the file (what every label array counts).
    pub fn n_file_faces(&self) -> usize {
        self.origin.as_ref().map_or(self.faces.len(), |o| o.file_faces.len())
    }

    /// Number of vertices in the file (what stroke vertex ids count).
    pub fn n_file_vertices(&self) -> usize {
        self.origin.as_ref().map_or(self.vertices.len(), |o| o.file_vertices.len())
    }

    /// The file's vertices (this mesh's own when it is the file as it is).
    pub fn file_vertices(&self) -> &[[f64; 3]] {
        self.origin.as_ref().map_or(&self.vertices, |o| &o.file_vertices)
    }

    /// The file's triangles, in file order (a k-gon gives k-2 triangles in fan order).
    pub fn file_faces(&self) -> &[[usize; 3]] {
        self.origin.as_ref().map_or(&self.faces, |o| &o.file_faces)
    }

    /// One label per file triangle from one label per face of this mesh; set-aside triangles
    /// take their neighbour's label.
    pub fn labels_to_file(&self, labels: &[usize]) -> Vec<usize> {
        match &self.origin {
            Some(o) => o.labels_to_file(labels),
            None => labels.to_vec(),
        }
    }

    /// One value per file vertex from one per vertex of this mesh; a file vertex no face uses
    /// gets `fill`.
    pub fn vertex_values_to_file(&self, values: &[f64], fill: f64) -> Vec<f64> {
        match &self.origin {
            Some(o) => o.vertex_to_mesh.iter().map(|&v| if v == NONE { fill } else { values[v] }).collect(),
            None => values.to_vec(),
        }
    }

    /// One label per face of this mesh from one per file triangle.
    ///
    /// # Errors
    /// [`HarmsegError::InvalidParameter`] when `labels` does not have one entry per file triangle.
    pub fn labels_from_file(&self, labels: &[usize]) -> Result<Vec<usize>> {
        if labels.len() != self.n_file_faces() {
            return Err(HarmsegError::InvalidParameter(format!(
                "{} labels for a mesh whose file has {} triangles",
                labels.len(),
                self.n_file_faces()
            )));
        }
        Ok(match &self.origin {
            Some(o) => o.face_to_file.iter().map(|&f| labels[f]).collect(),
            None => labels.to_vec(),
        })
    }

    /// One value per vertex of this mesh from one per file vertex.
    ///
    /// # Errors
    /// [`HarmsegError::InvalidParameter`] when `values` does not have one entry per file vertex.
    pub fn vertex_values_from_file(&self, values: &[f64]) -> Result<Vec<f64>> {
        if values.len() != self.n_file_vertices() {
            return Err(HarmsegError::InvalidParameter(format!(
                "{} values for a mesh whose file has {} vertices",
                values.len(),
                self.n_file_vertices()
            )));
        }
        Ok(match &self.origin {
            Some(o) => o.vertex_to_file.iter().map(|&v| values[v]).collect(),
            None => values.to_vec(),
        })
    }

    /// The same mesh without its [`Mesh::origin`]: the repaired mesh as a file of its own.
    pub fn without_origin(&self) -> Mesh {
        Mesh { origin: None, load_options: None, ..self.clone() }
    }

    /// This mesh's vertex for a file vertex id (the first copy of a split vertex).
    ///
    /// # Errors
    /// [`HarmsegError::InvalidStroke`] when the id is out of range or names a vertex no
    /// triangle uses.
    pub fn vertex_from_file(&self, v: usize) -> Result<usize> {
        let n = self.n_file_vertices();
        if v >= n {
            return Err(HarmsegError::InvalidStroke(format!(
                "vertex {v} is out of range (the mesh has {n} vertices)"
            )));
        }
        match &self.origin {
            None => Ok(v),
            Some(o) => match o.vertex_to_mesh[v] {
                NONE => Err(HarmsegError::InvalidStroke(format!(
                    "vertex {v} is used by no face of the mesh (the repair dropped it)"
                ))),
                m => Ok(m),
            },
        }
    }

    /// Strokes in file vertex ids -> strokes in this mesh's ids.
    pub fn strokes_from_file(&self, strokes: &[Vec<usize>]) -> Result<Vec<Vec<usize>>> {
        strokes.iter().map(|s| s.iter().map(|&v| self.vertex_from_file(v)).collect()).collect()
    }

    /// The file vertex of one of this mesh's vertices.
    pub fn vertex_to_file(&self, v: usize) -> usize {
        self.origin.as_ref().map_or(v, |o| o.vertex_to_file[v])
    }

    /// The file triangle of one of this mesh's faces.
    pub fn face_to_file(&self, f: usize) -> usize {
        self.origin.as_ref().map_or(f, |o| o.face_to_file[f])
    }

    /// Writes the mesh (OBJ, OFF or PLY by extension), atomically.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<()> {
        crate::io::write_mesh(path.as_ref(), &self.vertices, &self.faces)
    }

    pub fn vertices(&self) -> &[[f64; 3]] {
        &self.vertices
    }
    pub fn faces(&self) -> &[[usize; 3]] {
        &self.faces
    }
    pub fn n_vertices(&self) -> usize {
        self.vertices.len()
    }
    pub fn n_faces(&self) -> usize {
        self.faces.len()
    }
    /// Undirected edges `(a, b)` with `a < b`, sorted.
    pub fn edges(&self) -> &[[usize; 2]] {
        &self.edges
    }
    /// The faces of each edge; the second is [`NO_FACE`] on a boundary edge.
    pub fn edge_faces(&self) -> &[[usize; 2]] {
        &self.edge_faces
    }
    /// Edge ids of a face's sides (f0,f1), (f1,f2), (f2,f0).
    pub fn face_edges(&self) -> &[[usize; 3]] {
        &self.face_edges
    }
    /// `N(i)`: the neighbours of vertex `i`, sorted by id.
    pub fn neighbours(&self, i: usize) -> &[usize] {
        &self.nbrs[self.nbr_offsets[i]..self.nbr_offsets[i + 1]]
    }
    /// Edge ids aligned with [`Mesh::neighbours`].
    pub fn neighbour_edges(&self, i: usize) -> &[usize] {
        &self.nbr_edges[self.nbr_offsets[i]..self.nbr_offsets[i + 1]]
    }
    /// CSR offsets of the one-ring (length n+1), aligned with [`Mesh::neighbours`].
    pub fn neighbour_offsets(&self) -> &[usize] {
        &self.nbr_offsets
    }
    pub fn face_component(&self) -> &[usize] {
        &self.face_component
    }
    pub fn vertex_component(&self) -> &[usize] {
        &self.vertex_component
    }
    pub fn n_components(&self) -> usize {
        self.n_components
    }
    /// The vertex nearest to the point `p` (the first of equals): a stroke point given as
    /// coordinates (the CLI's `x,y,z`, the viewer's scripted strokes).
    pub fn nearest_vertex(&self, p: [f64; 3]) -> usize {
        let d2 = |v: &[f64; 3]| (v[0] - p[0]).powi(2) + (v[1] - p[1]).powi(2) + (v[2] - p[2]).powi(2);
        (0..self.vertices.len()).min_by(|&a, &b| d2(&self.vertices[a]).total_cmp(&d2(&self.vertices[b]))).unwrap_or(0)
    }
    /// The interior edges whose two faces have different labels, with those faces: each
    /// `(edge, [f, g])` (a labeling's cut; the mesh's own boundary edges are never in it).
    /// `labels` has one label per face.
    pub fn label_boundary_edges<'a>(&'a self, labels: &'a [usize]) -> impl Iterator<Item = (usize, [usize; 2])> + 'a {
        self.edge_faces
            .iter()
            .enumerate()
            .filter(move |(_, &[f, g])| g != NO_FACE && labels[f] != labels[g])
            .map(|(e, &fg)| (e, fg))
    }
    /// The faces that use vertex `v`, in increasing order (through its edges: each edge of the
    /// one-ring names its one or two faces). The one vertex-to-face adjacency: the side marks,
    /// the snapping cut and the clients take it from here.
    pub fn vertex_faces(&self, v: usize) -> Vec<usize> {
        let mut faces: Vec<usize> = self
            .neighbour_edges(v)
            .iter()
            .flat_map(|&e| self.edge_faces[e])
            .filter(|&f| f != NO_FACE)
            .collect();
        faces.sort_unstable();
        faces.dedup();
        faces
    }
    /// The faces reached from `seeds` through shared edges without leaving `inside` (seeds
    /// outside it are not taken): a flood fill over the faces, as a mask.
    ///
    /// From [`FLOOD_BY_UNION_FROM`] faces by union-find in face order rather than a search from
    /// the seeds: the faces are joined across the edges between `inside` faces (each union by the
    /// lower root, with path halving), then the pieces of the seeds are kept. Two passes over the
    /// faces in memory order, where a breadth-first search jumps through the adjacency: half of
    /// 1,769,472 faces took 26 ms against 55 ms; on PSB 161 (27,648 faces) the search is as fast
    /// (0.21 against 0.25 ms: it visits the reached faces only) and stays. The two halves of the
    /// faces are joined on two threads, then the edges between them.
    pub fn flood_faces(&self, seeds: impl IntoIterator<Item = usize>, inside: impl Fn(usize) -> bool + Sync) -> Vec<bool> {
        use rayon::prelude::*;
        if self.faces.len() < FLOOD_BY_UNION_FROM {
            return self.flood_faces_bfs(seeds, inside);
        }
        let m = self.faces.len();
        let adj = self.face_adjacency();
        let ins: Vec<bool> = (0..m).into_par_iter().with_min_len(1 << 14).map(&inside).collect();
        let mut parent: Vec<u32> = (0..m as u32).into_par_iter().with_min_len(1 << 14).collect();
        // The two halves of the faces on two threads, each joining its own faces (the roots of
        // one half stay in it: a root is its set's lowest face); then the edges between the
        // halves, which the second half kept (few: a large mesh is numbered along space).
        let h = m / 2;
        let (lo, hi) = parent.split_at_mut(h);
        let join_within = |half: &mut [u32], base: usize, cross: &mut Vec<(u32, u32)>| {
            for f in base..base + half.len() {
                if !ins[f] {
                    continue;
                }
                for &g in &adj[f] {
                    if g != NO_FACE_32 && (g as usize) < f && ins[g as usize] {
                        if (g as usize) < base {
                            cross.push((f as u32, g));
                        } else {
                            union_in(half, base as u32, f as u32, g);
                        }
                    }
                }
            }
        };
        let ((), cross) = rayon::join(
            || join_within(lo, 0, &mut Vec::new()),
            || {
                let mut cross = Vec::new();
                join_within(hi, h, &mut cross);
                cross
            },
        );
        for (f, g) in cross {
            union(&mut parent, f, g);
        }
        let mut keep = vec![false; m];
        for f in seeds {
            if ins[f] {
                let r = union_root(&mut parent, f as u32);
                keep[r as usize] = true;
            }
        }
        let parent = &parent;
        (0..m).into_par_iter().with_min_len(1 << 14).map(|f| ins[f] && keep[find_root(parent, f as u32) as usize]).collect()
    }

    /// [`Mesh::flood_faces`] breadth first from the seeds, as it runs below
    /// [`FLOOD_BY_UNION_FROM`] faces (public, hidden, to time the two against each other).
    #[doc(hidden)]
    pub fn flood_faces_bfs(&self, seeds: impl IntoIterator<Item = usize>, inside: impl Fn(usize) -> bool) -> Vec<bool> {
        let mut reached = vec![false; self.faces.len()];
        // A queue as a list and its head: each face goes in once.
        let mut queue: Vec<u32> = Vec::new();
        for f in seeds {
            if inside(f) && !reached[f] {
                reached[f] = true;
                queue.push(f as u32);
            }
        }
        let adj = self.face_adjacency();
        let mut head = 0;
        while let Some(&f) = queue.get(head) {
            head += 1;
            for &g in &adj[f as usize] {
                if g != NO_FACE_32 && !reached[g as usize] && inside(g as usize) {
                    reached[g as usize] = true;
                    queue.push(g);
                }
            }
        }
        reached
    }
    /// The face across each of every face's edges ([`NO_FACE_32`] on a boundary), built once.
    /// Face ids fit in `u32`: 2^32 faces would take 96 GiB for their corners alone.
    /// `Segmenter::prepare` builds it beside the factor, for the flood that ends each cut.
    pub(crate) fn face_adjacency(&self) -> &[[u32; 3]] {
        self.face_adjacency.get_or_init(|| {
            (0..self.faces.len())
                .map(|f| {
                    self.face_edges[f].map(|e| {
                        let [a, b] = self.edge_faces[e];
                        let o = if a == f { b } else { a };
                        if o == NO_FACE { NO_FACE_32 } else { o as u32 }
                    })
                })
                .collect()
        })
    }
    /// The edge-connected pieces of the faces in `set`, each its sorted face list, in the order
    /// of their lowest face.
    pub fn face_pieces(&self, set: impl Fn(usize) -> bool) -> Vec<Vec<usize>> {
        self.pieces_joined(set, |_, _| true)
    }
    /// The edge-connected pieces of every label's faces (`labels`: one per face), each as its
    /// sorted faces, in the order of their lowest face: the parts' pieces in one pass.
    ///
    /// A union-find over the edges, in their order (each set's root is its lowest face), then
    /// one pass over the faces, which fills each piece in increasing order: no flood and no sort.
    /// At 885k vertices with one label: 51-68 ms, against 177-215 ms by the flood (once the flood's
    /// face adjacency was built; 309-365 ms with it).
    ///
    /// # Panics
    /// If `labels` has fewer entries than the mesh has faces.
    pub fn label_pieces(&self, labels: &[usize]) -> Vec<Vec<usize>> {
        let m = self.faces.len();
        assert!(labels.len() >= m, "label_pieces: {} labels for {m} faces", labels.len());
        let mut parent: Vec<u32> = (0..m as u32).collect();
        for &[f, g] in &self.edge_faces {
            if g != NO_FACE && labels[f] == labels[g] {
                union(&mut parent, f as u32, g as u32);
            }
        }
        let mut piece_of = vec![u32::MAX; m];
        let mut out: Vec<Vec<usize>> = Vec::new();
        for f in 0..m {
            let r = union_root(&mut parent, f as u32) as usize;
            if piece_of[r] == u32::MAX {
                piece_of[r] = out.len() as u32;
                out.push(Vec::new());
            }
            out[piece_of[r] as usize].push(f);
        }
        out
    }
    fn pieces_joined(&self, set: impl Fn(usize) -> bool, join: impl Fn(usize, usize) -> bool) -> Vec<Vec<usize>> {
        let mut seen = vec![false; self.faces.len()];
        let mut out = Vec::new();
        for f0 in 0..self.faces.len() {
            if seen[f0] || !set(f0) {
                continue;
            }
            seen[f0] = true;
            let mut piece = vec![f0];
            let mut i = 0;
            while i < piece.len() {
                let f = piece[i];
                i += 1;
                for g in self.face_neighbours(f) {
                    if !seen[g] && set(g) && join(f, g) {
                        seen[g] = true;
                        piece.push(g);
                    }
                }
            }
            piece.sort_unstable();
            out.push(piece);
        }
        out
    }
    /// Number of boundary edges (edges with one face).
    pub fn n_boundary_edges(&self) -> usize {
        self.edge_faces.iter().filter(|f| f[1] == NO_FACE).count()
    }
    /// Faces that share an edge with face `f`, in the order of its edges (from the flat
    /// adjacency [`Mesh::flood_faces`] walks).
    pub fn face_neighbours(&self, f: usize) -> impl Iterator<Item = usize> + '_ {
        self.face_adjacency()[f].iter().filter(|&&g| g != NO_FACE_32).map(|&g| g as usize)
    }
    /// Edge id of `(a, b)` if it is an edge.
    pub fn edge_id(&self, a: usize, b: usize) -> Option<usize> {
        let nb = self.neighbours(a);
        nb.binary_search(&b).ok().map(|k| self.neighbour_edges(a)[k])
    }

    /// The sub-mesh made of `faces` (ids into this mesh, increasing), with its vertices renumbered in
    /// increasing original id. Returns it with the map from its vertex ids to this mesh's.
    pub fn submesh(&self, faces: &[usize]) -> Result<(Mesh, Vec<usize>)> {
        let mut map = vec![usize::MAX; self.vertices.len()];
        for &f in faces {
            for &v in &self.faces[f] {
                map[v] = 0;
            }
        }
        let mut to_full = Vec::new();
        for (v, m) in map.iter_mut().enumerate() {
            if *m == 0 {
                *m = to_full.len();
                to_full.push(v);
            }
        }
        let verts = to_full.iter().map(|&v| self.vertices[v]).collect();
        let fs = faces.iter().map(|&f| self.faces[f].map(|v| map[v])).collect();
        Ok((Mesh::new(verts, fs)?, to_full))
    }
}

#[inline]
pub(crate) fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
#[inline]
pub(crate) fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
#[inline]
pub(crate) fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
#[inline]
pub(crate) fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

/// The area of each face of `mesh`: half the norm of `(v1 - v0) x (v2 - v0)`.
pub fn face_areas(mesh: &Mesh) -> Vec<f64> {
    let v = mesh.vertices();
    mesh.faces().iter().map(|t| 0.5 * norm(cross(sub(v[t[1]], v[t[0]]), sub(v[t[2]], v[t[0]])))).collect()
}

/// Distance between two points.
#[inline]
pub fn norm_of(a: [f64; 3], b: [f64; 3]) -> f64 {
    norm(sub(a, b))
}

/// The edges of a mesh's faces, from one pass over each vertex's corners, and whether the faces
/// are already what the repair makes ([`super::repair`]'s fast path).
pub(crate) struct EdgeTable {
    /// Undirected edges `(a, b)`, `a < b`, sorted.
    pub edges: Vec<[usize; 2]>,
    /// The one or two faces of each edge (the lower id first); [`NO_FACE`] on a boundary edge.
    pub edge_faces: Vec<[usize; 2]>,
    /// Edge ids of each face: (f0,f1), (f1,f2), (f2,f0).
    pub face_edges: Vec<[usize; 3]>,
    /// Every vertex has corners, every edge of two faces has different vertices across it (no
    /// duplicate face), and the faces around each vertex form one consistently oriented fan:
    /// nothing for the repair's steps 3-6 to do.
    pub manifold_oriented: bool,
}

impl EdgeTable {
    /// Builds the table of `faces` (indices below `n`, no face repeating a vertex). The edges of
    /// vertex `a` come from its corners: each corner's two sides give the other ends `b > a`,
    /// sorted, so the edges come out in `(a, b)` order without a global sort.
    ///
    /// # Errors
    /// The message for the first edge (in `(a, b)` order) shared by more than two faces.
    pub fn build(n: usize, faces: &[[usize; 3]]) -> std::result::Result<Self, String> {
        // The corners (3 f + s) of each vertex, increasing.
        let mut start = vec![0usize; n + 1];
        for t in faces {
            for &v in t {
                start[v + 1] += 1;
            }
        }
        for v in 0..n {
            start[v + 1] += start[v];
        }
        let mut corners = vec![0usize; 3 * faces.len()];
        {
            let mut fill = start.clone();
            for (f, t) in faces.iter().enumerate() {
                for (s, &v) in t.iter().enumerate() {
                    corners[fill[v]] = 3 * f + s;
                    fill[v] += 1;
                }
            }
        }
        let mut edges = Vec::with_capacity(3 * faces.len() / 2 + 1);
        let mut edge_faces = Vec::with_capacity(3 * faces.len() / 2 + 1);
        let mut face_edges = vec![[0usize; 3]; faces.len()];
        let mut clean = true;
        // (b, face, side) of the sides at `a` whose other end is above it.
        let mut sides: Vec<(usize, usize, usize)> = Vec::new();
        // (previous vertex, next vertex) of each corner at `a`, by previous vertex.
        let mut fan: Vec<(usize, usize)> = Vec::new();
        let mut nexts: Vec<usize> = Vec::new();
        for a in 0..n {
            let around = &corners[start[a]..start[a + 1]];
            if around.is_empty() {
                clean = false;
                continue;
            }
            sides.clear();
            for &c in around {
                let (f, s) = (c / 3, c % 3);
                let t = &faces[f];
                // Side s runs a -> next; side s + 2 runs prev -> a.
                let (next, prev) = (t[(s + 1) % 3], t[(s + 2) % 3]);
                if next > a {
                    sides.push((next, f, s));
                }
                if prev > a {
                    sides.push((prev, f, (s + 2) % 3));
                }
            }
            sides.sort_unstable();
            let mut i = 0;
            while i < sides.len() {
                let b = sides[i].0;
                let mut j = i + 1;
                while j < sides.len() && sides[j].0 == b {
                    j += 1;
                }
                if j - i > 2 {
                    let fs: Vec<String> = sides[i..j].iter().map(|h| h.1.to_string()).collect();
                    return Err(format!("edge ({a}, {b}) is non-manifold: it is shared by {} faces ({})", j - i, fs.join(", ")));
                }
                let e = edges.len();
                edges.push([a, b]);
                let (f, sf) = (sides[i].1, sides[i].2);
                if j - i == 2 {
                    let (g, sg) = (sides[i + 1].1, sides[i + 1].2);
                    edge_faces.push([f, g]);
                    face_edges[g][sg] = e;
                    // The same vertex across the edge: two faces on the same three vertices.
                    if faces[f][(sf + 2) % 3] == faces[g][(sg + 2) % 3] {
                        clean = false;
                    }
                } else {
                    edge_faces.push([f, NO_FACE]);
                }
                face_edges[f][sf] = e;
                i = j;
            }
            if clean {
                // One fan, oriented: the corner after a corner is the one whose previous vertex
                // is its next (the face across that edge, when the two run it both ways). From
                // the start of an open fan (a previous vertex no corner has as its next), or from
                // any corner of a closed one, the walk must reach every corner. As no edge at `a`
                // has more than two sides, it never meets a corner twice; and it cannot pass an
                // edge whose two faces run it the same way (two corners without a successor, or
                // without a predecessor), so this also checks the orientation.
                fan.clear();
                fan.extend(around.iter().map(|&c| {
                    let t = &faces[c / 3];
                    (t[(c % 3 + 2) % 3], t[(c % 3 + 1) % 3])
                }));
                fan.sort_unstable();
                nexts.clear();
                nexts.extend(fan.iter().map(|p| p.1));
                nexts.sort_unstable();
                let first = (0..fan.len()).find(|&k| nexts.binary_search(&fan[k].0).is_err()).unwrap_or(0);
                let (mut at, mut seen) = (first, 1);
                while let Ok(k) = fan.binary_search_by(|p| p.0.cmp(&fan[at].1)) {
                    if k == first || seen == fan.len() {
                        break;
                    }
                    (at, seen) = (k, seen + 1);
                }
                clean = seen == fan.len();
            }
        }
        Ok(EdgeTable { edges, edge_faces, face_edges, manifold_oriented: clean })
    }
}

/// Items grouped by bucket (`0..n_buckets`), each bucket sorted: a counting sort by bucket, then
/// sorts of the (small) buckets; returns the buckets' starts (`n_buckets + 1`) and the items.
/// `items` is called twice (count, then fill), so nothing but the result is allocated. Linear in
/// the items for the buckets meshes make (a vertex's corners, a vertex's edges), where one global
/// sort of millions of tuples was the load's hot spot.
pub(crate) fn bucketed<T: Ord + Copy + Default, I: Iterator<Item = (usize, T)>>(
    n_buckets: usize,
    items: impl Fn() -> I,
) -> (Vec<usize>, Vec<T>) {
    let mut start = vec![0usize; n_buckets + 1];
    for (b, _) in items() {
        start[b + 1] += 1;
    }
    for b in 0..n_buckets {
        start[b + 1] += start[b];
    }
    let mut fill = start.clone();
    let mut out = vec![T::default(); start[n_buckets]];
    for (b, t) in items() {
        out[fill[b]] = t;
        fill[b] += 1;
    }
    drop(fill);
    for b in 0..n_buckets {
        let run = &mut out[start[b]..start[b + 1]];
        if run.len() > 1 {
            run.sort_unstable();
        }
    }
    (start, out)
}

/// The root of `x` in a union-find forest over faces (`parent[r] == r` at a root), halving the
/// path on the way: shared by the flood and the parts' pieces.
fn union_root(parent: &mut [u32], x: u32) -> u32 {
    root_in(parent, 0, x)
}

/// Joins the sets of `a` and `b`, the larger root under the smaller, so that every set's root
/// stays its lowest face.
fn union(parent: &mut [u32], a: u32, b: u32) {
    union_in(parent, 0, a, b)
}

/// [`union_root`] in the forest of faces `base..base + parent.len()` (the parent of face `f` at
/// `parent[f - base]`, every parent within the slice).
#[inline]
fn root_in(parent: &mut [u32], base: u32, mut x: u32) -> u32 {
    while parent[(x - base) as usize] != x {
        let up = parent[(parent[(x - base) as usize] - base) as usize];
        parent[(x - base) as usize] = up;
        x = up;
    }
    x
}

/// [`union`] in the forest of faces `base..base + parent.len()` (as [`root_in`]).
#[inline]
fn union_in(parent: &mut [u32], base: u32, a: u32, b: u32) {
    let (ra, rb) = (root_in(parent, base, a), root_in(parent, base, b));
    if ra != rb {
        parent[(ra.max(rb) - base) as usize] = ra.min(rb);
    }
}

/// The root of `x`'s set, without shortening the path (for lookups on all threads).
fn find_root(parent: &[u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        x = parent[x as usize];
    }
    x
}

#[cfg(test)]
mod tests {
    use crate::mesh::shapes::{grid_plane, tube};
    use crate::mesh::{Mesh, NO_FACE};

    /// The faces reached from `seeds` inside `mask`: a breadth-first search straight over
    /// `edge_faces`, the reference for `flood_faces`.
    fn reference_flood(m: &Mesh, seeds: &[usize], mask: &[bool]) -> Vec<bool> {
        let mut reached = vec![false; m.n_faces()];
        let mut queue: std::collections::VecDeque<usize> = seeds.iter().copied().filter(|&f| mask[f]).collect();
        for &f in &queue {
            reached[f] = true;
        }
        while let Some(f) = queue.pop_front() {
            for e in m.face_edges()[f] {
                for g in m.edge_faces()[e] {
                    if g != NO_FACE && g != f && mask[g] && !reached[g] {
                        reached[g] = true;
                        queue.push_back(g);
                    }
                }
            }
        }
        reached
    }

    /// A xorshift generator from `state`: the tests' random masks and labels.
    fn xorshift(mut state: u64) -> impl FnMut() -> u64 {
        move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        }
    }

    #[test]
    fn label_pieces_by_union_find_are_the_floods_pieces() {
        // Two components (a plane and a tube side by side), labellings from one label to
        // scattered ones: many pieces per label, pieces of one label on both components.
        let (a, b) = (grid_plane(30, 20, 3.0, 2.0), tube(24, 30, 3.0, true, |_| 1.0));
        let mut vs = a.vertices().to_vec();
        let off = vs.len();
        vs.extend(b.vertices().iter().map(|p| [p[0] + 10.0, p[1], p[2]]));
        let mut fs = a.faces().to_vec();
        fs.extend(b.faces().iter().map(|t| t.map(|v| v + off)));
        let m = Mesh::new(vs, fs).unwrap();
        assert_eq!(m.n_components(), 2);
        let nf = m.n_faces();
        let mut next = xorshift(0x2545_f491_4f6c_dd1d);
        let mut most = 0;
        for k in [1u64, 2, 3, 7] {
            // Blocks of faces share a label, so pieces are larger than one face.
            let labels: Vec<usize> = (0..nf).map(|f| ((f / 37) as u64 * 7 + next() % 2) as usize % k as usize).collect();
            let want = m.pieces_joined(|_| true, |f, g| labels[f] == labels[g]);
            assert_eq!(m.label_pieces(&labels), want, "{k} labels");
            most = most.max(want.len());
        }
        assert!(most > 20, "the labellings should make many pieces, at most {most}");
        assert_eq!(m.label_pieces(&vec![4; nf]).len(), 2, "one label: the components");
    }

    #[test]
    fn flood_faces_reaches_what_a_breadth_first_search_reaches() {
        // An open plane (boundary edges) and a closed tube, masks of several densities: the
        // mask's pieces are many at low density, one at high.
        // The third is large enough for the union-find flood (the others take the search).
        let meshes = [grid_plane(30, 20, 3.0, 2.0), tube(24, 30, 3.0, true, |_| 1.0), grid_plane(260, 220, 26.0, 22.0)];
        assert!(meshes[1].n_faces() < super::FLOOD_BY_UNION_FROM && meshes[2].n_faces() >= super::FLOOD_BY_UNION_FROM);
        let mut next = xorshift(0x9e37_79b9_7f4a_7c15);
        let mut pieces_seen = 0;
        for m in &meshes {
            let nf = m.n_faces();
            for density in [35u64, 55, 80, 100] {
                let mask: Vec<bool> = (0..nf).map(|_| next() % 100 < density).collect();
                let seeds: Vec<usize> = (0..3).map(|_| (next() % nf as u64) as usize).collect();
                let got = m.flood_faces(seeds.iter().copied(), |f| mask[f]);
                let want = reference_flood(m, &seeds, &mask);
                assert_eq!(got, want, "density {density} on a mesh of {nf} faces");
                assert!(got.iter().zip(&mask).all(|(g, k)| !g || *k), "a reached face outside the mask");
                pieces_seen += usize::from(want.iter().any(|&r| r) && want.iter().filter(|&&r| r).count() < mask.iter().filter(|&&k| k).count());
            }
        }
        // Some floods stop at the mask's gaps (the test is not only of full masks).
        assert!(pieces_seen >= 2, "{pieces_seen}");
    }
}
