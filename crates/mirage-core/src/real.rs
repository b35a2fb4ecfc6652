//! The scalar type every physics function is generic over.
//!
//! Fields and the integrator are written once for a [`Real`]: plain `f64` when only values are
//! needed (rendering, BOBYQA), or a forward-mode dual number [`Dual`] (a [`Jet`]) when the
//! Levenberg–Marquardt solver needs exact derivatives of a light path with respect to the field
//! parameters. Step sizes and stopping decisions are always taken on the real part, so a dual
//! trace differentiates the same discrete path that a plain trace computes.

pub use crate::jet::Jet;
use nalgebra::Vector3;
use num_dual::DualNum;

/// Most free parameters one solve can differentiate at once.
pub const MAX_FREE: usize = 8;

/// A value with the derivatives with respect to up to [`MAX_FREE`] free parameters.
pub type Dual = Jet<MAX_FREE>;

/// A scalar the physics can be evaluated in: `f64`, [`Dual`], or num-dual's `Dual` over
/// either (the height slope of [`with_height_slope`]).
pub trait Real:
    DualNum<Primitive = f64>
    + Copy
    + nalgebra::Scalar
    + nalgebra::ClosedAddAssign
    + nalgebra::ClosedSubAssign
    + nalgebra::ClosedMulAssign
    + nalgebra::ClosedDivAssign
    + num_traits::Zero
{
    /// The real part.
    fn val(&self) -> f64 {
        self.re()
    }
    /// A constant (zero derivative).
    fn cst(x: f64) -> Self {
        Self::from(x)
    }
    /// Zero with every derivative zero too: a term it multiplies can be skipped without
    /// losing a derivative (comparisons look at the value only, so `x == 0` cannot tell).
    fn is_constant_zero(&self) -> bool;
}

impl Real for f64 {
    fn is_constant_zero(&self) -> bool {
        *self == 0.0
    }
}

impl<const N: usize> Real for Jet<N> {
    fn is_constant_zero(&self) -> bool {
        self.re == 0.0 && self.eps.iter().all(|&e| e == 0.0)
    }
}

impl<T: Real> Real for num_dual::Dual<T> {
    fn is_constant_zero(&self) -> bool {
        self.re.is_constant_zero() && self.eps.is_constant_zero()
    }
}

/// The real part of a vector.
pub fn re3<T: Real>(v: &Vector3<T>) -> Vector3<f64> {
    v.map(|c| c.val())
}

/// A constant vector in any scalar.
pub fn cst3<T: Real>(v: &Vector3<f64>) -> Vector3<T> {
    v.map(T::cst)
}

/// `f(p, h)` and its derivative in the height `h`, exactly: `h` enters as a dual over `T`,
/// so the parameters' own derivatives ride inside. For models whose `n` comes through
/// formulas too tangled to differentiate by hand (the index of real air); `f` gets the
/// model's first `N` parameters, lifted (in an array: this runs at every evaluation),
/// zeros past the end of `p`.
pub fn with_height_slope<T: Real, const N: usize>(
    p: &[T],
    h: T,
    f: impl Fn(&[num_dual::Dual<T>; N], num_dual::Dual<T>) -> num_dual::Dual<T>,
) -> (T, T) {
    let q = std::array::from_fn(|i| {
        num_dual::Dual::new(p.get(i).copied().unwrap_or_else(T::zero), T::zero())
    });
    let y = f(&q, num_dual::Dual::new(h, T::one()));
    (y.re, y.eps)
}

/// Where [`sigmoid`] is taken as saturated.
const SATURATED: f64 = 40.0;

/// `1 / (1 + e^(-z))`, without overflow for large `|z|` in either the value or its derivatives.
#[inline]
pub fn sigmoid<T: Real>(z: T) -> T {
    // Past ±40 the logistic is 1 or 0 to within 4·10⁻¹⁸, its slope too: the exponential
    // (and the derivatives' arithmetic) is skipped.
    if z.val() > SATURATED {
        T::one()
    } else if z.val() < -SATURATED {
        T::zero()
    } else if z.val() >= 0.0 {
        (T::one() + (-z).exp()).recip()
    } else {
        let e = z.exp();
        e / (T::one() + e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sigmoid_is_finite_and_symmetric_far_out() {
        for z in [-800.0, -40.0, -1.0, 0.0, 1.0, 40.0, 800.0] {
            let s: f64 = sigmoid(z);
            assert!(s.is_finite());
            assert!((s + sigmoid(-z) - 1.0).abs() < 1e-15);
        }
        let d = sigmoid(Dual::constant(-800.0).derivative(0));
        assert!(d.eps[0].is_finite());
    }

    #[test]
    fn constant_zero_means_no_derivative_either() {
        assert!(0.0.is_constant_zero() && !1e-300.is_constant_zero());
        assert!(Dual::constant(0.0).is_constant_zero());
        assert!(!Dual::constant(0.0).derivative(3).is_constant_zero());
        let nested = |re: Dual, eps: Dual| num_dual::Dual::new(re, eps).is_constant_zero();
        assert!(nested(Dual::constant(0.0), Dual::constant(0.0)));
        assert!(!nested(Dual::constant(0.0), Dual::constant(1.0)));
        assert!(!nested(
            Dual::constant(0.0).derivative(0),
            Dual::constant(0.0)
        ));
    }
}
