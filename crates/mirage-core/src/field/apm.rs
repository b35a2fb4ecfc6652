//! The APM temperature model (Choi 2017, Eq. 4.2; Gutierrez et al. 2006) turned into `n`.
//!
//! ```text
//! T(h) = T0 + r_T·h                                   U.S. Std. Atm. 1976 lapse
//!      + ΔT_inv / (1 + e^((h − h_ciso)/a)) − ΔT_inv    inversion layer
//!      + ΔT_hotspot · e^(−(h − h_hotspot)/d0)          hot spot
//! ```
//! Density follows the ideal gas law `ρ ∝ P/T` and Gladstone–Dale `n − 1 ∝ ρ`, scaled so that
//! `n = 1.000293` at 288.15 K and 101 325 Pa. The thesis held `P` constant, which makes `n`
//! diverge where the lapse drives `T` to zero; [`Pressure::Hydrostatic`] (the default) uses the
//! barometric formula of the lapse instead, under which density goes smoothly to zero. Either
//! way [`Apm::validate`] rejects parameters whose temperature falls below 100 K inside the
//! scene, so no evaluation ever returns a NaN.

use super::{FieldError, ParamSpec};
use crate::air::{Formula, IndexFormula, Light};
use crate::real::{Real, sigmoid, with_height_slope};

/// `n − 1` at the reference state.
pub const N_REF_MINUS_1: f64 = 2.93e-4;
pub const T_REF_K: f64 = 288.15;
pub const P_REF_PA: f64 = 101_325.0;
/// `g·M/R` for dry air, K/m.
pub const G_M_OVER_R: f64 = 9.80665 * 0.028_964_4 / 8.314_462_618;
/// `(n − 1)·T/P` of air (Gladstone–Dale with the ideal gas law), K/Pa.
pub const GLADSTONE_DALE_PER_PA_K: f64 = N_REF_MINUS_1 * T_REF_K / P_REF_PA;
/// Coldest temperature accepted anywhere in the scene.
const T_MIN_K: f64 = 100.0;

/// How pressure varies with altitude.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Pressure {
    /// Barometric formula of the background lapse.
    Hydrostatic,
    /// The thesis's assumption: `P = 101 325 Pa` everywhere.
    Constant,
}

/// The APM model, its pressure assumption, and the index formula that turns its `T` and `P`
/// into `n` (Gladstone–Dale by default, as the thesis).
#[derive(Clone, Debug)]
pub struct Apm {
    pub pressure: Pressure,
    pub light: Light,
}

pub(super) fn specs() -> Vec<ParamSpec> {
    vec![
        ParamSpec::new("t0", 288.15, 200.0, 350.0, 100.0),
        ParamSpec::new("r_t", -0.0065, -0.1, 0.1, 0.01),
        ParamSpec::new("dt_inv", 0.0, -40.0, 40.0, 1.0),
        ParamSpec::new("h_ciso", 10.0, 0.0, 200.0, 1.0).height(),
        ParamSpec::new("a", 1.0, 0.02, 100.0, 1.0),
        ParamSpec::new("dt_hotspot", 0.0, -40.0, 60.0, 1.0),
        ParamSpec::new("h_hotspot", 0.0, -5.0, 5.0, 1.0).height(),
        ParamSpec::new("d0", 0.5, 0.02, 50.0, 1.0),
    ]
}

impl Apm {
    /// The thesis's model: `n` by Gladstone–Dale.
    pub fn new(pressure: Pressure) -> Apm {
        Apm {
            pressure,
            light: Light {
                formula: IndexFormula::GladstoneDale,
                ..Light::default()
            },
        }
    }

