//! The sun, the moon and the daylight they make: a [`Sky`] names where the sun and the moon
//! are and how hazy the air is; its [`Daylight`] is what that light is, computed once per
//! world from the physical atmosphere ([`crate::atmosphere`]) in the renderer's units
//! (linear Rec.709, nits; see [`crate::spectrum`]):
//! - the sky's radiance in every direction (the sky-view table);
//! - the sun's disk: the extraterrestrial irradiance over the disk's solid angle,
//!   limb-darkened, times the transmittance of the air along the direction the pixel's own
//!   ray leaves the scene in, tabulated by that direction's elevation. A ray bent by the
//!   scene's field sees the disk through the air its own path crosses, so a flattened or
//!   stacked sun is coloured and dimmed band by band as its light came lower;
//! - the sun's direct irradiance at the ground, and the haze.
//!
//! # References
//! - A. N. Cox (ed.), "Allen's Astrophysical Quantities", 4th ed., 2000: the sun's angular
//!   radius and its linear limb-darkening coefficient in the visible.

use crate::atmosphere::{Atmosphere, BOTTOM_M, Densities, Haze, SkyView, VIEW_HEIGHT_M};
use crate::sunlight::SUN_RADIUS_DEG;
use nalgebra::Vector3;

/// The sun disk's solid angle, sr.
pub fn sun_solid_angle() -> f64 {
    std::f64::consts::TAU * (1.0 - SUN_RADIUS_DEG.to_radians().cos())
}

/// Angular radius of the moon disk, degrees (its mean apparent radius).
pub const MOON_RADIUS_DEG: f64 = 0.259;
/// Linear Rec.709 radiance of the full moon's disk, nits: a luminance of 2 500 cd/m²
/// (the full moon's mean), a little warmer than white.
pub const MOON_RADIANCE: [f32; 3] = [2590.0, 2494.0, 2297.0];

/// The linear limb-darkening coefficient `u` of the sun in the visible (Cox 2000): the limb
/// is `1 − u` as bright as the centre.
pub const LIMB_DARKENING: f64 = 0.6;

/// Entries of the sun-disk table, spaced in `√sin(elevation)` from the horizon up.
pub const SUN_TABLE: usize = 64;

/// Inside the sun's disk (`cos_angle` the cosine from its centre), the limb darkening
/// `1 − u(1 − μ)` with `μ = √(1 − (θ/θ_sun)²)`; `None` outside.
pub fn sun_disk(cos_angle: f64) -> Option<f64> {
    let radius = SUN_RADIUS_DEG.to_radians();
    if cos_angle <= radius.cos() {
        return None;
    }
    let theta = cos_angle.min(1.0).acos();
    let mu = (1.0 - (theta / radius).powi(2)).max(0.0).sqrt();
    Some(1.0 - LIMB_DARKENING * (1.0 - mu))
}

/// The unit vector at `elevation_deg` above the horizon and `azimuth_deg` from `+z` toward
/// `+x`.
pub fn direction(elevation_deg: f64, azimuth_deg: f64) -> Vector3<f64> {
    let (e, a) = (elevation_deg.to_radians(), azimuth_deg.to_radians());
    Vector3::new(e.cos() * a.sin(), e.sin(), e.cos() * a.cos())
}

/// Where the sun and the moon are, and what the air holds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sky {
    /// Unit vector toward the sun.
    pub sun: Vector3<f64>,
    /// Unit vector the sun's light arrives from at the ground: the sun's own direction
    /// unless the scene's field bends it ([`crate::sunlight::light_direction`]).
    pub light: Vector3<f64>,
    /// Unit vector toward the moon, if the scene has one (in front of the sky, behind the
    /// sun).
    pub moon: Option<Vector3<f64>>,
    /// The air's molecules, aerosols and ozone ([`Densities`]).
    pub air: Densities,
}

impl Sky {
    /// A sun at `elevation_deg` above the horizon and `azimuth_deg` from `+z` toward `+x`, in
    /// the air of a very clear day ([`Densities::default`]).
    pub fn new(elevation_deg: f64, azimuth_deg: f64) -> Sky {
        let sun = direction(elevation_deg, azimuth_deg);
        Sky {
            sun,
            light: sun,
            moon: None,
            air: Densities::default(),
        }
    }

    /// The light of this sky, computed from the atmosphere.
    pub fn daylight(&self) -> Daylight {
        Daylight::new(self)
    }
}

