//! The TOML scene format: camera, atmosphere, point pairs, world, integrator and solver.
//!
//! Parsing happens in two stages, as ripgrep does with flags: `serde` reads the text into raw
//! structs that keep every value's byte span, then validation turns them into a [`Scene`] and
//! reports any problem as a [`SceneError`] naming the file, line, column and field. See
//! README.md for an annotated example of every key.

use crate::camera::Camera;
use crate::field::{Apm, Bump, IndexField, Layered, Model, Pressure, Profile};
use crate::pairs::PointPair;
use crate::path::{Bounds, Integrator, TraceSettings};
use crate::solver::{Cost, Method, Problem, SolveError, SolveOptions, solve};
use nalgebra::Vector3;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::ops::Range;
use std::path::Path;
use toml::Spanned;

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
    /// Indices of the parameters the solver may change.
    pub free: Vec<usize>,
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
    /// What the renderer draws.
    pub geometry: Geometry,
    /// The text the scene was parsed from, so that saving keeps its comments and layout.
    pub source: String,
}

/// The renderer's part of a scene; the core validates it but loads nothing.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Geometry {
    /// A built-in scene's generated geometry (`[render] builtin`).
    pub builtin: Option<String>,
    pub meshes: Vec<MeshRef>,
    /// Further cameras, selectable by name.
    pub cameras: Vec<NamedCamera>,
    /// Camera keyframes for frame sequences, in frame order.
    pub camera_path: Vec<CameraKey>,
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
    pub fov_y_deg: f64,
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

    /// The scene as TOML with its current parameters (as `[atmosphere.params]`) and pairs
    /// (as `[[pairs]]`); everything else, comments included, is kept as it was written.
    pub fn to_toml(&self) -> String {
        use toml_edit::{ArrayOfTables, DocumentMut, Item, Table, value};
        let mut doc: DocumentMut = self.source.parse().unwrap_or_default();
        let mut params = Table::new();
        for (name, v) in self.param_names().iter().zip(&self.params) {
            params.insert(name, value(*v));
        }
        if let Some(atm) = doc.get_mut("atmosphere").and_then(Item::as_table_mut) {
            atm.insert("params", Item::Table(params));
        }
        let mut pairs = ArrayOfTables::new();
        for p in &self.pairs {
            let mut t = Table::new();
            if let Some(n) = &p.name {
                t.insert("name", value(n.as_str()));
            }
            let arr = |x: [f64; 3]| value(toml_edit::Array::from_iter(x));
            t.insert("source", arr(p.pair.source));
            t.insert("destination", arr(p.pair.destination));
            pairs.push(t);
        }
        doc.insert("pairs", Item::ArrayOfTables(pairs));
        doc.to_string()
    }

    /// This scene with its parameters solved from its own as the start.
    pub fn solved(mut self) -> Result<Scene, SolveError> {
        self.params = solve(self.problem(), &self.params, &self.solver)?
            .state
            .params;
        Ok(self)
    }

    /// The solver's problem for this scene.
    pub fn problem(&self) -> Problem {
        Problem {
            field: self.field.clone(),
            camera: self.camera.position(),
            pairs: self.pairs.iter().map(|p| p.pair).collect(),
            settings: self.settings,
            free: self.free.clone(),
            lower: self.lower.clone(),
            upper: self.upper.clone(),
            scale: self.field.param_specs().iter().map(|s| s.scale).collect(),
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
            self.params[i] = v;
        }
        let (lo, hi) = self.y_range();
        self.field
            .validate(&self.params, lo, hi)
            .map_err(|e| err(e.param.as_deref().unwrap_or("params"), e.message))
    }

    /// The altitudes light can reach in this scene.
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

    /// The camera at `frame` of the camera path: keyframes interpolated linearly, held
    /// before the first and after the last; the main camera when there is no path.
    pub fn camera_at_frame(&self, frame: i64) -> Camera {
        let keys = &self.geometry.camera_path;
        let Some(first) = keys.first() else {
            return self.camera;
        };
        let pose = |k: &CameraKey| Camera {
            position: k.position,
            look_at: k.look_at,
            fov_y_deg: k.fov_y_deg,
            ..self.camera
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
            fov_y_deg: a.fov_y_deg + t * (b.fov_y_deg - a.fov_y_deg),
            ..self.camera
        }
    }

    pub fn y_range(&self) -> (f64, f64) {
        let b = &self.settings.bounds;
        (
            if self.settings.ground {
                0.0_f64.max(b.min[1])
            } else {
                b.min[1]
            },
            b.max[1],
        )
    }
}

