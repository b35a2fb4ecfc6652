//! The sun's shadows on the GPU: shadow maps, where the CPU renderer traces a shadow ray per
//! sample (Mesa's lavapipe has no ray queries). The meshes' depth is drawn from the sun's
//! direction at the ground (bent by the field, as the CPU's shadow rays leave) in
//! [`CASCADES`] orthographic maps, each fitted to a slice of the camera's depth (the nearest
//! slices finest), and read by `sun_shadow.wgsl` with a filter as wide as the penumbra.
//! The shadows are straight along the light, as the CPU's; the sky's occlusion is the CPU's
//! only.

use crate::blocks::ShadowBlock;
use crate::common::{Slot, bind_group_layout, box_corners, buffer_with, frame_corners};
use mirage_core::camera::Camera;
use nalgebra::{Matrix4, Vector3};

/// Cascades along the camera's depth.
pub const CASCADES: usize = 4;
/// Texels along each side of a cascade's map.
pub const SHADOW_SIZE: u32 = 1024;
/// How far a point must lie behind the casters' depth to be in shadow, m.
pub const BIAS_M: f64 = 0.02;
/// The nearest camera depth the cascades cover, m.
const NEAR_M: f64 = 0.5;

const DEPTH: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// `shadow.wgsl`'s binding: one cascade's transform.
const BINDINGS: &[(u32, Slot)] = &[(0, Slot::Uniform)];

/// The maps and their block, as the straight view and the march bind them.
pub struct SunShadows {
    pub block: ShadowBlock,
    pub maps: wgpu::TextureView,
    pub sampler: wgpu::Sampler,
}

/// The casters' pass.
pub struct ShadowPass {
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
}

/// Where each cascade ends along the camera's depth, from [`NEAR_M`] to `far_m`: in equal
/// ratios (the logarithmic split), so that a texel spans about the same share of a pixel's
/// footprint in every cascade — the worlds reach kilometres, the objects that cast
/// shadows stand metres away.
fn splits(far_m: f64) -> [f64; CASCADES] {
    let far = far_m.max(NEAR_M * 2.0);
    std::array::from_fn(|i| NEAR_M * (far / NEAR_M).powf((i + 1) as f64 / CASCADES as f64))
}

/// The cascades of the sun's light arriving along `-light` (unit, toward the sun) for
/// `camera`'s view of the meshes inside `bounds`, to `far_m` of camera depth: each the
/// orthographic box across the light that holds its slice of the view frustum (trimmed to the
/// meshes' shadow), deep enough for every caster.
pub fn cascades(
    camera: &Camera,
    bounds: ([f32; 3], [f32; 3]),
    light: &Vector3<f64>,
    far_m: f64,
) -> ShadowBlock {
    let toward = -light.normalize();
    let helper = if toward.y.abs() < 0.9 {
        Vector3::y()
    } else {
        Vector3::x()
    };
    let right = helper.cross(&toward).normalize();
    let up = toward.cross(&right);
    let across = |p: &Vector3<f64>| [p.dot(&right), p.dot(&up), p.dot(&toward)];
    let corners: Vec<[f64; 3]> = box_corners(bounds).iter().map(across).collect();
    let span = |points: &[[f64; 3]], k: usize| {
        points
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p[k]), hi.max(p[k]))
            })
    };
    // The meshes' box across the light and along it.
    let reach = [0, 1, 2].map(|k| span(&corners, k));
    let (forward, _, _) = camera.basis();
    let eye = camera.position();
    let rays = frame_corners(camera).map(|d| d / d.dot(&forward));
    let ends = splits(far_m);
    let mut block = ShadowBlock {
        count: [CASCADES as u32, 0, 0, 0],
        ..ShadowBlock::default()
    };
    let mut near = NEAR_M;
    for (i, &far) in ends.iter().enumerate() {
        let slice: Vec<[f64; 3]> = [near, far]
            .iter()
            .flat_map(|&d| rays.iter().map(move |r| across(&(eye + r * d))))
            .collect();
        // Across the light: the slice, but no wider than the meshes' shadow can fall; the
        // last cascade all of that (it also takes whatever lies beyond its slice).
        let last = i + 1 == CASCADES;
        let [(x0, x1), (y0, y1)] = [0, 1].map(|k| {
            let m = reach[k];
            let s = if last { m } else { span(&slice, k) };
            let lo = s.0.max(m.0);
            (lo, s.1.min(m.1).max(lo + 1e-3))
        });
        // Along it: from the casters nearest the sun to the farthest receiver.
        let z0 = reach[2].0;
        let z1 = span(&slice, 2).1.max(reach[2].1);
        let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
        let half = 0.5 * (x1 - x0).max(y1 - y0) * 1.02;
        let depth = (z1 - z0).max(1e-3) + 2.0 * BIAS_M;
        let z0 = z0 - BIAS_M;
        let to_light = Matrix4::new(
            right.x / half,
            right.y / half,
            right.z / half,
            -cx / half,
            up.x / half,
            up.y / half,
            up.z / half,
            -cy / half,
            toward.x / depth,
            toward.y / depth,
            toward.z / depth,
            -z0 / depth,
            0.0,
            0.0,
            0.0,
            1.0,
        );
        block.to_light[i] =
            std::array::from_fn(|col| std::array::from_fn(|row| to_light[(row, col)] as f32));
        block.far_m[i] = far as f32;
        block.texel_m[i] = (2.0 * half / SHADOW_SIZE as f64) as f32;
        block.depth_m[i] = depth as f32;
        near = far;
    }
    block
}

