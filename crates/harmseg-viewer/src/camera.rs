//! The orbit camera: a target point, yaw and pitch around it, a distance; perspective projection.

use crate::bvh::Ray;
use glam::{Mat4, Vec3, Vec4};

#[derive(Debug, Clone, PartialEq)]
pub struct Camera {
    pub target: Vec3,
    /// Rotation around the up (y) axis, radians.
    pub yaw: f32,
    /// Elevation, radians, in (-pi/2, pi/2).
    pub pitch: f32,
    pub distance: f32,
    /// Vertical field of view, radians.
    pub fov_y: f32,
    /// Radius of the model's bounding sphere (sets near and far planes).
    pub scene_radius: f32,
    /// The view `fit` computed, for `reset`.
    home: (Vec3, f32),
}

impl Default for Camera {
    fn default() -> Self {
        Camera {
            target: Vec3::ZERO,
            yaw: 0.0,
            pitch: 0.0,
            distance: 3.0,
            fov_y: 40f32.to_radians(),
            scene_radius: 1.0,
            home: (Vec3::ZERO, 3.0),
        }
    }
}

impl Camera {
    /// A camera looking at the bounding sphere (`center`, `radius`) from the front (+z), a little
    /// from the right and above.
    pub fn looking_at(center: Vec3, radius: f32) -> Camera {
        let mut c = Camera::default();
        c.scene_radius = radius.max(1e-6);
        c.fit(center, radius);
        c.reset();
        c
    }

    /// Fits the bounding sphere in view, keeping the orientation; becomes the `reset` view.
    pub fn fit(&mut self, center: Vec3, radius: f32) {
        let radius = radius.max(1e-6);
        self.scene_radius = radius;
        self.target = center;
        self.distance = radius / (0.5 * self.fov_y).sin() * 1.05;
        self.home = (center, self.distance);
    }

    /// The fitted view, front orientation.
    pub fn reset(&mut self) {
        self.target = self.home.0;
        self.distance = self.home.1;
        self.yaw = 0.42;
        self.pitch = 0.18;
    }

    pub fn forward(&self) -> Vec3 {
        // From the eye towards the target.
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        -Vec3::new(sy * cp, sp, cy * cp)
    }

    pub fn eye(&self) -> Vec3 {
        self.target - self.forward() * self.distance
    }

    pub fn right_up(&self) -> (Vec3, Vec3) {
        let f = self.forward();
        let right = f.cross(Vec3::Y).normalize_or(Vec3::X);
        let up = right.cross(f);
        (right, up)
    }

    #[allow(deprecated)]
    pub fn view(&self) -> Mat4 {
        let (_, up) = self.right_up();
        Mat4::look_at_rh(self.eye(), self.target, up)
    }

    pub fn near_far(&self) -> (f32, f32) {
        let near = (self.distance - 1.5 * self.scene_radius).max(self.scene_radius * 1e-3).max(1e-5);
        let far = self.distance + 1.5 * self.scene_radius;
        (near, far.max(near * 2.0))
    }

    #[allow(deprecated)]
    pub fn proj(&self, aspect: f32) -> Mat4 {
        let (near, far) = self.near_far();
        Mat4::perspective_rh(self.fov_y, aspect.max(1e-3), near, far)
    }

    pub fn view_proj(&self, aspect: f32) -> Mat4 {
        self.proj(aspect) * self.view()
    }

    /// Orbits by a pointer delta in pixels.
    pub fn orbit(&mut self, dx: f32, dy: f32) {
        self.yaw -= dx * 0.008;
        self.pitch = (self.pitch + dy * 0.008).clamp(-1.55, 1.55);
    }

    /// Pans by a pointer delta in pixels, for a view `height` pixels tall.
    pub fn pan(&mut self, dx: f32, dy: f32, height: f32) {
        let (right, up) = self.right_up();
        let per_px = 2.0 * self.distance * (0.5 * self.fov_y).tan() / height.max(1.0);
        self.target += (-right * dx + up * dy) * per_px;
    }

    /// Zooms by `steps` (positive: closer).
    pub fn zoom(&mut self, steps: f32) {
        self.distance =
            (self.distance * (-steps * 0.1).exp()).clamp(self.scene_radius * 0.05, self.scene_radius * 50.0);
    }

    /// The ray through a point given in normalized view coordinates (`x`, `y` in [0, 1], y down).
    pub fn ray(&self, x: f32, y: f32, aspect: f32) -> Ray {
        let inv = self.view_proj(aspect).inverse();
        let ndc = Vec3::new(2.0 * x - 1.0, 1.0 - 2.0 * y, 0.0);
        let near = inv * Vec4::new(ndc.x, ndc.y, 0.0, 1.0);
        let far = inv * Vec4::new(ndc.x, ndc.y, 1.0, 1.0);
        let (a, b) = (near.truncate() / near.w, far.truncate() / far.w);
        let o = self.eye();
        let d = (b - a).normalize_or(self.forward());
        Ray { origin: o.to_array(), dir: d.to_array() }
    }

    /// Where a world point lands in normalized view coordinates (y down), if in front.
    pub fn project(&self, p: Vec3, aspect: f32) -> Option<(f32, f32)> {
        let c = self.view_proj(aspect) * p.extend(1.0);
        if c.w <= 0.0 {
            return None;
        }
        Some((0.5 * (c.x / c.w + 1.0), 0.5 * (1.0 - c.y / c.w)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn project_and_ray_agree() {
        let cam = Camera::looking_at(Vec3::new(0.1, 0.2, 0.0), 2.0);
        let p = Vec3::new(0.3, 0.5, 0.4);
        let (x, y) = cam.project(p, 1.5).unwrap();
        let r = cam.ray(x, y, 1.5);
        let o = Vec3::from_array(r.origin);
        let d = Vec3::from_array(r.dir);
        let t = (p - o).dot(d);
        assert!((o + d * t - p).length() < 1e-4);
    }
}
