//! What the two passes share: the camera's WGSL and uniform rows, and wgpu descriptors.

use egui_wgpu::wgpu;
use mirage_core::camera::Camera;

/// `camera.wgsl` (the sky depth and the camera), which each shader's source starts with.
macro_rules! with_camera {
    ($file:literal) => {
        concat!(include_str!("camera.wgsl"), include_str!($file))
    };
}
pub(crate) use with_camera;

/// The `Camera` struct of `camera.wgsl`: position, forward, right, up, then width, height,
/// focal length (px) and the longest path `s_max_m`.
pub fn camera_rows(camera: &Camera, s_max_m: f64) -> [[f32; 4]; 5] {
    let (f, r, u) = camera.basis();
    let v4 = |v: nalgebra::Vector3<f64>| [v.x as f32, v.y as f32, v.z as f32, 0.0];
    [
        v4(camera.position()),
        v4(f),
        v4(r),
        v4(u),
        [
            camera.width as f32,
            camera.height as f32,
            camera.focal_px() as f32,
            s_max_m as f32,
        ],
    ]
}

/// Uniform rows as bytes.
pub fn bytes(rows: &[[f32; 4]]) -> Vec<u8> {
    rows.iter()
        .flatten()
        .flat_map(|x| x.to_le_bytes())
        .collect()
}

/// A 2D texture of one mip level.
pub fn texture_descriptor(
    label: &'static str,
    w: u32,
    h: u32,
    format: wgpu::TextureFormat,
    usage: wgpu::TextureUsages,
) -> wgpu::TextureDescriptor<'static> {
    wgpu::TextureDescriptor {
        label: Some(label),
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
    }
}

/// A bind group layout entry.
pub fn entry(
    binding: u32,
    visibility: wgpu::ShaderStages,
    ty: wgpu::BindingType,
) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty,
        count: None,
    }
}

pub fn uniform() -> wgpu::BindingType {
    wgpu::BindingType::Buffer {
        ty: wgpu::BufferBindingType::Uniform,
        has_dynamic_offset: false,
        min_binding_size: None,
    }
}

pub fn storage(read_only: bool) -> wgpu::BindingType {
    wgpu::BindingType::Buffer {
        ty: wgpu::BufferBindingType::Storage { read_only },
        has_dynamic_offset: false,
        min_binding_size: None,
    }
}

/// A float 2D texture read with `textureLoad` or, if `filterable`, sampled.
pub fn sampled(filterable: bool) -> wgpu::BindingType {
    wgpu::BindingType::Texture {
        sample_type: wgpu::TextureSampleType::Float { filterable },
        view_dimension: wgpu::TextureViewDimension::D2,
        multisampled: false,
    }
}
