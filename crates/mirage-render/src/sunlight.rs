//! Where sunlight comes from at the ground, and what shadows it: the sun's light is bent by
//! the scene's own field as the view's rays are, so under a strong inversion (or through the
//! standard atmosphere's astronomical refraction) a sun that has geometrically set still
//! lights the sea, from a little higher than it is.
//!
//! [`light_direction`] traces rays from just above the ground under the camera toward the
//! sun's azimuth and bisects the launch elevation whose ray leaves the scene along the sun's
//! true direction: the direction the light arrives from. Shadow rays are then straight
//! segments along it (the bend over an object's few metres is far under its penumbra), soft
//! from sampling the sun's disk across a pixel's samples ([`disk_sample`]); the sky's light
//! is occluded by one cosine-weighted ray per sample ([`cosine_sample`]).
//!
//! # References
//! - M. Pharr, W. Jakob, G. Humphreys, "Physically Based Rendering", 4th ed., §A.5:
//!   uniform disk and cosine-weighted hemisphere sampling (Malley's method).

use mirage_core::field::IndexField;
use mirage_core::path::{Stop, TraceSettings, trace};
use nalgebra::Vector3;

/// Angular radius of the sun disk, degrees.
pub const SUN_RADIUS_DEG: f64 = 0.2666;

/// Bisection steps for the launch elevation (to 90°/2²⁰, a hundredth of an arcsecond).
const BISECTIONS: usize = 20;
/// The lowest launch elevation tried, degrees.
const LOWEST_DEG: f64 = -2.0;

/// The direction (unit) a ray launched from `origin` at `elevation` (radians) toward the
/// horizontal unit `azimuth` leaves the field in, or `None` where it meets the ground.
fn escape(
    field: &IndexField,
    params: &[f64],
    settings: &TraceSettings,
    origin: &Vector3<f64>,
    azimuth: &Vector3<f64>,
    elevation: f64,
) -> Option<Vector3<f64>> {
    let d = azimuth * elevation.cos() + Vector3::y() * elevation.sin();
    let path = trace::<f64>(field, params, origin, &d, settings).ok()?;
    if path.stop == Stop::Ground {
        return None;
    }
    // The tangent where it ends, not the last chord's mean direction.
    path.samples
        .last()
        .and_then(|s| s.tangent().try_normalize(0.0))
        .or(Some(d))
}