    /// `T(h)` and `dT/dh`, Eq. 4.2.
    pub fn temperature<T: Real>(&self, p: &[T], h: T) -> (T, T) {
        let [t0, r_t, dt_inv, h_ciso, a, dt_hs, h_hs, d0] =
            [p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7]];
        let s = sigmoid((h_ciso - h) / a);
        let hot = dt_hs * (-(h - h_hs) / d0).exp();
        let t = t0 + r_t * h + dt_inv * s - dt_inv + hot;
        let dt = r_t - dt_inv * s * (T::one() - s) / a - hot / d0;
        (t, dt)
    }

    /// `P(h)` and `dP/dh`.
    fn pressure<T: Real>(&self, p: &[T], h: T) -> (T, T) {
        match self.pressure {
            Pressure::Constant => (T::cst(P_REF_PA), T::zero()),
            Pressure::Hydrostatic => {
                let (t0, r_t) = (p[0], p[1]);
                let t_b = t0 + r_t * h;
                let pr = if r_t.val().abs() > 1e-12 {
                    ((t_b / t0).ln() * (r_t.recip() * -G_M_OVER_R)).exp() * P_REF_PA
                } else {
                    (-h * G_M_OVER_R / t0).exp() * P_REF_PA
                };
                (pr, -pr * G_M_OVER_R / t_b)
            }
        }
    }

    /// `n(h)` and `dn/dh`, through the light's `formula`.
    pub(super) fn index<T: Real>(&self, formula: &Formula, p: &[T], h: T) -> (T, T) {
        if self.light.formula != IndexFormula::GladstoneDale {
            // Ciddor or Edlén, dry air.
            let (dn, slope) = with_height_slope::<T, 8>(p, h, |q, h| {
                let (t, pr) = (self.temperature(q, h).0, self.pressure(q, h).0);
                formula.refractivity(t, pr, num_dual::Dual::from(0.0))
            });
            return (dn + 1.0, slope);
        }
        let (t, dt) = self.temperature(p, h);
        let (pr, dpr) = self.pressure(p, h);
        let k = GLADSTONE_DALE_PER_PA_K;
        let n = pr / t * k + T::one();
        let dn = (dpr / t - pr * dt / (t * t)) * k;
        (n, dn)
    }

    /// Rejects parameters whose temperature (or background temperature, which the barometric
    /// formula needs positive) drops below 100 K anywhere in `[h_lo, h_hi]`.
    pub fn validate(&self, p: &[f64], h_lo: f64, h_hi: f64) -> Result<(), FieldError> {
        let reject = |cold: f64, h: f64, what: &str, param: &str| FieldError {
            param: Some(param.to_string()),
            message: format!(
                "APM {what} falls to {cold:.1} K at h = {h:.2} m, below {T_MIN_K} K; \
                 n would diverge or turn negative (check `{param}`)"
            ),
        };
        if self.pressure == Pressure::Hydrostatic {
            // The background is linear in h: its coldest point is an end.
            for h in [h_lo, h_hi] {
                let t_b = p[0] + p[1] * h;
                if t_b.is_nan() || t_b < T_MIN_K {
                    return Err(reject(t_b, h, "background (lapse) temperature", "r_t"));
                }
            }
        }
        // Each of Eq. 4.2's three terms is monotone in h, so on an interval the sum of each
        // term's smaller end value bounds T from below: intervals whose bound clears 100 K
        // are done; the others are halved down to a quarter of the finest width, where T
        // itself is checked.
        let finest = p[4].abs().min(p[7].abs()).max(1e-3) / 4.0;
        let mut stack = vec![(h_lo, h_hi)];
        while let Some((a, b)) = stack.pop() {
            let (ta, tb) = (terms(p, a), terms(p, b));
            let bound: f64 = p[0] + (0..3).map(|k| ta[k].min(tb[k])).sum::<f64>();
            if bound >= T_MIN_K {
                continue;
            }
            let mid = 0.5 * (a + b);
            for (h, t) in [(a, ta), (mid, terms(p, mid)), (b, tb)] {
                let t = p[0] + t.iter().sum::<f64>();
                if t.is_nan() || t < T_MIN_K {
                    return Err(reject(t, h, "temperature", worst_term(p, h)));
                }
            }
            if b - a > finest {
                stack.extend([(a, mid), (mid, b)]);
            }
        }
        Ok(())
    }
}

/// Eq. 4.2's terms beside `T0` at `h`: lapse, inversion, hot spot (each monotone in `h`).
fn terms(p: &[f64], h: f64) -> [f64; 3] {
    [
        p[1] * h,
        p[2] * sigmoid((p[3] - h) / p[4]) - p[2],
        p[5] * (-(h - p[6]) / p[7]).exp(),
    ]
}

