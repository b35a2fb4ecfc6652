//! The TOML scene format: camera, atmosphere, point pairs, world, integrator and solver.
//!
//! Parsing happens in two stages, as ripgrep does with flags: `serde` reads the text into raw
//! structs that keep every value's byte span, then validation turns them into a [`Scene`] and
//! reports any problem as a [`SceneError`] naming the file, line, column and field. See
//! docs/scene-file.md for every key, with an annotated example.
//!
//! - this module: the validated types and what a [`Scene`] does once it exists.
//! - `raw`: the serde structs, spelled as the file format spells its tables and keys.
//! - `validate`: `Ctx`, the checking helpers and `build`, which turns a raw scene into a
//!   [`Scene`]; also the world, `[integrator]` (trace settings, not atmosphere), pairs,
//!   `[solver]` and parameter checks.
//! - `atmosphere`: the [`IndexField`] from `[atmosphere]`, and the one list of model names.
//! - `geometry`: cameras, meshes and the camera path.
//! - `plate`: `[plate]`, the camera it gives, its cards, and the pairs given in pixels.
//! - `motion`: keyed pairs, segment pairs and keyed parameters, and the scene at a frame.
//! - `save`: [`Scene::to_toml`], and [`params_from_json`] for saved solutions.

mod atmosphere;
mod geometry;
mod motion;
mod plate;
mod raw;
#[cfg(test)]
mod reference;
mod save;
mod validate;

pub use motion::{DEFAULT_SEGMENT_SAMPLES, MAX_SEGMENT_SAMPLES, Motion, Segment};
pub use save::{FrameParams, frame_params_from_json, params_from_json};

use crate::camera::Camera;
use crate::earth::Earth;
use crate::field::IndexField;
use crate::pairs::PointPair;
use crate::path::TraceSettings;
use crate::physical::{self, Limits, Reading, ReferenceAir};
use crate::plate::{Horizon, Plate, ProxySurface};
use crate::solver::{Problem, SolveError, SolveOptions, solve};
use nalgebra::Vector3;
use raw::RawScene;
use std::collections::BTreeMap;
use std::path::Path;
use validate::{Ctx, key_at};

/// A problem in an input file.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{file}:{line}:{column}: `{field}`: {message}")]
pub struct SceneError {
    pub file: String,
    pub line: usize,
    pub column: usize,
    pub field: String,
    pub message: String,
}

/// A named point pair.
#[derive(Clone, Debug, PartialEq)]
pub struct NamedPair {
    pub name: Option<String>,
    pub pair: PointPair,
    /// The plate pixel the source was given at (`source_px`), which places it through the
    /// plate's proxy; `None` for a source given in metres.
    pub source_px: Option<[f64; 2]>,
    /// As `source_px`, for the destination.
    pub destination_px: Option<[f64; 2]>,
}

impl NamedPair {
    /// A pair given in metres.
    pub fn metric(name: Option<String>, pair: PointPair) -> NamedPair {
        NamedPair {
            name,
            pair,
            source_px: None,
            destination_px: None,
        }
    }
}

/// A validated scene.
#[derive(Clone, Debug)]
pub struct Scene {
    pub camera: Camera,
    pub field: IndexField,
    /// Start (or given) parameters, effective values.
    pub params: Vec<f64>,
    pub pairs: Vec<NamedPair>,
    pub settings: TraceSettings,
    pub solver: SolveOptions,
    /// The air a field without temperatures is read against (`[atmosphere] reference_t_k`,
    /// `reference_p_pa`).
    pub air: ReferenceAir,
    /// Indices of the parameters the solver may change.
    pub free: Vec<usize>,
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
    /// What the renderer draws.
    pub geometry: Geometry,
    /// The photograph the scene is, with its proxy (`[plate]`).
    pub plate: Option<Plate>,
    /// Segment pairs (`[[segments]]`), solved with the pairs.
    pub segments: Vec<Segment>,
    /// The keys of pairs, segments' and fixed parameters (the camera's are in `geometry`).
    pub motion: Motion,
    /// The models `model = "auto"` tries, simplest first, the scene's own among them
    /// (the one its `[atmosphere.params]` belong to); empty for a named model.
    pub auto: Vec<Candidate>,
    /// The text the scene was parsed from, so that saving keeps its comments and layout.
    pub source: String,
}

