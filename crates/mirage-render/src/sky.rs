//! An analytic daylight sky and sun (Preetham, Shirley and Smits 1999): the Perez luminance
//! distribution with turbidity-dependent coefficients, zenith luminance and chromaticity, then
//! CIE xyY to linear sRGB. Mirages mostly show sky, and this model's brightening toward the
//! horizon is what an inferior mirage reflects onto a road.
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
}

impl Sky {
    /// A sun at `elevation_deg` above the horizon and `azimuth_deg` from `+z` toward `+x`.
    pub fn new(elevation_deg: f64, azimuth_deg: f64, turbidity: f64) -> Sky {
        let sun = direction(elevation_deg, azimuth_deg);
        let mut sky = Sky {
            sun,
            moon: None,
            turbidity,
            exposure: [1.0; 3],
        };
        // Expose so that the horizon opposite the sun is mid-bright and white-balance it to a
        // faint blue (the model's raw horizon is lilac); the zenith stays a deeper blue.
        let reference = sky.radiance_raw(&Vector3::new(-sun.x, 0.02, -sun.z).normalize());
        let target = [0.55, 0.6, 0.68];
        sky.exposure = [0, 1, 2].map(|k| target[k] / reference[k].max(1e-6));
        sky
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

    /// Linear-RGB radiance of the sky (and sun and moon disks) toward `dir` (unit).
    pub fn radiance(&self, dir: &Vector3<f64>) -> [f32; 3] {
        if let Some(limb) = sun_disk(dir.dot(&self.sun)) {
            return SUN_RADIANCE.map(|c| c * limb as f32);
        }
        match self.moon {
            Some(m) if dir.dot(&m) > MOON_RADIUS_DEG.to_radians().cos() => MOON_RADIANCE,
            _ => self.radiance_without_sun(dir),
        }
    }

    /// Linear-RGB radiance of the sky alone toward `dir` (unit): smooth, so it can be
    /// tabulated (the GPU viewport does), with the disks added after.
    pub fn radiance_without_sun(&self, dir: &Vector3<f64>) -> [f32; 3] {
        let raw = self.radiance_raw(dir);
        [0, 1, 2].map(|k| (raw[k] * self.exposure[k]) as f32)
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
        assert_eq!(sky.radiance(&sky.sun), SUN_RADIANCE);
    }

    #[test]
    fn sky_is_blue_overhead_brighter_at_the_horizon_and_finite_everywhere() {
        let sky = Sky::new(35.0, 150.0, 3.0);
        let zenith = sky.radiance(&Vector3::y());
        assert!(zenith[2] > zenith[0], "blue above: {zenith:?}");
        let away = Vector3::new(-sky.sun.x, 0.0, -sky.sun.z).normalize();
        let horizon = sky.radiance(&Vector3::new(away.x, 0.02, away.z).normalize());
        let high = sky.radiance(&Vector3::new(away.x, 0.7, away.z).normalize());
        assert!(horizon[1] > high[1], "horizon {horizon:?} vs {high:?}");
        for i in 0..200 {
            let a = i as f64 * 0.1;
            let d = Vector3::new(a.cos(), (a * 0.37).sin(), a.sin()).normalize();
            assert!(sky.radiance(&d).iter().all(|c| c.is_finite() && *c >= 0.0));
        }
    }
}
