//! The wgpu side: pipelines, instance buffers, a multisampled pass, and offscreen images.

use std::borrow::Cow;

use bytemuck::{Pod, Zeroable};
use glam::Vec2;
use wgpu::util::DeviceExt as _;

use crate::RenderError;
use crate::camera::Camera;
use crate::models::{Models, Part};
use crate::scene::{Capsule, Frame, PartInstance, Particle};

/// Samples per pixel: edges of meshes are anti-aliased by multisampling, capsules also by
/// their distance field.
pub const SAMPLE_COUNT: u32 = 4;
/// The largest image side [`Offscreen`] renders.
pub const MAX_SIDE: u32 = 8192;

const COMMON: &str = include_str!("shaders/common.wgsl");
/// The renderer's shaders, by file name (under `crates/render/src/shaders/`).
pub const SHADERS: [(&str, &str); 5] = [
    ("wall.wgsl", include_str!("shaders/wall.wgsl")),
    ("capsule.wgsl", include_str!("shaders/capsule.wgsl")),
    ("part.wgsl", include_str!("shaders/part.wgsl")),
    ("particle.wgsl", include_str!("shaders/particle.wgsl")),
    ("blit.wgsl", include_str!("shaders/blit.wgsl")),
];

/// Parses and validates a shader (after the shared prelude) with naga, so a mistake is
/// reported with the file, line and column instead of a panic inside the driver.
///
/// ```
/// assert!(render::check_shader("ok.wgsl", "@vertex fn vs_main() -> @builtin(position) vec4<f32> { return vec4<f32>(0.0); }").is_ok());
/// let err = render::check_shader("broken.wgsl", "fn oops( {").unwrap_err();
/// assert!(err.to_string().starts_with("shader broken.wgsl:"));
/// ```
///
/// # Errors
/// [`RenderError::Shader`] naming `file`.
pub fn check_shader(file: &str, source: &str) -> Result<(), RenderError> {
    use wgpu::naga;
    let full = format!("{COMMON}\n{source}");
    let fail = |message: String| RenderError::Shader {
        file: file.to_string(),
        message,
    };
    let module = naga::front::wgsl::parse_str(&full)
        .map_err(|e| fail(e.emit_to_string_with_path(&full, file)))?;
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::empty(),
    )
    .validate(&module)
    .map_err(|e| fail(e.emit_to_string_with_path(&full, file)))?;
    Ok(())
}

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
struct Globals {
    view_proj: [[f32; 4]; 4],
    inv_view_proj: [[f32; 4]; 4],
    viewport: [f32; 2],
    px_per_unit: f32,
    time: f32,
    bounds_min: [f32; 2],
    bounds_max: [f32; 2],
    wind: [f32; 2],
    _pad: [f32; 2],
    waterfall: [f32; 4],
}

/// What the cached wall depends on: the camera, the picture size, bounds and waterfall.
/// Compared bit for bit: any change at all redraws the cache.
type WallKey = [u32; 14];

/// A growable GPU buffer of instances.
struct Instances {
    buffer: wgpu::Buffer,
    capacity: u64,
    len: u32,
    label: &'static str,
}

impl Instances {
    fn new(device: &wgpu::Device, label: &'static str) -> Self {
        let capacity = 4096;
        Self {
            buffer: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: capacity,
                usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            capacity,
            len: 0,
            label,
        }
    }

    fn upload<T: Pod>(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, data: &[T]) {
        let bytes: &[u8] = bytemuck::cast_slice(data);
        let needed = bytes.len() as u64;
        if needed > self.capacity {
            self.capacity = needed.next_power_of_two();
            self.buffer = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(self.label),
                size: self.capacity,
                usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
        }
        if !bytes.is_empty() {
            queue.write_buffer(&self.buffer, 0, bytes);
        }
        self.len = data.len() as u32;
    }
}

struct GpuMesh {
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    count: u32,
}

/// A 2D texture of one mip level to draw into.
fn new_texture(
    device: &wgpu::Device,
    label: &str,
    size: [u32; 2],
    format: wgpu::TextureFormat,
    sample_count: u32,
    usage: wgpu::TextureUsages,
) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width: size[0],
            height: size[1],
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: usage | wgpu::TextureUsages::RENDER_ATTACHMENT,
        view_formats: &[],
    })
}

