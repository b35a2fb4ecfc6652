//! The US Standard Atmosphere 1976 (NOAA/NASA/USAF, 1976) to 86 km by geometric altitude,
//! with mirage terms the solver can free, turned into `n` by the index of real air
//! ([`crate::air`]).
//!
//! ```text
//! T(h) = T76(h; t0_k)                          the standard layers, shifted by t0_k − 288.15
//!      + dt_surface_k · e^(−h / d_surface_m)    a hot road or a cold sea (h ≥ 0)
//!      + dt_inv_k · σ(4 (h − h_inv_m) / w_inv_m) an inversion: 12 % to 88 % of the step in w
//!      + dt_inv2_k · σ(4 (h − h_inv2_m) / w_inv2_m) a second one (`inversions = 2`)
//! P(h) = P76(h; t0_k, p0_pa)                   hydrostatic through the shifted layers
//! n(h) = 1 + N(T, P, rh; λ, CO₂)               Ciddor 1996 by default
//! ```
//! Pressure follows the standard layers alone: the mirage terms change `T` by degrees over
//! metres, which would change `P` by under 10⁻⁴ of itself; `n` is set by `T` there. Above
//! 86 km the air is held at the last layer's temperature (it is 10⁻⁵ of sea level's density
//! there); the standard's molecular-weight correction above 80 km (at most 0.04 % of `T`) is
//! left out.

use super::{FieldError, ParamSpec};
use crate::air::{Formula, Light};
use crate::real::{Real, sigmoid, with_height_slope};
use num_dual::Dual;

/// The radius of the geopotential, km (USSA76's `r0`).
const R0_KM: f64 = 6356.766;
/// `g0·M0/R*`, K/km.
const G_M_OVER_R_KM: f64 = 34.163_195;
/// Base geopotential heights (km) and lapse rates (K/km) of the layers; the last, isothermal,
/// starts at 86 km geometric (84.852 km geopotential).
const LAYERS: [(f64, f64); 8] = [
    (0.0, -6.5),
    (11.0, 0.0),
    (20.0, 1.0),
    (32.0, 2.8),
    (47.0, 0.0),
    (51.0, -2.8),
    (71.0, -2.0),
    (84.852, 0.0),
];
/// Coldest temperature accepted anywhere in the scene.
const T_MIN_K: f64 = 100.0;

/// Most inversions a standard atmosphere takes: with the surface layer, two inversions are
/// the [`crate::real::MAX_FREE`] parameters a solve differentiates at once.
pub const MAX_INVERSIONS: usize = 2;

/// Parameters before the inversions', and each inversion's (`dt`, `h`, `w`).
const GROUND_PARAMS: usize = 5;
const INVERSION_PARAMS: usize = 3;

/// The standard atmosphere with the light its index is taken for and its number of
/// inversions (`[atmosphere] inversions`, 1 or 2).
#[derive(Clone, Debug, PartialEq)]
pub struct Standard {
    pub light: Light,
    pub inversions: usize,
}

impl Default for Standard {
    fn default() -> Standard {
        Standard {
            light: Light::default(),
            inversions: 1,
        }
    }
}

impl Standard {
    /// The ground state (given), the surface layer and each inversion (solved for); the
    /// second inversion starts above the first, at 300 m.
    pub(super) fn specs(&self) -> Vec<ParamSpec> {
        let mut specs = vec![
            ParamSpec::new("t0_k", 288.15, 200.0, 340.0, 10.0).fixed(),
            ParamSpec::new("p0_pa", 101_325.0, 30_000.0, 120_000.0, 1000.0).fixed(),
            ParamSpec::new("rh", 0.0, 0.0, 1.0, 0.1).fixed(),
            ParamSpec::new("dt_surface_k", 0.0, -30.0, 60.0, 1.0),
            ParamSpec::new("d_surface_m", 0.5, 0.01, 100.0, 1.0),
        ];
        for k in 0..self.inversions {
            let at = if k == 0 {
                String::new()
            } else {
                format!("{}", k + 1)
            };
            specs.extend([
                ParamSpec::new(&format!("dt_inv{at}_k"), 0.0, -40.0, 40.0, 1.0),
                ParamSpec::new(
                    &format!("h_inv{at}_m"),
                    100.0 + 200.0 * k as f64,
                    -10.0,
                    20_000.0,
                    10.0,
                )
                .height(),
                ParamSpec::new(&format!("w_inv{at}_m"), 20.0, 0.1, 2000.0, 1.0),
            ]);
        }
        specs
    }
}

