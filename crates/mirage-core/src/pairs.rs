//! Source-to-destination point pairs and the distance of Eq. 4.1.
//!
//! A [`PointPair`] says "the object at `source` must appear at `destination`": the light path
//! traced from the camera toward `destination` must pass through `source`. The distance of a
//! path to a source (Eq. 4.1, `dist_i = inf_s |x(s) − x_src|`) is found in two stages: the exact
//! point-to-segment distance over every pair of consecutive samples picks the closest stretch,
//! then the minimum is refined on the integrator's cubic Hermite interpolant of that stretch,
//! so sparse adaptive steps lose no accuracy against the true curve.

use crate::path::LightPath;
use crate::real::{Real, re3};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// "The object at `source` must appear at `destination`", in world coordinates (metres).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PointPair {
    pub source: [f64; 3],
    pub destination: [f64; 3],
}

impl PointPair {
    /// An anchor pair: "no bending here".
    pub fn is_anchor(&self) -> bool {
        self.source == self.destination
    }

    pub fn source(&self) -> Vector3<f64> {
        Vector3::from(self.source)
    }

    pub fn destination(&self) -> Vector3<f64> {
        Vector3::from(self.destination)
    }

    /// Source then destination as six numbers: a pair's keyed value ([`crate::keys::Track`]).
    pub fn packed(&self) -> [f64; 6] {
        let mut v = [0.0; 6];
        v[..3].copy_from_slice(&self.source);
        v[3..].copy_from_slice(&self.destination);
        v
    }

    /// The pair of [`PointPair::packed`]'s six numbers.
    pub fn unpacked(v: &[f64; 6]) -> PointPair {
        PointPair {
            source: [v[0], v[1], v[2]],
            destination: [v[3], v[4], v[5]],
        }
    }
}

/// The point of a path closest to a target.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Closest<T: Real> {
    pub point: Vector3<T>,
    /// Unit tangent of the path there.
    pub tangent: Vector3<f64>,
    /// Arc length at the point.
    pub s_m: f64,
    /// Whether the closest point is the path's last point (the path ended short).
    pub at_end: bool,
}

impl<T: Real> Closest<T> {
    /// Distance to `target` (real part).
    pub fn distance(&self, target: &Vector3<f64>) -> f64 {
        (re3(&self.point) - target).norm()
    }
}

