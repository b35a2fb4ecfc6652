//! The viewport's picture by the GPU (`mirage_gpu`) on eframe's wgpu device: the straight
//! view rasterized with the renderer's shading, the march bending each pixel's ray over it,
//! the display pass putting its radiance through the scene's view transform.

use super::viewport::pixel_size;
use super::{Editor, ViewMode};
use egui::Rect;
use mirage_core::camera::Camera;
use mirage_render::world::World;
use std::sync::Arc;

/// The GPU viewport: the march pass, its output (radiance) and the picture made of it
/// (registered with egui), and the cached straight view it reads (which changes only with
/// the camera).
pub(super) struct GpuView {
    state: egui_wgpu::RenderState,
    march: mirage_gpu::March,
    display: mirage_gpu::Display,
    output: Option<Output>,
    raster: mirage_gpu::Raster,
    /// Which world is on the GPU (held, so that it stays that world), and it there (`None`
    /// where it does not fit).
    world: Option<(Arc<World>, Option<mirage_gpu::GpuWorld>)>,
    /// The camera of the straight view the march has.
    straight: Option<Camera>,
    /// What the output shows.
    shown: Option<(mirage_gpu::GpuField, ViewMode)>,
}

/// The march's output, the picture shown of it, its egui id, its size.
struct Output {
    radiance: egui_wgpu::wgpu::Texture,
    picture: egui_wgpu::wgpu::Texture,
    id: egui::TextureId,
    size: [usize; 2],
}

impl GpuView {
    /// Whether the output shows a march over a straight view.
    pub(super) fn settled(&self) -> bool {
        self.straight.is_some() && self.shown.is_some()
    }
}

impl Editor {
    /// Lets the curved view run on the GPU of eframe's wgpu renderer.
    pub fn use_gpu(&mut self, state: egui_wgpu::RenderState) {
        let march = mirage_gpu::March::new(&state.device);
        let raster = mirage_gpu::Raster::new(&state.device);
        let display = mirage_gpu::Display::new(&state.device);
        self.gpu = Some(GpuView {
            state,
            march,
            display,
            output: None,
            raster,
            world: None,
            straight: None,
            shown: None,
        });
    }

    /// Whether the viewport currently draws on the GPU.
    pub fn on_gpu(&self) -> bool {
        self.gpu.as_ref().is_some_and(|gpu| {
            gpu.world
                .as_ref()
                .is_none_or(|(w, on_gpu)| !Arc::ptr_eq(w, &self.world) || on_gpu.is_some())
        }) && match mirage_gpu::supports(&self.session.scene) {
            Ok(()) => true,
            // The GPU draws the mean field: a playing shimmer is the CPU renderer's.
            Err(mirage_gpu::Unsupported::Shimmer) => !self.playing,
            Err(_) => false,
        }
    }

    /// The view by the GPU: the straight view rasterized whenever the camera (or the view's
    /// size) changes, then the march through the field over it whenever either or the field
    /// changes.
    pub(super) fn render_gpu(
        &mut self,
        ctx: &egui::Context,
        rect: Rect,
    ) -> Option<egui::TextureId> {
        let s = &self.session.scene;
        let field = mirage_gpu::GpuField::new(&s.field, &s.params)?;
        let [width, height] = pixel_size(ctx, rect);
        let cam = Camera {
            width,
            height,
            ..self.camera
        };
        let gpu = self.gpu.as_mut()?;
        let (device, queue) = (&gpu.state.device, &gpu.state.queue);
        if gpu
            .world
            .as_ref()
            .is_none_or(|(w, _)| !Arc::ptr_eq(w, &self.world))
        {
            gpu.world = Some((
                self.world.clone(),
                mirage_gpu::GpuWorld::new(device, queue, &self.world),
            ));
            gpu.straight = None;
        }
        if gpu.straight != Some(cam) {
            let (_, world) = gpu.world.as_ref()?;
            let world = world.as_ref()?;
            let view = gpu
                .raster
                .draw(device, queue, world, &cam, &s.settings, s.field.earth);
            gpu.march.set_straight(&view);
            gpu.straight = Some(cam);
            gpu.shown = None;
        }
        let size = [cam.width as usize, cam.height as usize];
        if gpu.output.as_ref().is_none_or(|o| o.size != size) {
            let radiance = mirage_gpu::March::output(device, cam.width, cam.height);
            let picture = mirage_gpu::Display::picture(device, cam.width, cam.height);
            let view = picture.create_view(&Default::default());
            let mut renderer = gpu.state.renderer.write();
            if let Some(old) = gpu.output.take() {
                renderer.free_texture(&old.id);
            }
            let id = renderer.register_native_texture(
                device,
                &view,
                egui_wgpu::wgpu::FilterMode::Linear,
            );
            gpu.output = Some(Output {
                radiance,
                picture,
                id,
                size,
            });
            gpu.shown = None;
        }
        let output = gpu.output.as_ref()?;
        let key = (field.clone(), self.mode);
        if gpu.shown.as_ref() != Some(&key) {
            let straight_columns = match self.mode {
                ViewMode::Straight => cam.width,
                ViewMode::Split => cam.width / 2,
                ViewMode::Curved => 0,
            };
            gpu.march
                .run(
                    device,
                    &gpu.state.queue,
                    &mirage_gpu::Job {
                        field: &field,
                        ground: s.settings.ground,
                        s_max_m: s.settings.s_max_m,
                        straight_columns,
                        write_aov: false,
                    },
                    &output.radiance,
                )
                .ok()?;
            gpu.display.run(
                device,
                &gpu.state.queue,
                &output.radiance,
                self.world.view,
                &output.picture,
            );
            gpu.shown = Some(key);
        }
        Some(output.id)
    }
}