/// What the latest frame drew.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct DrawStats {
    /// Draw calls issued (constant in the number of agents: every kind of thing is one
    /// instanced call).
    pub draw_calls: u32,
    /// Instances drawn, all kinds together.
    pub instances: u32,
}

/// Draws frames into any texture view of the format it was made for.
///
/// Typical use: build a [`Frame`] from the world, [`Renderer::prepare`] it, then
/// [`Renderer::render`] into a view (a window's surface, an egui texture, or an
/// [`Offscreen`] image).
pub struct Renderer {
    format: wgpu::TextureFormat,
    globals: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    wall: wgpu::RenderPipeline,
    blit: wgpu::RenderPipeline,
    cache_layout: wgpu::BindGroupLayout,
    /// The wall drawn once per view: texture, view, bind group, and what it shows.
    wall_cache: Option<(wgpu::Texture, wgpu::TextureView, wgpu::BindGroup, WallKey)>,
    wall_key: WallKey,
    capsules: wgpu::RenderPipeline,
    parts: wgpu::RenderPipeline,
    particles: wgpu::RenderPipeline,
    meshes: Vec<GpuMesh>,
    under: Instances,
    over: Instances,
    part_instances: Instances,
    particle_instances: Instances,
    part_ranges: [(u32, u32); 7],
    last_particles: Vec<Particle>,
    msaa: Option<(wgpu::Texture, wgpu::TextureView, [u32; 2])>,
    stats: DrawStats,
}

impl std::fmt::Debug for Renderer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Renderer")
            .field("format", &self.format)
            .field("stats", &self.stats)
            .finish_non_exhaustive()
    }
}

