//! mirage on the GPU (wgpu, WGSL): the straight view rasterized with the CPU renderer's
//! shading and the curved rays marched over it (thesis ch. 5), for the editor's viewport and
//! for batch frames; the CPU renderer in `mirage-render` is the reference and the fallback.
//!
//! - [`wgsl`]: the shader sources, after a prelude generated from the Rust constants (model
//!   codes [`wgsl::ModelCode`], physical constants, step schedule, tile sizes).
//! - [`blocks`]: the uniform blocks as `#[repr(C)]` structs, checked against the WGSL layout.
//! - [`straight`]: [`straight::Raster`] draws a [`straight::GpuWorld`] into colour and depth.
//! - [`shadow`]: the sun's shadow maps, in cascades along the camera's depth.
//! - [`march`]: [`march::March`] bends each pixel's ray through a [`march::GpuField`] over it.
//! - [`render`]: [`render::GpuRenderer`], whole frames read back as the renderer's `Frame`,
//!   and [`supports`], what it draws as the CPU does.
//! - [`probe`]: the shaders' `n`, `∇n` and RK4 step at chosen points, and their shading
//!   (sky, light, haze, ground, view transform), for checking them against the CPU's.
//! - [`display`]: [`display::Display`], the march's radiance through the view transform into
//!   the picture the editor shows.
//! - [`device`]: a windowless [`device::Gpu`] and reading results back.
//!
//! The WGSL parts: `camera.wgsl` (the camera), `field.wgsl` (the core's models in f32:
//! logistic Eq. 4.3, APM Eq. 4.2, gradient, PCHIP profile, layers, bumps), `ray.wgsl` (the
//! ray equation of thesis §4.2 by RK4, Snell through layers, the step schedule),
//! `march.wgsl`, `straight.wgsl`, `probe.wgsl`, `shading.wgsl`, `sky.wgsl`, `view.wgsl` (the
//! view transforms), `display.wgsl`, `shadow.wgsl` (the casters) and `sun_shadow.wgsl`
//! (reading the maps).
//!
//! Crates: `wgpu` 30 (the version egui-wgpu 0.37 uses, so the editor shares one device),
//! `bytemuck` for the uniform blocks (plain `Pod` structs, no layout macros needed at this
//! size), `half` for the f16 sky table and textures, `pollster` to wait on adapter requests,
//! `naga` (tests) to check the WGSL and its struct layouts.

pub mod blocks;
mod common;
pub mod device;
pub mod display;
pub mod march;
pub mod probe;
pub mod render;
pub mod shadow;
pub mod straight;
pub mod wgsl;

pub use common::RADIANCE;
pub use device::{Gpu, GpuError};
pub use display::Display;
pub use march::{GpuField, Job, March, MarchError};
pub use render::{GpuRenderer, Unsupported, supports};
pub use straight::{GpuWorld, Raster, StraightView};

#[cfg(test)]
mod tests {
    use crate::common::Slot;

    /// What naga reads a global of the WGSL as (filterability is the layout's choice).
    fn slot_of(module: &naga::Module, var: &naga::GlobalVariable) -> Slot {
        match var.space {
            naga::AddressSpace::Uniform => Slot::Uniform,
            naga::AddressSpace::Storage { access } => Slot::Storage {
                read_only: !access.contains(naga::StorageAccess::STORE),
            },
            _ => match module.types[var.ty].inner {
                naga::TypeInner::Sampler { comparison: true } => Slot::Comparison,
                naga::TypeInner::Sampler { .. } => Slot::Sampler,
                naga::TypeInner::Image {
                    class: naga::ImageClass::Depth { .. },
                    arrayed: true,
                    ..
                } => Slot::DepthArray,
                naga::TypeInner::Image {
                    class: naga::ImageClass::Storage { format, .. },
                    ..
                } => Slot::WriteImage(match format {
                    naga::StorageFormat::Rgba16Float => wgpu::TextureFormat::Rgba16Float,
                    naga::StorageFormat::Rgba8Unorm => wgpu::TextureFormat::Rgba8Unorm,
                    other => panic!("no wgpu format named for {other:?}"),
                }),
                _ => Slot::Texture { filterable: false },
            },
        }
    }

    #[test]
    fn every_pass_binds_what_its_shader_declares_at_its_binding_numbers() {
        let passes = [
            (
                "straight",
                super::wgsl::straight(),
                super::straight::BINDINGS,
            ),
            ("march", super::wgsl::march(), super::march::BINDINGS),
            ("display", super::wgsl::display(), super::display::BINDINGS),
            ("probe", super::wgsl::probe(), super::probe::BINDINGS),
            (
                "shading",
                super::wgsl::shading(),
                super::probe::SHADING_BINDINGS,
            ),
            (
                "texture probe",
                super::wgsl::texture_probe(),
                super::probe::TEXTURE_BINDINGS,
            ),
        ];
        for (name, source, bindings) in passes {
            let module = naga::front::wgsl::parse_str(&source)
                .unwrap_or_else(|e| panic!("{}", e.emit_to_string(&source)));
            let unfiltered = |s: Slot| match s {
                Slot::Texture { .. } => Slot::Texture { filterable: false },
                s => s,
            };
            let mut declared: Vec<(u32, Slot)> = module
                .global_variables
                .iter()
                .filter_map(|(_, var)| {
                    let b = var.binding.as_ref()?;
                    assert_eq!(b.group, 0, "{name}: one bind group");
                    Some((b.binding, slot_of(&module, var)))
                })
                .collect();
            declared.sort_by_key(|d| d.0);
            let mut bound: Vec<(u32, Slot)> =
                bindings.iter().map(|&(b, s)| (b, unfiltered(s))).collect();
            bound.sort_by_key(|d| d.0);
            assert_eq!(bound, declared, "{name}: the layout against the WGSL");
        }
    }

    #[test]
    fn the_shaders_are_valid_wgsl() {
        for source in [
            super::wgsl::march(),
            super::wgsl::straight(),
            super::wgsl::probe(),
            super::wgsl::shading(),
            super::wgsl::display(),
        ] {
            let module = naga::front::wgsl::parse_str(&source)
                .unwrap_or_else(|e| panic!("{}", e.emit_to_string(&source)));
            naga::valid::Validator::new(
                naga::valid::ValidationFlags::all(),
                naga::valid::Capabilities::all(),
            )
            .validate(&module)
            .unwrap_or_else(|e| panic!("{}", e.emit_to_string(&source)));
        }
    }
}
