//! The refractive index of real air from temperature, pressure, humidity, CO₂ and wavelength.
//!
//! - [`IndexFormula::Ciddor`] (default): Ciddor 1996, *Refractive index of air: new equations
//!   for the visible and near infrared*, Appl. Opt. 35, 1566 — the formula of the NIST
//!   Engineering Metrology Toolbox, valid 300–1700 nm.
//! - [`IndexFormula::Edlen`]: the modified Edlén equation of Birch & Downs 1993/1994 (as in the
//!   same toolbox; its dispersion is for 450 ppm CO₂, so `co2_ppm` does not enter).
//! - [`IndexFormula::GladstoneDale`]: `n − 1 ∝ P/T`, scaled to 1.000293 at 288.15 K and
//!   101 325 Pa — what the APM model of the thesis uses; no wavelength, no humidity.
//!
//! Water vapour: the saturation pressure over water (IAPWS-IF97, as NIST uses for t ≥ 0 °C) or
//! over ice below 0 °C (Wagner et al. 1994), with the enhancement factor of Giacomo 1982.
//!
//! Every function is generic over [`Real`], so the solver differentiates through it and the
//! field models get `dn/dh` from a dual in the height.

use crate::real::Real;

/// Which formula turns the state of the air into `n`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum IndexFormula {
    #[default]
    Ciddor,
    Edlen,
    GladstoneDale,
}

impl IndexFormula {
    /// The names scene files use, in `[atmosphere] index`.
    pub const NAMES: [(&'static str, IndexFormula); 3] = [
        ("ciddor", IndexFormula::Ciddor),
        ("edlen", IndexFormula::Edlen),
        ("gladstone-dale", IndexFormula::GladstoneDale),
    ];
}

/// What the index depends on besides temperature, pressure and humidity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light {
    pub formula: IndexFormula,
    /// Vacuum wavelength, nm.
    pub wavelength_nm: f64,
    /// CO₂ mole fraction, µmol/mol (Ciddor only).
    pub co2_ppm: f64,
}

impl Default for Light {
    fn default() -> Light {
        Light {
            formula: IndexFormula::Ciddor,
            wavelength_nm: 550.0,
            co2_ppm: 450.0,
        }
    }
}

/// Wavelengths the formulas are used for, nm (Ciddor's validity, with margin).
pub const WAVELENGTH_RANGE_NM: (f64, f64) = (200.0, 2000.0);

/// Saturation vapour pressure (Pa) at `t_k` kelvin: over water at or above 273.15 K
/// (IAPWS-IF97), over ice below (Wagner et al. 1994), as NIST's toolbox.
pub fn saturation_pressure<R: Real>(t_k: R) -> R {
    if t_k.val() >= 273.15 {
        const K: [f64; 10] = [
            1.167_052_145_28e3,
            -7.242_131_670_32e5,
            -1.707_384_694_01e1,
            1.202_082_470_25e4,
            -3.232_555_032_23e6,
            1.491_510_861_35e1,
            -4.823_265_736_16e3,
            4.051_134_054_21e5,
            -2.385_555_756_78e-1,
            6.501_753_484_48e2,
        ];
        let omega = t_k + (t_k - K[9]).recip() * K[8];
        let a = omega * omega + omega * K[0] + K[1];
        let b = omega * omega * K[2] + omega * K[3] + K[4];
        let c = omega * omega * K[5] + omega * K[6] + K[7];
        let x = -b + (b * b - a * c * 4.0).sqrt();
        ((c * 2.0) / x).powi(4) * 1e6
    } else {
        let theta = t_k / 273.16;
        let y = (R::one() - theta.powf(-1.5)) * -13.928_169
            + (R::one() - theta.powf(-1.25)) * 34.707_823_8;
        y.exp() * 611.657
    }
}

/// `n − 1` of air at `t_k` kelvin, `p_pa` pascal and relative humidity `rh` (0–1).
pub fn refractivity<R: Real>(light: &Light, t_k: R, p_pa: R, rh: R) -> R {
    light.formula().refractivity(t_k, p_pa, rh)
}

