//! An analytic daylight sky and sun (Preetham, Shirley and Smits 1999): the Perez luminance
//! distribution with turbidity-dependent coefficients, zenith luminance and chromaticity, then
//! CIE xyY to linear sRGB. Mirages mostly show sky, and this model's brightening toward the
//! horizon is what an inferior mirage reflects onto a road.
//!
//! Low suns: the model's exposure is fixed from a sky with the sun at least
//! [`EXPOSURE_SUN_MIN_DEG`] up (so a setting sun dims the sky instead of being exposed up to
//! a glare), dimmed further as it sets until the glow beside the sun fits the picture, and the sun's disk is reddened by the air it crosses: the transmittance
//! `exp(−s·τ(λ)·m)` of Rayleigh and aerosol optical depths (Preetham's appendix) along the
//! Kasten–Young air mass `m` of the direction a pixel's ray leaves in, so a refracted,
//! flattened or stacked sun is redder where its light came lower. `s` =
//! [`EXTINCTION_SCALE`] compresses it as [`SUN_RADIANCE`] is compressed.
//!
//! # References
//! - A. J. Preetham, P. Shirley, B. Smits, "A practical analytic model for daylight",
//!   SIGGRAPH 1999.

use nalgebra::Vector3;

/// Angular radius of the sun disk, degrees.
pub const SUN_RADIUS_DEG: f64 = 0.27;
/// Linear-RGB radiance inside the sun disk.
pub const SUN_RADIANCE: [f32; 3] = [40.0, 38.0, 34.0];

/// Angular radius of the moon disk, degrees (its mean apparent radius).
pub const MOON_RADIUS_DEG: f64 = 0.259;
/// Linear-RGB radiance of the full moon's disk: set for the picture, not photometry (the
/// real moon is ~4·10⁵ times fainter than the sun, a pale disk in a day sky and the
/// brightest thing in a dusk one; here it is a little brighter than the horizon sky).
pub const MOON_RADIANCE: [f32; 3] = [0.95, 0.93, 0.86];

/// The lowest sun the sky's exposure is set from, degrees.
pub const EXPOSURE_SUN_MIN_DEG: f64 = 15.0;
/// How much of the optical depth the disk's colour takes: the renderer's sun is ~10⁴ times
/// too faint for the sky (so it fits a picture), and the full extinction would make a
/// horizon sun darker than the sky around it.
pub const EXTINCTION_SCALE: f64 = 0.6;
/// As [`EXTINCTION_SCALE`] for the dusk sky's reddening (relative to green), where the sun
/// has set.
pub const DUSK_REDDENING: f64 = 0.3;

/// Vertical optical depth of clear air at each channel's wavelength for `turbidity`:
/// Rayleigh (Hansen & Travis 1974, sea level) plus Ångström aerosol `β·λ^−1.3` with Preetham's
/// `β = 0.04608·T − 0.04586`.
pub fn optical_depth(turbidity: f64) -> [f64; 3] {
    let beta = (0.046_083_65 * turbidity - 0.045_860_25).max(0.0);
    crate::render::RGB_WAVELENGTHS_NM.map(|nm| {
        let l = nm * 1e-3;
        let l2 = l * l;
        0.008_569 / (l2 * l2) * (1.0 + 0.0113 / l2 + 0.000_13 / (l2 * l2)) + beta * l.powf(-1.3)
    })
}

/// Kasten & Young's (1989) relative air mass at apparent elevation `elevation_deg` (clamped
/// to −3°, where it stays finite): 1 at the zenith, about 38 at the horizon.
pub fn air_mass(elevation_deg: f64) -> f64 {
    let e = elevation_deg.max(-3.0);
    1.0 / (e.to_radians().sin() + 0.505_72 * (e + 6.079_95).powf(-1.6364))
}

/// The linear limb-darkening coefficient `u` of the sun in the visible (Cox 2000): the limb
/// is `1 − u` as bright as the centre.
pub const LIMB_DARKENING: f64 = 0.6;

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

