//! The straight view on the GPU: [`Raster`] draws `straight.wgsl`, the CPU renderer's shading
//! (sky, sun-lit diffuse meshes with their textures, the ground's materials, haze) over
//! rasterized triangles, into the colour and depth textures that the march reads. With it the
//! whole viewport stays on the GPU while the camera moves.
//!
//! The sky is the world's own table ([`mirage_render::background`], longitude × latitude,
//! bilinear), with the sun and moon disks added exactly; everything else is evaluated per
//! pixel as the CPU does.

use crate::blocks::{CameraBlock, ShadowBlock, SkyBlock, StraightBlock};
use crate::common::{
    RADIANCE, Slot, bind_group_layout, box_corners, buffer_with, frame_corners, texture_descriptor,
};
use crate::shadow::{ShadowPass, SunShadows};
use crate::wgsl::{GroundCode, NO_UV, ViewCode};
use mirage_core::camera::Camera;
use mirage_core::earth::Earth;
use mirage_core::path::TraceSettings;
use mirage_render::atmosphere::HAZE_NODES;
use mirage_render::render::SKY_DEPTH_M;
use mirage_render::sky::{MOON_RADIANCE, MOON_RADIUS_DEG};
use mirage_render::sunlight::SUN_RADIUS_DEG;
use mirage_render::world::{Ground, World};
use nalgebra::Vector3;
use wgpu::util::DeviceExt;

/// Bytes per vertex: position, normal, uv, material.
pub(crate) const VERTEX_BYTES: u64 = 36;

/// A world's geometry, materials, textures and sky on the GPU.
pub struct GpuWorld {
    vertices: Option<wgpu::Buffer>,
    vertex_count: u32,
    materials: wgpu::Buffer,
    texels: wgpu::Buffer,
    sky_map: wgpu::TextureView,
    sampler: wgpu::Sampler,
    /// The sun, the moon and the view transform, exposed.
    sky: SkyBlock,
    /// The world's harmonics and haze rows, exposed.
    sh: [[f32; 4]; 9],
    haze: [[[f32; 4]; 4]; HAZE_NODES],
    environment: bool,
    waves: Vec<mirage_render::ocean::Wave>,
    ground: Option<Ground>,
    bounds: Option<([f32; 3], [f32; 3])>,
}

fn le(values: &[f32]) -> impl Iterator<Item = u8> + '_ {
    values.iter().flat_map(|v| v.to_le_bytes())
}

fn f16_pair(a: f32, b: f32) -> [u8; 4] {
    let (a, b) = (
        half::f16::from_f32(a).to_bits(),
        half::f16::from_f32(b).to_bits(),
    );
    (a as u32 | (b as u32) << 16).to_le_bytes()
}

/// `materials` as texture.wgsl binds them: the `Material` array and the texels, each as two
/// packed f16 pairs (rg, b0).
pub(crate) fn pack_materials(materials: &[mirage_render::mesh::Material]) -> (Vec<u8>, Vec<u8>) {
    let mut texels = Vec::new();
    let mut packed = Vec::new();
    for m in materials {
        let (first, w, h, has) = match &m.texture {
            Some(t) => {
                let first = (texels.len() / 8) as u32;
                for c in &t.texels {
                    texels.extend(f16_pair(c[0], c[1]));
                    texels.extend(f16_pair(c[2], 0.0));
                }
                (first, t.width as u32, t.height as u32, 1)
            }
            None => (0, 1, 1, 0),
        };
        packed.extend(le(&m.base_color));
        packed.extend(m.roughness.to_le_bytes());
        packed.extend([first, w, h, has].iter().flat_map(|x| x.to_le_bytes()));
        packed.extend(le(&[m.metallic, 0.0, 0.0, 0.0]));
    }
    (packed, texels)
}

