//! The shaders' field models and ray step evaluated at chosen points (`probe.wgsl`), so that
//! they can be checked against the core's: what the march computes, on the device it runs on;
//! and their shading (`shading.wgsl`: the sky, a diffuse surface's light, the haze, the
//! ground's materials, the view transform) against the CPU renderer's.

use crate::blocks::{CameraBlock, ProbeView};
use crate::common::{Slot, buffer_with, compute_pipelines};
use crate::device::{Gpu, GpuError};
use crate::march::GpuField;
use crate::straight::StraightView;
use mirage_core::camera::Camera;

/// `probe.wgsl`'s bindings: the view, the points, the results, the field's data.
pub(crate) const BINDINGS: &[(u32, Slot)] = &[
    (0, Slot::Uniform),
    (1, Slot::Storage { read_only: true }),
    (2, Slot::Storage { read_only: false }),
    (4, Slot::Storage { read_only: true }),
];

/// `shading.wgsl`'s bindings: the straight view's block, the sky table and its sampler, the
/// points, the results.
pub(crate) const SHADING_BINDINGS: &[(u32, Slot)] = &[
    (0, Slot::Uniform),
    (1, Slot::Texture { filterable: true }),
    (2, Slot::Sampler),
    (3, Slot::Storage { read_only: true }),
    (4, Slot::Storage { read_only: false }),
];

/// A point to probe: its position relative to the camera, and `v` (n times the direction).
#[derive(Clone, Copy, Debug)]
pub struct ProbePoint {
    pub x: [f32; 3],
    pub v: [f32; 3],
}

/// What the shader gives at a point: `n − 1`, `∇n`, and the change of `x` and `v` over one
/// RK4 step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Probed {
    pub n_minus_1: f32,
    pub gradient: [f32; 3],
    pub dx: [f32; 3],
    pub dv: [f32; 3],
}

/// Evaluates `field` (with the camera of `camera` and the ground or not) at `points`, with
/// RK4 steps of `step_m`.
pub fn probe(
    gpu: &Gpu,
    field: &GpuField,
    camera: &Camera,
    ground: bool,
    points: &[ProbePoint],
    step_m: f32,
) -> Result<Vec<Probed>, GpuError> {
    let device = &gpu.device;
    let (layout, [pipeline]) =
        compute_pipelines(device, "probe", crate::wgsl::probe(), BINDINGS, ["probe"]);
    let block = ProbeView {
        camera: CameraBlock::new(camera, 1e6),
        field: field.block(ground),
        count: points.len() as u32,
        step_m,
        pad: [0; 2],
    };
    let rows: Vec<[f32; 4]> = points
        .iter()
        .flat_map(|p| [[p.x[0], p.x[1], p.x[2], 0.0], [p.v[0], p.v[1], p.v[2], 0.0]])
        .chain(std::iter::once([0.0; 4]))
        .collect();
    let size = (points.len().max(1) * 3 * 16) as u64;
    let results = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("probed"),
        size,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let buffers = [
        buffer_with(
            device,
            "probe view",
            bytemuck::bytes_of(&block),
            wgpu::BufferUsages::UNIFORM,
        ),
        buffer_with(
            device,
            "points",
            bytemuck::cast_slice(&rows),
            wgpu::BufferUsages::STORAGE,
        ),
        buffer_with(
            device,
            "data",
            &field.data_bytes(),
            wgpu::BufferUsages::STORAGE,
        ),
    ];
    let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("probe"),
        layout: &layout,
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: buffers[0].as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: buffers[1].as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 2,
                resource: results.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 4,
                resource: buffers[2].as_entire_binding(),
            },
        ],
    });
    let mut encoder = device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &bind, &[]);
        pass.dispatch_workgroups((points.len() as u32).div_ceil(64).max(1), 1, 1);
    }
    gpu.queue.submit([encoder.finish()]);
    let out: Vec<[f32; 4]> = bytemuck::cast_slice(&gpu.read_buffer(&results, size)?).to_vec();
    Ok(out
        .chunks_exact(3)
        .take(points.len())
        .map(|r| Probed {
            n_minus_1: r[0][0],
            gradient: [r[0][1], r[0][2], r[0][3]],
            dx: [r[1][0], r[1][1], r[1][2]],
            dv: [r[2][0], r[2][1], r[2][2]],
        })
        .collect())
}

