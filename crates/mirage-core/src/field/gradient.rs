//! The constant-gradient atmosphere `n² = n0² + α·h`.
//!
//! Its rays are exact parabolas, `h = h0 + x·tanθ0 + α·x²/(4β²)` with `β = n0·cosθ0`, which
//! makes it the reference case for the integrators.

use super::{FieldError, ParamSpec};
use crate::real::Real;

pub(super) fn specs() -> Vec<ParamSpec> {
    vec![
        ParamSpec::new("n0", 1.000_293, 1.0, 1.01, 1e-4),
        ParamSpec::new("alpha", -4.6e-8, -1e-3, 1e-3, 1e-6),
    ]
}

pub(super) fn index<T: Real>(p: &[T], h: T) -> (T, T) {
    let n = (p[0] * p[0] + p[1] * h).sqrt();
    (n, p[1] / (n * 2.0))
}

pub(super) fn validate(p: &[f64], h_lo: f64, h_hi: f64) -> Result<(), FieldError> {
    let lowest = (p[0] * p[0] + p[1] * h_lo).min(p[0] * p[0] + p[1] * h_hi);
    if lowest <= 0.0 {
        return Err(FieldError {
            param: Some("alpha".into()),
            message: format!(
                "n² = n0² + alpha·h falls to {lowest:.3e} inside the scene's heights [{h_lo}, {h_hi}] m"
            ),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::super::tests::{check_gradient, check_param_derivatives, sample_points};
    use super::super::{IndexField, Model};

    #[test]
    fn gradient_matches_central_differences() {
        let field = IndexField::new(Model::Gradient);
        let p = [1.0003, -3e-6];
        check_gradient(&field, &p, &sample_points());
        check_param_derivatives(&field, &p, &sample_points());
    }

    #[test]
    fn rejects_a_negative_square() {
        assert!(super::validate(&[1.0, -0.01], 0.0, 200.0).is_err());
        assert!(super::validate(&[1.0, -0.01], 0.0, 50.0).is_ok());
    }
}