/// The light of a [`Sky`], tabulated.
#[derive(Clone, Debug)]
pub struct Daylight {
    pub sky: Sky,
    /// The sky's radiance by direction.
    pub view: SkyView,
    /// The sun disk's radiance at its centre, nits, by the `√sin` of the elevation its ray
    /// leaves in (`k/(SUN_TABLE − 1)`).
    pub sun_disk: [[f32; 3]; SUN_TABLE],
    /// The sun's direct irradiance at the ground on a surface facing it, lux (Rec.709).
    pub sun_irradiance: [f32; 3],
    /// Aerial perspective.
    pub haze: Haze,
}

impl Daylight {
    /// Tabulates the light of `sky`.
    pub fn new(sky: &Sky) -> Daylight {
        let air = Atmosphere::new(&sky.air);
        // The air is lit by the light as it arrives near the ground.
        let mu_s = sky.light.y.clamp(-1.0, 1.0);
        let r = BOTTOM_M + VIEW_HEIGHT_M;
        // The centre's radiance: the disk's mean (the irradiance over its solid angle) over
        // the limb darkening's mean, 1 − u/3.
        let centre = 1.0 / (sun_solid_angle() * (1.0 - LIMB_DARKENING / 3.0));
        let sun_disk = std::array::from_fn(|k| {
            let x = k as f64 / (SUN_TABLE - 1) as f64;
            air.sunlit_rgb(&air.to_space(r, x * x))
                .map(|c| (c * centre).max(0.0) as f32)
        });
        let sun_irradiance = air
            .sunlit_rgb(&air.sunlight(r, mu_s))
            .map(|c| c.max(0.0) as f32);
        Daylight {
            sky: *sky,
            view: air.sky_view(mu_s.asin()),
            sun_disk,
            sun_irradiance,
            haze: air.haze(mu_s),
        }
    }

    /// The sky's radiance toward `dir` (unit) without the sun and the moon: what the table
    /// holds above the horizon, the horizon's below it.
    pub fn radiance_without_sun(&self, dir: &Vector3<f64>) -> [f32; 3] {
        let e = dir.y.clamp(0.0, 1.0).asin();
        let s = &self.sky.sun;
        let phi = dir.x.atan2(dir.z) - s.x.atan2(s.z);
        self.view.at(e, phi)
    }

    /// The sun disk's radiance toward `dir` (unit), limb-darkened and seen through the air
    /// along `dir`; `None` outside the disk.
    pub fn sun_radiance(&self, dir: &Vector3<f64>) -> Option<[f32; 3]> {
        let limb = sun_disk(dir.dot(&self.sky.sun))? as f32;
        let x = dir.y.clamp(0.0, 1.0).sqrt() * (SUN_TABLE - 1) as f64;
        let k = (x as usize).min(SUN_TABLE - 2);
        let f = (x - k as f64) as f32;
        let (a, b) = (self.sun_disk[k], self.sun_disk[k + 1]);
        Some(std::array::from_fn(|c| {
            (a[c] * (1.0 - f) + b[c] * f) * limb
        }))
    }

    /// The moon's radiance toward `dir` (unit) if it is in its disk.
    pub fn moon_radiance(&self, dir: &Vector3<f64>) -> Option<[f32; 3]> {
        self.sky
            .moon
            .filter(|m| dir.dot(m) > MOON_RADIUS_DEG.to_radians().cos())
            .map(|_| MOON_RADIANCE)
    }

    /// The sun's radiance toward `dir` (unit) if it is in its disk, else the moon's if in
    /// its; `None` for sky.
    pub fn disk_radiance(&self, dir: &Vector3<f64>) -> Option<[f32; 3]> {
        self.sun_radiance(dir).or_else(|| self.moon_radiance(dir))
    }

