//! What a ray that leaves the scene sees, short of the sun and the moon: a latitude–longitude
//! table of radiance (equirectangular, `+y` up, the table's centre looking along `+z`,
//! longitude growing toward `+x`), looked up bilinearly. The analytic sky is tabulated into
//! one once per world, so the CPU renderer and the GPU viewport (which uploads the same
//! texels) show the same sky; an environment map is the same kind of table.

use crate::image_io::Rgb;
use crate::sky::Daylight;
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

/// Why an image cannot be an environment map.
#[derive(Debug, thiserror::Error)]
pub enum EquirectError {
    #[error(
        "{width}×{height} is not an equirectangular (latitude–longitude) map, whose width is twice its height"
    )]
    Shape { width: usize, height: usize },
    #[error("holds {0}, not a radiance")]
    NotRadiance(f32),
}

impl Background {
    /// The physical sky without its sun, tabulated at [`SKY_TABLE`].
    pub fn of_daylight(light: &Daylight) -> Background {
        let (width, height) = SKY_TABLE;
        let texels = (0..width * height)
            .into_par_iter()
            .map(|k| {
                light.radiance_without_sun(&texel_direction(k % width, k / width, width, height))
            })
            .collect();
        Background {
            width,
            height,
            texels,
        }
    }

    /// An environment map: `image` latitude–longitude (2:1, `+y` up, its centre looking
    /// along `+z`), turned `rotate_deg` about `+y` (from `+z` toward `+x`: a column shift,
    /// linear between columns) and scaled by `intensity`. Refuses other shapes and values
    /// that are not finite radiances.
    pub fn from_equirect(
        image: &Rgb,
        rotate_deg: f64,
        intensity: f64,
    ) -> Result<Background, EquirectError> {
        let (w, h) = (image.width, image.height);
        if h == 0 || w != 2 * h {
            return Err(EquirectError::Shape {
                width: w,
                height: h,
            });
        }
        if let Some(p) = image
            .pixels
            .iter()
            .flatten()
            .find(|v| !v.is_finite() || **v < 0.0)
        {
            return Err(EquirectError::NotRadiance(*p));
        }
        // A map turned by θ shows at longitude a what it had at a − θ.
        let shift = rotate_deg.rem_euclid(360.0) / 360.0 * w as f64;
        let (whole, frac) = (shift.floor() as usize, (shift - shift.floor()) as f32);
        let k = intensity as f32;
        let texels = (0..w * h)
            .map(|t| {
                let (i, j) = (t % w, t / w);
                let a = image.pixels[j * w + (i + 2 * w - whole) % w];
                let b = image.pixels[j * w + (i + 2 * w - whole - 1) % w];
                [0, 1, 2].map(|c| (a[c] * (1.0 - frac) + b[c] * frac) * k)
            })
            .collect();
        Ok(Background {
            width: w,
            height: h,
            texels,
        })
    }

