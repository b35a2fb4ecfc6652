//! The curved view: [`March`] runs `march.wgsl`, compute shaders that evaluate the same
//! field models as the core (parameters as uniforms, profile nodes, layers and bumps in a
//! storage buffer) and integrate rays the same way as the CPU renderer, stopping where a ray
//! passes behind the straight view's depth buffer (thesis ch. 5), or behind the hidden
//! layer's: the meshes the ground hides from the straight view, which a ray bent over a
//! round Earth's curvature can meet. A ray that meets the ground shows it shaded where it
//! lands (`ground.wgsl`, through the straight view's uniform block); one that leaves, the sky
//! toward its final direction (`sky.wgsl`). For stratified fields one
//! path per launch elevation is traced (the `paths` entry point, as the CPU renderer's path
//! table) and every pixel walks its own, integrating its own ray only from where its path
//! comes within reach of a 3D bump.
//!
//! The straight view changes only with the camera ([`March::set_straight`]), so a changed
//! field — a slider, a solve step — costs one [`March::run`].
//!
//! Every model is on the GPU except layers combined with bumps, which the core traces by
//! Snell's law ignoring the bumps' gradients, and layers over a sphere, whose shells the
//! shader does not have; those use the CPU renderer.

use crate::blocks::{CameraBlock, FieldBlock, MarchView};
use crate::common::{
    RADIANCE, Slot, buffer_with, compute_pipelines, frame_corners, storage_texture,
};
use crate::straight::StraightView;
use crate::wgsl::{ModelCode, SEGMENT, STEP_FRACTION, STEP_MAX_M, STEP_MIN_M, TILE};
use mirage_core::camera::Camera;
use mirage_core::earth::Earth;
use mirage_core::field::profile::tabulate;
use mirage_core::field::{IndexField, Model};
use mirage_render::render::LaunchElevations;
use mirage_render::upright::Upright;

/// Longest table row the march keeps (samples along the step schedule).
const MAX_SAMPLES: u32 = 2048;
/// RK4 substeps per schedule step in table rows.
const TABLE_SUBSTEPS: u32 = 8;
/// Largest path table, samples over all rows (8 bytes each, and 8 for the velocity).
const MAX_TABLE: u64 = 8 << 20;

/// A field as the shader reads it: its model code, the model's parameters, and the `data`
/// rows (profile nodes or layers, then two rows per bump).
#[derive(Clone, Debug, PartialEq)]
pub struct GpuField {
    model: ModelCode,
    earth: Earth,
    params: [f32; 8],
    data: Vec<[f32; 4]>,
    nodes: u32,
    bumps: u32,
}

impl GpuField {
    /// Whether the shader has `field`: every model over either Earth, except layers combined
    /// with bumps or over a sphere.
    pub fn supports(field: &IndexField) -> bool {
        GpuField::unsupported(field).is_none()
    }

    /// Why the shader does not have `field`, if it does not.
    pub fn unsupported(field: &IndexField) -> Option<crate::Unsupported> {
        if matches!(field.model, Model::Layered(_)) && field.earth != Earth::Flat {
            Some(crate::Unsupported::LayersOverSphere)
        } else if matches!(field.model, Model::Layered(_)) && !field.bumps.is_empty() {
            Some(crate::Unsupported::LayersWithBumps)
        } else {
            None
        }
    }

    /// The field with parameters `p` for the shader; `None` where it is not
    /// [supported](GpuField::supports).
    pub fn new(field: &IndexField, p: &[f64]) -> Option<GpuField> {
        if !GpuField::supports(field) {
            return None;
        }
        let first = field.model_param_count();
        let mut params = [0.0f32; 8];
        for (k, v) in p.iter().take(first.min(8)).enumerate() {
            params[k] = *v as f32;
        }
        if let Model::Gradient = field.model {
            // The shader keeps n in differences from 1.
            params[0] = (p[0] - 1.0) as f32;
        }
        let mut data = match &field.model {
            model if model.through_real_air() => hermite_rows(&tabulate(field, p)),
            Model::Logistic | Model::Apm(_) | Model::Gradient | Model::Standard(_) => Vec::new(),
            Model::Profile(pr) => hermite_rows(&pr.nodes().collect::<Vec<_>>()),
            Model::Layered(l) => std::iter::once(f64::NEG_INFINITY)
                .chain(l.interfaces().iter().copied())
                .zip(&p[..first])
                .map(|(base, n)| [base as f32, (n - 1.0) as f32, 0.0, 0.0])
                .collect(),
        };
        let nodes = data.len() as u32;
        for (b, a) in field.bumps.iter().zip(&p[first..]) {
            let c = b.center.map(|x| x as f32);
            data.push([c.x, c.y, c.z, b.radius_m as f32]);
            data.push([*a as f32, 0.0, 0.0, 0.0]);
        }
        Some(GpuField {
            model: ModelCode::of(&field.model),
            earth: field.earth,
            params,
            data,
            nodes,
            bumps: field.bumps.len() as u32,
        })
    }

