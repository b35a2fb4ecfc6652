//! Refractive-index fields `n(x)` with exact gradients `∇n(x)`.
//!
//! An [`IndexField`] is one altitude model ([`Model`]) plus any number of localized 3D
//! [`Bump`]s, and optionally the heat shimmer of a [`Turbulence`] (not solved for: see
//! [`IndexField::mean`]). Every field is parametric: [`IndexField::param_specs`] lists the parameters in the
//! order the evaluation functions take them, with defaults and the bounds the solvers respect.
//! Parameter values are always the *effective* ones that enter the model equations directly;
//! [`ParamSpec::scale`] is only the optimizer's internal scaling (thesis ch. 5).
//!
//! # References
//! - Choi 2017, Eq. 4.2 (APM temperature) and Eq. 4.3 (logistic approximation).
//! - Berger et al. 1990, stacked constant-index layers.

pub mod apm;
mod bump;
mod gradient;
mod layered;
mod logistic;
pub mod profile;
mod standard;
pub mod turbulence;

pub use apm::{Apm, Pressure};
pub use bump::Bump;
pub use layered::Layered;
pub use profile::{Profile, ProfileError};
pub use standard::{MAX_INVERSIONS, Standard};
pub use turbulence::Turbulence;

use crate::air::{IndexFormula, Light};
use crate::earth::Earth;
use crate::real::{Real, re3};
use nalgebra::Vector3;

/// One parameter of a field: its name, default and bounds (effective values) and the factor
/// by which the optimizer's internal variable is multiplied to give the effective value.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ParamSpec {
    pub name: String,
    pub default: f64,
    pub lower: f64,
    pub upper: f64,
    pub scale: f64,
    /// Whether the parameter is a height in the scene (a layer's centre), so that starts
    /// for it are drawn where the light paths are.
    pub height: bool,
    /// Whether the solver frees it when `[solver] free` does not list the free ones (the
    /// standard atmosphere's ground state is given, its mirage terms are solved for).
    pub free_by_default: bool,
}

impl ParamSpec {
    fn new(name: &str, default: f64, lower: f64, upper: f64, scale: f64) -> Self {
        ParamSpec {
            name: name.to_string(),
            default,
            lower,
            upper,
            scale,
            height: false,
            free_by_default: true,
        }
    }

    fn height(self) -> Self {
        ParamSpec {
            height: true,
            ..self
        }
    }

    fn fixed(self) -> Self {
        ParamSpec {
            free_by_default: false,
            ..self
        }
    }
}

/// The altitude-dependent part of a field.
#[derive(Clone, Debug)]
pub enum Model {
    /// Thesis Eq. 4.3.
    Logistic,
    /// Thesis Eq. 4.2 through the ideal gas law and Gladstone–Dale.
    Apm(Apm),
    /// A tabulated profile, monotone-cubic interpolated.
    Profile(Profile),
    /// Berger 1990 constant-index layers.
    Layered(Layered),
    /// `n² = n0² + α·h`, the constant-gradient atmosphere with exact parabolic rays.
    Gradient,
    /// The US Standard Atmosphere 1976 with mirage terms, through the index of real air.
    Standard(Standard),
}

impl Model {
    /// Whether `n` comes through the index of real air (Ciddor or Edlén from temperature and
    /// pressure): the standard atmosphere, and APM unless by Gladstone–Dale.
    pub fn through_real_air(&self) -> bool {
        match self {
            Model::Standard(_) => true,
            Model::Apm(a) => a.light.formula != crate::air::IndexFormula::GladstoneDale,
            Model::Logistic | Model::Profile(_) | Model::Layered(_) | Model::Gradient => false,
        }
    }
}

impl Model {
    /// The model's name as written in scene files.
    pub fn name(&self) -> &'static str {
        match self {
            Model::Logistic => "logistic",
            Model::Apm(_) => "apm",
            Model::Profile(_) => "profile",
            Model::Layered(_) => "layered",
            Model::Gradient => "gradient",
            Model::Standard(_) => "standard",
        }
    }

    /// The model as a report names it: its name, and a standard atmosphere's inversions
    /// beyond the first (`standard, 2 inversions`).
    pub fn label(&self) -> String {
        match self {
            Model::Standard(s) if s.inversions > 1 => {
                format!("standard, {} inversions", s.inversions)
            }
            m => m.name().to_string(),
        }
    }
}

