//! What the passes share: wgpu descriptors and buffers.

use mirage_core::camera::Camera;
use nalgebra::Vector3;
use wgpu::util::DeviceExt;

/// The eight corners of the box `(lo, hi)`.
pub fn box_corners((lo, hi): ([f32; 3], [f32; 3])) -> [Vector3<f64>; 8] {
    std::array::from_fn(|k| {
        let c = |axis: usize, bit: usize| (if k & bit == 0 { lo } else { hi })[axis] as f64;
        Vector3::new(c(0, 1), c(1, 2), c(2, 4))
    })
}

/// The unit directions through the four corners of `camera`'s frame (shifted lens and wide
/// pixels included).
pub fn frame_corners(camera: &Camera) -> [Vector3<f64>; 4] {
    let (w, h) = (camera.width as f64, camera.height as f64);
    [(0.0, 0.0), (w, 0.0), (0.0, h), (w, h)].map(|(x, y)| camera.direction(x, y))
}

/// The format of exposed scene-linear colour: the straight view's and the march's.
pub const RADIANCE: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;

/// A buffer holding `contents` (a uniform block, or rows for storage).
pub fn buffer_with(
    device: &wgpu::Device,
    label: &'static str,
    contents: &[u8],
    usage: wgpu::BufferUsages,
) -> wgpu::Buffer {
    device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(label),
        contents,
        usage,
    })
}

/// A 2D texture a compute pass writes and a later pass samples or the host reads back.
pub fn storage_texture(
    device: &wgpu::Device,
    label: &'static str,
    w: u32,
    h: u32,
    format: wgpu::TextureFormat,
) -> wgpu::Texture {
    device.create_texture(&texture_descriptor(
        label,
        w,
        h,
        format,
        wgpu::TextureUsages::STORAGE_BINDING
            | wgpu::TextureUsages::TEXTURE_BINDING
            | wgpu::TextureUsages::COPY_SRC,
    ))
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

/// What a binding holds, as the WGSL declares it: each pass lists its bindings once, as
/// data, and the shaders' tests check the list against naga's reading of the WGSL.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Slot {
    Uniform,
    Storage {
        read_only: bool,
    },
    /// A float 2D texture, sampled if `filterable`, else read with `textureLoad`.
    Texture {
        filterable: bool,
    },
    /// A filtering sampler.
    Sampler,
    /// A 2D array of depth (the shadow maps).
    DepthArray,
    /// A comparison sampler (of depth).
    Comparison,
    /// A write-only storage texture of this format.
    WriteImage(wgpu::TextureFormat),
}

impl Slot {
    fn binding_type(self) -> wgpu::BindingType {
        let buffer = |ty| wgpu::BindingType::Buffer {
            ty,
            has_dynamic_offset: false,
            min_binding_size: None,
        };
        match self {
            Slot::Uniform => buffer(wgpu::BufferBindingType::Uniform),
            Slot::Storage { read_only } => buffer(wgpu::BufferBindingType::Storage { read_only }),
            Slot::Texture { filterable } => wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Float { filterable },
                view_dimension: wgpu::TextureViewDimension::D2,
                multisampled: false,
            },
            Slot::Sampler => wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
            Slot::DepthArray => wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Depth,
                view_dimension: wgpu::TextureViewDimension::D2Array,
                multisampled: false,
            },
            Slot::Comparison => wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Comparison),
            Slot::WriteImage(format) => wgpu::BindingType::StorageTexture {
                access: wgpu::StorageTextureAccess::WriteOnly,
                format,
                view_dimension: wgpu::TextureViewDimension::D2,
            },
        }
    }
}

/// A compute shader of `source` over one bind group of `slots`: its bind group layout, and
/// one pipeline per entry point of `entries`.
pub fn compute_pipelines<const N: usize>(
    device: &wgpu::Device,
    label: &'static str,
    source: String,
    slots: &[(u32, Slot)],
    entries: [&'static str; N],
) -> (wgpu::BindGroupLayout, [wgpu::ComputePipeline; N]) {
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    });
    let layout = bind_group_layout(device, label, wgpu::ShaderStages::COMPUTE, slots);
    let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(label),
        bind_group_layouts: &[Some(&layout)],
        immediate_size: 0,
    });
    let pipelines = entries.map(|entry_point| {
        device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some(entry_point),
            layout: Some(&pipeline_layout),
            module: &module,
            entry_point: Some(entry_point),
            compilation_options: Default::default(),
            cache: None,
        })
    });
    (layout, pipelines)
}

/// The bind group layout (group 0) of `slots`: binding numbers and what they hold.
pub fn bind_group_layout(
    device: &wgpu::Device,
    label: &'static str,
    visibility: wgpu::ShaderStages,
    slots: &[(u32, Slot)],
) -> wgpu::BindGroupLayout {
    let entries: Vec<wgpu::BindGroupLayoutEntry> = slots
        .iter()
        .map(|&(binding, slot)| wgpu::BindGroupLayoutEntry {
            binding,
            visibility,
            ty: slot.binding_type(),
            count: None,
        })
        .collect();
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some(label),
        entries: &entries,
    })
}
