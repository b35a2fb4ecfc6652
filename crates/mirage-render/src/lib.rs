//! Curved-ray images of mirage scenes.
//!
//! # Map
//! - [`mesh`]: [`mesh::Mesh`] — triangles, base colours and textures from glTF 2.0 (`gltf`)
//!   and OBJ (`tobj`), or boxes and cones generated in code.
//! - [`world`]: [`world::World`] — the triangles in a BVH (`obvhs`), the ground plane, the sky.
//! - [`occluders`]: the triangles in their BVH, and the mesh's convex parts, which shadow
//!   and occlusion rays leaving them skip.
//! - [`spectrum`]: the bands light is computed in, the sun's spectrum, the CIE colour
//!   matching, and the renderer's units (linear Rec.709, nits).
//! - [`atmosphere`]: [`atmosphere::Atmosphere`] — Rayleigh, Mie and ozone over the round
//!   Earth, single and multiple scattering, precomputed into small tables; the haze.
//! - [`sky`]: [`sky::Sky`] and its [`sky::Daylight`] — the sun's disk seen through the air,
//!   the sky by direction, the moon.
//! - [`sunlight`]: where the sun's light comes from at the ground through the scene's field,
//!   and the samples of soft shadows and sky occlusion.
//! - [`view`]: the exposure metered from the scene's light, and the view transforms (AgX,
//!   standard sRGB) from scene-linear colour to a picture.
//! - [`background`]: [`background::Background`] — the sky tabulated in latitude and
//!   longitude, as both renderers look it up.
//! - [`materials`]: procedural asphalt and sand, filtered by the pixel's footprint.
//! - [`ocean`]: [`ocean::Ocean`] — wave slopes from a wind's spectrum, Fresnel, the glitter.
//! - [`upright`]: [`upright::Upright`] — the camera's frame about the Earth's radial, which
//!   the path tables and the azimuth bins turn about.
//! - [`azimuths`]: [`azimuths::Azimuths`] — which azimuths around the camera hold
//!   triangles, so that paths launched elsewhere skip the BVH.
//! - [`render`]: [`render::Renderer`] — rays through the index field until they meet
//!   something; per-frame path tables for altitude-only fields; depth and STMap planes.
//! - [`shot`]: [`shot::Shot`] and its [`shot::FrameJob`]s — frame f of a shot (camera, time,
//!   field, plate photograph, size, samples, planes) worked out once for every front-end,
//!   and the one CPU render of a frame.
//! - [`picture`]: measures of a rendered picture (banding, the sky's colour by height).
//! - [`plate`]: a photograph's world: the proxy's triangles, the plate projected onto them.
//! - [`warp`]: applying an STMap to a plate; the STMap convention.
//! - [`output`]: a frame's files: format by extension, plane and frame names, the frame with
//!   its planes.
//! - [`files`]: atomic writes (temp file, then rename) for every output file, the writable
//!   check before the work, the typed `FileError`.
//! - [`overlay`]: the thesis's Table 6.1 markers drawn into an image, and the one definition
//!   of their colours (`overlay::legend`).
//! - [`image_io`]: PNG (`image`) and OpenEXR (`exr`) files, written atomically.
//! - [`demo`]: the built-in scenes.
//! - [`export`]: the scene's world, camera and sun as one binary glTF for a DCC.
//! - [`scene_world`]: a [`world::World`] from a core [`mirage_core::scene::Scene`].
//!
//! Crates: `obvhs` (a CWBVH with SIMD traversal and segment-limited rays), `gltf` (reading;
//! the export's JSON goes through `serde_json`), `tobj`,
//! `image`, `exr`, `imageproc` (marker drawing), `rayon` (rows in parallel), `glam` (the
//! BVH's vector type). The ray marching through the field, the path tables, the shading and the
//! STMap logic are written here.

pub mod atmosphere;
pub mod azimuths;
pub mod background;
pub mod demo;
pub mod export;
pub mod files;
pub mod image_io;
pub mod materials;
pub mod mesh;
pub mod occluders;
pub mod ocean;
pub mod output;
pub mod overlay;
pub mod picture;
pub mod plate;
pub mod render;
pub mod shot;
pub mod sky;
pub mod spectrum;
pub mod sunlight;
pub mod upright;
pub mod view;
pub mod warp;
pub mod world;

pub mod scene_world {
    //! Building the renderable world a scene describes.
    use crate::atmosphere::Densities;
    use crate::background::Background;
    use crate::demo::builtin;
    use crate::files::FileError;
    use crate::image_io::{Rgb, read_image};
    use crate::mesh::{Mesh, MeshError};
    use crate::plate::{backdrop, card_mesh};
    use crate::sky::{self, Sky};
    use crate::world::PlateImage;
    use crate::world::{Ground, World};
    use mirage_core::plate::Plate;
    use mirage_core::scene::Scene;

