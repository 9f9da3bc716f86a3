//! The onboard cameras' shared setup ([`CameraConfig`]) and the view-projection of each camera of
//! the renderer's instance layout ([`crate::trial::layout`]) on a body's pose.

use glam::{Mat4, Vec3};

use super::Renderer;

/// How the cameras are set up.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraConfig {
    /// Width and height (px) of every image.
    pub image_size: u32,
    /// Horizontal field of view (deg).
    pub fov_deg: f32,
    /// Mount height (m).
    pub height_m: f32,
    /// Distance (m) of the front and back mounts from the centre (the unit of a mount's
    /// [`ahead`](crate::trial::layout::Mount::ahead)).
    pub mount_offset_m: f32,
    /// Downward tilt (deg).
    pub pitch_down_deg: f32,
    /// Far plane (m).
    pub far_m: f32,
}

impl Default for CameraConfig {
    fn default() -> Self {
        Self {
            image_size: 288,
            fov_deg: 100.0,
            height_m: 2.4,
            mount_offset_m: 1.5,
            pitch_down_deg: 8.0,
            far_m: 220.0,
        }
    }
}

/// The uniform of one view.
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(super) struct CameraUniform {
    pub(super) view_proj: [[f32; 4]; 4],
    pub(super) eye: [f32; 4],
    pub(super) _pad: [f32; 44], // to the 256-byte dynamic-offset alignment
}

impl Renderer {
    /// The view-projection matrix and eye of camera `cam` (index into the layout's cameras) on a
    /// body at `(x, y, yaw)`.
    pub fn camera(&self, x: f32, y: f32, yaw: f32, cam: usize) -> (Mat4, Vec3) {
        let c = &self.config;
        let m = self.layout.cameras()[cam].mount;
        let (mount, look) = ([m.ahead * c.mount_offset_m, m.left_m], m.look_rad);
        let (s, co) = yaw.sin_cos();
        let eye = Vec3::new(
            x + mount[0] * co - mount[1] * s,
            y + mount[0] * s + mount[1] * co,
            c.height_m,
        );
        let heading = yaw + look;
        let pitch = -c.pitch_down_deg.to_radians();
        let dir = Vec3::new(
            heading.cos() * pitch.cos(),
            heading.sin() * pitch.cos(),
            pitch.sin(),
        );
        let view = Mat4::look_to_rh(eye, dir, Vec3::Z);
        // Square images: the vertical field of view equals the horizontal one.
        let proj = Mat4::perspective_rh(c.fov_deg.to_radians(), 1.0, 0.1, c.far_m);
        (proj * view, eye)
    }
}