fn pipeline(
    device: &wgpu::Device,
    layout: &wgpu::PipelineLayout,
    module: &wgpu::ShaderModule,
    label: &str,
    buffers: &[Option<wgpu::VertexBufferLayout<'_>>],
    format: wgpu::TextureFormat,
    samples: u32,
) -> wgpu::RenderPipeline {
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(label),
        layout: Some(layout),
        vertex: wgpu::VertexState {
            module,
            entry_point: Some("vs_main"),
            compilation_options: wgpu::PipelineCompilationOptions::default(),
            buffers,
        },
        primitive: wgpu::PrimitiveState::default(),
        depth_stencil: None,
        multisample: wgpu::MultisampleState {
            count: samples,
            mask: !0,
            alpha_to_coverage_enabled: false,
        },
        fragment: Some(wgpu::FragmentState {
            module,
            entry_point: Some("fs_main"),
            compilation_options: wgpu::PipelineCompilationOptions::default(),
            targets: &[Some(wgpu::ColorTargetState {
                format,
                blend: Some(wgpu::BlendState::ALPHA_BLENDING),
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        multiview_mask: None,
        cache: None,
    })
}

impl Renderer {
    /// A renderer drawing into views of `format`, with the body parts of `models`.
    ///
    /// # Errors
    /// [`RenderError::Shader`] if a shader does not validate (naming the file),
    /// [`RenderError::Gpu`] if the device refuses a pipeline.
    pub fn new(
        device: &wgpu::Device,
        format: wgpu::TextureFormat,
        models: &Models,
    ) -> Result<Self, RenderError> {
        for (file, source) in SHADERS {
            check_shader(file, source)?;
        }
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let module = |i: usize| {
            let (file, source) = SHADERS[i];
            device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(file),
                source: wgpu::ShaderSource::Wgsl(Cow::Owned(format!("{COMMON}\n{source}"))),
            })
        };
        let globals = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("globals"),
            size: std::mem::size_of::<Globals>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bgl = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("globals"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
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
            layout: &bgl,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: globals.as_entire_binding(),
            }],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("stick-solo"),
            bind_group_layouts: &[Some(&bgl)],
            immediate_size: 0,
        });
        let capsule_layout = wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<Capsule>() as u64,
            step_mode: wgpu::VertexStepMode::Instance,
            attributes: &wgpu::vertex_attr_array![0 => Float32x2, 1 => Float32x2, 2 => Float32x3, 3 => Float32x4],
        };
        // The capsule's colour sits after one padding float.
        let capsule_attrs = [
            wgpu::VertexAttribute {
                format: wgpu::VertexFormat::Float32x2,
                offset: 0,
                shader_location: 0,
            },
            wgpu::VertexAttribute {
                format: wgpu::VertexFormat::Float32x2,
                offset: 8,
                shader_location: 1,
            },
            wgpu::VertexAttribute {
                format: wgpu::VertexFormat::Float32x3,
                offset: 16,
                shader_location: 2,
            },
            wgpu::VertexAttribute {
                format: wgpu::VertexFormat::Float32x4,
                offset: 32,
                shader_location: 3,
            },
        ];
        let capsule_layout = wgpu::VertexBufferLayout {
            attributes: &capsule_attrs,
            ..capsule_layout
        };
        let vertex_layout = wgpu::VertexBufferLayout {
            array_stride: 12,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &wgpu::vertex_attr_array![0 => Float32x2, 1 => Float32],
        };
        let part_attrs = [
            wgpu::VertexAttribute {
                format: wgpu::VertexFormat::Float32x2,
                offset: 0,
                shader_location: 2,
            },
            wgpu::VertexAttribute {
                format: wgpu::VertexFormat::Float32x2,
                offset: 8,
                shader_location: 3,
            },
            wgpu::VertexAttribute {
                format: wgpu::VertexFormat::Float32x2,
                offset: 16,
                shader_location: 4,
            },
            wgpu::VertexAttribute {
                format: wgpu::VertexFormat::Float32x4,
                offset: 32,
                shader_location: 5,
            },
        ];
        let part_layout = wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<PartInstance>() as u64,
            step_mode: wgpu::VertexStepMode::Instance,
            attributes: &part_attrs,
        };
        let particle_layout = wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<Particle>() as u64,
            step_mode: wgpu::VertexStepMode::Instance,
            attributes: &wgpu::vertex_attr_array![0 => Float32x2, 1 => Float32, 2 => Float32, 3 => Uint32],
        };
        let wall = pipeline(device, &layout, &module(0), "wall", &[], format, 1);
        let cache_bgl = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("wall cache"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float { filterable: false },
                    view_dimension: wgpu::TextureViewDimension::D2,
                    multisampled: false,
                },
                count: None,
            }],
        });
        let blit_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("wall blit"),
            bind_group_layouts: &[Some(&bgl), Some(&cache_bgl)],
            immediate_size: 0,
        });
        let blit = pipeline(
            device,
            &blit_layout,
            &module(4),
            "wall blit",
            &[],
            format,
            SAMPLE_COUNT,
        );
        let capsules = pipeline(
            device,
            &layout,
            &module(1),
            "capsules",
            &[Some(capsule_layout)],
            format,
            SAMPLE_COUNT,
        );
        let parts = pipeline(
            device,
            &layout,
            &module(2),
            "parts",
            &[Some(vertex_layout), Some(part_layout)],
            format,
            SAMPLE_COUNT,
        );
        let particles = pipeline(
            device,
            &layout,
            &module(3),
            "particles",
            &[Some(particle_layout)],
            format,
            SAMPLE_COUNT,
        );
        let meshes = Part::ALL
            .iter()
            .map(|&p| {
                let m = models.mesh(p);
                let verts: Vec<[f32; 3]> = m
                    .positions
                    .iter()
                    .zip(&m.shade)
                    .map(|(p, s)| [p[0], p[1], *s])
                    .collect();
                GpuMesh {
                    vertices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                        label: Some(p.file_name()),
                        contents: bytemuck::cast_slice(&verts),
                        usage: wgpu::BufferUsages::VERTEX,
                    }),
                    indices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                        label: Some(p.file_name()),
                        contents: bytemuck::cast_slice(&m.indices),
                        usage: wgpu::BufferUsages::INDEX,
                    }),
                    count: m.indices.len() as u32,
                }
            })
            .collect();
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(RenderError::Gpu(e.to_string()));
        }
        Ok(Self {
            format,
            globals,
            bind_group,
            wall,
            blit,
            cache_layout: cache_bgl,
            wall_cache: None,
            wall_key: [u32::MAX; 14],
            capsules,
            parts,
            particles,
            meshes,
            under: Instances::new(device, "under"),
            over: Instances::new(device, "over"),
            part_instances: Instances::new(device, "parts"),
            particle_instances: Instances::new(device, "particles"),
            part_ranges: [(0, 0); 7],
            last_particles: Vec::new(),
            msaa: None,
            stats: DrawStats::default(),
        })
    }

    /// The texture format it draws into.
    #[must_use]
    pub fn format(&self) -> wgpu::TextureFormat {
        self.format
    }

    /// What the latest [`Renderer::render`] drew.
    #[must_use]
    pub fn stats(&self) -> DrawStats {
        self.stats
    }

    /// Uploads a frame seen through `camera` in a picture `size` pixels. Particles are
    /// uploaded only when their emitters changed; their motion runs on the GPU.
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        frame: &Frame,
        camera: &Camera,
        size: [u32; 2],
    ) {
        let sizef = [size[0].max(1) as f32, size[1].max(1) as f32];
        let vp = camera.view_proj(sizef);
        let globals = Globals {
            view_proj: vp.to_cols_array_2d(),
            inv_view_proj: vp.inverse().to_cols_array_2d(),
            viewport: sizef,
            px_per_unit: camera.pixels_per_unit(sizef),
            time: frame.time,
            bounds_min: frame.bounds.0.to_array(),
            bounds_max: frame.bounds.1.to_array(),
            wind: if frame.wind.is_finite() {
                frame.wind
            } else {
                Vec2::ZERO
            }
            .to_array(),
            _pad: [0.0; 2],
            waterfall: frame.waterfall,
        };
        queue.write_buffer(&self.globals, 0, bytemuck::bytes_of(&globals));
        let w = frame.waterfall;
        self.wall_key = [
            camera.center.x,
            camera.center.y,
            camera.half_height,
            sizef[0],
            sizef[1],
            frame.bounds.0.x,
            frame.bounds.0.y,
            frame.bounds.1.x,
            frame.bounds.1.y,
            w[0],
            w[1],
            w[2],
            w[3],
            0.0,
        ]
        .map(f32::to_bits);
        self.under.upload(device, queue, &frame.under);
        self.over.upload(device, queue, &frame.over);
        self.part_instances.upload(device, queue, &frame.parts);
        self.part_ranges = frame.part_ranges;
        if frame.particles != self.last_particles {
            self.particle_instances
                .upload(device, queue, &frame.particles);
            self.last_particles.clone_from(&frame.particles);
        }
    }

    /// Draws the prepared frame into `target` (a view `size` pixels of this renderer's
    /// format), through a multisampled texture resolved into it.
    pub fn render(
        &mut self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::TextureView,
        size: [u32; 2],
    ) {
        let size = [size[0].max(1), size[1].max(1)];
        if self.msaa.as_ref().is_none_or(|m| m.2 != size) {
            let texture = new_texture(
                device,
                "msaa",
                [size[0], size[1]],
                self.format,
                SAMPLE_COUNT,
                wgpu::TextureUsages::RENDER_ATTACHMENT,
            );
            let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
            self.msaa = Some((texture, view, size));
        }
        // The rock only changes when the view does: draw it once into a cache.
        if self
            .wall_cache
            .as_ref()
            .is_none_or(|c| c.3 != self.wall_key)
        {
            let texture = new_texture(
                device,
                "wall cache",
                [size[0], size[1]],
                self.format,
                1,
                wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            );
            let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
            {
                let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some("wall cache"),
                    color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                        view: &view,
                        depth_slice: None,
                        resolve_target: None,
                        ops: wgpu::Operations {
                            load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                            store: wgpu::StoreOp::Store,
                        },
                    })],
                    depth_stencil_attachment: None,
                    timestamp_writes: None,
                    occlusion_query_set: None,
                    multiview_mask: None,
                });
                pass.set_bind_group(0, &self.bind_group, &[]);
                pass.set_pipeline(&self.wall);
                pass.draw(0..3, 0..1);
            }
            let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("wall cache"),
                layout: &self.cache_layout,
                entries: &[wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(&view),
                }],
            });
            self.wall_cache = Some((texture, view, bind, self.wall_key));
        }
        let (Some((_, msaa, _)), Some((_, _, cache, _))) = (&self.msaa, &self.wall_cache) else {
            return;
        };
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("stick-solo frame"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: msaa,
                depth_slice: None,
                resolve_target: Some(target),
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                    store: wgpu::StoreOp::Discard,
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        let mut stats = DrawStats::default();
        pass.set_bind_group(0, &self.bind_group, &[]);
        pass.set_bind_group(1, cache, &[]);
        pass.set_pipeline(&self.blit);
        pass.draw(0..3, 0..1);
        stats.draw_calls += 1;
        let capsules =
            |pass: &mut wgpu::RenderPass<'_>, list: &Instances, stats: &mut DrawStats| {
                if list.len > 0 {
                    pass.set_pipeline(&self.capsules);
                    pass.set_vertex_buffer(0, list.buffer.slice(..));
                    pass.draw(0..6, 0..list.len);
                    stats.draw_calls += 1;
                    stats.instances += list.len;
                }
            };
        capsules(&mut pass, &self.under, &mut stats);
        if self.part_instances.len > 0 {
            pass.set_pipeline(&self.parts);
            pass.set_vertex_buffer(1, self.part_instances.buffer.slice(..));
            for (mesh, &(start, end)) in self.meshes.iter().zip(&self.part_ranges) {
                if end > start {
                    pass.set_vertex_buffer(0, mesh.vertices.slice(..));
                    pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
                    pass.draw_indexed(0..mesh.count, 0, start..end);
                    stats.draw_calls += 1;
                    stats.instances += end - start;
                }
            }
        }
        capsules(&mut pass, &self.over, &mut stats);
        if self.particle_instances.len > 0 {
            pass.set_pipeline(&self.particles);
            pass.set_vertex_buffer(0, self.particle_instances.buffer.slice(..));
            pass.draw(0..6, 0..self.particle_instances.len);
            stats.draw_calls += 1;
            stats.instances += self.particle_instances.len;
        }
        drop(pass);
        self.stats = stats;
    }
}

