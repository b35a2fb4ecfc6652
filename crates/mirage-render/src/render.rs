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
use crate::sunlight;
use crate::upright::Upright;
use crate::view::ViewTransform;
use crate::world::{Ground, Seen, World};
use mirage_core::camera::{Camera, Pinhole};
use mirage_core::earth::Earth;
use mirage_core::field::turbulence::Bend;
use mirage_core::field::{IndexField, Turbulence};
use mirage_core::path::{LightPath, Stop, TraceSettings, trace};
use mirage_core::scene::{MAX_SPP, Scene};
use nalgebra::Vector3;
use rayon::prelude::*;
use std::borrow::Cow;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// Largest distance of a walked chord from the integrated curve, metres.
pub const SAGITTA_M: f64 = 0.005;
/// The sine of the shallowest grazing angle a pixel's footprint on the ground is drawn out
/// for (at 0.006° the footprint is 10⁴ times the pixel's width: every pattern is its mean).
pub const MIN_GRAZING_SIN: f64 = 1e-4;
/// How far a shadow ray looks for what hides the sun, m.
pub const SHADOW_REACH_M: f64 = 20_000.0;
/// How far a sky-occlusion ray looks, m: what is farther hides too little sky to matter.
pub const OCCLUSION_REACH_M: f64 = 30.0;
/// Depth written where a ray sees sky, metres.
pub const SKY_DEPTH_M: f32 = 1e10;

/// Which optional image planes to produce.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Aovs {
    pub depth: bool,
    pub stmap: bool,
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

/// A polyline of a path with how it ended.
struct Polyline {
    points: Vec<Vector3<f64>>,
    stop: Stop,
}

/// The points a trace walks: a polyline's, or a table row's turned to its azimuth, made one at
/// a time as the walk reaches them (most rays stop within their first chords).
enum Walk<'t> {
    Line(Polyline),
    Row {
        frame: &'t Upright,
        horizontal: Vector3<f64>,
        /// Distances out and heights in the upright frame.
        row: &'t [[f64; 2]],
        /// The arc length at each point.
        arcs: &'t [f64],
        stop: Stop,
    },
}

impl Walk<'_> {
    fn len(&self) -> usize {
        match self {
            Walk::Line(l) => l.points.len(),
            Walk::Row { row, .. } => row.len(),
        }
    }

    fn point(&self, k: usize) -> Vector3<f64> {
        match self {
            Walk::Line(l) => l.points[k],
            Walk::Row {
                frame,
                horizontal,
                row,
                ..
            } => frame.point(horizontal, row[k][0], row[k][1]),
        }
    }

    /// The arc length at point `k` (summed for a polyline: a walk asks once, where it ends).
    fn arc(&self, k: usize) -> f64 {
        match self {
            Walk::Line(l) => l.points[..=k]
                .windows(2)
                .map(|w| (w[1] - w[0]).norm())
                .sum(),
            Walk::Row { arcs, .. } => arcs[k],
        }
    }

    fn stop(&self) -> Stop {
        match self {
            Walk::Line(l) => l.stop,
            Walk::Row { stop, .. } => *stop,
        }
    }
}

/// Splits every step of `path` so that no chord is farther from the curve than a quarter of
/// the footprint of a pixel of angle `pixel_angle` at its distance, or [`SAGITTA_M`].
fn polyline(path: &LightPath<f64>, pixel_angle: f64) -> Polyline {
    let mut points = vec![path.samples[0].x];
    for k in 0..path.samples.len() - 1 {
        let (a, b) = (&path.samples[k], &path.samples[k + 1]);
        let len = b.s_m - a.s_m;
        let turn = a.tangent().dot(&b.tangent()).clamp(-1.0, 1.0).acos();
        let tolerance = (0.25 * pixel_angle * a.s_m).max(SAGITTA_M);
        let pieces = if path.smooth {
            ((len * turn / 8.0 / tolerance).sqrt().ceil() as usize).clamp(1, 256)
        } else {
            1
        };
        for i in 1..=pieces {
            points.push(path.position_in_segment(k, i as f64 / pieces as f64));
        }
    }
    let cam = path.samples[0].x;
    Polyline {
        points: simplify(&points, |p| {
            (0.25 * pixel_angle * (p - cam).norm()).max(SAGITTA_M)
        }),
        stop: path.stop,
    }
}