    /// The uniform block of the field, over the ground or not.
    pub fn block(&self, ground: bool) -> FieldBlock {
        let p = self.params;
        FieldBlock {
            model: self.model as u32,
            ground: ground as u32,
            nodes: self.nodes,
            bumps: self.bumps,
            p0: [p[0], p[1], p[2], p[3]],
            p1: [p[4], p[5], p[6], p[7]],
            radius_m: crate::straight::radius_of(self.earth),
            pad: [0.0; 3],
        }
    }

    /// The `data` rows (one zero row where there are none: a binding cannot be empty).
    pub fn data_bytes(&self) -> Vec<u8> {
        if self.data.is_empty() {
            return vec![0; 16];
        }
        bytemuck::cast_slice(&self.data).to_vec()
    }
}

/// Profile rows for the shader from `(h, n, dn/dh)` nodes: `n − 1` and the step to the next
/// node's taken in f64, where f32 could not.
fn hermite_rows(nodes: &[(f64, f64, f64)]) -> Vec<[f32; 4]> {
    (0..nodes.len())
        .map(|i| {
            let (h, n, dn) = nodes[i];
            let step = nodes.get(i + 1).map_or(0.0, |next| next.1 - n);
            [h as f32, (n - 1.0) as f32, dn as f32, step as f32]
        })
        .collect()
}

/// One march over the straight view's camera: the field, the scene's ground and path length,
/// how many columns on the left show the straight view instead (the split view; 0 for none),
/// and whether to keep each pixel's depth and straight-view position ([`March::aov`]).
#[derive(Clone, Copy)]
pub struct Job<'a> {
    pub field: &'a GpuField,
    pub ground: bool,
    pub s_max_m: f64,
    pub straight_columns: u32,
    pub write_aov: bool,
}

/// Why a march did not run.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MarchError {
    #[error("no straight view to march over")]
    NoStraightView,
    #[error("the output is {0}×{1} pixels, the straight view {2}×{3}")]
    Size(u32, u32, u32, u32),
}

/// The straight view the march reads: its camera and textures, with the farthest depth and
/// the highest point it can meet.
struct Backdrop {
    camera: Camera,
    color: wgpu::TextureView,
    depth: wgpu::TextureView,
    hidden_color: wgpu::TextureView,
    hidden_depth: wgpu::TextureView,
    block: crate::blocks::StraightBlock,
    sky_map: wgpu::TextureView,
    sampler: wgpu::Sampler,
    shadows: std::sync::Arc<crate::shadow::SunShadows>,
    farthest_m: f32,
    top_m: f32,
}

/// The compiled pass and the straight view it reads.
pub struct March {
    nearest: wgpu::ComputePipeline,
    paths_start: wgpu::ComputePipeline,
    paths: wgpu::ComputePipeline,
    paths_end: wgpu::ComputePipeline,
    main: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
    straight: Option<Backdrop>,
    scratch: Option<Scratch>,
}

/// The march's working buffers (table samples, velocities, row ends, tile minima, the
/// per-pixel depth and straight-view position where asked for, the rows' rays between
/// segments), kept while their sizes hold so that a field change allocates nothing.
struct Scratch {
    sizes: [u64; 6],
    samples: wgpu::Buffer,
    velocities: wgpu::Buffer,
    ends: wgpu::Buffer,
    tiles: wgpu::Buffer,
    aov: wgpu::Buffer,
    rays: wgpu::Buffer,
}