/// One model `model = "auto"` tries: its field, its start and what the solver may change
/// ([`Scene::trying`]).
#[derive(Clone, Debug)]
pub struct Candidate {
    pub field: IndexField,
    pub params: Vec<f64>,
    pub free: Vec<usize>,
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
}

/// The renderer's part of a scene; the core validates it but loads nothing.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Geometry {
    /// A built-in scene's generated geometry (`[render] builtin`).
    pub builtin: Option<Builtin>,
    pub meshes: Vec<MeshRef>,
    /// Further cameras, selectable by name.
    pub cameras: Vec<NamedCamera>,
    /// Camera keyframes for frame sequences, in frame order.
    pub camera_path: Vec<CameraKey>,
    /// Where the sun is: elevation above the horizon and azimuth from `+z` toward `+x`,
    /// degrees (`[render] sun_elevation_deg`, `sun_azimuth_deg`); else the built-in
    /// geometry's or the default sky's.
    pub sun_deg: Option<(f64, f64)>,
    /// Where the moon is, as `sun_deg` (`[render] moon_elevation_deg`, `moon_azimuth_deg`);
    /// no moon when neither is given.
    pub moon_deg: Option<(f64, f64)>,
    /// Samples per pixel for final renders (`[render] spp`, 1–256); `None`: the renderer's
    /// default.
    pub spp: Option<u32>,
    /// Frames per second of sequences (`[render] fps`, default 24): frame `f` is seen at
    /// `f / fps` seconds, which moves the shimmer.
    pub fps: f64,
    /// An equirectangular environment map in place of the analytic sky (`[render]
    /// environment`).
    pub environment: Option<EnvironmentRef>,
    /// The wind over water (`[render] water_wind_m_s`, 0.5–40, and
    /// `water_wind_direction_deg`, toward which it blows from `+z` toward `+x`); `None`: the
    /// renderer's default.
    pub water_wind: Option<(f64, f64)>,
    /// The exposure, EV100 (`[render] exposure_ev`, −10 to 25); `None`: metered from the
    /// scene's light.
    pub exposure_ev: Option<f64>,
    /// How a PNG shows the scene-linear image (`[render] view_transform`).
    pub view_transform: ViewTransform,
    /// The aerosols' turbidity (`[render] turbidity`, 1.7–10: very clear to hazy), another
    /// way to give the aerosol density; `None`: the built-in scene's or the default sky's.
    pub turbidity: Option<f64>,
    /// The air's molecules, aerosols and ozone as multiples of Blender's sky's defaults
    /// (`[render] air_density`, `aerosol_density`, `ozone_density`); `None`: the built-in
    /// scene's or 1.
    pub densities: [Option<f64>; 3],
    /// The ground of a scene without built-in geometry (`[render] ground_material`, with
    /// `ground_color`); `None`: plain grey-brown earth.
    pub ground: Option<GroundChoice>,
}

/// What the ground plane is made of (`[render] ground_material`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum GroundMaterial {
    /// One diffuse colour, `ground_color`.
    #[default]
    Plain,
    /// Asphalt: dark aggregate with wear, and the sheen of the sun at grazing.
    Asphalt,
    /// Desert sand with wind ripples.
    Sand,
    /// Grass: blades and clumps of green and dry.
    Grass,
    /// Water with waves, mirroring the sky (the `water_wind_*` keys set its waves).
    Water,
}

