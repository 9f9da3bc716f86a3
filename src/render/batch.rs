//! Drawing and reading back batches: every instance of a batch drawn into one layer of the
//! off-screen target (4 frames × 4 cameras), copied out asynchronously and unpacked per view.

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
    /// RGB bytes `[4 frames][4 cameras][H][W][3]`.
    pub rgb: Vec<u8>,
    /// Class ids `[4 frames][4 cameras][H][W]` (see [`super::scene::class`]).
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

impl Renderer {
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
        let OffscreenTarget {
            colour: colour_tex,
            class: class_tex,
            depth: depth_tex,
        } = offscreen_target(&self.device, extent);

        // Cameras: one uniform per view; objects: every vehicle of every frame.
        let mut cameras = Vec::with_capacity(n as usize * 16);
        let mut objects = Vec::new();
        let mut ranges = Vec::with_capacity(n as usize * 4);
        // Per view: the index ranges of the static scene it draws.
        let mut static_draws: Vec<Vec<std::ops::Range<u32>>> = Vec::with_capacity(n as usize * 16);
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
                    let mut draws = Vec::new();
                    if self.cull {
                        self.static_clusters.visible(&vp, &mut draws);
                    } else {
                        draws.push(0..self.static_indices);
                    }
                    static_draws.push(draws);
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
                    for draw in &static_draws[view as usize] {
                        pass.draw_indexed(draw.clone(), 0, 0..1);
                    }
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
