//! The physical reading of a field — the temperatures an atmospheric scientist would name —
//! and the plausibility limits a solve stays inside.
//!
//! A field is read over the heights its light paths use, `0` to [`crate::solver::Problem`]'s
//! reading top, on a grid fine near the ground (where mirage layers are centimetres thin):
//! - models with temperatures (APM, the standard atmosphere, temperature profiles) give
//!   `T(h)` directly;
//! - the others (logistic, constant gradient, layers, index profiles) are read through
//!   Gladstone–Dale against reference air ([`ReferenceAir`]): air at the top is reference air,
//!   hydrostatic below, and at fixed pressure `n − 1 ∝ 1/T`, so
//!   `T(h) = T_ref·N_r(h) / (N_r(top) + n(h) − n(top))` with `N_r` reference air's `n − 1`
//!   (for small differences, `ΔT ≈ −T·Δ(n − 1)/(n − 1)`). Where the field's `n − 1` falls by
//!   more than air's whole refractivity, no temperature makes it (`"refractivity"`).
//!
//! From `T(h)` come the [`Reading`]'s quantities; the [`Limits`] bound them (defaults and
//! their sources in docs/physics.md, "Plausibility"). The solver enforces the limits as
//! hinge residuals ([`penalty_rows`]) in its own coordinates.

use crate::field::{IndexField, Model};
use crate::real::Real;
use serde::Serialize;
use std::cell::RefCell;
use std::rc::Rc;

/// The air a field without temperatures is read against (`[atmosphere] reference_t_k`,
/// `reference_p_pa`): its temperature and pressure at the ground.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReferenceAir {
    pub t_k: f64,
    pub p_pa: f64,
}

impl Default for ReferenceAir {
    fn default() -> ReferenceAir {
        ReferenceAir {
            t_k: 288.15,
            p_pa: 101_325.0,
        }
    }
}

impl ReferenceAir {
    /// `n − 1` of this air at each height (dry, 550 nm, Ciddor 1996), isothermal and
    /// hydrostatic: `P(h) = P₀·e^(−g·h/(R_d·T))`, so `n − 1 ∝ P` at its one temperature.
    fn refractivity(&self, heights: &[f64]) -> Vec<f64> {
        let light = crate::air::Light::default();
        let ground = crate::air::refractivity(&light, self.t_k, self.p_pa, 0.0);
        heights
            .iter()
            .map(|h| ground * (-G_M_S2 * h / (R_DRY * self.t_k)).exp())
            .collect()
    }
}

/// Standard gravity, m/s², and the gas constant of dry air, J/(kg·K).
const G_M_S2: f64 = 9.806_65;
const R_DRY: f64 = 287.05;

/// Bounds on what real air does near the ground.
#[derive(Clone, Debug, PartialEq)]
pub struct Limits {
    /// Largest temperature excess of the air at the ground over the air above, K.
    pub surface_excess_k: f64,
    /// Largest rise of temperature with height of one inversion (or a cold surface), K;
    /// inversions with air more than 1 K cooler between them are limited each on its own.
    pub inversion_k: f64,
    /// Largest `|dT/dh|` per height band: `(bottom of the band m, limit K/m)`, ascending; a
    /// band reaches to the next one's bottom.
    pub gradient_k_per_m: [(f64, f64); 4],
}

impl Default for Limits {
    /// The documented defaults (docs/physics.md, "Plausibility", with their sources).
    fn default() -> Limits {
        Limits {
            surface_excess_k: 60.0,
            inversion_k: 30.0,
            gradient_k_per_m: [(0.0, 5000.0), (0.01, 500.0), (0.2, 200.0), (2.0, 20.0)],
        }
    }
}

impl Limits {
    /// Every limit times `f`.
    pub fn scaled(&self, f: f64) -> Limits {
        Limits {
            surface_excess_k: f * self.surface_excess_k,
            inversion_k: f * self.inversion_k,
            gradient_k_per_m: self.gradient_k_per_m.map(|(h, g)| (h, f * g)),
        }
    }
}

/// How many hinge rows [`penalty_rows`] gives.
pub const PENALTY_ROWS: usize = 6;

/// Metres of pair miss that a limit exceeded by its own size weighs, in the solver's
/// least squares: a limit is all but hard next to misses of millimetres.
const PENALTY_M: f64 = 10.0;

