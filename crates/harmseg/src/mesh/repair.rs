//! Repair on load: what turns the triangles of a real file into the clean, manifold [`Mesh`] the
//! method needs (METHOD.md works on a manifold triangle mesh; this module is what gets one from
//! what users have), and the maps between the file and the repaired mesh.
//!
//! The repairs, in order (each one counted in [`RepairReport`]):
//! 1. **weld** vertices at exactly the same position (`-0.0` = `0.0`), when [`LoadOptions::weld`]
//!    is set (the default): STL stores no topology, and OBJ/PLY/glTF exporters split vertices at
//!    UV and normal seams;
//! 2. **collapse** the short side of a degenerate triangle whose two ends nearly coincide
//!    (at most [`COLLAPSE_RATIO`] times its longest side): its ends are merged as welding merges
//!    equal ones, so the surface stays closed where deleting the triangle would leave a slit;
//!    then **set aside** triangles that repeat a vertex, that have (numerically) zero area — twice the
//!    area at most `NEEDLE_RATIO` (1e-10) times the squared longest side, which covers needles — and
//!    triangles with the same three vertices as an earlier one. They stay out of the operator and
//!    take their label from a neighbour (the face they duplicate, else the operator face that
//!    shares most of their vertices);
//! 3. **drop** vertices that no remaining triangle uses;
//! 4. **split non-manifold edges** into manifold sheets: the triangles around an edge of more than
//!    two are paired, each with the next one that runs the edge the other way (so that two
//!    consistently oriented sheets stay sheets), and unpaired ones get their own copy of the edge;
//! 5. **split non-manifold vertices**: a vertex gets one copy per fan of triangles (triangles
//!    connected around it through shared edges), as trimesh, libigl and MeshLab do;
//! 6. **orient** the triangles of each component consistently where the surface allows it
//!    (breadth-first over shared edges; the orientation of the majority of a component's
//!    triangles is kept); a non-orientable component (a Möbius strip) is counted and left as is.
//!
//! Several components are kept: each stroke acts on its own component (the Segmenter cuts the
//! connected piece of the part that holds the stroke), the others keep their part.
//!
//! A file none of these steps would change (most files) takes a fast path, `already_clean`: the
//! checks that every step would find nothing, on two threads, with the edges built once and kept
//! for the mesh (docs/BENCHMARKS.md, "Loading a 1M-face mesh"). A clean *file* of at least
//! 100,000 vertices is renumbered along space on that path (`in_space_order`: vertices in Z-curve
//! order, faces by their lowest vertex), the file kept as the [`Mesh::origin`]: the method's passes
//! then read neighbours from nearby memory whatever order the file had.
//!
//! With [`LoadOptions::strict`] nothing is repaired: the file's triangles (welded if asked) must
//! pass [`Mesh::new`]'s validation, which refuses every defect above with a message naming it.

use crate::error::{HarmsegError, Result};
use super::origin::{LoadOptions, Origin, RepairReport, NONE};
use super::topology::{bucketed, cross, dot, sub, EdgeTable, Mesh};
use std::path::Path;

/// Twice a triangle's area at most this times its squared longest side makes it degenerate
/// (a zero-area or needle triangle, whose cotangents and normal are not defined numerically).
pub(crate) const NEEDLE_RATIO: f64 = 1e-10;

/// A degenerate triangle whose shortest side is at most this times its longest has two ends
/// that nearly coincide: that side is collapsed rather than the triangle deleted.
pub const COLLAPSE_RATIO: f64 = 1e-6;

impl Mesh {
    /// Builds a mesh from a file's vertices and triangles with the repairs of [`repair`]
    /// (or, with `opts.strict`, [`Mesh::new`]'s validation). The result keeps the file's arrays
    /// and the maps to them ([`Mesh::origin`]) whenever it differs from them.
    pub fn from_arrays(vertices: Vec<[f64; 3]>, faces: Vec<[usize; 3]>, opts: &LoadOptions) -> Result<Self> {
        Mesh::built(vertices, faces, opts, false)
    }

    /// [`Mesh::from_arrays`], a clean mesh renumbered along space when `space_order` (files).
    fn built(vertices: Vec<[f64; 3]>, faces: Vec<[usize; 3]>, opts: &LoadOptions, space_order: bool) -> Result<Self> {
        let mut mesh = repair_in(vertices, faces, opts, space_order)?;
        mesh.set_load_options(*opts);
        Ok(mesh)
    }

    /// Reads a mesh file (OBJ, OFF, PLY, STL, glTF/GLB; by extension) and repairs it
    /// ([`LoadOptions::default`]: weld, repair, report in [`Mesh::repairs`]).
    pub fn load(path: impl AsRef<Path>) -> Result<Self> {
        Mesh::load_with(path, &LoadOptions::default())
    }

    /// Reads a mesh file with the given options (`strict` refuses every defect).
    pub fn load_with(path: impl AsRef<Path>, opts: &LoadOptions) -> Result<Self> {
        let path = path.as_ref();
        let (v, f) = crate::io::read_mesh(path)?;
        Mesh::built(v, f, opts, true).map_err(|e| match e {
            HarmsegError::InvalidMesh(m) => HarmsegError::InvalidMesh(format!("{}: {m}", path.display())),
            other => other,
        })
    }

}