/// A refractive-index field: an altitude model plus localized 3D terms.
#[derive(Clone, Debug)]
pub struct IndexField {
    pub model: Model,
    pub bumps: Vec<Bump>,
    /// What the altitude model's `h` is measured from.
    pub earth: Earth,
    /// Heat shimmer added to `n`, at its own time.
    pub turbulence: Option<Turbulence>,
}

/// A parameter vector that makes the field unphysical over the scene.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{message}")]
pub struct FieldError {
    /// The parameter most responsible, where one is.
    pub param: Option<String>,
    pub message: String,
}

impl IndexField {
    /// A field of one altitude model and no bumps.
    pub fn new(model: Model) -> Self {
        IndexField {
            model,
            bumps: Vec::new(),
            earth: Earth::Flat,
            turbulence: None,
        }
    }

    /// The field without its shimmer: what the solver, the diagnostics and the renderer's
    /// path tables work on.
    pub fn mean(&self) -> IndexField {
        IndexField {
            turbulence: None,
            ..self.clone()
        }
    }

    /// Parameters in evaluation order: the model's, then each bump's amplitude.
    pub fn param_specs(&self) -> Vec<ParamSpec> {
        let mut specs = match &self.model {
            Model::Logistic => logistic::specs(),
            Model::Apm(_) => apm::specs(),
            Model::Profile(_) => Vec::new(),
            Model::Layered(l) => l.specs(),
            Model::Gradient => gradient::specs(),
            Model::Standard(s) => s.specs(),
        };
        specs.extend(self.bumps.iter().enumerate().map(|(i, b)| b.spec(i)));
        specs
    }

    /// The same field seen at another vacuum wavelength (nm), where its index depends on one
    /// (the standard atmosphere; APM and temperature profiles through Ciddor or Edlén); `None`
    /// where it does not.
    pub fn at_wavelength(&self, wavelength_nm: f64) -> Option<IndexField> {
        let mut field = self.clone();
        let light = match &mut field.model {
            Model::Standard(s) => &mut s.light,
            Model::Apm(a) if a.light.formula != IndexFormula::GladstoneDale => &mut a.light,
            Model::Profile(pr) => {
                let light = pr
                    .light()
                    .filter(|l| l.formula != IndexFormula::GladstoneDale)?;
                *pr = pr.with_light(Light {
                    wavelength_nm,
                    ..light
                })?;
                return Some(field);
            }
            _ => return None,
        };
        light.wavelength_nm = wavelength_nm;
        Some(field)
    }

    /// The default parameter vector.
    pub fn default_params(&self) -> Vec<f64> {
        self.param_specs().iter().map(|s| s.default).collect()
    }

    /// Whether `n` depends on altitude alone, so rays stay in their vertical plane.
    pub fn is_stratified(&self) -> bool {
        self.bumps.is_empty() && self.turbulence.is_none()
    }

    /// The same stratified field with parameters `p` as a profile of Hermite nodes
    /// ([`profile::tabulate`]: within 10⁻⁷ of `n − 1` and `dn/dh`), where its model goes
    /// through the index of real air ([`Model::through_real_air`]), whose every evaluation
    /// costs powers, exponentials and Ciddor's formula: a frame's path table, thousands of
    /// paths through the same air, then reads the profile. `None` for other fields.
    pub fn tabulated(&self, p: &[f64]) -> Option<IndexField> {
        if !self.is_stratified() || !self.model.through_real_air() {
            return None;
        }
        let nodes = profile::tabulate(self, p);
        Some(IndexField {
            model: Model::Profile(Profile::from_hermite(&nodes).ok()?),
            ..self.clone()
        })
    }

    /// Interface heights where `n` jumps, for fields traced by Snell's law instead of the ODE.
    pub fn interfaces(&self) -> Option<&[f64]> {
        match &self.model {
            Model::Layered(l) => Some(l.interfaces()),
            _ => None,
        }
    }

