//! Light paths: the ray equation integrated from the camera (Ament et al. 2014, thesis §4.2),
//!
//! ```text
//! dv/ds = ∇n(x),    dx/ds = v / n(x),    x(0) = x0,   v(0) = n(x0)·d̂
//! ```
//! With `|v0| = n(x0)` the invariant `|v| = n(x)` holds along the exact solution, so `s` is
//! arc length and the samples' `s_m` are metres along the path. The thesis started with
//! `|v0| = 1`, under which `|v|² − n²` is conserved instead; the path then bends with a
//! curvature too small by the factor `n²/(n² + 1 − n0²)`, about 3·10⁻⁴ relative in air.
//!
//! Two integrators ([`Integrator`]): fixed-step classical RK4 as in the thesis, and adaptive
//! Dormand–Prince 5(4) with error control. Layered fields have no smooth gradient; they are
//! traced exactly, straight within each layer with Snell refraction or total internal
//! reflection at every interface (planes, or shells about a round Earth's centre). A path
//! stops at its length limit, on reaching the ground (when the scene has one), or on leaving
//! the scene bounds; the stopping point is located within the last step and the path ends
//! exactly there. Traced toward a point ([`trace_toward`], as the solver traces each pair
//! toward its source), a stratified field's path also stops once it has passed it.
//!
//! # References
//! - M. Ament, C. Bergmann, D. Weiskopf, "Refractive radiative transfer equation", ACM TOG
//!   33(2), 2014.
//! - J. R. Dormand, P. J. Prince, "A family of embedded Runge–Kutta formulae", J. Comp. Appl.
//!   Math. 6(1), 1980.

use crate::earth::Earth;
use crate::field::IndexField;
use crate::real::{Real, cst3, re3};
use nalgebra::{SVector, Vector3};
use serde::{Deserialize, Serialize};

mod integrate;
mod layered;
mod systems;

use integrate::integrate;
use layered::trace_layered;
use systems::{Free, Planar, Radial};

/// An axis-aligned box the light may travel in.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Bounds {
    pub min: [f64; 3],
    pub max: [f64; 3],
}

impl Bounds {
    /// How far `x` is outside the box along its worst axis (negative inside).
    fn excess(&self, x: &Vector3<f64>) -> f64 {
        (0..3)
            .map(|i| (self.min[i] - x[i]).max(x[i] - self.max[i]))
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// Whether `x` lies inside the box (faces included).
    pub fn contains(&self, x: &Vector3<f64>) -> bool {
        self.excess(x) <= 0.0
    }
}

/// The numerical scheme for smooth fields.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "method", rename_all = "snake_case")]
pub enum Integrator {
    /// Classical RK4 with a fixed step, as in the thesis.
    Rk4 { step_m: f64, max_steps: usize },
    /// Dormand–Prince 5(4) with local error per step below
    /// `tolerance·(1 + |y_i|)` in every component of the state `y = (x, v)`.
    DormandPrince {
        tolerance: f64,
        max_step_m: f64,
        max_steps: usize,
    },
}

impl Integrator {
    /// The most steps one path may take.
    pub fn max_steps(&self) -> usize {
        match *self {
            Integrator::Rk4 { max_steps, .. } | Integrator::DormandPrince { max_steps, .. } => {
                max_steps
            }
        }
    }
}

impl Default for Integrator {
    fn default() -> Self {
        Integrator::DormandPrince {
            tolerance: 1e-8,
            max_step_m: 500.0,
            max_steps: 100_000,
        }
    }
}

/// Everything a trace needs besides the field and its parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TraceSettings {
    pub integrator: Integrator,
    /// Longest path traced, metres of arc length.
    pub s_max_m: f64,
    /// Whether the ground (the plane `y = 0`, or the sphere of the field's [`Earth`]) stops
    /// light.
    pub ground: bool,
    pub bounds: Bounds,
}