/// Clean files of at least this many vertices are renumbered along space when loaded
/// ([`in_space_order`]).
pub(crate) const REORDER_FROM: usize = 100_000;

/// How many of a large file's first vertices [`in_space_order`] checks for coincident ones before
/// sorting (a few milliseconds).
const SOUP_SAMPLE: usize = 1 << 16;

/// What a fast path for clean meshes ([`already_clean`], [`in_space_order`]) answers: the mesh
/// (or the error building it), or the arrays back, untouched, for the full repair.
type Clean = std::result::Result<Result<Mesh>, (Vec<[f64; 3]>, Vec<[usize; 3]>)>;

/// [`already_clean`] for a file, renumbered along space: the mesh with its vertices in Morton
/// (Z-curve) order of their positions and its faces in order of their lowest vertex, the file's
/// arrays and the maps to them kept as the [`Mesh::origin`] (labels and strokes cross them as
/// after a repair; the report says nothing was repaired). Every pass of the method then reads
/// neighbouring vertices and faces from nearby memory, whatever order the file had: at 885k
/// vertices, a file in a random order took `prepare` 7.6-8.7 s, and 4.0-4.2 s renumbered, as fast
/// as a file already in a good order (docs/BENCHMARKS.md, "Large files renumbered along space").
/// A file that needs a repair gets its arrays back in the file's order (the repair keeps it).
/// Only for files: a mesh built from arrays keeps the caller's ids, which the caller may hold.
/// Faces' indices must be in range ([`repair_in`] checks them first).
fn in_space_order(vertices: Vec<[f64; 3]>, faces: Vec<[usize; 3]>, weld: bool) -> Clean {
    let n = vertices.len();
    // A file that needs welding (a triangle soup: STL, an OBJ written face by face) goes to the
    // repair without the sort: a soup repeats each position about six times, so coincident
    // vertices show among its first 65,536 whatever its order. (Any other defect is found after
    // the sort, by `already_clean`.)
    if weld && !all_distinct(&vertices[..n.min(SOUP_SAMPLE)]) {
        return Err((vertices, faces));
    }
    let order = morton_order(&vertices);
    let mut new_id = vec![0usize; n];
    for (i, &v) in order.iter().enumerate() {
        new_id[v] = i;
    }
    // Faces by their lowest new vertex, ties in the file's order, each keeping its own rotation.
    use rayon::prelude::*;
    let relabelled: Vec<[usize; 3]> = faces.par_iter().map(|t| t.map(|v| new_id[v])).collect();
    let (_, face_to_file) = bucketed(n, || relabelled.iter().enumerate().map(|(f, t)| (t[0].min(t[1]).min(t[2]), f)));
    let pf: Vec<[usize; 3]> = face_to_file.par_iter().map(|&f| relabelled[f]).collect();
    drop(relabelled);
    let pv: Vec<[f64; 3]> = order.par_iter().map(|&v| vertices[v]).collect();
    let mut mesh = match already_clean(pv, pf, weld) {
        Ok(Ok(mesh)) => mesh,
        Ok(Err(e)) => return Ok(Err(e)),
        Err(_) => return Err((vertices, faces)),
    };
    let mut face_to_mesh = vec![0usize; faces.len()];
    for (g, &f) in face_to_file.iter().enumerate() {
        face_to_mesh[f] = g;
    }
    let report = mesh.repairs();
    mesh.set_origin(Origin {
        file_vertices: vertices,
        file_faces: faces,
        vertex_to_mesh: new_id,
        vertex_to_file: order,
        label_source: face_to_mesh.clone(),
        face_to_mesh,
        face_to_file,
        report,
    });
    Ok(Ok(mesh))
}