impl GroundMaterial {
    /// Every material with its name in scene files.
    pub const ALL: [(GroundMaterial, &'static str); 5] = [
        (GroundMaterial::Plain, "plain"),
        (GroundMaterial::Asphalt, "asphalt"),
        (GroundMaterial::Sand, "sand"),
        (GroundMaterial::Grass, "grass"),
        (GroundMaterial::Water, "water"),
    ];
}

/// The ground a scene asks for: its material and a colour. For `plain` the colour is the
/// albedo (linear RGB); for the patterned materials it is the pattern's mean albedo, so the
/// pattern is kept and tinted; `None` keeps the material's own.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GroundChoice {
    pub material: GroundMaterial,
    pub color: Option<[f64; 3]>,
}

/// A display transform from scene-linear colour to an 8-bit picture.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ViewTransform {
    /// AgX as Blender 4+ ships it ("AgX Base sRGB"): a log encoding and sigmoid that rolls
    /// highlights off and desaturates them, as film does.
    #[default]
    Agx,
    /// The sRGB curve, clipped at 1 (Blender's "Standard").
    Standard,
}

impl ViewTransform {
    /// Every transform with its name in scene files and on the command line.
    pub const ALL: [(ViewTransform, &'static str); 2] = [
        (ViewTransform::Agx, "agx"),
        (ViewTransform::Standard, "standard"),
    ];

    /// The name scene files give it.
    pub fn name(self) -> &'static str {
        ViewTransform::ALL
            .iter()
            .find(|(v, _)| *v == self)
            .map_or("agx", |(_, n)| n)
    }
}

/// An environment map the scene names: a latitude–longitude image (`+y` up, its centre
/// looking along `+z`), turned about `+y` and scaled.
#[derive(Clone, Debug, PartialEq)]
pub struct EnvironmentRef {
    /// Resolved against the scene file's folder.
    pub path: std::path::PathBuf,
    /// `[render] environment_rotate_deg`: the map turned about `+y`, from `+z` toward `+x`.
    pub rotate_deg: f64,
    /// `[render] environment_intensity`: its radiance scale.
    pub intensity: f64,
    /// Where it is named, `FILE:LINE: render.environment`, for load errors.
    pub origin: String,
}

/// A mesh file placed in the world: scaled, then turned about `y`, then moved.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshRef {
    /// Resolved against the scene file's folder.
    pub path: std::path::PathBuf,
    pub translate: [f64; 3],
    pub rotate_y_deg: f64,
    pub scale: [f64; 3],
    /// Where the mesh is named, `FILE:LINE: meshes[i].path`, for load errors.
    pub origin: String,
}

/// A camera with a name.
#[derive(Clone, Debug, PartialEq)]
pub struct NamedCamera {
    pub name: String,
    pub camera: Camera,
}

/// A keyframe of the camera path.
#[derive(Clone, Debug, PartialEq)]
pub struct CameraKey {
    pub frame: i64,
    pub position: [f64; 3],
    pub look_at: [f64; 3],
    pub up: [f64; 3],
    pub fov_y_deg: f64,
}

impl CameraKey {
    /// Puts this key's pose (position, view, up, field of view) on `camera`.
    pub fn pose(&self, camera: &mut Camera) {
        camera.position = self.position;
        camera.look_at = self.look_at;
        camera.up = self.up;
        camera.fov_y_deg = self.fov_y_deg;
    }
}

