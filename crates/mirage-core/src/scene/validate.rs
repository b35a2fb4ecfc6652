//! Turning a raw scene into a [`Scene`]: the checking helpers every part uses, `build`, and
//! the checks of the world, `[integrator]`, pairs, `[solver]` and the parameters.

use super::plate::Proxy;
use super::raw::{RawAtmosphere, RawIntegrator, RawPair, RawScene, RawSolver, RawWorld, S};
use super::{Candidate, Motion, NamedPair, Scene, SceneError};
use crate::camera::Camera;
use crate::earth::{EARTH_RADIUS_M, Earth, RADIUS_RANGE_M};
use crate::field::{IndexField, ParamSpec};
use crate::keys::Track;
use crate::pairs::PointPair;
use crate::path::{Bounds, Integrator, TraceSettings};
use crate::physical::ReferenceAir;
use crate::solver::{Cost, Method, SolveOptions, TOLERANCE_PX};
use nalgebra::Vector3;
use std::ops::Range;
use std::path::Path;

/// The file being validated, for locating errors in it.
pub(super) struct Ctx<'a> {
    pub(super) file: &'a str,
    pub(super) text: &'a str,
}

/// The field's parameters, for finding the ones a scene file names.
pub(super) struct ModelParams {
    /// The model's name, for errors.
    model: &'static str,
    specs: Vec<ParamSpec>,
}

/// What `[solver]` says about the parameters.
struct Limits {
    /// Indices of the parameters the solver may change, sorted.
    free: Vec<usize>,
    lower: Vec<f64>,
    upper: Vec<f64>,
}