impl Default for TraceSettings {
    fn default() -> Self {
        TraceSettings {
            integrator: Integrator::default(),
            s_max_m: 20_000.0,
            ground: true,
            bounds: Bounds {
                min: [-20_000.0, -100.0, -20_000.0],
                max: [20_000.0, 5_000.0, 20_000.0],
            },
        }
    }
}

/// One point of a path: arc length, position, ray vector `v = n·dx/ds` and index there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathSample<T: Real> {
    pub s_m: f64,
    pub x: Vector3<T>,
    pub v: Vector3<T>,
    pub n: T,
}

impl<T: Real> PathSample<T> {
    /// The unit tangent `dx/ds` (real part).
    pub fn tangent(&self) -> Vector3<f64> {
        re3(&self.v) / self.n.val()
    }
}

/// Why a path ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Stop {
    /// Reached its length limit.
    Length,
    /// Hit the ground (the plane, or the sphere).
    Ground,
    /// Left the scene bounds.
    Bounds,
    /// Took the integrator's maximum number of steps.
    StepLimit,
    /// Passed the point it was traced toward ([`trace_toward`]): every later point is
    /// farther from it than some point already traced.
    Past,
}

/// A sampled light path.
#[derive(Clone, Debug, PartialEq)]
pub struct LightPath<T: Real> {
    pub samples: Vec<PathSample<T>>,
    pub stop: Stop,
    /// Whether the path is smooth between samples (ODE) or straight (layered, Snell).
    pub smooth: bool,
}

impl<T: Real> LightPath<T> {
    /// The path's real positions.
    pub fn points(&self) -> Vec<Vector3<f64>> {
        self.samples.iter().map(|s| re3(&s.x)).collect()
    }

    /// The position at local parameter `tau ∈ [0, 1]` of segment `k`: the cubic Hermite
    /// interpolant of the two samples' positions and tangents for smooth paths (the natural
    /// continuous extension of the integrator), the chord for straight ones.
    pub fn position_in_segment(&self, k: usize, tau: T) -> Vector3<T> {
        let (a, b) = (&self.samples[k], &self.samples[k + 1]);
        if !self.smooth {
            return a.x + (b.x - a.x) * tau;
        }
        hermite(a, b, tau)
    }
}

fn hermite<T: Real>(a: &PathSample<T>, b: &PathSample<T>, tau: T) -> Vector3<T> {
    let ds = T::cst(b.s_m - a.s_m);
    let (t2, t3) = (tau * tau, tau * tau * tau);
    let h00 = t3 * 2.0 - t2 * 3.0 + 1.0;
    let h10 = t3 - t2 * 2.0 + tau;
    let h01 = t2 * 3.0 - t3 * 2.0;
    let h11 = t3 - t2;
    a.x * h00 + a.v * (h10 * ds / a.n) + b.x * h01 + b.v * (h11 * ds / b.n)
}

/// A trace that could not be completed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TraceError {
    #[error("the light path became non-finite at s = {s_m:.3} m (the field is invalid there)")]
    NonFinite { s_m: f64 },
    #[error("the launch direction is zero or not finite")]
    BadDirection,
    #[error("the path starts outside the scene bounds or below the ground")]
    StartsOutside,
}

/// Traces the light path from `origin` toward `direction` (need not be normalized).
pub fn trace<T: Real>(
    field: &IndexField,
    p: &[T],
    origin: &Vector3<f64>,
    direction: &Vector3<f64>,
    settings: &TraceSettings,
) -> Result<LightPath<T>, TraceError> {
    trace_with(field, p, origin, direction, settings, None)
}

/// [`trace`], ending early ([`Stop::Past`]) once no later point can come closer to `target`
/// than one already traced, so the path's closest point to `target` is the full path's.
/// Stratified fields only (their reduced states know where the ray is going); other paths
/// run their full length.
pub fn trace_toward<T: Real>(
    field: &IndexField,
    p: &[T],
    origin: &Vector3<f64>,
    direction: &Vector3<f64>,
    settings: &TraceSettings,
    target: &Vector3<f64>,
) -> Result<LightPath<T>, TraceError> {
    trace_with(field, p, origin, direction, settings, Some(target))
}