impl GpuWorld {
    /// The world on `device`, or `None` where its geometry or textures exceed the device's
    /// buffer limits (the viewport then uses the CPU renderer).
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue, world: &World) -> Option<GpuWorld> {
        let mesh = &world.mesh;
        let mut vertices = Vec::with_capacity(mesh.triangles.len() * 3 * VERTEX_BYTES as usize);
        for (i, t) in mesh.triangles.iter().enumerate() {
            let v = t.map(|p| Vector3::new(p[0], p[1], p[2]));
            let n = (v[1] - v[0])
                .cross(&(v[2] - v[0]))
                .try_normalize(0.0)
                .unwrap_or_default();
            let uv = mesh.uvs[i];
            let material = mesh.material_of[i] | if uv.is_some() { 0 } else { NO_UV };
            for (k, p) in t.iter().enumerate() {
                let st = uv.map_or([0.0; 2], |uv| uv[k]);
                vertices.extend(le(p));
                vertices.extend(le(&[n.x, n.y, n.z, st[0], st[1]]));
                vertices.extend(material.to_le_bytes());
            }
        }
        let (materials, texels) = pack_materials(&mesh.materials);
        let limits = device.limits();
        let binding = limits.max_storage_buffer_binding_size as usize;
        if vertices.len() as u64 > limits.max_buffer_size
            || texels.len() > binding
            || materials.len() > binding
        {
            return None;
        }
        let storage = |label, mut bytes: Vec<u8>| {
            // A binding cannot be empty.
            bytes.resize(bytes.len().max(32), 0);
            buffer_with(device, label, &bytes, wgpu::BufferUsages::STORAGE)
        };
        // A map wider than the device's textures is halved (box filter) until it fits.
        let background = world
            .background
            .fitting(limits.max_texture_dimension_2d as usize);
        let background = &background;
        let (w, h) = (background.width as u32, background.height as u32);
        // Exposed, as every radiance the shaders see (the sky's nits overflow half floats).
        let k = world.exposure;
        let sky: Vec<u8> = background
            .texels
            .iter()
            .flat_map(|c| {
                [c[0] * k, c[1] * k, c[2] * k, 1.0].map(|x| half::f16::from_f32(x).to_le_bytes())
            })
            .flatten()
            .collect();
        let sky_map = device.create_texture_with_data(
            queue,
            &texture_descriptor(
                "sky",
                w,
                h,
                wgpu::TextureFormat::Rgba16Float,
                wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            ),
            wgpu::util::TextureDataOrder::LayerMajor,
            &sky,
        );
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("sky"),
            address_mode_u: wgpu::AddressMode::Repeat,
            address_mode_v: wgpu::AddressMode::ClampToEdge,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        Some(GpuWorld {
            vertex_count: (mesh.triangles.len() * 3) as u32,
            vertices: (!vertices.is_empty())
                .then(|| buffer_with(device, "vertices", &vertices, wgpu::BufferUsages::VERTEX)),
            materials: storage("materials", materials),
            texels: storage("texels", texels),
            sky_map: sky_map.create_view(&wgpu::TextureViewDescriptor::default()),
            sampler,
            sky: sky_block(world),
            sh: world.sh.map(|c| [c[0] * k, c[1] * k, c[2] * k, 0.0]),
            haze: world.light.haze.rows.map(|rows| {
                [
                    rows[0],
                    rows[1].map(|v| v * k),
                    rows[2].map(|v| v * k),
                    rows[3].map(|v| v * k),
                ]
            }),
            environment: world.environment,
            waves: world.ocean.waves.clone(),
            ground: world.ground,
            bounds: world.bounds(),
        })
    }
}