/// Douglas–Peucker: drops the points whose removal moves the polyline by less than
/// `tolerance(point)`, so nearly straight stretches are walked as one chord.
fn simplify(
    points: &[Vector3<f64>],
    tolerance: impl Fn(&Vector3<f64>) -> f64,
) -> Vec<Vector3<f64>> {
    let mut keep = vec![false; points.len()];
    keep[0] = true;
    keep[points.len() - 1] = true;
    let mut stack = vec![(0, points.len() - 1)];
    while let Some((a, b)) = stack.pop() {
        let (pa, pb) = (points[a], points[b]);
        let far = (a + 1..b)
            .map(|i| {
                (
                    i,
                    mirage_core::pairs::point_segment_distance(&points[i], &pa, &pb).0
                        / tolerance(&points[i]),
                )
            })
            .max_by(|x, y| x.1.total_cmp(&y.1));
        if let Some((i, ratio)) = far
            && ratio > 1.0
        {
            keep[i] = true;
            stack.push((a, i));
            stack.push((i, b));
        }
    }
    points
        .iter()
        .zip(keep)
        .filter(|(_, k)| *k)
        .map(|(p, _)| *p)
        .collect()
}

/// The launch elevations a path table holds for a camera: those its pixels span, four per
/// pixel row, with a row of margin either side.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LaunchElevations {
    /// The lowest elevation, radians.
    pub first: f64,
    /// Between rows, radians.
    pub step: f64,
    pub count: usize,
}

/// The lowest and highest elevations (radians, above the plane normal to `up`) that
/// `camera`'s pixels look at: its edges and centre column sampled at 17 points each.
pub fn elevation_span(camera: &Camera, up: &Vector3<f64>) -> (f64, f64) {
    let (w, h) = (camera.width as f64, camera.height as f64);
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    let n = 16;
    for i in 0..=n {
        for (px, py) in [
            (w * i as f64 / n as f64, 0.0),
            (w * i as f64 / n as f64, h),
            (0.0, h * i as f64 / n as f64),
            (w, h * i as f64 / n as f64),
            (w / 2.0, h * i as f64 / n as f64),
        ] {
            let e = camera.direction(px, py).dot(up).clamp(-1.0, 1.0).asin();
            lo = lo.min(e);
            hi = hi.max(e);
        }
    }
    (lo, hi)
}

impl LaunchElevations {
    /// The elevations above the plane normal to `up`.
    pub fn of(camera: &Camera, up: &Vector3<f64>) -> LaunchElevations {
        let (lo, hi) = elevation_span(camera, up);
        let step = 1.0 / camera.focal_px() / 4.0;
        LaunchElevations {
            first: lo - step,
            step,
            count: (((hi - lo) / step).ceil() as usize + 3).min(200_000),
        }
    }
}

/// Paths of one frame, tabulated by launch elevation, in the `(distance, height)` plane of
/// the camera's upright frame.
pub struct PathTable {
    frame: Upright,
    elevation0: f64,
    step: f64,
    paths: Vec<Vec<[f64; 2]>>,
    /// Each path's arc length at each of its points.
    arcs: Vec<Vec<f64>>,
    stops: Vec<Stop>,
}