/// Sun direction, turbidity and exposure.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sky {
    /// Unit vector toward the sun.
    pub sun: Vector3<f64>,
    /// Unit vector toward the moon, if the scene has one (in front of the sky, behind the
    /// sun).
    pub moon: Option<Vector3<f64>>,
    pub turbidity: f64,
    /// Per-channel factors from the model's luminance (kcd/m²) to the renderer's linear
    /// units: an exposure and a white balance.
    pub exposure: [f64; 3],
    /// Vertical optical depth per channel ([`optical_depth`] of the turbidity).
    pub tau: [f64; 3],
    /// How far the sun is set, 0 at [`EXPOSURE_SUN_MIN_DEG`] and above, 1 at the horizon:
    /// the weight of the dusk reddening of the low sky.
    pub dusk: f64,
}

impl Sky {
    /// A sun at `elevation_deg` above the horizon and `azimuth_deg` from `+z` toward `+x`.
    pub fn new(elevation_deg: f64, azimuth_deg: f64, turbidity: f64) -> Sky {
        let sky = |elevation_deg: f64, exposure| Sky {
            sun: direction(elevation_deg, azimuth_deg),
            moon: None,
            turbidity,
            exposure,
            tau: optical_depth(turbidity),
            dusk: 0.0,
        };
        // Expose so that the horizon opposite the sun is mid-bright and white-balance it to a
        // faint blue (the model's raw horizon is lilac); the zenith stays a deeper blue.
        let reference = sky(elevation_deg.max(EXPOSURE_SUN_MIN_DEG), [1.0; 3]);
        let sun = reference.sun;
        let raw = reference.radiance_raw(&Vector3::new(-sun.x, 0.02, -sun.z).normalize());
        let target = [0.55, 0.6, 0.68];
        let exposure = [0, 1, 2].map(|k| target[k] / raw[k].max(1e-6));
        let mut low = sky(elevation_deg, exposure);
        // Below that, dim further toward the glow around the sun just fitting a picture: the
        // model's circumsolar term grows as the sun sets, and a clipped glow is flat yellow.
        let below = ((EXPOSURE_SUN_MIN_DEG - elevation_deg) / EXPOSURE_SUN_MIN_DEG).clamp(0.0, 1.0);
        low.dusk = below;
        if below > 0.0 {
            let glow =
                low.radiance_without_sun(&direction(elevation_deg.max(0.0) + 1.0, azimuth_deg));
            let fit = (0.6 / glow.iter().copied().fold(1e-6, f32::max) as f64).min(1.0);
            let dim = 1.0 - below * (1.0 - fit);
            low.exposure = exposure.map(|e| e * dim);
        }
        low
    }

    fn perez(coef: &[f64; 5], theta: f64, gamma: f64) -> f64 {
        let [a, b, c, d, e] = *coef;
        (1.0 + a * (b / theta.cos().max(0.01)).exp())
            * (1.0 + c * (d * gamma).exp() + e * gamma.cos().powi(2))
    }