/// The vertices in Morton order: their positions quantized to 21 bits an axis in the bounding
/// box's largest side, the bits interleaved, ties by id.
fn morton_order(vertices: &[[f64; 3]]) -> Vec<usize> {
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for p in vertices {
        for a in 0..3 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    let side = (0..3).map(|a| hi[a] - lo[a]).fold(0.0f64, f64::max);
    let scale = if side > 0.0 && side.is_finite() { ((1u64 << 21) - 1) as f64 / side } else { 0.0 };
    // The 21 low bits of `x` spread to every third bit.
    let spread = |x: u64| {
        let mut x = x & 0x1f_ffff;
        x = (x | x << 32) & 0x001f_0000_0000_ffff;
        x = (x | x << 16) & 0x001f_0000_ff00_00ff;
        x = (x | x << 8) & 0x100f_00f0_0f00_f00f;
        x = (x | x << 4) & 0x10c3_0c30_c30c_30c3;
        x = (x | x << 2) & 0x1249_2492_4924_9249;
        x
    };
    let mut keyed: Vec<(u64, usize)> = vertices
        .iter()
        .enumerate()
        .map(|(v, p)| {
            let q = |a: usize| spread(((p[a] - lo[a]) * scale) as u64);
            (q(0) | q(1) << 1 | q(2) << 2, v)
        })
        .collect();
    rayon::slice::ParallelSliceMut::par_sort_unstable(keyed.as_mut_slice());
    keyed.into_iter().map(|(_, v)| v).collect()
}

/// Builds the repaired mesh from a file's vertices and triangles (see the module docs).
///
/// # Errors
/// [`HarmsegError::InvalidMesh`] for a file with no triangles (a point cloud), an index out of
/// range, a non-finite coordinate on a vertex some triangle uses, and a file whose every
/// triangle is degenerate; in strict mode, every defect [`Mesh::new`] refuses.
pub fn repair(vertices: Vec<[f64; 3]>, faces: Vec<[usize; 3]>, opts: &LoadOptions) -> Result<Mesh> {
    repair_in(vertices, faces, opts, false)
}

/// [`repair`]; with `space_order`, a clean mesh of at least [`REORDER_FROM`] vertices takes
/// [`in_space_order`] instead of [`already_clean`] (what [`Mesh::load_with`] asks for).
fn repair_in(vertices: Vec<[f64; 3]>, faces: Vec<[usize; 3]>, opts: &LoadOptions, space_order: bool) -> Result<Mesh> {
    let bad = |m: String| Err(HarmsegError::InvalidMesh(m));
    let n = vertices.len();
    if faces.is_empty() {
        return bad(if n > 0 {
            format!("the mesh has {n} vertices but no faces (a point cloud?); harmseg segments triangle surfaces")
        } else {
            "the mesh is empty (no vertices, no faces)".to_string()
        });
    }
    for (f, t) in faces.iter().enumerate() {
        if let Some(&v) = t.iter().find(|&&v| v >= n) {
            return bad(format!("face {f} has vertex index {v} out of range (the mesh has {n} vertices)"));
        }
    }
    if opts.strict {
        return repaired(vertices, faces, opts);
    }
    let clean = if space_order && n >= REORDER_FROM { in_space_order(vertices, faces, opts.weld) } else { already_clean(vertices, faces, opts.weld) };
    match clean {
        Ok(mesh) => mesh,
        Err((vertices, faces)) => repaired(vertices, faces, opts),
    }
}

/// The repairs of the module docs, on faces whose indices are in range: what [`repair`] does
/// when [`already_clean`] finds something to repair (and always in strict mode).
fn repaired(vertices: Vec<[f64; 3]>, faces: Vec<[usize; 3]>, opts: &LoadOptions) -> Result<Mesh> {
    let bad = |m: String| Err(HarmsegError::InvalidMesh(m));
    let n = vertices.len();
    // 1. Weld: rep[v] is the first vertex at v's position.
    let mut rep: Vec<usize> = (0..n).collect();
    let mut welded = 0;
    if opts.weld {
        // Sorted by position, then id: the first of each run of equal positions is the one kept
        // (no hashing in the hot loop, and no hash flooding by a crafted file).
        let key = |p: [f64; 3]| p.map(|c| if c == 0.0 { 0u64 } else { c.to_bits() });
        let mut order: Vec<([u64; 3], usize)> = vertices.iter().enumerate().map(|(v, p)| (key(*p), v)).collect();
        order.sort_unstable();
        for w in 1..order.len() {
            if order[w].0 == order[w - 1].0 {
                let r = rep[order[w - 1].1];
                rep[order[w].1] = r;
                welded += 1;
            }
        }
    }
    if opts.strict {
        let mut used = vec![NONE; n];
        let mut out_v = Vec::new();
        let mut vertex_to_file = Vec::new();
        // Welding renumbers only when it merged something; keep the file's unreferenced
        // vertices so that strict validation still refuses them.
        for v in 0..n {
            if rep[v] == v {
                used[v] = out_v.len();
                out_v.push(vertices[v]);
                vertex_to_file.push(v);
            }
        }
        let out_f: Vec<[usize; 3]> = faces.iter().map(|t| t.map(|v| used[rep[v]])).collect();
        let mut mesh = Mesh::new(out_v, out_f)?;
        if welded > 0 {
            let m = faces.len();
            let report = RepairReport { welded_vertices: welded, components: mesh.n_components(), ..Default::default() };
            let vertex_to_mesh = (0..n).map(|v| used[rep[v]]).collect();
            mesh.set_origin(Origin {
                file_vertices: vertices,
                file_faces: faces,
                vertex_to_mesh,
                vertex_to_file,
                face_to_mesh: (0..m).collect(),
                face_to_file: (0..m).collect(),
                label_source: (0..m).collect(),
                report,
            });
        }
        return Ok(mesh);
    }
    // 2a. Collapse the short side of each needle whose two ends nearly coincide (at most
    // COLLAPSE_RATIO times its longest side): an edge collapse. The needle and its neighbour
    // across that side then repeat a vertex and are set aside below, and the surface stays closed,
    // where deleting the needle alone would leave a slit (and pinched vertices around it).
    let mut collapsed = 0;
    {
        let mut parent: Vec<usize> = (0..n).collect();
        fn root(p: &mut [usize], mut x: usize) -> usize {
            while p[x] != x {
                p[x] = p[p[x]];
                x = p[x];
            }
            x
        }
        for t in &faces {
            let t = t.map(|v| rep[v]);
            if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] || !is_needle(&vertices, &t) {
                continue;
            }
            let p = t.map(|v| vertices[v]);
            if !p.iter().flatten().all(|c| c.is_finite()) {
                continue;
            }
            let l = [0, 1, 2].map(|k| dot(sub(p[(k + 1) % 3], p[k]), sub(p[(k + 1) % 3], p[k])));
            let k = (0..3).min_by(|&a, &b| l[a].total_cmp(&l[b])).unwrap_or(0);
            let lmax = l[0].max(l[1]).max(l[2]);
            if l[k] <= COLLAPSE_RATIO * COLLAPSE_RATIO * lmax {
                let (ra, rb) = (root(&mut parent, t[k]), root(&mut parent, t[(k + 1) % 3]));
                if ra != rb {
                    parent[ra.max(rb)] = ra.min(rb);
                    collapsed += 1;
                }
            }
        }
        if collapsed > 0 {
            for v in 0..n {
                rep[v] = root(&mut parent, rep[v]);
            }
        }
    }
    let mut report = RepairReport { welded_vertices: welded, collapsed_edges: collapsed, ..Default::default() };
    let mut referenced = vec![false; n];
    for t in &faces {
        for &v in t {
            referenced[v] = true;
        }
    }
    for (v, p) in vertices.iter().enumerate() {
        if referenced[v] && !p.iter().all(|c| c.is_finite()) {
            return bad(format!("vertex {v} has a non-finite coordinate ({}, {}, {})", p[0], p[1], p[2]));
        }
    }

    // 2. Set aside degenerate and duplicate triangles.
    let m = faces.len();
    let rfaces: Vec<[usize; 3]> = faces.iter().map(|t| t.map(|v| rep[v])).collect();
    let mut active = vec![true; m];
    let mut duplicate_of = vec![NONE; m];
    let mut keyed: Vec<(usize, (usize, usize, usize))> = Vec::with_capacity(m);
    for (f, t) in rfaces.iter().enumerate() {
        if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] || is_needle(&vertices, t) {
            active[f] = false;
            report.degenerate_faces += 1;
            continue;
        }
        let mut key = *t;
        key.sort_unstable();
        keyed.push((key[0], (key[1], key[2], f)));
    }
    // Same three vertices as an earlier triangle: the earliest is kept.
    let (start, sorted) = bucketed(n, || keyed.iter().copied());
    drop(keyed);
    for b in 0..n {
        let run = &sorted[start[b]..start[b + 1]];
        for w in 1..run.len() {
            let (prev, cur) = (run[w - 1], run[w]);
            if (prev.0, prev.1) == (cur.0, cur.1) {
                let g = if duplicate_of[prev.2] == NONE { prev.2 } else { duplicate_of[prev.2] };
                active[cur.2] = false;
                duplicate_of[cur.2] = g;
                report.duplicate_faces += 1;
            }
        }
    }
    drop(sorted);
    let act: Vec<usize> = (0..m).filter(|&f| active[f]).collect();
    if act.is_empty() {
        return bad(format!("all {m} faces are degenerate (zero area, or a repeated vertex)"));
    }
    let tris: Vec<[usize; 3]> = act.iter().map(|&f| rfaces[f]).collect();
    let mut in_operator = vec![false; n];
    for t in &tris {
        for &v in t {
            in_operator[v] = true;
        }
    }
    report.unreferenced_vertices = (0..n).filter(|&v| rep[v] == v && !in_operator[v]).count();

    // 4-5. Split non-manifold edges and vertices: corners joined across paired edges; each class
    // of corners becomes one vertex.
    let k = tris.len();
    let mut isolated = vec![false; 3 * k];
    let (mut out_v_of_corner, mut n_out);
    let mut first_pass = true;
    let mut pair_list;
    loop {
        let pairs = pair_edges(&tris, n, if first_pass { Some(&mut report.non_manifold_edges) } else { None });
        first_pass = false;
        let mut uf = UnionFind::new(3 * k);
        for &(f, kf, g, kg) in &pairs {
            // Side kf of f runs tris[f][kf] -> tris[f][kf+1]; the same edge in g.
            let ends = [0, 1].map(|end| {
                let v = tris[f][(kf + end) % 3];
                (3 * f + (kf + end) % 3, 3 * g + if tris[g][kg] == v { kg } else { (kg + 1) % 3 })
            });
            // Both ends or neither: joining f and g at one end only, when a corner at the other
            // was detached, would make them share a vertex but not the edge (a bow tie).
            if ends.iter().all(|&(cf, cg)| !isolated[cf] && !isolated[cg]) {
                for (cf, cg) in ends {
                    uf.union(cf, cg);
                }
            }
        }
        pair_list = pairs;
        // Number the classes: by vertex id, then by first corner.
        let (start, corners_of) = bucketed(n, || (0..3 * k).map(|c| (tris[c / 3][c % 3], c)));
        out_v_of_corner = vec![NONE; 3 * k];
        n_out = 0;
        // Class id of each union-find root at the vertex at hand (reset after each vertex).
        let mut class_of_root = vec![NONE; 3 * k];
        for v in 0..n {
            let run = &corners_of[start[v]..start[v + 1]];
            for &c in run {
                let root = uf.find(c);
                if class_of_root[root] == NONE {
                    class_of_root[root] = n_out;
                    n_out += 1;
                }
                out_v_of_corner[c] = class_of_root[root];
            }
            for &c in run {
                class_of_root[uf.find(c)] = NONE;
            }
        }
        drop(class_of_root);
        // Any edge still shared by more than two triangles: detach the extra triangles' corners.
        // (An edge of the result has at most the sides of the file's edge it copies: none when
        // the file has no edge of more than two triangles.)
        let mut again = false;
        if report.non_manifold_edges == 0 {
            break;
        }
        let out_tris: Vec<[usize; 3]> = (0..k).map(|f| [0, 1, 2].map(|s| out_v_of_corner[3 * f + s])).collect();
        for_each_edge(&out_tris, n_out, |sides| {
            if sides.len() > 2 {
                for &c in &sides[2..] {
                    let (f, s) = (c / 3, c % 3);
                    for corner in [3 * f + s, 3 * f + (s + 1) % 3] {
                        if !isolated[corner] {
                            isolated[corner] = true;
                            again = true;
                        }
                    }
                }
            }
        });
        if !again {
            break;
        }
    }
    // Vertex copies beyond those the edge splits explain: count vertices with several fans.
    let mut copies = vec![0usize; n];
    {
        let mut seen_out = vec![false; n_out];
        for c in 0..3 * k {
            let o = out_v_of_corner[c];
            if !seen_out[o] {
                seen_out[o] = true;
                copies[tris[c / 3][c % 3]] += 1;
            }
        }
    }
    report.non_manifold_vertices = copies.iter().filter(|&&c| c > 1).count();
    if report.non_manifold_edges > 0 {
        // Vertices on split edges get copies from the edge split itself: count only the others.
        let mut on_split = vec![false; n];
        for_each_edge(&tris, n, |sides| {
            if sides.len() > 2 {
                let (f, s) = (sides[0] / 3, sides[0] % 3);
                on_split[tris[f][s]] = true;
                on_split[tris[f][(s + 1) % 3]] = true;
            }
        });
        report.non_manifold_vertices = (0..n).filter(|&v| copies[v] > 1 && !on_split[v]).count();
    }
    let mut out_f: Vec<[usize; 3]> = (0..k).map(|f| [0, 1, 2].map(|s| out_v_of_corner[3 * f + s])).collect();

    // 6. Orientation, per component, over the edges now shared by exactly two triangles.
    let adj = if report.non_manifold_edges == 0 {
        // Every edge has at most two triangles, and the pairs join their corners at both ends:
        // the pairs are the result's adjacency.
        let mut adj = vec![(NONE, false); 3 * k];
        let dir = |f: usize, s: usize| tris[f][s] < tris[f][(s + 1) % 3];
        for (f, kf, g, kg) in pair_list {
            let same = dir(f, kf) == dir(g, kg);
            adj[3 * f + kf] = (g, same);
            adj[3 * g + kg] = (f, same);
        }
        adj
    } else {
        face_adjacency(&out_f, n_out)
    };
    let mut flip = vec![false; k];
    let mut visited = vec![false; k];
    let mut n_components = 0;
    let mut queue = std::collections::VecDeque::new();
    for start in 0..k {
        if visited[start] {
            continue;
        }
        n_components += 1;
        visited[start] = true;
        queue.push_back(start);
        let mut members = vec![start];
        let mut orientable = true;
        while let Some(f) = queue.pop_front() {
            for s in 0..3 {
                let (g, same_direction) = adj[3 * f + s];
                if g == NONE {
                    continue;
                }
                // Consistent when the two run the edge in opposite directions.
                let want = flip[f] ^ same_direction;
                if !visited[g] {
                    visited[g] = true;
                    flip[g] = want;
                    members.push(g);
                    queue.push_back(g);
                } else if flip[g] != want {
                    orientable = false;
                }
            }
        }
        if !orientable {
            report.non_orientable_components += 1;
            for &f in &members {
                flip[f] = false;
            }
            continue;
        }
        let flipped = members.iter().filter(|&&f| flip[f]).count();
        if 2 * flipped > members.len() {
            for &f in &members {
                flip[f] = !flip[f];
            }
        }
    }
    for (f, t) in out_f.iter_mut().enumerate() {
        if flip[f] {
            t.swap(1, 2);
            report.flipped_faces += 1;
        }
    }
    report.components = n_components;

    // Output vertices, and the maps.
    let mut vertex_to_file = vec![NONE; n_out];
    for c in 0..3 * k {
        let o = out_v_of_corner[c];
        if vertex_to_file[o] == NONE {
            vertex_to_file[o] = tris[c / 3][c % 3];
        }
    }
    let out_v: Vec<[f64; 3]> = vertex_to_file.iter().map(|&v| vertices[v]).collect();
    let mut vertex_to_mesh = vec![NONE; n];
    for (o, &v) in vertex_to_file.iter().enumerate().rev() {
        vertex_to_mesh[v] = o;
    }
    for v in 0..n {
        if rep[v] != v {
            vertex_to_mesh[v] = vertex_to_mesh[rep[v]];
        }
    }
    let mut face_to_mesh = vec![NONE; m];
    for (o, &f) in act.iter().enumerate() {
        face_to_mesh[f] = o;
    }
    let label_source = label_sources(&rfaces, &face_to_mesh, &duplicate_of, &vertex_to_mesh, &out_f);
    let mut mesh = Mesh::new(out_v, out_f).map_err(|e| match e {
        HarmsegError::InvalidMesh(msg) => HarmsegError::InvalidMesh(format!("the repaired mesh is still invalid: {msg}")),
        other => other,
    })?;
    if !report.changed() && report.non_orientable_components == 0 {
        // Nothing changed or to report: the mesh is the file, ids and all.
        return Ok(mesh);
    }
    mesh.set_origin(Origin {
        file_vertices: vertices,
        file_faces: faces,
        vertex_to_mesh,
        vertex_to_file,
        face_to_mesh,
        face_to_file: act,
        label_source,
        report,
    });
    Ok(mesh)
}