impl PathTable {
    /// Tabulates the elevations that `camera`'s pixels span, four per pixel row. Beyond the
    /// horizontal distance `reach_m` (where no geometry is) each path keeps only its first
    /// point and its end, which carry where it meets the ground or which way it leaves.
    pub fn new(
        field: &IndexField,
        params: &[f64],
        settings: &TraceSettings,
        camera: &Camera,
        reach_m: f64,
    ) -> PathTable {
        let frame = Upright::of(&field.earth, &camera.position());
        let LaunchElevations {
            first: elevation0,
            step,
            count,
        } = LaunchElevations::of(camera, &frame.up);
        let pixel_angle = 1.0 / camera.focal_px();
        let plane = |p: &Vector3<f64>| {
            let ([_, d], h) = frame.local(p);
            [d, h]
        };
        let traced: Vec<(Vec<[f64; 2]>, Stop)> = (0..count)
            .into_par_iter()
            .map(|i| {
                let e = elevation0 + step * i as f64;
                let dir = frame.up * e.sin() + frame.north * e.cos();
                match trace::<f64>(field, params, &frame.origin, &dir, settings) {
                    Ok(path) => {
                        let line = polyline(&path, pixel_angle);
                        let inside = line
                            .points
                            .iter()
                            .take_while(|p| plane(p)[0] <= reach_m)
                            .count();
                        let mut pts: Vec<[f64; 2]> =
                            line.points.iter().take(inside + 1).map(plane).collect();
                        if inside + 1 < line.points.len() {
                            let end = line.points[line.points.len() - 1];
                            let before = line.points[line.points.len() - 2];
                            // Keep the final direction: the last point, preceded by a point on
                            // the last chord's line.
                            let dir = (end - before).normalize();
                            pts.push(plane(&(end - dir * 1.0)));
                            pts.push(plane(&end));
                        }
                        (pts, line.stop)
                    }
                    // A field broken along this path renders it as sky from the camera.
                    Err(_) => (vec![[0.0, 0.0], [e.cos(), e.sin()]], Stop::Length),
                }
            })
            .collect();
        let (paths, stops): (Vec<Vec<[f64; 2]>>, Vec<Stop>) = traced.into_iter().unzip();
        // A row's chords keep their lengths when it is turned to an azimuth.
        let arcs = paths
            .iter()
            .map(|row| {
                let mut s = 0.0;
                std::iter::once(0.0)
                    .chain(row.windows(2).map(|w| {
                        let (dd, dh) = (w[1][0] - w[0][0], w[1][1] - w[0][1]);
                        s += (dd * dd + dh * dh).sqrt();
                        s
                    }))
                    .collect()
            })
            .collect();
        PathTable {
            frame,
            elevation0,
            step,
            paths,
            arcs,
            stops,
        }
    }

    /// The path for a launch direction from the camera: its row turned to the direction's
    /// azimuth, and the row's distances out and heights in the upright frame.
    fn row(&self, dir: &Vector3<f64>) -> (Walk<'_>, &[[f64; 2]]) {
        let (e, horizontal) = self.frame.split(dir);
        // The nearest row: `+ 0.5` and truncation rather than `round`, which is a call into
        // libm on this target and cost a tenth of the walk.
        let i =
            (((e - self.elevation0) / self.step + 0.5).max(0.0) as usize).min(self.paths.len() - 1);
        let walk = Walk::Row {
            frame: &self.frame,
            horizontal,
            row: &self.paths[i],
            arcs: &self.arcs[i],
            stop: self.stops[i],
        };
        (walk, &self.paths[i])
    }

    /// Points' distances out and heights in the upright frame, as the table keeps its own.
    fn plane_of(&self, points: &[Vector3<f64>]) -> Vec<[f64; 2]> {
        points
            .iter()
            .map(|p| {
                let ([x, z], y) = self.frame.local(p);
                // Not `hypot`: libm's guards against overflow cost more than the screen saves.
                [(x * x + z * z).sqrt(), y]
            })
            .collect()
    }
}

/// Grid spacing of the shimmer's bends, pixels: eddies span tens of pixels at the distances
/// where shimmer shows, so their bending is smooth across four.
pub const SHIMMER_GRID_PX: u32 = 4;
/// Integration steps of each grid ray's bend.
pub const SHIMMER_SAMPLES: usize = 48;
/// Pieces the bent stretch of a path is walked in at least.
const SHIMMER_PIECES: f64 = 6.0;
/// A bend that moves nothing by more than this part of a pixel is not walked.
const SHIMMER_INVISIBLE_PX: f64 = 0.01;