/// The direction sunlight arrives from at `origin` for a sun toward `sun` (unit), bent by
/// the field; the sun's own direction where no launch elevation from −2° up reaches it (it
/// has set for this air, and the atmosphere's shadow darkens it).
pub fn light_direction(
    field: &IndexField,
    params: &[f64],
    settings: &TraceSettings,
    origin: &Vector3<f64>,
    sun: &Vector3<f64>,
) -> Vector3<f64> {
    let Some(azimuth) = Vector3::new(sun.x, 0.0, sun.z).try_normalize(1e-9) else {
        return *sun;
    };
    let target = sun.y.clamp(-1.0, 1.0).asin();
    // How far above the sun's elevation a launch elevation's ray leaves (−∞ into the ground).
    let miss = |e: f64| {
        escape(field, params, settings, origin, &azimuth, e)
            .map_or(f64::NEG_INFINITY, |d| d.y.clamp(-1.0, 1.0).asin() - target)
    };
    let (mut lo, mut hi) = (LOWEST_DEG.to_radians(), std::f64::consts::FRAC_PI_2 - 1e-6);
    if miss(hi) < 0.0 || miss(lo) > 0.0 {
        return *sun;
    }
    for _ in 0..BISECTIONS {
        let mid = 0.5 * (lo + hi);
        if miss(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let e = 0.5 * (lo + hi);
    azimuth * e.cos() + Vector3::y() * e.sin()
}

/// A direction in the sun's disk about `centre` (unit) from a sample `u ∈ [0, 1)²`: uniform
/// over the disk (radius `√u₀`, angle `2πu₁`).
pub fn disk_sample(centre: &Vector3<f64>, [u0, u1]: [f64; 2]) -> Vector3<f64> {
    let (t, b) = frame(centre);
    let r = SUN_RADIUS_DEG.to_radians() * u0.sqrt();
    let a = std::f64::consts::TAU * u1;
    (centre + (t * a.cos() + b * a.sin()) * r).normalize()
}

/// A cosine-weighted direction about the unit normal `n` from a sample `u ∈ [0, 1)²`
/// (Malley: a uniform point on the disk lifted onto the hemisphere).
pub fn cosine_sample(n: &Vector3<f64>, [u0, u1]: [f64; 2]) -> Vector3<f64> {
    let (t, b) = frame(n);
    let r = u0.sqrt();
    let a = std::f64::consts::TAU * u1;
    (t * (r * a.cos()) + b * (r * a.sin()) + n * (1.0 - u0).max(0.0).sqrt()).normalize()
}

/// Two unit vectors completing `n` (unit) to an orthonormal frame.
fn frame(n: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let helper = if n.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let t = n.cross(&helper).normalize();
    (t, n.cross(&t))
}

#[cfg(test)]
mod tests {
    use super::*;
    use mirage_core::field::{IndexField, Model};

    #[test]
    fn uniform_air_leaves_the_sun_where_it_is() {
        let field = IndexField::new(Model::Gradient);
        let params = [1.0003, 0.0];

        let settings = TraceSettings::default();
        let sun = crate::sky::direction(10.0, 30.0);
        let got = light_direction(
            &field,
            &params,
            &settings,
            &Vector3::new(0.0, 1.0, 0.0),
            &sun,
        );
        assert!((got - sun).norm() < 1e-5, "{got:?} {sun:?}");
    }

    #[test]
    fn a_gradient_bends_the_light_as_snells_invariant_says() {
        // n² = n₀² + α·y: a ray's n·cos(e) is constant, so the light arrives at the ground
        // (n₀) from e₀ with n₀·cos(e₀) = n(y)·cos(e) where it leaves.
        let field = IndexField::new(Model::Gradient);
        let (n0, alpha) = (1.0003, -4e-6);
        let params = [n0, alpha];
        let settings = TraceSettings {
            s_max_m: 2000.0,
            ..TraceSettings::default()
        };
        let sun = crate::sky::direction(3.0, 0.0);
        let got = light_direction(
            &field,
            &params,
            &settings,
            &Vector3::new(0.0, 0.0, 0.0),
            &sun,
        );
        // The light leaves at the sun's elevation from the height its path reaches.
        let e0 = got.y.asin();
        let path = trace::<f64>(&field, &params, &Vector3::zeros(), &got, &settings).unwrap();
        let top = path.points().last().unwrap().y;
        let want = (n0 * n0 + alpha * top).sqrt() * 3f64.to_radians().cos() / n0;
        assert!(
            (e0.cos() - want).abs() < 1e-7,
            "{} against {want}",
            e0.cos()
        );
        assert!(
            e0 > 3f64.to_radians(),
            "a lapse bends the light down: it comes from higher"
        );
    }

    #[test]
    fn samples_fill_the_disk_and_the_cosine_lobe() {
        let n = Vector3::new(0.3, 0.8, 0.1).normalize();
        let (mut mean_cos, mut k) = (0.0, 0);
        for i in 0..64 {
            for j in 0..64 {
                let u = [(i as f64 + 0.5) / 64.0, (j as f64 + 0.5) / 64.0];
                let d = cosine_sample(&n, u);
                assert!((d.norm() - 1.0).abs() < 1e-12 && d.dot(&n) >= 0.0);
                mean_cos += d.dot(&n);
                k += 1;
                let s = disk_sample(&n, u);
                assert!(s.dot(&n) >= SUN_RADIUS_DEG.to_radians().cos() - 1e-12);
            }
        }
        // E[cos θ] under p = cos θ/π is 2/3.
        assert!(
            (mean_cos / k as f64 - 2.0 / 3.0).abs() < 1e-3,
            "{}",
            mean_cos / k as f64
        );
    }
}