/// The fast path of a file with nothing to repair (most files): the mesh when every repair
/// below would leave the file as it is, else the arrays back. The checks, on two threads: every
/// coordinate finite, no two vertices at one position (when welding), no degenerate triangle;
/// and the [`EdgeTable`]'s, built once and kept for the mesh: every vertex used, every edge
/// manifold, no duplicate triangle, one consistently oriented fan at every vertex. (One fan at every
/// vertex rules out the bow tie [`Mesh::new`] refuses, so its result is the mesh.)
fn already_clean(vertices: Vec<[f64; 3]>, faces: Vec<[usize; 3]>, weld: bool) -> Clean {
    let (points_ok, table) = rayon::join(
        || {
            let finite = vertices.iter().all(|p| p.iter().all(|c| c.is_finite()));
            let distinct = !weld || all_distinct(&vertices);
            finite && distinct && !faces.iter().any(|t| is_needle(&vertices, t))
        },
        || EdgeTable::build(vertices.len(), &faces).ok().filter(|t| t.manifold_oriented),
    );
    match table {
        Some(table) if points_ok => Ok(Mesh::from_edge_table(vertices, faces, table)),
        _ => Err((vertices, faces)),
    }
}

/// Whether no two of `vertices` lie at one position (as the weld sees it: -0 and +0 alike).
fn all_distinct(vertices: &[[f64; 3]]) -> bool {
    let key = |p: &[f64; 3]| p.map(|c| if c == 0.0 { 0u64 } else { c.to_bits() });
    let mut seen = std::collections::HashSet::with_capacity(vertices.len());
    vertices.iter().all(|p| seen.insert(key(p)))
}