fn trace_with<T: Real>(
    field: &IndexField,
    p: &[T],
    origin: &Vector3<f64>,
    direction: &Vector3<f64>,
    settings: &TraceSettings,
    target: Option<&Vector3<f64>>,
) -> Result<LightPath<T>, TraceError> {
    let len = direction.norm();
    if !(len > 0.0 && len.is_finite()) {
        return Err(TraceError::BadDirection);
    }
    if !settings.bounds.contains(origin) || (settings.ground && field.earth.altitude(origin) < 0.0)
    {
        return Err(TraceError::StartsOutside);
    }
    let d = direction / len;
    match field.interfaces() {
        Some(interfaces) => trace_layered(field, p, origin, &d, interfaces, settings),
        None => {
            let x0: Vector3<T> = cst3(origin);
            let n0 = field.index(p, &x0);
            // A stratified field keeps the ray in the plane of its launch direction and the
            // vertical (over a sphere, the centre): two reduced systems, else the full state.
            let up = field.earth.up(origin);
            let across = d - up * up.dot(&d);
            match (
                field.is_stratified(),
                across.try_normalize(1e-12),
                field.earth,
            ) {
                (true, Some(e), Earth::Flat) => {
                    let system = Planar {
                        field: field.prepare(p),
                        origin: *origin,
                        e,
                        beta: n0 * across.norm(),
                    };
                    let y0 = SVector::from([T::zero(), T::cst(origin.y), n0 * d.y]);
                    integrate(&system, y0, n0, settings, &field.earth, target)
                }
                (true, Some(e), Earth::Sphere { radius_m }) => {
                    let h0 = field.earth.altitude(origin);
                    let system = Radial {
                        field: field.prepare(p),
                        origin: *origin,
                        h0,
                        radius_m,
                        up,
                        e,
                        l: n0 * ((radius_m + h0) * across.norm()),
                    };
                    let y0 = SVector::from([T::zero(), T::cst(h0), n0 * up.dot(&d)]);
                    integrate(&system, y0, n0, settings, &field.earth, target)
                }
                _ => {
                    let v0 = cst3::<T>(&d) * n0;
                    let y0 = SVector::from([x0.x, x0.y, x0.z, v0.x, v0.y, v0.z]);
                    let system = Free {
                        field: field.prepare(p),
                    };
                    integrate(&system, y0, n0, settings, &field.earth, target)
                }
            }
        }
    }
}

/// Where a step ended the path, if it did.
pub(super) fn event(settings: &TraceSettings, earth: &Earth, x: &Vector3<f64>) -> Option<Stop> {
    if settings.ground && earth.altitude(x) < 0.0 {
        Some(Stop::Ground)
    } else if !settings.bounds.contains(x) {
        Some(Stop::Bounds)
    } else {
        None
    }
}

/// The fraction of the step from `a` to `b` at which `stop` happens, by bisection on the
/// Hermite interpolant of the step.
pub(super) fn event_fraction<T: Real>(
    a: &PathSample<T>,
    b: &PathSample<T>,
    stop: Stop,
    settings: &TraceSettings,
    earth: &Earth,
) -> f64 {
    let (ar, br) = (real_sample(a), real_sample(b));
    let outside = |tau: f64| {
        let x = hermite(&ar, &br, tau);
        match stop {
            Stop::Ground => earth.altitude(&x) < 0.0,
            _ => event(settings, earth, &x).is_some(),
        }
    };
    bisect(1.0, 60, outside).1
}