/// The heat shimmer of a frame: the first-order bends ([`Turbulence::bend`]) of the mean paths
/// through a grid of image points every [`SHIMMER_GRID_PX`], interpolated for every sample
/// between them.
struct Shimmer {
    camera: Camera,
    cols: usize,
    rows: usize,
    bends: Vec<Bend>,
}

impl Shimmer {
    /// The bends of `table`'s mean paths for the grid's directions.
    fn new(turbulence: &Turbulence, earth: &Earth, camera: &Camera, table: &PathTable) -> Shimmer {
        let g = SHIMMER_GRID_PX;
        let cols = (camera.width / g + 2) as usize;
        let rows = (camera.height / g + 2) as usize;
        let pinhole = camera.pinhole();
        let bends = (0..cols * rows)
            .into_par_iter()
            .map(|k| {
                let (i, j) = ((k % cols) as u32, (k / cols) as u32);
                let dir = pinhole.direction((i * g) as f64, (j * g) as f64);
                let (row, _) = table.row(&dir);
                let points: Vec<_> = (0..row.len()).map(|k| row.point(k)).collect();
                turbulence.bend(earth, &points, SHIMMER_SAMPLES, f64::INFINITY)
            })
            .collect();
        Shimmer {
            camera: *camera,
            cols,
            rows,
            bends,
        }
    }

    /// `line` bent by the shimmer of the grid rays around image point `[px, py]`, with the
    /// largest angle the bend moves a point by as seen from the camera; `None` where that is
    /// too small to show.
    fn bend(&self, line: &Walk, [px, py]: [f64; 2]) -> Option<(Polyline, f64)> {
        let g = SHIMMER_GRID_PX as f64;
        let fx = (px / g).clamp(0.0, (self.cols - 1) as f64 - 1e-9);
        let fy = (py / g).clamp(0.0, (self.rows - 1) as f64 - 1e-9);
        let (i, j) = (fx as usize, fy as usize);
        let (wx, wy) = (fx - i as f64, fy - j as f64);
        let node = |di: usize, dj: usize| &self.bends[(j + dj) * self.cols + i + di];
        let corners = [
            (node(0, 0), (1.0 - wx) * (1.0 - wy)),
            (node(1, 0), wx * (1.0 - wy)),
            (node(0, 1), (1.0 - wx) * wy),
            (node(1, 1), wx * wy),
        ];
        let span = corners.iter().map(|c| c.0.span_m()).fold(0.0, f64::max);
        let angle = corners.iter().map(|c| c.0.max_angle()).fold(0.0, f64::max);
        if span == 0.0 || angle * self.camera.focal_px() < SHIMMER_INVISIBLE_PX {
            return None;
        }
        let at = |s: f64| {
            corners
                .iter()
                .fold(Vector3::zeros(), |acc, (b, w)| acc + b.at(s) * *w)
        };
        let piece = span / SHIMMER_PIECES;
        // Room for every chord, and the pieces the bent stretch adds to them.
        let mut points = Vec::with_capacity(line.len() + 2 * SHIMMER_PIECES as usize);
        let mut a = line.point(0);
        points.push(a);
        let mut s = 0.0;
        for k in 1..line.len() {
            let b = line.point(k);
            let len = (b - a).norm();
            let inside = (span - s).clamp(0.0, len);
            let n = ((inside / piece).ceil() as usize).clamp(1, 64);
            for i in 1..=n {
                let t = i as f64 / n as f64;
                points.push(a + (b - a) * t + at(s + len * t));
            }
            s += len;
            a = b;
        }
        Some((
            Polyline {
                points,
                stop: line.stop(),
            },
            angle,
        ))
    }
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
    /// Whether surfaces trace shadow and sky-occlusion rays (on unless
    /// [`Renderer::with_shadows`] turns them off, as the GPU renderer draws none).
    pub shadows: bool,
    rays: Rays,
    shimmer: Option<Shimmer>,
    /// Where paths walk several chords in their launch azimuth's vertical plane, or near it
    /// (path tables, bent by a shimmer or not): the azimuths that hold triangles.
    azimuths: Option<Azimuths>,
}

