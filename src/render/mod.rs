//! Off-screen rendering of the ego's four onboard cameras with wgpu: on Mesa's software Vulkan
//! (lavapipe) on a machine without a GPU, on the GPU where there is one.
//!
//! One instance (IM) is 4 kept frames × 4 cameras. The renderer draws an instance into one layer of a
//! texture array laid out as a 4 × 4 atlas (rows = frames, columns = cameras), shaded colour and
//! semantic class in the same pass, and draws a whole batch of instances per submission. Read-back is
//! asynchronous: [`Renderer::submit`] returns at once with a [`PendingBatch`]; [`Renderer::finish`]
//! waits for the copies and unpacks them, so a caller can prepare the next batch meanwhile.
//!
//! Cameras (DESIGN.md §2): front 1.5 m ahead of the centre, back 1.5 m behind, left and right at the
//! body's sides, all 2.4 m high, horizontal field of view 100°, square images (288 × 288 by default).

pub mod scene;

use std::sync::mpsc;

use glam::{Mat4, Vec3};
use wgpu::util::DeviceExt;

use crate::map::Map;
use crate::trial::Frame;
use scene::{car_mesh, static_scene, MeshData, Vertex};

/// Camera order along the camera axis of an instance.
pub const CAMERAS: [&str; 4] = ["front", "back", "left", "right"];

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
    /// Distance (m) of the front and back mounts from the centre.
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

/// One rendered instance.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderedInstance {
    /// RGB bytes `[4 frames][4 cameras][H][W][3]`.
    pub rgb: Vec<u8>,
    /// Class ids `[4 frames][4 cameras][H][W]` (see [`scene::class`]).
    pub classes: Vec<u8>,
}

/// Per-instance vertex data of a drawn object: model matrix columns and tint.
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct ObjectInstance {
    model: [[f32; 4]; 4],
    tint: [f32; 4],
}

/// The uniform of one view.
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct CameraUniform {
    view_proj: [[f32; 4]; 4],
    eye: [f32; 4],
    _pad: [f32; 44], // to the 256-byte dynamic-offset alignment
}

const COLOUR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
const CLASS_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R8Uint;
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
const SKY: wgpu::Color = wgpu::Color {
    r: 0.62,
    g: 0.74,
    b: 0.90,
    a: 1.0,
};

/// The renderer of one map.
pub struct Renderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    pipeline: wgpu::RenderPipeline,
    camera_layout: wgpu::BindGroupLayout,
    static_vb: wgpu::Buffer,
    static_ib: wgpu::Buffer,
    static_indices: u32,
    identity: wgpu::Buffer,
    car_vb: wgpu::Buffer,
    car_ib: wgpu::Buffer,
    car_indices: u32,
    config: CameraConfig,
    adapter: String,
}

/// A submitted batch whose images are still being copied back.
pub struct PendingBatch {
    count: usize,
    colour: wgpu::Buffer,
    classes: wgpu::Buffer,
    done: mpsc::Receiver<Result<(), wgpu::BufferAsyncError>>,
}

/// Bytes per row padded to wgpu's copy alignment.
fn padded_row(bytes: u32) -> u32 {
    bytes.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT
}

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

