//! The display pass: exposed scene-linear colour (the march's output) through the scene's view
//! transform into an 8-bit picture, as `mirage_render::view::display` makes one on the CPU —
//! for the editor's viewport, which shows the picture while `render --gpu` reads the
//! radiance itself.

use crate::common::{RADIANCE, Slot, buffer_with, compute_pipelines, storage_texture};
use crate::wgsl::ViewCode;
use mirage_render::view::ViewTransform;

/// `display.wgsl`'s bindings: the view code, the radiance, the picture.
pub(crate) const BINDINGS: &[(u32, Slot)] = &[
    (0, Slot::Uniform),
    (1, Slot::Texture { filterable: false }),
    (2, Slot::WriteImage(PICTURE)),
];

const PICTURE: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

/// The pass.
pub struct Display {
    pipeline: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
}

impl Display {
    pub fn new(device: &wgpu::Device) -> Display {
        let (layout, [pipeline]) = compute_pipelines(
            device,
            "display",
            crate::wgsl::display(),
            BINDINGS,
            ["main"],
        );
        Display { pipeline, layout }
    }

    /// An 8-bit picture the pass can write and egui can show.
    pub fn picture(device: &wgpu::Device, w: u32, h: u32) -> wgpu::Texture {
        storage_texture(device, "picture", w, h, PICTURE)
    }

    /// `radiance` (of [`RADIANCE`] format) through `view` into `picture` (of its size).
    pub fn run(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        radiance: &wgpu::Texture,
        view: ViewTransform,
        picture: &wgpu::Texture,
    ) {
        debug_assert_eq!(radiance.format(), RADIANCE);
        let settings = buffer_with(
            device,
            "display",
            bytemuck::bytes_of(&[ViewCode::of(view) as u32, 0, 0, 0]),
            wgpu::BufferUsages::UNIFORM,
        );
        let v = |t: &wgpu::Texture| t.create_view(&wgpu::TextureViewDescriptor::default());
        let (rv, pv) = (v(radiance), v(picture));
        let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("display"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: settings.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(&rv),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::TextureView(&pv),
                },
            ],
        });
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("display"),
        });
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("display"),
                timestamp_writes: None,
            });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &bind, &[]);
            pass.dispatch_workgroups(picture.width().div_ceil(8), picture.height().div_ceil(8), 1);
        }
        queue.submit([encoder.finish()]);
    }
}