    /// How many parameters the altitude model has (the bumps' amplitudes follow them).
    pub fn model_param_count(&self) -> usize {
        self.param_specs().len() - self.bumps.len()
    }

    /// The field with parameters `p`, ready to be evaluated at many points ([`Prepared`]).
    pub fn prepare<'a, T: Real>(&'a self, p: &'a [T]) -> Prepared<'a, T> {
        let ahead = match &self.model {
            Model::Logistic => Ahead::Logistic(logistic::layers(p)),
            Model::Standard(s) => {
                Ahead::Standard(s, standard::bases(p[0], p[1]), s.light.formula())
            }
            Model::Apm(a) => Ahead::Apm(a, a.light.formula()),
            Model::Profile(pr) => Ahead::Profile(pr),
            Model::Layered(l) => Ahead::Layered(l),
            Model::Gradient => Ahead::Gradient,
        };
        Prepared {
            field: self,
            p,
            ahead,
        }
    }

    /// `n(h)` and `dn/dh` of the altitude model alone.
    pub fn altitude_index<T: Real>(&self, p: &[T], h: T) -> (T, T) {
        self.prepare(p).altitude_index(h)
    }

    /// `n(x)` and `∇n(x)`.
    pub fn index_and_gradient<T: Real>(&self, p: &[T], x: &Vector3<T>) -> (T, Vector3<T>) {
        self.prepare(p).index_and_gradient(x)
    }

    /// `T(h)` (K) where the model has a temperature (APM, the standard atmosphere).
    pub fn temperature(&self, p: &[f64], h: f64) -> Option<f64> {
        match &self.model {
            Model::Apm(a) => Some(a.temperature(p, h).0),
            Model::Standard(s) => Some(s.temperature(p, h)),
            Model::Profile(pr) => pr.temperature(h),
            _ => None,
        }
    }

    /// `n(x)`.
    pub fn index<T: Real>(&self, p: &[T], x: &Vector3<T>) -> T {
        self.index_and_gradient(p, x).0
    }

    /// Checks that `p` gives a finite, physical field for altitudes in `[h_lo, h_hi]`.
    pub fn validate(&self, p: &[f64], h_lo: f64, h_hi: f64) -> Result<(), FieldError> {
        let specs = self.param_specs();
        if p.len() != specs.len() {
            return Err(FieldError {
                param: None,
                message: format!("expected {} parameters, got {}", specs.len(), p.len()),
            });
        }
        if let Some((s, v)) = specs.iter().zip(p).find(|(_, v)| !v.is_finite()) {
            return Err(FieldError {
                param: Some(s.name.clone()),
                message: format!("parameter `{}` is not finite ({v})", s.name),
            });
        }
        match &self.model {
            Model::Logistic => logistic::validate(p),
            Model::Apm(a) => a.validate(p, h_lo, h_hi),
            Model::Gradient => gradient::validate(p, h_lo, h_hi),
            Model::Standard(s) => s.validate(p, h_lo, h_hi),
            Model::Profile(_) | Model::Layered(_) => Ok(()),
        }
    }
}

/// A field with its parameters, in the form its model evaluates fastest: what does not
/// depend on the position (the logistic model's amplitudes and reciprocal widths, the
/// standard atmosphere's layer bases, the index formula's constants for the light) is worked
/// out once, not at each of a path's thousands of evaluations.
pub struct Prepared<'a, T: Real> {
    field: &'a IndexField,
    p: &'a [T],
    ahead: Ahead<'a, T>,
}