    /// The scene's built-in geometry (if any) plus its meshes, its ground and a default sky,
    /// with the sun and the moon where `[render]` puts them, or its environment map.
    pub fn world(scene: &Scene) -> Result<World, MeshError> {
        if let Some(plate) = &scene.plate {
            return plate_world(scene, plate);
        }
        let (mut mesh, mut ground, mut sky) = (
            Mesh::default(),
            Some(scene.geometry.ground.map_or(
                Ground::Plain(crate::world::DEFAULT_GROUND_COLOR),
                Ground::of_choice,
            )),
            Sky::new(45.0, 135.0),
        );
        if let Some((m, g, s)) = scene.geometry.builtin.map(builtin) {
            (mesh, ground, sky) = (m, g, s);
        }
        for r in &scene.geometry.meshes {
            mesh.append(Mesh::load(r)?);
        }
        if !scene.settings.ground {
            ground = None;
        }
        if let Some((elevation, azimuth)) = scene.geometry.sun_deg {
            sky = Sky {
                air: sky.air,
                ..Sky::new(elevation, azimuth)
            };
        }
        if let Some(t) = scene.geometry.turbidity {
            sky.air = Densities::of_turbidity(t);
        }
        let [air, aerosol, ozone] = scene.geometry.densities;
        sky.air = Densities {
            air: air.unwrap_or(sky.air.air),
            aerosol: aerosol.unwrap_or(sky.air.aerosol),
            ozone: ozone.unwrap_or(sky.air.ozone),
        };
        // The light as the scene's (mean) air bends it on its way down to the camera's feet.
        let c = scene.camera.position();
        sky.light = crate::sunlight::light_direction(
            &scene.field.mean(),
            &scene.params,
            &scene.settings,
            &nalgebra::Vector3::new(c.x, 1.0, c.z),
            &sky.sun,
        );
        sky.moon = scene
            .geometry
            .moon_deg
            .map(|(elevation, azimuth)| sky::direction(elevation, azimuth));
        let mut world = match &scene.geometry.environment {
            None => World::new(mesh, ground, sky),
            Some(env) => {
                let image = read_named(&env.path, &env.origin)?;
                let background = Background::from_equirect(&image, env.rotate_deg, env.intensity)
                    .map_err(|e| MeshError {
                    origin: env.origin.clone(),
                    path: env.path.clone(),
                    message: e.to_string(),
                })?;
                World::with_environment(mesh, ground, sky, background)
            }
        };
        if let Some((speed, direction)) = scene.geometry.water_wind {
            world.ocean = crate::ocean::Ocean::new(speed, direction);
        }
        world.exposure = match scene.geometry.exposure_ev {
            Some(ev) => crate::view::exposure_scale(ev) as f32,
            None => world.meter_view(&scene.camera),
        };
        world.view = scene.geometry.view_transform;
        Ok(world)
    }

    /// An image the scene names at `origin` (an environment map, a plate), its errors
    /// blamed there.
    fn read_named(path: &std::path::Path, origin: &str) -> Result<Rgb, MeshError> {
        read_image(path).map_err(|e| MeshError {
            origin: origin.to_string(),
            path: path.to_path_buf(),
            message: match e {
                FileError::Read { message, .. } => message,
                e => e.to_string(),
            },
        })
    }

    /// A plate's world: its proxy, coloured by the photograph seen from the scene's camera.
    fn plate_world(scene: &Scene, plate: &Plate) -> Result<World, MeshError> {
        let fail = |message: String| MeshError {
            origin: plate.origin.clone(),
            path: plate.image.clone(),
            message,
        };
        let image = read_named(&plate.image, &plate.origin)?;
        if (image.width, image.height) != (plate.width as usize, plate.height as usize) {
            return Err(fail(format!(
                "decodes as {}×{}, not the {}×{} its header gave",
                image.width, image.height, plate.width, plate.height
            )));
        }
        if image.pixels.iter().flatten().any(|c| !c.is_finite()) {
            return Err(fail("has pixels that are not finite numbers".into()));
        }
        Ok(plate_world_of(scene, plate, image))
    }

    /// The world of `scene`'s `plate` from its photograph, already read: its proxy as the
    /// scene's camera now sees it (the editor rebuilds it when the horizon or camera height
    /// moves).
    pub fn plate_world_of(scene: &Scene, plate: &Plate, image: Rgb) -> World {
        let (earth, camera) = (&scene.field.earth, &scene.camera);
        let mesh = card_mesh(plate, camera, earth);
        let ground = scene.settings.ground.then_some(Ground::Plain([1.0; 3]));
        // Nothing is shaded (the plate colours everything), so a black 2×1 background
        // spares tabulating a sky.
        let background = Background {
            width: 2,
            height: 1,
            texels: vec![[0.0; 3]; 2],
        };
        let sky = Sky::new(45.0, 135.0);
        let mut world = World::with_environment(mesh, ground, sky, background);
        // The photograph is shown as it is: no exposure (and the standard view).
        world.exposure = 1.0;
        world.view = crate::view::ViewTransform::Standard;
        world.backdrop = Some(backdrop(plate, camera, earth));
        world.plate = Some(PlateImage {
            image,
            camera: scene.camera,
        });
        world
    }
}
