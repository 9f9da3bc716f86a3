//! Device setup: the wgpu instance, adapter and device (Vulkan or GL), the render pipeline, the
//! static scene's buffers ([`Renderer::new`]), and the off-screen target a batch draws into.

use glam::Mat4;
use wgpu::util::DeviceExt;

use super::camera::{CameraConfig, CameraUniform};
use super::culling::Clusters;
use super::scene::{car_mesh, static_scene, MeshData, Vertex};
use super::{RenderError, Renderer};
use crate::map::Map;
use crate::trial::layout::InstanceLayout;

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

/// The Vulkan instance extension that lets a program present to a Wayland compositor.
const WAYLAND_SURFACE: &std::ffi::CStr = c"VK_KHR_wayland_surface";

/// Whether libwayland-client's `wl_display_connect(NULL)` is sure to fail, and to print
/// `error: XDG_RUNTIME_DIR is invalid or not set in the environment.` on stderr while failing: no
/// `WAYLAND_SOCKET`, and neither `WAYLAND_DISPLAY` nor `XDG_RUNTIME_DIR` an absolute path (the
/// checks of its `connect_to_socket`).
fn wayland_unreachable() -> bool {
    let absolute = |key: &str| {
        std::env::var_os(key).is_some_and(|v| v.as_encoded_bytes().first() == Some(&b'/'))
    };
    std::env::var_os("WAYLAND_SOCKET").is_none()
        && !absolute("WAYLAND_DISPLAY")
        && !absolute("XDG_RUNTIME_DIR")
}

/// The Vulkan backend as [`wgpu::Instance::new`] creates it (same name, flags and options), except
/// that `VK_KHR_wayland_surface` is left out where no Wayland display can be reached.
///
/// Why: Mesa's implicit Vulkan layer `VK_LAYER_MESA_device_select` (installed with
/// mesa-vulkan-drivers, lavapipe's package) orders the physical devices in every
/// `vkEnumeratePhysicalDevices`; when the program enabled `VK_KHR_wayland_surface`, it first asks
/// the Wayland compositor which GPU it uses, through `wl_display_connect(NULL)`, and on a machine
/// without a display libwayland-client prints `error: XDG_RUNTIME_DIR is invalid or not set in the
/// environment.` (once per enumeration; wgpu enumerates twice, count then list). wgpu enables every
/// window-system extension the loader offers, although the renderer never presents. Leaving the
/// extension out only where that connection is sure to fail ([`wayland_unreachable`]) keeps the
/// layer's device order, and so the adapter picked, exactly what it was; EGL (the GL backend) is not
/// involved: without a display handle wgpu-hal opens Mesa's surfaceless platform, which never
/// touches Wayland.
fn vulkan_instance(desc: &wgpu::InstanceDescriptor) -> Result<wgpu::Instance, String> {
    let hal_desc = wgpu::hal::InstanceDescriptor {
        name: "wgpu",
        flags: desc.flags,
        memory_budget_thresholds: desc.memory_budget_thresholds,
        backend_options: desc.backend_options.clone(),
        telemetry: None,
        display: None,
    };
    let skip_wayland = wayland_unreachable();
    let callback: Box<wgpu::hal::vulkan::CreateInstanceCallback> = Box::new(move |args| {
        if skip_wayland {
            // wgpu-hal keeps this trimmed list as the instance's extensions, so a Wayland surface
            // would be refused with an error rather than created on a disabled extension.
            args.extensions.retain(|&ext| ext != WAYLAND_SURFACE);
        }
    });
    // SAFETY: the descriptor is the one wgpu-core builds for its own Vulkan backend, the callback
    // only drops a window-system extension that nothing here uses (no surface is ever made), and the
    // hal instance is handed whole to `from_hal`, which owns and destroys it.
    let hal = unsafe { wgpu::hal::vulkan::Instance::init_with_callback(&hal_desc, Some(callback)) }
        .map_err(|e| e.to_string())?;
    // SAFETY: `hal` is a freshly created, valid Vulkan instance that nothing else holds.
    Ok(unsafe { wgpu::Instance::from_hal::<wgpu::hal::api::Vulkan>(hal) })
}

/// wgpu's rank of a device type under [`wgpu::PowerPreference::HighPerformance`] (lower is
/// preferred), as its `request_adapter` sorts the adapters of all backends.
fn high_performance_rank(device_type: wgpu::DeviceType) -> u8 {
    match device_type {
        wgpu::DeviceType::DiscreteGpu => 1,
        wgpu::DeviceType::IntegratedGpu => 2,
        wgpu::DeviceType::Other => 3,
        wgpu::DeviceType::VirtualGpu => 4,
        wgpu::DeviceType::Cpu => 5,
    }
}

/// Opens the adapter wgpu would pick from Vulkan and GL together for high performance, and a device
/// with all of its limits; returns them with the adapter's description.
///
/// The two backends sit in two instances (see [`vulkan_instance`]), created and searched in wgpu's
/// order (Vulkan, then GL); the best adapter of each is compared the way wgpu's stable sort compares
/// them, so that a tie goes to Vulkan and GL wins only with a better device type.
fn open_device() -> Result<(wgpu::Device, wgpu::Queue, String), RenderError> {
    let desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
    let vulkan = vulkan_instance(&desc);
    let gl = wgpu::Instance::new(wgpu::InstanceDescriptor {
        backends: wgpu::Backends::GL,
        ..desc
    });
    let options = wgpu::RequestAdapterOptions {
        power_preference: wgpu::PowerPreference::HighPerformance,
        ..Default::default()
    };
    let from_vulkan = vulkan.and_then(|instance| {
        pollster::block_on(instance.request_adapter(&options)).map_err(|e| e.to_string())
    });
    let from_gl = pollster::block_on(gl.request_adapter(&options));
    let rank = |a: &wgpu::Adapter| high_performance_rank(a.get_info().device_type);
    let adapter = match (from_vulkan, from_gl) {
        (Ok(vk), Ok(gl)) if rank(&gl) < rank(&vk) => gl,
        (Ok(vk), _) => vk,
        (Err(_), Ok(gl)) => gl,
        (Err(vk), Err(gl)) => {
            return Err(RenderError::NoAdapter(format!("Vulkan: {vk}; GL: {gl}")));
        }
    };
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

/// Creates the colour, class and depth texture arrays of `extent` (the atlas of one instance ×
/// instances).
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
    /// Sets up the device and uploads the static scene of `map`, for instances of the paper's
    /// layout.
    pub fn new(map: &Map, config: CameraConfig) -> Result<Self, RenderError> {
        Self::with_layout(map, config, InstanceLayout::paper())
    }

    /// Sets up the device and uploads the static scene of `map`, for instances of `layout`.
    pub fn with_layout(
        map: &Map,
        config: CameraConfig,
        layout: InstanceLayout,
    ) -> Result<Self, RenderError> {
        if config.image_size == 0 || config.image_size > 2048 {
            return Err(RenderError::Invalid(format!(
                "image size {} is outside 1–2048",
                config.image_size
            )));
        }
        let (device, queue, adapter_name) = open_device()?;
        let (pipeline, camera_layout) = create_pipeline(&device);
        let scene = static_scene(map);
        let static_clusters = Clusters::new(&scene);
        let (static_vb, static_ib, static_indices) = upload(&device, "static scene", &scene);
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
            static_clusters,
            cull: true,
            identity,
            car_vb,
            car_ib,
            car_indices,
            config,
            layout,
            adapter: adapter_name,
        })
    }
}
