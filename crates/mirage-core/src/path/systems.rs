//! The ray equation in the states the integrator steps: the full 3D state, and the reduced
//! states of fields stratified over a flat or a round Earth.

use super::PathSample;
use crate::field::Prepared;
use crate::real::{Real, cst3};
use nalgebra::{SVector, Vector3};

/// A ray equation in some state: its rate, and the path sample a state stands for.
///
/// Three systems share one integrator: [`Free`], the full 3D state `(x, v)`, [`Planar`],
/// the reduced state of a stratified field, and [`Radial`], that of a spherically
/// stratified one.
pub(super) trait System<T: Real, const N: usize> {
    /// `dy/ds` and `n` at `y`.
    fn rate(&self, y: &SVector<T, N>) -> (SVector<T, N>, T);
    fn sample(&self, s_m: f64, y: &SVector<T, N>, n: T) -> PathSample<T>;
    /// What [`System::beyond`] reads of a target, found once per path.
    type Aim;
    /// `target` as [`System::beyond`] reads it, where the system bounds the distance to it:
    /// the reduced systems move monotonically along their plane, so once past the target
    /// they only draw away from it.
    fn aim(&self, _target: &Vector3<f64>) -> Option<Self::Aim> {
        None
    }
    /// Once the path is past the aimed target, a lower bound on the squared distance to it
    /// of every point the path reaches from state `y` on.
    fn beyond(&self, _aim: &Self::Aim, _y: &SVector<T, N>) -> Option<f64> {
        None
    }
}

/// The ray equation (thesis §4.2) in 3D: `y = (x, v)`, `dy/ds = (v/n, ∇n)`.
pub(super) struct Free<'a, T: Real> {
    pub(super) field: Prepared<'a, T>,
}

impl<T: Real> System<T, 6> for Free<'_, T> {
    type Aim = ();

    fn rate(&self, y: &SVector<T, 6>) -> (SVector<T, 6>, T) {
        let x = Vector3::new(y[0], y[1], y[2]);
        let v = Vector3::new(y[3], y[4], y[5]);
        let (n, g) = self.field.index_and_gradient(&x);
        let dx = v / n;
        (SVector::from([dx.x, dx.y, dx.z, g.x, g.y, g.z]), n)
    }

    fn sample(&self, s_m: f64, y: &SVector<T, 6>, n: T) -> PathSample<T> {
        PathSample {
            s_m,
            x: Vector3::new(y[0], y[1], y[2]),
            v: Vector3::new(y[3], y[4], y[5]),
            n,
        }
    }
}

/// The ray equation (thesis §4.2) of a stratified field, `n = n(h)`, reduced to the ray's
/// vertical plane.
///
/// There `n·cos(elevation)` is conserved, so the horizontal part of `v` is the constant
/// `β·ê` (`ê` the horizontal launch direction). The state is `y = (r, h, w)`: horizontal
/// distance from the origin, height and the vertical part of `v`, with
/// `dr/ds = β/n`, `dh/ds = w/n`, `dw/ds = dn/dh` — half the 3D state, one altitude lookup
/// per stage and no 3D gradient.
pub(super) struct Planar<'a, T: Real> {
    pub(super) field: Prepared<'a, T>,
    pub(super) origin: Vector3<f64>,
    pub(super) e: Vector3<f64>,
    pub(super) beta: T,
}

impl<T: Real> System<T, 3> for Planar<'_, T> {
    fn rate(&self, y: &SVector<T, 3>) -> (SVector<T, 3>, T) {
        let (n, dndh) = self.field.altitude_index(y[1]);
        let inv = n.recip();
        (SVector::from([self.beta * inv, y[2] * inv, dndh]), n)
    }

    fn sample(&self, s_m: f64, y: &SVector<T, 3>, n: T) -> PathSample<T> {
        let o = cst3::<T>(&self.origin);
        PathSample {
            s_m,
            x: Vector3::new(o.x + y[0] * self.e.x, y[1], o.z + y[0] * self.e.z),
            v: Vector3::new(self.beta * self.e.x, y[2], self.beta * self.e.z),
            n,
        }
    }

    /// The target's distance `r_t` along `ê` and its squared offset `ℓ²` across the plane.
    type Aim = (f64, f64);

    fn aim(&self, target: &Vector3<f64>) -> Option<(f64, f64)> {
        let rel = target - self.origin;
        let r_t = rel.x * self.e.x + rel.z * self.e.z;
        Some((r_t, (rel.x * rel.x + rel.z * rel.z - r_t * r_t).max(0.0)))
    }

    /// `r` only grows (`dr/ds = β/n > 0`), and a point at `r` is at least `r − r_t` from the
    /// target along `ê`, besides `ℓ` across the plane.
    fn beyond(&self, &(r_t, across2): &(f64, f64), y: &SVector<T, 3>) -> Option<f64> {
        let along = y[0].val() - r_t;
        (along > 0.0).then_some(along * along + across2)
    }
}