/// Twice the area at most `NEEDLE_RATIO` (1e-10) times the squared longest side.
fn is_needle(v: &[[f64; 3]], t: &[usize; 3]) -> bool {
    let (a, b, c) = (v[t[0]], v[t[1]], v[t[2]]);
    let cr = cross(sub(b, a), sub(c, a));
    let area2 = dot(cr, cr).sqrt();
    let l2 = dot(sub(b, a), sub(b, a)).max(dot(sub(c, b), sub(c, b))).max(dot(sub(a, c), sub(a, c)));
    !(area2 > NEEDLE_RATIO * l2)
}

/// Calls `f` with the sides (`3 * face + side`, increasing) of each undirected edge, edges in
/// (lower vertex, higher vertex) order; side `s` of face `t` runs `t[s] -> t[(s + 1) % 3]`.
fn for_each_edge(tris: &[[usize; 3]], n: usize, mut f: impl FnMut(&[usize])) {
    let (start, sorted) = bucketed(n, || {
        tris.iter().enumerate().flat_map(|(t, tri)| {
            (0..3).map(move |s| {
                let (a, b) = (tri[s], tri[(s + 1) % 3]);
                (a.min(b), (a.max(b), 3 * t + s))
            })
        })
    });
    let mut sides: Vec<usize> = Vec::new();
    for a in 0..n {
        let run = &sorted[start[a]..start[a + 1]];
        let mut i = 0;
        while i < run.len() {
            let mut j = i;
            sides.clear();
            while j < run.len() && run[j].0 == run[i].0 {
                sides.push(run[j].1);
                j += 1;
            }
            f(&sides);
            i = j;
        }
    }
}

