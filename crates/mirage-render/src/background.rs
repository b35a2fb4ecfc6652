//! What a ray that leaves the scene sees, short of the sun and the moon: a latitude–longitude
//! table of radiance (equirectangular, `+y` up, the table's centre looking along `+z`,
//! longitude growing toward `+x`), looked up bilinearly. The analytic sky is tabulated into
//! one once per world, so the CPU renderer and the GPU viewport (which uploads the same
//! texels) show the same sky; an environment map is the same kind of table.

use crate::sky::Sky;
use nalgebra::Vector3;
use rayon::prelude::*;
use std::f64::consts::{PI, TAU};

/// Size of the tabulated analytic sky, texels (longitude, latitude): a texel is 0.35°, well
/// under the sky's smallest feature (the glow beside the sun).
pub const SKY_TABLE: (usize, usize) = (1024, 512);

/// A latitude–longitude table of linear-RGB radiance.
#[derive(Clone, Debug, PartialEq)]
pub struct Background {
    pub width: usize,
    pub height: usize,
    /// Row-major from the top (the zenith) and the left (longitude −180°, looking along `−z`).
    pub texels: Vec<[f32; 3]>,
}

/// The unit direction at the centre of texel `(i, j)` of a `width × height` table.
pub fn texel_direction(i: usize, j: usize, width: usize, height: usize) -> Vector3<f64> {
    let a = ((i as f64 + 0.5) / width as f64 - 0.5) * TAU;
    let e = (0.5 - (j as f64 + 0.5) / height as f64) * PI;
    Vector3::new(e.cos() * a.sin(), e.sin(), e.cos() * a.cos())
}

impl Background {
    /// The analytic sky without its sun, tabulated at [`SKY_TABLE`].
    pub fn of_sky(sky: &Sky) -> Background {
        let (width, height) = SKY_TABLE;
        let texels = (0..width * height)
            .into_par_iter()
            .map(|k| {
                sky.radiance_without_sun(&texel_direction(k % width, k / width, width, height))
            })
            .collect();
        Background {
            width,
            height,
            texels,
        }
    }

    /// The radiance toward the unit `dir`: bilinear, wrapping in longitude and clamped at the
    /// poles.
    pub fn radiance(&self, dir: &Vector3<f64>) -> [f32; 3] {
        let (w, h) = (self.width, self.height);
        let u = dir.x.atan2(dir.z) / TAU + 0.5;
        let v = 0.5 - dir.y.clamp(-1.0, 1.0).asin() / PI;
        let x = u * w as f64 - 0.5;
        let y = (v * h as f64 - 0.5).clamp(0.0, (h - 1) as f64);
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = ((x - x0) as f32, (y - y0) as f32);
        let col = |i: f64| (i as i64).rem_euclid(w as i64) as usize;
        let (i0, i1) = (col(x0), col(x0 + 1.0));
        let j0 = y0 as usize;
        let j1 = (j0 + 1).min(h - 1);
        let t = |i: usize, j: usize| self.texels[j * w + i];
        let (a, b, c, d) = (t(i0, j0), t(i1, j0), t(i0, j1), t(i1, j1));
        [0, 1, 2].map(|k| {
            let top = a[k] + (b[k] - a[k]) * fx;
            let bottom = c[k] + (d[k] - c[k]) * fx;
            top + (bottom - top) * fy
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_is_the_sky_within_a_texel_and_wraps_in_longitude() {
        let sky = Sky::new(30.0, 40.0, 3.0);
        let table = Background::of_sky(&sky);
        // Texel centres are the sky exactly.
        let d = texel_direction(300, 100, table.width, table.height);
        assert_eq!(table.radiance(&d), sky.radiance_without_sun(&d));
        // Between them, close to it (the sky is smooth away from the sun).
        let mut worst = 0.0f32;
        for k in 0..500 {
            let a = k as f64 * 0.0137;
            let d = Vector3::new(a.sin(), 0.3 * (a * 3.1).sin(), a.cos()).normalize();
            let (got, want) = (table.radiance(&d), sky.radiance_without_sun(&d));
            for c in 0..3 {
                worst = worst.max((got[c] - want[c]).abs() / want[c].max(0.05));
            }
        }
        assert!(worst < 0.01, "{worst}");
        // Across the seam behind the camera (longitude ±180°), no jump.
        let left = table.radiance(&Vector3::new(-1e-6, 0.2, -1.0).normalize());
        let right = table.radiance(&Vector3::new(1e-6, 0.2, -1.0).normalize());
        assert!((0..3).all(|c| (left[c] - right[c]).abs() < 1e-4));
    }
}
