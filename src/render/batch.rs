//! Drawing and reading back batches: every instance of a batch drawn into one layer of the
//! off-screen target (an atlas of its frames × cameras), copied out asynchronously and unpacked
//! per view.

use std::ops::Range;
use std::sync::mpsc;

use glam::{Mat4, Vec3};
use wgpu::util::DeviceExt;

use super::camera::CameraUniform;
use super::device::{offscreen_target, ObjectInstance, OffscreenTarget};
use super::{RenderError, Renderer};
use crate::trial::Frame;

/// One rendered instance.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderedInstance {
    /// RGB bytes `[frames][cameras][H][W][3]` (the renderer's layout).
    pub rgb: Vec<u8>,
    /// Class ids `[frames][cameras][H][W]` (see [`super::scene::class`]).
    pub classes: Vec<u8>,
}

/// The colour target's clear colour: the sky.
const SKY: wgpu::Color = wgpu::Color {
    r: 0.62,
    g: 0.74,
    b: 0.90,
    a: 1.0,
};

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

/// What every view of a batch draws: one camera uniform and the static scene's index ranges per
/// view (instance-, then frame-, then camera-major), and every frame's vehicles with the range of
/// them each frame draws.
struct BatchViews {
    cameras: Vec<CameraUniform>,
    static_draws: Vec<Vec<Range<u32>>>,
    objects: Vec<ObjectInstance>,
    frame_objects: Vec<Range<u32>>,
}

/// A batch's views on the device: the camera uniforms (bound at a dynamic offset per view) and
/// the vehicles' instance buffer.
struct ViewBuffers {
    bind: wgpu::BindGroup,
    objects: wgpu::Buffer,
    /// Kept alive while the bind group refers to it.
    _cameras: wgpu::Buffer,
}

/// The read-back buffers of a batch and their padded row lengths.
struct Readback {
    colour: wgpu::Buffer,
    classes: wgpu::Buffer,
    colour_row: u32,
    class_row: u32,
}

/// The model matrix and tint of a vehicle at its pose.
fn vehicle_instance(v: &crate::trial::VehiclePose) -> ObjectInstance {
    let m = Mat4::from_translation(Vec3::new(v.x, v.y, 0.0))
        * Mat4::from_rotation_z(v.yaw)
        * Mat4::from_scale(Vec3::new(v.model.length, v.model.width, v.model.height));
    ObjectInstance {
        model: m.to_cols_array_2d(),
        tint: [
            v.colour[0] as f32 / 255.0,
            v.colour[1] as f32 / 255.0,
            v.colour[2] as f32 / 255.0,
            1.0,
        ],
    }
}

impl Renderer {
    /// Renders a batch of instances, each of the layout's frames with the ego first, and waits
    /// for the images.
    pub fn render(&self, instances: &[&[Frame]]) -> Result<Vec<RenderedInstance>, RenderError> {
        let pending = self.submit(instances)?;
        self.finish(pending)
    }

