//! [`Jet`]: a value with its first derivatives in `N` directions, always stored.
//!
//! num-dual's `DualSVec64` keeps its derivative part in an `Option`, so that constants carry
//! none; every operation then branches on both operands and moves an 80-byte value. The
//! solver's dual traces are almost all arithmetic between non-constant values, and there the
//! option only costs: the logistic field's value and gradient took 90 ns in `DualSVec64<8>`
//! against 55 ns with a plain array (and 20 ns in `f64`). `Jet` is that plain array. It
//! implements num-dual's [`DualNum`], so the physics stays written once for [`crate::real::Real`]
//! and num-dual's own types (the nested `Dual<Jet>` of a height slope) still work over it.
//! Comparisons, as in num-dual, look at the value only, so a trace in `Jet` takes the same
//! branches as one in `f64`.

use num_dual::{DualNum, DualStruct, Mappable};
use num_traits::{FromPrimitive, Inv, Num, One, Signed, Zero};
use std::fmt;
use std::iter::{Product, Sum};
use std::ops::{
    Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Rem, RemAssign, Sub, SubAssign,
};

/// `re + Σ eps[k]·ε_k` with `ε_j·ε_k = 0`: forward-mode derivatives in `N` directions.
#[derive(Clone, Copy, Debug)]
pub struct Jet<const N: usize> {
    /// The value.
    pub re: f64,
    /// Its derivative along each direction.
    pub eps: [f64; N],
}

impl<const N: usize> Jet<N> {
    /// A constant: no derivative.
    pub const fn constant(re: f64) -> Self {
        Jet { re, eps: [0.0; N] }
    }

    /// Independent variable `index`: derivative one along it, zero along the others.
    pub fn derivative(mut self, index: usize) -> Self {
        self.eps = [0.0; N];
        self.eps[index] = 1.0;
        self
    }

    /// `f(self)` from `f0 = f(re)` and `f1 = f'(re)`.
    #[inline]
    fn chain(&self, f0: f64, f1: f64) -> Self {
        Jet {
            re: f0,
            eps: self.eps.map(|e| e * f1),
        }
    }

    /// `a·self + b·other` in the derivative part, with the value `re`.
    #[inline]
    fn combine(re: f64, a: f64, x: &Self, b: f64, y: &Self) -> Self {
        Jet {
            re,
            eps: std::array::from_fn(|k| a * x.eps[k] + b * y.eps[k]),
        }
    }
}

impl<const N: usize> Add<&Jet<N>> for Jet<N> {
    type Output = Jet<N>;
    #[inline]
    fn add(self, o: &Jet<N>) -> Jet<N> {
        Jet::combine(self.re + o.re, 1.0, &self, 1.0, o)
    }
}

impl<const N: usize> Sub<&Jet<N>> for Jet<N> {
    type Output = Jet<N>;
    #[inline]
    fn sub(self, o: &Jet<N>) -> Jet<N> {
        Jet::combine(self.re - o.re, 1.0, &self, -1.0, o)
    }
}

impl<const N: usize> Mul<&Jet<N>> for Jet<N> {
    type Output = Jet<N>;
    #[inline]
    fn mul(self, o: &Jet<N>) -> Jet<N> {
        Jet::combine(self.re * o.re, o.re, &self, self.re, o)
    }
}

impl<const N: usize> Div<&Jet<N>> for Jet<N> {
    type Output = Jet<N>;
    #[inline]
    fn div(self, o: &Jet<N>) -> Jet<N> {
        let inv = o.re.recip();
        let q = self.re * inv;
        Jet::combine(q, inv, &self, -q * inv, o)
    }
}

/// `a % b = a − b·trunc(a/b)`; `trunc` is flat almost everywhere.
impl<const N: usize> Rem<&Jet<N>> for Jet<N> {
    type Output = Jet<N>;
    #[inline]
    fn rem(self, o: &Jet<N>) -> Jet<N> {
        let t = (self.re / o.re).trunc();
        Jet::combine(self.re % o.re, 1.0, &self, -t, o)
    }
}

