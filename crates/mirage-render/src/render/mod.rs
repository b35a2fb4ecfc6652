//! Curved-ray rendering (thesis ch. 5): every pixel's ray follows the same field and
//! integrator as the solver until it meets a triangle, the ground, or leaves to the sky.
//!
//! The field's structure is used: in an altitude-only field a ray stays in its vertical
//! plane and its path depends only on its launch elevation (the camera height is fixed per
//! frame; elevations and azimuths about the camera's up, [`Upright`]), so [`PathTable`]
//! traces paths once per frame at four elevations per pixel row of
//! the image and every pixel reuses the nearest one, turned into its own azimuth (peers such as
//! atm-raytracer trace one path per image row). Fields with 3D terms trace every pixel.
//!
//! Paths are walked as polylines: consecutive chords share their end points, so the walk
//! cannot step over a surface between samples, and each integrator step is split so that a
//! chord strays from the curve by at most a quarter of a pixel's footprint at its distance
//! or [`SAGITTA_M`], whichever is larger.

use crate::azimuths::Azimuths;
use crate::occluders::{OCCLUSION_REACH_M, SHADOW_REACH_M};
use crate::sunlight;
use crate::view::ViewTransform;
use crate::world::{Ground, Seen, World};
use mirage_core::camera::{Camera, Pinhole};
use mirage_core::earth::Earth;
use mirage_core::field::IndexField;
use mirage_core::path::{Stop, TraceSettings, trace};
use mirage_core::scene::{MAX_SPP, Scene};
use nalgebra::Vector3;
use rayon::prelude::*;
use std::borrow::Cow;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

mod sampling;
mod shimmer;
mod table;

pub use sampling::sample_offsets;
use shimmer::Shimmer;
pub use shimmer::{SHIMMER_GRID_PX, SHIMMER_SAMPLES};
pub use table::{LaunchElevations, PathTable, elevation_span};
use table::{Polyline, Walk, polyline};

/// Largest distance of a walked chord from the integrated curve, metres.
pub const SAGITTA_M: f64 = 0.005;
/// The sine of the shallowest grazing angle a pixel's footprint on the ground is drawn out
/// for (at 0.006° the footprint is 10⁴ times the pixel's width: every pattern is its mean).
pub const MIN_GRAZING_SIN: f64 = 1e-4;
/// Depth written where a ray sees sky, metres.
pub const SKY_DEPTH_M: f32 = 1e10;

/// Which optional image planes to produce.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Aovs {
    pub depth: bool,
    pub stmap: bool,
}

/// An optional image plane beside the picture.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Plane {
    /// Camera-space depth, metres.
    Depth,
    /// Where each pixel's point lies in the straight view (a Nuke/Fusion STMap).
    Stmap,
}

impl Plane {
    /// Every plane by the name `--aov`, Python's `aovs=` and its file (`NAME.depth.exr`)
    /// give it.
    pub const NAMES: [(&'static str, Plane); 2] =
        [("depth", Plane::Depth), ("stmap", Plane::Stmap)];

    /// The plane's name.
    pub fn name(self) -> &'static str {
        Self::NAMES.iter().find(|n| n.1 == self).map_or("", |n| n.0)
    }
}

impl Aovs {
    /// The planes named `names` (see [`Plane::NAMES`]), else an error listing the names.
    pub fn named<S: AsRef<str>>(names: &[S]) -> Result<Aovs, String> {
        let mut planes = Aovs::default();
        for n in names {
            match mirage_core::names::named(&Plane::NAMES, "plane", n.as_ref())? {
                Plane::Depth => planes.depth = true,
                Plane::Stmap => planes.stmap = true,
            }
        }
        Ok(planes)
    }
}

/// What one camera ray met.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Outcome {
    Surface {
        point: Vector3<f64>,
        triangle: usize,
        incoming: Vector3<f64>,
        length_m: f64,
    },
    Ground {
        point: Vector3<f64>,
        incoming: Vector3<f64>,
        length_m: f64,
    },
    /// A plate's backdrop ([`crate::world::Backdrop`]).
    Backdrop {
        point: Vector3<f64>,
        length_m: f64,
    },
    Sky {
        direction: Vector3<f64>,
    },
}