    fn radiance_raw(&self, dir: &Vector3<f64>) -> [f64; 3] {
        let t = self.turbidity;
        let d = Vector3::new(dir.x, dir.y.max(0.001), dir.z).normalize();
        let theta = d.y.clamp(-1.0, 1.0).acos();
        let gamma = d.dot(&self.sun).clamp(-1.0, 1.0).acos();
        let theta_s = self.sun.y.clamp(-1.0, 1.0).acos();
        let coef_y = [
            0.1787 * t - 1.4630,
            -0.3554 * t + 0.4275,
            -0.0227 * t + 5.3251,
            0.1206 * t - 2.5771,
            -0.0670 * t + 0.3703,
        ];
        let coef_x = [
            -0.0193 * t - 0.2592,
            -0.0665 * t + 0.0008,
            -0.0004 * t + 0.2125,
            -0.0641 * t - 0.8989,
            -0.0033 * t + 0.0452,
        ];
        let coef_yc = [
            -0.0167 * t - 0.2608,
            -0.0950 * t + 0.0092,
            -0.0079 * t + 0.2102,
            -0.0441 * t - 1.6537,
            -0.0109 * t + 0.0529,
        ];
        let chi = (4.0 / 9.0 - t / 120.0) * (std::f64::consts::PI - 2.0 * theta_s);
        let yz = ((4.0453 * t - 4.9710) * chi.tan() - 0.2155 * t + 2.4192).max(0.0);
        let ts = [theta_s.powi(3), theta_s.powi(2), theta_s, 1.0];
        let zen = |m: [[f64; 4]; 3]| {
            let row = |r: [f64; 4]| r.iter().zip(&ts).map(|(a, b)| a * b).sum::<f64>();
            t * t * row(m[0]) + t * row(m[1]) + row(m[2])
        };
        let xz = zen([
            [0.00166, -0.00375, 0.00209, 0.0],
            [-0.02903, 0.06377, -0.03202, 0.00394],
            [0.11693, -0.21196, 0.06052, 0.25886],
        ]);
        let ycz = zen([
            [0.00275, -0.00610, 0.00317, 0.0],
            [-0.04214, 0.08970, -0.04153, 0.00516],
            [0.15346, -0.26756, 0.06670, 0.26688],
        ]);
        let ratio = |c: &[f64; 5]| Self::perez(c, theta, gamma) / Self::perez(c, 0.0, theta_s);
        let big_y = yz * ratio(&coef_y);
        let x = xz * ratio(&coef_x);
        let y = ycz * ratio(&coef_yc);
        let (cx, cz) = (x / y * big_y, (1.0 - x - y) / y * big_y);
        [
            3.2406 * cx - 1.5372 * big_y - 0.4986 * cz,
            -0.9689 * cx + 1.8758 * big_y + 0.0415 * cz,
            0.0557 * cx - 0.2040 * big_y + 1.0570 * cz,
        ]
        .map(|c| c.max(0.0))
    }

    /// The sun's radiance toward `dir` (unit) if it is in its disk, else the moon's if in
    /// its; `None` for sky.
    pub fn disk_radiance(&self, dir: &Vector3<f64>) -> Option<[f32; 3]> {
        self.sun_radiance(dir).or_else(|| self.moon_radiance(dir))
    }

    /// The moon's radiance toward `dir` (unit) if it is in its disk.
    pub fn moon_radiance(&self, dir: &Vector3<f64>) -> Option<[f32; 3]> {
        self.moon
            .filter(|m| dir.dot(m) > MOON_RADIUS_DEG.to_radians().cos())
            .map(|_| MOON_RADIANCE)
    }

    /// The sun disk's radiance toward `dir` (unit), limb-darkened and reddened along the air
    /// mass of `dir`; `None` outside the disk.
    pub fn sun_radiance(&self, dir: &Vector3<f64>) -> Option<[f32; 3]> {
        let limb = sun_disk(dir.dot(&self.sun))?;
        let m = air_mass(dir.y.clamp(-1.0, 1.0).asin().to_degrees());
        Some(
            [0, 1, 2].map(|k| {
                SUN_RADIANCE[k] * (limb * (-EXTINCTION_SCALE * self.tau[k] * m).exp()) as f32
            }),
        )
    }

    /// Linear-RGB radiance of the sky alone toward `dir` (unit): smooth, so it can be
    /// tabulated (the GPU viewport does), with the disks added after.
    pub fn radiance_without_sun(&self, dir: &Vector3<f64>) -> [f32; 3] {
        let raw = self.radiance_raw(dir);
        // At dusk the light scattered toward a low view has crossed more air: redden it by the
        // colour of that extinction relative to green (which the exposure keeps).
        let m = if self.dusk > 0.0 {
            self.dusk * DUSK_REDDENING * air_mass(dir.y.clamp(-1.0, 1.0).asin().to_degrees())
        } else {
            0.0
        };
        [0, 1, 2]
            .map(|k| (raw[k] * self.exposure[k] * (-(self.tau[k] - self.tau[1]) * m).exp()) as f32)
    }