/// The owned forms of each operator, and the compound assignments, through the borrowed one.
macro_rules! forward {
    ($($op:ident $f:ident $aop:ident $af:ident),*) => {$(
        impl<const N: usize> $op for Jet<N> {
            type Output = Jet<N>;
            #[inline]
            fn $f(self, o: Jet<N>) -> Jet<N> {
                self.$f(&o)
            }
        }
        impl<const N: usize> $aop for Jet<N> {
            #[inline]
            fn $af(&mut self, o: Jet<N>) {
                *self = (*self).$f(&o);
            }
        }
        impl<const N: usize> $aop<f64> for Jet<N> {
            #[inline]
            fn $af(&mut self, o: f64) {
                *self = (*self).$f(o);
            }
        }
    )*};
}
forward!(
    Add add AddAssign add_assign,
    Sub sub SubAssign sub_assign,
    Mul mul MulAssign mul_assign,
    Div div DivAssign div_assign,
    Rem rem RemAssign rem_assign
);

/// With a plain number: its derivative part is zero, so only the value, or a scaling of
/// the derivatives, is worked out (the integrator's tableau weights and the physics'
/// constants make most of a dual trace's operations these).
impl<const N: usize> Add<f64> for Jet<N> {
    type Output = Jet<N>;
    #[inline]
    fn add(self, o: f64) -> Jet<N> {
        Jet {
            re: self.re + o,
            eps: self.eps,
        }
    }
}

impl<const N: usize> Sub<f64> for Jet<N> {
    type Output = Jet<N>;
    #[inline]
    fn sub(self, o: f64) -> Jet<N> {
        self + -o
    }
}

impl<const N: usize> Mul<f64> for Jet<N> {
    type Output = Jet<N>;
    #[inline]
    fn mul(self, o: f64) -> Jet<N> {
        self.chain(self.re * o, o)
    }
}

impl<const N: usize> Div<f64> for Jet<N> {
    type Output = Jet<N>;
    #[inline]
    fn div(self, o: f64) -> Jet<N> {
        self.chain(self.re / o, o.recip())
    }
}

impl<const N: usize> Rem<f64> for Jet<N> {
    type Output = Jet<N>;
    #[inline]
    fn rem(self, o: f64) -> Jet<N> {
        self % Jet::constant(o)
    }
}

impl<const N: usize> Neg for Jet<N> {
    type Output = Jet<N>;
    #[inline]
    fn neg(self) -> Jet<N> {
        self.chain(-self.re, -1.0)
    }
}

impl<const N: usize> Zero for Jet<N> {
    fn zero() -> Self {
        Jet::constant(0.0)
    }
    fn is_zero(&self) -> bool {
        self.re == 0.0
    }
}

impl<const N: usize> One for Jet<N> {
    fn one() -> Self {
        Jet::constant(1.0)
    }
}

impl<const N: usize> Num for Jet<N> {
    type FromStrRadixErr = <f64 as Num>::FromStrRadixErr;
    fn from_str_radix(s: &str, radix: u32) -> Result<Self, Self::FromStrRadixErr> {
        f64::from_str_radix(s, radix).map(Jet::constant)
    }
}

impl<const N: usize> Signed for Jet<N> {
    fn abs(&self) -> Self {
        if self.re < 0.0 { -*self } else { *self }
    }
    fn abs_sub(&self, other: &Self) -> Self {
        if self.re > other.re {
            *self - other
        } else {
            Jet::zero()
        }
    }
    fn signum(&self) -> Self {
        Jet::constant(self.re.signum())
    }
    fn is_positive(&self) -> bool {
        self.re.is_sign_positive()
    }
    fn is_negative(&self) -> bool {
        self.re.is_sign_negative()
    }
}

impl<const N: usize> Inv for Jet<N> {
    type Output = Jet<N>;
    fn inv(self) -> Jet<N> {
        self.recip()
    }
}

impl<const N: usize> Sum for Jet<N> {
    fn sum<I: Iterator<Item = Self>>(iter: I) -> Self {
        iter.fold(Jet::zero(), |a, b| a + b)
    }
}

impl<const N: usize> Product for Jet<N> {
    fn product<I: Iterator<Item = Self>>(iter: I) -> Self {
        iter.fold(Jet::one(), |a, b| a * b)
    }
}