/// The key a TOML error points at: the spanned text when it is a key, else the key of the
/// line the error is on, else the enclosing table.
fn key_at(text: &str, span: Range<usize>) -> String {
    let is_key =
        |k: &str| !k.is_empty() && k.chars().all(|c| c.is_alphanumeric() || "_-.".contains(c));
    let spanned = text.get(span.clone()).unwrap_or("").trim();
    if is_key(spanned) {
        return spanned.to_string();
    }
    let start = text[..span.start.min(text.len())]
        .rfind('\n')
        .map_or(0, |i| i + 1);
    let line = text[start..].lines().next().unwrap_or("");
    match line.split_once('=') {
        Some((k, _)) if is_key(k.trim()) => k.trim().to_string(),
        _ => text[..start]
            .lines()
            .rev()
            .find(|l| l.trim_start().starts_with('['))
            .map_or("scene".into(), |l| l.trim().to_string()),
    }
}

/// Names of the built-in geometries a scene may ask for in `[render] builtin`.
pub const BUILTIN_GEOMETRY: &[&str] = &["road", "sea", "flat"];

type S<T> = Spanned<T>;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScene {
    camera: S<RawCamera>,
    atmosphere: S<RawAtmosphere>,
    #[serde(default)]
    pairs: Vec<S<RawPair>>,
    world: Option<RawWorld>,
    integrator: Option<RawIntegrator>,
    solver: Option<RawSolver>,
    render: Option<RawRender>,
    #[serde(default)]
    meshes: Vec<S<RawMesh>>,
    #[serde(default)]
    cameras: Vec<S<RawCamera>>,
    #[serde(default)]
    camera_path: Vec<S<RawCameraKey>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRender {
    builtin: Option<S<String>>,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum RawScale {
    Uniform(f64),
    Axes([f64; 3]),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMesh {
    path: S<String>,
    translate: Option<S<[f64; 3]>>,
    rotate_y_deg: Option<S<f64>>,
    scale: Option<S<RawScale>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCameraKey {
    frame: S<i64>,
    position: S<[f64; 3]>,
    look_at: S<[f64; 3]>,
    fov_y_deg: Option<S<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCamera {
    /// Only in `[[cameras]]`; the `[camera]` table is `main`.
    name: Option<S<String>>,
    position: S<[f64; 3]>,
    look_at: S<[f64; 3]>,
    up: Option<S<[f64; 3]>>,
    fov_y_deg: S<f64>,
    width: Option<S<i64>>,
    height: Option<S<i64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAtmosphere {
    model: S<String>,
    params: Option<BTreeMap<String, S<f64>>>,
    profile: Option<S<String>>,
    pressure: Option<S<String>>,
    layers: Option<S<Vec<S<RawLayer>>>>,
    #[serde(default)]
    bumps: Vec<S<RawBump>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLayer {
    base_m: S<f64>,
    n: S<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBump {
    center: S<[f64; 3]>,
    radius_m: S<f64>,
    amplitude: S<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPair {
    name: Option<String>,
    source: S<[f64; 3]>,
    destination: S<[f64; 3]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawWorld {
    ground: Option<bool>,
    bounds_min: Option<S<[f64; 3]>>,
    bounds_max: Option<S<[f64; 3]>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawIntegrator {
    method: Option<S<String>>,
    tolerance: Option<S<f64>>,
    step_m: Option<S<f64>>,
    max_step_m: Option<S<f64>>,
    max_steps: Option<S<i64>>,
    s_max_m: Option<S<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSolver {
    method: Option<S<String>>,
    cost: Option<S<String>>,
    free: Option<S<Vec<String>>>,
    converge_m: Option<S<f64>>,
    tolerance_m: Option<S<f64>>,
    max_iterations: Option<S<i64>>,
    max_evaluations: Option<S<i64>>,
    time_limit_ms: Option<S<f64>>,
    starts: Option<S<i64>>,
    bounds: Option<BTreeMap<String, S<[f64; 2]>>>,
}

struct Ctx<'a> {
    file: &'a str,
    text: &'a str,
}

impl Ctx<'_> {
    fn err(&self, span: Range<usize>, field: &str, message: String) -> SceneError {
        let at = span.start.min(self.text.len());
        let before = &self.text[..at];
        let line = before.matches('\n').count() + 1;
        let column = at - before.rfind('\n').map_or(0, |i| i + 1) + 1;
        SceneError {
            file: self.file.to_string(),
            line,
            column,
            field: field.to_string(),
            message,
        }
    }

    fn finite(&self, v: &S<f64>, field: &str) -> Result<f64, SceneError> {
        let x = *v.get_ref();
        if x.is_finite() {
            Ok(x)
        } else {
            Err(self.err(v.span(), field, format!("{x} is not a finite number")))
        }
    }

    fn positive(&self, v: &S<f64>, field: &str) -> Result<f64, SceneError> {
        let x = self.finite(v, field)?;
        if x > 0.0 {
            Ok(x)
        } else {
            Err(self.err(v.span(), field, format!("must be positive, got {x}")))
        }
    }

    fn point(&self, v: &S<[f64; 3]>, field: &str) -> Result<Vector3<f64>, SceneError> {
        let p = v.get_ref();
        if p.iter().all(|c| c.is_finite()) {
            Ok(Vector3::from(*p))
        } else {
            Err(self.err(
                v.span(),
                field,
                format!("{p:?} has a component that is not finite"),
            ))
        }
    }

    fn count(&self, v: &S<i64>, field: &str, max: i64) -> Result<i64, SceneError> {
        let x = *v.get_ref();
        if (1..=max).contains(&x) {
            Ok(x)
        } else {
            Err(self.err(v.span(), field, format!("must be in 1..={max}, got {x}")))
        }
    }

    fn choice<'s>(
        &self,
        v: &S<String>,
        field: &str,
        options: &[&'s str],
    ) -> Result<&'s str, SceneError> {
        options
            .iter()
            .find(|o| **o == v.get_ref())
            .copied()
            .ok_or_else(|| {
                self.err(
                    v.span(),
                    field,
                    format!("`{}` is not one of {}", v.get_ref(), options.join(", ")),
                )
            })
    }

    fn build(&self, raw: RawScene, base_dir: &Path) -> Result<Scene, SceneError> {
        let no_world = RawWorld {
            ground: None,
            bounds_min: None,
            bounds_max: None,
        };
        let world = raw.world.as_ref().unwrap_or(&no_world);
        let defaults = TraceSettings::default();
        let ground = world.ground.unwrap_or(true);
        let bmin = match &world.bounds_min {
            Some(v) => self.point(v, "world.bounds_min")?,
            None => Vector3::from(defaults.bounds.min),
        };
        let bmax = match &world.bounds_max {
            Some(v) => self.point(v, "world.bounds_max")?,
            None => Vector3::from(defaults.bounds.max),
        };
        if let Some(axis) = (0..3).find(|&i| bmin[i] >= bmax[i]) {
            let span = world
                .bounds_max
                .as_ref()
                .or(world.bounds_min.as_ref())
                .map_or(0..0, |s| s.span());
            return Err(self.err(
                span,
                "world.bounds_max",
                format!(
                    "bounds are inverted or empty on axis {axis}: min {} ≥ max {}",
                    bmin[axis], bmax[axis]
                ),
            ));
        }
        let bounds = Bounds {
            min: bmin.into(),
            max: bmax.into(),
        };
        let inside = |p: &Vector3<f64>| bounds.contains(p) && (!ground || p.y >= 0.0);

        if let Some(n) = &raw.camera.get_ref().name {
            return Err(self.err(
                n.span(),
                "camera.name",
                "the [camera] table is always called `main`; name only [[cameras]]".into(),
            ));
        }
        let camera = self.camera(
            raw.camera.get_ref(),
            raw.camera.span(),
            "camera",
            None,
            &inside,
        )?;
        let geometry = self.geometry(&raw, &camera, base_dir, &inside)?;
        let integrator = self.integrator(raw.integrator.as_ref(), defaults)?;
        let settings = TraceSettings {
            ground,
            bounds,
            ..integrator
        };

        let (fwd, _, _) = camera.basis();
        let mut pairs = Vec::new();
        for (i, p) in raw.pairs.iter().enumerate() {
            let rp = p.get_ref();
            let mut points = [Vector3::zeros(); 2];
            for (k, (v, what)) in [(&rp.source, "source"), (&rp.destination, "destination")]
                .into_iter()
                .enumerate()
            {
                let field = format!("pairs[{i}].{what}");
                let x = self.point(v, &field)?;
                if (x - camera.position()).dot(&fwd) <= 0.0 {
                    return Err(self.err(
                        v.span(),
                        &field,
                        format!("{x:?} is behind the camera (or in its plane)")
                            .replace("[[", "[")
                            .replace("]]", "]"),
                    ));
                }
                if !inside(&x) {
                    return Err(self.err(
                        v.span(),
                        &field,
                        "lies outside the world bounds or below the ground".into(),
                    ));
                }
                points[k] = x;
            }
            pairs.push(NamedPair {
                name: rp.name.clone(),
                pair: PointPair {
                    source: points[0].into(),
                    destination: points[1].into(),
                },
            });
        }

        let atm = raw.atmosphere.get_ref();
        let field = self.field(atm, base_dir)?;
        let specs = field.param_specs();
        let names: Vec<&str> = specs.iter().map(|s| s.name.as_str()).collect();
        let mut params: Vec<f64> = specs.iter().map(|s| s.default).collect();
        let mut lower: Vec<f64> = specs.iter().map(|s| s.lower).collect();
        let mut upper: Vec<f64> = specs.iter().map(|s| s.upper).collect();
        let unknown = |span: Range<usize>, key: &str, at: &str| {
            self.err(
                span,
                &format!("{at}.{key}"),
                format!(
                    "unknown parameter for model `{}`; known: {}",
                    field.model.name(),
                    names.join(", ")
                ),
            )
        };

        let solver_raw = raw.solver.as_ref();
        let mut solver = SolveOptions::default();
        let mut free: Vec<usize> = (0..specs.len()).collect();
        if let Some(s) = solver_raw {
            if let Some(m) = &s.method {
                solver.method = match self.choice(m, "solver.method", &["lm", "bobyqa"])? {
                    "lm" => Method::Lm,
                    _ => Method::Bobyqa,
                };
            }
            if let Some(c) = &s.cost {
                solver.cost = match self.choice(c, "solver.cost", &["least_squares", "thesis"])? {
                    "least_squares" => Cost::LeastSquares,
                    _ => Cost::Thesis,
                };
            }
            if let Some(v) = &s.converge_m {
                solver.converge_m = self.positive(v, "solver.converge_m")?;
            }
            if let Some(v) = &s.tolerance_m {
                solver.tolerance_m = self.positive(v, "solver.tolerance_m")?;
            }
            if let Some(v) = &s.max_iterations {
                solver.max_iterations = self.count(v, "solver.max_iterations", 1_000_000)? as usize;
            }
            if let Some(v) = &s.max_evaluations {
                solver.max_evaluations =
                    self.count(v, "solver.max_evaluations", 100_000_000)? as usize;
            }
            if let Some(v) = &s.time_limit_ms {
                solver.time_limit_ms = self.positive(v, "solver.time_limit_ms")?;
            }
            if let Some(v) = &s.starts {
                solver.starts = self.count(v, "solver.starts", 100_000)? as usize;
            }
            if let Some(f) = &s.free {
                free.clear();
                for name in f.get_ref() {
                    let i = names
                        .iter()
                        .position(|n| n == name)
                        .ok_or_else(|| unknown(f.span(), name, "solver.free"))?;
                    if !free.contains(&i) {
                        free.push(i);
                    }
                }
                free.sort_unstable();
            }
            for (name, b) in s.bounds.iter().flatten() {
                let i = names
                    .iter()
                    .position(|n| n == name)
                    .ok_or_else(|| unknown(b.span(), name, "solver.bounds"))?;
                let [lo, hi] = *b.get_ref();
                if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                    return Err(self.err(
                        b.span(),
                        &format!("solver.bounds.{name}"),
                        format!("bounds [{lo}, {hi}] must be finite with lower < upper"),
                    ));
                }
                (lower[i], upper[i]) = (lo, hi);
            }
        }
        if free.len() > crate::real::MAX_FREE {
            let span = solver_raw
                .and_then(|s| s.free.as_ref())
                .map_or(raw.atmosphere.span(), |f| f.span());
            return Err(self.err(
                span,
                "solver.free",
                format!(
                    "{} parameters are free; list at most {} in `solver.free`",
                    free.len(),
                    crate::real::MAX_FREE
                ),
            ));
        }

        for (name, v) in atm.params.iter().flatten() {
            let i = names
                .iter()
                .position(|n| n == name)
                .ok_or_else(|| unknown(v.span(), name, "atmosphere.params"))?;
            let field_name = format!("atmosphere.params.{name}");
            params[i] = self.finite(v, &field_name)?;
            if free.contains(&i) && !(lower[i]..=upper[i]).contains(&params[i]) {
                return Err(self.err(
                    v.span(),
                    &field_name,
                    format!(
                        "{} is outside the solver bounds [{}, {}] (widen them in [solver.bounds])",
                        params[i], lower[i], upper[i]
                    ),
                ));
            }
        }
        let y_lo = if ground { 0.0_f64.max(bmin.y) } else { bmin.y };
        field.validate(&params, y_lo, bmax.y).map_err(|e| {
            let span = e
                .param
                .as_ref()
                .and_then(|p| atm.params.as_ref()?.get(p))
                .map_or(atm.model.span(), |v| v.span());
            self.err(
                span,
                &format!("atmosphere.params.{}", e.param.as_deref().unwrap_or("")),
                e.message,
            )
        })?;

        Ok(Scene {
            camera,
            field,
            params,
            pairs,
            settings,
            solver,
            free,
            lower,
            upper,
            geometry,
            source: String::new(),
        })
    }

    /// A camera table at `at` (`camera`, `cameras[i]`); `size` is the main camera's, which
    /// named cameras inherit unless they give their own.
    fn camera(
        &self,
        c: &RawCamera,
        span: Range<usize>,
        at: &str,
        size: Option<(u32, u32)>,
        inside: &dyn Fn(&Vector3<f64>) -> bool,
    ) -> Result<Camera, SceneError> {
        let f = |k: &str| format!("{at}.{k}");
        let position = self.point(&c.position, &f("position"))?;
        let look_at = self.point(&c.look_at, &f("look_at"))?;
        if (look_at - position).norm() == 0.0 {
            return Err(self.err(
                c.look_at.span(),
                &f("look_at"),
                format!("equals {at}.position, so there is no view direction"),
            ));
        }
        let up = match &c.up {
            Some(u) => self.point(u, &f("up"))?,
            None => Vector3::y(),
        };
        let fwd = (look_at - position).normalize();
        if up.norm() == 0.0 || fwd.cross(&up.normalize()).norm() < 1e-9 {
            let span = c.up.as_ref().map_or(c.look_at.span(), |u| u.span());
            return Err(self.err(
                span,
                &f("up"),
                "is zero or parallel to the view direction".into(),
            ));
        }
        let fov = self.fov(&c.fov_y_deg, &f("fov_y_deg"))?;
        let dim =
            |v: &Option<S<i64>>, k: &str, inherited: Option<u32>| -> Result<u32, SceneError> {
                match (v, inherited) {
                    (Some(v), _) => Ok(self.count(v, &f(k), 16_384)? as u32),
                    (None, Some(x)) => Ok(x),
                    (None, None) => {
                        Err(self.err(span.clone(), &f(k), "missing (image size in pixels)".into()))
                    }
                }
            };
        let width = dim(&c.width, "width", size.map(|s| s.0))?;
        let height = dim(&c.height, "height", size.map(|s| s.1))?;
        if !inside(&position) {
            return Err(self.err(
                c.position.span(),
                &f("position"),
                "lies outside the world bounds or below the ground".into(),
            ));
        }
        Ok(Camera {
            position: position.into(),
            look_at: look_at.into(),
            up: up.into(),
            fov_y_deg: fov,
            width,
            height,
        })
    }

    fn fov(&self, v: &S<f64>, field: &str) -> Result<f64, SceneError> {
        let fov = self.finite(v, field)?;
        if fov > 0.0 && fov < 180.0 {
            Ok(fov)
        } else {
            Err(self.err(
                v.span(),
                field,
                format!("must be inside (0, 180) degrees, got {fov}"),
            ))
        }
    }

    fn geometry(
        &self,
        raw: &RawScene,
        main: &Camera,
        base_dir: &Path,
        inside: &dyn Fn(&Vector3<f64>) -> bool,
    ) -> Result<Geometry, SceneError> {
        let builtin = match raw.render.as_ref().and_then(|r| r.builtin.as_ref()) {
            Some(b) => Some(
                self.choice(b, "render.builtin", crate::scene::BUILTIN_GEOMETRY)?
                    .to_string(),
            ),
            None => None,
        };
        let mut meshes = Vec::new();
        for (i, m) in raw.meshes.iter().enumerate() {
            let rm = m.get_ref();
            let at = |k: &str| format!("meshes[{i}].{k}");
            let translate = match &rm.translate {
                Some(t) => self.point(t, &at("translate"))?.into(),
                None => [0.0; 3],
            };
            let rotate_y_deg = match &rm.rotate_y_deg {
                Some(r) => self.finite(r, &at("rotate_y_deg"))?,
                None => 0.0,
            };
            let scale = match &rm.scale {
                None => [1.0; 3],
                Some(sc) => {
                    let v = match sc.get_ref() {
                        RawScale::Uniform(x) => [*x; 3],
                        RawScale::Axes(a) => *a,
                    };
                    if !v.iter().all(|x| x.is_finite() && *x > 0.0) {
                        return Err(self.err(
                            sc.span(),
                            &at("scale"),
                            format!("{v:?} must be finite and positive"),
                        ));
                    }
                    v
                }
            };
            let loc = self.err(rm.path.span(), &at("path"), String::new());
            meshes.push(MeshRef {
                path: base_dir.join(rm.path.get_ref()),
                translate,
                rotate_y_deg,
                scale,
                origin: format!("{}:{}:{}: `{}`", loc.file, loc.line, loc.column, loc.field),
            });
        }
        let mut cameras: Vec<NamedCamera> = Vec::new();
        for (i, c) in raw.cameras.iter().enumerate() {
            let rc = c.get_ref();
            let at = format!("cameras[{i}]");
            let Some(name_s) = &rc.name else {
                return Err(self.err(
                    c.span(),
                    &format!("{at}.name"),
                    "missing: every extra camera needs a name".into(),
                ));
            };
            let name = name_s.get_ref().clone();
            if name == "main" || cameras.iter().any(|k| k.name == name) {
                return Err(self.err(
                    name_s.span(),
                    &format!("{at}.name"),
                    format!("`{name}` is taken (`main` is the [camera] table)"),
                ));
            }
            let camera = self.camera(rc, c.span(), &at, Some((main.width, main.height)), inside)?;
            cameras.push(NamedCamera { name, camera });
        }
        let mut camera_path: Vec<CameraKey> = Vec::new();
        for (i, k) in raw.camera_path.iter().enumerate() {
            let rk = k.get_ref();
            let at = |f: &str| format!("camera_path[{i}].{f}");
            let frame = *rk.frame.get_ref();
            if let Some(prev) = camera_path.last()
                && frame <= prev.frame
            {
                return Err(self.err(
                    rk.frame.span(),
                    &at("frame"),
                    format!(
                        "keyframes must have increasing frames; {frame} follows {}",
                        prev.frame
                    ),
                ));
            }
            let position = self.point(&rk.position, &at("position"))?;
            let look_at = self.point(&rk.look_at, &at("look_at"))?;
            if (look_at - position).norm() == 0.0 {
                return Err(self.err(
                    rk.look_at.span(),
                    &at("look_at"),
                    "equals the position".into(),
                ));
            }
            if !inside(&position) {
                return Err(self.err(
                    rk.position.span(),
                    &at("position"),
                    "lies outside the world bounds or below the ground".into(),
                ));
            }
            let fov_y_deg = match &rk.fov_y_deg {
                Some(v) => self.fov(v, &at("fov_y_deg"))?,
                None => main.fov_y_deg,
            };
            camera_path.push(CameraKey {
                frame,
                position: position.into(),
                look_at: look_at.into(),
                fov_y_deg,
            });
        }
        Ok(Geometry {
            builtin,
            meshes,
            cameras,
            camera_path,
        })
    }

    fn integrator(
        &self,
        raw: Option<&RawIntegrator>,
        defaults: TraceSettings,
    ) -> Result<TraceSettings, SceneError> {
        let Some(r) = raw else { return Ok(defaults) };
        let Integrator::DormandPrince {
            tolerance,
            max_step_m,
            max_steps,
        } = Integrator::default()
        else {
            unreachable!("the default integrator is Dormand–Prince")
        };
        let opt = |v: &Option<S<f64>>, name: &str, default: f64| {
            v.as_ref().map_or(Ok(default), |v| self.positive(v, name))
        };
        let max_steps = r.max_steps.as_ref().map_or(Ok(max_steps as i64), |v| {
            self.count(v, "integrator.max_steps", 100_000_000)
        })? as usize;
        let method = r.method.as_ref().map_or(Ok("dormand_prince"), |m| {
            self.choice(m, "integrator.method", &["dormand_prince", "rk4"])
        })?;
        let integrator = if method == "rk4" {
            Integrator::Rk4 {
                step_m: opt(&r.step_m, "integrator.step_m", 1.0)?,
                max_steps,
            }
        } else {
            let tolerance = opt(&r.tolerance, "integrator.tolerance", tolerance)?;
            // Below 1e-14 a double cannot hold the error it asks for, so steps shrink to
            // nothing and every ray crawls to its step limit.
            if let Some(v) = &r.tolerance
                && !(1e-14..=1e-2).contains(&tolerance)
            {
                return Err(self.err(
                    v.span(),
                    "integrator.tolerance",
                    format!("{tolerance:e} is outside [1e-14, 1e-2]"),
                ));
            }
            Integrator::DormandPrince {
                tolerance,
                max_step_m: opt(&r.max_step_m, "integrator.max_step_m", max_step_m)?,
                max_steps,
            }
        };
        Ok(TraceSettings {
            integrator,
            s_max_m: opt(&r.s_max_m, "integrator.s_max_m", defaults.s_max_m)?,
            ..defaults
        })
    }

    fn field(&self, atm: &RawAtmosphere, base_dir: &Path) -> Result<IndexField, SceneError> {
        let name = self.choice(
            &atm.model,
            "atmosphere.model",
            &["logistic", "apm", "profile", "layered", "gradient"],
        )?;
        let misplaced = |present: bool, key: &str, span: Range<usize>| {
            if present {
                Err(self.err(
                    span,
                    &format!("atmosphere.{key}"),
                    format!("does not apply to model `{name}`"),
                ))
            } else {
                Ok(())
            }
        };
        misplaced(
            atm.profile.is_some() && name != "profile",
            "profile",
            atm.profile.as_ref().map_or(0..0, |p| p.span()),
        )?;
        misplaced(
            atm.pressure.is_some() && name != "apm",
            "pressure",
            atm.pressure.as_ref().map_or(0..0, |p| p.span()),
        )?;
        misplaced(
            atm.layers.is_some() && name != "layered",
            "layers",
            atm.layers.as_ref().map_or(0..0, |p| p.span()),
        )?;
        let model = match name {
            "logistic" => Model::Logistic,
            "gradient" => Model::Gradient,
            "apm" => {
                let pressure = match &atm.pressure {
                    Some(p)
                        if self.choice(
                            p,
                            "atmosphere.pressure",
                            &["hydrostatic", "constant"],
                        )? == "constant" =>
                    {
                        Pressure::Constant
                    }
                    _ => Pressure::Hydrostatic,
                };
                Model::Apm(Apm { pressure })
            }
            "profile" => {
                let file = atm.profile.as_ref().ok_or_else(|| {
                    self.err(
                        atm.model.span(),
                        "atmosphere.profile",
                        "model `profile` needs `profile = \"FILE.csv\"`".into(),
                    )
                })?;
                let path = base_dir.join(file.get_ref());
                let profile = Profile::load(&path).map_err(|e| SceneError {
                    file: e.file,
                    line: e.line as usize,
                    column: 0,
                    field: e.field,
                    message: e.message,
                })?;
                Model::Profile(profile)
            }
            _ => {
                let layers = atm.layers.as_ref().ok_or_else(|| {
                    self.err(
                        atm.model.span(),
                        "atmosphere.layers",
                        "model `layered` needs `[[atmosphere.layers]]` with base_m and n".into(),
                    )
                })?;
                let mut values = Vec::new();
                for (i, l) in layers.get_ref().iter().enumerate() {
                    let l = l.get_ref();
                    values.push((
                        self.finite(&l.base_m, &format!("atmosphere.layers[{i}].base_m"))?,
                        self.positive(&l.n, &format!("atmosphere.layers[{i}].n"))?,
                    ));
                }
                Model::Layered(
                    Layered::new(&values)
                        .map_err(|m| self.err(layers.span(), "atmosphere.layers", m))?,
                )
            }
        };
        let mut field = IndexField::new(model);
        for (i, b) in atm.bumps.iter().enumerate() {
            let rb = b.get_ref();
            let at = |k: &str| format!("atmosphere.bumps[{i}].{k}");
            let amplitude = self.finite(&rb.amplitude, &at("amplitude"))?;
            let bound = Bump::AMPLITUDE_BOUND;
            if amplitude.abs() > bound {
                return Err(self.err(
                    rb.amplitude.span(),
                    &at("amplitude"),
                    format!("{amplitude:e} is outside [−{bound}, {bound}] (Δn of air)"),
                ));
            }
            field.bumps.push(Bump {
                center: self.point(&rb.center, &at("center"))?,
                radius_m: self.positive(&rb.radius_m, &at("radius_m"))?,
                amplitude,
            });
        }
        Ok(field)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn saved_scenes_parse_back_with_their_pairs_and_params_and_keep_comments() {
        let text = include_str!("../../../examples/demo-road.toml");
        let mut scene = Scene::parse(text, "demo-road.toml", Path::new(".")).unwrap();
        scene.params[7] = 4.2e-5;
        scene.pairs.pop();
        scene.pairs[0].pair.destination = [0.5, 0.2, 310.0];
        let saved = scene.to_toml();
        assert!(
            saved.contains("# Built-in demo: a hot desert road"),
            "comments survive"
        );
        let back = Scene::parse(&saved, "saved.toml", Path::new(".")).unwrap();
        assert_eq!(back.params, scene.params);
        assert_eq!(back.pairs, scene.pairs);
        assert_eq!(back.geometry, scene.geometry);
        assert_eq!(back.camera, scene.camera);
    }
}
