//! Cameras and what the renderer draws: `[camera]`, `[[cameras]]`, `[render]`, `[[meshes]]`
//! and `[[camera_path]]`.

use super::raw::{RawCamera, RawCameraKey, RawMesh, RawRender, RawScale, RawScene, S};
use super::validate::Ctx;
use super::{
    Builtin, CameraKey, EnvironmentRef, Geometry, GroundChoice, GroundMaterial, MAX_SPP, MeshRef,
    NamedCamera, SceneError, ViewTransform,
};
use crate::camera::Camera;
use crate::track::{self, RotationOrder, TrackError};
use nalgebra::Vector3;
use std::ops::Range;
use std::path::Path;

impl Ctx<'_> {
    /// The `[camera]` table, which is always `main`; `size` is the plate's, which it takes
    /// unless it gives its own. With a track (`from_gltf`, `from_chan`) its pose is the
    /// track's at `frame` (the plate's frame), else at the track's first frame.
    pub(super) fn main_camera(
        &self,
        raw: &S<RawCamera>,
        size: Option<(u32, u32)>,
        track: Option<&[CameraKey]>,
        frame: Option<i64>,
        inside: &dyn Fn(&Vector3<f64>) -> bool,
    ) -> Result<Camera, SceneError> {
        if let Some(n) = &raw.get_ref().name {
            return Err(self.err(
                n.span(),
                "camera.name",
                "the [camera] table is always called `main`; name only [[cameras]]".into(),
            ));
        }
        let mut camera = self.camera(raw.get_ref(), raw.span(), "camera", size, track, inside)?;
        if let Some(keys) = track {
            let at = frame.unwrap_or(keys[0].frame);
            let key = keys.iter().find(|k| k.frame == at).ok_or_else(|| {
                self.err(
                    raw.span(),
                    "plate.frame",
                    format!(
                        "frame {at} is not in the camera track (frames {}–{})",
                        keys[0].frame,
                        keys[keys.len() - 1].frame
                    ),
                )
            })?;
            key.pose(&mut camera);
        }
        Ok(camera)
    }

    /// The camera track `[camera]` names (`from_gltf` with `gltf_camera`, or `from_chan`
    /// with `chan_rotation_order`), one key per frame; `None` when it names none. A track
    /// gives the pose, so `position`, `look_at`, `up` and `[[camera_path]]` are refused with
    /// it, and `fov_y_deg` unless a `.chan` has no field-of-view column.
    pub(super) fn camera_track(
        &self,
        raw: &RawScene,
        base_dir: &Path,
    ) -> Result<Option<Vec<CameraKey>>, SceneError> {
        let Some(c) = raw.camera.as_ref().map(|c| c.get_ref()) else {
            return Ok(None);
        };
        let track = match (&c.from_gltf, &c.from_chan) {
            (Some(_), Some(chan)) => {
                return Err(self.err(
                    chan.span(),
                    "camera.from_chan",
                    "give one camera track, from_gltf or from_chan, not both".into(),
                ));
            }
            (Some(g), None) => Some((g, "from_gltf")),
            (None, Some(ch)) => Some((ch, "from_chan")),
            (None, None) => None,
        };
        if let Some((_, key)) = track {
            self.refuse_beside_track(raw, c, key)?;
        }
        for (v, k, needs) in [
            (&c.gltf_camera, "gltf_camera", "from_gltf"),
            (&c.chan_rotation_order, "chan_rotation_order", "from_chan"),
        ] {
            if let Some(v) = v
                && track.map(|t| t.1) != Some(needs)
            {
                return Err(self.err(
                    v.span(),
                    &format!("camera.{k}"),
                    format!("applies only with camera.{needs}"),
                ));
            }
        }
        let Some((file, key)) = track else {
            return Ok(None);
        };
        let field = format!("camera.{key}");
        let path = base_dir.join(file.get_ref());
        let located = |e: TrackError| {
            if e.line == 0 {
                self.err(
                    file.span(),
                    &field,
                    format!("{}: {}", path.display(), e.message),
                )
            } else {
                SceneError {
                    file: path.display().to_string(),
                    line: e.line,
                    column: 1,
                    field: field.clone(),
                    message: e.message,
                }
            }
        };
        let poses = if key == "from_gltf" {
            let Some(node) = &c.gltf_camera else {
                return Err(self.err(
                    file.span(),
                    "camera.gltf_camera",
                    "missing: the name of the glTF camera node to take".into(),
                ));
            };
            track::gltf_camera(&path, node.get_ref(), self.fps(raw.render.as_ref())?)
                .map_err(located)?
        } else {
            let order = match &c.chan_rotation_order {
                Some(o) => {
                    self.pick(o, "camera.chan_rotation_order", &RotationOrder::ALL, |o| {
                        o.1
                    })?
                    .0
                }
                None => RotationOrder::default(),
            };
            let text = std::fs::read_to_string(&path).map_err(|e| {
                self.err(
                    file.span(),
                    &field,
                    format!("cannot read {}: {e}", path.display()),
                )
            })?;
            track::read_chan(&text, order).map_err(located)?
        };
        let from_track = poses[0].fov_y_deg.is_some();
        let fov = match (&c.fov_y_deg, from_track) {
            (Some(v), true) => {
                return Err(self.err(
                    v.span(),
                    "camera.fov_y_deg",
                    format!(
                        "the camera track ({key}) gives the field of view; leave fov_y_deg out"
                    ),
                ));
            }
            (Some(v), false) => self.fov(v, "camera.fov_y_deg")?,
            (None, true) => 0.0,
            (None, false) => {
                return Err(self.err(
                    file.span(),
                    "camera.fov_y_deg",
                    "missing: the .chan file has no vertical_fov column, so give fov_y_deg".into(),
                ));
            }
        };
        let keys = poses
            .iter()
            .map(|p| CameraKey {
                frame: p.frame,
                position: p.position,
                look_at: (Vector3::from(p.position) + Vector3::from(p.forward)).into(),
                up: p.up,
                fov_y_deg: p.fov_y_deg.unwrap_or(fov),
            })
            .collect();
        Ok(Some(keys))
    }

    /// What a camera track (`key`) gives and so refuses beside it: `position`, `look_at`,
    /// `up` and `[[camera_path]]`.
    fn refuse_beside_track(
        &self,
        raw: &RawScene,
        c: &RawCamera,
        key: &str,
    ) -> Result<(), SceneError> {
        let refused = [
            (c.position.as_ref().map(|v| v.span()), "position"),
            (c.look_at.as_ref().map(|v| v.span()), "look_at"),
            (c.up.as_ref().map(|v| v.span()), "up"),
        ];
        if let Some((span, k)) = refused.iter().find_map(|(s, k)| Some((s.clone()?, *k))) {
            return Err(self.err(
                span,
                &format!("camera.{k}"),
                format!("the camera track ({key}) gives the pose; leave {k} out"),
            ));
        }
        if let Some(k) = raw.camera_path.first() {
            return Err(self.err(
                k.get_ref().frame.span(),
                "camera_path[0].frame",
                format!(
                    "the camera track ({key}) gives the camera path; leave [[camera_path]] out"
                ),
            ));
        }
        Ok(())
    }

    /// A camera table at `at` (`camera`, `cameras[i]`); `size` is the main camera's, which
    /// named cameras inherit unless they give their own. With a `track` (the main camera's
    /// only) the pose is left to the caller.
    fn camera(
        &self,
        c: &RawCamera,
        span: Range<usize>,
        at: &str,
        size: Option<(u32, u32)>,
        track: Option<&[CameraKey]>,
        inside: &dyn Fn(&Vector3<f64>) -> bool,
    ) -> Result<Camera, SceneError> {
        let f = |k: &str| format!("{at}.{k}");
        if at != "camera"
            && let Some((v, k)) = [
                (&c.from_gltf, "from_gltf"),
                (&c.gltf_camera, "gltf_camera"),
                (&c.from_chan, "from_chan"),
                (&c.chan_rotation_order, "chan_rotation_order"),
            ]
            .iter()
            .find_map(|(v, k)| Some((v.as_ref()?, *k)))
        {
            return Err(self.err(
                v.span(),
                &f(k),
                "a camera track belongs to the [camera] table only".into(),
            ));
        }
        fn required<'v, T>(
            ctx: &Ctx<'_>,
            v: Option<&'v S<T>>,
            span: &Range<usize>,
            field: &str,
        ) -> Result<&'v S<T>, SceneError> {
            v.ok_or_else(|| ctx.err(span.clone(), field, "missing".into()))
        }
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
        let shift = [(&c.shift_x, "shift_x"), (&c.shift_y, "shift_y")].map(|(v, k)| match v {
            Some(v) => self.bounded(v, &f(k), (-2.0, 2.0), |x| {
                format!("{x} is outside −2 to 2 (fractions of the larger image side)")
            }),
            None => Ok(0.0),
        });
        let pixel_aspect = match &c.pixel_aspect {
            Some(v) => self.bounded(v, &f("pixel_aspect"), (0.1, 10.0), |x| {
                format!("{x} is outside 0.1 to 10 (a pixel's width over its height)")
            })?,
            None => 1.0,
        };
        let lens = Camera {
            width,
            height,
            shift: [shift[0].clone()?, shift[1].clone()?],
            pixel_aspect,
            ..Camera::looking([0.0; 3], [0.0, 0.0, 1.0], 1.0, width, height)
        };
        if let Some(keys) = track {
            for k in keys {
                if !inside(&Vector3::from(k.position)) {
                    return Err(self.err(
                        span.clone(),
                        "camera",
                        format!(
                            "the camera track's frame {} lies outside the world bounds or below the ground",
                            k.frame
                        ),
                    ));
                }
            }
            return Ok(lens);
        }
        let position = self.point(
            required(self, c.position.as_ref(), &span, &f("position"))?,
            &f("position"),
        )?;
        let look_at_s = required(self, c.look_at.as_ref(), &span, &f("look_at"))?;
        let look_at = self.point(look_at_s, &f("look_at"))?;
        if (look_at - position).norm() == 0.0 {
            return Err(self.err(
                look_at_s.span(),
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
            let span = c.up.as_ref().map_or(look_at_s.span(), |u| u.span());
            return Err(self.err(
                span,
                &f("up"),
                "is zero or parallel to the view direction".into(),
            ));
        }
        let fov_s = required(self, c.fov_y_deg.as_ref(), &span, &f("fov_y_deg"))?;
        let fov = self.fov(fov_s, &f("fov_y_deg"))?;
        if !inside(&position) {
            let p = required(self, c.position.as_ref(), &span, &f("position"))?;
            return Err(self.err(
                p.span(),
                &f("position"),
                "lies outside the world bounds or below the ground".into(),
            ));
        }
        Ok(Camera {
            position: position.into(),
            look_at: look_at.into(),
            up: up.into(),
            fov_y_deg: fov,
            ..lens
        })
    }

    /// `[render] fps`: frames per second of sequences, default 24.
    pub(super) fn fps(&self, render: Option<&RawRender>) -> Result<f64, SceneError> {
        match render.and_then(|r| r.fps.as_ref()) {
            Some(v) => {
                let f = self.positive(v, "render.fps")?;
                if f > 1000.0 {
                    return Err(self.err(
                        v.span(),
                        "render.fps",
                        format!("{f} is over 1000 frames per second"),
                    ));
                }
                Ok(f)
            }
            None => Ok(24.0),
        }
    }

    pub(super) fn fov(&self, v: &S<f64>, field: &str) -> Result<f64, SceneError> {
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

    /// `[render] ground_material` and `ground_color`, for scenes without built-in geometry
    /// (whose ground is part of it).
    fn ground_choice(
        &self,
        render: Option<&RawRender>,
        builtin: bool,
    ) -> Result<Option<GroundChoice>, SceneError> {
        let (material, color) = match render {
            Some(r) => (r.ground_material.as_ref(), r.ground_color.as_ref()),
            None => (None, None),
        };
        if builtin {
            let (span, field) = match (material, color) {
                (Some(m), _) => (m.span(), "render.ground_material"),
                (None, Some(c)) => (c.span(), "render.ground_color"),
                (None, None) => return Ok(None),
            };
            return Err(self.err(
                span,
                field,
                "the built-in geometry brings its own ground; leave this out or drop `builtin`"
                    .to_string(),
            ));
        }
        if material.is_none() && color.is_none() {
            return Ok(None);
        }
        let material = match material {
            Some(m) => {
                self.pick(m, "render.ground_material", &GroundMaterial::ALL, |o| o.1)?
                    .0
            }
            None => GroundMaterial::Plain,
        };
        let color = match color {
            Some(c) if material == GroundMaterial::Water => {
                return Err(self.err(
                    c.span(),
                    "render.ground_color",
                    "water takes its colour from the sky it mirrors and its depth; leave this out"
                        .to_string(),
                ));
            }
            Some(c) => {
                let rgb = *c.get_ref();
                if !rgb.iter().all(|x| x.is_finite() && (0.0..=1.0).contains(x)) {
                    return Err(self.err(
                        c.span(),
                        "render.ground_color",
                        format!("{rgb:?} is not an albedo: each of r, g, b is in 0..=1 (linear)"),
                    ));
                }
                Some(rgb)
            }
            None => None,
        };
        Ok(Some(GroundChoice { material, color }))
    }

    /// `[render] air_density`, `aerosol_density` and `ozone_density`, each 0–100 times
    /// Blender's sky's default; `aerosol_density` and `turbidity` are two ways to say one
    /// thing, so not both.
    fn densities(&self, render: Option<&RawRender>) -> Result<[Option<f64>; 3], SceneError> {
        let Some(r) = render else {
            return Ok([None; 3]);
        };
        if let (Some(_), Some(t)) = (&r.aerosol_density, &r.turbidity) {
            return Err(self.err(
                t.span(),
                "render.turbidity",
                "`turbidity` and `aerosol_density` both give the aerosols; keep one".into(),
            ));
        }
        let keys = [
            (&r.air_density, "render.air_density"),
            (&r.aerosol_density, "render.aerosol_density"),
            (&r.ozone_density, "render.ozone_density"),
        ];
        let mut out = [None; 3];
        for (slot, (v, field)) in out.iter_mut().zip(keys) {
            if let Some(v) = v {
                *slot = Some(self.bounded(v, field, (0.0, 100.0), |x| {
                    format!("{x} is outside 0 to 100 times Blender's default air")
                })?);
            }
        }
        Ok(out)
    }

    /// The renderer's part of the scene; `main` is the `[camera]` the others default to.
    pub(super) fn geometry(
        &self,
        raw: &RawScene,
        main: &Camera,
        track: Option<Vec<CameraKey>>,
        base_dir: &Path,
        inside: &dyn Fn(&Vector3<f64>) -> bool,
    ) -> Result<Geometry, SceneError> {
        let builtin = match raw.render.as_ref().and_then(|r| r.builtin.as_ref()) {
            Some(b) => Some(self.pick(b, "render.builtin", &Builtin::NAMES, |o| o.0)?.1),
            None => None,
        };
        let render = raw.render.as_ref();
        let sun_deg = self.disk(
            "sun",
            render.and_then(|r| r.sun_elevation_deg.as_ref()),
            render.and_then(|r| r.sun_azimuth_deg.as_ref()),
        )?;
        let moon_deg = self.disk(
            "moon",
            render.and_then(|r| r.moon_elevation_deg.as_ref()),
            render.and_then(|r| r.moon_azimuth_deg.as_ref()),
        )?;
        let spp = match render.and_then(|r| r.spp.as_ref()) {
            Some(v) => Some(self.count(v, "render.spp", MAX_SPP as i64)? as u32),
            None => None,
        };
        let fps = self.fps(render)?;
        let environment = match render.and_then(|r| r.environment.as_ref().map(|e| (r, e))) {
            Some((r, file)) => {
                let rotate_deg = match &r.environment_rotate_deg {
                    Some(v) => self.finite(v, "render.environment_rotate_deg")?,
                    None => 0.0,
                };
                let intensity = match &r.environment_intensity {
                    Some(v) => {
                        self.bounded(v, "render.environment_intensity", (0.0, 1e6), |x| {
                            format!("{x} is outside [0, 10⁶]")
                        })?
                    }
                    None => 1.0,
                };
                let loc = self.err(file.span(), "render.environment", String::new());
                Some(EnvironmentRef {
                    path: base_dir.join(file.get_ref()),
                    rotate_deg,
                    intensity,
                    origin: format!("{}:{}:{}: `{}`", loc.file, loc.line, loc.column, loc.field),
                })
            }
            None => {
                let stray = render.and_then(|r| {
                    [
                        (r.environment_rotate_deg.as_ref(), "environment_rotate_deg"),
                        (r.environment_intensity.as_ref(), "environment_intensity"),
                    ]
                    .into_iter()
                    .find_map(|(v, key)| Some((v?, key)))
                });
                if let Some((v, key)) = stray {
                    return Err(self.err(
                        v.span(),
                        &format!("render.{key}"),
                        "applies with `environment = \"FILE.hdr|exr\"`".into(),
                    ));
                }
                None
            }
        };
        let water_wind = match render {
            Some(r) if r.water_wind_m_s.is_some() || r.water_wind_direction_deg.is_some() => {
                let speed = match &r.water_wind_m_s {
                    Some(v) => self.bounded(v, "render.water_wind_m_s", (0.5, 40.0), |x| {
                        format!("{x} m/s is outside 0.5–40 m/s (calm to a storm)")
                    })?,
                    None => 5.0,
                };
                let direction = match &r.water_wind_direction_deg {
                    Some(v) => self.finite(v, "render.water_wind_direction_deg")?,
                    None => 0.0,
                };
                Some((speed, direction))
            }
            _ => None,
        };
        let exposure_ev = match render.and_then(|r| r.exposure_ev.as_ref()) {
            Some(v) => Some(self.bounded(v, "render.exposure_ev", (-10.0, 25.0), |x| {
                format!("EV100 {x} is outside −10 (starlight) to 25")
            })?),
            None => None,
        };
        let view_transform = match render.and_then(|r| r.view_transform.as_ref()) {
            Some(v) => {
                self.pick(v, "render.view_transform", &ViewTransform::ALL, |o| o.1)?
                    .0
            }
            None => ViewTransform::default(),
        };
        let turbidity = match render.and_then(|r| r.turbidity.as_ref()) {
            Some(v) => Some(self.bounded(v, "render.turbidity", (1.7, 10.0), |x| {
                format!("{x} is outside 1.7 (very clear) to 10 (hazy)")
            })?),
            None => None,
        };
        let densities = self.densities(render)?;
        let ground = self.ground_choice(render, builtin.is_some())?;
        Ok(Geometry {
            densities,
            ground,
            exposure_ev,
            view_transform,
            turbidity,
            water_wind,
            builtin,
            sun_deg,
            moon_deg,
            spp,
            fps,
            environment,
            meshes: self.meshes(&raw.meshes, base_dir)?,
            cameras: self.cameras(&raw.cameras, main, inside)?,
            camera_path: match track {
                Some(keys) => keys,
                None => self.camera_path(&raw.camera_path, main, inside)?,
            },
        })
    }

    /// `[[meshes]]`, their paths resolved against `base_dir`.
    /// A disk at infinity from `[render] {body}_elevation_deg` and `{body}_azimuth_deg`
    /// (defaults 45° and 0° for the one not given); `None` when neither is.
    fn disk(
        &self,
        body: &str,
        elevation: Option<&S<f64>>,
        azimuth: Option<&S<f64>>,
    ) -> Result<Option<(f64, f64)>, SceneError> {
        if elevation.is_none() && azimuth.is_none() {
            return Ok(None);
        }
        let angle = |v: Option<&S<f64>>, key: &str, default: f64, limit: f64| {
            let field = format!("render.{body}_{key}");
            v.map_or(Ok(default), |v| {
                self.bounded(v, &field, (-limit, limit), |x| {
                    format!("{x}° is outside ±{limit}°")
                })
            })
        };
        Ok(Some((
            angle(elevation, "elevation_deg", 45.0, 90.0)?,
            angle(azimuth, "azimuth_deg", 0.0, 360.0)?,
        )))
    }

    fn meshes(&self, raw: &[S<RawMesh>], base_dir: &Path) -> Result<Vec<MeshRef>, SceneError> {
        let mut meshes = Vec::new();
        for (i, m) in raw.iter().enumerate() {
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
        Ok(meshes)
    }

    /// `[[cameras]]`, each named uniquely and not `main`.
    fn cameras(
        &self,
        raw: &[S<RawCamera>],
        main: &Camera,
        inside: &dyn Fn(&Vector3<f64>) -> bool,
    ) -> Result<Vec<NamedCamera>, SceneError> {
        let mut cameras: Vec<NamedCamera> = Vec::new();
        for (i, c) in raw.iter().enumerate() {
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
            let camera = self.camera(
                rc,
                c.span(),
                &at,
                Some((main.width, main.height)),
                None,
                inside,
            )?;
            cameras.push(NamedCamera { name, camera });
        }
        Ok(cameras)
    }

    /// `[[camera_path]]`, in increasing frames; a key without `fov_y_deg` keeps `main`'s.
    fn camera_path(
        &self,
        raw: &[S<RawCameraKey>],
        main: &Camera,
        inside: &dyn Fn(&Vector3<f64>) -> bool,
    ) -> Result<Vec<CameraKey>, SceneError> {
        let mut camera_path: Vec<CameraKey> = Vec::new();
        for (i, k) in raw.iter().enumerate() {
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
                up: main.up,
                fov_y_deg,
            });
        }
        Ok(camera_path)
    }
}