/// Exact distance from `p` to the segment `ab`, and the segment parameter of the foot point.
pub fn point_segment_distance(p: &Vector3<f64>, a: &Vector3<f64>, b: &Vector3<f64>) -> (f64, f64) {
    let ab = b - a;
    let len2 = ab.norm_squared();
    let t = if len2 > 0.0 {
        ((p - a).dot(&ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    ((a + ab * t - p).norm(), t)
}

/// The closest point of `path` to `target` (Eq. 4.1).
pub fn closest_point<T: Real>(path: &LightPath<T>, target: &Vector3<f64>) -> Closest<T> {
    let pts = path.points();
    let last = pts.len() - 1;
    if last == 0 {
        return Closest {
            point: path.samples[0].x,
            tangent: path.samples[0].tangent(),
            s_m: 0.0,
            at_end: true,
        };
    }
    let (mut best_k, mut best_t, mut best_d) = (0, 0.0, f64::INFINITY);
    for k in 0..last {
        let (d, t) = point_segment_distance(target, &pts[k], &pts[k + 1]);
        if d < best_d {
            (best_k, best_t, best_d) = (k, t, d);
        }
    }
    let (k, tau) = if path.smooth {
        refine(path, target, best_k, best_t)
    } else {
        (best_k, best_t)
    };
    let (a, b) = (&path.samples[k], &path.samples[k + 1]);
    let point = path.position_in_segment(k, T::cst(tau));
    let tangent = if path.smooth {
        let h = 1e-6;
        let lo = (tau - h).max(0.0);
        let hi = (tau + h).min(1.0);
        let dx = re3(&path.position_in_segment(k, T::cst(hi)))
            - re3(&path.position_in_segment(k, T::cst(lo)));
        dx.try_normalize(0.0).unwrap_or_else(|| a.tangent())
    } else {
        a.tangent()
    };
    Closest {
        point,
        tangent,
        s_m: a.s_m + tau * (b.s_m - a.s_m),
        at_end: k + 1 == last && tau >= 1.0,
    }
}

/// Minimizes the distance on the Hermite interpolant of segment `k` and its neighbours,
/// by golden-section search started from the chord's foot point.
fn refine<T: Real>(path: &LightPath<T>, target: &Vector3<f64>, k: usize, t: f64) -> (usize, f64) {
    let real: LightPath<f64> = LightPath {
        samples: path
            .samples
            .iter()
            .map(|s| crate::path::PathSample {
                s_m: s.s_m,
                x: re3(&s.x),
                v: re3(&s.v),
                n: s.n.val(),
            })
            .collect(),
        stop: path.stop,
        smooth: true,
    };
    let dist = |k: usize, tau: f64| (real.position_in_segment(k, tau) - target).norm_squared();
    let last = real.samples.len() - 1;
    let mut candidates = vec![k];
    if t <= 0.0 && k > 0 {
        candidates.push(k - 1);
    }
    if t >= 1.0 && k + 1 < last {
        candidates.push(k + 1);
    }
    let mut best = (k, t, dist(k, t));
    for &c in &candidates {
        let g = 0.5 * (5f64.sqrt() - 1.0);
        let (mut lo, mut hi) = (0.0, 1.0);
        let mut x1 = hi - g * (hi - lo);
        let mut x2 = lo + g * (hi - lo);
        let (mut f1, mut f2) = (dist(c, x1), dist(c, x2));
        for _ in 0..60 {
            if f1 < f2 {
                hi = x2;
                (x2, f2) = (x1, f1);
                x1 = hi - g * (hi - lo);
                f1 = dist(c, x1);
            } else {
                lo = x1;
                (x1, f1) = (x2, f2);
                x2 = lo + g * (hi - lo);
                f2 = dist(c, x2);
            }
        }
        for tau in [0.0, 0.5 * (lo + hi), 1.0] {
            let f = dist(c, tau);
            if f < best.2 {
                best = (c, tau, f);
            }
        }
    }
    (best.0, best.1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::{IndexField, Model};
    use crate::path::{TraceSettings, trace};

    #[test]
    fn segment_distance_is_exact_not_nearest_sample() {
        let (d, t) = point_segment_distance(
            &Vector3::new(5.0, 1.0, 0.0),
            &Vector3::zeros(),
            &Vector3::new(10.0, 0.0, 0.0),
        );
        assert_eq!((d, t), (1.0, 0.5));
        let (d, t) = point_segment_distance(
            &Vector3::new(-3.0, 4.0, 0.0),
            &Vector3::zeros(),
            &Vector3::new(10.0, 0.0, 0.0),
        );
        assert_eq!((d, t), (5.0, 0.0));
    }

    #[test]
    fn distance_to_a_parabolic_path_matches_the_analytic_curve() {
        // n² = n0² + α·h: the exact path is h = h0 + x·tanθ + α·x²/(4β²).
        let field = IndexField::new(Model::Gradient);
        let (n0, alpha) = (1.0003, -2e-5);
        let p = [n0, alpha];
        let origin = Vector3::new(0.0, 10.0, 0.0);
        let theta: f64 = 0.004;
        let dir = Vector3::new(0.0, theta.sin(), theta.cos());
        let settings = TraceSettings::default();
        let path = trace::<f64>(&field, &p, &origin, &dir, &settings).unwrap();
        let n_start = (n0 * n0 + alpha * 10.0f64).sqrt();
        let beta = n_start * theta.cos();
        let z: f64 = 1234.5;
        let h = 10.0 + z * theta.tan() + alpha * z * z / (4.0 * beta * beta);
        let on_curve = Vector3::new(0.0, h, z);
        let c = closest_point(&path, &on_curve);
        assert!(c.distance(&on_curve) < 2e-5, "{}", c.distance(&on_curve));
        // A point 0.3 m off the curve, perpendicular to it.
        let slope = theta.tan() + alpha * z / (2.0 * beta * beta);
        let normal = Vector3::new(0.0, 1.0, -slope).normalize();
        let off = on_curve + normal * 0.3;
        let c = closest_point(&path, &off);
        assert!(
            (c.distance(&off) - 0.3).abs() < 2e-5,
            "{}",
            c.distance(&off)
        );
        assert!(!c.at_end);
    }
}