/// Geopotential height (km) of geometric height `z` (m).
fn geopotential_km<T: Real>(z: T) -> T {
    let z_km = z * 1e-3;
    z_km * R0_KM / (z_km + R0_KM)
}

/// USSA76 temperature (K) and pressure (Pa) at geometric height `z` (m), its layers shifted
/// by `t0 − 288.15` and started from `p0` at sea level.
pub fn ussa76<T: Real>(t0: T, p0: T, z: T) -> (T, T) {
    bases(t0, p0).at(z)
}

/// The shifted layers' base temperatures and pressures for one `t0`, `p0`: worked out once
/// per path, so that an evaluation takes one power (its own layer's) instead of one per
/// layer below it.
#[derive(Clone, Copy, Debug)]
pub(super) struct Bases<T> {
    base: [(T, T); LAYERS.len()],
}

/// [`Bases`] of sea-level temperature `t0` and pressure `p0`.
pub(super) fn bases<T: Real>(t0: T, p0: T) -> Bases<T> {
    let mut base = [(t0, p0); LAYERS.len()];
    for k in 1..LAYERS.len() {
        let ((b, lapse), (top, _)) = (LAYERS[k - 1], LAYERS[k]);
        let (t_b, p_b) = base[k - 1];
        base[k] = (
            t_b + lapse * (top - b),
            layer_pressure(p_b, t_b, lapse, T::cst(top - b)),
        );
    }
    Bases { base }
}

impl<T: Real> Bases<T> {
    /// Temperature (K) and pressure (Pa) at geometric height `z` (m).
    fn at(&self, z: T) -> (T, T) {
        let h = geopotential_km(z);
        let k = LAYERS[1..].partition_point(|l| h.val() >= l.0);
        let ((base, lapse), (t_b, p_b)) = (LAYERS[k], self.base[k]);
        let dh = h - base;
        (t_b + dh * lapse, layer_pressure(p_b, t_b, lapse, dh))
    }
}

/// The pressure `dh` km above a layer's base (temperature `t_b`, pressure `p_b`).
fn layer_pressure<T: Real>(p_b: T, t_b: T, lapse: f64, dh: T) -> T {
    if lapse == 0.0 {
        p_b * (-dh * G_M_OVER_R_KM / t_b).exp()
    } else {
        p_b * ((t_b + dh * lapse) / t_b).powf(-G_M_OVER_R_KM / lapse)
    }
}

impl Standard {
    /// `T(h)` (K) of the parameters.
    pub fn temperature<T: Real>(&self, p: &[T], h: T) -> T {
        let (t76, _) = ussa76(p[0], p[1], h);
        t76 + mirage_terms(&p[..self.param_count()], h)
    }

    /// How many parameters the model has: the ground's five, three an inversion.
    pub fn param_count(&self) -> usize {
        GROUND_PARAMS + INVERSION_PARAMS * self.inversions
    }

    /// `n(h)` and `dn/dh` (exact, through a dual in the height), over the [`Bases`] of `p`'s
    /// `t0_k` and `p0_pa` and the light's [`Formula`].
    pub(super) fn index<T: Real>(
        &self,
        bases: &Bases<T>,
        formula: &Formula,
        p: &[T],
        h: T,
    ) -> (T, T) {
        let own = self.param_count();
        let (dn, slope) = with_height_slope::<T, PARAMS>(&p[..own], h, |q, h| {
            let c = |x: T| Dual::new(x, T::zero());
            let lifted = Bases {
                base: bases.base.map(|(t, pr)| (c(t), c(pr))),
            };
            let (t76, p76) = lifted.at(h);
            formula.refractivity(t76 + mirage_terms(&q[..own], h), p76, q[2])
        });
        (dn + 1.0, slope)
    }