/// Pairs the sides of triangles that share an edge: `(f, side_f, g, side_g)`. An edge of two
/// triangles pairs them; around an edge of more (counted into `non_manifold`), each triangle is
/// paired with the next unpaired one that runs the edge the other way.
fn pair_edges(tris: &[[usize; 3]], n: usize, non_manifold: Option<&mut usize>) -> Vec<(usize, usize, usize, usize)> {
    let mut pairs = Vec::with_capacity(3 * tris.len() / 2);
    let mut count = 0;
    let mut used = Vec::new();
    for_each_edge(tris, n, |group| {
        if group.len() == 2 {
            pairs.push((group[0] / 3, group[0] % 3, group[1] / 3, group[1] % 3));
        } else if group.len() > 2 {
            count += 1;
            // Whether the side runs from the edge's lower vertex to its higher one.
            let forward = |c: usize| {
                let t = tris[c / 3];
                let (a, b) = (t[c % 3], t[(c % 3 + 1) % 3]);
                a < b
            };
            used.clear();
            used.resize(group.len(), false);
            for x in 0..group.len() {
                if used[x] {
                    continue;
                }
                if let Some(y) = (x + 1..group.len()).find(|&y| !used[y] && forward(group[y]) != forward(group[x])) {
                    used[x] = true;
                    used[y] = true;
                    pairs.push((group[x] / 3, group[x] % 3, group[y] / 3, group[y] % 3));
                }
            }
        }
    });
    if let Some(c) = non_manifold {
        *c = count;
    }
    pairs
}

