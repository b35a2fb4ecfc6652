//! The heat shimmer: the first-order bends of the mean paths through a grid of image points,
//! interpolated for every sample between them.

use super::table::{PathTable, Polyline, Walk};
use mirage_core::camera::Camera;
use mirage_core::earth::Earth;
use mirage_core::field::Turbulence;
use mirage_core::field::turbulence::Bend;
use nalgebra::Vector3;
use rayon::prelude::*;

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
pub(super) struct Shimmer {
    camera: Camera,
    cols: usize,
    rows: usize,
    bends: Vec<Bend>,
}

impl Shimmer {
    /// The bends of `table`'s mean paths for the grid's directions.
    pub(super) fn new(
        turbulence: &Turbulence,
        earth: &Earth,
        camera: &Camera,
        table: &PathTable,
    ) -> Shimmer {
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
    pub(super) fn bend(&self, line: &Walk, [px, py]: [f64; 2]) -> Option<(Polyline, f64)> {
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