    /// Rejects temperatures below 100 K in `[h_lo, h_hi]` (a lower bound of each term on the
    /// interval: the standard layers at their ends and breaks, each mirage term's smaller
    /// extreme); humidity is held to 0–1 by its bounds.
    pub fn validate(&self, p: &[f64], h_lo: f64, h_hi: f64) -> Result<(), FieldError> {
        let breaks = LAYERS
            .iter()
            .map(|l| l.0 * R0_KM / (R0_KM - l.0) * 1e3)
            .filter(|&z| z > h_lo && z < h_hi);
        let coldest = [h_lo, h_hi]
            .into_iter()
            .chain(breaks)
            .map(|z| ussa76(p[0], p[1], z).0)
            .fold(f64::INFINITY, f64::min);
        let bound = coldest
            + p[3].min(0.0)
            + p[GROUND_PARAMS..self.param_count()]
                .iter()
                .step_by(INVERSION_PARAMS)
                .map(|dt| dt.min(0.0))
                .sum::<f64>();
        if bound.is_nan() || bound < T_MIN_K {
            return Err(FieldError {
                param: Some("t0_k".into()),
                message: format!(
                    "the standard atmosphere's temperature can fall to {bound:.1} K inside the \
                     scene's heights [{h_lo}, {h_hi}] m, below {T_MIN_K} K"
                ),
            });
        }
        Ok(())
    }
}

/// Parameters of the largest standard atmosphere ([`MAX_INVERSIONS`]).
const PARAMS: usize = GROUND_PARAMS + INVERSION_PARAMS * MAX_INVERSIONS;

/// The surface layer and the inversions, K. Below the surface (a scene without ground) the
/// surface layer keeps its surface value rather than growing without bound.
fn mirage_terms<T: Real>(p: &[T], h: T) -> T {
    let [dt_s, d_s] = [p[3], p[4]];
    let above = if h.val() < 0.0 { h * 0.0 } else { h };
    let inversions = p[GROUND_PARAMS..]
        .chunks_exact(INVERSION_PARAMS)
        .fold(T::zero(), |sum, q| {
            sum + q[0] * sigmoid((h - q[1]) * 4.0 / q[2])
        });
    dt_s * (-above / d_s).exp() + inversions
}

#[cfg(test)]
mod tests {
    use super::super::tests::{check_gradient, check_param_derivatives};
    use super::super::{IndexField, Model};
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn ussa76_matches_the_published_table() {
        for (z, t, p) in [
            (0.0, 288.150, 101_325.0),
            (1000.0, 281.651, 89_876.3),
            (5000.0, 255.676, 54_048.3),
            (11_000.0, 216.774, 22_699.9),
            (20_000.0, 216.650, 5529.3),
        ] {
            let (tk, pa): (f64, f64) = ussa76(288.15, 101_325.0, z);
            assert!((tk - t).abs() / t < 1e-5, "T({z}) = {tk}, table {t}");
            assert!((pa - p).abs() / p < 1e-5, "P({z}) = {pa}, table {p}");
        }
        // Far above 86 km the air thins on, isothermal, without a NaN.
        let (t, p): (f64, f64) = ussa76(288.15, 101_325.0, 1.0e6);
        assert!(
            (t - 186.946).abs() < 0.001 && (0.0..1e-3).contains(&p),
            "{t} K, {p} Pa"
        );
    }

    fn field(p: &[f64]) -> (IndexField, Vec<f64>) {
        let field = IndexField::new(Model::Standard(Standard::default()));
        (field, p.to_vec())
    }

    #[test]
    fn n_follows_temperature_and_its_derivatives_are_exact() {
        // A hot road: 25 K at the ground, fading over 0.3 m; an inversion of 8 K at 60 m.
        let p = [293.0, 100_500.0, 0.4, 25.0, 0.3, 8.0, 60.0, 15.0];
        let (f, p) = field(&p);
        let points: Vec<Vector3<f64>> = [0.02, 0.2, 1.0, 30.0, 58.0, 70.0, 900.0, 12_000.0]
            .iter()
            .map(|&h| Vector3::new(5.0, h, 300.0))
            .collect();
        check_gradient(&f, &p, &points);
        check_param_derivatives(&f, &p, &points);
        // Hotter air is thinner: n falls toward the road.
        let n = |h: f64| f.index(&p, &Vector3::new(0.0, h, 0.0));
        assert!(n(0.01) < n(1.0) && n(1.0) > n(100.0));
        // A second inversion, 5 K at 300 m: exact derivatives still, and T rises by both.
        let two = IndexField::new(Model::Standard(Standard {
            inversions: 2,
            ..Standard::default()
        }));
        let q = [p.as_slice(), &[5.0, 300.0, 12.0]].concat();
        check_gradient(&two, &q, &points);
        check_param_derivatives(&two, &q, &points);
        let rise = |f: &IndexField, p: &[f64]| {
            f.temperature(p, 400.0).unwrap() - f.temperature(p, 200.0).unwrap()
        };
        assert!((rise(&two, &q) - rise(&f, &p) - 5.0).abs() < 1e-6);
        // At the standard sea level, dry, n − 1 is Ciddor's at 15 °C and 101 325 Pa.
        let (f0, p0) = field(&[288.15, 101_325.0, 0.0, 0.0, 0.5, 0.0, 100.0, 20.0]);
        let want = Light::default()
            .formula()
            .refractivity(288.15, 101_325.0, 0.0);
        assert!((f0.index(&p0, &Vector3::zeros()) - 1.0 - want).abs() < 1e-15);
    }