/// The sun and the moon of `world` as the shaders take them: every radiance exposed, the
/// sun's disk hidden under an environment map (which holds its own sun).
fn sky_block(world: &World) -> SkyBlock {
    let k = world.exposure;
    let v = |d: &Vector3<f64>| [d.x as f32, d.y as f32, d.z as f32];
    let v4 = |c: [f32; 3]| [c[0] * k, c[1] * k, c[2] * k, 0.0];
    let light = &world.light;
    SkyBlock {
        sun_direction: v(&world.sky.sun),
        sun_cos_radius: if world.environment {
            2.0
        } else {
            SUN_RADIUS_DEG.to_radians().cos() as f32
        },
        moon_direction: world.sky.moon.as_ref().map_or([0.0; 3], v),
        moon_cos_radius: if world.sky.moon.is_some() {
            MOON_RADIUS_DEG.to_radians().cos() as f32
        } else {
            2.0
        },
        moon_radiance: MOON_RADIANCE.map(|c| c * k),
        view: ViewCode::of(world.view) as u32,
        light_direction: v(&world.sky.light),
        pad: 0,
        sun_irradiance: v4(light.sun_irradiance),
        sun_mean: v4(light.sun_mean_radiance()),
        sun_disk: light.sun_disk.map(v4),
    }
}

/// A straight view drawn on the GPU: its camera, sRGB colour, the depth of meshes
/// ([`mirage_render::render::SKY_DEPTH_M`] elsewhere), the same of the meshes the ground
/// hides (the hidden layer: hulls beyond a round Earth's horizon), its uniform block and sky
/// map (for rays that leave the scene or meet the ground), and bounds on what a ray can meet
/// in it (the farthest depth, the highest point, metres).
pub struct StraightView {
    pub camera: Camera,
    pub color: wgpu::Texture,
    pub depth: wgpu::Texture,
    pub hidden_color: wgpu::Texture,
    pub hidden_depth: wgpu::Texture,
    /// The camera, the sky and the ground's shading.
    pub block: StraightBlock,
    pub sky_map: wgpu::TextureView,
    pub sampler: wgpu::Sampler,
    /// The sun's shadow maps the view was lit with (the march lights the ground with them).
    pub shadows: std::sync::Arc<SunShadows>,
    pub farthest_m: f32,
    pub top_m: f32,
}

/// The compiled passes.
pub struct Raster {
    background: wgpu::RenderPipeline,
    mesh: wgpu::RenderPipeline,
    hidden: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    shadow: ShadowPass,
}

const COLOR: wgpu::TextureFormat = RADIANCE;
/// `straight.wgsl`'s bindings: the view, the sky table and its sampler, the materials and
/// their texels, the shadow maps, their sampler and block.
pub(crate) const BINDINGS: &[(u32, Slot)] = &[
    (0, Slot::Uniform),
    (1, Slot::Texture { filterable: true }),
    (2, Slot::Sampler),
    (3, Slot::Storage { read_only: true }),
    (4, Slot::Storage { read_only: true }),
    (5, Slot::DepthArray),
    (6, Slot::Comparison),
    (7, Slot::Uniform),
];

const DEPTH_OUT: wgpu::TextureFormat = wgpu::TextureFormat::R32Float;
const Z: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