/// The solver aims this far inside each limit, so that a field it pushes against one ends
/// on the plausible side of it.
const MARGIN: f64 = 0.99;

/// A limit within this fraction of its value holds the solve back ([`Reading::binding`]).
const BINDING: f64 = 0.98;

/// How far the air must cool between two inversions for each to be limited on its own, K:
/// the cooling of 150 m of the standard lapse rate.
const SEPARATE_K: f64 = 1.0;

/// Heights of the reading grid: the ground, then geometric from a millimetre.
const GRID: usize = 256;
const FIRST_M: f64 = 1e-3;
/// Grid steps either side of a height over which its gradient is taken (±14 % of the
/// height on a 100 m grid): what a thermometer pair would see, and finite across a layer
/// model's jump.
const GRADIENT_SPAN: usize = 3;

/// The reading grid from the ground to `top_m`, with reference air's `n − 1` at each height.
struct Grid {
    heights: Vec<f64>,
    reference: Vec<f64>,
}

impl Grid {
    fn new(air: &ReferenceAir, top_m: f64) -> Grid {
        let top = top_m.max(10.0 * FIRST_M);
        let ratio = (top / FIRST_M).powf(1.0 / (GRID - 2) as f64);
        let heights: Vec<f64> = std::iter::once(0.0)
            .chain((0..GRID - 1).map(|k| FIRST_M * ratio.powi(k as i32)))
            .collect();
        let reference = air.refractivity(&heights);
        Grid { heights, reference }
    }

    /// The grid for `air` and `top_m`, made once per thread for the last pair of them (a
    /// solve reads every field it tries on one grid).
    fn of(air: &ReferenceAir, top_m: f64) -> Rc<Grid> {
        type Last = Option<([u64; 3], Rc<Grid>)>;
        thread_local!(static LAST: RefCell<Last> = const { RefCell::new(None) });
        let key = [top_m.to_bits(), air.t_k.to_bits(), air.p_pa.to_bits()];
        LAST.with_borrow_mut(|last| match last {
            Some((k, grid)) if *k == key => grid.clone(),
            _ => {
                let grid = Rc::new(Grid::new(air, top_m));
                *last = Some((key, grid.clone()));
                grid
            }
        })
    }
}

/// `T(h)` at the grid's heights `at`, and whether the field's `n − 1` there falls below zero
/// against reference air (no temperature makes it).
fn temperatures<T: Real>(
    field: &IndexField,
    p: &[T],
    air: &ReferenceAir,
    grid: &Grid,
    at: &[usize],
) -> (Vec<T>, bool) {
    let own = |h: f64| -> Option<T> {
        match &field.model {
            Model::Apm(a) => Some(a.temperature(p, T::cst(h)).0),
            Model::Standard(s) => Some(s.temperature(p, T::cst(h))),
            Model::Profile(pr) => pr.temperature(h).map(T::cst),
            _ => None,
        }
    };
    if let Some(t) = at
        .iter()
        .map(|&k| own(grid.heights[k]))
        .collect::<Option<Vec<T>>>()
    {
        return (t, false);
    }
    let prepared = field.prepare(p);
    let last = grid.heights.len() - 1;
    let (top, n_r_top) = (grid.heights[last], grid.reference[last]);
    let n_top = prepared.altitude_index(T::cst(top)).0;
    let floor = 0.1 * n_r_top;
    let mut beyond = false;
    let t = at
        .iter()
        .map(|&k| {
            let (h, n_r) = (grid.heights[k], grid.reference[k]);
            let d = prepared.altitude_index(T::cst(h)).0 - n_top + n_r_top;
            beyond |= d.val() <= 0.0;
            // Below a tenth of air's refractivity the reading is beyond any real air; it
            // goes on rising smoothly (C¹, as 1/|d|), so the solver still sees which way
            // is back.
            let d = if d.val() >= floor {
                d
            } else {
                (T::cst(2.0 * floor) - d).recip() * (floor * floor)
            };
            d.recip() * (air.t_k * n_r)
        })
        .collect();
    (t, beyond)
}

/// The quantities of a temperature profile, in the solver's scalar.
struct Quantities<T> {
    surface_excess: T,
    /// The gradient of largest magnitude, signed, and its height.
    max_gradient: (T, f64),
    /// The largest `|dT/dh|` in each band of [`Limits::gradient_k_per_m`].
    band_gradients: [T; 4],
    inversion: T,
    inversion_thickness_m: f64,
    beyond_air: bool,
}