/// Samples per pixel of final renders (`mirage render`, `demo`, the editor's export) where
/// neither the command nor the scene sets them; the editor's moving view takes one.
pub const DEFAULT_SPP: u32 = 4;

/// The radical inverse of `i` in base 2 (van der Corput).
fn radical_inverse(i: u32) -> f64 {
    i.reverse_bits() as f64 / (1u64 << 32) as f64
}

/// A per-pixel offset in `[0, 1)²` from the pixel's coordinates (a hash), fixed from frame
/// to frame so that a sequence does not crawl.
fn pixel_rotation(x: u32, y: u32) -> [f64; 2] {
    let mut h = (x as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (y as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
    h ^= h >> 31;
    h = h.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    h ^= h >> 29;
    [
        (h >> 40) as f64 / (1u64 << 24) as f64,
        (h & 0xFF_FFFF) as f64 / (1u64 << 24) as f64,
    ]
}

/// Where pixel `(x, y)`'s `spp` samples fall inside it, in `[0, 1)²`: the Hammersley set
/// (stratified in both axes for powers of two) turned by the pixel's own offset
/// (Cranley–Patterson), so neighbouring pixels do not share a pattern. A single sample is the
/// pixel's centre.
pub fn sample_offsets(spp: u32, x: u32, y: u32) -> impl Iterator<Item = [f64; 2]> {
    let turn = pixel_rotation(x, y);
    (0..spp).map(move |i| {
        if spp == 1 {
            return [0.5, 0.5];
        }
        let p = [(i as f64 + 0.5) / spp as f64, radical_inverse(i)];
        [0, 1].map(|k| (p[k] + turn[k]).fract())
    })
}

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
            (Some(t), Rays::Table(table)) => Some(Shimmer::new(t, &field.earth, &camera, table)),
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
            shadows: true,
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

    /// The same renderer with or without shadows and sky occlusion (without: every surface
    /// sees the whole sun and sky, as on the GPU).
    pub fn with_shadows(mut self, shadows: bool) -> Renderer<'a> {
        self.shadows = shadows;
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
                    s.bend(&row, px)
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
        } else {
            Outcome::Sky { direction: last }
        }
    }

    /// The colour an outcome shows to a sample at `offset` in its pixel (`[0.5, 0.5]` its
    /// centre): a plate's where the world is one (see [`crate::plate::PlateImage::sample`]),
    /// else its shading.
    fn shade_sample(&self, outcome: &Outcome, offset: [f64; 2]) -> [f32; 3] {
        match &self.world.plate {
            Some(plate) => {
                let scale = [
                    plate.camera.width as f64 / self.camera.width as f64,
                    plate.camera.height as f64 / self.camera.height as f64,
                ];
                plate.sample(outcome, [0, 1].map(|k| (offset[k] - 0.5) * scale[k]))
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

    /// How much of the sun and the sky a point with normal `n` sees, from the pixel
    /// sample `offset`: a shadow ray to a point of the sun's disk, and one cosine-weighted
    /// ray of the sky (at one sample per pixel: a hard shadow and no occlusion, which one
    /// ray would make noise of).
    fn seen(&self, point: &Vector3<f64>, n: &Vector3<f64>, offset: [f64; 2]) -> Seen {
        let world = self.world;
        if !self.shadows || !world.casts_shadows() || world.environment || world.plate.is_some() {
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
            (!world.occluded(point, n, &dir, SHADOW_REACH_M)) as u8 as f32
        };
        let sky = if self.spp > 1 {
            // Another stratum of the same samples: the axes swapped and shifted by the
            // golden ratio's fractions, so the sun's and the sky's rays do not align.
            let u = [
                (offset[1] + 0.618_034).fract(),
                (offset[0] + 0.414_214).fract(),
            ];
            let dir = sunlight::cosine_sample(n, u);
            (!world.occluded(point, n, &dir, OCCLUSION_REACH_M)) as u8 as f32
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
                let seen = self.seen(&point, &n, offset);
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
                let seen = self.seen(&point, &Vector3::y(), offset);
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
