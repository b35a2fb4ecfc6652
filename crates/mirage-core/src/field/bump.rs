//! A localized 3D term: a Gaussian hot (or cold) spot added to any altitude model,
//! `Δn(x) = A·exp(−|x − c|² / (2r²))`, so fields are not limited to altitude (thesis ch. 7).

use super::ParamSpec;
use crate::real::Real;
use nalgebra::Vector3;

/// A Gaussian bump with a fixed centre and radius; its amplitude is a parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct Bump {
    pub center: Vector3<f64>,
    pub radius_m: f64,
    pub amplitude: f64,
}

impl Bump {
    /// Largest `|amplitude|`: a Δn of 10⁻³ is three times all of air's refractivity.
    pub const AMPLITUDE_BOUND: f64 = 1e-3;
    /// Beyond this `|x − c|²/r²` the bump is exactly zero (e^−40 ≈ 4·10⁻¹⁸ of its amplitude,
    /// below any f64 sum with 1), so tracers can skip it.
    pub const CUTOFF_Q: f64 = 80.0;

    pub(super) fn spec(&self, i: usize) -> ParamSpec {
        ParamSpec::new(
            &format!("bump{i}_amplitude"),
            self.amplitude,
            -Self::AMPLITUDE_BOUND,
            Self::AMPLITUDE_BOUND,
            1e-5,
        )
    }

    /// `Δn(x)` and `∇Δn(x)` for amplitude `a`.
    pub(super) fn index_and_gradient<T: Real>(&self, a: T, x: &Vector3<T>) -> (T, Vector3<T>) {
        let d = x - self.center.map(T::cst);
        let r2 = self.radius_m * self.radius_m;
        let q = d.dot(&d) / r2;
        if q.val() > Self::CUTOFF_Q {
            return (T::zero(), Vector3::zeros());
        }
        let dn = a * (q * -0.5).exp();
        (dn, d * (-dn / r2))
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::{check_gradient, check_param_derivatives};
    use super::super::{IndexField, Model};
    use super::*;

    #[test]
    fn gradient_matches_central_differences_in_all_three_axes() {
        let mut field = IndexField::new(Model::Logistic);
        field.bumps.push(Bump {
            center: Vector3::new(2.0, 1.0, 30.0),
            radius_m: 4.0,
            amplitude: 2e-5,
        });
        let mut p = field.default_params();
        p[8] = 3e-5;
        let pts: Vec<_> = [
            (0.0, 0.5, 28.0),
            (5.0, 2.0, 33.0),
            (2.0, 1.0, 30.0),
            (-1.0, 7.0, 40.0),
        ]
        .iter()
        .map(|&(x, y, z)| Vector3::new(x, y, z))
        .collect();
        check_gradient(&field, &p, &pts);
        check_param_derivatives(&field, &p, &pts);
        assert!(!field.is_stratified());
    }
}