/// The grid steps a gradient at step `k` of a grid ending at `last` is taken over.
fn gradient_span(k: usize, last: usize) -> (usize, usize) {
    (
        k.saturating_sub(GRADIENT_SPAN),
        (k + GRADIENT_SPAN).min(last),
    )
}

/// `dT/dh` at step `k` of the heights `h`, `t` the temperature at each step.
fn gradient<T: Real>(t: impl Fn(usize) -> T, h: &[f64], k: usize) -> T {
    let (lo, hi) = gradient_span(k, h.len() - 1);
    (t(hi) - t(lo)) / (h[hi] - h[lo])
}

/// The quantities of the field `p`. Which heights give each one (the steepest gradient's,
/// the inversion's ends) is found on the values; the solver's scalar (with the parameters'
/// derivatives) is then evaluated at those heights alone.
fn quantities<T: Real>(
    field: &IndexField,
    p: &[T],
    air: &ReferenceAir,
    top_m: f64,
    limits: &Limits,
) -> Quantities<T> {
    let grid = Grid::of(air, top_m);
    let h = &grid.heights;
    let last = h.len() - 1;
    let values: Vec<f64> = p.iter().map(|x| x.val()).collect();
    let all: Vec<usize> = (0..=last).collect();
    let (t, beyond_air) = temperatures(field, &values, air, &grid, &all);
    let slope = |k: usize| gradient(|j| t[j], h, k);
    // The steepest gradient (its height), overall and in each band: the first of equals.
    let mut max_gradient: Option<(usize, f64)> = None;
    let mut band_gradients: [Option<(usize, f64)>; 4] = [None; 4];
    let steeper = |g: f64, best: Option<(usize, f64)>| g > best.map_or(0.0, |(_, b)| b);
    for (k, &height) in h.iter().enumerate() {
        let g = slope(k).abs();
        if steeper(g, max_gradient) {
            max_gradient = Some((k, g));
        }
        let band = limits
            .gradient_k_per_m
            .iter()
            .rposition(|(bottom, _)| height >= *bottom)
            .unwrap_or(0);
        if steeper(g, band_gradients[band]) {
            band_gradients[band] = Some((k, g));
        }
    }
    let max_gradient = max_gradient.map(|(k, _)| k);
    let band_gradients = band_gradients.map(|b| b.map(|(k, _)| k));
    // The largest rise of one inversion: from the running minimum below each height, the
    // minimum starting again where the air cools by more than [`SEPARATE_K`] above a rise
    // (inversions apart are each limited on their own).
    let (mut low, mut high, mut inversion, mut span) = (0, 0, 0.0, None);
    for j in 0..=last {
        if t[j] < t[low] || t[high] - t[j] > SEPARATE_K {
            low = j;
            high = j;
        }
        if t[j] > t[high] {
            high = j;
        }
        if t[j] - t[low] > inversion {
            inversion = t[j] - t[low];
            span = Some((low, j));
        }
    }
    // Thickness: where the rise passes 10 % and 90 % of itself.
    let inversion_thickness_m = span.map_or(0.0, |(a, b)| {
        let rise = |f: f64| {
            (a..=b)
                .find(|&k| t[k] - t[a] >= f * inversion)
                .map_or(0.0, |k| h[k])
        };
        rise(0.9) - rise(0.1)
    });
    // The heights the quantities come from, in the solver's scalar.
    let mut picked: Vec<usize> = [0, last]
        .into_iter()
        .chain(span.into_iter().flat_map(|(a, b)| [a, b]))
        .chain(
            max_gradient
                .into_iter()
                .chain(band_gradients.into_iter().flatten())
                .flat_map(|k| {
                    let (lo, hi) = gradient_span(k, last);
                    [lo, hi]
                }),
        )
        .collect();
    picked.sort_unstable();
    picked.dedup();
    let (tp, _) = temperatures(field, p, air, &grid, &picked);
    let at = |k: usize| tp[picked.binary_search(&k).expect("a picked height")];
    let slope_t = |k: usize| gradient(at, h, k);
    Quantities {
        surface_excess: at(0) - at(last),
        max_gradient: max_gradient.map_or((T::zero(), 0.0), |k| (slope_t(k), h[k])),
        band_gradients: band_gradients.map(|k| k.map_or(T::zero(), |k| slope_t(k).abs())),
        inversion: span.map_or(T::zero(), |(a, b)| at(b) - at(a)),
        inversion_thickness_m,
        beyond_air,
    }
}