/// A [`Light`]'s formula with what depends on the light alone (the wavelength's dispersion
/// terms, the CO₂ correction) worked out once: a path evaluates it thousands of times.
#[derive(Clone, Copy, Debug)]
pub struct Formula {
    light: Light,
    /// Ciddor: `(k_a, k_v)`, the refractivity per unit density of dry air and of water vapour
    /// (`r_axs/ρ_axs`, `r_vs/ρ_vs`), and the dry air's molar mass.
    ciddor: (f64, f64, f64),
    /// Edlén: `(n_s − 1)/96 095.43` and the water term's dispersion factor.
    edlen: (f64, f64),
}

impl Light {
    /// This light's [`Formula`].
    pub fn formula(&self) -> Formula {
        let s = (1e3 / self.wavelength_nm).powi(2);
        // Ciddor: standard dry air (15 °C, 101 325 Pa, 450 ppm CO₂) and standard water
        // vapour (20 °C, 1333 Pa).
        let ras = 1e-8 * (5_792_105.0 / (238.0185 - s) + 167_917.0 / (57.362 - s));
        let rvs = 1.022e-8 * (295.235 + 2.6422 * s - 0.032_380 * s * s + 0.004_028 * s * s * s);
        let xc = self.co2_ppm;
        let ma = 0.028_963_5 + 1.2011e-8 * (xc - 400.0);
        let raxs = ras * (1.0 + 5.34e-7 * (xc - 450.0));
        let za = 0.999_592_211_5;
        let rho_axs = 101_325.0 * ma / (za * R_GAS * 288.15);
        let rho_vs = 0.009_859_38;
        let ns_minus_1 = 1e-8 * (8342.54 + 2_406_147.0 / (130.0 - s) + 15_998.0 / (38.9 - s));
        Formula {
            light: *self,
            ciddor: (raxs / rho_axs, rvs / rho_vs, ma),
            edlen: (
                ns_minus_1 / 96_095.43,
                (3.7345 - 0.0401 * s) * 1e-10 * 292.75,
            ),
        }
    }
}

impl Formula {
    /// `n − 1` at `t_k` kelvin, `p_pa` pascal and relative humidity `rh` (0–1).
    pub fn refractivity<R: Real>(&self, t_k: R, p_pa: R, rh: R) -> R {
        match self.light.formula {
            IndexFormula::Ciddor => self.ciddor(t_k, p_pa, rh),
            IndexFormula::Edlen => self.edlen(t_k, p_pa, rh),
            IndexFormula::GladstoneDale => p_pa / t_k * crate::field::apm::GLADSTONE_DALE_PER_PA_K,
        }
    }

    /// Ciddor 1996, steps as in NIST's Engineering Metrology Toolbox.
    fn ciddor<R: Real>(&self, t_k: R, p: R, rh: R) -> R {
        let (k_a, k_v, ma) = self.ciddor;
        let t = t_k - 273.15;
        // Mole fraction of water vapour, with the enhancement factor f(p, t); dry air (no
        // humidity, free or not) skips the saturation pressure and its powers.
        let xv = if rh.is_constant_zero() {
            R::zero()
        } else {
            let f = p * 3.14e-8 + t * t * 5.6e-7 + 1.000_62;
            rh * f * saturation_pressure(t_k) / p
        };
        // Compressibility of moist air (BIPM 1981/91).
        let (a0, a1, a2) = (1.581_23e-6, -2.9331e-8, 1.1043e-10);
        let (b0, b1, c0, c1) = (5.707e-6, -2.051e-8, 1.9898e-4, -2.376e-6);
        let (d, e) = (1.83e-11, -0.765e-8);
        let pt = p / t_k;
        let zm = R::one()
            - pt * (t * a1 + t * t * a2 + a0 + (t * b1 + b0) * xv + (t * c1 + c0) * xv * xv)
            + pt * pt * (xv * xv * e + d);
        // ρ_a = (1 − x_v)·p·M_a/(Z·T·R), ρ_v = x_v·p·M_v/(Z·T·R).
        let per = pt / (zm * R_GAS);
        per * ((R::one() - xv) * (ma * k_a) + xv * (M_V * k_v))
    }

