//! Draws a [`FrameContent`] off-screen and reads the picture back: multisampled colour and
//! depth targets, one instance buffer per frame, opaque solids first, then see-through ones
//! far to near with blending and no depth writes.

use bytemuck::{Pod, Zeroable};
use wgpu::util::DeviceExt;

use crate::camera::Camera;
use std::sync::Arc;

use crate::content::{FrameContent, Instance, MeshKind};
use crate::gpu::Gpu;
use crate::mesh::{Mesh, Vertex};
use crate::RenderError;

/// sRGB-encoded 8-bit: what PNG and video want, and the encoding is the GPU's job.
const COLOUR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// Shading constants: ambient, diffuse, specular, shininess.
pub const SHADING: [f32; 4] = [0.28, 0.72, 0.25, 48.0];

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct Globals {
    view_proj: [[f32; 4]; 4],
    eye: [f32; 4],
    light: [f32; 4],
    shading: [f32; 4],
}

struct GpuMesh {
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    count: u32,
}

/// Picture size and quality.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderSize {
    pub width: u32,
    pub height: u32,
    /// 1 or 4.
    pub msaa: u32,
}

/// An off-screen renderer for one picture size.
pub struct Renderer {
    gpu: Gpu,
    size: RenderSize,
    /// Clear colour, linear light.
    background: [f64; 3],
    opaque: wgpu::RenderPipeline,
    translucent: wgpu::RenderPipeline,
    globals: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    /// The unit primitives, then the loaded meshes of `loaded`.
    meshes: Vec<GpuMesh>,
    /// The loaded meshes on the GPU (the frame content's, compared by pointer).
    loaded: Arc<[Mesh]>,
    /// Opaque instances' range in `staging`, by mesh.
    ranges: Vec<(usize, usize)>,
    instances: wgpu::Buffer,
    instance_capacity: usize,
    staging: Vec<Instance>,
    /// Mesh of each see-through instance in `staging`, in drawing order.
    translucent_kinds: Vec<MeshKind>,
    msaa_view: Option<wgpu::TextureView>,
    resolved: wgpu::Texture,
    resolved_view: wgpu::TextureView,
    depth_view: wgpu::TextureView,
    readback: wgpu::Buffer,
    padded_row: u32,
}