impl<const N: usize> FromPrimitive for Jet<N> {
    fn from_i64(n: i64) -> Option<Self> {
        f64::from_i64(n).map(Jet::constant)
    }
    fn from_u64(n: u64) -> Option<Self> {
        f64::from_u64(n).map(Jet::constant)
    }
    fn from_f64(n: f64) -> Option<Self> {
        Some(Jet::constant(n))
    }
}

impl<const N: usize> From<f64> for Jet<N> {
    fn from(x: f64) -> Self {
        Jet::constant(x)
    }
}

impl<const N: usize> DualStruct for Jet<N> {
    type Real = f64;
    type Inner = f64;
    fn re(&self) -> f64 {
        self.re
    }
    fn from_inner(inner: &f64) -> Self {
        Jet::constant(*inner)
    }
}

impl<const N: usize> Mappable<Self> for Jet<N> {
    type Output<O> = O;
    fn map_dual<G: Fn(Self) -> O, O>(self, g: G) -> O {
        g(self)
    }
}

impl<const N: usize> fmt::Display for Jet<N> {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "{} + {:?}ε", self.re, self.eps)
    }
}

impl<const N: usize> PartialEq for Jet<N> {
    fn eq(&self, other: &Self) -> bool {
        self.re == other.re
    }
}

impl<const N: usize> PartialEq<f64> for Jet<N> {
    fn eq(&self, other: &f64) -> bool {
        self.re == *other
    }
}

impl<const N: usize> PartialOrd for Jet<N> {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        self.re.partial_cmp(&other.re)
    }
}

impl<const N: usize> PartialOrd<f64> for Jet<N> {
    fn partial_cmp(&self, other: &f64) -> Option<std::cmp::Ordering> {
        self.re.partial_cmp(other)
    }
}

impl<const N: usize> DualNum for Jet<N> {
    type Primitive = f64;
    const NDERIV: usize = 1;
    type InnerDual = f64;

