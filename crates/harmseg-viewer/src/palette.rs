//! Colors: one per part, and the field's colormap.

/// Distinct part colors (linear RGB is not used: these are sRGB values in [0, 1]).
const PARTS: [[f32; 3]; 12] = [
    [0.80, 0.70, 0.55], // tan (the uncut mesh)
    [0.30, 0.55, 0.85], // blue
    [0.90, 0.45, 0.30], // orange
    [0.40, 0.75, 0.40], // green
    [0.75, 0.45, 0.80], // purple
    [0.95, 0.80, 0.25], // yellow
    [0.35, 0.80, 0.80], // teal
    [0.90, 0.50, 0.65], // pink
    [0.60, 0.60, 0.25], // olive
    [0.55, 0.40, 0.30], // brown
    [0.50, 0.60, 0.95], // light blue
    [0.70, 0.85, 0.50], // lime
];

/// The color of part `label` (sRGB in [0, 1]).
pub fn part_color(label: usize) -> [f32; 3] {
    if label < PARTS.len() {
        return PARTS[label];
    }
    // Golden-ratio hues beyond the table.
    let h = (label as f32 * 0.618_034).fract();
    hsv(h, 0.55, 0.85)
}

pub fn part_color_u8(label: usize) -> [u8; 3] {
    part_color(label).map(|c| (c * 255.0).round().clamp(0.0, 255.0) as u8)
}

pub fn hsv(h: f32, s: f32, v: f32) -> [f32; 3] {
    let i = (h * 6.0).floor();
    let f = h * 6.0 - i;
    let (p, q, t) = (v * (1.0 - s), v * (1.0 - f * s), v * (1.0 - (1.0 - f) * s));
    match i as i32 % 6 {
        0 => [v, t, p],
        1 => [q, v, p],
        2 => [p, v, t],
        3 => [p, q, v],
        4 => [t, p, v],
        _ => [v, p, q],
    }
}

/// Colors of the line overlays.
pub const STROKE: [f32; 4] = [0.95, 0.15, 0.6, 1.0];
pub const CANDIDATE: [f32; 4] = [0.95, 0.95, 0.95, 0.9];
pub const CHOSEN: [f32; 4] = [1.0, 0.1, 0.1, 1.0];
/// The outline of the accepted cuts.
pub const OUTLINE: [f32; 4] = [0.08, 0.08, 0.1, 1.0];
/// The side marks: inside (to the new part) and outside (stay in the rest), each drawn over a
/// dark disc so it shows on every part colour.
pub const INSIDE_MARK: [f32; 4] = [0.10, 0.95, 0.30, 1.0];
pub const OUTSIDE_MARK: [f32; 4] = [1.0, 0.50, 0.0, 1.0];
pub const MARK_RIM: [f32; 4] = [0.02, 0.02, 0.03, 1.0];