/// An RGBA image, 8 bits a channel, sRGB, rows top to bottom.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Image {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height * 4` bytes.
    pub rgba: Vec<u8>,
}

impl Image {
    /// The pixel at `(x, y)` from the top left, or `None` outside the image.
    #[must_use]
    pub fn pixel(&self, x: u32, y: u32) -> Option<[u8; 4]> {
        if x >= self.width || y >= self.height {
            return None;
        }
        let i = ((y * self.width + x) * 4) as usize;
        let p = self.rgba.get(i..i + 4)?;
        Some([p[0], p[1], p[2], p[3]])
    }
}

/// A device and queue opened without a window: a GPU if there is one, else a software
/// adapter (Mesa's lavapipe or llvmpipe).
pub struct Gpu {
    /// The device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// What adapter it is (name, backend, driver).
    pub info: wgpu::AdapterInfo,
}

impl std::fmt::Debug for Gpu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Gpu")
            .field("info", &self.info)
            .finish_non_exhaustive()
    }
}

impl Gpu {
    /// Opens the best adapter available without a window.
    ///
    /// # Errors
    /// [`RenderError::NoAdapter`] if there is none, [`RenderError::Device`] if it refuses.
    pub fn headless() -> Result<Self, RenderError> {
        let instance =
            wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            force_fallback_adapter: false,
            compatible_surface: None,
            apply_limit_buckets: false,
        }))
        .map_err(|e| RenderError::NoAdapter(e.to_string()))?;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("stick-solo"),
            required_features: wgpu::Features::empty(),
            required_limits: wgpu::Limits::downlevel_defaults().using_resolution(adapter.limits()),
            experimental_features: wgpu::ExperimentalFeatures::disabled(),
            memory_hints: wgpu::MemoryHints::Performance,
            trace: wgpu::Trace::Off,
        }))
        .map_err(|e| RenderError::Device(e.to_string()))?;
        Ok(Self {
            device,
            queue,
            info: adapter.get_info(),
        })
    }
}