/// The parameter whose term pulls the temperature down most at `h`.
fn worst_term(p: &[f64], h: f64) -> &'static str {
    let [lapse, inv, hot] = terms(p, h);
    [(lapse, "r_t"), (inv, "dt_inv"), (hot, "dt_hotspot")]
        .iter()
        .filter(|(v, _)| !v.is_nan())
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map_or("t0", |t| t.1)
}

#[cfg(test)]
mod tests {
    use super::super::tests::{check_gradient, check_param_derivatives, sample_points};
    use super::super::{IndexField, Model};
    use super::*;

    fn hot_road() -> [f64; 8] {
        [300.0, -0.0065, -3.0, 15.0, 2.0, 20.0, 0.0, 0.4]
    }

    #[test]
    fn reference_state_gives_reference_index() {
        let apm = Apm::new(Pressure::Constant);
        let p = [288.15, 0.0, 0.0, 10.0, 1.0, 0.0, 0.0, 0.5];
        let (n, dn): (f64, f64) = apm.index(&apm.light.formula(), &p, 5.0);
        assert!((n - 1.000_293).abs() < 1e-12 && dn.abs() < 1e-15);
    }

    #[test]
    fn hydrostatic_pressure_matches_the_barometric_table_value() {
        // USSA-1976: 89 874.6 Pa at 1000 m.
        let apm = Apm::new(Pressure::Hydrostatic);
        let (pr, _): (f64, f64) = apm.pressure(&[288.15, -0.0065], 1000.0);
        assert!((pr - 89_874.6).abs() < 5.0, "{pr}");
    }

    #[test]
    fn gradients_match_central_differences() {
        for pressure in [Pressure::Hydrostatic, Pressure::Constant] {
            let field = IndexField::new(Model::Apm(Apm::new(pressure)));
            check_gradient(&field, &hot_road(), &sample_points());
            check_param_derivatives(&field, &hot_road(), &sample_points());
        }
    }

    #[test]
    fn divergent_lapse_is_rejected_with_the_parameter_named() {
        let apm = Apm::new(Pressure::Constant);
        // The thesis's failure: a lapse that reaches 0 K inside the scene.
        let p = [288.15, -0.5, 0.0, 10.0, 1.0, 0.0, 0.0, 0.5];
        let err = apm.validate(&p, 0.0, 1000.0).unwrap_err();
        assert_eq!(err.param.as_deref(), Some("r_t"));
        assert!(apm.validate(&p, 0.0, 300.0).is_ok());
        let hydro = Apm::new(Pressure::Hydrostatic);
        assert!(hydro.validate(&p, 0.0, 1000.0).is_err());
    }

    #[test]
    fn cold_hot_spot_is_rejected() {
        let apm = Apm::new(Pressure::Hydrostatic);
        let p = [288.15, -0.0065, 0.0, 10.0, 1.0, -40.0, 2.0, 0.3];
        let err = apm.validate(&p, 0.0, 100.0).unwrap_err();
        assert_eq!(err.param.as_deref(), Some("dt_hotspot"));
    }

    #[test]
    fn through_ciddor_the_index_follows_the_air_and_its_derivatives_are_exact() {
        use crate::air::{IndexFormula, Light, refractivity};
        for pressure in [Pressure::Hydrostatic, Pressure::Constant] {
            let mut apm = Apm::new(pressure);
            apm.light = Light {
                formula: IndexFormula::Ciddor,
                ..Light::default()
            };
            let field = IndexField::new(Model::Apm(apm.clone()));
            check_gradient(&field, &hot_road(), &sample_points());
            check_param_derivatives(&field, &hot_road(), &sample_points());
            // At the reference state n is Ciddor's there, not Gladstone–Dale's 1.000293.
            let p = [288.15, 0.0, 0.0, 10.0, 1.0, 0.0, 0.0, 0.5];
            let (n, _): (f64, f64) = apm.index(&apm.light.formula(), &p, 0.0);
            let want = 1.0 + refractivity(&apm.light, 288.15, 101_325.0, 0.0);
            assert!(
                (n - want).abs() < 1e-15 && (n - 1.000_293).abs() > 1e-6,
                "{n}"
            );
        }
    }
}
