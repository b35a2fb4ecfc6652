//! Whole frames on the GPU for batch use (`mirage render --gpu`): the straight view
//! rasterized, the curved rays marched over it, read back as the CPU renderer's
//! [`Frame`] — exposed scene-linear colour (half floats on the GPU) as the CPU renderer has
//! it, and where asked the depth and the STMap.
//!
//! The march shows only what the straight view holds (thesis ch. 5): a curved ray that meets
//! a surface hidden from the camera's straight view — the far side of an object, what a
//! superior mirage shows from above — gets the colour of the nearest thing the depth buffer
//! has there instead. The CPU renderer traces each ray through the geometry and has no such
//! gap.

use crate::device::{Gpu, GpuError};
use crate::march::{GpuField, Job, March};
use crate::straight::{GpuWorld, Raster};
use mirage_core::camera::Camera;
use mirage_core::field::{IndexField, Model};
use mirage_core::scene::{Scene, ViewTransform};
use mirage_render::render::{Aovs, Frame};
use mirage_render::world::World;

/// What the GPU renderer does not draw as the CPU renderer does.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum Unsupported {
    #[error("a plate is projected onto its proxy by the CPU renderer only")]
    Plate,
    /// The GPU draws the mean field: a caller that wants it says so by rendering
    /// `field.mean()`.
    #[error(
        "the GPU draws the mean field; the shimmer of [atmosphere.turbulence] is drawn by the CPU renderer only"
    )]
    Shimmer,
    #[error("layers over a sphere are traced on the CPU only (the shader has flat interfaces)")]
    LayersOverSphere,
    #[error(
        "layers combined with bumps are traced on the CPU only (Snell's law ignores the bumps)"
    )]
    LayersWithBumps,
}

/// Whether the GPU renderer draws `scene` as the CPU renderer does: the one answer the CLI,
/// the editor and [`GpuRenderer::render`] go by.
pub fn supports(scene: &Scene) -> Result<(), Unsupported> {
    if scene.plate.is_some() {
        return Err(Unsupported::Plate);
    }
    if let Some(why) = GpuField::unsupported(&scene.field) {
        return Err(why);
    }
    if scene.field.turbulence.is_some() {
        return Err(Unsupported::Shimmer);
    }
    Ok(())
}

/// The passes and the world on one GPU.
pub struct GpuRenderer {
    gpu: Gpu,
    world: GpuWorld,
    raster: Raster,
    march: March,
    view: ViewTransform,
}

impl GpuRenderer {
    /// `world` uploaded to `gpu`.
    pub fn new(gpu: Gpu, world: &World) -> Result<GpuRenderer, GpuError> {
        let view = world.view;
        let world = GpuWorld::new(&gpu.device, &gpu.queue, world).ok_or(GpuError::WorldTooLarge)?;
        Ok(GpuRenderer {
            raster: Raster::new(&gpu.device),
            march: March::new(&gpu.device),
            view,
            gpu,
            world,
        })
    }

    /// The scene's field seen through `camera` (straight rays: through `n ≡ 1`); a scene it
    /// does not [support](supports) is refused.
    pub fn render(
        &mut self,
        scene: &Scene,
        camera: Camera,
        straight: bool,
        aovs: Aovs,
    ) -> Result<Frame, GpuError> {
        let (device, queue) = (&self.gpu.device, &self.gpu.queue);
        supports(scene)?;
        let field = if straight {
            let vacuum = IndexField::new(Model::Logistic);
            GpuField::new(&vacuum, &vec![0.0; vacuum.model_param_count()])
        } else {
            GpuField::new(&scene.field, &scene.params)
        }
        .ok_or(GpuError::Unsupported(Unsupported::LayersOverSphere))?;
        let (ground, s_max_m) = (scene.settings.ground, scene.settings.s_max_m);
        let view = self.raster.draw(
            device,
            queue,
            &self.world,
            &camera,
            &scene.settings,
            scene.field.earth,
        );
        self.march.set_straight(&view);
        let out = March::output(device, camera.width, camera.height);
        self.march.run(
            device,
            queue,
            &Job {
                field: &field,
                ground,
                s_max_m,
                straight_columns: 0,
                write_aov: true,
            },
            &out,
        )?;
        let color = self.gpu.read_radiance(&out)?;
        let (w, h) = (camera.width as usize, camera.height as usize);
        let aov_buffer = self.march.aov().ok_or(GpuError::Readback(
            "the march kept no per-pixel buffer".into(),
        ))?;
        let aov: Vec<[f32; 4]> =
            bytemuck::cast_slice(&self.gpu.read_buffer(aov_buffer, (w * h * 16) as u64)?).to_vec();
        let stmap = |[_, x, y, _]: [f32; 4]| (x >= 0.0).then(|| [x / w as f32, 1.0 - y / h as f32]);
        Ok(Frame {
            width: w,
            height: h,
            color,
            depth: aovs.depth.then(|| aov.iter().map(|a| a[0]).collect()),
            stmap: aovs.stmap.then(|| aov.iter().copied().map(stmap).collect()),
            hit_geometry: aov.iter().map(|a| a[3] > 0.5).collect(),
            view: self.view,
        })
    }
}