impl Renderer {
    /// Sets up the device and uploads the static scene of `map`.
    pub fn new(map: &Map, config: CameraConfig) -> Result<Self, RenderError> {
        if config.image_size == 0 || config.image_size > 2048 {
            return Err(RenderError::Invalid(format!(
                "image size {} is outside 1–2048",
                config.image_size
            )));
        }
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

        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("glad shader"),
            source: wgpu::ShaderSource::Wgsl(include_str!("shader.wgsl").into()),
        });
        let camera_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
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

    /// The adapter in use, e.g. `llvmpipe (LLVM 15.0.6, 256 bits) (Vulkan, llvmpipe)`.
    pub fn adapter(&self) -> &str {
        &self.adapter
    }

    /// The camera setup.
    pub fn config(&self) -> &CameraConfig {
        &self.config
    }

    /// The view-projection matrix and eye of camera `cam` (index into [`CAMERAS`]) on a body at
    /// `(x, y, yaw)`.
    pub fn camera(&self, x: f32, y: f32, yaw: f32, cam: usize) -> (Mat4, Vec3) {
        let c = &self.config;
        let (mount, look) = match cam {
            0 => ([c.mount_offset_m, 0.0], 0.0),
            1 => ([-c.mount_offset_m, 0.0], std::f32::consts::PI),
            2 => ([0.0, 0.95], std::f32::consts::FRAC_PI_2),
            _ => ([0.0, -0.95], -std::f32::consts::FRAC_PI_2),
        };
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

    /// Renders a batch of instances, each four frames with the ego first, and waits for the images.
    pub fn render(&self, instances: &[&[Frame]]) -> Result<Vec<RenderedInstance>, RenderError> {
        let pending = self.submit(instances)?;
        self.finish(pending)
    }

    /// Submits a batch for rendering and starts copying it back; returns at once.
    pub fn submit(&self, instances: &[&[Frame]]) -> Result<PendingBatch, RenderError> {
        let n = instances.len() as u32;
        if n == 0 {
            return Err(RenderError::Invalid("an empty batch".into()));
        }
        if let Some(bad) = instances
            .iter()
            .find(|f| f.len() != 4 || f.iter().any(|fr| fr.vehicles.is_empty()))
        {
            return Err(RenderError::Invalid(format!(
                "an instance needs 4 frames with the ego first, got {}",
                bad.len()
            )));
        }
        let size = self.config.image_size;
        let atlas = size * 4;
        let max_layers = self.device.limits().max_texture_array_layers;
        if n > max_layers {
            return Err(RenderError::Invalid(format!(
                "batch of {n} exceeds the adapter's {max_layers} texture layers"
            )));
        }
        let extent = wgpu::Extent3d {
            width: atlas,
            height: atlas,
            depth_or_array_layers: n,
        };
        let target = |label, format, usage| {
            self.device.create_texture(&wgpu::TextureDescriptor {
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
        let colour_tex = target("colour", COLOUR_FORMAT, copy_src);
        let class_tex = target("class", CLASS_FORMAT, copy_src);
        let depth_tex = target(
            "depth",
            DEPTH_FORMAT,
            wgpu::TextureUsages::RENDER_ATTACHMENT,
        );

        // Cameras: one uniform per view; objects: every vehicle of every frame.
        let mut cameras = Vec::with_capacity(n as usize * 16);
        let mut objects = Vec::new();
        let mut ranges = Vec::with_capacity(n as usize * 4);
        for frames in instances {
            for frame in frames.iter() {
                let start = objects.len() as u32;
                for v in &frame.vehicles {
                    let m = Mat4::from_translation(Vec3::new(v.x, v.y, 0.0))
                        * Mat4::from_rotation_z(v.yaw)
                        * Mat4::from_scale(Vec3::new(
                            v.model.length,
                            v.model.width,
                            v.model.height,
                        ));
                    let tint = [
                        v.colour[0] as f32 / 255.0,
                        v.colour[1] as f32 / 255.0,
                        v.colour[2] as f32 / 255.0,
                        1.0,
                    ];
                    objects.push(ObjectInstance {
                        model: m.to_cols_array_2d(),
                        tint,
                    });
                }
                ranges.push(start..objects.len() as u32);
                let ego = &frame.vehicles[0];
                for cam in 0..4 {
                    let (vp, eye) = self.camera(ego.x, ego.y, ego.yaw, cam);
                    cameras.push(CameraUniform {
                        view_proj: vp.to_cols_array_2d(),
                        eye: [eye.x, eye.y, eye.z, 1.0],
                        _pad: [0.0; 44],
                    });
                }
            }
        }
        let camera_buf = self
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("cameras"),
                contents: bytemuck::cast_slice(&cameras),
                usage: wgpu::BufferUsages::UNIFORM,
            });
        let object_buf = self
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("vehicles"),
                contents: bytemuck::cast_slice(&objects),
                usage: wgpu::BufferUsages::VERTEX,
            });
        let bind = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("camera"),
            layout: &self.camera_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &camera_buf,
                    offset: 0,
                    size: wgpu::BufferSize::new(std::mem::size_of::<CameraUniform>() as u64),
                }),
            }],
        });
        let colour_row = padded_row(atlas * 4);
        let class_row = padded_row(atlas);
        let readback = |label, row: u32| {
            self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: row as u64 * atlas as u64 * n as u64,
                usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                mapped_at_creation: false,
            })
        };
        let colour_out = readback("colour read-back", colour_row);
        let class_out = readback("class read-back", class_row);

        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("batch"),
            });
        for layer in 0..n {
            let layer_view = |t: &wgpu::Texture| {
                t.create_view(&wgpu::TextureViewDescriptor {
                    dimension: Some(wgpu::TextureViewDimension::D2),
                    base_array_layer: layer,
                    array_layer_count: Some(1),
                    ..Default::default()
                })
            };
            let (cv, kv, dv) = (
                layer_view(&colour_tex),
                layer_view(&class_tex),
                layer_view(&depth_tex),
            );
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("instance"),
                color_attachments: &[
                    Some(wgpu::RenderPassColorAttachment {
                        view: &cv,
                        depth_slice: None,
                        resolve_target: None,
                        ops: wgpu::Operations {
                            load: wgpu::LoadOp::Clear(SKY),
                            store: wgpu::StoreOp::Store,
                        },
                    }),
                    Some(wgpu::RenderPassColorAttachment {
                        view: &kv,
                        depth_slice: None,
                        resolve_target: None,
                        ops: wgpu::Operations {
                            load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                            store: wgpu::StoreOp::Store,
                        },
                    }),
                ],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &dv,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Discard,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&self.pipeline);
            for frame in 0..4u32 {
                let range = ranges[(layer * 4 + frame) as usize].clone();
                for cam in 0..4u32 {
                    let view = (layer * 16 + frame * 4 + cam) as u64;
                    pass.set_viewport(
                        (cam * size) as f32,
                        (frame * size) as f32,
                        size as f32,
                        size as f32,
                        0.0,
                        1.0,
                    );
                    pass.set_bind_group(
                        0,
                        &bind,
                        &[(view * std::mem::size_of::<CameraUniform>() as u64) as u32],
                    );
                    pass.set_vertex_buffer(0, self.static_vb.slice(..));
                    pass.set_vertex_buffer(1, self.identity.slice(..));
                    pass.set_index_buffer(self.static_ib.slice(..), wgpu::IndexFormat::Uint32);
                    pass.draw_indexed(0..self.static_indices, 0, 0..1);
                    pass.set_vertex_buffer(0, self.car_vb.slice(..));
                    pass.set_vertex_buffer(1, object_buf.slice(..));
                    pass.set_index_buffer(self.car_ib.slice(..), wgpu::IndexFormat::Uint32);
                    pass.draw_indexed(0..self.car_indices, 0, range.clone());
                }
            }
        }
        for (tex, buf, row) in [
            (&colour_tex, &colour_out, colour_row),
            (&class_tex, &class_out, class_row),
        ] {
            encoder.copy_texture_to_buffer(
                wgpu::TexelCopyTextureInfo {
                    texture: tex,
                    mip_level: 0,
                    origin: wgpu::Origin3d::ZERO,
                    aspect: wgpu::TextureAspect::All,
                },
                wgpu::TexelCopyBufferInfo {
                    buffer: buf,
                    layout: wgpu::TexelCopyBufferLayout {
                        offset: 0,
                        bytes_per_row: Some(row),
                        rows_per_image: Some(atlas),
                    },
                },
                extent,
            );
        }
        self.queue.submit([encoder.finish()]);
        let (tx, rx) = mpsc::channel();
        for buf in [&colour_out, &class_out] {
            let tx = tx.clone();
            buf.slice(..).map_async(wgpu::MapMode::Read, move |r| {
                let _ = tx.send(r);
            });
        }
        Ok(PendingBatch {
            count: n as usize,
            colour: colour_out,
            classes: class_out,
            done: rx,
        })
    }

    /// Waits for a submitted batch and unpacks its images.
    pub fn finish(&self, pending: PendingBatch) -> Result<Vec<RenderedInstance>, RenderError> {
        self.device
            .poll(wgpu::PollType::Wait {
                submission_index: None,
                timeout: None,
            })
            .map_err(|e| RenderError::Readback(e.to_string()))?;
        for _ in 0..2 {
            pending
                .done
                .recv()
                .map_err(|e| RenderError::Readback(e.to_string()))?
                .map_err(|e| RenderError::Readback(e.to_string()))?;
        }
        let size = self.config.image_size as usize;
        let atlas = size * 4;
        let colour_row = padded_row(atlas as u32 * 4) as usize;
        let class_row = padded_row(atlas as u32) as usize;
        let colour = pending
            .colour
            .slice(..)
            .get_mapped_range()
            .map_err(|e| RenderError::Readback(e.to_string()))?;
        let classes = pending
            .classes
            .slice(..)
            .get_mapped_range()
            .map_err(|e| RenderError::Readback(e.to_string()))?;
        let mut out = Vec::with_capacity(pending.count);
        for layer in 0..pending.count {
            let mut rgb = vec![0u8; 16 * size * size * 3];
            let mut cls = vec![0u8; 16 * size * size];
            for frame in 0..4 {
                for cam in 0..4 {
                    let view = frame * 4 + cam;
                    for row in 0..size {
                        let src_y = layer * atlas + frame * size + row;
                        let c0 = src_y * colour_row + cam * size * 4;
                        let dst = (view * size + row) * size * 3;
                        for px in 0..size {
                            rgb[dst + px * 3..dst + px * 3 + 3]
                                .copy_from_slice(&colour[c0 + px * 4..c0 + px * 4 + 3]);
                        }
                        let k0 = src_y * class_row + cam * size;
                        let kd = (view * size + row) * size;
                        cls[kd..kd + size].copy_from_slice(&classes[k0..k0 + size]);
                    }
                }
            }
            out.push(RenderedInstance { rgb, classes: cls });
        }
        drop(colour);
        drop(classes);
        pending.colour.unmap();
        pending.classes.unmap();
        Ok(out)
    }
}