impl Scratch {
    /// `held`, remade where it is missing or of other `sizes` (bytes, in field order).
    fn fit<'a>(
        held: &'a mut Option<Scratch>,
        device: &wgpu::Device,
        sizes: [u64; 6],
    ) -> &'a Scratch {
        if held.as_ref().is_some_and(|s| s.sizes != sizes) {
            *held = None;
        }
        let buffer = |label, size: u64| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: size.max(16),
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            })
        };
        held.get_or_insert_with(|| Scratch {
            sizes,
            samples: buffer("samples", sizes[0]),
            velocities: buffer("velocities", sizes[1]),
            ends: buffer("ends", sizes[2]),
            tiles: buffer("tiles", sizes[3]),
            aov: buffer("aov", sizes[4]),
            rays: buffer("rays", sizes[5]),
        })
    }
}

/// Samples a table row needs for the step schedule of `march.wgsl` up to `s_max` (the same
/// f32 arithmetic), with one to spare.
fn schedule_samples(s_max: f32) -> u32 {
    let (mut s, mut n) = (0.0f32, 1);
    while s < s_max && n < MAX_SAMPLES {
        s += (STEP_FRACTION * s + STEP_MIN_M)
            .clamp(STEP_MIN_M, STEP_MAX_M)
            .min(s_max - s);
        n += 1;
    }
    (n + 1).min(MAX_SAMPLES)
}

/// At most `max_rows` rows over the same elevations (spaced wider where they must be).
fn table_rows(e: &LaunchElevations, max_rows: u64) -> LaunchElevations {
    let count = (e.count as u64).min(max_rows).max(2) as usize;
    LaunchElevations {
        first: e.first,
        step: e.step * (e.count.max(2) - 1) as f64 / (count - 1) as f64,
        count,
    }
}

/// `march.wgsl`'s bindings: the view; the straight view's colour and depth; the output;
/// the field's data; the path samples, ends, velocities and tiles; the per-pixel planes; the
/// hidden layer's colour and depth; the sky table, its sampler and the straight view's
/// block; the rays; the straight view's shadow maps, their sampler and block.
pub(crate) const BINDINGS: &[(u32, Slot)] = &[
    (0, Slot::Uniform),
    (1, Slot::Texture { filterable: true }),
    (2, Slot::Texture { filterable: false }),
    (3, Slot::WriteImage(RADIANCE)),
    (4, Slot::Storage { read_only: true }),
    (5, Slot::Storage { read_only: false }),
    (6, Slot::Storage { read_only: false }),
    (7, Slot::Storage { read_only: false }),
    (8, Slot::Storage { read_only: false }),
    (9, Slot::Storage { read_only: false }),
    (10, Slot::Texture { filterable: true }),
    (11, Slot::Texture { filterable: false }),
    (12, Slot::Texture { filterable: true }),
    (13, Slot::Sampler),
    (14, Slot::Uniform),
    (15, Slot::Storage { read_only: false }),
    (16, Slot::DepthArray),
    (17, Slot::Comparison),
    (18, Slot::Uniform),
];

impl March {
    pub fn new(device: &wgpu::Device) -> March {
        let (layout, [nearest, paths_start, paths, paths_end, main]) = compute_pipelines(
            device,
            "march",
            crate::wgsl::march(),
            BINDINGS,
            ["nearest", "paths_start", "paths", "paths_end", "main"],
        );
        March {
            nearest,
            paths_start,
            paths,
            paths_end,
            main,
            layout,
            straight: None,
            scratch: None,
        }
    }

    /// A texture the pass can write: exposed scene-linear colour in half floats, which
    /// [`crate::display::Display`] turns into a picture.
    pub fn output(device: &wgpu::Device, w: u32, h: u32) -> wgpu::Texture {
        storage_texture(device, "march output", w, h, RADIANCE)
    }

    /// After a [run](March::run) with `write_aov`: per pixel (row-major) the camera-space depth
    /// of what it shows, the straight-view pixel (x, y) its colour comes from (−1 for none),
    /// and 1 where that is geometry the depth buffer met, else 0 — four f32.
    pub fn aov(&self) -> Option<&wgpu::Buffer> {
        self.scratch.as_ref().map(|s| &s.aov)
    }

