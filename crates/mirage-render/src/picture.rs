//! Measures of how a rendered picture holds up, shared by the tests and the
//! `picture-metrics` example: banding across rows, the sun against its sky, how the sky's
//! colour runs with height, and a shadow's depth.

use crate::render::{Frame, Outcome, Renderer};
use crate::spectrum::luminance;
use crate::world::World;
use mirage_core::camera::Camera;
use mirage_core::scene::Scene;

/// The mean luminance of each of `rows` of `frame`.
pub fn row_means(frame: &Frame, rows: std::ops::Range<usize>) -> Vec<f64> {
    rows.map(|y| {
        let row = &frame.color[y * frame.width..(y + 1) * frame.width];
        row.iter().map(|c| luminance(*c)).sum::<f64>() / frame.width as f64
    })
    .collect()
}

/// Banding over `rows`: the mean absolute second difference of the row means over their
/// mean (a smooth gradient scores 0, rows alternating by ±x % score about 4x %).
pub fn banding(frame: &Frame, rows: std::ops::Range<usize>) -> f64 {
    let m = row_means(frame, rows);
    if m.len() < 3 {
        return 0.0;
    }
    let mean = m.iter().sum::<f64>() / m.len() as f64;
    let second: f64 = m
        .windows(3)
        .map(|w| (w[0] - 2.0 * w[1] + w[2]).abs())
        .sum::<f64>()
        / (m.len() - 2) as f64;
    second / mean.max(1e-12)
}

/// The ratio of the mean vertical to the mean horizontal difference of neighbouring pixels'
/// luminance over `rows` (1 for isotropic texture, large for horizontal stripes).
pub fn anisotropy(frame: &Frame, rows: std::ops::Range<usize>) -> f64 {
    let w = frame.width;
    let l = |x: usize, y: usize| luminance(frame.color[y * w + x]);
    let (mut v, mut h, mut n) = (0.0, 0.0, 0usize);
    for y in rows.start..rows.end.saturating_sub(1) {
        for x in 0..w - 1 {
            v += (l(x, y + 1) - l(x, y)).abs();
            h += (l(x + 1, y) - l(x, y)).abs();
            n += 1;
        }
    }
    if n == 0 { 1.0 } else { v / h.max(1e-12) }
}

/// The median of `values` (0 for none).
pub fn median(mut values: Vec<f64>) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    values.sort_by(f64::total_cmp);
    values[values.len() / 2]
}

/// The sky through `camera`'s straight view of `scene` (in `world`), shaded at each pixel's
/// centre.
pub struct SkyRows {
    /// The brightest luminance on the sun's disk (0 where it is out of view).
    pub sun_peak: f64,
    /// The luminance of every other pixel that shows the sky.
    pub sky: Vec<f64>,
    /// Blue over red, per row (from the top) that shows sky besides the sun.
    pub blue_over_red: Vec<(usize, f64)>,
}

/// [`SkyRows`] of `camera`'s straight view of `scene`.
pub fn sky_rows(world: &World, scene: &Scene, camera: Camera) -> SkyRows {
    let r = Renderer::of_scene(world, scene, camera, true);
    let pinhole = camera.pinhole();
    let mut rows = SkyRows {
        sun_peak: 0.0,
        sky: Vec::new(),
        blue_over_red: Vec::new(),
    };
    for y in 0..camera.height as usize {
        let (mut red, mut blue) = (0.0, 0.0);
        for x in 0..camera.width as usize {
            let d = pinhole.direction(x as f64 + 0.5, y as f64 + 0.5);
            if let Outcome::Sky { direction } = r.trace_direction(&d) {
                let c = r.shade(&Outcome::Sky { direction });
                let l = luminance(c);
                if world.light.sun_radiance(&direction).is_some() {
                    rows.sun_peak = rows.sun_peak.max(l);
                } else {
                    rows.sky.push(l);
                    red += c[0] as f64;
                    blue += c[2] as f64;
                }
            }
        }
        if red > 0.0 {
            rows.blue_over_red.push((y, blue / red));
        }
    }
    rows
}