    /// The modified Edlén equation (Birch & Downs), steps as in NIST's toolbox.
    fn edlen<R: Real>(&self, t_k: R, p: R, rh: R) -> R {
        let (k_s, k_w) = self.edlen;
        let t = t_k - 273.15;
        let x = (p * (t * -0.009_72 + 0.601) * 1e-8 + 1.0) / (t * 0.003_661 + 1.0);
        let ntp_minus_1 = p * x * k_s;
        let pv = if rh.is_constant_zero() {
            R::zero()
        } else {
            rh * saturation_pressure(t_k)
        };
        ntp_minus_1 - pv * k_w / t_k
    }
}

/// The molar gas constant (J/(mol·K)) and water's molar mass (kg/mol), as Ciddor used them.
const R_GAS: f64 = 8.314_510;
const M_V: f64 = 0.018_015;

#[cfg(test)]
mod tests {
    use super::*;

    fn n(formula: IndexFormula, nm: f64, t_c: f64, kpa: f64, rh: f64) -> f64 {
        let light = Light {
            formula,
            wavelength_nm: nm,
            co2_ppm: 450.0,
        };
        1.0 + refractivity(&light, t_c + 273.15, kpa * 1e3, rh)
    }

    #[test]
    fn ciddor_matches_nists_published_values() {
        // NIST Engineering Metrology Toolbox, 450 ppm CO₂.
        for (nm, t, kpa, rh, want) in [
            (633.0, 20.0, 101.325, 0.0, 1.000_271_800),
            (633.0, 20.0, 60.0, 0.0, 1.000_160_924),
            (633.0, 20.0, 120.0, 0.0, 1.000_321_916),
            (633.0, 50.0, 100.0, 0.0, 1.000_243_285),
            (633.0, 5.0, 100.0, 0.0, 1.000_282_756),
            (1700.0, 20.0, 101.325, 0.0, 1.000_268_479),
            (300.0, 20.0, 101.325, 0.0, 1.000_286_581),
            (633.0, 20.0, 100.0, 1.0, 1.000_267_394),
        ] {
            let got = n(IndexFormula::Ciddor, nm, t, kpa, rh);
            assert!(
                (got - want).abs() < 3e-9,
                "{nm} nm, {t} °C, {kpa} kPa, RH {rh}: {got:.9} against {want:.9}"
            );
        }
    }

    #[test]
    fn edlen_agrees_with_ciddor_where_both_hold_and_gladstone_dale_is_its_reference() {
        // Birch & Downs and Ciddor agree to a few 10⁻⁸ in the visible at ordinary conditions.
        for (t, kpa, rh) in [(20.0, 101.325, 0.0), (5.0, 95.0, 0.5), (35.0, 100.0, 0.3)] {
            let (c, e) = (
                n(IndexFormula::Ciddor, 633.0, t, kpa, rh),
                n(IndexFormula::Edlen, 633.0, t, kpa, rh),
            );
            assert!((c - e).abs() < 5e-8, "{t} °C: Ciddor {c:.9}, Edlén {e:.9}");
        }
        let gd = n(IndexFormula::GladstoneDale, 550.0, 15.0, 101.325, 0.0);
        assert!((gd - 1.000_293).abs() < 1e-12);
    }

    #[test]
    fn the_saturation_pressure_is_continuous_at_freezing_and_right_at_20_c() {
        // 2339.3 Pa at 20 °C (IAPWS).
        assert!((saturation_pressure(293.15_f64) - 2339.3).abs() < 0.5);
        let (water, ice): (f64, f64) = (
            saturation_pressure(273.15),
            saturation_pressure(273.149_999),
        );
        assert!((water - ice).abs() / water < 1e-3, "{water} against {ice}");
    }

    #[test]
    fn derivatives_through_the_formulas_match_central_differences() {
        use num_dual::Dual64;
        let light = Light::default();
        for formula in [IndexFormula::Ciddor, IndexFormula::Edlen] {
            let light = Light { formula, ..light };
            let (t, p, rh) = (290.0, 95_000.0, 0.4);
            let d = refractivity(
                &light,
                Dual64::new(t, 1.0),
                Dual64::from(p),
                Dual64::from(rh),
            );
            let fd = (refractivity(&light, t + 1e-3, p, rh)
                - refractivity(&light, t - 1e-3, p, rh))
                / 2e-3;
            assert!(
                (d.eps - fd).abs() < 1e-6 * fd.abs(),
                "{formula:?}: {} against {fd}",
                d.eps
            );
        }
    }
}
