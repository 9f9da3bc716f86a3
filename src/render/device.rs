//! Device setup: the wgpu instance, adapter and device (Vulkan or GL), the render pipeline, the
//! static scene's buffers ([`Renderer::new`]), and the off-screen target a batch draws into.

use glam::Mat4;
use wgpu::util::DeviceExt;

use super::camera::{CameraConfig, CameraUniform};
use super::scene::{car_mesh, static_scene, MeshData, Vertex};
use super::{RenderError, Renderer};
use crate::map::Map;

pub(super) const COLOUR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
pub(super) const CLASS_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R8Uint;
pub(super) const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// Per-instance vertex data of a drawn object: model matrix columns and tint.
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(super) struct ObjectInstance {
    pub(super) model: [[f32; 4]; 4],
    pub(super) tint: [f32; 4],
}

/// Opens the best adapter of Vulkan and GL for high performance, and a device with all of its
/// limits; returns them with the adapter's description.
fn open_device() -> Result<(wgpu::Device, wgpu::Queue, String), RenderError> {
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor {
        backends: wgpu::Backends::VULKAN | wgpu::Backends::GL,
        ..wgpu::InstanceDescriptor::new_without_display_handle_from_env()
    });
    let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
        power_preference: wgpu::PowerPreference::HighPerformance,
        ..Default::default()
    }))
    .map_err(|e| RenderError::NoAdapter(e.to_string()))?;
    let info = adapter.get_info();
    let adapter_name = format!("{} ({:?}, {})", info.name, info.backend, info.driver);
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("glad renderer"),
        required_limits: adapter.limits(),
        ..Default::default()
    }))
    .map_err(|e| RenderError::Device(e.to_string()))?;
    Ok((device, queue, adapter_name))
}

/// The pipeline that draws the static scene and the cars into colour and class targets, and the
/// layout of its per-view camera uniform (bound with a dynamic offset).
fn create_pipeline(device: &wgpu::Device) -> (wgpu::RenderPipeline, wgpu::BindGroupLayout) {
    let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("glad shader"),
        source: wgpu::ShaderSource::Wgsl(include_str!("shader.wgsl").into()),
    });
    let camera_layout =
        device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("camera"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: true,
                    min_binding_size: wgpu::BufferSize::new(
                        std::mem::size_of::<CameraUniform>() as u64
                    ),
                },
                count: None,
            }],
        });
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("glad layout"),
        bind_group_layouts: &[Some(&camera_layout)],
        immediate_size: 0,
    });
    let vertex_attrs =
        wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x4, 3 => Uint32];
    let instance_attrs = wgpu::vertex_attr_array![4 => Float32x4, 5 => Float32x4, 6 => Float32x4, 7 => Float32x4, 8 => Float32x4];
    let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("glad pipeline"),
        layout: Some(&layout),
        vertex: wgpu::VertexState {
            module: &shader,
            entry_point: Some("vs_main"),
            compilation_options: Default::default(),
            buffers: &[
                Some(wgpu::VertexBufferLayout {
                    array_stride: std::mem::size_of::<Vertex>() as u64,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &vertex_attrs,
                }),
                Some(wgpu::VertexBufferLayout {
                    array_stride: std::mem::size_of::<ObjectInstance>() as u64,
                    step_mode: wgpu::VertexStepMode::Instance,
                    attributes: &instance_attrs,
                }),
            ],
        },
        primitive: wgpu::PrimitiveState {
            cull_mode: None,
            ..Default::default()
        },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::Less),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module: &shader,
            entry_point: Some("fs_main"),
            compilation_options: Default::default(),
            targets: &[Some(COLOUR_FORMAT.into()), Some(CLASS_FORMAT.into())],
        }),
        multiview_mask: None,
        cache: None,
    });
    (pipeline, camera_layout)
}

/// Uploads a mesh: its vertex buffer, index buffer and index count.
fn upload(
    device: &wgpu::Device,
    label: &str,
    mesh: &MeshData,
) -> (wgpu::Buffer, wgpu::Buffer, u32) {
    let vb = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(label),
        contents: bytemuck::cast_slice(&mesh.vertices),
        usage: wgpu::BufferUsages::VERTEX,
    });
    let ib = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(label),
        contents: bytemuck::cast_slice(&mesh.indices),
        usage: wgpu::BufferUsages::INDEX,
    });
    (vb, ib, mesh.indices.len() as u32)
}

/// The off-screen target of a batch: texture arrays of one atlas layer per instance.
pub(super) struct OffscreenTarget {
    /// Shaded colour ([`COLOUR_FORMAT`]), copied out.
    pub(super) colour: wgpu::Texture,
    /// Semantic class ([`CLASS_FORMAT`]), copied out.
    pub(super) class: wgpu::Texture,
    /// Depth ([`DEPTH_FORMAT`]), kept on the device.
    pub(super) depth: wgpu::Texture,
}

/// Creates the colour, class and depth texture arrays of `extent` (atlas × atlas × instances).
pub(super) fn offscreen_target(device: &wgpu::Device, extent: wgpu::Extent3d) -> OffscreenTarget {
    let target = |label, format, usage| {
        device.create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size: extent,
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage,
            view_formats: &[],
        })
    };
    let copy_src = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC;
    let colour = target("colour", COLOUR_FORMAT, copy_src);
    let class = target("class", CLASS_FORMAT, copy_src);
    let depth = target(
        "depth",
        DEPTH_FORMAT,
        wgpu::TextureUsages::RENDER_ATTACHMENT,
    );
    OffscreenTarget {
        colour,
        class,
        depth,
    }
}

impl Renderer {
    /// Sets up the device and uploads the static scene of `map`.
    pub fn new(map: &Map, config: CameraConfig) -> Result<Self, RenderError> {
        if config.image_size == 0 || config.image_size > 2048 {
            return Err(RenderError::Invalid(format!(
                "image size {} is outside 1–2048",
                config.image_size
            )));
        }
        let (device, queue, adapter_name) = open_device()?;
        let (pipeline, camera_layout) = create_pipeline(&device);
        let (static_vb, static_ib, static_indices) =
            upload(&device, "static scene", &static_scene(map));
        let (car_vb, car_ib, car_indices) = upload(&device, "car", &car_mesh());
        let identity = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("identity instance"),
            contents: bytemuck::bytes_of(&ObjectInstance {
                model: Mat4::IDENTITY.to_cols_array_2d(),
                tint: [1.0; 4],
            }),
            usage: wgpu::BufferUsages::VERTEX,
        });
        Ok(Self {
            device,
            queue,
            pipeline,
            camera_layout,
            static_vb,
            static_ib,
            static_indices,
            identity,
            car_vb,
            car_ib,
            car_indices,
            config,
            adapter: adapter_name,
        })
    }
}