    /// Submits a batch for rendering and starts copying it back; returns at once.
    pub fn submit(&self, instances: &[&[Frame]]) -> Result<PendingBatch, RenderError> {
        let extent = self.batch_extent(instances)?;
        let target = offscreen_target(&self.device, extent);
        let views = self.batch_views(instances);
        let buffers = self.upload_views(&views);
        let readback = self.readback(extent);
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("batch"),
            });
        for layer in 0..extent.depth_or_array_layers {
            self.draw_layer(&mut encoder, &target, layer, &views, &buffers);
        }
        for (tex, buf, row) in [
            (&target.colour, &readback.colour, readback.colour_row),
            (&target.class, &readback.classes, readback.class_row),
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
                        rows_per_image: Some(extent.height),
                    },
                },
                extent,
            );
        }
        self.queue.submit([encoder.finish()]);
        let (tx, rx) = mpsc::channel();
        for buf in [&readback.colour, &readback.classes] {
            let tx = tx.clone();
            buf.slice(..).map_async(wgpu::MapMode::Read, move |r| {
                let _ = tx.send(r);
            });
        }
        Ok(PendingBatch {
            count: instances.len(),
            colour: readback.colour,
            classes: readback.classes,
            done: rx,
        })
    }

    /// The off-screen target's extent for `instances`: one atlas (cameras across, frames down)
    /// per instance. Refuses an empty batch, an instance whose frames do not match the layout or
    /// lack the ego, and a batch or atlas past the adapter's limits.
    fn batch_extent(&self, instances: &[&[Frame]]) -> Result<wgpu::Extent3d, RenderError> {
        let n = instances.len() as u32;
        if n == 0 {
            return Err(RenderError::Invalid("an empty batch".into()));
        }
        let frames = self.layout.frame_count();
        if let Some(bad) = instances
            .iter()
            .find(|f| f.len() != frames || f.iter().any(|fr| fr.vehicles.is_empty()))
        {
            return Err(RenderError::Invalid(format!(
                "an instance needs {frames} frames with the ego first, got {}",
                bad.len()
            )));
        }
        let limits = self.device.limits();
        if n > limits.max_texture_array_layers {
            return Err(RenderError::Invalid(format!(
                "batch of {n} exceeds the adapter's {} texture layers",
                limits.max_texture_array_layers
            )));
        }
        let size = self.config.image_size;
        let (width, height) = (
            size * self.layout.camera_count() as u32,
            size * frames as u32,
        );
        if width.max(height) > limits.max_texture_dimension_2d {
            return Err(RenderError::Invalid(format!(
                "an atlas of {width} × {height} px exceeds the adapter's {} px",
                limits.max_texture_dimension_2d
            )));
        }
        Ok(wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: n,
        })
    }

    /// Every view of the batch: each camera of the layout on the ego (the frame's first vehicle)
    /// of each frame, the static scene's parts it meets, and the frame's vehicles.
    fn batch_views(&self, instances: &[&[Frame]]) -> BatchViews {
        let per_instance = self.layout.views();
        let mut views = BatchViews {
            cameras: Vec::with_capacity(instances.len() * per_instance),
            static_draws: Vec::with_capacity(instances.len() * per_instance),
            objects: Vec::new(),
            frame_objects: Vec::with_capacity(instances.len() * self.layout.frame_count()),
        };
        for frames in instances {
            for frame in frames.iter() {
                let start = views.objects.len() as u32;
                views
                    .objects
                    .extend(frame.vehicles.iter().map(vehicle_instance));
                views.frame_objects.push(start..views.objects.len() as u32);
                let ego = &frame.vehicles[0];
                for cam in 0..self.layout.camera_count() {
                    let (vp, eye) = self.camera(ego.x, ego.y, ego.yaw, cam);
                    let mut draws = Vec::new();
                    if self.cull {
                        self.static_clusters.visible(&vp, &mut draws);
                    } else {
                        draws.push(0..self.static_indices);
                    }
                    views.static_draws.push(draws);
                    views.cameras.push(CameraUniform {
                        view_proj: vp.to_cols_array_2d(),
                        eye: [eye.x, eye.y, eye.z, 1.0],
                        _pad: [0.0; 44],
                    });
                }
            }
        }
        views
    }

    /// Uploads the batch's camera uniforms and vehicles.
    fn upload_views(&self, views: &BatchViews) -> ViewBuffers {
        let cameras = self
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("cameras"),
                contents: bytemuck::cast_slice(&views.cameras),
                usage: wgpu::BufferUsages::UNIFORM,
            });
        let objects = self
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("vehicles"),
                contents: bytemuck::cast_slice(&views.objects),
                usage: wgpu::BufferUsages::VERTEX,
            });
        let bind = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("camera"),
            layout: &self.camera_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &cameras,
                    offset: 0,
                    size: wgpu::BufferSize::new(std::mem::size_of::<CameraUniform>() as u64),
                }),
            }],
        });
        ViewBuffers {
            bind,
            objects,
            _cameras: cameras,
        }
    }

    /// Mappable buffers for the colour (RGBA) and class (one byte) atlases of `extent`.
    fn readback(&self, extent: wgpu::Extent3d) -> Readback {
        let colour_row = padded_row(extent.width * 4);
        let class_row = padded_row(extent.width);
        let buffer = |label, row: u32| {
            self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: row as u64 * extent.height as u64 * extent.depth_or_array_layers as u64,
                usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                mapped_at_creation: false,
            })
        };
        Readback {
            colour: buffer("colour read-back", colour_row),
            classes: buffer("class read-back", class_row),
            colour_row,
            class_row,
        }
    }

    /// One render pass drawing instance `layer` of the batch into its atlas layer: for every
    /// frame and camera, the viewport of that view, the static scene's parts it meets, then the
    /// frame's vehicles.
    fn draw_layer(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        target: &OffscreenTarget,
        layer: u32,
        views: &BatchViews,
        buffers: &ViewBuffers,
    ) {
        let mut pass = begin_layer_pass(encoder, target, layer);
        pass.set_pipeline(&self.pipeline);
        let size = self.config.image_size;
        let (frames, cams) = (
            self.layout.frame_count() as u32,
            self.layout.camera_count() as u32,
        );
        for frame in 0..frames {
            let range = views.frame_objects[(layer * frames + frame) as usize].clone();
            for cam in 0..cams {
                let view = ((layer * frames + frame) * cams + cam) as u64;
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
                    &buffers.bind,
                    &[(view * std::mem::size_of::<CameraUniform>() as u64) as u32],
                );
                pass.set_vertex_buffer(0, self.static_vb.slice(..));
                pass.set_vertex_buffer(1, self.identity.slice(..));
                pass.set_index_buffer(self.static_ib.slice(..), wgpu::IndexFormat::Uint32);
                for draw in &views.static_draws[view as usize] {
                    pass.draw_indexed(draw.clone(), 0, 0..1);
                }
                pass.set_vertex_buffer(0, self.car_vb.slice(..));
                pass.set_vertex_buffer(1, buffers.objects.slice(..));
                pass.set_index_buffer(self.car_ib.slice(..), wgpu::IndexFormat::Uint32);
                pass.draw_indexed(0..self.car_indices, 0, range.clone());
            }
        }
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
        let (frames, cams) = (self.layout.frame_count(), self.layout.camera_count());
        let (atlas_width, atlas_height) = (size * cams, size * frames);
        let colour_row = padded_row(atlas_width as u32 * 4) as usize;
        let class_row = padded_row(atlas_width as u32) as usize;
        let views = self.layout.views();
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
            let mut rgb = vec![0u8; views * size * size * 3];
            let mut cls = vec![0u8; views * size * size];
            for frame in 0..frames {
                for cam in 0..cams {
                    let view = self.layout.view(frame, cam);
                    for row in 0..size {
                        let src_y = layer * atlas_height + frame * size + row;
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

/// A render pass into layer `layer` of the target's colour, class and depth textures, cleared
/// to the sky, no class and the far plane.
fn begin_layer_pass<'e>(
    encoder: &'e mut wgpu::CommandEncoder,
    target: &OffscreenTarget,
    layer: u32,
) -> wgpu::RenderPass<'e> {
    let layer_view = |t: &wgpu::Texture| {
        t.create_view(&wgpu::TextureViewDescriptor {
            dimension: Some(wgpu::TextureViewDimension::D2),
            base_array_layer: layer,
            array_layer_count: Some(1),
            ..Default::default()
        })
    };
    let (cv, kv, dv) = (
        layer_view(&target.colour),
        layer_view(&target.class),
        layer_view(&target.depth),
    );
    encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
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
    })
}