    /// This table halved (2×2 box filter) until it is at most `max_width` texels wide.
    pub fn fitting(&self, max_width: usize) -> std::borrow::Cow<'_, Background> {
        let mut table = std::borrow::Cow::Borrowed(self);
        while table.width > max_width.max(2) && table.height >= 2 {
            let (w, h) = (table.width / 2, table.height / 2);
            let t = |i: usize, j: usize| table.texels[j * table.width + i];
            let texels = (0..w * h)
                .map(|k| {
                    let (i, j) = (2 * (k % w), 2 * (k / w));
                    let q = [t(i, j), t(i + 1, j), t(i, j + 1), t(i + 1, j + 1)];
                    [0, 1, 2].map(|c| q.iter().map(|p| p[c]).sum::<f32>() / 4.0)
                })
                .collect();
            table = std::borrow::Cow::Owned(Background {
                width: w,
                height: h,
                texels,
            });
        }
        table
    }

    /// The irradiance this background casts, as the nine spherical-harmonic coefficients
    /// of its radiance already convolved with the cosine lobe (Ramamoorthi & Hanrahan 2001):
    /// [`irradiance`] turns them into `E(n)`. With `below`, the radiance below the horizon
    /// is that instead of the table's (the ground under a sky).
    pub fn irradiance_sh(&self, below: Option<[f32; 3]>) -> [[f32; 3]; 9] {
        let (w, h) = (self.width, self.height);
        let mut sh = [[0.0f64; 3]; 9];
        for j in 0..h {
            // The solid angle of a texel in this row.
            let e = (0.5 - (j as f64 + 0.5) / h as f64) * PI;
            let d_omega = e.cos() * (TAU / w as f64) * (PI / h as f64);
            for i in 0..w {
                let d = texel_direction(i, j, w, h);
                let y = sh_basis(&d);
                let l = match below {
                    Some(b) if d.y < 0.0 => b,
                    _ => self.texels[j * w + i],
                };
                for (k, yk) in y.iter().enumerate() {
                    for c in 0..3 {
                        sh[k][c] += l[c] as f64 * yk * d_omega;
                    }
                }
            }
        }
        // The cosine lobe's bands: π, 2π/3, π/4.
        let band = [
            PI,
            TAU / 3.0,
            TAU / 3.0,
            TAU / 3.0,
            PI / 4.0,
            PI / 4.0,
            PI / 4.0,
            PI / 4.0,
            PI / 4.0,
        ];
        std::array::from_fn(|k| sh[k].map(|v| (v * band[k]) as f32))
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

/// The nine real spherical harmonics up to band 2 at the unit `d`.
pub fn sh_basis(d: &Vector3<f64>) -> [f64; 9] {
    let (x, y, z) = (d.x, d.y, d.z);
    [
        0.282_095,
        0.488_603 * y,
        0.488_603 * z,
        0.488_603 * x,
        1.092_548 * x * y,
        1.092_548 * y * z,
        0.315_392 * (3.0 * z * z - 1.0),
        1.092_548 * x * z,
        0.546_274 * (x * x - y * y),
    ]
}

/// The irradiance `E(n)` on a surface of unit normal `n` from cosine-convolved coefficients
/// ([`Background::irradiance_sh`]); a diffuse surface of albedo ρ then shows `ρ·E/π`.
pub fn irradiance(sh: &[[f32; 3]; 9], n: &Vector3<f64>) -> [f32; 3] {
    let y = sh_basis(n);
    [0, 1, 2].map(|c| {
        sh.iter()
            .zip(&y)
            .map(|(k, yk)| k[c] * *yk as f32)
            .sum::<f32>()
            .max(0.0)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A map of `w × w/2`: `top` above the horizon, `bottom` below.
    fn halves(w: usize, top: [f32; 3], bottom: [f32; 3]) -> Rgb {
        let h = w / 2;
        Rgb {
            width: w,
            height: h,
            pixels: (0..w * h)
                .map(|k| if k / w < h / 2 { top } else { bottom })
                .collect(),
        }
    }

    #[test]
    fn an_environment_lights_as_its_irradiance_and_turns_about_up() {
        // A uniform map of radiance L gives E = πL everywhere.
        let uniform =
            Background::from_equirect(&halves(256, [1.0; 3], [1.0; 3]), 0.0, 2.0).unwrap();
        let sh = uniform.irradiance_sh(None);
        for n in [Vector3::y(), Vector3::x(), -Vector3::z()] {
            let e = irradiance(&sh, &n);
            assert!((e[0] - 2.0 * std::f32::consts::PI).abs() < 0.02, "{e:?}");
        }
        // Red above, green below: a face up sees (nearly) only red, πR; a wall half of each.
        let split =
            Background::from_equirect(&halves(256, [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]), 0.0, 1.0)
                .unwrap();
        let sh = split.irradiance_sh(None);
        let up = irradiance(&sh, &Vector3::y());
        assert!(
            (up[0] / std::f32::consts::PI - 1.0).abs() < 0.1 && up[1] < 0.1 * up[0],
            "{up:?}"
        );
        let wall = irradiance(&sh, &Vector3::z());
        assert!((wall[0] - wall[1]).abs() < 0.02 * wall[0], "{wall:?}");
        // Turned 90°, what was along +z is along +x.
        let w = 64;
        let mut img = halves(w, [0.0; 3], [0.0; 3]);
        img.pixels[(w / 4) * w + w / 2] = [5.0, 0.0, 0.0];
        let at = |b: &Background, d: Vector3<f64>| b.radiance(&d)[0];
        let still = Background::from_equirect(&img, 0.0, 1.0).unwrap();
        let turned = Background::from_equirect(&img, 90.0, 1.0).unwrap();
        let dir = texel_direction(w / 2, w / 4, w, w / 2);
        let turned_dir = Vector3::new(dir.z, dir.y, -dir.x).normalize();
        assert_eq!(at(&still, dir), 5.0);
        assert!((at(&turned, turned_dir) - 5.0).abs() < 1e-4);
        assert!(at(&turned, dir) < 1e-4);
        // Not 2:1, or not radiances: refused.
        let mut bad = halves(64, [1.0; 3], [1.0; 3]);
        bad.width = 48;
        assert!(Background::from_equirect(&bad, 0.0, 1.0).is_err());
        let mut nan = halves(64, [1.0; 3], [1.0; 3]);
        nan.pixels[3] = [f32::NAN, 0.0, 0.0];
        assert!(Background::from_equirect(&nan, 0.0, 1.0).is_err());
    }

    #[test]
    fn the_table_is_the_sky_within_a_texel_and_wraps_in_longitude() {
        let sky = crate::sky::Sky::new(30.0, 40.0).daylight();
        let table = Background::of_daylight(&sky);
        // Texel centres are the sky exactly.
        let d = texel_direction(300, 100, table.width, table.height);
        assert_eq!(table.radiance(&d), sky.radiance_without_sun(&d));
        // Between them, close to it (the sky is smooth away from the sun; a clear sky's
        // glow about the sun is the sharpest of it).
        let mut worst = 0.0f32;
        for k in 0..500 {
            let a = k as f64 * 0.0137;
            let d = Vector3::new(a.sin(), 0.3 * (a * 3.1).sin(), a.cos()).normalize();
            let (got, want) = (table.radiance(&d), sky.radiance_without_sun(&d));
            for c in 0..3 {
                worst = worst.max((got[c] - want[c]).abs() / want[c].max(0.05));
            }
        }
        assert!(worst < 0.015, "{worst}");
        // Across the seam behind the camera (longitude ±180°), no jump.
        let left = table.radiance(&Vector3::new(-1e-6, 0.2, -1.0).normalize());
        let right = table.radiance(&Vector3::new(1e-6, 0.2, -1.0).normalize());
        assert!((0..3).all(|c| (left[c] - right[c]).abs() < 1e-4 * left[c].max(1.0)));
    }
}
