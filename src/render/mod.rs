//! Off-screen rendering of the ego's four onboard cameras with wgpu: on Mesa's software Vulkan
//! (lavapipe) on a machine without a GPU, on the GPU where there is one.
//!
//! One instance (IM) is the kept frames × the cameras of its [`InstanceLayout`] (4 × 4 in the
//! paper's). The renderer draws an instance into one layer of a texture array laid out as an atlas
//! (rows = frames, columns = cameras), shaded colour and
//! semantic class in the same pass, and draws a whole batch of instances per submission. Read-back is
//! asynchronous: [`Renderer::submit`] returns at once with a [`PendingBatch`]; [`Renderer::finish`]
//! waits for the copies and unpacks them, so a caller can prepare the next batch meanwhile.
//!
//! Cameras (the authors', ARCHITECTURE.md *Reference numbers*): the mounts of
//! [`crate::trial::layout::PAPER_CAMERAS`], all 2.4 m high, horizontal field of view 100°, square
//! images (288 × 288 by default).
//!
//! Files: `device` opens the adapter and builds the pipeline ([`Renderer::new`]), `camera` holds the
//! camera setup and poses, `batch` draws and reads back batches, `scene` builds the meshes,
//! `culling` keeps each view to the parts of the static scene its frustum meets.

mod batch;
mod camera;
pub mod culling;
mod device;
pub mod scene;

pub use batch::{PendingBatch, RenderedInstance};
pub use camera::CameraConfig;

use crate::trial::layout::InstanceLayout;

/// Why rendering cannot happen.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// No Vulkan or GL adapter at all.
    #[error("no graphics adapter found: install Mesa's software Vulkan driver (Debian/Ubuntu: `apt-get install mesa-vulkan-drivers libvulkan1`) or a GPU driver ({0})")]
    NoAdapter(String),
    /// The adapter refused the device.
    #[error("the graphics adapter refused a device: {0}")]
    Device(String),
    /// Mapping the read-back buffer failed.
    #[error("reading the rendered images back failed: {0}")]
    Readback(String),
    /// A bad request.
    #[error("cannot render: {0}")]
    Invalid(String),
}

/// The renderer of one map.
pub struct Renderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    pipeline: wgpu::RenderPipeline,
    camera_layout: wgpu::BindGroupLayout,
    static_vb: wgpu::Buffer,
    static_ib: wgpu::Buffer,
    static_indices: u32,
    /// The static scene in clusters, for per-view frustum culling.
    static_clusters: culling::Clusters,
    /// Whether views draw only the clusters their frustum meets (the default) or the whole scene.
    cull: bool,
    identity: wgpu::Buffer,
    car_vb: wgpu::Buffer,
    car_ib: wgpu::Buffer,
    car_indices: u32,
    config: CameraConfig,
    layout: InstanceLayout,
    adapter: String,
}

impl Renderer {
    /// The adapter in use, e.g. `llvmpipe (LLVM 15.0.6, 256 bits) (Vulkan, llvmpipe)`.
    pub fn adapter(&self) -> &str {
        &self.adapter
    }

    /// The camera setup.
    pub fn config(&self) -> &CameraConfig {
        &self.config
    }

    /// The cameras and frames of the instances it renders.
    pub fn layout(&self) -> &InstanceLayout {
        &self.layout
    }

    /// Sets whether each view draws only the parts of the static scene its frustum meets (on by
    /// default; the pixels are the same either way, culling only saves the work).
    pub fn set_frustum_culling(&mut self, on: bool) {
        self.cull = on;
    }

    /// Clusters the static scene is cut into for culling.
    pub fn static_clusters(&self) -> usize {
        self.static_clusters.len()
    }

    /// Triangles of the static scene that camera `cam` on a body at `(x, y, yaw)` draws, and the
    /// scene's total.
    pub fn static_triangles_in_view(&self, x: f32, y: f32, yaw: f32, cam: usize) -> (u32, u32) {
        let (view_proj, _) = self.camera(x, y, yaw, cam);
        let mut draws = Vec::new();
        self.static_clusters.visible(&view_proj, &mut draws);
        (
            culling::Clusters::triangles(&draws),
            self.static_indices / 3,
        )
    }
}