/// Each limited quantity over its limit (1 at the limit), with its name.
fn ratios<T: Real>(q: &Quantities<T>, limits: &Limits) -> [(&'static str, T); PENALTY_ROWS] {
    let band = |i: usize| q.band_gradients[i] / limits.gradient_k_per_m[i].1;
    [
        (
            "surface_excess_k",
            q.surface_excess / limits.surface_excess_k,
        ),
        ("inversion_k", q.inversion / limits.inversion_k),
        ("max_gradient_k_per_m", band(0)),
        ("max_gradient_k_per_m", band(1)),
        ("max_gradient_k_per_m", band(2)),
        ("max_gradient_k_per_m", band(3)),
    ]
}

/// The solver's hinge rows for `limits`: zero inside [`MARGIN`] of each limit, then growing
/// with the excess, [`PENALTY_M`] metres per limit's worth; and the largest relative excess
/// over the limits themselves (0 when every one holds).
pub fn penalty_rows<T: Real>(
    field: &IndexField,
    p: &[T],
    air: &ReferenceAir,
    top_m: f64,
    limits: &Limits,
) -> ([T; PENALTY_ROWS], f64) {
    let q = quantities(field, p, air, top_m, limits);
    let r = ratios(&q, limits);
    let violation = r
        .iter()
        .map(|(_, x)| x.val() - 1.0)
        .fold(if q.beyond_air { f64::INFINITY } else { 0.0 }, f64::max);
    let rows = r.map(|(_, x)| {
        if x.val() > MARGIN {
            (x / MARGIN - 1.0) * PENALTY_M
        } else {
            T::zero()
        }
    });
    (rows, violation.max(0.0))
}

/// What a field means physically, as the solution JSON's `"physical"` gives it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Reading {
    /// The air at the ground minus the air at the reading's top, K.
    pub surface_excess_k: f64,
    /// The temperature gradient of largest magnitude, signed (negative: cooling upward), K/m.
    pub max_gradient_k_per_m: f64,
    pub max_gradient_height_m: f64,
    /// The largest rise of temperature with height, K, and the height over which it
    /// climbs from 10 % to 90 % of itself, m.
    pub inversion_k: f64,
    pub inversion_thickness_m: f64,
    /// Whether every limit holds.
    pub plausible: bool,
    /// The limits the solve pushed against (within 2 % of them), when they were enforced.
    pub binding: Vec<String>,
    /// The limits the field exceeds (`"refractivity"`: `n − 1` falls by more than air's
    /// whole refractivity).
    pub exceeded: Vec<String>,
    /// The height up to which the field was read, m.
    pub top_m: f64,
}

/// The field `p` read over `[0, top_m]`; `enforced`: whether the solve kept to `limits`.
pub fn read(
    field: &IndexField,
    p: &[f64],
    air: &ReferenceAir,
    top_m: f64,
    limits: &Limits,
    enforced: bool,
) -> Reading {
    let q = quantities(field, p, air, top_m, limits);
    let r = ratios(&q, limits);
    // The limits whose ratio `over` accepts, each named once (the gradient bands share one).
    let names = |over: &dyn Fn(f64) -> bool| {
        let mut v: Vec<String> = Vec::new();
        for (name, x) in &r {
            if over(*x) && !v.iter().any(|n| n == name) {
                v.push(name.to_string());
            }
        }
        v
    };
    let mut exceeded = names(&|x| x > 1.0);
    if q.beyond_air {
        exceeded.insert(0, "refractivity".into());
    }
    Reading {
        surface_excess_k: q.surface_excess,
        max_gradient_k_per_m: q.max_gradient.0,
        max_gradient_height_m: q.max_gradient.1,
        inversion_k: q.inversion,
        inversion_thickness_m: q.inversion_thickness_m,
        plausible: exceeded.is_empty(),
        binding: if enforced {
            names(&|x| x >= BINDING)
        } else {
            Vec::new()
        },
        exceeded,
        top_m,
    }
}