impl Raster {
    pub fn new(device: &wgpu::Device) -> Raster {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("straight.wgsl"),
            source: wgpu::ShaderSource::Wgsl(crate::wgsl::straight().into()),
        });
        let layout = bind_group_layout(
            device,
            "straight",
            wgpu::ShaderStages::VERTEX_FRAGMENT,
            BINDINGS,
        );
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("straight"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let targets = [
            Some(wgpu::ColorTargetState::from(COLOR)),
            Some(wgpu::ColorTargetState::from(DEPTH_OUT)),
        ];
        let attributes = wgpu::vertex_attr_array![
            0 => Float32x3, 1 => Float32x3, 2 => Float32x2, 3 => Uint32
        ];
        let buffers = [Some(wgpu::VertexBufferLayout {
            array_stride: VERTEX_BYTES,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &attributes,
        })];
        let pipeline =
            |label, vertex, fragment, buffers: &[Option<wgpu::VertexBufferLayout>], z| {
                device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                    label: Some(label),
                    layout: Some(&pipeline_layout),
                    vertex: wgpu::VertexState {
                        module: &module,
                        entry_point: Some(vertex),
                        compilation_options: Default::default(),
                        buffers,
                    },
                    primitive: wgpu::PrimitiveState::default(),
                    depth_stencil: Some(wgpu::DepthStencilState {
                        format: Z,
                        depth_write_enabled: Some(z),
                        depth_compare: Some(if z {
                            wgpu::CompareFunction::Greater
                        } else {
                            wgpu::CompareFunction::Always
                        }),
                        stencil: Default::default(),
                        bias: Default::default(),
                    }),
                    multisample: Default::default(),
                    fragment: Some(wgpu::FragmentState {
                        module: &module,
                        entry_point: Some(fragment),
                        compilation_options: Default::default(),
                        targets: &targets,
                    }),
                    multiview_mask: None,
                    cache: None,
                })
            };
        Raster {
            background: pipeline("background", "background_vertex", "background", &[], false),
            mesh: pipeline("mesh", "mesh_vertex", "mesh", &buffers, true),
            hidden: pipeline("hidden", "mesh_vertex", "mesh_hidden", &buffers, true),
            layout,
            shadow: ShadowPass::new(device),
        }
    }

    /// Draws `camera`'s straight view of `world`; `ground` and `s_max_m` as the scene's
    /// trace settings have them.
    pub fn draw(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        world: &GpuWorld,
        camera: &Camera,
        settings: &TraceSettings,
        earth: Earth,
    ) -> StraightView {
        let (w, h) = (camera.width, camera.height);
        let s_max_m = settings.s_max_m;
        let (ground, plain_color) = match (settings.ground, world.ground) {
            (false, _) => (GroundCode::None, [0.0; 3]),
            (true, None) => (GroundCode::Plain, mirage_render::world::BARE_GROUND_ALBEDO),
            (true, Some(Ground::Plain(c))) => (GroundCode::Plain, c),
            (true, Some(Ground::Road)) => (GroundCode::Road, [0.0; 3]),
            (true, Some(Ground::Water)) => (GroundCode::Water, [0.0; 3]),
            (true, Some(Ground::Patterned(p, tint))) => (GroundCode::of_pattern(p), tint),
        };
        let block = StraightBlock {
            camera: CameraBlock::new(camera, s_max_m),
            sky: world.sky,
            plain_color,
            ground: ground as u32,
            radius_m: radius_of(earth),
            environment: world.environment as u32,
            time_s: 0.0,
            pad: 0,
            sh: world.sh,
            waves: std::array::from_fn(|i| {
                let w = &world.waves[i];
                [w.k[0], w.k[1], w.amplitude_m, w.phase].map(|v| v as f32)
            }),
            haze: world.haze,
        };
        let view = buffer_with(
            device,
            "straight view",
            bytemuck::bytes_of(&block),
            wgpu::BufferUsages::UNIFORM,
        );
        let (farthest_m, top_m) = reach(camera, world.bounds);
        // The sun's shadows, where the analytic sun lights meshes (a map's sun is in its
        // harmonics, as on the CPU).
        let casters = world
            .vertices
            .as_ref()
            .zip(world.bounds)
            .filter(|_| !world.environment);
        let light = world.sky.light_direction.map(f64::from);
        let cascades = casters.map_or(ShadowBlock::default(), |(_, bounds)| {
            crate::shadow::cascades(camera, bounds, &Vector3::from(light), farthest_m as f64)
        });
        let shadows = self.shadow.draw(
            device,
            queue,
            casters.map(|(v, _)| (v, world.vertex_count)),
            cascades,
        );
        let shadow_block = buffer_with(
            device,
            "shadows",
            bytemuck::bytes_of(&shadows.block),
            wgpu::BufferUsages::UNIFORM,
        );
        let resource = |binding, resource| wgpu::BindGroupEntry { binding, resource };
        let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("straight"),
            layout: &self.layout,
            entries: &[
                resource(0, view.as_entire_binding()),
                resource(1, wgpu::BindingResource::TextureView(&world.sky_map)),
                resource(2, wgpu::BindingResource::Sampler(&world.sampler)),
                resource(3, world.materials.as_entire_binding()),
                resource(4, world.texels.as_entire_binding()),
                resource(5, wgpu::BindingResource::TextureView(&shadows.maps)),
                resource(6, wgpu::BindingResource::Sampler(&shadows.sampler)),
                resource(7, shadow_block.as_entire_binding()),
            ],
        });
        let target = |format, usage| {
            device.create_texture(&texture_descriptor(
                "straight",
                w,
                h,
                format,
                wgpu::TextureUsages::RENDER_ATTACHMENT | usage,
            ))
        };
        let sampled = wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_SRC;
        let layer = || (target(COLOR, sampled), target(DEPTH_OUT, sampled));
        let ((color, depth), (hidden_color, hidden_depth)) = (layer(), layer());
        let z = target(Z, wgpu::TextureUsages::empty());
        let view = |t: &wgpu::Texture| t.create_view(&wgpu::TextureViewDescriptor::default());
        let zv = view(&z);
        let attachment = |view, clear| {
            Some(wgpu::RenderPassColorAttachment {
                view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(clear),
                    store: wgpu::StoreOp::Store,
                },
            })
        };
        // The hidden layer has no background pass: its depth starts at the sky's everywhere.
        let sky = wgpu::Color {
            r: f64::from(SKY_DEPTH_M),
            ..wgpu::Color::BLACK
        };
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("straight"),
        });
        // Over a plane the ground hides only what lies under it, which no ray reaches (rays
        // stop on the ground): the hidden layer is drawn over a sphere only, else left clear.
        let hides = ground != GroundCode::None && earth != Earth::Flat;
        let layers = [
            (
                Some(&self.mesh),
                Some(&self.background),
                (view(&color), view(&depth)),
            ),
            (
                hides.then_some(&self.hidden),
                None,
                (view(&hidden_color), view(&hidden_depth)),
            ),
        ];
        for (meshes, backdrop, (cv, dv)) in &layers {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("straight"),
                color_attachments: &[attachment(cv, wgpu::Color::BLACK), attachment(dv, sky)],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &zv,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(0.0),
                        store: wgpu::StoreOp::Discard,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_bind_group(0, &bind, &[]);
            if let Some(backdrop) = backdrop {
                pass.set_pipeline(backdrop);
                pass.draw(0..3, 0..1);
            }
            if let (Some(meshes), Some(vertices)) = (meshes, &world.vertices) {
                pass.set_pipeline(meshes);
                pass.set_vertex_buffer(0, vertices.slice(..));
                pass.draw(0..world.vertex_count, 0..1);
            }
        }
        queue.submit([encoder.finish()]);
        StraightView {
            camera: *camera,
            color,
            depth,
            hidden_color,
            hidden_depth,
            block,
            sky_map: world.sky_map.clone(),
            sampler: world.sampler.clone(),
            shadows: std::sync::Arc::new(shadows),
            farthest_m,
            top_m,
        }
    }
}

/// The farthest depth and the highest point that the march's depth test can meet (it takes
/// points up to 5 % + 1 m behind a surface), from the geometry's bounding box.
fn reach(camera: &Camera, bounds: Option<([f32; 3], [f32; 3])>) -> (f32, f32) {
    let Some((lo, hi)) = bounds else {
        return (0.0, -1e6);
    };
    let c = camera.position();
    let farthest = box_corners((lo, hi))
        .iter()
        .map(|corner| (corner - c).norm())
        .fold(0.0, f64::max)
        * 1.05
        + 1.0;
    // Behind a surface the pixel's ray climbs at most its steepest slope over the frame.
    let (f, _, _) = camera.basis();
    let slope = frame_corners(camera)
        .iter()
        .map(|d| (d.y / d.dot(&f)).abs())
        .fold(0.0, f64::max);
    let top = hi[1] as f64 + slope * (0.05 * farthest + 1.0);
    (farthest as f32, top as f32)
}

/// The radius the shaders read: the sphere's, or 0 for the flat Earth.
pub(crate) fn radius_of(earth: Earth) -> f32 {
    match earth {
        Earth::Flat => 0.0,
        Earth::Sphere { radius_m } => radius_m as f32,
    }
}
