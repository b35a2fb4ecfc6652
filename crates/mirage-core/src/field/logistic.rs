//! The thesis's logistic approximation (Choi 2017, Eq. 4.3).
//!
//! ```text
//! n(h) = k_s / (|n_bg| + |n_inv| + |n_hotspot|)
//!        · ( f(n_bg, a_bg, 0, h) + f(n_inv, −a_inv, h_ciso, h) + f(n_hotspot, a_hotspot, 0, h) ) + 1
//! f(L, k, x0, x) = L / (1 + e^((x0 − x)/k))
//! ```
//! Parameters are the effective values of Eq. 4.3. The thesis's optimizer multiplied its
//! variables by 10 (`a_bg`), 0.1 (`a_inv`), 0.3 (`a_hotspot`) and 0.003 (`k_s`) before
//! evaluating the model; those factors survive only as [`ParamSpec::scale`].

use super::{FieldError, ParamSpec};
use crate::real::{Real, sigmoid};

pub(super) fn specs() -> Vec<ParamSpec> {
    vec![
        ParamSpec::new("n_bg", 1.0, 0.0, 10.0, 1.0),
        ParamSpec::new("n_inv", 0.2, 0.0, 10.0, 1.0),
        ParamSpec::new("n_hotspot", 0.2, 0.0, 10.0, 1.0),
        ParamSpec::new("h_ciso", 10.0, 0.0, 200.0, 1.0).height(),
        ParamSpec::new("a_bg", 100.0, 1.0, 10_000.0, 10.0),
        ParamSpec::new("a_inv", 1.0, 0.02, 100.0, 0.1),
        ParamSpec::new("a_hotspot", 0.3, 0.01, 30.0, 0.3),
        ParamSpec::new("k_s", 2.0e-5, 1.0e-7, 3.0e-3, 0.003),
    ]
}

/// `f_logistic(L, k, x0, x)` and its derivative in `x`, given `1/k` (one reciprocal in place
/// of two divisions: this runs six times per integrator step).
fn f_logistic<T: Real>(l: T, inv_k: T, x0: T, x: T) -> (T, T) {
    let s = sigmoid((x - x0) * inv_k);
    let ls = l * s;
    (ls, ls * (T::one() - s) * inv_k)
}

/// `n(h)` and `dn/dh`, Eq. 4.3.
pub(super) fn index<T: Real>(p: &[T], h: T) -> (T, T) {
    let [n_bg, n_inv, n_hs, h_ciso, a_bg, a_inv, a_hs, k_s] =
        [p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7]];
    let norm = n_bg.abs() + n_inv.abs() + n_hs.abs();
    if norm.val() == 0.0 {
        // Every term is zero as well: the field is the baseline.
        return (T::one(), T::zero());
    }
    let (bg, dbg) = f_logistic(n_bg, a_bg.recip(), T::zero(), h);
    let (inv, dinv) = f_logistic(n_inv, -a_inv.recip(), h_ciso, h);
    let (hs, dhs) = f_logistic(n_hs, a_hs.recip(), T::zero(), h);
    let k = k_s / norm;
    (k * (bg + inv + hs) + T::one(), k * (dbg + dinv + dhs))
}

pub(super) fn validate(p: &[f64]) -> Result<(), FieldError> {
    for (i, name) in [(4, "a_bg"), (5, "a_inv"), (6, "a_hotspot")] {
        if p[i] == 0.0 {
            return Err(FieldError {
                param: Some(name.to_string()),
                message: format!("`{name}` must not be zero (it divides the height)"),
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::super::tests::{check_gradient, check_param_derivatives, sample_points};
    use super::super::{IndexField, Model};
    use super::*;

    #[test]
    fn matches_eq_4_3_written_out() {
        let p = [1.5, 0.7, 0.4, 12.0, 80.0, 2.0, 0.5, 2.5e-4];
        for h in [0.0, 0.4, 3.0, 12.0, 50.0] {
            let f = |l: f64, k: f64, x0: f64| l / (1.0 + ((x0 - h) / k).exp());
            let expected = 2.5e-4 / (1.5 + 0.7 + 0.4)
                * (f(1.5, 80.0, 0.0) + f(0.7, -2.0, 12.0) + f(0.4, 0.5, 0.0))
                + 1.0;
            let (n, _) = index(&p, h);
            assert!((n - expected).abs() < 1e-15, "h={h}: {n} vs {expected}");
        }
    }

    #[test]
    fn gradient_and_parameter_derivatives_match_central_differences() {
        let field = IndexField::new(Model::Logistic);
        let p = [1.5, 0.7, 0.4, 12.0, 80.0, 2.0, 0.5, 2.5e-4];
        check_gradient(&field, &p, &sample_points());
        check_param_derivatives(&field, &p, &sample_points());
    }

    #[test]
    fn all_zero_amplitudes_give_the_baseline() {
        let p = [0.0, 0.0, 0.0, 12.0, 80.0, 2.0, 0.5, 2.5e-4];
        assert_eq!(index(&p, 3.0), (1.0, 0.0));
    }
}