impl Ctx<'_> {
    pub(super) fn err(&self, span: Range<usize>, field: &str, message: String) -> SceneError {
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

    pub(super) fn finite(&self, v: &S<f64>, field: &str) -> Result<f64, SceneError> {
        let x = *v.get_ref();
        if x.is_finite() {
            Ok(x)
        } else {
            Err(self.err(v.span(), field, format!("{x} is not a finite number")))
        }
    }

    /// A finite number in `[lo, hi]`; outside, the error `why(x)` gives.
    pub(super) fn bounded(
        &self,
        v: &S<f64>,
        field: &str,
        (lo, hi): (f64, f64),
        why: impl FnOnce(f64) -> String,
    ) -> Result<f64, SceneError> {
        let x = self.finite(v, field)?;
        if (lo..=hi).contains(&x) {
            Ok(x)
        } else {
            Err(self.err(v.span(), field, why(x)))
        }
    }

    pub(super) fn positive(&self, v: &S<f64>, field: &str) -> Result<f64, SceneError> {
        let x = self.finite(v, field)?;
        if x > 0.0 {
            Ok(x)
        } else {
            Err(self.err(v.span(), field, format!("must be positive, got {x}")))
        }
    }

    pub(super) fn point(&self, v: &S<[f64; 3]>, field: &str) -> Result<Vector3<f64>, SceneError> {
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

    pub(super) fn count(&self, v: &S<i64>, field: &str, max: i64) -> Result<i64, SceneError> {
        let x = *v.get_ref();
        if (1..=max).contains(&x) {
            Ok(x)
        } else {
            Err(self.err(v.span(), field, format!("must be in 1..={max}, got {x}")))
        }
    }

    pub(super) fn choice<'s>(
        &self,
        v: &S<String>,
        field: &str,
        options: &[&'s str],
    ) -> Result<&'s str, SceneError> {
        self.pick(v, field, options, |o| o).copied()
    }

    /// The entry of `options` whose `name` is `v`, else an error listing the names.
    pub(super) fn pick<'o, T>(
        &self,
        v: &S<String>,
        field: &str,
        options: &'o [T],
        name: impl Fn(&T) -> &str,
    ) -> Result<&'o T, SceneError> {
        options
            .iter()
            .find(|o| name(o) == v.get_ref())
            .ok_or_else(|| {
                let names: Vec<&str> = options.iter().map(&name).collect();
                self.err(
                    v.span(),
                    field,
                    format!("`{}` is not one of {}", v.get_ref(), names.join(", ")),
                )
            })
    }

    /// The checks run in this order and the first failure is the error, so keep it.
    pub(super) fn build(&self, raw: RawScene, base_dir: &Path) -> Result<Scene, SceneError> {
        let world = self.world(raw.world.as_ref())?;
        let earth = self.earth(raw.world.as_ref())?;
        let inside = |p: &Vector3<f64>| {
            world.bounds.contains(p) && (!world.ground || earth.altitude(p) >= 0.0)
        };
        let track = self.camera_track(&raw, base_dir)?;
        let (camera, plate) =
            self.camera_and_plate(&raw, base_dir, &earth, &world, track.as_deref(), &inside)?;
        let geometry = self.geometry(&raw, &camera, track, base_dir, &inside)?;
        let settings = self.integrator(raw.integrator.as_ref(), world)?;
        let (pairs, pair_tracks) = self.pairs(
            &raw.pairs,
            &camera,
            (plate.as_ref(), &earth, world.ground),
            &inside,
        )?;
        let segments = self.segments(&raw.segments, &camera, &inside)?;
        let atm = raw.atmosphere.get_ref();
        let mut fields = self.fields(atm, base_dir)?;
        for field in &mut fields {
            field.earth = earth;
        }
        let solver = self.solver_options(raw.solver.as_ref())?;
        let air = self.reference_air(atm)?;
        let auto = fields.len() > 1;
        if auto {
            self.auto_takes_no_choices(atm, raw.solver.as_ref())?;
        }
        let owner = self.owner(atm, &fields)?;
        let mut candidates = Vec::new();
        let mut param_tracks = Vec::new();
        for (k, field) in fields.into_iter().enumerate() {
            let known = ModelParams {
                model: field.model.name(),
                specs: field.param_specs(),
            };
            let limits = self.limits(raw.solver.as_ref(), &known, raw.atmosphere.span())?;
            let params = if k == owner {
                param_tracks =
                    self.param_tracks(atm, &known, &limits.free, &limits.lower, &limits.upper)?;
                self.param_values(atm, &known, &limits)?
            } else {
                field.default_params()
            };
            candidates.push(Candidate {
                field,
                params,
                free: limits.free,
                lower: limits.lower,
                upper: limits.upper,
            });
        }
        let own = candidates[owner].clone();
        let scene = Scene {
            camera,
            field: own.field,
            params: own.params,
            pairs,
            settings,
            solver,
            air,
            free: own.free,
            lower: own.lower,
            upper: own.upper,
            geometry,
            plate,
            segments,
            motion: Motion {
                pairs: pair_tracks,
                params: param_tracks,
            },
            auto: if auto { candidates } else { Vec::new() },
            source: String::new(),
        };
        self.check_field(&scene, atm)?;
        self.check_reach(&scene, raw.integrator.as_ref())?;
        Ok(scene)
    }

    /// Refuses an integrator whose paths end (`max_steps` steps of at most `step_m` or
    /// `max_step_m`) before the farthest pair point: its light paths could never reach
    /// their sources, and a solve would blame the field.
    fn check_reach(&self, scene: &Scene, raw: Option<&RawIntegrator>) -> Result<(), SceneError> {
        let (step_m, max_steps, step_key) = match scene.settings.integrator {
            Integrator::Rk4 { step_m, max_steps } => (step_m, max_steps, "step_m"),
            Integrator::DormandPrince {
                max_step_m,
                max_steps,
                ..
            } => (max_step_m, max_steps, "max_step_m"),
        };
        let reach = step_m * max_steps as f64;
        let camera = scene.camera.position();
        let farthest = (scene.solved_pairs().iter())
            .flat_map(|p| [p.source(), p.destination()])
            .map(|x| (x - camera).norm())
            .fold(0.0, f64::max);
        if farthest <= reach {
            return Ok(());
        }
        let Some(r) = raw else { return Ok(()) };
        let (key, span) = match (&r.max_steps, r.step_m.as_ref().or(r.max_step_m.as_ref())) {
            (Some(v), _) => ("max_steps", v.span()),
            (None, Some(v)) => (step_key, v.span()),
            (None, None) => ("method", r.method.as_ref().map_or(0..0, |m| m.span())),
        };
        Err(self.err(
            span,
            &format!("integrator.{key}"),
            format!(
                "light paths end after {max_steps} steps of at most {step_m} m ({reach:.0} m), short of a pair point {farthest:.0} m from the camera: raise max_steps to at least {} or lengthen the steps",
                (farthest / step_m).ceil() as u64
            ),
        ))
    }

    /// `model = "auto"` chooses the model, so what only one model's parameters can say
    /// (which are free, their bounds and keys) is an error naming the key.
    fn auto_takes_no_choices(
        &self,
        atm: &RawAtmosphere,
        solver: Option<&RawSolver>,
    ) -> Result<(), SceneError> {
        let spans = [
            (
                "solver.free",
                solver.and_then(|s| s.free.as_ref()).map(|f| f.span()),
            ),
            (
                "solver.bounds",
                solver
                    .and_then(|s| s.bounds.as_ref())
                    .and_then(|b| b.values().next())
                    .map(|b| b.span()),
            ),
            ("atmosphere.keys", atm.keys.first().map(|k| k.span())),
        ];
        match spans.into_iter().find_map(|(k, s)| Some((k, s?))) {
            Some((key, span)) => Err(self.err(
                span,
                key,
                "does not apply to model `auto`, which chooses the model: name the model \
                 (`logistic` or `standard`) to free, bound or key its parameters"
                    .into(),
            )),
            None => Ok(()),
        }
    }

    /// Which of `fields` the file's `[atmosphere.params]` belong to: the first that knows
    /// every name given (the only one without `model = "auto"`).
    fn owner(&self, atm: &RawAtmosphere, fields: &[IndexField]) -> Result<usize, SceneError> {
        let given: Vec<(&String, &S<f64>)> = atm.params.iter().flatten().collect();
        let knows = |f: &IndexField, name: &str| f.param_specs().iter().any(|s| s.name == name);
        if fields.len() == 1 {
            return Ok(0);
        }
        if let Some(k) = fields
            .iter()
            .position(|f| given.iter().all(|(name, _)| knows(f, name)))
        {
            return Ok(k);
        }
        let models: Vec<String> = fields.iter().map(|f| f.model.label()).collect();
        let models = models.join("; ");
        let ((name, v), why) = match given
            .iter()
            .find(|(name, _)| !fields.iter().any(|f| knows(f, name)))
        {
            Some(unknown) => (
                unknown,
                format!("not a parameter of any model `auto` tries ({models})"),
            ),
            None => (
                &given[0],
                format!("no one model `auto` tries ({models}) has all of the parameters given"),
            ),
        };
        Err(self.err(v.span(), &format!("atmosphere.params.{name}"), why))
    }

    /// The default trace settings with `[world]`'s ground and bounds.
    fn world(&self, raw: Option<&RawWorld>) -> Result<TraceSettings, SceneError> {
        let defaults = TraceSettings::default();
        let bounds_min = raw.and_then(|w| w.bounds_min.as_ref());
        let bounds_max = raw.and_then(|w| w.bounds_max.as_ref());
        let bmin = match bounds_min {
            Some(v) => self.point(v, "world.bounds_min")?,
            None => Vector3::from(defaults.bounds.min),
        };
        let bmax = match bounds_max {
            Some(v) => self.point(v, "world.bounds_max")?,
            None => Vector3::from(defaults.bounds.max),
        };
        if let Some(axis) = (0..3).find(|&i| bmin[i] >= bmax[i]) {
            let span = bounds_max.or(bounds_min).map_or(0..0, |s| s.span());
            return Err(self.err(
                span,
                "world.bounds_max",
                format!(
                    "bounds are inverted or empty on axis {axis}: min {} ≥ max {}",
                    bmin[axis], bmax[axis]
                ),
            ));
        }
        Ok(TraceSettings {
            ground: raw.and_then(|w| w.ground).unwrap_or(true),
            bounds: Bounds {
                min: bmin.into(),
                max: bmax.into(),
            },
            ..defaults
        })
    }

    /// `[world] earth` and `earth_radius_m`: flat unless it says sphere.
    fn earth(&self, raw: Option<&RawWorld>) -> Result<Earth, SceneError> {
        let shape = match raw.and_then(|w| w.earth.as_ref()) {
            Some(e) => self.choice(e, "world.earth", &["flat", "sphere"])?,
            None => "flat",
        };
        let radius = raw.and_then(|w| w.earth_radius_m.as_ref());
        match (shape, radius) {
            ("flat", Some(r)) => Err(self.err(
                r.span(),
                "world.earth_radius_m",
                "applies to earth = \"sphere\" only".into(),
            )),
            ("flat", None) => Ok(Earth::Flat),
            (_, r) => {
                let radius_m = match r {
                    Some(r) => {
                        let v = self.positive(r, "world.earth_radius_m")?;
                        let (lo, hi) = RADIUS_RANGE_M;
                        if !(lo..=hi).contains(&v) {
                            return Err(self.err(
                                r.span(),
                                "world.earth_radius_m",
                                format!("{v} m is not a planet's radius ({lo:e}–{hi:e} m)"),
                            ));
                        }
                        v
                    }
                    None => EARTH_RADIUS_M,
                };
                Ok(Earth::Sphere { radius_m })
            }
        }
    }

    /// `base` with `[integrator]`'s method, step limits and path length.
    fn integrator(
        &self,
        raw: Option<&RawIntegrator>,
        base: TraceSettings,
    ) -> Result<TraceSettings, SceneError> {
        let Some(r) = raw else { return Ok(base) };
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
            s_max_m: opt(&r.s_max_m, "integrator.s_max_m", base.s_max_m)?,
            ..base
        })
    }

    /// `[[pairs]]`, each point in front of `camera` and inside the world; points given in
    /// pixels are placed through `plate`'s proxy.
    fn pairs(
        &self,
        raw: &[S<RawPair>],
        camera: &Camera,
        proxy: Proxy,
        inside: &dyn Fn(&Vector3<f64>) -> bool,
    ) -> Result<(Vec<NamedPair>, Vec<Track<6>>), SceneError> {
        let mut pairs = Vec::new();
        let mut tracks = Vec::new();
        for (i, p) in raw.iter().enumerate() {
            let rp = p.get_ref();
            let mut points = [Vector3::zeros(); 2];
            let mut pixels = [None; 2];
            for (k, (metres, px, what)) in [
                (&rp.source, &rp.source_px, "source"),
                (&rp.destination, &rp.destination_px, "destination"),
            ]
            .into_iter()
            .enumerate()
            {
                let field = format!("pairs[{i}].{what}");
                let (x, span) = match (metres, px) {
                    (Some(v), None) => (self.point(v, &field)?, v.span()),
                    (None, Some(v)) => {
                        let at = format!("{field}_px");
                        let x = self.pixel_point(v, &at, camera, proxy)?;
                        pixels[k] = Some(*v.get_ref());
                        (x, v.span())
                    }
                    (Some(_), Some(v)) => {
                        return Err(self.err(
                            v.span(),
                            &format!("{field}_px"),
                            format!(
                                "give `{what}` (metres) or `{what}_px` (plate pixels), not both"
                            ),
                        ));
                    }
                    (None, None) => {
                        return Err(self.err(
                            p.span(),
                            &field,
                            format!(
                                "missing: give `{what}` (metres) or `{what}_px` (plate pixels)"
                            ),
                        ));
                    }
                };
                self.placed(x.into(), span, &field, camera, inside)?;
                points[k] = x;
            }
            let pair = PointPair {
                source: points[0].into(),
                destination: points[1].into(),
            };
            tracks.push(self.pair_track(rp, i, pair, camera, inside)?);
            pairs.push(NamedPair {
                name: rp.name.clone(),
                pair,
                source_px: pixels[0],
                destination_px: pixels[1],
            });
        }
        Ok((pairs, tracks))
    }

    /// `[atmosphere] reference_t_k` and `reference_p_pa`: the air a field without
    /// temperatures is read against.
    fn reference_air(&self, atm: &RawAtmosphere) -> Result<ReferenceAir, SceneError> {
        let mut air = ReferenceAir::default();
        if let Some(v) = &atm.reference_t_k {
            air.t_k = self.bounded(v, "atmosphere.reference_t_k", (150.0, 350.0), |x| {
                format!("{x} K is outside 150–350 K")
            })?;
        }
        if let Some(v) = &atm.reference_p_pa {
            air.p_pa =
                self.bounded(v, "atmosphere.reference_p_pa", (10_000.0, 120_000.0), |x| {
                    format!("{x} Pa is outside 10 000–120 000 Pa")
                })?;
        }
        Ok(air)
    }

    /// `[solver]`'s method, cost and limits.
    fn solver_options(&self, raw: Option<&RawSolver>) -> Result<SolveOptions, SceneError> {
        // "Met" in the camera's pixels unless the file says otherwise: a millimetre is a
        // hundredth of a pixel 10 km out and several pixels a metre away.
        let mut solver = SolveOptions {
            tolerance_m: f64::INFINITY,
            tolerance_px: Some(TOLERANCE_PX),
            ..SolveOptions::default()
        };
        let Some(s) = raw else { return Ok(solver) };
        if let Some(m) = &s.method {
            solver.method = self.pick(m, "solver.method", &Method::NAMES, |n| n.0)?.1;
        }
        if let Some(c) = &s.cost {
            solver.cost = self.pick(c, "solver.cost", &Cost::NAMES, |n| n.0)?.1;
        }
        if let Some(v) = &s.converge_m {
            solver.converge_m = self.positive(v, "solver.converge_m")?;
        }
        // Both tolerances must hold where both are given; `tolerance_m` alone sets none in
        // pixels.
        if let Some(v) = &s.tolerance_m {
            solver.tolerance_m = self.positive(v, "solver.tolerance_m")?;
            solver.tolerance_px = None;
        }
        if let Some(v) = &s.tolerance_px {
            solver.tolerance_px = Some(self.positive(v, "solver.tolerance_px")?);
        }
        if let Some(v) = s.plausible {
            solver.plausible = v;
        }
        for (v, key, weight) in [
            (
                &s.regularization,
                "solver.regularization",
                &mut solver.regularization,
            ),
            (&s.continuity, "solver.continuity", &mut solver.continuity),
        ] {
            if let Some(v) = v {
                *weight = self.bounded(v, key, (0.0, 1.0), |x| {
                    format!(
                        "{x} is outside [0, 1] (metres of miss per unit of the solver's variables)"
                    )
                })?;
            }
        }
        if s.continuity.is_none() {
            solver.continuity = solver.regularization;
        }
        if let Some(v) = &s.max_iterations {
            solver.max_iterations = self.count(v, "solver.max_iterations", 1_000_000)? as usize;
        }
        if let Some(v) = &s.max_evaluations {
            solver.max_evaluations = self.count(v, "solver.max_evaluations", 100_000_000)? as usize;
        }
        if let Some(v) = &s.time_limit_ms {
            solver.time_limit_ms = self.positive(v, "solver.time_limit_ms")?;
        }
        if let Some(v) = &s.starts {
            solver.starts = self.count(v, "solver.starts", 100_000)? as usize;
        }
        Ok(solver)
    }

    /// `solver.free` and `[solver.bounds]`; at most [`crate::real::MAX_FREE`] free
    /// parameters, blamed on `solver.free` or, without one, on `atmosphere` (its span).
    fn limits(
        &self,
        raw: Option<&RawSolver>,
        known: &ModelParams,
        atmosphere: Range<usize>,
    ) -> Result<Limits, SceneError> {
        let free_raw = raw.and_then(|s| s.free.as_ref());
        let free = self.free(free_raw, known)?;
        let (lower, upper) = self.bounds(raw, known)?;
        if free.len() > crate::real::MAX_FREE {
            return Err(self.err(
                free_raw.map_or(atmosphere, |f| f.span()),
                "solver.free",
                format!(
                    "{} parameters are free; list at most {} in `solver.free`",
                    free.len(),
                    crate::real::MAX_FREE
                ),
            ));
        }
        Ok(Limits { free, lower, upper })
    }

    /// `solver.free` as sorted indices without repeats; without the key, every parameter the
    /// model frees by default.
    fn free(
        &self,
        raw: Option<&S<Vec<String>>>,
        known: &ModelParams,
    ) -> Result<Vec<usize>, SceneError> {
        let Some(f) = raw else {
            return Ok((0..known.specs.len())
                .filter(|&i| known.specs[i].free_by_default)
                .collect());
        };
        let mut free = Vec::new();
        for name in f.get_ref() {
            let i = self.param_index(known, name, f.span(), "solver.free")?;
            if !free.contains(&i) {
                free.push(i);
            }
        }
        free.sort_unstable();
        Ok(free)
    }

    /// The lower and upper parameter bounds: the model's, overridden by `[solver.bounds]`.
    fn bounds(
        &self,
        raw: Option<&RawSolver>,
        known: &ModelParams,
    ) -> Result<(Vec<f64>, Vec<f64>), SceneError> {
        let mut lower: Vec<f64> = known.specs.iter().map(|s| s.lower).collect();
        let mut upper: Vec<f64> = known.specs.iter().map(|s| s.upper).collect();
        for (name, b) in raw.and_then(|s| s.bounds.as_ref()).into_iter().flatten() {
            let i = self.param_index(known, name, b.span(), "solver.bounds")?;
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
        Ok((lower, upper))
    }

    /// The model's defaults with `[atmosphere.params]` assigned; every given value must lie
    /// within its bounds, free or not.
    fn param_values(
        &self,
        atm: &RawAtmosphere,
        known: &ModelParams,
        limits: &Limits,
    ) -> Result<Vec<f64>, SceneError> {
        let mut params: Vec<f64> = known.specs.iter().map(|s| s.default).collect();
        let (lower, upper) = (&limits.lower, &limits.upper);
        for (name, v) in atm.params.iter().flatten() {
            let i = self.param_index(known, name, v.span(), "atmosphere.params")?;
            let field_name = format!("atmosphere.params.{name}");
            params[i] = self.finite(v, &field_name)?;
            // Fixed parameters too: the bounds are the model's physical range.
            if !(lower[i]..=upper[i]).contains(&params[i]) {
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
        Ok(params)
    }

    /// The field's own checks of the parameters over the altitudes light can reach, blamed
    /// on the parameter where it is in the file, else on `atmosphere.model`.
    fn check_field(&self, scene: &Scene, atm: &RawAtmosphere) -> Result<(), SceneError> {
        let (lo, hi) = scene.y_range();
        scene.field.validate(&scene.params, lo, hi).map_err(|e| {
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
        })
    }

    /// The index of parameter `key`, named at `at.key`.
    pub(super) fn param_index(
        &self,
        known: &ModelParams,
        key: &str,
        span: Range<usize>,
        at: &str,
    ) -> Result<usize, SceneError> {
        known
            .specs
            .iter()
            .position(|s| s.name == key)
            .ok_or_else(|| {
                let names: Vec<&str> = known.specs.iter().map(|s| s.name.as_str()).collect();
                self.err(
                    span,
                    &format!("{at}.{key}"),
                    format!(
                        "unknown parameter for model `{}`; known: {}",
                        known.model,
                        names.join(", ")
                    ),
                )
            })
    }
}

/// The key a TOML error points at: the spanned text when it is a key, else the key of the
/// line the error is on, else the enclosing table.
pub(super) fn key_at(text: &str, span: Range<usize>) -> String {
    let is_key =
        |k: &str| !k.is_empty() && k.chars().all(|c| c.is_alphanumeric() || "_-.".contains(c));
    let at = span.start.min(text.len());
    let start = text[..at].rfind('\n').map_or(0, |i| i + 1);
    // The table the line is in (`[camera]`, `[[pairs]]`), which qualifies its key.
    let table = text[..start]
        .lines()
        .rev()
        .find(|l| l.trim_start().starts_with('['))
        .map(|l| l.trim().trim_matches(|c| c == '[' || c == ']').to_string());
    let qualified = |key: &str| match &table {
        Some(t) if !key.contains('.') => format!("{t}.{key}"),
        _ => key.to_string(),
    };
    let spanned = text.get(span.clone()).unwrap_or("").trim();
    // A key is what an `=` follows; a value (`width = 1e10`) is named by its line's key.
    let after = text.get(span.end.min(text.len())..).unwrap_or("");
    if is_key(spanned) && after.trim_start().starts_with('=') {
        return qualified(spanned);
    }
    let line = text[start..].lines().next().unwrap_or("");
    match line.split_once('=') {
        Some((k, _)) if is_key(k.trim()) => qualified(k.trim()),
        _ if is_key(spanned) => qualified(spanned),
        _ => table.unwrap_or_else(|| "scene".into()),
    }
}