    /// A diffuse surface of colour `albedo` with normal `n`, under this sun and sky.
    pub fn lit(&self, albedo: [f32; 3], n: &Vector3<f64>) -> [f32; 3] {
        let sun = n.dot(&self.sun).max(0.0) * self.sun.y.max(0.0).sqrt();
        let light = (0.35 + 0.9 * sun) as f32;
        albedo.map(|a| a * light)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
        let sky = Sky::new(20.0, 30.0, 3.0);
        assert_eq!(sky.disk_radiance(&sky.sun), sky.sun_radiance(&sky.sun));
    }

    #[test]
    fn a_low_sun_is_redder_and_fainter_and_the_sky_dims_rather_than_glares() {
        // Optical depths: Rayleigh alone at 550 nm is ~0.097 (Hansen & Travis); the aerosol
        // term adds Preetham's β·λ^−1.3; blue is deepest.
        let clear = optical_depth(1.0);
        assert!((clear[1] - 0.097).abs() < 0.003, "{clear:?}");
        let tau = optical_depth(3.0);
        assert!(tau[2] > tau[1] && tau[1] > tau[0]);
        // Kasten–Young: 1 at the zenith, 2 at 30°, ~38 at the horizon.
        assert!((air_mass(90.0) - 1.0).abs() < 1e-3);
        assert!((air_mass(30.0) - 2.0).abs() < 0.01);
        assert!((air_mass(0.0) - 38.0).abs() < 0.2);
        let high = Sky::new(60.0, 0.0, 3.0);
        let low = Sky::new(0.3, 0.0, 3.0);
        let h = high.sun_radiance(&high.sun).unwrap();
        let l = low.sun_radiance(&low.sun).unwrap();
        assert!(l[0] / l[2] > 10.0 * h[0] / h[2], "{h:?} {l:?}");
        assert!(l[1] < 0.2 * h[1]);
        // The setting sun's sky is no brighter than a high sun's (it was exposed to a glare).
        let away =
            |s: &Sky| s.radiance_without_sun(&Vector3::new(-s.sun.x, 0.1, -s.sun.z).normalize());
        assert!(away(&low)[1] <= away(&high)[1], "{:?}", away(&low));
        // The bottom of a disk whose light comes lower is redder than its top.
        let r = SUN_RADIUS_DEG * 0.8;
        let top = low.sun_radiance(&direction(0.3 + r, 0.0)).unwrap();
        let bottom = low.sun_radiance(&direction(0.3 - r, 0.0)).unwrap();
        assert!(bottom[0] / bottom[1] > top[0] / top[1]);
    }

    #[test]
    fn sky_is_blue_overhead_brighter_at_the_horizon_and_finite_everywhere() {
        let sky = Sky::new(35.0, 150.0, 3.0);
        let zenith = sky.radiance_without_sun(&Vector3::y());
        assert!(zenith[2] > zenith[0], "blue above: {zenith:?}");
        let away = Vector3::new(-sky.sun.x, 0.0, -sky.sun.z).normalize();
        let horizon = sky.radiance_without_sun(&Vector3::new(away.x, 0.02, away.z).normalize());
        let high = sky.radiance_without_sun(&Vector3::new(away.x, 0.7, away.z).normalize());
        assert!(horizon[1] > high[1], "horizon {horizon:?} vs {high:?}");
        for i in 0..200 {
            let a = i as f64 * 0.1;
            let d = Vector3::new(a.cos(), (a * 0.37).sin(), a.sin()).normalize();
            let seen = sky
                .disk_radiance(&d)
                .unwrap_or_else(|| sky.radiance_without_sun(&d));
            assert!(seen.iter().all(|c| c.is_finite() && *c >= 0.0));
        }
    }
}