/// A shading function of the shaders, with its arguments.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shade {
    /// `sky(d)`: the sky, sun and moon toward `d`.
    Sky { d: [f32; 3] },
    /// `lit(albedo, n)`: a diffuse surface under the sun and the sky.
    Lit { albedo: [f32; 3], n: [f32; 3] },
    /// `hazed(color, incoming, length)`.
    Hazed {
        color: [f32; 3],
        incoming: [f32; 3],
        length_m: f32,
    },
    /// `ground_color(p, incoming, footprint)` of the view's ground.
    Ground {
        p: [f32; 3],
        incoming: [f32; 3],
        footprint_m: f32,
    },
    /// `display(view, c)`: the view transform.
    Display { c: [f32; 3] },
    /// `value_noise(x, z, cell, footprint, seed)` (its lattice hash inside), in `.0[0]`.
    Noise {
        x: f32,
        z: f32,
        cell: f32,
        footprint: f32,
        seed: u32,
    },
    /// `fresnel(cos)` of water and `schlick_weight(cos)`, in `.0[0]` and `.0[1]`.
    Fresnel { cos: f32 },
    /// `ggx(cos, alpha)`, in `.0[0]`.
    Ggx { cos: f32, alpha: f32 },
    /// `sheen(incoming, sun)` of asphalt, in `.0[0]`.
    Sheen { incoming: [f32; 3], sun: [f32; 3] },
}

/// Evaluates `shades` in the shaders with the straight view `view`'s uniforms and sky
/// (exposed radiances, as the shaders see them).
pub fn probe_shading(
    gpu: &Gpu,
    view: &StraightView,
    shades: &[Shade],
) -> Result<Vec<[f32; 3]>, GpuError> {
    let device = &gpu.device;
    let v4 = |v: [f32; 3], w: f32| [v[0], v[1], v[2], w];
    let mut rows: Vec<[f32; 4]> = Vec::with_capacity(4 * shades.len());
    for (i, s) in shades.iter().enumerate() {
        let count = if i == 0 { shades.len() as f32 } else { 0.0 };
        let (kind, a, b, c) = match *s {
            Shade::Sky { d } => (0.0, d, [0.0; 3], 0.0),
            Shade::Lit { albedo, n } => (1.0, albedo, n, 0.0),
            Shade::Hazed {
                color,
                incoming,
                length_m,
            } => (2.0, color, incoming, length_m),
            Shade::Ground {
                p,
                incoming,
                footprint_m,
            } => (3.0, p, incoming, footprint_m),
            Shade::Display { c } => (4.0, c, [0.0; 3], 0.0),
            Shade::Noise {
                x,
                z,
                cell,
                footprint,
                seed,
            } => (5.0, [x, 0.0, z], [cell, seed as f32, 0.0], footprint),
            Shade::Fresnel { cos } => (6.0, [cos, 0.0, 0.0], [0.0; 3], 0.0),
            Shade::Ggx { cos, alpha } => (7.0, [cos, 0.0, 0.0], [alpha, 0.0, 0.0], 0.0),
            Shade::Sheen { incoming, sun } => (8.0, incoming, sun, 0.0),
        };
        rows.extend([
            [kind, count, 0.0, 0.0],
            v4(a, 0.0),
            v4(b, 0.0),
            [c, 0.0, 0.0, 0.0],
        ]);
    }
    rows.resize(rows.len().max(4), [0.0; 4]);
    let block = buffer_with(
        device,
        "shading view",
        bytemuck::bytes_of(&view.block),
        wgpu::BufferUsages::UNIFORM,
    );
    let points = buffer_with(
        device,
        "shades",
        bytemuck::cast_slice(&rows),
        wgpu::BufferUsages::STORAGE,
    );
    let out = run_points(
        gpu,
        "shading",
        crate::wgsl::shading(),
        "shade",
        SHADING_BINDINGS,
        &[
            (0, block.as_entire_binding()),
            (1, wgpu::BindingResource::TextureView(&view.sky_map)),
            (2, wgpu::BindingResource::Sampler(&view.sampler)),
            (3, points.as_entire_binding()),
        ],
        shades.len(),
    )?;
    Ok(out.iter().map(|r| [r[0], r[1], r[2]]).collect())
}

