//! Orbit camera of the 3D view (glam f32). World z is up (+z is the side of the sheet the
//! designer looks at, DESIGN §2); the camera orbits a target point.

use glam::{Mat4, Vec2, Vec3};
use serde::{Deserialize, Serialize};

use crate::pattern::lattice::Lattice;

/// Orbit / pan / zoom camera, in the scene units (metres, f32).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct OrbitCamera {
    /// Point orbited.
    pub target: Vec3,
    /// Distance from the target.
    pub distance: f32,
    /// Rotation about +z \[rad\].
    pub yaw: f32,
    /// Elevation above the sheet plane \[rad\], in (-pi/2, pi/2).
    pub pitch: f32,
    /// Vertical field of view \[rad\].
    pub fov_y: f32,
}

impl Default for OrbitCamera {
    fn default() -> Self {
        Self {
            target: Vec3::ZERO,
            distance: 0.1,
            yaw: -0.6,
            pitch: 0.75,
            fov_y: 0.6,
        }
    }
}

const PITCH_LIMIT: f32 = 1.55;

impl OrbitCamera {
    /// Eye position.
    pub fn eye(&self) -> Vec3 {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        self.target + self.distance * Vec3::new(cp * cy, cp * sy, sp)
    }

    /// View matrix (right-handed, z up).
    pub fn view(&self) -> Mat4 {
        glam::camera::rh::view::look_at_mat4(self.eye(), self.target, Vec3::Z)
    }

    /// Projection matrix for wgpu (depth in \[0, 1\]).
    pub fn projection(&self, aspect: f32) -> Mat4 {
        let near = (self.distance * 0.01).max(1e-6);
        let far = self.distance * 100.0;
        glam::camera::rh::proj::directx::perspective(self.fov_y, aspect.max(1e-3), near, far)
    }

    /// Projection times view.
    pub fn view_projection(&self, aspect: f32) -> Mat4 {
        self.projection(aspect) * self.view()
    }

    /// Orbits by a pointer drag of `delta` pixels.
    pub fn orbit(&mut self, delta: Vec2) {
        self.yaw -= delta.x * 0.008;
        self.pitch = (self.pitch + delta.y * 0.008).clamp(-PITCH_LIMIT, PITCH_LIMIT);
    }

    /// Pans by a pointer drag of `delta` pixels in a view `height_px` pixels high.
    pub fn pan(&mut self, delta: Vec2, height_px: f32) {
        let per_px = 2.0 * self.distance * (0.5 * self.fov_y).tan() / height_px.max(1.0);
        let forward = (self.target - self.eye()).normalize_or_zero();
        let right = forward.cross(Vec3::Z).normalize_or(Vec3::X);
        let up = right.cross(forward);
        self.target += per_px * (-delta.x * right + delta.y * up);
    }

    /// Zooms by `factor` (> 1 moves closer).
    pub fn zoom(&mut self, factor: f32) {
        if factor.is_finite() && factor > 0.0 {
            self.distance = (self.distance / factor).clamp(1e-5, 1e3);
        }
    }

    /// Aims at the origin (the 3D scene is centred there, see [`super::scene`]) from a distance
    /// that shows an `n\[0\] x n\[1\]` patch of the cell whole.
    pub fn frame_cell(&mut self, lattice: &Lattice, n: [usize; 2]) {
        let size = (lattice.a * n[0] as f64).length() + (lattice.b * n[1] as f64).length();
        self.target = Vec3::ZERO;
        self.distance = (size as f32 * 0.62 / (0.5 * self.fov_y).tan()).max(1e-4);
    }
}