impl Renderer {
    /// `background_srgb`: the clear colour as it should appear in the picture.
    pub fn new(
        gpu: Gpu,
        size: RenderSize,
        background_srgb: [f64; 3],
    ) -> Result<Renderer, RenderError> {
        let background = background_srgb;
        let max = gpu.device.limits().max_texture_dimension_2d;
        if size.width > max || size.height > max {
            return Err(RenderError::Size(format!(
                "{}×{} exceeds this adapter's {max}",
                size.width, size.height
            )));
        }
        let device = &gpu.device;
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("pivot shader"),
            source: wgpu::ShaderSource::Wgsl(include_str!("shader.wgsl").into()),
        });
        let globals = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("globals"),
            size: std::mem::size_of::<Globals>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("globals"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("globals"),
            layout: &layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: globals.as_entire_binding(),
            }],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("pivot"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = |blend: bool| {
            let vertex_attributes = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3];
            let instance_attributes = wgpu::vertex_attr_array![
                2 => Float32x4, 3 => Float32x4, 4 => Float32x4, 5 => Float32x4,
                6 => Float32x4, 7 => Float32x4, 8 => Float32x4, 9 => Float32x4
            ];
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(if blend { "translucent" } else { "opaque" }),
                layout: Some(&pipeline_layout),
                vertex: wgpu::VertexState {
                    module: &shader,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers: &[
                        Some(wgpu::VertexBufferLayout {
                            array_stride: std::mem::size_of::<Vertex>() as u64,
                            step_mode: wgpu::VertexStepMode::Vertex,
                            attributes: &vertex_attributes,
                        }),
                        Some(wgpu::VertexBufferLayout {
                            array_stride: std::mem::size_of::<Instance>() as u64,
                            step_mode: wgpu::VertexStepMode::Instance,
                            attributes: &instance_attributes,
                        }),
                    ],
                },
                primitive: wgpu::PrimitiveState {
                    cull_mode: (!blend).then_some(wgpu::Face::Back),
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(!blend),
                    depth_compare: Some(wgpu::CompareFunction::Less),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: wgpu::MultisampleState {
                    count: size.msaa,
                    ..Default::default()
                },
                fragment: Some(wgpu::FragmentState {
                    module: &shader,
                    entry_point: Some("fs_main"),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: COLOUR_FORMAT,
                        blend: blend.then_some(wgpu::BlendState::ALPHA_BLENDING),
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let opaque = pipeline(false);
        let translucent = pipeline(true);
        let meshes = Mesh::primitives()
            .iter()
            .map(|m| upload(device, m))
            .collect();
        let extent = wgpu::Extent3d {
            width: size.width,
            height: size.height,
            depth_or_array_layers: 1,
        };
        let texture = |label, format, samples, usage| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: extent,
                mip_level_count: 1,
                sample_count: samples,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let attachment = wgpu::TextureUsages::RENDER_ATTACHMENT;
        let msaa_view = (size.msaa > 1).then(|| {
            texture("msaa colour", COLOUR_FORMAT, size.msaa, attachment)
                .create_view(&Default::default())
        });
        let resolved = texture(
            "colour",
            COLOUR_FORMAT,
            1,
            attachment | wgpu::TextureUsages::COPY_SRC,
        );
        let resolved_view = resolved.create_view(&Default::default());
        let depth_view =
            texture("depth", DEPTH_FORMAT, size.msaa, attachment).create_view(&Default::default());
        let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let padded_row = (size.width * 4).div_ceil(align) * align;
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: padded_row as u64 * size.height as u64,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let instance_capacity = 256;
        let instances = Self::instance_buffer(device, instance_capacity);
        Ok(Renderer {
            gpu,
            size,
            background,
            opaque,
            translucent,
            globals,
            bind_group,
            meshes,
            loaded: Arc::from(Vec::new()),
            ranges: Vec::new(),
            instances,
            instance_capacity,
            staging: Vec::with_capacity(instance_capacity),
            translucent_kinds: Vec::new(),
            msaa_view,
            resolved,
            resolved_view,
            depth_view,
            readback,
            padded_row,
        })
    }

    fn instance_buffer(device: &wgpu::Device, capacity: usize) -> wgpu::Buffer {
        device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("instances"),
            size: (capacity * std::mem::size_of::<Instance>()) as u64,
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        })
    }

    /// Puts the frame's loaded meshes on the GPU when they are not the ones already there.
    fn upload_loaded(&mut self, meshes: &Arc<[Mesh]>) {
        if Arc::ptr_eq(&self.loaded, meshes) {
            return;
        }
        self.meshes.truncate(MeshKind::PRIMITIVES);
        let device = &self.gpu.device;
        self.meshes.extend(meshes.iter().map(|m| upload(device, m)));
        self.loaded = meshes.clone();
    }

    pub fn size(&self) -> RenderSize {
        self.size
    }

    pub fn adapter(&self) -> &str {
        &self.gpu.adapter
    }

    /// Renders and reads back: `rgba` gets width × height × 4 bytes, rows top to bottom.
    pub fn render(
        &mut self,
        camera: &Camera,
        content: &mut FrameContent,
        rgba: &mut Vec<u8>,
    ) -> Result<(), RenderError> {
        self.draw(camera, content);
        self.read_back(rgba)
    }

    fn draw(&mut self, camera: &Camera, content: &mut FrameContent) {
        self.upload_loaded(content.meshes());
        let vp = camera.view_projection().cast::<f32>();
        let light = camera.light_direction();
        let globals = Globals {
            view_proj: vp.into(),
            eye: [
                camera.eye.x as f32,
                camera.eye.y as f32,
                camera.eye.z as f32,
                1.0,
            ],
            light: [light.x as f32, light.y as f32, light.z as f32, 0.0],
            shading: SHADING,
        };
        let queue = &self.gpu.queue;
        queue.write_buffer(&self.globals, 0, bytemuck::bytes_of(&globals));

        // One buffer: opaque instances by mesh, then see-through ones far to near.
        self.staging.clear();
        self.ranges.clear();
        for index in 0..content.mesh_count() {
            let start = self.staging.len();
            self.staging
                .extend_from_slice(content.opaque(MeshKind::from_index(index)));
            self.ranges.push((start, self.staging.len()));
        }
        let translucent_start = self.staging.len();
        let translucent = content.translucent_back_to_front(&camera.eye);
        self.translucent_kinds.clear();
        self.translucent_kinds
            .extend(translucent.iter().map(|(k, _)| *k));
        self.staging.extend(translucent.iter().map(|(_, i)| *i));
        if self.staging.len() > self.instance_capacity {
            self.instance_capacity = self.staging.len().next_power_of_two();
            self.instances = Self::instance_buffer(&self.gpu.device, self.instance_capacity);
        }
        if !self.staging.is_empty() {
            queue.write_buffer(&self.instances, 0, bytemuck::cast_slice(&self.staging));
        }

        let mut encoder = self
            .gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("frame"),
            });
        {
            let [r, g, b] = self.background;
            let (view, resolve_target) = match &self.msaa_view {
                Some(msaa) => (msaa, Some(&self.resolved_view)),
                None => (&self.resolved_view, None),
            };
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("scene"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view,
                    depth_slice: None,
                    resolve_target,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color { r, g, b, a: 1.0 }),
                        // With multisampling only the resolved picture is kept.
                        store: match resolve_target {
                            Some(_) => wgpu::StoreOp::Discard,
                            None => wgpu::StoreOp::Store,
                        },
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &self.depth_view,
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
            pass.set_bind_group(0, &self.bind_group, &[]);
            let stride = std::mem::size_of::<Instance>() as u64;
            let draw = |pass: &mut wgpu::RenderPass, kind: MeshKind, start: usize, end: usize| {
                if let Some(mesh) = self.meshes.get(kind.index()).filter(|_| end > start) {
                    pass.set_vertex_buffer(0, mesh.vertices.slice(..));
                    pass.set_vertex_buffer(
                        1,
                        self.instances
                            .slice(start as u64 * stride..end as u64 * stride),
                    );
                    pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
                    pass.draw_indexed(0..mesh.count, 0, 0..(end - start) as u32);
                }
            };
            pass.set_pipeline(&self.opaque);
            // The robot's meshes first: what they hide of the floor is then never shaded.
            let order = (MeshKind::PRIMITIVES..self.ranges.len()).chain(0..MeshKind::PRIMITIVES);
            for index in order {
                if let Some(&(start, end)) = self.ranges.get(index) {
                    draw(&mut pass, MeshKind::from_index(index), start, end);
                }
            }
            pass.set_pipeline(&self.translucent);
            for (i, kind) in self.translucent_kinds.iter().enumerate() {
                let at = translucent_start + i;
                draw(&mut pass, *kind, at, at + 1);
            }
        }
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &self.resolved,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(self.padded_row),
                    rows_per_image: Some(self.size.height),
                },
            },
            wgpu::Extent3d {
                width: self.size.width,
                height: self.size.height,
                depth_or_array_layers: 1,
            },
        );
        queue.submit([encoder.finish()]);
    }

    fn read_back(&mut self, rgba: &mut Vec<u8>) -> Result<(), RenderError> {
        let slice = self.readback.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.gpu
            .device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| RenderError::Gpu(format!("waiting for the frame: {e}")))?;
        rx.recv()
            .map_err(|e| RenderError::Gpu(e.to_string()))?
            .map_err(|e| RenderError::Gpu(format!("reading the frame back: {e}")))?;
        {
            let mapped = slice
                .get_mapped_range()
                .map_err(|e| RenderError::Gpu(e.to_string()))?;
            let row = self.size.width as usize * 4;
            rgba.clear();
            for line in mapped.chunks(self.padded_row as usize) {
                rgba.extend_from_slice(&line[..row]);
            }
        }
        self.readback.unmap();
        Ok(())
    }
}

fn upload(device: &wgpu::Device, mesh: &Mesh) -> GpuMesh {
    GpuMesh {
        vertices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("vertices"),
            contents: bytemuck::cast_slice(&mesh.vertices),
            usage: wgpu::BufferUsages::VERTEX,
        }),
        indices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("indices"),
            contents: bytemuck::cast_slice(&mesh.indices),
            usage: wgpu::BufferUsages::INDEX,
        }),
        count: mesh.indices.len() as u32,
    }
}
