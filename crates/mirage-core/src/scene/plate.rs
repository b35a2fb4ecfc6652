//! `[plate]`: the photograph's file and size, the camera it gives (or `[camera]`'s), the
//! backdrop and `[[plate.cards]]`, and the pairs given in plate pixels.

use super::raw::{RawPlate, RawScene, S};
use super::validate::Ctx;
use super::{CameraKey, SceneError};
use crate::camera::Camera;
use crate::earth::Earth;
use crate::path::TraceSettings;
use crate::plate::{
    Card, DEFAULT_BACKDROP_M, Horizon, Plate, frame_file, is_sequence, sequence_frames,
};
use nalgebra::Vector3;
use std::path::Path;

/// What places a point given in plate pixels: the plate, if any, the Earth and whether there
/// is a ground.
pub(super) type Proxy<'a> = (Option<&'a Plate>, &'a Earth, bool);

/// The largest plate side, pixels (as for cameras).
const MAX_SIDE: usize = 16_384;
/// A full-frame sensor's height, mm: `sensor_height_mm` where `focal_mm` is given alone.
const FULL_FRAME_HEIGHT_MM: f64 = 24.0;

impl Ctx<'_> {
    /// The main camera and the plate: `[camera]` alone, or `[plate]` with either `[camera]`
    /// (sized as the image) or the horizon keys that give the camera.
    pub(super) fn camera_and_plate(
        &self,
        raw: &RawScene,
        base_dir: &Path,
        earth: &Earth,
        world: &TraceSettings,
        track: Option<&[CameraKey]>,
        inside: &dyn Fn(&Vector3<f64>) -> bool,
    ) -> Result<(Camera, Option<Plate>), SceneError> {
        let Some(rp) = &raw.plate else {
            let Some(c) = &raw.camera else {
                return Err(self.err(
                    0..0,
                    "camera",
                    "missing: give a [camera] table (or a [plate] whose horizon_px, \
                     camera_height_m and fov_y_deg give the camera)"
                        .into(),
                ));
            };
            return Ok((self.main_camera(c, None, track, None, inside)?, None));
        };
        let p = rp.get_ref();
        let named = base_dir.join(p.image.get_ref());
        let sequence = is_sequence(&named).then(|| named.clone());
        let frame = match (&sequence, &p.frame) {
            (Some(_), Some(f)) => *f.get_ref(),
            (Some(pattern), None) => *sequence_frames(pattern).first().ok_or_else(|| {
                self.err(
                    p.image.span(),
                    "plate.image",
                    format!("no frames of the sequence {} are there", pattern.display()),
                )
            })?,
            (None, Some(f)) => {
                return Err(self.err(
                    f.span(),
                    "plate.frame",
                    "applies to an image sequence (`#`s in plate.image for the frame number)"
                        .into(),
                ));
            }
            (None, None) => 0,
        };
        let image = match &sequence {
            Some(pattern) => frame_file(pattern, frame),
            None => named,
        };
        let size = imagesize::size(&image).map_err(|e| {
            // A decoder's "failed to fill whole buffer" says only that the file ended early.
            let why = match std::fs::metadata(&image).map(|m| m.len()) {
                Ok(0) => "the file is empty (0 bytes)".to_string(),
                Ok(_) if e.to_string().contains("fill whole buffer") => {
                    "the file ends before its image header does (cut short, or not an image)"
                        .to_string()
                }
                _ => e.to_string(),
            };
            self.err(
                p.image.span(),
                "plate.image",
                format!("cannot read the image {}: {why}", image.display()),
            )
        })?;
        if size.width == 0 || size.height == 0 || size.width.max(size.height) > MAX_SIDE {
            return Err(self.err(
                p.image.span(),
                "plate.image",
                format!(
                    "is {}×{} pixels; a plate must be 1–{MAX_SIDE} pixels a side",
                    size.width, size.height
                ),
            ));
        }
        let (width, height) = (size.width as u32, size.height as u32);
        let horizon_keys = [
            (p.horizon_px.as_ref(), "horizon_px"),
            (p.camera_height_m.as_ref(), "camera_height_m"),
            (p.fov_y_deg.as_ref(), "fov_y_deg"),
            (p.focal_mm.as_ref(), "focal_mm"),
            (p.sensor_height_mm.as_ref(), "sensor_height_mm"),
        ];
        let given = horizon_keys
            .iter()
            .find_map(|(v, key)| Some((v.as_ref()?, *key)));
        let (camera, horizon) = match (&raw.camera, given) {
            (Some(_), Some((v, key))) => {
                return Err(self.err(
                    v.span(),
                    &format!("plate.{key}"),
                    "the camera is [camera]; give it either there or by the plate's \
                     horizon_px, camera_height_m and field of view, not both"
                        .into(),
                ));
            }
            (Some(c), None) => {
                let at = sequence.is_some().then_some(frame);
                let camera = self.main_camera(c, Some((width, height)), track, at, inside)?;
                if (camera.width, camera.height) != (width, height) {
                    let at = c.get_ref().width.as_ref().or(c.get_ref().height.as_ref());
                    return Err(self.err(
                        at.map_or(c.span(), |v| v.span()),
                        "camera.width",
                        format!(
                            "the camera is {}×{} but the plate is {width}×{height}; leave \
                             width and height out to take the plate's",
                            camera.width, camera.height
                        ),
                    ));
                }
                (camera, None)
            }
            (None, _) => {
                let horizon = self.horizon(p, rp, height)?;
                let camera = horizon.camera(width, height, earth);
                if !inside(&camera.position()) {
                    let v = p.camera_height_m.as_ref().map_or(rp.span(), |v| v.span());
                    return Err(self.err(
                        v,
                        "plate.camera_height_m",
                        "puts the camera outside the world bounds".into(),
                    ));
                }
                (camera, Some(horizon))
            }
        };
        let loc = self.err(p.image.span(), "plate.image", String::new());
        let mut plate = Plate {
            image,
            sequence,
            frame,
            width,
            height,
            backdrop_m: 0.0,
            cards: Vec::new(),
            horizon,
            origin: format!("{}:{}:{}: `{}`", loc.file, loc.line, loc.column, loc.field),
        };
        plate.backdrop_m = self.backdrop(p, rp, &camera, earth, world)?;
        for (i, c) in p.cards.iter().enumerate() {
            let card = self.card(c, i, &plate, &camera, earth)?;
            plate.cards.push(card);
        }
        Ok((camera, Some(plate)))
    }

    /// The horizon keys, every one required, the field of view as an angle or a lens.
    fn horizon(&self, p: &RawPlate, rp: &S<RawPlate>, height: u32) -> Result<Horizon, SceneError> {
        let missing = |key: &str, what: &str| {
            self.err(
                rp.span(),
                &format!("plate.{key}"),
                format!("missing: {what} (or give the camera as [camera])"),
            )
        };
        let row = p
            .horizon_px
            .as_ref()
            .ok_or_else(|| missing("horizon_px", "the image row of the horizon"))?;
        let horizon_px = self.bounded(row, "plate.horizon_px", (0.0, height as f64), |x| {
            format!("row {x} is outside the image's rows 0–{height}")
        })?;
        let h = p
            .camera_height_m
            .as_ref()
            .ok_or_else(|| missing("camera_height_m", "the camera's height above the ground"))?;
        let camera_height_m = self.positive(h, "plate.camera_height_m")?;
        let fov_y_deg = match (&p.fov_y_deg, &p.focal_mm) {
            (Some(v), None) => self.fov(v, "plate.fov_y_deg")?,
            (None, Some(f)) => {
                let focal = self.positive(f, "plate.focal_mm")?;
                let sensor = match &p.sensor_height_mm {
                    Some(v) => self.positive(v, "plate.sensor_height_mm")?,
                    None => FULL_FRAME_HEIGHT_MM,
                };
                let fov = (2.0 * (0.5 * sensor / focal).atan()).to_degrees();
                if !(1e-4..=170.0).contains(&fov) {
                    return Err(self.err(
                        f.span(),
                        "plate.focal_mm",
                        format!(
                            "a {focal} mm lens on a {sensor} mm sensor sees {fov:.3e}°, \
                             outside 10⁻⁴–170°"
                        ),
                    ));
                }
                fov
            }
            (Some(_), Some(f)) => {
                return Err(self.err(
                    f.span(),
                    "plate.focal_mm",
                    "give fov_y_deg or focal_mm (with sensor_height_mm), not both".into(),
                ));
            }
            (None, None) => {
                return Err(missing(
                    "fov_y_deg",
                    "the vertical field of view (or focal_mm with sensor_height_mm)",
                ));
            }
        };
        if let (Some(v), None) = (&p.sensor_height_mm, &p.focal_mm) {
            return Err(self.err(
                v.span(),
                "plate.sensor_height_mm",
                "applies with focal_mm".into(),
            ));
        }
        Ok(Horizon {
            horizon_px,
            camera_height_m,
            fov_y_deg,
        })
    }

    /// `backdrop_m`: given, or [`DEFAULT_BACKDROP_M`] over a plane and the distance of the
    /// camera's horizon over a sphere (where the sea ends); inside the world's bounds.
    fn backdrop(
        &self,
        p: &RawPlate,
        rp: &S<RawPlate>,
        camera: &Camera,
        earth: &Earth,
        world: &TraceSettings,
    ) -> Result<f64, SceneError> {
        let o = camera.position();
        let b = &world.bounds;
        let room = [
            o.x - b.min[0],
            b.max[0] - o.x,
            o.z - b.min[2],
            b.max[2] - o.z,
        ]
        .into_iter()
        .fold(f64::INFINITY, f64::min);
        let d = match &p.backdrop_m {
            Some(v) => self.positive(v, "plate.backdrop_m")?,
            None => match *earth {
                Earth::Flat => DEFAULT_BACKDROP_M,
                Earth::Sphere { radius_m } => {
                    let h = earth.altitude(&o);
                    (h * (2.0 * radius_m + h)).sqrt().min(room)
                }
            },
        };
        if d >= room {
            let span = p.backdrop_m.as_ref().map_or(rp.span(), |v| v.span());
            return Err(self.err(
                span,
                "plate.backdrop_m",
                format!("a backdrop {d} m out leaves the world bounds ({room} m from the camera)"),
            ));
        }
        Ok(d)
    }

    /// `[[plate.cards]]` entry `i`: a rectangle inside the image, standing in front of the
    /// backdrop.
    fn card(
        &self,
        c: &S<super::raw::RawCard>,
        i: usize,
        plate: &Plate,
        camera: &Camera,
        earth: &Earth,
    ) -> Result<Card, SceneError> {
        let rc = c.get_ref();
        let at = |k: &str| format!("plate.cards[{i}].{k}");
        let [l, t, r, b] = *rc.rect_px.get_ref();
        let (w, h) = (plate.width as f64, plate.height as f64);
        let inside = [l, t, r, b].iter().all(|x| x.is_finite())
            && (0.0..=w).contains(&l)
            && (0.0..=w).contains(&r)
            && (0.0..=h).contains(&t)
            && (0.0..=h).contains(&b);
        if !inside || l >= r || t >= b {
            return Err(self.err(
                rc.rect_px.span(),
                &at("rect_px"),
                format!(
                    "[left, top, right, bottom] = [{l}, {t}, {r}, {b}] must be a rectangle \
                     inside the {}×{} image with left < right and top < bottom",
                    plate.width, plate.height
                ),
            ));
        }
        let distance_m = match &rc.distance_m {
            Some(v) => Some(self.positive(v, &at("distance_m"))?),
            None => None,
        };
        let card = Card {
            name: rc.name.clone(),
            rect_px: [l, t, r, b],
            distance_m,
        };
        let span = rc.distance_m.as_ref().map_or(c.span(), |v| v.span());
        let Some(d) = card.distance(camera, earth) else {
            return Err(self.err(
                span,
                &at("distance_m"),
                "missing: the rectangle's bottom edge looks above the ground, so give the \
                 card's distance"
                    .into(),
            ));
        };
        if d >= plate.backdrop_m {
            return Err(self.err(
                span,
                &at("distance_m"),
                format!(
                    "the card stands {d:.1} m out, behind the backdrop at {} m",
                    plate.backdrop_m
                ),
            ));
        }
        Ok(card)
    }

    /// A point given as plate pixel `v`, at field `at`: inside the image, placed on the
    /// proxy surface its line of sight meets first.
    pub(super) fn pixel_point(
        &self,
        v: &S<[f64; 2]>,
        at: &str,
        camera: &Camera,
        (plate, earth, ground): Proxy,
    ) -> Result<Vector3<f64>, SceneError> {
        let Some(plate) = plate else {
            return Err(self.err(
                v.span(),
                at,
                "pixels place points on a plate; this scene has no [plate]".into(),
            ));
        };
        let [x, y] = *v.get_ref();
        let (w, h) = (plate.width as f64, plate.height as f64);
        if !(x.is_finite() && y.is_finite() && (0.0..=w).contains(&x) && (0.0..=h).contains(&y)) {
            return Err(self.err(
                v.span(),
                at,
                format!(
                    "[{x}, {y}] is outside the {}×{} plate",
                    plate.width, plate.height
                ),
            ));
        }
        plate
            .place(camera, earth, ground, [x, y])
            .map(|(p, _)| p)
            .ok_or_else(|| {
                self.err(
                    v.span(),
                    at,
                    "its line of sight meets neither the ground, a card nor the backdrop".into(),
                )
            })
    }
}
