//! The uniform blocks as plain `#[repr(C)]` structs (`bytemuck`), field for field the WGSL
//! structs of the same role; a test checks each against the shader's layout.

use bytemuck::{Pod, Zeroable};
use mirage_core::camera::Camera;
use mirage_render::atmosphere::HAZE_NODES;
use mirage_render::ocean::WAVES;
use mirage_render::sky::SUN_TABLE;

/// `Camera` in `camera.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct CameraBlock {
    pub position: [f32; 4],
    pub forward: [f32; 4],
    pub right: [f32; 4],
    pub up: [f32; 4],
    pub width: f32,
    pub height: f32,
    /// The focal length in pixel heights (as `Camera::focal_px`).
    pub focal_px: f32,
    pub s_max_m: f32,
    /// Where the lens's axis meets the image (`Camera::principal_point`), pixels.
    pub centre_x: f32,
    pub centre_y: f32,
    /// The focal length in pixel widths: `focal_px` over the pixel aspect.
    pub focal_x_px: f32,
    pub pad: f32,
}

impl CameraBlock {
    /// `camera` with its longest path `s_max_m`.
    pub fn new(camera: &Camera, s_max_m: f64) -> CameraBlock {
        let (f, r, u) = camera.basis();
        let v4 = |v: nalgebra::Vector3<f64>| [v.x as f32, v.y as f32, v.z as f32, 0.0];
        CameraBlock {
            position: v4(camera.position()),
            forward: v4(f),
            right: v4(r),
            up: v4(u),
            width: camera.width as f32,
            height: camera.height as f32,
            focal_px: camera.focal_px() as f32,
            s_max_m: s_max_m as f32,
            centre_x: camera.principal_point()[0] as f32,
            centre_y: camera.principal_point()[1] as f32,
            focal_x_px: (camera.focal_px() / camera.pixel_aspect) as f32,
            pad: 0.0,
        }
    }
}

/// `Field` in `field.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct FieldBlock {
    /// A [`crate::wgsl::ModelCode`].
    pub model: u32,
    pub ground: u32,
    pub nodes: u32,
    pub bumps: u32,
    pub p0: [f32; 4],
    pub p1: [f32; 4],
    /// The sphere's radius (m), or 0 for the flat Earth.
    pub radius_m: f32,
    pub pad: [f32; 3],
}

/// `View` in `march.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct MarchView {
    pub camera: CameraBlock,
    pub field: FieldBlock,
    pub first_elevation: f32,
    pub elevation_step: f32,
    pub reach_m: f32,
    pub straight_columns: f32,
    pub rows: u32,
    pub samples: u32,
    pub table_substeps: u32,
    pub pixel_substeps: u32,
    pub top_m: f32,
    pub corner2: f32,
    pub write_aov: u32,
    pub pad: u32,
    /// The camera's upright frame (`mirage_render::upright::Upright`): up, and the
    /// horizontal axes the table rows are traced along (`east`) and turned toward (`north`).
    pub up: [f32; 4],
    pub east: [f32; 4],
    pub north: [f32; 4],
}

/// `Sky` in `sky.wgsl`: the sun and the moon, their radiances already exposed.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct SkyBlock {
    pub sun_direction: [f32; 3],
    pub sun_cos_radius: f32,
    pub moon_direction: [f32; 3],
    /// Above 1 where there is no moon.
    pub moon_cos_radius: f32,
    pub moon_radiance: [f32; 3],
    /// A [`crate::wgsl::ViewCode`].
    pub view: u32,
    /// Where the sun's light arrives from at the ground.
    pub light_direction: [f32; 3],
    pub pad: u32,
    /// The sun's direct irradiance on a surface facing it (`xyz`).
    pub sun_irradiance: [f32; 4],
    /// The sun disk's mean radiance (`xyz`), which glossy surfaces mirror.
    pub sun_mean: [f32; 4],
    /// `mirage_render::sky::Daylight::sun_disk` (`xyz`).
    pub sun_disk: [[f32; 4]; SUN_TABLE],
}

impl Default for SkyBlock {
    fn default() -> SkyBlock {
        SkyBlock::zeroed()
    }
}

/// `StraightView` in `ground.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct StraightBlock {
    pub camera: CameraBlock,
    pub sky: SkyBlock,
    pub plain_color: [f32; 3],
    /// A [`crate::wgsl::GroundCode`].
    pub ground: u32,
    /// The sphere's radius (m), or 0 for the flat Earth.
    pub radius_m: f32,
    /// 1 where an environment map lights the scene (through `sh`, holding its own sun), 0
    /// for the analytic sky.
    pub environment: u32,
    /// The time the waves are at, s.
    pub time_s: f32,
    pub pad: u32,
    /// The world's cosine-convolved spherical harmonics, exposed (xyz; `w` unused).
    pub sh: [[f32; 4]; 9],
    /// The water's waves: wave vector (x, z), amplitude (m), phase.
    pub waves: [[f32; 4]; WAVES],
    /// `mirage_render::atmosphere::Haze::rows`, the in-scattered rows exposed.
    pub haze: [[[f32; 4]; 4]; HAZE_NODES],
}