    /// Sets the straight view that the following marches read.
    pub fn set_straight(&mut self, view: &StraightView) {
        let v = |t: &wgpu::Texture| t.create_view(&wgpu::TextureViewDescriptor::default());
        self.straight = Some(Backdrop {
            camera: view.camera,
            color: v(&view.color),
            depth: v(&view.depth),
            hidden_color: v(&view.hidden_color),
            hidden_depth: v(&view.hidden_depth),
            block: view.block,
            sky_map: view.sky_map.clone(),
            sampler: view.sampler.clone(),
            shadows: view.shadows.clone(),
            farthest_m: view.farthest_m,
            top_m: view.top_m,
        });
    }

    /// Marches the straight view's camera through the field into `out` (of the camera's
    /// size).
    pub fn run(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        job: &Job,
        out: &wgpu::Texture,
    ) -> Result<(), MarchError> {
        let Job {
            field,
            ground,
            s_max_m,
            straight_columns,
            write_aov,
        } = job;
        let straight = self.straight.as_ref().ok_or(MarchError::NoStraightView)?;
        let camera = &straight.camera;
        let (w, h) = (camera.width, camera.height);
        if (out.width(), out.height()) != (w, h) {
            return Err(MarchError::Size(out.width(), out.height(), w, h));
        }
        // A point inside the frame lies within this factor of its depth from the camera (the
        // widest corner's, shifted lens and wide pixels included), so past `reach`
        // (horizontal distance) a ray meets nothing the straight view holds.
        let (forward, _, _) = camera.basis();
        let corner = frame_corners(camera)
            .iter()
            .map(|d| 1.0 / d.dot(&forward))
            .fold(1.0, f64::max);
        let reach = corner * straight.farthest_m as f64;
        let samples = schedule_samples(*s_max_m as f32);
        // Rows are traced and turned about the camera's radial over a sphere, as the CPU
        // renderer's table: about the world's y the rows of a camera off the centre's
        // vertical would be tilted by its angle from it.
        let upright = Upright::of(&field.earth, &camera.position());
        let elevations = table_rows(
            &LaunchElevations::of(camera, &upright.up),
            MAX_TABLE / samples as u64,
        );
        let v4 = |v: nalgebra::Vector3<f64>| [v.x as f32, v.y as f32, v.z as f32, 0.0];
        // The highest point the straight view holds, along up: it lies at most `farthest`
        // across, where up leans from the world's y.
        let lean = upright.up.xz().norm();
        let top = (straight.top_m as f64 - camera.position[1]) * upright.up.y
            + straight.farthest_m as f64 * lean;
        let block = MarchView {
            camera: CameraBlock::new(camera, *s_max_m),
            field: field.block(*ground),
            first_elevation: elevations.first as f32,
            elevation_step: elevations.step as f32,
            reach_m: reach as f32,
            straight_columns: *straight_columns as f32,
            rows: elevations.count as u32,
            samples,
            // Table rows are few, so they afford finer integration than per-pixel rays.
            table_substeps: TABLE_SUBSTEPS,
            pixel_substeps: 1,
            top_m: top as f32,
            // Near the frame's corners an angle moves a point up to corner² times as far.
            corner2: (corner * corner) as f32,
            write_aov: *write_aov as u32,
            pad: 0,
            up: v4(upright.up),
            east: v4(upright.east),
            north: v4(upright.north),
        };
        let view = buffer_with(
            device,
            "view",
            bytemuck::bytes_of(&block),
            wgpu::BufferUsages::UNIFORM,
        );
        let straight_block = buffer_with(
            device,
            "straight",
            bytemuck::bytes_of(&straight.block),
            wgpu::BufferUsages::UNIFORM,
        );
        let shadow_block = buffer_with(
            device,
            "shadows",
            bytemuck::bytes_of(&straight.shadows.block),
            wgpu::BufferUsages::UNIFORM,
        );
        let data = buffer_with(
            device,
            "data",
            &field.data_bytes(),
            wgpu::BufferUsages::STORAGE,
        );
        let rows = elevations.count as u64;
        let tile_grid = (w.div_ceil(TILE), h.div_ceil(TILE));
        let scratch = Scratch::fit(
            &mut self.scratch,
            device,
            [
                rows * samples as u64 * 8,
                rows * samples as u64 * 8,
                rows * 32,
                tile_grid.0 as u64 * tile_grid.1 as u64 * 4,
                if *write_aov {
                    w as u64 * h as u64 * 16
                } else {
                    16
                },
                rows * 32,
            ],
        );
        let ov = out.create_view(&wgpu::TextureViewDescriptor::default());
        let resource = |binding, resource| wgpu::BindGroupEntry { binding, resource };
        let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("march"),
            layout: &self.layout,
            entries: &[
                resource(0, view.as_entire_binding()),
                resource(1, wgpu::BindingResource::TextureView(&straight.color)),
                resource(2, wgpu::BindingResource::TextureView(&straight.depth)),
                resource(3, wgpu::BindingResource::TextureView(&ov)),
                resource(4, data.as_entire_binding()),
                resource(5, scratch.samples.as_entire_binding()),
                resource(6, scratch.ends.as_entire_binding()),
                resource(7, scratch.velocities.as_entire_binding()),
                resource(8, scratch.tiles.as_entire_binding()),
                resource(9, scratch.aov.as_entire_binding()),
                resource(
                    10,
                    wgpu::BindingResource::TextureView(&straight.hidden_color),
                ),
                resource(
                    11,
                    wgpu::BindingResource::TextureView(&straight.hidden_depth),
                ),
                resource(12, wgpu::BindingResource::TextureView(&straight.sky_map)),
                resource(13, wgpu::BindingResource::Sampler(&straight.sampler)),
                resource(14, straight_block.as_entire_binding()),
                resource(15, scratch.rays.as_entire_binding()),
                resource(
                    16,
                    wgpu::BindingResource::TextureView(&straight.shadows.maps),
                ),
                resource(
                    17,
                    wgpu::BindingResource::Sampler(&straight.shadows.sampler),
                ),
                resource(18, shadow_block.as_entire_binding()),
            ],
        });
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("march"),
        });
        let mut pass = |pipeline, groups: (u32, u32)| {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("march"),
                timestamp_writes: None,
            });
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, &bind, &[]);
            pass.dispatch_workgroups(groups.0, groups.1, 1);
        };
        pass(
            &self.nearest,
            (tile_grid.0.div_ceil(8), tile_grid.1.div_ceil(8)),
        );
        let row_groups = ((rows as u32).div_ceil(64), 1);
        pass(&self.paths_start, row_groups);
        for _ in 0..(samples - 1).div_ceil(SEGMENT) {
            pass(&self.paths, row_groups);
        }
        pass(&self.paths_end, row_groups);
        pass(&self.main, (w.div_ceil(8), h.div_ceil(8)));
        queue.submit([encoder.finish()]);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_field_is_on_the_gpu_but_layers_with_bumps() {
        use mirage_core::field::{Bump, Layered};
        let bump = Bump {
            center: nalgebra::Vector3::new(0.0, 1.0, 50.0),
            radius_m: 5.0,
            amplitude: 1e-5,
        };
        let mut logistic = IndexField::new(Model::Logistic);
        logistic.bumps.push(bump.clone());
        let layers = Layered::new(&[(0.0, 1.0002), (1.0, 1.0003)]).unwrap();
        let mut layered = IndexField::new(Model::Layered(layers));
        assert!(GpuField::new(&layered, &layered.default_params()).is_some());
        layered.bumps.push(bump);
        for (field, on_gpu) in [(&logistic, true), (&layered, false)] {
            assert_eq!(GpuField::supports(field), on_gpu);
            assert_eq!(
                GpuField::new(field, &field.default_params()).is_some(),
                on_gpu
            );
        }
    }

    #[test]
    fn a_capped_table_still_spans_every_elevation() {
        let e = LaunchElevations {
            first: -0.1,
            step: 0.001,
            count: 201,
        };
        assert_eq!(table_rows(&e, 1000), e);
        let capped = table_rows(&e, 51);
        assert_eq!(capped.count, 51);
        let last = |e: &LaunchElevations| e.first + e.step * (e.count - 1) as f64;
        assert!((last(&capped) - last(&e)).abs() < 1e-12);
        assert_eq!(capped.first, e.first);
    }
}