/// Renders frames to [`Image`]s: a [`Renderer`] with its own target texture.
///
/// ```no_run
/// use agents::{Scenario, World};
/// use render::{Camera, DrawOptions, Frame, Models, Offscreen, Particles};
/// let world = World::new(Scenario::load("assets/walls/default.ron")?, 1)?;
/// let mut off = Offscreen::new(&Models::load("assets/models")?)?;
/// let frame = Frame::build(&world, &DrawOptions::default(), &Particles::default());
/// let camera = Camera::framing(glam::Vec2::splat(-100.0), glam::Vec2::splat(100.0), 1.6);
/// let image = off.render(&frame, &camera, [1280, 800])?;
/// assert_eq!(image.rgba.len(), 1280 * 800 * 4);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug)]
pub struct Offscreen {
    gpu: Gpu,
    renderer: Renderer,
    target: Option<(wgpu::Texture, wgpu::Buffer, [u32; 2])>,
}

/// The texture format of offscreen images.
pub const OFFSCREEN_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;

impl Offscreen {
    /// Opens a headless device and a renderer on it.
    ///
    /// # Errors
    /// As [`Gpu::headless`] and [`Renderer::new`].
    pub fn new(models: &Models) -> Result<Self, RenderError> {
        let gpu = Gpu::headless()?;
        let renderer = Renderer::new(&gpu.device, OFFSCREEN_FORMAT, models)?;
        Ok(Self {
            gpu,
            renderer,
            target: None,
        })
    }