impl ShadowPass {
    pub fn new(device: &wgpu::Device) -> ShadowPass {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("shadow.wgsl"),
            source: wgpu::ShaderSource::Wgsl(crate::wgsl::shadow().into()),
        });
        let layout = bind_group_layout(device, "shadow", wgpu::ShaderStages::VERTEX, BINDINGS);
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("shadow"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let attributes = wgpu::vertex_attr_array![0 => Float32x3];
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("shadow"),
            layout: Some(&pipeline_layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("caster"),
                compilation_options: Default::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: crate::straight::VERTEX_BYTES,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &attributes,
                })],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: Some(wgpu::DepthStencilState {
                format: DEPTH,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::Less),
                stencil: Default::default(),
                bias: wgpu::DepthBiasState {
                    constant: 2,
                    slope_scale: 2.0,
                    clamp: 0.0,
                },
            }),
            multisample: Default::default(),
            fragment: None,
            multiview_mask: None,
            cache: None,
        });
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("shadow"),
            address_mode_u: wgpu::AddressMode::ClampToEdge,
            address_mode_v: wgpu::AddressMode::ClampToEdge,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            compare: Some(wgpu::CompareFunction::LessEqual),
            ..Default::default()
        });
        ShadowPass {
            pipeline,
            layout,
            sampler,
        }
    }

    /// The maps of `block` drawn from `vertices` (the world's, `count` of them); with no
    /// vertices, or no cascades in `block`, one cleared texel per cascade that shadows nothing.
    pub fn draw(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        vertices: Option<(&wgpu::Buffer, u32)>,
        mut block: ShadowBlock,
    ) -> SunShadows {
        if vertices.is_none() {
            block.count[0] = 0;
        }
        let size = if block.count[0] == 0 { 1 } else { SHADOW_SIZE };
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("shadow maps"),
            size: wgpu::Extent3d {
                width: size,
                height: size,
                depth_or_array_layers: CASCADES as u32,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: DEPTH,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        });
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("shadow"),
        });
        for layer in 0..CASCADES {
            let target = texture.create_view(&wgpu::TextureViewDescriptor {
                dimension: Some(wgpu::TextureViewDimension::D2),
                base_array_layer: layer as u32,
                array_layer_count: Some(1),
                ..Default::default()
            });
            let transform = buffer_with(
                device,
                "to light",
                bytemuck::bytes_of(&block.to_light[layer]),
                wgpu::BufferUsages::UNIFORM,
            );
            let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("shadow"),
                layout: &self.layout,
                entries: &[wgpu::BindGroupEntry {
                    binding: 0,
                    resource: transform.as_entire_binding(),
                }],
            });
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("shadow"),
                color_attachments: &[],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &target,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Store,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            if let (Some((buffer, count)), true) = (vertices, block.count[0] > 0) {
                pass.set_pipeline(&self.pipeline);
                pass.set_bind_group(0, &bind, &[]);
                pass.set_vertex_buffer(0, buffer.slice(..));
                pass.draw(0..count, 0..1);
            }
        }
        queue.submit([encoder.finish()]);
        SunShadows {
            block,
            sampler: self.sampler.clone(),
            maps: texture.create_view(&wgpu::TextureViewDescriptor {
                dimension: Some(wgpu::TextureViewDimension::D2Array),
                ..Default::default()
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn apply(m: &[[f32; 4]; 4], p: [f64; 3]) -> [f64; 3] {
        std::array::from_fn(|row| {
            (0..3).map(|col| m[col][row] as f64 * p[col]).sum::<f64>() + m[3][row] as f64
        })
    }

    #[test]
    fn each_cascade_holds_its_slice_of_the_view_and_every_caster_in_front_of_it() {
        let camera = Camera::looking([0.0, 2.0, 0.0], [0.0, 1.0, 100.0], 30.0, 320, 180);
        let bounds = ([-20.0, 0.0, 5.0], [20.0, 8.0, 300.0]);
        let light = Vector3::new(0.3, 0.6, -0.5).normalize();
        let b = cascades(&camera, bounds, &light, 300.0);
        assert_eq!(b.count[0], CASCADES as u32);
        assert!(b.far_m.windows(2).all(|w| w[0] < w[1]), "{:?}", b.far_m);
        assert!((b.far_m[CASCADES - 1] - 300.0).abs() < 1e-3);
        // Equal ratios from half a metre to the far end.
        let ratio = (300.0f64 / NEAR_M).powf(1.0 / CASCADES as f64);
        assert!(((b.far_m[0] as f64 / NEAR_M) / ratio - 1.0).abs() < 1e-4);
        assert!(b.texel_m.windows(2).all(|w| w[0] < w[1]), "{:?}", b.texel_m);
        let mut near = NEAR_M;
        for i in 0..CASCADES {
            // The frame's centre at the middle of the slice, on the ground or not, maps into
            // the map; a point straight toward the sun from it maps to the same texel,
            // nearer (smaller depth).
            let d = 0.5 * (near + b.far_m[i] as f64);
            let p = camera.position() + camera.direction(160.0, 90.0) * d;
            let q = apply(&b.to_light[i], p.into());
            assert!(q[0].abs() <= 1.0 && q[1].abs() <= 1.0, "{i}: {q:?}");
            assert!((0.0..=1.0).contains(&q[2]), "{i}: {q:?}");
            let toward_sun = apply(&b.to_light[i], (p + light * 3.0).into());
            assert!((toward_sun[0] - q[0]).abs() < 1e-6 && (toward_sun[1] - q[1]).abs() < 1e-6);
            assert!(
                ((q[2] - toward_sun[2]) * b.depth_m[i] as f64 - 3.0).abs() < 1e-3,
                "{i}: depth scale"
            );
            // Every corner of the meshes' box lies at a depth in [0, 1].
            for k in 0..8 {
                let c = |axis: usize, bit: usize| {
                    (if k & bit == 0 { bounds.0 } else { bounds.1 })[axis] as f64
                };
                let z = apply(&b.to_light[i], [c(0, 1), c(1, 2), c(2, 4)])[2];
                assert!((0.0..=1.0).contains(&z), "{i}: corner {k} at depth {z}");
            }
            near = b.far_m[i] as f64;
        }
    }
}