impl Outcome {
    /// The point hit, if any.
    pub fn point(&self) -> Option<Vector3<f64>> {
        match self {
            Outcome::Surface { point, .. }
            | Outcome::Ground { point, .. }
            | Outcome::Backdrop { point, .. } => Some(*point),
            Outcome::Sky { .. } => None,
        }
    }

    /// Where the straight view from `camera` (its position) sees what the ray met: the point
    /// hit, or for the sky a point 10⁷ m out along the direction it left in.
    pub fn target(&self, camera: &Vector3<f64>) -> Vector3<f64> {
        match self {
            Outcome::Sky { direction } => camera + direction * 1e7,
            Outcome::Surface { point, .. }
            | Outcome::Ground { point, .. }
            | Outcome::Backdrop { point, .. } => *point,
        }
    }
}

/// A rendered image with its optional planes, row-major from the top-left pixel.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    pub width: usize,
    pub height: usize,
    /// Linear RGB.
    pub color: Vec<[f32; 3]>,
    /// Camera-space depth of the hit point (metres), [`SKY_DEPTH_M`] for sky.
    pub depth: Option<Vec<f32>>,
    /// Normalized position `(u, v)` in the straight-ray image of what the pixel shows (see
    /// [`crate::warp`] for the convention); `None` where that point is behind the camera.
    pub stmap: Option<Vec<Option<[f32; 2]>>>,
    /// Whether the pixel's ray met a triangle.
    pub hit_geometry: Vec<bool>,
    /// How a picture of it shows the scene-linear colour.
    pub view: ViewTransform,
}

/// How rays leave the camera.
enum Rays {
    Straight,
    Table(PathTable),
    PerPixel,
}

/// Renders one camera's view of a world through a field.
pub struct Renderer<'a> {
    pub world: &'a World,
    pub field: &'a IndexField,
    pub params: &'a [f64],
    pub settings: TraceSettings,
    pub camera: Camera,
    /// Samples per pixel (1 unless [`Renderer::with_spp`] sets more).
    pub spp: u32,
    /// The time the frame shows, s: the waves' (the shimmer's is its field's own).
    pub time_s: f64,
    /// Whether surfaces trace sky-occlusion rays beside their shadow rays (on unless
    /// [`Renderer::with_sky_occlusion`] turns them off, as the GPU renderer draws none).
    pub sky_occlusion: bool,
    rays: Rays,
    shimmer: Option<Shimmer>,
    /// Where paths walk several chords in their launch azimuth's vertical plane, or near it
    /// (path tables, bent by a shimmer or not): the azimuths that hold triangles.
    azimuths: Option<Azimuths>,
}

/// Samples per pixel of final renders (`mirage render`, `demo`, the editor's export) where
/// neither the command nor the scene sets them; the editor's moving view takes one.
pub const DEFAULT_SPP: u32 = 4;

/// The vacuum wavelengths (nm) the red, green and blue channels are traced at for dispersion:
/// about the dominant wavelengths of the sRGB primaries.
pub const RGB_WAVELENGTHS_NM: [f64; 3] = [612.0, 550.0, 465.0];

/// One frame from three traced at [`RGB_WAVELENGTHS_NM`]: each channel from its own, the
/// planes (depth, STMap, what was hit) from the green one.
pub fn combine_channels([red, green, blue]: [Frame; 3]) -> Frame {
    let color = green
        .color
        .iter()
        .zip(red.color.iter().zip(&blue.color))
        .map(|(g, (r, b))| [r[0], g[1], b[2]])
        .collect();
    Frame { color, ..green }
}