/// The field's model with what it works out ahead of its evaluations
/// ([`IndexField::prepare`]).
enum Ahead<'a, T> {
    Logistic(logistic::Layers<T>),
    Standard(&'a Standard, standard::Bases<T>, crate::air::Formula),
    Apm(&'a Apm, crate::air::Formula),
    Profile(&'a Profile),
    Layered(&'a Layered),
    Gradient,
}

impl<T: Real> Prepared<'_, T> {
    /// `n(h)` and `dn/dh` of the altitude model alone.
    pub fn altitude_index(&self, h: T) -> (T, T) {
        let p = self.p;
        match &self.ahead {
            Ahead::Logistic(layers) => layers.index(h),
            Ahead::Standard(s, bases, formula) => s.index(bases, formula, p, h),
            Ahead::Apm(a, formula) => a.index(formula, p, h),
            Ahead::Profile(pr) => pr.index(h),
            Ahead::Layered(l) => (l.index(p, h.val()), T::zero()),
            Ahead::Gradient => gradient::index(p, h),
        }
    }

    /// `n(x)` and `∇n(x)`.
    pub fn index_and_gradient(&self, x: &Vector3<T>) -> (T, Vector3<T>) {
        let (field, p) = (self.field, self.p);
        let (mut n, dndh) = self.altitude_index(field.earth.altitude(x));
        let mut grad = field.earth.up(x) * dndh;
        // The bumps' amplitudes close the vector (`param_specs` order); counting them from the
        // end keeps this per-evaluation path free of the allocating `param_specs`.
        let first = p.len() - field.bumps.len();
        for (b, amp) in field.bumps.iter().zip(&p[first..]) {
            let (dn, g) = b.index_and_gradient(*amp, x);
            n += dn;
            grad += g;
        }
        if let Some(t) = &field.turbulence {
            // Evaluated on the real position: no parameter enters it, and the solver never
            // sees it (it works on `mean`).
            let (dn, g) = t.delta_n(&field.earth, &re3(x));
            n += T::cst(dn);
            grad += g.map(T::cst);
        }
        (n, grad)
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::real::{Dual, MAX_FREE};

    /// Central difference of `n` along each axis, compared with the analytic gradient.
    pub fn check_gradient(field: &IndexField, p: &[f64], points: &[Vector3<f64>]) {
        for x in points {
            let (_, g) = field.index_and_gradient(p, x);
            for axis in 0..3 {
                let h = 1e-4;
                let mut a = *x;
                let mut b = *x;
                a[axis] -= h;
                b[axis] += h;
                let fd = (field.index(p, &b) - field.index(p, &a)) / (2.0 * h);
                let scale = g.norm().max(1e-9);
                assert!(
                    (fd - g[axis]).abs() <= 1e-5 * scale + 4.0 * f64::EPSILON / h,
                    "{} axis {axis} at {x:?}: analytic {} vs fd {fd}",
                    field.model.name(),
                    g[axis]
                );
            }
        }
    }

    /// Dual-number derivatives of `n` with respect to each parameter against central differences.
    pub fn check_param_derivatives(field: &IndexField, p: &[f64], points: &[Vector3<f64>]) {
        for x in points {
            for block in (0..p.len()).collect::<Vec<_>>().chunks(MAX_FREE) {
                let pd: Vec<Dual> = p
                    .iter()
                    .enumerate()
                    .map(|(i, &v)| match block.iter().position(|&j| j == i) {
                        Some(k) => Dual::constant(v).derivative(k),
                        None => Dual::constant(v),
                    })
                    .collect();
                let xd = x.map(Dual::constant);
                let n = field.index(&pd, &xd);
                let eps = n.eps;
                for (k, &i) in block.iter().enumerate() {
                    let h = 1e-4 * p[i].abs().max(1e-3);
                    let mut a = p.to_vec();
                    let mut b = p.to_vec();
                    a[i] -= h;
                    b[i] += h;
                    let fd = (field.index(&b, x) - field.index(&a, x)) / (2.0 * h);
                    assert!(
                        // n ≈ 1, so the difference quotient carries a round-off of about ε/h.
                        (fd - eps[k]).abs()
                            <= 1e-4 * fd.abs().max(eps[k].abs()) + 4.0 * f64::EPSILON / h,
                        "d n / d {} at {x:?}: dual {} vs fd {fd}",
                        field.param_specs()[i].name,
                        eps[k]
                    );
                }
            }
        }
    }

    pub fn sample_points() -> Vec<Vector3<f64>> {
        [0.05, 0.3, 1.0, 1.7, 3.0, 8.0, 10.5, 25.0, 120.0]
            .iter()
            .map(|&h| Vector3::new(3.0, h, 40.0))
            .collect()
    }
}