/// The ray equation (thesis §4.2) of a spherically stratified field, `n = n(h)` with
/// `h = |x − c| − R`, reduced to the ray's plane through the centre.
///
/// There Bouguer's `L = n·ρ·sin ψ` (`ρ = R + h`, `ψ` from the radial) is conserved. The state
/// is `y = (φ, h, w)`: the central angle from the origin, the altitude and the radial part of
/// `v`, with `dφ/ds = L/(n ρ²)`, `dh/ds = w/n`, `dw/ds = dn/dh + L²/(n ρ³)` — the altitude
/// as a state keeps the millimetres that `ρ` would lose.
pub(super) struct Radial<'a, T: Real> {
    pub(super) field: Prepared<'a, T>,
    pub(super) origin: Vector3<f64>,
    /// The origin's altitude.
    pub(super) h0: f64,
    pub(super) radius_m: f64,
    /// Up at the origin, and the launch direction's part across it (unit).
    pub(super) up: Vector3<f64>,
    pub(super) e: Vector3<f64>,
    pub(super) l: T,
}

impl<T: Real> System<T, 3> for Radial<'_, T> {
    fn rate(&self, y: &SVector<T, 3>) -> (SVector<T, 3>, T) {
        let (n, dndh) = self.field.altitude_index(y[1]);
        let inv = n.recip();
        let inv_rho = (y[1] + self.radius_m).recip();
        let spin = self.l * inv * inv_rho * inv_rho;
        (
            SVector::from([spin, y[2] * inv, dndh + self.l * spin * inv_rho]),
            n,
        )
    }

    fn sample(&self, s_m: f64, y: &SVector<T, 3>, n: T) -> PathSample<T> {
        let (phi, h, w) = (y[0], y[1], y[2]);
        let rho = h + self.radius_m;
        // One sine and cosine, of φ/2: sin φ = 2 s c and 1 − cos φ = 2 s².
        let (half_sin, half_cos) = (phi * 0.5).sin_cos();
        let versine = half_sin * half_sin * 2.0;
        let (sin, cos) = (half_sin * half_cos * 2.0, T::one() - versine);
        // x − o along up: (h − h0) − ρ(1 − cos φ), without the cancellation of ρ cos φ − ρ0.
        let rise = h - self.h0 - rho * versine;
        let (up, e) = (cst3::<T>(&self.up), cst3::<T>(&self.e));
        let radial = up * cos + e * sin;
        let along = e * cos - up * sin;
        PathSample {
            s_m,
            x: cst3::<T>(&self.origin) + up * rise + e * (rho * sin),
            v: radial * w + along * (self.l / rho),
            n,
        }
    }

    /// The target from the centre: its parts `(a, b)` along (up, `ê`), `ρ_t² = a² + b²`,
    /// and its squared offset across the plane.
    type Aim = [f64; 4];

    fn aim(&self, target: &Vector3<f64>) -> Option<[f64; 4]> {
        let centre = self.origin - self.up * (self.radius_m + self.h0);
        let q = target - centre;
        let (a, b) = (q.dot(&self.up), q.dot(&self.e));
        let rho2 = a * a + b * b;
        Some([a, b, rho2, (q.norm_squared() - rho2).max(0.0)])
    }

    /// `φ` only grows (`dφ/ds = L/(n ρ²) > 0`). The target's in-plane part is at angle `φ_t`
    /// and distance `ρ_t` from the centre: a point at angle `φ > φ_t` is at least
    /// `ρ_t·sin(φ − φ_t)` from it in the plane, or `ρ_t` once `φ − φ_t > π/2`, besides its
    /// offset across the plane; `ρ_t·sin(φ − φ_t) = a sin φ − b cos φ` and
    /// `ρ_t·cos(φ − φ_t) = a cos φ + b sin φ`.
    fn beyond(&self, &[a, b, rho2, across2]: &[f64; 4], y: &SVector<T, 3>) -> Option<f64> {
        let (sin, cos) = y[0].val().sin_cos();
        let ahead = a * sin - b * cos;
        let in_plane = if a * cos + b * sin > 0.0 {
            ahead * ahead
        } else {
            rho2
        };
        (ahead > 0.0).then_some(in_plane + across2)
    }
}

pub(super) fn finite<T: Real, const N: usize>(y: &SVector<T, N>) -> bool {
    y.iter().all(|c| c.val().is_finite())
}