/// For each side `3f + s`: the other triangle on that edge (if exactly two share it) and whether
/// it runs the edge in the same direction.
fn face_adjacency(tris: &[[usize; 3]], n: usize) -> Vec<(usize, bool)> {
    let mut adj = vec![(NONE, false); 3 * tris.len()];
    for_each_edge(tris, n, |group| {
        if let &[x, y] = group {
            let dir = |c: usize| tris[c / 3][c % 3] < tris[c / 3][(c % 3 + 1) % 3];
            let same = dir(x) == dir(y);
            adj[x] = (y / 3, same);
            adj[y] = (x / 3, same);
        }
    });
    adj
}

/// The mesh face each file triangle takes its label from.
fn label_sources(
    rfaces: &[[usize; 3]],
    face_to_mesh: &[usize],
    duplicate_of: &[usize],
    vertex_to_mesh: &[usize],
    out_f: &[[usize; 3]],
) -> Vec<usize> {
    let needs_vertex_faces = face_to_mesh.iter().zip(duplicate_of).any(|(&m, &d)| m == NONE && d == NONE);
    // The faces of each mesh vertex (increasing), when some triangle needs its neighbours.
    let (vf_start, vf) = if needs_vertex_faces {
        let n_out = out_f.iter().flatten().max().map_or(0, |&v| v + 1);
        bucketed(n_out, || out_f.iter().enumerate().flat_map(|(o, t)| t.map(|v| (v, o))))
    } else {
        (vec![0], Vec::new())
    };
    let faces_of = |v: usize| -> &[usize] { vf_start.get(v + 1).map_or(&[], |&e| &vf[vf_start[v]..e]) };
    rfaces
        .iter()
        .enumerate()
        .map(|(f, t)| {
            if face_to_mesh[f] != NONE {
                return face_to_mesh[f];
            }
            if duplicate_of[f] != NONE {
                return face_to_mesh[duplicate_of[f]];
            }
            // The operator face sharing most vertices with this one (lowest id on ties).
            let mut count: Vec<(usize, usize)> = Vec::new();
            for &v in t {
                let mv = vertex_to_mesh[v];
                if mv == NONE {
                    continue;
                }
                for &o in faces_of(mv) {
                    match count.iter_mut().find(|(g, _)| *g == o) {
                        Some(e) => e.1 += 1,
                        None => count.push((o, 1)),
                    }
                }
            }
            count.iter().max_by(|a, b| a.1.cmp(&b.1).then(b.0.cmp(&a.0))).map_or(NONE, |e| e.0)
        })
        .collect()
}

struct UnionFind {
    parent: Vec<usize>,
}

impl UnionFind {
    fn new(n: usize) -> Self {
        UnionFind { parent: (0..n).collect() }
    }
    fn find(&mut self, mut x: usize) -> usize {
        while self.parent[x] != x {
            self.parent[x] = self.parent[self.parent[x]];
            x = self.parent[x];
        }
        x
    }
    fn union(&mut self, a: usize, b: usize) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            self.parent[ra.max(rb)] = ra.min(rb);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes::{grid_plane, midpoint_subdivide, tube};

    type Arrays = (Vec<[f64; 3]>, Vec<[usize; 3]>);

    /// Every array of the two meshes, and neither has an origin.
    fn assert_same(a: &Mesh, b: &Mesh) {
        assert_eq!(a.vertices(), b.vertices());
        assert_eq!(a.faces(), b.faces());
        assert_eq!(a.edges(), b.edges());
        assert_eq!(a.edge_faces(), b.edge_faces());
        assert_eq!(a.face_edges(), b.face_edges());
        assert_eq!(a.neighbour_offsets(), b.neighbour_offsets());
        for v in 0..a.n_vertices() {
            assert_eq!(a.neighbours(v), b.neighbours(v));
            assert_eq!(a.neighbour_edges(v), b.neighbour_edges(v));
        }
        assert_eq!(a.face_component(), b.face_component());
        assert_eq!(a.vertex_component(), b.vertex_component());
        assert!(a.origin().is_none() && b.origin().is_none());
    }