/// The last fraction in `[0, hi]` not `outside` and the first that is, to within `hi`/2ⁿ
/// after `n` halvings (`outside(hi)` is taken to hold).
pub(super) fn bisect(hi: f64, n: usize, outside: impl Fn(f64) -> bool) -> (f64, f64) {
    let (mut lo, mut hi) = (0.0, hi);
    for _ in 0..n {
        let mid = 0.5 * (lo + hi);
        if outside(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    (lo, hi)
}

pub(super) fn real_sample<T: Real>(s: &PathSample<T>) -> PathSample<f64> {
    PathSample {
        s_m: s.s_m,
        x: re3(&s.x),
        v: re3(&s.v),
        n: s.n.val(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::{Layered, Model};

    fn open_sky() -> TraceSettings {
        TraceSettings {
            ground: false,
            s_max_m: 12_000.0,
            bounds: Bounds {
                min: [-1e5, -1e5, -1e5],
                max: [1e5, 1e5, 1e5],
            },
            ..TraceSettings::default()
        }
    }

    #[test]
    fn constant_index_gives_a_straight_line() {
        let field = IndexField::new(Model::Gradient);
        let o = Vector3::new(1.0, 2.0, 3.0);
        let d = Vector3::new(0.3, 0.1, 0.9).normalize();
        for integrator in [
            Integrator::default(),
            Integrator::Rk4 {
                step_m: 50.0,
                max_steps: 1000,
            },
        ] {
            let settings = TraceSettings {
                integrator,
                ..open_sky()
            };
            let path = trace::<f64>(&field, &[1.0003, 0.0], &o, &d, &settings).unwrap();
            assert_eq!(path.stop, Stop::Length);
            for s in &path.samples {
                let off = (s.x - o) - d * (s.x - o).dot(&d);
                assert!(off.norm() < 1e-9, "{off:?}");
                assert!(((s.x - o).norm() - s.s_m).abs() < 1e-8);
            }
        }
    }

    /// `n² = n0² + α·h`: the path must be the parabola `h = h0 + x·tanθ0 + α·x²/(4β²)`.
    fn parabola_error(integrator: Integrator) -> f64 {
        let field = IndexField::new(Model::Gradient);
        let (n0, alpha, h0, theta) = (1.000_293, -6e-8, 2.0, 0.0012f64);
        let o = Vector3::new(0.0, h0, 0.0);
        let d = Vector3::new(0.0, theta.sin(), theta.cos());
        let settings = TraceSettings {
            integrator,
            s_max_m: 10_050.0,
            ..open_sky()
        };
        let path = trace::<f64>(&field, &[n0, alpha], &o, &d, &settings).unwrap();
        let beta = (n0 * n0 + alpha * h0).sqrt() * theta.cos();
        let exact = |x: f64| h0 + x * theta.tan() + alpha * x * x / (4.0 * beta * beta);
        assert!(path.samples.last().unwrap().x.z > 10_000.0);
        path.samples
            .iter()
            .map(|s| (s.x.y - exact(s.x.z)).abs())
            .fold(0.0, f64::max)
    }

    #[test]
    fn adaptive_path_in_a_constant_gradient_is_the_exact_parabola_to_1_mm_over_10_km() {
        let err = parabola_error(Integrator::default());
        assert!(err <= 1e-3, "height error {err} m");
    }

    /// Self-convergence in a hot-road field (strong gradient within 0.1 m of the ground):
    /// the end point's error against a 1e-14 reference falls with the tolerance, and the
    /// default tolerance is far inside the solver's millimetre.
    #[test]
    fn dormand_prince_error_follows_its_tolerance_near_a_hot_road() {
        let field = IndexField::new(Model::Logistic);
        let p = [0.2, 0.07, 1.0, 16.0, 600.0, 2.5, 0.07, 4.85e-5];
        let o = Vector3::new(0.0, 1.5, 0.0);
        let d = Vector3::new(0.0, -1.35 / 300.0, 1.0);
        let end = |integrator: Integrator| {
            let s = TraceSettings {
                s_max_m: 700.0,
                integrator,
                ..Default::default()
            };
            let path = trace::<f64>(&field, &p, &o, &d, &s).unwrap();
            assert!(
                path.samples.iter().any(|s| s.x.y < 0.3),
                "the ray grazes the hot layer"
            );
            path.samples.last().unwrap().x
        };
        let dp = |tolerance| Integrator::DormandPrince {
            tolerance,
            max_step_m: 500.0,
            max_steps: 100_000,
        };
        let reference = end(dp(1e-14));
        let errors: Vec<f64> = [1e-6, 1e-8, 1e-10]
            .iter()
            .map(|&t| (end(dp(t)) - reference).norm())
            .collect();
        assert!(errors[0] > errors[1] && errors[1] > errors[2], "{errors:?}");
        assert!((end(Integrator::default()) - reference).norm() < 1e-5);
        let rk4 = (end(Integrator::Rk4 {
            step_m: 0.5,
            max_steps: 10_000,
        }) - reference)
            .norm();
        assert!(rk4 < 1e-4, "{rk4}");
    }

    /// The reduced planar state and the full 3D state trace the same path in a stratified
    /// field (a zero-amplitude bump, exactly zero everywhere, makes the field 3D to the
    /// tracer), including a hot-road ray that turns up just above the ground.
    #[test]
    fn planar_and_full_state_paths_agree() {
        let mut field = IndexField::new(Model::Logistic);
        let p = [0.2, 0.07, 1.0, 16.0, 600.0, 2.5, 0.07, 4.85e-5];
        let o = Vector3::new(0.3, 1.5, -2.0);
        let settings = TraceSettings {
            s_max_m: 700.0,
            ..Default::default()
        };
        for d in [
            Vector3::new(0.1, -1.35 / 300.0, 1.0),
            Vector3::new(-0.4, 0.002, 1.0),
        ] {
            let planar = trace::<f64>(&field, &p, &o, &d, &settings).unwrap();
            field.bumps.push(crate::field::Bump {
                center: Vector3::new(0.0, 50.0, 300.0),
                radius_m: 1.0,
                amplitude: 0.0,
            });
            let mut pb = p.to_vec();
            pb.push(0.0);
            let full = trace::<f64>(&field, &pb, &o, &d, &settings).unwrap();
            field.bumps.clear();
            let (a, b) = (planar.samples.last().unwrap(), full.samples.last().unwrap());
            assert_eq!(planar.stop, full.stop);
            assert!((a.x - b.x).norm() < 1e-5, "{:?} vs {:?}", a.x, b.x);
            assert!((a.v - b.v).norm() < 1e-9);
        }
    }

    /// A path traced toward a point ends soon past it with the same closest point, value and
    /// derivatives, as the full path, over a plane and a sphere, for points on, above and
    /// beside the path.
    #[test]
    fn trace_toward_ends_past_its_target_with_the_full_paths_closest_point() {
        use crate::pairs::closest_point;
        use crate::real::Dual;
        let p = [1.0, 3.0, 0.2, 8.0, 200.0, 1.5, 0.3, 6e-4];
        let pd: Vec<Dual> = p
            .iter()
            .enumerate()
            .map(|(k, &v)| Dual::constant(v).derivative(k))
            .collect();
        let o = Vector3::new(0.0, 2.0, 0.0);
        let d = Vector3::new(0.1, 0.0008, 1.0);
        let settings = TraceSettings {
            s_max_m: 10_000.0,
            ..open_sky()
        };
        for earth in [
            Earth::Flat,
            Earth::Sphere {
                radius_m: crate::earth::EARTH_RADIUS_M,
            },
        ] {
            let mut field = IndexField::new(Model::Logistic);
            field.earth = earth;
            let full = trace::<Dual>(&field, &pd, &o, &d, &settings).unwrap();
            for (k, offset) in [
                (40, Vector3::zeros()),
                (60, Vector3::new(0.0, 2.0, 0.0)),
                (70, Vector3::new(3.0, -1.0, 0.0)),
            ] {
                let target = re3(&full.samples[k].x) + offset;
                let short = trace_toward::<Dual>(&field, &pd, &o, &d, &settings, &target).unwrap();
                assert_eq!(short.stop, Stop::Past, "{earth:?} {k}");
                assert!(short.samples.len() < full.samples.len());
                let (a, b) = (
                    closest_point(&full, &target),
                    closest_point(&short, &target),
                );
                assert!(!b.at_end);
                for c in 0..3 {
                    assert_eq!(a.point[c].re, b.point[c].re);
                    assert_eq!(a.point[c].eps, b.point[c].eps);
                }
            }
        }
    }

    #[test]
    fn rk4_path_in_a_constant_gradient_is_the_exact_parabola() {
        let err = parabola_error(Integrator::Rk4 {
            step_m: 10.0,
            max_steps: 2000,
        });
        assert!(err <= 1e-3, "height error {err} m");
    }

    /// `n(h)·cos(elevation)` along a path, relative to its start.
    fn invariant_drift(
        field: &IndexField,
        p: &[f64],
        settings: &TraceSettings,
        elevation: f64,
    ) -> f64 {
        let o = Vector3::new(0.0, 1.7, 0.0);
        let d = Vector3::new(0.2 * elevation.cos(), elevation.sin(), elevation.cos());
        let path = trace::<f64>(field, p, &o, &d, settings).unwrap();
        assert!(path.samples.len() > 3);
        let inv = |s: &PathSample<f64>| {
            let t = s.v.normalize();
            field.index(p, &s.x) * (t.x * t.x + t.z * t.z).sqrt()
        };
        let i0 = inv(&path.samples[0]);
        path.samples
            .iter()
            .map(|s| ((inv(s) - i0) / i0).abs())
            .fold(0.0, f64::max)
    }

    #[test]
    fn stratified_fields_conserve_n_cos_elevation() {
        let logistic = IndexField::new(Model::Logistic);
        let p = [1.0, 2.0, 3.0, 6.0, 100.0, 1.0, 0.3, 5e-4];
        let apm = IndexField::new(Model::Apm(crate::field::Apm::new(
            crate::field::Pressure::Hydrostatic,
        )));
        let pa = [300.0, -0.0065, -3.0, 15.0, 2.0, 20.0, 0.0, 0.4];
        let settings = TraceSettings {
            s_max_m: 3000.0,
            ..TraceSettings::default()
        };
        for elevation in [-0.004, -0.001, 0.0, 0.003] {
            for (f, p) in [(&logistic, &p[..]), (&apm, &pa[..])] {
                let drift = invariant_drift(f, p, &settings, elevation);
                assert!(drift < 1e-9, "{}: drift {drift}", f.model.name());
            }
        }
    }

    #[test]
    fn inferior_mirage_ray_turns_up_before_the_ground() {
        let field = IndexField::new(Model::Logistic);
        let p = [1.0, 0.0, 8.0, 10.0, 100.0, 1.0, 0.2, 6e-4];
        let o = Vector3::new(0.0, 1.5, 0.0);
        let d = Vector3::new(0.0, -0.006, 1.0);
        let path = trace::<f64>(
            &field,
            &p,
            &o,
            &d,
            &TraceSettings {
                s_max_m: 1500.0,
                ..Default::default()
            },
        )
        .unwrap();
        let lowest = path
            .samples
            .iter()
            .map(|s| s.x.y)
            .fold(f64::INFINITY, f64::min);
        assert!(lowest > 0.0 && lowest < 1.0, "{lowest}");
        assert_eq!(path.stop, Stop::Length);
        assert!(path.samples.last().unwrap().x.y > 1.0);
    }

    #[test]
    fn ground_and_bounds_stop_the_path_exactly_there() {
        let field = IndexField::new(Model::Gradient);
        let o = Vector3::new(0.0, 2.0, 0.0);
        let down = Vector3::new(0.0, -0.01, 1.0);
        let path =
            trace::<f64>(&field, &[1.0003, 0.0], &o, &down, &TraceSettings::default()).unwrap();
        assert_eq!(path.stop, Stop::Ground);
        let end = path.samples.last().unwrap();
        assert!(
            end.x.y.abs() < 1e-9 && (end.x.z - 200.0).abs() < 1e-6,
            "{:?}",
            end.x
        );
        let settings = TraceSettings {
            bounds: Bounds {
                min: [-10.0, -10.0, -10.0],
                max: [10.0, 50.0, 123.0],
            },
            ..Default::default()
        };
        let up = Vector3::new(0.0, 0.01, 1.0);
        let path = trace::<f64>(&field, &[1.0003, 0.0], &o, &up, &settings).unwrap();
        assert_eq!(path.stop, Stop::Bounds);
        assert!((path.samples.last().unwrap().x.z - 123.0).abs() < 1e-6);
    }

    #[test]
    fn layered_paths_over_the_sphere_keep_bouguers_invariant_and_duct_around_it() {
        use crate::earth::EARTH_RADIUS_M;
        let sphere = Earth::Sphere {
            radius_m: EARTH_RADIUS_M,
        };
        let centre = Vector3::new(0.0, -EARTH_RADIUS_M, 0.0);
        let bouguer = |s: &PathSample<f64>| (s.x - centre).cross(&s.v).norm();
        let settings = TraceSettings {
            s_max_m: 60_000.0,
            bounds: Bounds {
                min: [-1e6; 3],
                max: [1e6; 3],
            },
            ..TraceSettings::default()
        };
        let o = Vector3::new(0.0, 5.0, 0.0);
        let level = Vector3::new(0.0, 0.0, 1.0);
        // Equal indices: the shells bend nothing, the path is the straight line, whose
        // altitude at arc a is (R + h0)/cos(a/R) − R.
        let mut field = IndexField::new(Model::Layered(
            Layered::new(&[(0.0, 1.0003), (10.0, 1.0003), (200.0, 1.0003)]).unwrap(),
        ));
        field.earth = sphere;
        let p = [1.0003, 1.0003, 1.0003];
        let path = trace::<f64>(&field, &p, &o, &level, &settings).unwrap();
        assert_eq!(path.samples.len(), 4, "two crossings and the end");
        for s in &path.samples {
            let arc = EARTH_RADIUS_M * sphere.up(&o).angle(&sphere.up(&s.x));
            let exact = (EARTH_RADIUS_M + 5.0) / (arc / EARTH_RADIUS_M).cos() - EARTH_RADIUS_M;
            assert!((sphere.altitude(&s.x) - exact).abs() < 1e-6, "{s:?}");
            assert!((s.v / s.n - level).norm() < 1e-12);
        }
        // A duct: a level ray 5 m up under a layer of lower index is reflected back at
        // 10 m again and again, so it follows the curve of the Earth where the straight
        // line is 283 m up after 60 km; Snell keeps n·ρ·sin ψ at every shell.
        field.model =
            Model::Layered(Layered::new(&[(0.0, 1.0003), (10.0, 1.0), (200.0, 1.0)]).unwrap());
        let p = [1.0003, 1.0, 1.0];
        let path = trace::<f64>(&field, &p, &o, &level, &settings).unwrap();
        assert_eq!(path.stop, Stop::Length);
        // Each straight chord is mirrored at 10 m, so its lowest point is at 5 m again: the
        // k-th reflection is at arc (2k + 1)·R·acos((R + 5)/(R + 10)), 8.0, 24.0, 40.1 and
        // 56.1 km.
        let a0 = EARTH_RADIUS_M * ((EARTH_RADIUS_M + 5.0) / (EARTH_RADIUS_M + 10.0)).acos();
        assert_eq!(path.samples.len(), 6, "start, four reflections, end");
        let l0 = bouguer(&path.samples[0]);
        for (k, s) in path.samples.iter().enumerate() {
            let h = sphere.altitude(&s.x);
            let arc = EARTH_RADIUS_M * sphere.up(&o).angle(&sphere.up(&s.x));
            if (1..5).contains(&k) {
                assert!((h - 10.0).abs() < 1e-6, "reflection {k} at {h} m");
                assert!(
                    (arc - (2 * k - 1) as f64 * a0).abs() < 1e-3,
                    "reflection {k} at {arc} m"
                );
            }
            assert!((0.0..=10.0 + 1e-6).contains(&h), "altitude {h}");
            assert!((bouguer(s) - l0).abs() < 1e-9 * l0);
            assert!((s.v.norm() - s.n).abs() < 1e-12);
        }
        // A steeper ray refracts out of the duct, still keeping the invariant, and its
        // derivatives in the layers' indices are the finite differences'.
        let steep = Vector3::new(0.0, 0.03, 1.0);
        let dual: Vec<crate::real::Dual> = p
            .iter()
            .enumerate()
            .map(|(k, &v)| crate::real::Dual::constant(v).derivative(k))
            .collect();
        let path = trace::<crate::real::Dual>(&field, &dual, &o, &steep, &settings).unwrap();
        let real = trace::<f64>(&field, &p, &o, &steep, &settings).unwrap();
        assert_eq!(path.samples.len(), 4);
        let l1 = bouguer(&real.samples[0]);
        assert!(
            real.samples
                .iter()
                .all(|s| (bouguer(s) - l1).abs() < 1e-9 * l1)
        );
        let end = |q: &[f64]| {
            trace::<f64>(&field, q, &o, &steep, &settings)
                .unwrap()
                .samples[2]
                .x
        };
        for k in 0..2 {
            let eps = 1e-7;
            let (mut hi, mut lo) = (p, p);
            hi[k] += eps;
            lo[k] -= eps;
            let fd = (end(&hi) - end(&lo)) / (2.0 * eps);
            for c in 0..3 {
                let exact = path.samples[2].x[c].eps[k];
                assert!(
                    (exact - fd[c]).abs() <= 1e-5 * fd[c].abs().max(1.0),
                    "d x{c}/d n{k}: {exact} vs {fd:?}"
                );
            }
        }
    }

    #[test]
    fn layered_paths_obey_snell_and_total_internal_reflection() {
        let layers = Layered::new(&[(0.0, 1.0002), (1.0, 1.0003)]).unwrap();
        let field = IndexField::new(Model::Layered(layers));
        let p = [1.0002, 1.0003];
        let o = Vector3::new(0.0, 2.0, 0.0);
        let settings = TraceSettings {
            s_max_m: 5000.0,
            ..TraceSettings::default()
        };
        // Shallow ray: n1·cos e1 = 1.0003·cos(0.01) > 1.0002, so it reflects at h = 1 m.
        let shallow = Vector3::new(0.0, -0.01, 1.0);
        let path = trace::<f64>(&field, &p, &o, &shallow, &settings).unwrap();
        assert!(path.samples.iter().all(|s| s.x.y >= 1.0 - 1e-9));
        assert_eq!(path.stop, Stop::Length);
        // Steep ray refracts into the lower layer, keeping n·cos(elevation).
        let steep = Vector3::new(0.0, -0.05, 1.0);
        let path = trace::<f64>(&field, &p, &o, &steep, &settings).unwrap();
        assert_eq!(path.stop, Stop::Ground);
        let inv = |s: &PathSample<f64>| {
            let t = s.v / s.n;
            s.n * (t.x * t.x + t.z * t.z).sqrt()
        };
        let i0 = inv(&path.samples[0]);
        for s in &path.samples {
            assert!((inv(s) - i0).abs() < 1e-14 && (s.v.norm() - s.n).abs() < 1e-14);
        }
        let (a, b) = (path.samples[1].tangent(), path.samples[0].tangent());
        assert!(
            a.y > b.y,
            "refraction into the lower index bends the ray toward the horizontal"
        );
    }
}