impl Default for StraightBlock {
    fn default() -> StraightBlock {
        StraightBlock::zeroed()
    }
}

/// `Shadows` in `sun_shadow.wgsl`: the sun's shadow maps, one per slice of the camera's
/// depth ([`crate::shadow`]).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct ShadowBlock {
    /// Per cascade, world to the light's clip space (x, y in [−1, 1], depth in [0, 1]),
    /// column-major.
    pub to_light: [[[f32; 4]; 4]; crate::shadow::CASCADES],
    /// Per cascade, the camera depth it covers up to, m.
    pub far_m: [f32; 4],
    /// Per cascade, the width of one texel, m.
    pub texel_m: [f32; 4],
    /// Per cascade, the depth its [0, 1] spans, m.
    pub depth_m: [f32; 4],
    /// The cascades drawn (0: no shadows), and padding.
    pub count: [u32; 4],
}

/// `View` in `probe.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct ProbeView {
    pub camera: CameraBlock,
    pub field: FieldBlock,
    /// Points probed.
    pub count: u32,
    /// The RK4 step length (m).
    pub step_m: f32,
    pub pad: [u32; 2],
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::mem::{offset_of, size_of};

    /// The byte offset of every member of the WGSL struct `name` in `source`, and its size.
    fn wgsl_layout(source: &str, name: &str) -> (Vec<(String, u32)>, u32) {
        let module = naga::front::wgsl::parse_str(source).expect("valid WGSL");
        let mut layouter = naga::proc::Layouter::default();
        layouter
            .update(module.to_ctx())
            .expect("the types have a layout");
        let (handle, ty) = module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some(name))
            .expect("the struct");
        let naga::TypeInner::Struct { members, .. } = &ty.inner else {
            panic!("{name} is not a struct")
        };
        (
            members
                .iter()
                .map(|m| (m.name.clone().unwrap_or_default(), m.offset))
                .collect(),
            layouter[handle].size,
        )
    }

    macro_rules! offsets {
        ($t:ty: $($f:ident),*) => {
            vec![$((stringify!($f).to_string(), offset_of!($t, $f) as u32)),*]
        };
    }

    #[test]
    fn every_block_has_the_layout_of_its_wgsl_struct() {
        let march = crate::wgsl::march();
        let probe = crate::wgsl::probe();
        let cases = [
            (
                &march,
                "Camera",
                offsets!(CameraBlock: position, forward, right, up, width, height, focal_px, s_max_m, centre_x, centre_y, focal_x_px, pad),
                size_of::<CameraBlock>(),
            ),
            (
                &march,
                "Field",
                offsets!(FieldBlock: model, ground, nodes, bumps, p0, p1, radius_m),
                size_of::<FieldBlock>(),
            ),
            (
                &march,
                "View",
                offsets!(MarchView: camera, field, first_elevation, elevation_step, reach_m,
                    straight_columns, rows, samples, table_substeps, pixel_substeps, top_m,
                    corner2, write_aov, pad, up, east, north),
                size_of::<MarchView>(),
            ),
            (
                &march,
                "StraightView",
                offsets!(StraightBlock: camera, sky, plain_color,
                    ground, radius_m, environment, time_s, pad, sh, waves, haze),
                size_of::<StraightBlock>(),
            ),
            (
                &march,
                "Sky",
                offsets!(SkyBlock: sun_direction, sun_cos_radius, moon_direction,
                    moon_cos_radius, moon_radiance, view, light_direction, pad, sun_irradiance, sun_mean, sun_disk),
                size_of::<SkyBlock>(),
            ),
            (
                &march,
                "Shadows",
                offsets!(ShadowBlock: to_light, far_m, texel_m, depth_m, count),
                size_of::<ShadowBlock>(),
            ),
            (
                &probe,
                "View",
                offsets!(ProbeView: camera, field, count, step_m),
                size_of::<ProbeView>(),
            ),
        ];
        for (source, name, rust, rust_size) in cases {
            let (wgsl, wgsl_size) = wgsl_layout(source, name);
            assert_eq!(wgsl, rust, "{name}: members and offsets");
            // Rust may pad the tail explicitly; the shader reads no further than its size.
            assert!(
                rust_size as u32 >= wgsl_size && rust_size % 16 == 0,
                "{name}: {rust_size} bytes in Rust, {wgsl_size} in WGSL"
            );
        }
    }
}