    #[test]
    fn the_field_reports_its_temperature_in_kelvin() {
        let (f, p) = field(&[293.0, 100_500.0, 0.4, 25.0, 0.3, 8.0, 60.0, 15.0]);
        // At the ground: the shifted sea-level temperature, the whole surface excess, and
        // the inversion's tail σ(−16).
        let t0 = f.temperature(&p, 0.0).unwrap();
        let want = 293.0 + 25.0 + 8.0 * crate::real::sigmoid(-16.0f64);
        assert!((t0 - want).abs() < 1e-9, "{t0} against {want}");
        assert!(
            IndexField::new(Model::Logistic)
                .temperature(&[], 1.0)
                .is_none()
        );
    }

    #[test]
    fn a_cold_profile_is_rejected_naming_t0() {
        let std = Standard::default();
        let p = [200.0, 101_325.0, 0.0, -30.0, 0.5, 0.0, 100.0, 20.0];
        let e = std.validate(&p, 0.0, 20_000.0).unwrap_err();
        assert_eq!(e.param.as_deref(), Some("t0_k"));
        assert!(
            std.validate(
                &[288.15, 101_325.0, 0.0, 20.0, 0.5, 5.0, 50.0, 10.0],
                0.0,
                3e4
            )
            .is_ok()
        );
    }

    #[test]
    fn the_solver_designs_a_hot_road_and_an_inversion_that_make_the_wish_true() {
        use crate::scene::Scene;
        use crate::solver::solve;
        // The truth: a road 14 K hotter than the air, fading over 0.3 m, under an inversion
        // of 5 K at 25 m. Its light paths place the sources; the solve starts from no
        // mirage at all.
        // Over the flat Earth and over the sphere.
        for world in ["", "[world]\nearth = \"sphere\"\n"] {
            let text = format!(
                "[camera]\nposition = [0.0, 1.6, 0.0]\nlook_at = [0.0, 1.2, 300.0]\n\
                    fov_y_deg = 2.0\nwidth = 1280\nheight = 720\n{world}\
                    [atmosphere]\nmodel = \"standard\"\n[atmosphere.params]\n\
                    dt_surface_k = 14.0\nd_surface_m = 0.3\ndt_inv_k = 5.0\n\
                    h_inv_m = 25.0\nw_inv_m = 8.0\n\
                    [[pairs]]\nsource = [0.0, 1.0, 100.0]\ndestination = [0.0, 1.0, 100.0]\n"
            );
            let mut scene = Scene::parse(&text, "truth.toml", std::path::Path::new(".")).unwrap();
            let truth = scene.params.clone();
            let problem = scene.problem();
            let mut pairs = Vec::new();
            for (destination, range) in [([0.0, 0.0, 400.0], 900.0), ([0.0, 60.0, 3000.0], 3000.0)]
            {
                let source =
                    crate::suite::path_point_at_range(&problem, &truth, destination, range)
                        .unwrap();
                pairs.push(crate::pairs::PointPair {
                    source: source.into(),
                    destination,
                });
            }
            for (named, pair) in scene.pairs.iter_mut().zip(&pairs) {
                named.pair = *pair;
            }
            scene.pairs.truncate(1);
            scene
                .pairs
                .push(crate::scene::NamedPair::metric(None, pairs[1]));
            let start: Vec<f64> = scene
                .field
                .param_specs()
                .iter()
                .map(|s| s.default)
                .collect();
            let solution = solve(scene.problem(), &start, &scene.working()).unwrap();
            assert!(
                solution.state.max_distance_m() < 1e-3,
                "{world}: worst pair {} m with {:?}",
                solution.state.max_distance_m(),
                solution.state.params
            );
        }
    }
}