    /// The sun disk's mean radiance along the sun's own direction (its direct irradiance
    /// over its solid angle): what a glossy surface mirrors of it.
    pub fn sun_mean_radiance(&self) -> [f32; 3] {
        let omega = sun_solid_angle() as f32;
        self.sun_irradiance.map(|e| e / omega)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sunset_sky_turns_from_red_at_the_horizon_to_blue_overhead() {
        // The sunset demo's sky: the sun 0.3° below the horizon, clear air. Blue over red by
        // elevation, at the sun's azimuth and opposite it.
        let daylight = Sky::new(-0.3, 0.0).daylight();
        let ratios = |azimuth: f64| -> Vec<f64> {
            [1.0, 4.0, 10.0, 25.0, 50.0, 89.0]
                .iter()
                .map(|&e| {
                    let c = daylight.radiance_without_sun(&direction(e, azimuth));
                    c[2] as f64 / c[0] as f64
                })
                .collect()
        };
        // Over the sun it rises all the way up (Rayleigh's λ⁻⁴: the low sky's light has
        // crossed the most air): red at the horizon, blue overhead.
        let sunward = ratios(0.0);
        assert!(sunward.windows(2).all(|w| w[1] > w[0]), "{sunward:?}");
        assert!(sunward[0] < 1.0 && sunward[5] > 1.5, "{sunward:?}");
        // Opposite the sun, the Earth's shadow lies bluish on the horizon under the pink
        // belt of Venus a few degrees up; from the belt up it rises to the same blue.
        let anti = ratios(180.0);
        assert!(anti[0] > anti[1] && anti[1] < 1.0, "{anti:?}");
        assert!(anti[1..].windows(2).all(|w| w[1] > w[0]), "{anti:?}");
        assert!(anti[5] > 1.5, "{anti:?}");
    }
    use crate::spectrum::luminance;

    #[test]
    fn the_sun_darkens_toward_its_limb() {
        let r = SUN_RADIUS_DEG.to_radians();
        assert_eq!(sun_disk(1.0), Some(1.0));
        let near_limb = sun_disk((0.999_999 * r).cos()).unwrap();
        assert!(
            (near_limb - (1.0 - LIMB_DARKENING)).abs() < 0.01,
            "{near_limb}"
        );
        let half = sun_disk((0.5 * r).cos()).unwrap();
        let mu = (1.0f64 - 0.25).sqrt();
        assert!((half - (1.0 - LIMB_DARKENING * (1.0 - mu))).abs() < 1e-6);
        assert_eq!(sun_disk((1.001 * r).cos()), None);
    }

    #[test]
    fn the_disk_carries_the_suns_irradiance_and_reddens_low() {
        let light = Sky::new(60.0, 30.0).daylight();
        // The disk integrated over its solid angle is the direct irradiance (the sun's at
        // 60° seen along its own direction).
        let n = 400;
        let r = SUN_RADIUS_DEG.to_radians();
        let mut e = 0.0;
        let (u, w) = (
            light.sky.sun.cross(&Vector3::y()).normalize(),
            light.sky.sun,
        );
        for k in 0..n {
            let theta = (k as f64 + 0.5) / n as f64 * r;
            let d = (w * theta.cos() + u * theta.sin()).normalize();
            let l = luminance(light.sun_radiance(&d).unwrap());
            e += l * std::f64::consts::TAU * theta.sin() * theta.cos() * (r / n as f64);
        }
        let direct = luminance(light.sun_irradiance);
        assert!((e / direct - 1.0).abs() < 0.03, "{e} {direct}");
        // A clear day's direct sun: 70–120 klx at 60° elevation (the default air is very
        // clear: Blender's density 1, aerosol optical depth 0.018).
        assert!((7e4..1.2e5).contains(&direct), "{direct}");
        // A disk seen low is redder and fainter; its light crossed more air.
        let low = Sky::new(0.5, 30.0).daylight();
        let (h, l) = (
            light.sun_radiance(&light.sky.sun).unwrap(),
            low.sun_radiance(&low.sky.sun).unwrap(),
        );
        assert!(l[0] / l[2] > 10.0 * h[0] / h[2], "{h:?} {l:?}");
        assert!(luminance(l) < 0.05 * luminance(h));
        // The bottom of the disk, whose light came lower, is redder than its top.
        let rr = SUN_RADIUS_DEG * 0.8;
        let top = low.sun_radiance(&direction(0.5 + rr, 30.0)).unwrap();
        let bottom = low.sun_radiance(&direction(0.5 - rr, 30.0)).unwrap();
        assert!(bottom[0] / bottom[1] > top[0] / top[1]);
    }

    #[test]
    fn a_setting_sun_outshines_its_sky() {
        let light = Sky::new(1.0, 0.0).daylight();
        let sun = luminance(light.sun_radiance(&light.sky.sun).unwrap());
        let beside = luminance(light.radiance_without_sun(&direction(1.0, 3.0)));
        assert!(sun > 200.0 * beside, "{sun} {beside}");
        for i in 0..200 {
            let a = i as f64 * 0.1;
            let d = Vector3::new(a.cos(), (a * 0.37).sin(), a.sin()).normalize();
            let seen = light
                .disk_radiance(&d)
                .unwrap_or_else(|| light.radiance_without_sun(&d));
            assert!(seen.iter().all(|c| c.is_finite() && *c >= 0.0));
        }
    }
}