    fn from_re(re: f64) -> Self {
        Jet::constant(re)
    }
    fn scale(self, factor: &f64) -> Self {
        self.chain(self.re * factor, *factor)
    }
    #[inline]
    fn recip(&self) -> Self {
        let r = self.re.recip();
        self.chain(r, -r * r)
    }
    fn powi(&self, n: i32) -> Self {
        match n {
            0 => Jet::one(),
            1 => *self,
            _ => {
                let p = self.re.powi(n - 1);
                self.chain(p * self.re, f64::from(n) * p)
            }
        }
    }
    fn powf(&self, n: f64) -> Self {
        if n == 0.0 {
            Jet::one()
        } else if n == 1.0 {
            *self
        } else {
            let p = self.re.powf(n - 1.0);
            self.chain(p * self.re, n * p)
        }
    }
    #[inline]
    fn sqrt(&self) -> Self {
        let s = self.re.sqrt();
        self.chain(s, 0.5 / s)
    }
    fn cbrt(&self) -> Self {
        let c = self.re.cbrt();
        self.chain(c, c / (3.0 * self.re))
    }
    #[inline]
    fn exp(&self) -> Self {
        let e = self.re.exp();
        self.chain(e, e)
    }
    fn exp2(&self) -> Self {
        let e = self.re.exp2();
        self.chain(e, e * std::f64::consts::LN_2)
    }
    fn exp_m1(&self) -> Self {
        self.chain(self.re.exp_m1(), self.re.exp())
    }
    fn ln(&self) -> Self {
        self.chain(self.re.ln(), self.re.recip())
    }
    fn log(&self, base: f64) -> Self {
        self.chain(self.re.log(base), (self.re * base.ln()).recip())
    }
    fn log2(&self) -> Self {
        self.chain(self.re.log2(), (self.re * std::f64::consts::LN_2).recip())
    }
    fn log10(&self) -> Self {
        self.chain(self.re.log10(), (self.re * std::f64::consts::LN_10).recip())
    }
    fn ln_1p(&self) -> Self {
        self.chain(self.re.ln_1p(), (1.0 + self.re).recip())
    }
    fn sin(&self) -> Self {
        let (s, c) = self.re.sin_cos();
        self.chain(s, c)
    }
    fn cos(&self) -> Self {
        let (s, c) = self.re.sin_cos();
        self.chain(c, -s)
    }
    fn tan(&self) -> Self {
        let t = self.re.tan();
        self.chain(t, 1.0 + t * t)
    }
    #[inline]
    fn sin_cos(&self) -> (Self, Self) {
        let (s, c) = self.re.sin_cos();
        (self.chain(s, c), self.chain(c, -s))
    }
    fn asin(&self) -> Self {
        self.chain(self.re.asin(), (1.0 - self.re * self.re).sqrt().recip())
    }
    fn acos(&self) -> Self {
        self.chain(self.re.acos(), -(1.0 - self.re * self.re).sqrt().recip())
    }
    fn atan(&self) -> Self {
        self.chain(self.re.atan(), (1.0 + self.re * self.re).recip())
    }
    fn atan2(&self, x: Self) -> Self {
        let r2 = (self.re * self.re + x.re * x.re).recip();
        Jet::combine(self.re.atan2(x.re), x.re * r2, self, -self.re * r2, &x)
    }
    fn sinh(&self) -> Self {
        self.chain(self.re.sinh(), self.re.cosh())
    }
    fn cosh(&self) -> Self {
        self.chain(self.re.cosh(), self.re.sinh())
    }
    fn tanh(&self) -> Self {
        let t = self.re.tanh();
        self.chain(t, 1.0 - t * t)
    }
    fn asinh(&self) -> Self {
        self.chain(self.re.asinh(), (self.re * self.re + 1.0).sqrt().recip())
    }
    fn acosh(&self) -> Self {
        self.chain(self.re.acosh(), (self.re * self.re - 1.0).sqrt().recip())
    }
    fn atanh(&self) -> Self {
        self.chain(self.re.atanh(), (1.0 - self.re * self.re).recip())
    }
    fn sph_j0(&self) -> Self {
        if self.re.abs() < f64::EPSILON {
            Jet::one() - *self * *self / 6.0
        } else {
            self.sin() / *self
        }
    }
    fn sph_j1(&self) -> Self {
        if self.re.abs() < f64::EPSILON {
            *self / 3.0
        } else {
            let (s, c) = self.sin_cos();
            let r = self.recip();
            (s * r - c) * r
        }
    }
    fn sph_j2(&self) -> Self {
        if self.re.abs() < f64::EPSILON {
            *self * *self / 15.0
        } else {
            let (s, c) = self.sin_cos();
            let s2 = *self * *self;
            ((Jet::constant(3.0) - s2) * s - *self * c * 3.0) / (*self * s2)
        }
    }
    #[inline]
    fn mul_add(&self, a: Self, b: Self) -> Self {
        Jet {
            re: self.re.mul_add(a.re, b.re),
            eps: std::array::from_fn(|k| self.eps[k] * a.re + a.eps[k] * self.re + b.eps[k]),
        }
    }
}

#[cfg(test)]
mod tests {
    //! Every operation against num-dual's own dual vector, an independent implementation of
    //! the same rules.
    use super::*;
    use nalgebra::{Const, U1};
    use num_dual::DualSVec64;

    type J = Jet<3>;
    type D = DualSVec64<3>;

    /// `(x, y)` as jets and as num-dual duals with the same, non-trivial derivative parts.
    fn pair(x: f64, y: f64) -> ((J, J), (D, D)) {
        let dx = [0.3, -1.2, 0.7];
        let dy = [-0.4, 0.9, 2.1];
        let jx = Jet { re: x, eps: dx };
        let jy = Jet { re: y, eps: dy };
        let nd = |re: f64, e: [f64; 3]| {
            let mut d = D::from_re(re);
            for (k, v) in e.iter().enumerate() {
                d += D::from_re(0.0).derivative(k) * *v;
            }
            d
        };
        ((jx, jy), (nd(x, dx), nd(y, dy)))
    }

    fn same(j: J, d: D, what: &str) {
        let scale = 1.0 + j.re.abs();
        assert!(
            (j.re - d.re).abs() <= 1e-14 * scale,
            "{what}: {} vs {}",
            j.re,
            d.re
        );
        let e = d.eps.unwrap_generic(Const::<3>, U1);
        for k in 0..3 {
            let tol = 1e-13 * (1.0 + e[k].abs());
            assert!(
                (j.eps[k] - e[k]).abs() <= tol,
                "{what} ∂{k}: {} vs {}",
                j.eps[k],
                e[k]
            );
        }
    }