impl Scene {
    /// Reads and validates a scene file.
    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        let text = std::fs::read_to_string(path).map_err(|e| SceneError {
            file: path.display().to_string(),
            line: 0,
            column: 0,
            field: "scene".into(),
            message: format!("cannot read: {e}"),
        })?;
        Scene::parse(
            &text,
            &path.display().to_string(),
            path.parent().unwrap_or(Path::new(".")),
        )
    }

    /// Parses scene text; `file` names it in errors and `base_dir` resolves relative paths.
    pub fn parse(text: &str, file: &str, base_dir: &Path) -> Result<Scene, SceneError> {
        let ctx = Ctx { file, text };
        let raw: RawScene = toml::from_str(text).map_err(|e| {
            let span = e.span().unwrap_or(0..0);
            ctx.err(
                span.clone(),
                &key_at(text, span),
                e.message().trim().to_string(),
            )
        })?;
        let mut scene = ctx.build(raw, base_dir)?;
        scene.source = text.to_string();
        Ok(scene)
    }

    /// A scene from data (a table of the scene file's keys, as a program builds it), checked
    /// as a file is: an error names the field as the file's does, without a line (`line` 0);
    /// `origin` names the data in errors. TOML is written here, and only here, for it.
    pub fn from_data(
        data: &toml::Table,
        origin: &str,
        base_dir: &Path,
    ) -> Result<Scene, SceneError> {
        let text = toml::to_string(data).map_err(|e| SceneError {
            file: origin.to_string(),
            line: 0,
            column: 0,
            field: String::new(),
            message: format!("not a scene: {e}"),
        })?;
        Scene::parse(&text, origin, base_dir).map_err(|e| SceneError {
            line: 0,
            column: 0,
            ..e
        })
    }

    /// The options a solve of this scene works to: its `[solver]`'s, with `tolerance_m` the
    /// smallest its pairs' tolerances give ([`SolveOptions::working`]; a scene's tolerance is
    /// in pixels unless its file says metres).
    pub fn working(&self) -> SolveOptions {
        self.solver.working(&self.camera, &self.solved_pairs())
    }

    /// This scene with the field of `candidate`, one of [`Scene::auto`], from its start.
    pub fn trying(&self, candidate: &Candidate) -> Scene {
        Scene {
            field: candidate.field.clone(),
            params: candidate.params.clone(),
            free: candidate.free.clone(),
            lower: candidate.lower.clone(),
            upper: candidate.upper.clone(),
            ..self.clone()
        }
    }

    /// Switches to the model labelled `label` (`standard, 2 inversions`) where it is another
    /// of [`Scene::auto`], from that model's start; otherwise leaves the scene as it is.
    pub fn take_model(&mut self, label: &str) {
        if label != self.field.model.label()
            && let Some(c) = self.auto.iter().find(|c| c.field.model.label() == label)
        {
            *self = self.trying(&c.clone());
        }
    }

    /// This scene with its parameters solved from its own as the start.
    pub fn solved(mut self) -> Result<Scene, SolveError> {
        let options = self.working();
        self.params = solve(self.problem(), &self.params, &options)?.state.params;
        Ok(self)
    }

    /// The solver's problem for this scene, under its own `[solver]` options.
    pub fn problem(&self) -> Problem {
        self.problem_for(&self.solver)
    }

    /// The solver's problem for this scene under `options` (its limits and least change).
    pub fn problem_for(&self, options: &SolveOptions) -> Problem {
        Problem {
            // The solver works on the mean field: the shimmer is not designed.
            field: self.field.mean(),
            camera: self.camera.position(),
            pairs: self.solved_pairs(),
            settings: self.settings,
            free: self.free.clone(),
            lower: self.lower.clone(),
            upper: self.upper.clone(),
            scale: self.field.param_specs().iter().map(|s| s.scale).collect(),
            air: self.air,
            limits: options.plausible.then(Limits::default),
            regularization: options.regularization,
            toward: None,
        }
    }

    /// What the field at `params` means physically, read over the heights the pairs use
    /// ([`crate::physical`]); `binding` is filled where `options` keep to the limits.
    pub fn physical(&self, params: &[f64], options: &SolveOptions) -> Reading {
        let problem = self.problem_for(options);
        physical::read(
            &problem.field,
            params,
            &self.air,
            problem.path_top(),
            &Limits::default(),
            options.plausible,
        )
    }

    /// Where the straight line of sight through plate pixel `px` meets the proxy; `None`
    /// without a plate or where it meets nothing.
    pub fn plate_point(&self, px: [f64; 2]) -> Option<(Vector3<f64>, ProxySurface)> {
        self.plate
            .as_ref()?
            .place(&self.camera, &self.field.earth, self.settings.ground, px)
    }

    /// The plate pixel where the camera sees `x`, for a point placed on a plate (the editor's
    /// clicks), so that it is kept in pixels; `None` without a plate.
    pub fn plate_pixel(&self, x: &[f64; 3]) -> Option<[f64; 2]> {
        self.plate.as_ref()?;
        self.camera.project(&Vector3::from(*x))
    }

    /// Moves the plate's camera to a new horizon row and height (the editor's sliders) and
    /// places the pairs given in pixels again through the proxy it now sees; a pixel that no
    /// longer lands inside the world keeps its point. Does nothing for a plate whose camera
    /// is `[camera]`, or without a plate.
    pub fn set_horizon(&mut self, horizon_px: f64, camera_height_m: f64) {
        let Some(plate) = self.plate.as_mut() else {
            return;
        };
        let Some(h) = plate.horizon.as_mut() else {
            return;
        };
        *h = Horizon {
            horizon_px,
            camera_height_m,
            ..*h
        };
        self.camera = h.camera(plate.width, plate.height, &self.field.earth);
        for i in 0..self.pairs.len() {
            let p = &self.pairs[i];
            for (px, source) in [(p.source_px, true), (p.destination_px, false)] {
                let Some((x, _)) = px.and_then(|px| self.plate_point(px)) else {
                    continue;
                };
                if self.settings.bounds.contains(&x) {
                    let pair = &mut self.pairs[i].pair;
                    *(if source {
                        &mut pair.source
                    } else {
                        &mut pair.destination
                    }) = x.into();
                }
            }
        }
    }

    /// The parameter names in order.
    pub fn param_names(&self) -> Vec<String> {
        self.field
            .param_specs()
            .into_iter()
            .map(|s| s.name)
            .collect()
    }

    /// Replaces the parameters from a name → value map (a saved solution); `file` names the
    /// source in errors.
    pub fn set_params(
        &mut self,
        values: &BTreeMap<String, f64>,
        file: &str,
    ) -> Result<(), SceneError> {
        // Under `model = "auto"`, a saved solution names the model it chose by its names.
        let knows = |f: &IndexField| {
            let specs = f.param_specs();
            values.keys().all(|k| specs.iter().any(|s| &s.name == k))
        };
        if !knows(&self.field)
            && let Some(c) = self.auto.iter().find(|c| knows(&c.field))
        {
            *self = self.trying(c);
        }
        let names = self.param_names();
        let err = |field: &str, message: String| SceneError {
            file: file.to_string(),
            line: 0,
            column: 0,
            field: field.to_string(),
            message,
        };
        for (name, &v) in values {
            let i = names.iter().position(|n| n == name).ok_or_else(|| {
                err(
                    name,
                    format!("unknown parameter for model `{}`", self.field.model.name()),
                )
            })?;
            if !v.is_finite() {
                return Err(err(name, format!("{v} is not finite")));
            }
            if !(self.lower[i]..=self.upper[i]).contains(&v) {
                return Err(err(
                    name,
                    format!(
                        "{v} is outside the solver bounds [{}, {}]",
                        self.lower[i], self.upper[i]
                    ),
                ));
            }
            self.params[i] = v;
        }
        let (lo, hi) = self.y_range();
        self.field
            .validate(&self.params, lo, hi)
            .map_err(|e| err(e.param.as_deref().unwrap_or("params"), e.message))
    }

    /// The camera called `name` (`"main"` is the `[camera]` table).
    pub fn named_camera(&self, name: &str) -> Option<Camera> {
        if name == "main" {
            return Some(self.camera);
        }
        self.geometry
            .cameras
            .iter()
            .find(|c| c.name == name)
            .map(|c| c.camera)
    }

    /// What frame `frame` of a sequence sees: the camera (`base` without a camera path, else
    /// the path's at that frame) and its time, `frame / fps` seconds (the shimmer's).
    pub fn frame_view(&self, base: Camera, frame: i64) -> (Camera, f64) {
        let camera = if self.geometry.camera_path.is_empty() {
            base
        } else {
            self.camera_at_frame(frame)
        };
        (camera, frame as f64 / self.geometry.fps)
    }

    /// The camera at `frame` of the camera path: keyframes interpolated linearly, held
    /// before the first and after the last; the main camera when there is no path.
    pub fn camera_at_frame(&self, frame: i64) -> Camera {
        let keys = &self.geometry.camera_path;
        let Some(first) = keys.first() else {
            return self.camera;
        };
        let pose = |k: &CameraKey| {
            let mut c = self.camera;
            k.pose(&mut c);
            c
        };
        let i = keys.partition_point(|k| k.frame <= frame);
        if i == 0 {
            return pose(first);
        }
        let a = &keys[i - 1];
        let Some(b) = keys.get(i) else { return pose(a) };
        let t = (frame - a.frame) as f64 / (b.frame - a.frame) as f64;
        let lerp = |x: [f64; 3], y: [f64; 3]| [0, 1, 2].map(|j| x[j] + t * (y[j] - x[j]));
        Camera {
            position: lerp(a.position, b.position),
            look_at: lerp(a.look_at, b.look_at),
            up: lerp(a.up, b.up),
            fov_y_deg: a.fov_y_deg + t * (b.fov_y_deg - a.fov_y_deg),
            ..self.camera
        }
    }

    /// The altitudes light can reach in this scene.
    pub fn y_range(&self) -> (f64, f64) {
        let b = &self.settings.bounds;
        let (lo, hi) = match self.field.earth {
            Earth::Flat => (b.min[1], b.max[1]),
            earth @ Earth::Sphere { radius_m } => {
                // |x − c| is convex: largest at a corner, smallest at the box's point nearest
                // the centre.
                let corners = (0..8).map(|k| {
                    Vector3::new(
                        if k & 1 == 0 { b.min[0] } else { b.max[0] },
                        if k & 2 == 0 { b.min[1] } else { b.max[1] },
                        if k & 4 == 0 { b.min[2] } else { b.max[2] },
                    )
                });
                let hi = corners
                    .map(|c| earth.altitude(&c))
                    .fold(f64::NEG_INFINITY, f64::max);
                let centre = [0.0, -radius_m, 0.0];
                let nearest = Vector3::from_fn(|i, _| centre[i].clamp(b.min[i], b.max[i]));
                (earth.altitude(&nearest), hi)
            }
        };
        (
            if self.settings.ground {
                lo.max(0.0)
            } else {
                lo
            },
            hi,
        )
    }
}

/// The most samples per pixel a scene or a render may ask for.
pub const MAX_SPP: u32 = 256;

/// A built-in geometry a scene may ask for in `[render] builtin`, generated in code by the
/// renderer (`mirage_render::demo`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Builtin {
    /// A desert road with cars, posts, bushes and hills.
    Road,
    /// Ships, buoys and an island over a flat sea.
    Sea,
    /// The thesis's flat backdrop of polygons (Fig. 6.6).
    Flat,
    /// A ship beyond the round Earth's horizon.
    HullDown,
    /// A far ship under the setting sun.
    Sunset,
}

impl Builtin {
    /// Every built-in geometry by its name in `[render] builtin`.
    pub const NAMES: [(&'static str, Builtin); 5] = [
        ("road", Builtin::Road),
        ("sea", Builtin::Sea),
        ("flat", Builtin::Flat),
        ("hull-down", Builtin::HullDown),
        ("sunset", Builtin::Sunset),
    ];
}
