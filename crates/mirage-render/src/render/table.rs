//! Path tables: in an altitude-only field every ray's path depends only on its launch
//! elevation, so a frame traces a few per pixel row once and every pixel walks the nearest,
//! turned into its own azimuth; walked as polylines whose chords stay within a quarter of a
//! pixel's footprint of the curve.

use super::SAGITTA_M;
use crate::upright::Upright;
use mirage_core::camera::Camera;
use mirage_core::field::IndexField;
use mirage_core::path::{LightPath, Stop, TraceSettings, trace};
use nalgebra::Vector3;
use rayon::prelude::*;

/// A polyline of a path with how it ended.
pub(super) struct Polyline {
    pub(super) points: Vec<Vector3<f64>>,
    pub(super) stop: Stop,
}

/// The points a trace walks: a polyline's, or a table row's turned to its azimuth, made one at
/// a time as the walk reaches them (most rays stop within their first chords).
pub(super) enum Walk<'t> {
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
    pub(super) fn len(&self) -> usize {
        match self {
            Walk::Line(l) => l.points.len(),
            Walk::Row { row, .. } => row.len(),
        }
    }

    pub(super) fn point(&self, k: usize) -> Vector3<f64> {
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
    pub(super) fn arc(&self, k: usize) -> f64 {
        match self {
            Walk::Line(l) => l.points[..=k]
                .windows(2)
                .map(|w| (w[1] - w[0]).norm())
                .sum(),
            Walk::Row { arcs, .. } => arcs[k],
        }
    }

    pub(super) fn stop(&self) -> Stop {
        match self {
            Walk::Line(l) => l.stop,
            Walk::Row { stop, .. } => *stop,
        }
    }
}

/// Splits every step of `path` so that no chord is farther from the curve than a quarter of
/// the footprint of a pixel of angle `pixel_angle` at its distance, or [`SAGITTA_M`].
pub(super) fn polyline(path: &LightPath<f64>, pixel_angle: f64) -> Polyline {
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
    // The axis's column: where a level camera's rows peak, off the middle with a lens shift.
    let axis = camera.principal_point()[0].clamp(0.0, w);
    for i in 0..=n {
        for (px, py) in [
            (w * i as f64 / n as f64, 0.0),
            (w * i as f64 / n as f64, h),
            (0.0, h * i as f64 / n as f64),
            (w, h * i as f64 / n as f64),
            (w / 2.0, h * i as f64 / n as f64),
            (axis, h * i as f64 / n as f64),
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
    pub(super) frame: Upright,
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
    pub(super) fn row(&self, dir: &Vector3<f64>) -> (Walk<'_>, &[[f64; 2]]) {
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
    pub(super) fn plane_of(&self, points: &[Vector3<f64>]) -> Vec<[f64; 2]> {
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
