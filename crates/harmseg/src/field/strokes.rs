//! Strokes: validation and the path a stroke draws along the surface (METHOD.md sections 4-5;
//! the Dijkstra rules are in `docs/CHOICES.md`).

use crate::mesh::{shortest_path_in, Mesh, Workspace};
use crate::error::{HarmsegError, Result};

/// Checks every stroke: at least two vertices, all in range and on one connected component,
/// distinct ends, and no vertex that is both some stroke's start and some stroke's end.
pub fn validate_strokes(mesh: &Mesh, strokes: &[Vec<usize>]) -> Result<()> {
    let bad = |m: String| Err(HarmsegError::InvalidStroke(m));
    if strokes.is_empty() {
        return bad("no stroke given: at least one stroke is needed".into());
    }
    let n = mesh.n_vertices();
    let comp = mesh.vertex_component();
    for (s, st) in strokes.iter().enumerate() {
        if st.len() < 2 {
            return bad(format!("stroke {s} has {} vertex ids; a stroke needs at least 2 (start and end)", st.len()));
        }
        for &v in st {
            if v >= n {
                return bad(format!("stroke {s} has vertex {v}, out of range (the mesh has {n} vertices)"));
            }
        }
        let (p, q) = (st[0], st[st.len() - 1]);
        if p == q {
            return bad(format!("stroke {s} starts and ends at the same vertex {p}: its ends coincide"));
        }
        if let Some(&v) = st.iter().find(|&&v| comp[v] != comp[p]) {
            return bad(format!(
                "stroke {s} has vertices on different connected components (vertex {p} on component {}, vertex {v} on component {})",
                comp[p], comp[v]
            ));
        }
    }
    for (s, st) in strokes.iter().enumerate() {
        for (r, other) in strokes.iter().enumerate() {
            if st[0] == other[other.len() - 1] {
                return bad(format!(
                    "vertex {} is both the start of stroke {s} and the end of stroke {r}",
                    st[0]
                ));
            }
        }
    }
    Ok(())
}

/// The vertices of a stroke's path: through its vertices in order, shortest along mesh edges
/// between consecutive ones (METHOD.md 5).
pub fn stroke_path(mesh: &Mesh, stroke: &[usize]) -> Result<Vec<usize>> {
    validate_strokes(mesh, &[stroke.to_vec()])?;
    let mut path = vec![stroke[0]];
    let mut ws = Workspace::new(mesh.n_vertices());
    for w in stroke.windows(2) {
        if w[0] == w[1] {
            continue;
        }
        let seg = shortest_path_in(mesh, w[0], w[1], &mut ws).ok_or_else(|| {
            HarmsegError::InvalidStroke(format!("no path along the mesh joins vertices {} and {}", w[0], w[1]))
        })?;
        path.extend_from_slice(&seg[1..]);
    }
    Ok(path)
}

/// The mesh edge ids along a stroke's path.
pub fn stroke_path_edges(mesh: &Mesh, stroke: &[usize]) -> Result<Vec<usize>> {
    let path = stroke_path(mesh, stroke)?;
    Ok(path.windows(2).filter_map(|w| mesh.edge_id(w[0], w[1])).collect())
}
