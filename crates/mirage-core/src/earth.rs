//! The shape of the ground the air is stratified over: a plane, or a sphere whose centre is
//! at `(0, −R, 0)`, so that near the origin the local frame is the flat one (`y` up, the
//! ground through the origin). Every model reads the altitude `h = |x − c| − R` there, and the
//! ground is the sphere.

use crate::real::Real;
use nalgebra::Vector3;

/// The Earth's mean radius, m.
pub const EARTH_RADIUS_M: f64 = 6_371_000.0;

/// Radii a scene may give, m: from a small moon to far beyond any planet (wider is
/// meaningless for a ray tracer of air).
pub const RADIUS_RANGE_M: (f64, f64) = (1.0e3, 1.0e9);

/// A flat or a spherical Earth.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
#[serde(tag = "shape", rename_all = "snake_case")]
pub enum Earth {
    /// The plane `y = 0`, the thesis's world.
    #[default]
    Flat,
    /// A sphere of this radius centred at `(0, −radius_m, 0)`.
    Sphere { radius_m: f64 },
}

impl Earth {
    /// The name scene files use in `[world] earth`.
    pub fn name(&self) -> &'static str {
        match self {
            Earth::Flat => "flat",
            Earth::Sphere { .. } => "sphere",
        }
    }

    /// The altitude of `x` above the surface. For the sphere, `(|x − c|² − R²)/(|x − c| + R)`,
    /// which keeps the millimetres that `|x − c| − R` would lose to the radius's digits.
    pub fn altitude<T: Real>(&self, x: &Vector3<T>) -> T {
        match *self {
            Earth::Flat => x.y,
            Earth::Sphere { radius_m: r } => {
                let above = x.x * x.x + x.z * x.z + x.y * (x.y + 2.0 * r);
                above / (radius(x, r) + r)
            }
        }
    }

    /// How far out along the ground `x` lies from `from`: the horizontal distance, or over
    /// the sphere the arc of the central angle between them.
    pub fn distance_along(&self, from: &Vector3<f64>, x: &Vector3<f64>) -> f64 {
        match *self {
            Earth::Flat => (x - from).xz().norm(),
            Earth::Sphere { radius_m } => radius_m * self.up(from).angle(&self.up(x)),
        }
    }

    /// How far along the unit `dir` from `o` a straight ray meets the ground, if it does.
    pub fn ray_to_ground(&self, o: &Vector3<f64>, dir: &Vector3<f64>) -> Option<f64> {
        self.ray_to_level(o, dir, 0.0, false)
    }

    /// How far along the unit `dir` from `o` a straight ray meets the level surface at
    /// altitude `b` — the plane `y = b`, or the sphere's shell of radius `R + b` — that lies
    /// `above` or below `o`, if it does. In any scalar, so that a layered path's
    /// derivatives follow its hits.
    pub fn ray_to_level<T: Real>(
        &self,
        o: &Vector3<T>,
        dir: &Vector3<T>,
        b: f64,
        above: bool,
    ) -> Option<T> {
        match *self {
            Earth::Flat => {
                let t = (T::cst(b) - o.y) / dir.y;
                (if above {
                    dir.y.val() > 0.0
                } else {
                    dir.y.val() < 0.0
                })
                .then(|| ahead(t))
            }
            Earth::Sphere { radius_m } => {
                // |o + t·dir − c| = R + b: t² + 2k·t + q = 0 with q = |o − c|² − (R + b)²
                // = (h − b)(|o − c| + R + b), the altitude keeping its millimetres; each root
                // in the form without cancellation.
                let oc = Vector3::new(o.x, o.y + radius_m, o.z);
                let k = oc.dot(dir);
                let q = (self.altitude(o) - b) * (radius(o, radius_m) + radius_m + b);
                let disc = k * k - q;
                if disc.val() < 0.0 {
                    return None;
                }
                let root = disc.sqrt();
                let t = if above {
                    if k.val() > 0.0 {
                        -q / (root + k)
                    } else {
                        root - k
                    }
                } else if k.val() < 0.0 {
                    q / (root - k)
                } else {
                    return None;
                };
                Some(ahead(t))
            }
        }
    }

    /// How far below the horizontal the straight line of sight to the horizon lies from
    /// height `h` above the ground, radians: `acos(R/(R + h))` over a sphere, 0 over a plane.
    pub fn dip(&self, h: f64) -> f64 {
        match *self {
            Earth::Flat => 0.0,
            Earth::Sphere { radius_m } => (radius_m / (radius_m + h.max(0.0))).acos(),
        }
    }

    /// The unit vector up (away from the centre) at `x`.
    pub fn up<T: Real>(&self, x: &Vector3<T>) -> Vector3<T> {
        match *self {
            Earth::Flat => Vector3::new(T::zero(), T::one(), T::zero()),
            Earth::Sphere { radius_m: r } => {
                let d = Vector3::new(x.x, x.y + r, x.z);
                d / radius(x, r)
            }
        }
    }
}

/// A distance along a ray, not behind its start (rounding on a surface the ray leaves).
fn ahead<T: Real>(t: T) -> T {
    if t.val() < 0.0 { T::zero() } else { t }
}

/// `|x − c|` for the centre `(0, −r, 0)`.
fn radius<T: Real>(x: &Vector3<T>, r: f64) -> T {
    let y = x.y + r;
    (x.x * x.x + y * y + x.z * x.z).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sphere_falls_away_from_the_flat_frame_as_it_should() {
        let earth = Earth::Sphere {
            radius_m: EARTH_RADIUS_M,
        };
        // At 10 km the sphere lies 7.85 m below the tangent plane.
        let h: f64 = earth.altitude(&Vector3::new(0.0, 0.0, 10_000.0));
        let exact = (EARTH_RADIUS_M.powi(2) + 1e8).sqrt() - EARTH_RADIUS_M;
        assert!((h - exact).abs() < 1e-9 && (h - 7.848).abs() < 1e-3, "{h}");
        // Millimetres survive near the surface.
        let low: f64 = earth.altitude(&Vector3::new(0.0, 0.001, 0.0));
        assert!((low - 0.001).abs() < 1e-12);
        let up: Vector3<f64> = earth.up(&Vector3::new(0.0, 0.0, 10_000.0));
        assert!((up.norm() - 1.0).abs() < 1e-15 && up.z > 0.0 && up.z < 2e-3);
        assert_eq!(Earth::Flat.altitude(&Vector3::new(5.0, 2.0, 9.0)), 2.0);
    }
}