/// `texture_probe.wgsl`'s bindings: the materials, their texels, the points, the results.
pub(crate) const TEXTURE_BINDINGS: &[(u32, Slot)] = &[
    (3, Slot::Storage { read_only: true }),
    (4, Slot::Storage { read_only: true }),
    (5, Slot::Storage { read_only: true }),
    (6, Slot::Storage { read_only: false }),
];

/// Samples `material`'s texture in the shaders (texture.wgsl's `sample`, over the texels
/// packed as the straight view packs them) at each `(u, v)` of `uvs`.
pub fn probe_texture(
    gpu: &Gpu,
    material: &mirage_render::mesh::Material,
    uvs: &[[f32; 2]],
) -> Result<Vec<[f32; 3]>, GpuError> {
    let (mut materials, mut texels) =
        crate::straight::pack_materials(std::slice::from_ref(material));
    // A binding cannot be empty.
    for b in [&mut materials, &mut texels] {
        b.resize(b.len().max(32), 0);
    }
    let rows: Vec<[f32; 4]> = uvs.iter().map(|uv| [0.0, uv[0], uv[1], 0.0]).collect();
    let storage =
        |label, bytes: &[u8]| buffer_with(&gpu.device, label, bytes, wgpu::BufferUsages::STORAGE);
    let materials = storage("materials", &materials);
    let texels = storage("texels", &texels);
    let points = storage("uvs", bytemuck::cast_slice(&rows));
    let out = run_points(
        gpu,
        "texture probe",
        crate::wgsl::texture_probe(),
        "sample_points",
        TEXTURE_BINDINGS,
        &[
            (3, materials.as_entire_binding()),
            (4, texels.as_entire_binding()),
            (5, points.as_entire_binding()),
        ],
        uvs.len(),
    )?;
    Ok(out.iter().map(|r| [r[0], r[1], r[2]]).collect())
}

/// Runs compute entry `entry` of `source` over `n` points, one thread each: `slots` are its
/// bindings, the last the `vec4<f32>` per point it writes, bound to `resources` for the rest;
/// the written rows come back.
fn run_points(
    gpu: &Gpu,
    label: &'static str,
    source: String,
    entry: &'static str,
    slots: &[(u32, Slot)],
    resources: &[(u32, wgpu::BindingResource<'_>)],
    n: usize,
) -> Result<Vec<[f32; 4]>, GpuError> {
    let device = &gpu.device;
    let (layout, [pipeline]) = compute_pipelines(device, label, source, slots, [entry]);
    let size = (n.max(1) * 16) as u64;
    let results = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let out_binding = slots[slots.len() - 1].0;
    let mut entries: Vec<wgpu::BindGroupEntry> = resources
        .iter()
        .map(|(binding, resource)| wgpu::BindGroupEntry {
            binding: *binding,
            resource: resource.clone(),
        })
        .collect();
    entries.push(wgpu::BindGroupEntry {
        binding: out_binding,
        resource: results.as_entire_binding(),
    });
    let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some(label),
        layout: &layout,
        entries: &entries,
    });
    let mut encoder = device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &bind, &[]);
        pass.dispatch_workgroups((n as u32).div_ceil(64).max(1), 1, 1);
    }
    gpu.queue.submit([encoder.finish()]);
    let out: Vec<[f32; 4]> = bytemuck::cast_slice(&gpu.read_buffer(&results, size)?).to_vec();
    Ok(out.into_iter().take(n).collect())
}