impl Reading {
    /// One line for a report: `surface +12.3 K, steepest −850 K/m at 0.004 m, inversion
    /// 0.0 K; plausible`.
    pub fn summary(&self) -> String {
        let mut s = format!(
            "surface {:+.1} K, steepest {:+.3} K/m at {:.3} m, inversion {:.1} K",
            self.surface_excess_k,
            self.max_gradient_k_per_m,
            self.max_gradient_height_m,
            self.inversion_k
        );
        if self.inversion_k > 0.05 {
            s += &format!(" over {:.2} m", self.inversion_thickness_m);
        }
        s += &if self.plausible {
            "; plausible".to_string()
        } else {
            format!("; BEYOND PHYSICS ({})", self.exceeded.join(", "))
        };
        if !self.binding.is_empty() {
            s += &format!("; held back by {}", self.binding.join(", "));
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::{Apm, Layered, Pressure, Profile, Standard};
    use crate::real::Dual;

    const TOP: f64 = 20.0;

    fn reading(field: &IndexField, p: &[f64]) -> Reading {
        read(
            field,
            p,
            &ReferenceAir::default(),
            TOP,
            &Limits::default(),
            true,
        )
    }

    /// Gladstone–Dale by hand: air at the top is reference air, hydrostatic below.
    fn gd_temperature(n_h: f64, n_top: f64, h: f64) -> f64 {
        let air = ReferenceAir::default();
        let nr = |z: f64| 2.7784e-4 * (-9.80665 * z / (287.05 * 288.15)).exp();
        air.t_k * nr(h) / (nr(TOP) + n_h - n_top)
    }

    #[test]
    fn reference_air_has_ciddors_refractivity() {
        // Ciddor 1996's standard air at 550 nm: n − 1 = 2.778·10⁻⁴.
        let n = ReferenceAir::default().refractivity(&[0.0])[0];
        assert!((n - 2.778e-4).abs() < 2e-7, "{n}");
    }

    #[test]
    fn a_logistic_hot_layer_reads_as_its_gladstone_dale_temperatures() {
        // Only the hot-spot layer: n = 1 + A·σ(h/a), A = k_s.
        let (a_hs, k_s) = (0.2, 3e-5);
        let p = [0.0, 0.0, 1.0, 10.0, 100.0, 1.0, a_hs, k_s];
        let n = |h: f64| 1.0 + k_s / (1.0 + (-h / a_hs).exp());
        let r = reading(&IndexField::new(Model::Logistic), &p);
        let t0 = gd_temperature(n(0.0), n(TOP), 0.0);
        let t_top = gd_temperature(n(TOP), n(TOP), TOP);
        assert!(
            (r.surface_excess_k - (t0 - t_top)).abs() < 0.02,
            "{r:?} vs {}",
            t0 - t_top
        );
        // ΔT ≈ T·Δ(n − 1)/(n − 1): half of A, about 15 K, plus the hydrostatic 0.7 K.
        assert!((14.0..18.0).contains(&r.surface_excess_k), "{r:?}");
        // The steepest gradient: at the ground, T·(dn/dh)/(n − 1) with dn/dh = A/(4a),
        // averaged over a few grid steps.
        let g0 = -t0 * t0 / 288.15 * (k_s / (4.0 * a_hs)) / 2.7784e-4;
        assert!(
            (r.max_gradient_k_per_m - g0).abs() < 0.03 * g0.abs(),
            "{r:?} vs {g0}"
        );
        assert!(r.max_gradient_height_m < 0.05, "{r:?}");
        assert!(r.plausible && r.exceeded.is_empty(), "{r:?}");
    }

    #[test]
    fn a_step_larger_than_airs_refractivity_is_beyond_any_air() {
        // The lift: k_s at 3·10⁻³, n − 1 rising by 1.4·10⁻³ within 0.2 m.
        let p = [0.0, 0.0, 1.0, 10.0, 100.0, 1.0, 0.05, 2.999e-3];
        let r = reading(&IndexField::new(Model::Logistic), &p);
        assert!(!r.plausible, "{r:?}");
        assert_eq!(r.exceeded[0], "refractivity", "{r:?}");
        assert!(
            r.exceeded.contains(&"surface_excess_k".to_string()),
            "{r:?}"
        );
        assert!(r.surface_excess_k.is_finite(), "{r:?}");
    }

    #[test]
    fn apm_reads_its_own_temperatures() {
        let field = IndexField::new(Model::Apm(Apm::new(Pressure::Hydrostatic)));
        // Eq. 4.2 with a 20 K hot spot over 0.3 m and a −4 K inversion step at 8 m.
        let p = [300.0, -0.0065, -4.0, 8.0, 0.5, 20.0, 0.0, 0.3];
        let t = |h: f64| {
            let s = 1.0 / (1.0 + (-(8.0 - h) / 0.5f64).exp());
            300.0 - 0.0065 * h - 4.0 * s + 4.0 + 20.0 * (-h / 0.3f64).exp()
        };
        let r = reading(&field, &p);
        assert!(
            (r.surface_excess_k - (t(0.0) - t(TOP))).abs() < 1e-9,
            "{r:?}"
        );
        // dT/dh at the ground: −20/0.3 − 0.0065 K/m (the window's average, a few % less).
        let g0 = -20.0 / 0.3 - 0.0065;
        assert!(
            (r.max_gradient_k_per_m - g0).abs() < 0.02 * g0.abs(),
            "{r:?}"
        );
        // The inversion: T climbs by ~4 K across the step at 8 m, over ~4.4·a (10–90 %).
        assert!((r.inversion_k - 4.0).abs() < 0.1, "{r:?}");
        let thickness = 2.0 * 0.5 * (9.0f64).ln();
        assert!(
            (r.inversion_thickness_m - thickness).abs() < 0.15 * thickness,
            "{r:?} vs {thickness}"
        );
        assert!(r.plausible, "{r:?}");
    }

    #[test]
    fn the_standard_atmosphere_reads_its_surface_term() {
        let field = IndexField::new(Model::Standard(Standard::default()));
        // A 12 K hot surface over 0.5 m, no inversion.
        let p = [288.15, 101_325.0, 0.0, 12.0, 0.5, 0.0, 100.0, 20.0];
        let r = reading(&field, &p);
        let expected = 12.0 * (1.0 - (-TOP / 0.5f64).exp()) + 0.0065 * TOP;
        assert!((r.surface_excess_k - expected).abs() < 1e-6, "{r:?}");
        assert_eq!(r.inversion_k, 0.0, "{r:?}");
    }

    #[test]
    fn a_constant_gradient_reads_as_a_constant_temperature_gradient() {
        // n² = n0² + α·h: dn/dh = α/(2n); dT/dh = −T·(dn/dh − dN_r/dh)/(n − 1).
        let alpha = -2e-7;
        let n0: f64 = 1.000_278;
        let p = [n0, alpha];
        let r = reading(&IndexField::new(Model::Gradient), &p);
        let n = |h: f64| (n0 * n0 + alpha * h).sqrt();
        let expected = gd_temperature(n(0.0), n(TOP), 0.0) - 288.15;
        assert!(
            (r.surface_excess_k - expected).abs() < 0.01,
            "{r:?} vs {expected}"
        );
        // n falls faster than reference air's does: warmer above, an inversion over the
        // whole reading.
        assert!((r.inversion_k + r.surface_excess_k).abs() < 1e-9, "{r:?}");
        assert!(
            r.inversion_k > 1.0 && r.inversion_thickness_m > 10.0,
            "{r:?}"
        );
    }

    #[test]
    fn inversions_apart_are_each_limited_on_their_own_and_stacked_ones_together() {
        let field = IndexField::new(Model::Standard(Standard {
            inversions: 2,
            ..Standard::default()
        }));
        let read_at = |h2: f64| {
            let p = [
                288.15, 101_325.0, 0.0, 0.0, 0.5, 20.0, 100.0, 10.0, 20.0, h2, 10.0,
            ];
            read(
                &field,
                &p,
                &ReferenceAir::default(),
                2000.0,
                &Limits::default(),
                true,
            )
        };
        // 1.4 km apart, the standard lapse cools the air 9 K between them: each is 20 K
        // (less the lapse across its own 10 m) and each holds the 30 K limit.
        let apart = read_at(1500.0);
        assert!((19.5..20.0).contains(&apart.inversion_k), "{apart:?}");
        assert!(apart.plausible, "{apart:?}");
        // 30 m apart, the air between them barely cools: one inversion of 40 K, beyond it.
        let stacked = read_at(130.0);
        assert!((39.0..40.0).contains(&stacked.inversion_k), "{stacked:?}");
        assert_eq!(stacked.exceeded, ["inversion_k"], "{stacked:?}");
    }

    #[test]
    fn layers_read_as_a_temperature_per_layer() {
        let layered = Layered::new(&[(0.0, 1.000_290), (2.0, 1.000_280)]).unwrap();
        let field = IndexField::new(Model::Layered(layered));
        let p = [1.000_290, 1.000_280];
        let r = reading(&field, &p);
        let expected = gd_temperature(1.000_290, 1.000_280, 0.0) - 288.15;
        assert!(
            (r.surface_excess_k - expected).abs() < 0.01,
            "{r:?} vs {expected}"
        );
        // Colder below by ~10 K: an inversion across the interface at 2 m (the hydrostatic
        // fall on either side adds a little), as steep as the grid can tell.
        assert!((r.inversion_k + expected).abs() < 1.0, "{r:?}");
        assert!((1.5..2.5).contains(&r.max_gradient_height_m), "{r:?}");
    }

    #[test]
    fn a_temperature_profile_reads_its_sounding() {
        let csv = "height_m,temperature_k\n0,300\n1,290\n50,289\n";
        let field = IndexField::new(Model::Profile(Profile::from_csv(csv, "t.csv").unwrap()));
        let r = reading(&field, &[]);
        // Linear between nodes: T(20) = 290 − 19/49.
        assert!(
            (r.surface_excess_k - (10.0 + 19.0 / 49.0)).abs() < 1e-9,
            "{r:?}"
        );
        // 10 K over the first metre.
        assert!((r.max_gradient_k_per_m + 10.0).abs() < 0.5, "{r:?}");
    }

    #[test]
    fn limits_name_what_they_hold_back() {
        let field = IndexField::new(Model::Apm(Apm::new(Pressure::Hydrostatic)));
        // A 70 K hot spot over 2 m: over the surface limit (60 K) alone.
        let hot = [300.0, -0.0065, 0.0, 8.0, 1.0, 70.0, 0.0, 2.0];
        // A 35 K inversion at 8 m over ~4 m: over the inversion limit (30 K) alone, its
        // 8.8 K/m inside the gradient limit above 2 m (20 K/m).
        let cold = [300.0, -0.0065, -35.0, 8.0, 1.0, 0.0, 0.0, 0.5];
        for (p, name) in [(hot, "surface_excess_k"), (cold, "inversion_k")] {
            let r = reading(&field, &p);
            assert!(!r.plausible, "{r:?}");
            assert_eq!(r.exceeded, [name], "{r:?}");
            assert_eq!(r.binding, [name], "{r:?}");
            let relaxed = read(
                &field,
                &p,
                &ReferenceAir::default(),
                TOP,
                &Limits::default(),
                false,
            );
            assert!(
                relaxed.binding.is_empty() && !relaxed.plausible,
                "{relaxed:?}"
            );
        }
    }

    #[test]
    fn penalty_rows_differentiate_like_their_values() {
        // A logistic field over the surface limit: its hinge rows' dual derivatives against
        // central differences in k_s and a_hotspot.
        let field = IndexField::new(Model::Logistic);
        let p = [0.1, 0.0, 1.0, 10.0, 100.0, 1.0, 0.1, 1.2e-4];
        let (rows, violation) = penalty_rows(
            &field,
            &p,
            &ReferenceAir::default(),
            TOP,
            &Limits::default(),
        );
        assert!(violation > 0.0 && rows[0] > 0.0, "{rows:?}");
        for i in [6, 7] {
            let pd: Vec<Dual> = p
                .iter()
                .enumerate()
                .map(|(j, &v)| {
                    let d = Dual::constant(v);
                    if i == j { d.derivative(0) } else { d }
                })
                .collect();
            let (dual, _) = penalty_rows(
                &field,
                &pd,
                &ReferenceAir::default(),
                TOP,
                &Limits::default(),
            );
            let h = 1e-6 * p[i];
            let at = |x: f64| {
                let mut q = p;
                q[i] = x;
                penalty_rows(
                    &field,
                    &q,
                    &ReferenceAir::default(),
                    TOP,
                    &Limits::default(),
                )
                .0
            };
            let (lo, hi) = (at(p[i] - h), at(p[i] + h));
            for k in 0..PENALTY_ROWS {
                let fd = (hi[k] - lo[k]) / (2.0 * h);
                assert!(
                    (dual[k].eps[0] - fd).abs() <= 1e-4 * fd.abs().max(1e-6),
                    "row {k} param {i}: {} vs {fd}",
                    dual[k].eps[0]
                );
            }
        }
    }
}