    /// The device it renders on.
    #[must_use]
    pub fn gpu(&self) -> &Gpu {
        &self.gpu
    }

    /// The renderer (for its [`DrawStats`]).
    #[must_use]
    pub fn renderer(&self) -> &Renderer {
        &self.renderer
    }

    /// Renders `frame` through `camera` to an image `size` pixels (width, height).
    ///
    /// # Errors
    /// [`RenderError::InvalidSize`] for a side of 0 or above [`MAX_SIDE`];
    /// [`RenderError::Gpu`] if drawing or reading back fails.
    pub fn render(
        &mut self,
        frame: &Frame,
        camera: &Camera,
        size: [u32; 2],
    ) -> Result<Image, RenderError> {
        let [w, h] = size;
        if w == 0 || h == 0 || w > MAX_SIDE || h > MAX_SIDE {
            return Err(RenderError::InvalidSize {
                width: w,
                height: h,
            });
        }
        let device = &self.gpu.device;
        let padded = (w * 4).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT)
            * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        if self.target.as_ref().is_none_or(|t| t.2 != size) {
            let texture = new_texture(
                device,
                "offscreen",
                [w, h],
                OFFSCREEN_FORMAT,
                1,
                wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            );
            let buffer = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("readback"),
                size: u64::from(padded) * u64::from(h),
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            self.target = Some((texture, buffer, size));
        }
        let Some((texture, buffer, _)) = &self.target else {
            return Err(RenderError::Gpu("no target".into()));
        };
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        self.renderer
            .prepare(device, &self.gpu.queue, frame, camera, size);
        let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("offscreen"),
        });
        self.renderer.render(device, &mut encoder, &view, size);
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(padded),
                    rows_per_image: Some(h),
                },
            },
            wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: 1,
            },
        );
        self.gpu.queue.submit([encoder.finish()]);
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(RenderError::Gpu(e.to_string()));
        }
        let slice = buffer.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        device
            .poll(wgpu::PollType::Wait {
                submission_index: None,
                timeout: None,
            })
            .map_err(|e| RenderError::Gpu(e.to_string()))?;
        rx.recv()
            .map_err(|e| RenderError::Gpu(e.to_string()))?
            .map_err(|e| RenderError::Gpu(e.to_string()))?;
        let mut rgba = Vec::with_capacity((w * h * 4) as usize);
        {
            let data = slice
                .get_mapped_range()
                .map_err(|e| RenderError::Gpu(e.to_string()))?;
            for row in data.chunks_exact(padded as usize) {
                rgba.extend_from_slice(&row[..(w * 4) as usize]);
            }
        }
        buffer.unmap();
        Ok(Image {
            width: w,
            height: h,
            rgba,
        })
    }
}