    /// Clean files: open and closed surfaces, two components, and each with its vertices
    /// renumbered, its faces reordered and each face's corners rotated.
    fn clean_files() -> Vec<Arrays> {
        let ring = tube(9, 6, 2.0, false, |z| 1.0 + 0.2 * z);
        let closed = tube(11, 7, 3.0, true, |z| 1.0 + 0.3 * (2.0 * z).sin());
        let mut two = (closed.vertices().to_vec(), closed.faces().to_vec());
        let grid = grid_plane(4, 3, 1.0, 1.0);
        let shift = two.0.len();
        two.0.extend(grid.vertices().iter().map(|p| [p[0] + 5.0, p[1], p[2]]));
        two.1.extend(grid.faces().iter().map(|t| t.map(|v| v + shift)));
        let mut files: Vec<Arrays> = [grid_plane(6, 5, 2.0, 1.0), ring, midpoint_subdivide(&closed), closed]
            .iter()
            .map(|m| (m.vertices().to_vec(), m.faces().to_vec()))
            .collect();
        files.push(two);
        let shuffled: Vec<Arrays> = files
            .iter()
            .map(|(v, f)| {
                let n = v.len();
                // A fixed permutation: v -> (7 v + 3) mod n for n coprime to 7, else reversed.
                let new_id: Vec<usize> = if n % 7 != 0 { (0..n).map(|i| (7 * i + 3) % n).collect() } else { (0..n).rev().collect() };
                let mut nv = vec![[0.0; 3]; n];
                for i in 0..n {
                    nv[new_id[i]] = v[i];
                }
                let mut nf: Vec<[usize; 3]> =
                    f.iter().enumerate().map(|(k, t)| { let t = t.map(|x| new_id[x]); [t[k % 3], t[(k + 1) % 3], t[(k + 2) % 3]] }).collect();
                nf.reverse();
                (nv, nf)
            })
            .collect();
        files.extend(shuffled);
        files
    }

    #[test]
    fn the_fast_path_gives_the_full_repairs_mesh_on_clean_files() {
        for (k, (v, f)) in clean_files().into_iter().enumerate() {
            for weld in [true, false] {
                let opts = LoadOptions { strict: false, weld };
                let full = repaired(v.clone(), f.clone(), &opts).unwrap();
                assert!(full.origin().is_none(), "file {k}: the full repair changed a clean file");
                let fast = match already_clean(v.clone(), f.clone(), weld) {
                    Ok(mesh) => mesh.unwrap(),
                    Err(_) => panic!("file {k} (weld {weld}): the fast path refused a clean file"),
                };
                assert_same(&fast, &full);
                assert_same(&repair(v.clone(), f.clone(), &opts).unwrap(), &full);
            }
        }
    }

    /// The closed tube with one defect of each kind the repair fixes or reports.
    fn defective_files() -> Vec<(&'static str, Arrays)> {
        let m = tube(10, 6, 2.0, true, |_| 1.0);
        let (v, f) = (m.vertices().to_vec(), m.faces().to_vec());
        let n = v.len();
        let edit = |name, g: &dyn Fn(&mut Vec<[f64; 3]>, &mut Vec<[usize; 3]>)| {
            let (mut v, mut f) = (v.clone(), f.clone());
            g(&mut v, &mut f);
            (name, (v, f))
        };
        let t0 = f[0];
        vec![
            edit("weld", &|v, f| {
                v.push(v[f[0][0]]);
                f[0][0] = n;
            }),
            edit("unreferenced vertex", &|v, _| v.push([9.0, 9.0, 9.0])),
            edit("non-finite unreferenced vertex", &|v, _| v.push([f64::NAN, 0.0, 0.0])),
            edit("repeated vertex", &|_, f| f.push([t0[0], t0[0], t0[1]])),
            edit("needle", &|v, f| {
                v.extend([[5.0, 0.0, 0.0], [6.0, 0.0, 0.0], [7.0, 1e-12, 0.0]]);
                f.push([n, n + 1, n + 2]);
            }),
            edit("duplicate face", &|_, f| f.push(t0)),
            edit("duplicate face, reversed", &|_, f| f.push([t0[0], t0[2], t0[1]])),
            edit("non-manifold edge", &|v, f| {
                v.push([0.0, 0.0, -5.0]);
                f.push([t0[0], t0[1], n]);
            }),
            edit("two faces on the same vertices, both ways (a pillow)", &|v, f| {
                v.extend([[5.0, 0.0, 0.0], [6.0, 0.0, 0.0], [5.0, 1.0, 0.0]]);
                f.extend([[n, n + 1, n + 2], [n, n + 2, n + 1]]);
            }),
            edit("flipped face", &|_, f| f[3].swap(1, 2)),
            edit("bow tie", &|v, f| {
                v.extend([[3.0, 3.0, 3.0], [3.0, 4.0, 3.0]]);
                f.push([t0[0], n, n + 1]);
            }),
        ]
    }

    #[test]
    fn every_defect_sends_the_file_to_the_full_repair() {
        for (name, (v, f)) in defective_files() {
            let opts = LoadOptions::default();
            assert!(already_clean(v.clone(), f.clone(), true).is_err(), "{name}: the fast path took a defective file");
            let mesh = repair(v.clone(), f.clone(), &opts).unwrap();
            let r = mesh.repairs();
            assert!(r.changed() || r.non_orientable_components > 0, "{name}: nothing reported ({r:?})");
            let full = repaired(v, f, &opts).unwrap();
            assert_eq!(mesh.repairs(), full.repairs(), "{name}");
            assert_eq!(mesh.faces(), full.faces(), "{name}");
        }
    }
}
