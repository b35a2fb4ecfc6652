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

/// The three layers of Eq. 4.3 with what does not depend on `h` worked out once per path:
/// each layer's amplitude `k_s·n_j/Σ|n|` and reciprocal width. A path evaluates the model at
/// six stages per integrator step; the four divisions this saves were a quarter of each.
#[derive(Clone, Copy, Debug)]
pub(super) struct Layers<T> {
    amplitude: [T; 3],
    inv_width: [T; 3],
    h_ciso: T,
}

/// [`Layers`] of the parameters `p` (Eq. 4.3's order).
pub(super) fn layers<T: Real>(p: &[T]) -> Layers<T> {
    let [n_bg, n_inv, n_hs, h_ciso, a_bg, a_inv, a_hs, k_s] =
        [p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7]];
    let norm = n_bg.abs() + n_inv.abs() + n_hs.abs();
    // All amplitudes zero: every term is zero as well, and the field is the baseline.
    let k = if norm.val() == 0.0 {
        T::zero()
    } else {
        k_s / norm
    };
    Layers {
        amplitude: [n_bg * k, n_inv * k, n_hs * k],
        inv_width: [a_bg.recip(), -a_inv.recip(), a_hs.recip()],
        h_ciso,
    }
}

impl<T: Real> Layers<T> {
    /// `n(h)` and `dn/dh`, Eq. 4.3: each layer is `L·s` with `s` the logistic sigmoid of
    /// `(h − x0)/k`, whose slope is `L·s·(1 − s)/k`.
    #[inline]
    pub(super) fn index(&self, h: T) -> (T, T) {
        let layer = |j: usize, x0: T| {
            let s = sigmoid((h - x0) * self.inv_width[j]);
            let ls = self.amplitude[j] * s;
            (ls, ls * (T::one() - s) * self.inv_width[j])
        };
        let (bg, dbg) = layer(0, T::zero());
        let (inv, dinv) = layer(1, self.h_ciso);
        let (hs, dhs) = layer(2, T::zero());
        let (sum, dndh) = (bg + inv + hs, dbg + dinv + dhs);
        (sum + T::one(), dndh)
    }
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
            let (n, _) = layers(&p).index(h);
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
        assert_eq!(layers(&p).index(3.0), (1.0, 0.0));
    }
}
