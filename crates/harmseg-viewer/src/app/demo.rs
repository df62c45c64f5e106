//! The demo stroke on the sample (the quick start's, the tests').

use crate::state::ViewerState;

/// The demo stroke on the sample: from the front of the head to the front of the belly.
pub fn demo_stroke(state: &mut ViewerState) {
    let Some(d) = &state.data else { return };
    let m = d.mesh.clone();
    let a = m.nearest_vertex([0.0, 1.62, 0.7]);
    let b = m.nearest_vertex([0.0, 0.2, 0.75]);
    let path = harmseg::stroke_path(&m, &[a, b]).unwrap_or_else(|_| vec![a, b]);
    state.add_stroke_vertices(&path, false);
}