    #[test]
    fn jet_arithmetic_and_functions_match_num_dual() {
        for (x, y) in [(0.37, 1.9), (-0.61, 0.42), (2.5, -3.25), (0.05, 7.0)] {
            let ((a, b), (p, q)) = pair(x, y);
            same(a + b, p + q, "+");
            same(a - b, p - q, "-");
            same(a * b, p * q, "*");
            same(a / b, p / q, "/");
            same(-a, -p, "neg");
            same(a * 2.5 + 1.0, p * 2.5 + 1.0, "scalar");
            same((a - 1.5) / 0.8, (p - 1.5) / 0.8, "scalar - /");
            let (mut c, mut r) = (a, p);
            c *= 3.0;
            c += 0.5;
            c /= -2.0;
            c -= 4.0;
            r *= 3.0;
            r += 0.5;
            r /= -2.0;
            r -= 4.0;
            same(c, r, "scalar assign");
            same(a.mul_add(b, a), p.mul_add(q, p), "mul_add");
            same(a.recip(), p.recip(), "recip");
            same(a.powi(3), p.powi(3), "powi");
            same(a.exp(), p.exp(), "exp");
            same(a.exp2(), p.exp2(), "exp2");
            same(a.exp_m1(), p.exp_m1(), "exp_m1");
            same(a.sin(), p.sin(), "sin");
            same(a.cos(), p.cos(), "cos");
            same(a.tan(), p.tan(), "tan");
            same(a.sin_cos().0, p.sin_cos().0, "sin_cos");
            same(a.sin_cos().1, p.sin_cos().1, "sin_cos");
            same(a.atan(), p.atan(), "atan");
            same(a.atan2(b), p.atan2(q), "atan2");
            same(a.sinh(), p.sinh(), "sinh");
            same(a.cosh(), p.cosh(), "cosh");
            same(a.tanh(), p.tanh(), "tanh");
            same(a.asinh(), p.asinh(), "asinh");
            // Near zero the Bessel formulas cancel, each implementation in its own way.
            if x.abs() > 0.3 {
                same(a.sph_j0(), p.sph_j0(), "sph_j0");
                same(a.sph_j1(), p.sph_j1(), "sph_j1");
                same(a.sph_j2(), p.sph_j2(), "sph_j2");
            }
            same(a.abs(), p.abs(), "abs");
            let (m, r) = (a.abs() + 0.1, p.abs() + 0.1);
            same(m.sqrt(), r.sqrt(), "sqrt");
            same(m.cbrt(), r.cbrt(), "cbrt");
            same(m.ln(), r.ln(), "ln");
            same(m.log(3.0), r.log(3.0), "log");
            same(m.log2(), r.log2(), "log2");
            same(m.log10(), r.log10(), "log10");
            same(m.ln_1p(), r.ln_1p(), "ln_1p");
            same(m.powf(1.7), r.powf(1.7), "powf");
            same(m.acosh_arg().acosh(), r.acosh_arg().acosh(), "acosh");
            let (s, t) = (a.sin() * 0.9, p.sin() * 0.9);
            same(s.asin(), t.asin(), "asin");
            same(s.acos(), t.acos(), "acos");
            same(s.atanh(), t.atanh(), "atanh");
        }
    }

    /// `1 + x²`, inside the domain of `acosh`.
    trait AcoshArg {
        fn acosh_arg(&self) -> Self;
    }
    impl<T: DualNum<Primitive = f64>> AcoshArg for T {
        fn acosh_arg(&self) -> T {
            self.clone() * self.clone() + 1.0
        }
    }

    #[test]
    fn remainder_keeps_the_slope_of_a_minus_its_whole_multiples_of_b() {
        let ((a, b), _) = pair(7.3, 2.0);
        let r = a % b;
        assert!((r.re - 1.3).abs() < 1e-12);
        for k in 0..3 {
            assert!((r.eps[k] - (a.eps[k] - 3.0 * b.eps[k])).abs() < 1e-12);
        }
    }

    #[test]
    fn comparisons_look_at_the_value_only() {
        let ((a, _), _) = pair(1.0, 0.0);
        assert_eq!(a, Jet::constant(1.0));
        assert!(a < 1.5 && a > 0.5);
        assert_eq!(Jet::<3>::constant(4.0).derivative(1).eps, [0.0, 1.0, 0.0]);
    }
}
