//! The GPU viewport pass: [`March`] runs `march.wgsl`, a compute shader that evaluates the
//! same altitude models as the core (parameters as uniforms) and integrates each pixel's ray
//! with RK4, stopping where it passes behind the straight view's depth buffer (thesis ch. 5).
//! The straight view (colour and depth) comes from the CPU renderer and changes only when the
//! camera moves, so a changed field — a slider, a solve step — costs one dispatch.
//!
//! Models on the GPU: logistic, APM (both pressure modes) and the constant gradient; other
//! fields (profiles, layers, 3D bumps) use the CPU renderer.

use egui_wgpu::wgpu;
use mirage_core::camera::Camera;
use mirage_core::field::{IndexField, Model, Pressure};
use wgpu::util::DeviceExt;

/// The shader source.
pub const MARCH_WGSL: &str = include_str!("march.wgsl");

/// The GPU's model code, if it has the field.
pub fn model_code(field: &IndexField) -> Option<u32> {
    if !field.is_stratified() {
        return None;
    }
    match &field.model {
        Model::Logistic => Some(0),
        Model::Apm(a) if a.pressure == Pressure::Hydrostatic => Some(1),
        Model::Apm(_) => Some(2),
        Model::Gradient => Some(3),
        Model::Profile(_) | Model::Layered(_) => None,
    }
}

/// The straight view the march looks things up in: sRGB bytes (RGBA) and camera-space depth.
pub struct Straight<'a> {
    pub rgba: &'a [u8],
    pub depth: &'a [f32],
}

/// One view to march: the camera (its size must match `straight` and the output), the
/// field's model code and parameters, and the scene's ground and path length.
pub struct Job<'a> {
    pub camera: &'a Camera,
    pub model: u32,
    pub params: &'a [f64],
    pub ground: bool,
    pub s_max_m: f64,
    pub straight: Straight<'a>,
}

/// The compiled pass.
pub struct March {
    pipeline: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
}

fn texture(
    device: &wgpu::Device,
    w: u32,
    h: u32,
    format: wgpu::TextureFormat,
    usage: wgpu::TextureUsages,
) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some("mirage march"),
        size: wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    })
}

impl March {
    pub fn new(device: &wgpu::Device) -> March {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("march.wgsl"),
            source: wgpu::ShaderSource::Wgsl(MARCH_WGSL.into()),
        });
        let entry = |binding, ty| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty,
            count: None,
        };
        let sampled = |filterable| wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable },
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("march"),
            entries: &[
                entry(
                    0,
                    wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                ),
                entry(1, sampled(true)),
                entry(2, sampled(false)),
                entry(
                    3,
                    wgpu::BindingType::StorageTexture {
                        access: wgpu::StorageTextureAccess::WriteOnly,
                        format: wgpu::TextureFormat::Rgba8Unorm,
                        view_dimension: wgpu::TextureViewDimension::D2,
                    },
                ),
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("march"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("march"),
            layout: Some(&pipeline_layout),
            module: &module,
            entry_point: Some("main"),
            compilation_options: Default::default(),
            cache: None,
        });
        March { pipeline, layout }
    }

    /// A texture the pass can write and egui can show.
    pub fn output(device: &wgpu::Device, w: u32, h: u32) -> wgpu::Texture {
        texture(
            device,
            w,
            h,
            wgpu::TextureFormat::Rgba8Unorm,
            wgpu::TextureUsages::STORAGE_BINDING
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC,
        )
    }

    /// Marches `camera`'s view (its size must match `straight` and `out`) through the field.
    pub fn run(&self, device: &wgpu::Device, queue: &wgpu::Queue, job: &Job, out: &wgpu::Texture) {
        let Job {
            camera,
            model,
            params,
            ground,
            s_max_m,
            straight,
        } = job;
        let (w, h) = (camera.width, camera.height);
        let (f, r, u) = camera.basis();
        let v4 = |v: nalgebra::Vector3<f64>| [v.x as f32, v.y as f32, v.z as f32, 0.0];
        let mut p = [0.0f32; 8];
        for (k, v) in params.iter().take(8).enumerate() {
            p[k] = *v as f32;
        }
        let values: [[f32; 4]; 8] = [
            v4(camera.position()),
            v4(f),
            v4(r),
            v4(u),
            [
                w as f32,
                h as f32,
                camera.focal_px() as f32,
                *s_max_m as f32,
            ],
            [
                f32::from_bits(*model),
                f32::from_bits(*ground as u32),
                0.0,
                0.0,
            ],
            [p[0], p[1], p[2], p[3]],
            [p[4], p[5], p[6], p[7]],
        ];
        let bytes: Vec<u8> = values
            .iter()
            .flatten()
            .flat_map(|x| x.to_le_bytes())
            .collect();
        let uniform = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("view"),
            contents: &bytes,
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let upload = |format, data: &[u8], bytes_per_pixel: u32| {
            let t = texture(
                device,
                w,
                h,
                format,
                wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            );
            queue.write_texture(
                t.as_image_copy(),
                data,
                wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(w * bytes_per_pixel),
                    rows_per_image: Some(h),
                },
                wgpu::Extent3d {
                    width: w,
                    height: h,
                    depth_or_array_layers: 1,
                },
            );
            t
        };
        let color = upload(wgpu::TextureFormat::Rgba8Unorm, straight.rgba, 4);
        let depth_bytes: Vec<u8> = straight
            .depth
            .iter()
            .flat_map(|d| d.to_le_bytes())
            .collect();
        let depth = upload(wgpu::TextureFormat::R32Float, &depth_bytes, 4);
        let view = |t: &wgpu::Texture| t.create_view(&wgpu::TextureViewDescriptor::default());
        let (cv, dv, ov) = (view(&color), view(&depth), view(out));
        let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("march"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: uniform.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(&cv),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::TextureView(&dv),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: wgpu::BindingResource::TextureView(&ov),
                },
            ],
        });
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("march"),
        });
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("march"),
                timestamp_writes: None,
            });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &bind, &[]);
            pass.dispatch_workgroups(w.div_ceil(8), h.div_ceil(8), 1);
        }
        queue.submit([encoder.finish()]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shader_is_valid_wgsl() {
        let module = naga::front::wgsl::parse_str(MARCH_WGSL)
            .unwrap_or_else(|e| panic!("{}", e.emit_to_string(MARCH_WGSL)));
        naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::all(),
        )
        .validate(&module)
        .unwrap_or_else(|e| panic!("{}", e.emit_to_string(MARCH_WGSL)));
    }
}