impl<'a> Renderer<'a> {
    /// A renderer; `straight` ignores the field (the comparison image).
    pub fn new(
        world: &'a World,
        field: &'a IndexField,
        params: &'a [f64],
        settings: TraceSettings,
        camera: Camera,
        straight: bool,
    ) -> Renderer<'a> {
        // A shimmering field's mean paths come from the table and are bent to first order;
        // with 3D terms as well, every pixel is traced through the whole field.
        let mean = field.mean();
        let rays = if straight {
            Rays::Straight
        } else if mean.is_stratified() {
            let reach = world.bounds().map_or(0.0, |(lo, hi)| {
                let c = camera.position();
                [lo[0], hi[0]]
                    .iter()
                    .flat_map(|&x| {
                        [lo[2], hi[2]]
                            .map(|z| ((x as f64 - c.x).powi(2) + (z as f64 - c.z).powi(2)).sqrt())
                    })
                    .fold(0.0, f64::max)
            });
            // Through real air the table reads the field as a profile: the same paths to
            // well under a pixel, without Ciddor's formula at every stage of thousands.
            let tabulated = mean.tabulated(params);
            let (table_field, table_params) = match &tabulated {
                Some(t) => (t, &[][..]),
                None => (&mean, params),
            };
            Rays::Table(PathTable::new(
                table_field,
                table_params,
                &settings,
                &camera,
                reach + 1.0,
            ))
        } else {
            Rays::PerPixel
        };
        let shimmer = match (&field.turbulence, &rays) {
            (Some(t), Rays::Table(_)) => Some(Shimmer::new(t, &field.earth, &camera)),
            _ => None,
        };
        // Only where paths walk several chords does the test pay for itself: a straight ray's
        // one chord is cheaper to query than to screen. The bins turn about the table's frame.
        let azimuths = match &rays {
            Rays::Table(table) if !world.mesh.triangles.is_empty() => {
                Some(Azimuths::of(world, &table.frame, 1.0 / camera.focal_px()))
            }
            _ => None,
        };
        Renderer {
            world,
            field,
            params,
            settings,
            camera,
            spp: 1,
            sky_occlusion: true,
            time_s: 0.0,
            rays,
            shimmer,
            azimuths,
        }
    }

    /// The same renderer showing time `time_s` (s).
    pub fn with_time(mut self, time_s: f64) -> Renderer<'a> {
        self.time_s = time_s;
        self
    }

    /// The same renderer with or without sky occlusion (without: every surface sees the
    /// whole sky, as on the GPU; the sun's shadows stay).
    pub fn with_sky_occlusion(mut self, occlusion: bool) -> Renderer<'a> {
        self.sky_occlusion = occlusion;
        self
    }

    /// The same renderer taking `spp` samples per pixel (clamped to 1–[`MAX_SPP`]); they
    /// share the frame's path table.
    pub fn with_spp(mut self, spp: u32) -> Renderer<'a> {
        self.spp = spp.clamp(1, MAX_SPP);
        self
    }

    /// A renderer of `scene`'s field, parameters and trace settings (see [`Renderer::new`]).
    pub fn of_scene(
        world: &'a World,
        scene: &'a Scene,
        camera: Camera,
        straight: bool,
    ) -> Renderer<'a> {
        Renderer::new(
            world,
            &scene.field,
            &scene.params,
            scene.settings,
            camera,
            straight,
        )
    }

    fn straight_line(&self, dir: &Vector3<f64>) -> Polyline {
        let o = self.camera.position();
        let mut len = self.settings.s_max_m;
        let mut stop = Stop::Length;
        if self.settings.ground
            && let Some(t) = self.field.earth.ray_to_ground(&o, dir)
            && t < len
        {
            (len, stop) = (t, Stop::Ground);
        }
        Polyline {
            points: vec![o, o + dir * len],
            stop,
        }
    }

    /// What the ray leaving the camera along `dir` (unit) meets.
    pub fn trace_direction(&self, dir: &Vector3<f64>) -> Outcome {
        self.trace(dir, None)
    }

    /// What the ray along `dir` meets; `at` is its image point where the caller knows it
    /// (the shimmer's grid is looked up there), else it is found from `dir`.
    fn trace(&self, dir: &Vector3<f64>, at: Option<[f64; 2]>) -> Outcome {
        // A table's points come with their distances out and heights, and how far a shimmer
        // may have turned them off their azimuth.
        let (line, plane, turn) = match &self.rays {
            Rays::Straight => (Walk::Line(self.straight_line(dir)), None, 0.0),
            Rays::Table(table) => {
                let (row, plane) = table.row(dir);
                let bent = self.shimmer.as_ref().and_then(|s| {
                    let px = at.or_else(|| self.camera.project(&(self.camera.position() + dir)))?;
                    s.bend(table, &row, px)
                });
                match bent {
                    Some((bent, angle)) => {
                        let plane = table.plane_of(&bent.points);
                        (Walk::Line(bent), Some(Cow::Owned(plane)), angle)
                    }
                    None => (row, Some(Cow::Borrowed(plane)), 0.0),
                }
            }
            Rays::PerPixel => match trace::<f64>(
                self.field,
                self.params,
                &self.camera.position(),
                dir,
                &self.settings,
            ) {
                Ok(path) => (
                    Walk::Line(polyline(&path, 1.0 / self.camera.focal_px())),
                    None,
                    0.0,
                ),
                Err(_) => return Outcome::Sky { direction: *dir },
            },
        };
        // Chords that no triangle of their azimuth reaches skip the BVH.
        let screen = plane.zip(self.azimuths.as_ref().map(|a| a.around(dir, turn)));
        let n = line.len();
        let backdrop = self.world.backdrop;
        for k in 0..n - 1 {
            let clear = screen.as_ref().is_some_and(|(plane, e)| {
                let ([d0, h0], [d1, h1]) = (plane[k], plane[k + 1]);
                !e.may_meet([d0 * d0, d1 * d1], [h0, h1])
            });
            // A chord that nothing can meet is not even placed.
            if clear && backdrop.is_none() {
                continue;
            }
            let w = [line.point(k), line.point(k + 1)];
            if !clear && let Some(hit) = self.world.intersect_segment(&w[0], &w[1]) {
                let incoming = (w[1] - w[0]).normalize();
                return Outcome::Surface {
                    point: hit.point,
                    triangle: hit.triangle,
                    incoming,
                    length_m: line.arc(k) + hit.t,
                };
            }
            if let Some(t) = backdrop.and_then(|b| b.meets(&w[0], &w[1])) {
                let dir = (w[1] - w[0]).normalize();
                return Outcome::Backdrop {
                    point: w[0] + dir * t,
                    length_m: line.arc(k) + t,
                };
            }
        }
        let (end, length_m) = (line.point(n - 1), line.arc(n - 1));
        let last = (end - line.point(n - 2)).try_normalize(0.0).unwrap_or(*dir);
        if line.stop() == Stop::Ground {
            Outcome::Ground {
                point: end,
                incoming: last,
                length_m,
            }
        } else if last.y < 0.0
            && end.y > 0.0
            && self.settings.ground
            && self.world.ground.is_some()
            && matches!(self.field.earth, Earth::Flat)
        {
            // A path that leaves the traced box heading down still meets the flat Earth's
            // plane beyond it, straight on: the ground and the sea reach the horizon.
            let t = end.y / -last.y;
            Outcome::Ground {
                point: end + last * t,
                incoming: last,
                length_m: length_m + t,
            }
        } else {
            Outcome::Sky { direction: last }
        }
    }

    /// The colour an outcome shows to a sample at `offset` in its pixel (`[0.5, 0.5]` its
    /// centre): a plate's where the world is one (see [`crate::world::PlateImage::sample`]),
    /// else its shading.
    fn shade_sample(&self, outcome: &Outcome, offset: [f64; 2]) -> [f32; 3] {
        match &self.world.plate {
            Some(plate) => {
                let scale = [
                    plate.camera.width as f64 / self.camera.width as f64,
                    plate.camera.height as f64 / self.camera.height as f64,
                ];
                let target = outcome.target(&plate.camera.position());
                plate.sample(&target, [0, 1].map(|k| (offset[k] - 0.5) * scale[k]))
            }
            None => self
                .shaded(outcome, offset)
                .map(|c| c * self.world.exposure),
        }
    }

    /// The colour an outcome shows to its pixel's centre.
    pub fn shade(&self, outcome: &Outcome) -> [f32; 3] {
        self.shade_sample(outcome, [0.5; 2])
    }

    /// How much of the sun and the sky a point with normal `n` (on the mesh's triangle
    /// `source`, if one) sees, from the pixel sample `offset`: a shadow ray to a point of the
    /// sun's disk, and one cosine-weighted ray of the sky (at one sample per pixel: a hard
    /// shadow and no occlusion, which one ray would make noise of).
    fn seen(
        &self,
        point: &Vector3<f64>,
        n: &Vector3<f64>,
        source: Option<usize>,
        offset: [f64; 2],
    ) -> Seen {
        let world = self.world;
        if !world.casts_shadows() || world.environment || world.plate.is_some() {
            return Seen::ALL;
        }
        let light = &world.sky.light;
        let sun = if n.dot(light) <= 0.0 {
            0.0
        } else {
            let dir = if self.spp > 1 {
                sunlight::disk_sample(light, offset)
            } else {
                *light
            };
            (!world.occluded(point, n, source, &dir, SHADOW_REACH_M)) as u8 as f32
        };
        let sky = if self.spp > 1 && self.sky_occlusion {
            // Another stratum of the same samples: the axes swapped and shifted by the
            // golden ratio's fractions, so the sun's and the sky's rays do not align.
            let u = [
                (offset[1] + 0.618_034).fract(),
                (offset[0] + 0.414_214).fract(),
            ];
            let dir = sunlight::cosine_sample(n, u);
            (!world.occluded(point, n, source, &dir, OCCLUSION_REACH_M)) as u8 as f32
        } else {
            1.0
        };
        Seen { sun, sky }
    }

    /// The colour of what a ray met under the world's light, haze included, lit as the
    /// pixel sample at `offset` sees it.
    fn shaded(&self, outcome: &Outcome, offset: [f64; 2]) -> [f32; 3] {
        let (color, incoming, length) = match *outcome {
            Outcome::Sky { direction } => return self.world.radiance(&direction),
            // Only a plate has a backdrop, and a plate is its photograph (`shade_sample`).
            Outcome::Backdrop { .. } => return [0.0; 3],
            Outcome::Surface {
                point,
                triangle,
                incoming,
                length_m,
            } => {
                let n = self.world.normal(triangle, &incoming);
                let seen = self.seen(&point, &n, Some(triangle), offset);
                (
                    self.world.surface_color(triangle, &point, &incoming, seen),
                    incoming,
                    length_m,
                )
            }
            Outcome::Ground {
                point,
                incoming,
                length_m,
            } => {
                let ground = self
                    .world
                    .ground
                    .unwrap_or(Ground::Plain(crate::world::BARE_GROUND_ALBEDO));
                // A pixel's footprint on the ground, drawn out along the view at grazing.
                let footprint =
                    length_m / self.camera.focal_px() / (-incoming.y).max(MIN_GRAZING_SIN);
                let seen = self.seen(&point, &Vector3::y(), None, offset);
                (
                    self.world.ground_color(
                        ground,
                        &point,
                        &incoming,
                        footprint,
                        self.time_s,
                        seen,
                    ),
                    incoming,
                    length_m,
                )
            }
        };
        self.world.hazed(color, &incoming, length)
    }

    /// Renders the frame; `progress` is called with the number of rows finished.
    pub fn render(&self, aovs: Aovs, progress: &(dyn Fn(usize) + Sync)) -> Frame {
        self.assemble(aovs, self.trace_rows(aovs, progress, None))
    }

    /// Renders the frame unless `cancel` is set before it is done (an interactive view that
    /// has moved on); rows not yet started are then skipped.
    pub fn render_unless(
        &self,
        aovs: Aovs,
        progress: &(dyn Fn(usize) + Sync),
        cancel: &AtomicBool,
    ) -> Option<Frame> {
        if let (Some(shimmer), Rays::Table(table)) = (&self.shimmer, &self.rays)
            && !shimmer.prepare(table, Some(cancel))
        {
            return None;
        }
        let rows = self.trace_rows(aovs, progress, Some(cancel));
        (!cancel.load(Ordering::Relaxed)).then(|| self.assemble(aovs, rows))
    }

    /// Pixel `(x, y)`'s outcome and colour: the mean of its samples' colours, and the
    /// outcome of its centre's ray (traced once more where the planes need it).
    fn pixel(&self, pinhole: &Pinhole, x: u32, y: u32, aovs: Aovs) -> (Outcome, [f32; 3]) {
        let at = |[sx, sy]: [f64; 2]| {
            let p = [x as f64 + sx, y as f64 + sy];
            self.trace(&pinhole.direction(p[0], p[1]), Some(p))
        };
        if self.spp == 1 {
            let o = at([0.5, 0.5]);
            return (o, self.shade(&o));
        }
        let mut sum = [0.0f32; 3];
        let mut first = None;
        for offset in sample_offsets(self.spp, x, y) {
            let o = at(offset);
            let c = self.shade_sample(&o, offset);
            (0..3).for_each(|k| sum[k] += c[k]);
            first.get_or_insert(o);
        }
        let outcome = match first {
            Some(o) if !(aovs.depth || aovs.stmap) => o,
            _ => at([0.5, 0.5]),
        };
        (outcome, sum.map(|c| c / self.spp as f32))
    }

    /// Every pixel's outcome and colour, row by row.
    fn trace_rows(
        &self,
        aovs: Aovs,
        progress: &(dyn Fn(usize) + Sync),
        cancel: Option<&AtomicBool>,
    ) -> Vec<Vec<(Outcome, [f32; 3])>> {
        let (w, h) = (self.camera.width, self.camera.height);
        let pinhole = self.camera.pinhole();
        let done = AtomicUsize::new(0);
        (0..h)
            .into_par_iter()
            .map(|y| {
                if cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
                    return Vec::new();
                }
                let row = (0..w).map(|x| self.pixel(&pinhole, x, y, aovs)).collect();
                progress(done.fetch_add(1, Ordering::Relaxed) + 1);
                row
            })
            .collect()
    }

    /// The frame and its planes from the traced rows.
    fn assemble(&self, aovs: Aovs, rows: Vec<Vec<(Outcome, [f32; 3])>>) -> Frame {
        let (w, h) = (self.camera.width as usize, self.camera.height as usize);
        let (forward, _, _) = self.camera.basis();
        let pixels: Vec<(Outcome, [f32; 3])> = rows.into_iter().flatten().collect();
        let cam = self.camera.position();
        let depth = aovs.depth.then(|| {
            pixels
                .iter()
                .map(|(o, _)| {
                    o.point()
                        .map_or(SKY_DEPTH_M, |p| (p - cam).dot(&forward) as f32)
                })
                .collect()
        });
        let stmap = aovs.stmap.then(|| {
            pixels
                .iter()
                .map(|(o, _)| {
                    self.camera
                        .project(&o.target(&cam))
                        .map(|[px, py]| [(px / w as f64) as f32, (1.0 - py / h as f64) as f32])
                })
                .collect()
        });
        Frame {
            width: w,
            height: h,
            hit_geometry: pixels
                .iter()
                .map(|(o, _)| matches!(o, Outcome::Surface { .. }))
                .collect(),
            color: pixels.into_iter().map(|(_, c)| c).collect(),
            depth,
            stmap,
            view: self.world.view,
        }
    }
}
