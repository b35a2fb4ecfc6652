//! A measured or hand-made altitude profile, read from CSV and interpolated monotonically.
//!
//! The CSV has a header row naming `height_m` and either `n` or `temperature_k` (optionally
//! with `pressure_pa`). Temperatures become `n` through the index of real air
//! ([`crate::air`], Ciddor at 550 nm by default, dry); without a pressure column the pressure
//! is integrated hydrostatically from 101 325 Pa at `h = 0`. Such a profile keeps its
//! sounding, so it can be re-evaluated at another wavelength or with another formula. The nodes are
//! joined by a piecewise cubic Hermite interpolant with Fritsch–Carlson slopes (PCHIP): C1, and
//! monotone on every interval where the data is. Outside the data the profile continues
//! linearly with its end slopes, which keeps it C1.
//!
//! # References
//! - F. N. Fritsch, R. E. Carlson, "Monotone piecewise cubic interpolation", SIAM J. Numer.
//!   Anal. 17(2), 1980.

use super::FieldError;
use super::apm::{G_M_OVER_R, P_REF_PA};
use crate::air::{Light, refractivity};
use crate::real::Real;
use std::path::Path;

/// A profile's nodes and their PCHIP slopes.
#[derive(Clone, Debug, PartialEq)]
pub struct Profile {
    heights_m: Vec<f64>,
    n: Vec<f64>,
    slopes: Vec<f64>,
    /// The temperatures and pressures at the nodes when the CSV gave a sounding, and the
    /// light `n` was computed for.
    sounding: Option<Sounding>,
}

/// A temperature sounding behind a profile's indices.
#[derive(Clone, Debug, PartialEq)]
struct Sounding {
    temperatures_k: Vec<f64>,
    pressures_pa: Vec<f64>,
    light: Light,
}

/// A CSV problem, located by file, line and column name.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{file}:{line}: field `{field}`: {message}")]
pub struct ProfileError {
    pub file: String,
    pub line: u64,
    pub field: String,
    pub message: String,
}

impl Profile {
    /// A profile through `(height_m, n)` nodes; heights must increase strictly.
    pub fn from_nodes(heights_m: Vec<f64>, n: Vec<f64>) -> Result<Profile, FieldError> {
        let invalid = |message: String| FieldError {
            param: None,
            message,
        };
        if heights_m.len() < 2 || heights_m.len() != n.len() {
            return Err(invalid(
                "a profile needs at least two (height, n) nodes".into(),
            ));
        }
        if let Some(w) = heights_m
            .windows(2)
            .position(|w| w[1] <= w[0] || w[1].is_nan())
        {
            return Err(invalid(format!(
                "heights must increase strictly: node {} ({} m) follows {} m",
                w + 1,
                heights_m[w + 1],
                heights_m[w]
            )));
        }
        let slopes = pchip_slopes(&heights_m, &n);
        Ok(Profile {
            heights_m,
            n,
            slopes,
            sounding: None,
        })
    }

    /// A profile through `(height_m, n, dn/dh)` nodes with their slopes given (such as
    /// [`tabulate`]'s, exact), not PCHIP's; heights must increase strictly.
    pub fn from_hermite(nodes: &[(f64, f64, f64)]) -> Result<Profile, FieldError> {
        let mut p = Profile::from_nodes(
            nodes.iter().map(|n| n.0).collect(),
            nodes.iter().map(|n| n.1).collect(),
        )?;
        p.slopes = nodes.iter().map(|n| n.2).collect();
        Ok(p)
    }

    /// The light a sounding's indices were computed for (`None` for a profile of `n`).
    pub fn light(&self) -> Option<Light> {
        self.sounding.as_ref().map(|s| s.light)
    }

    /// The same sounding's indices for `light`; `None` for a profile of `n`, which has no
    /// temperatures to recompute from.
    pub fn with_light(&self, light: Light) -> Option<Profile> {
        let s = self.sounding.as_ref()?;
        Some(Profile::from_sounding(
            self.heights_m.clone(),
            s.temperatures_k.clone(),
            s.pressures_pa.clone(),
            light,
        ))
    }

    /// A profile through `(height, T, P)` nodes, already checked: heights increasing, values
    /// physical.
    fn from_sounding(
        heights_m: Vec<f64>,
        temperatures_k: Vec<f64>,
        pressures_pa: Vec<f64>,
        light: Light,
    ) -> Profile {
        let n: Vec<f64> = temperatures_k
            .iter()
            .zip(&pressures_pa)
            .map(|(&t, &p)| 1.0 + refractivity(&light, t, p, 0.0))
            .collect();
        let slopes = pchip_slopes(&heights_m, &n);
        Profile {
            heights_m,
            n,
            slopes,
            sounding: Some(Sounding {
                temperatures_k,
                pressures_pa,
                light,
            }),
        }
    }

    /// The sounding's temperature at `h`, linear between nodes and held beyond them (`None`
    /// for a profile of `n`).
    pub fn temperature(&self, h: f64) -> Option<f64> {
        let t = &self.sounding.as_ref()?.temperatures_k;
        let hs = &self.heights_m;
        let i = hs.partition_point(|&x| x <= h);
        Some(match i {
            0 => t[0],
            i if i == hs.len() => t[i - 1],
            i => {
                let w = (h - hs[i - 1]) / (hs[i] - hs[i - 1]);
                t[i - 1] + w * (t[i] - t[i - 1])
            }
        })
    }

    /// Reads a profile CSV; `file` names it in errors.
    pub fn from_csv(text: &str, file: &str) -> Result<Profile, ProfileError> {
        let err = |line: u64, field: &str, message: String| ProfileError {
            file: file.to_string(),
            line,
            field: field.to_string(),
            message,
        };
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_reader(text.as_bytes());
        let headers = reader
            .headers()
            .map_err(|e| err(1, "header", e.to_string()))?
            .clone();
        let column = |name: &str| headers.iter().position(|h| h == name);
        let known = ["height_m", "n", "temperature_k", "pressure_pa"];
        if let Some(h) = headers.iter().find(|h| !known.contains(h)) {
            return Err(err(
                1,
                h,
                format!("unknown column; expected {}", known.join(", ")),
            ));
        }
        let h_col =
            column("height_m").ok_or_else(|| err(1, "height_m", "missing column".into()))?;
        let (n_col, t_col, p_col) = (column("n"), column("temperature_k"), column("pressure_pa"));
        if n_col.is_some() == t_col.is_some() {
            return Err(err(
                1,
                "n",
                "give exactly one of the columns `n` and `temperature_k`".into(),
            ));
        }
        if n_col.is_some() && p_col.is_some() {
            return Err(err(
                1,
                "pressure_pa",
                "`pressure_pa` goes with `temperature_k`, not `n`".into(),
            ));
        }
        let mut rows: Vec<(u64, f64, f64, Option<f64>)> = Vec::new();
        for record in reader.records() {
            let record = record.map_err(|e| {
                let line = e.position().map_or(0, |p| p.line());
                err(line, "row", e.to_string())
            })?;
            let line = record.position().map_or(0, |p| p.line());
            let get = |col: usize, name: &str| -> Result<f64, ProfileError> {
                let cell = record.get(col).unwrap_or("");
                let v: f64 = cell
                    .parse()
                    .map_err(|_| err(line, name, format!("`{cell}` is not a number")))?;
                if v.is_finite() {
                    Ok(v)
                } else {
                    Err(err(line, name, format!("{v} is not finite")))
                }
            };
            let h = get(h_col, "height_m")?;
            // Outside these ranges a value is a typo, and its cubic would overflow.
            let within = |v: f64, lo: f64, hi: f64, name: &str, what: &str| {
                if (lo..=hi).contains(&v) {
                    Ok(v)
                } else {
                    Err(err(
                        line,
                        name,
                        format!("{v} is outside [{lo}, {hi}] ({what})"),
                    ))
                }
            };
            within(
                h,
                -1e4,
                1e6,
                "height_m",
                "metres, from 10 km below to 1000 km above",
            )?;
            if let Some(&(prev_line, prev_h, _, _)) = rows.last()
                && h <= prev_h
            {
                return Err(err(
                    line,
                    "height_m",
                    format!(
                        "heights must increase strictly; {h} m follows {prev_h} m on line {prev_line}"
                    ),
                ));
            }
            let value = match (n_col, t_col) {
                (Some(c), _) => within(get(c, "n")?, 0.5, 2.0, "n", "a refractive index of air")?,
                (_, Some(c)) => within(
                    get(c, "temperature_k")?,
                    100.0,
                    1000.0,
                    "temperature_k",
                    "kelvin",
                )?,
                _ => unreachable!("exactly one value column was checked above"),
            };
            let pressure = match p_col {
                Some(c) => Some(within(
                    get(c, "pressure_pa")?,
                    1.0,
                    2e5,
                    "pressure_pa",
                    "pascal",
                )?),
                None => None,
            };
            rows.push((line, h, value, pressure));
        }
        if rows.len() < 2 {
            return Err(err(
                1,
                "height_m",
                "a profile needs at least two data rows".into(),
            ));
        }
        let heights: Vec<f64> = rows.iter().map(|r| r.1).collect();
        let values: Vec<f64> = rows.iter().map(|r| r.2).collect();
        if n_col.is_some() {
            return Profile::from_nodes(heights, values).map_err(|e| err(1, "height_m", e.message));
        }
        let pressures: Vec<f64> = match p_col {
            Some(_) => rows.iter().filter_map(|r| r.3).collect(),
            None => hydrostatic_pressures(&heights, &values),
        };
        Ok(Profile::from_sounding(
            heights,
            values,
            pressures,
            Light::default(),
        ))
    }

    /// Reads a profile CSV file.
    pub fn load(path: &Path) -> Result<Profile, ProfileError> {
        let text = std::fs::read_to_string(path).map_err(|e| ProfileError {
            file: path.display().to_string(),
            line: 0,
            field: "profile".into(),
            message: format!("cannot read: {e}"),
        })?;
        Profile::from_csv(&text, &path.display().to_string())
    }

    /// The nodes as `(height_m, n, dn/dh)`, lowest first (for evaluating the profile
    /// elsewhere, such as on the GPU).
    pub fn nodes(&self) -> impl Iterator<Item = (f64, f64, f64)> + '_ {
        (0..self.heights_m.len()).map(|i| (self.heights_m[i], self.n[i], self.slopes[i]))
    }

    /// `n(h)` and `dn/dh`.
    pub fn index<T: Real>(&self, h: T) -> (T, T) {
        let hs = &self.heights_m;
        let last = hs.len() - 1;
        let hv = h.val();
        if hv.is_nan() {
            // A path that has already gone non-finite: say so rather than index with it.
            return (T::cst(f64::NAN), T::cst(f64::NAN));
        }
        if hv <= hs[0] {
            return (
                h * self.slopes[0] + (self.n[0] - self.slopes[0] * hs[0]),
                T::cst(self.slopes[0]),
            );
        }
        if hv >= hs[last] {
            let m = self.slopes[last];
            return (h * m + (self.n[last] - m * hs[last]), T::cst(m));
        }
        let i = hs.partition_point(|&x| x <= hv) - 1;
        let dh = hs[i + 1] - hs[i];
        let t = (h - hs[i]) / dh;
        let (y0, y1, m0, m1) = (
            self.n[i],
            self.n[i + 1],
            self.slopes[i] * dh,
            self.slopes[i + 1] * dh,
        );
        let t2 = t * t;
        let t3 = t2 * t;
        let n = (t3 * 2.0 - t2 * 3.0 + 1.0) * y0
            + (t3 - t2 * 2.0 + t) * m0
            + (t2 * 3.0 - t3 * 2.0) * y1
            + (t3 - t2) * m1;
        let dn = ((t2 * 6.0 - t * 6.0) * y0
            + (t2 * 3.0 - t * 4.0 + 1.0) * m0
            + (t * 6.0 - t2 * 6.0) * y1
            + (t2 * 3.0 - t * 2.0) * m1)
            / dh;
        (n, dn)
    }
}

/// Heights a tabulated model spans, m: under sea level to above the standard atmosphere's
/// layers (beyond them a profile extends its ends linearly).
const TABLE_HEIGHTS_M: (f64, f64) = (-200.0, 120_000.0);

/// Nodes `(h, n, dn/dh)` of a stratified field's `n(h)` whose cubic Hermite interpolant
/// ([`Profile::from_hermite`]; `profile` in the GPU's `field.wgsl`) stays within 10⁻⁷ of
/// `n − 1` and of `dn/dh`, relative: halving each interval until its midpoint agrees. Nodes
/// sit at heights `f32` holds exactly, so that the GPU's node spacing is exact too.
pub fn tabulate(field: &super::IndexField, p: &[f64]) -> Vec<(f64, f64, f64)> {
    let exact = |h: f64| {
        let h = h as f32 as f64;
        let (n, dn) = field.altitude_index::<f64>(p, h);
        (h, n, dn)
    };
    let (lo, hi) = TABLE_HEIGHTS_M;
    let mut start: Vec<f64> = vec![lo, -10.0, 0.0];
    start.extend((0..).map(|k| 1e-3 * 2f64.powi(k)).take_while(|&h| h < hi));
    start.push(hi);
    let mut nodes = vec![exact(start[0])];
    for w in start.windows(2) {
        refine(&exact, nodes[nodes.len() - 1], exact(w[1]), &mut nodes, 0);
    }
    nodes
}

/// Appends the nodes after `a` up to and including `b`.
fn refine(
    exact: &impl Fn(f64) -> (f64, f64, f64),
    a: (f64, f64, f64),
    b: (f64, f64, f64),
    nodes: &mut Vec<(f64, f64, f64)>,
    depth: u32,
) {
    let mid = exact(0.5 * (a.0 + b.0));
    let dh = b.0 - a.0;
    // No f32 height between them, or heights where the model has no air (APM's lapse
    // reaching 0 K far above any scene, which validation keeps rays from).
    if mid.0 <= a.0 || mid.0 >= b.0 || !(mid.1.is_finite() && mid.2.is_finite()) {
        nodes.push(b);
        return;
    }
    // The Hermite interpolant and its slope at mid's fraction t of the interval.
    let t = (mid.0 - a.0) / dh;
    let (t2, t3) = (t * t, t * t * t);
    let n = a.1
        + (3.0 * t2 - 2.0 * t3) * (b.1 - a.1)
        + (t3 - 2.0 * t2 + t) * dh * a.2
        + (t3 - t2) * dh * b.2;
    let dn = (6.0 * t - 6.0 * t2) * (b.1 - a.1) / dh
        + (3.0 * t2 - 4.0 * t + 1.0) * a.2
        + (3.0 * t2 - 2.0 * t) * b.2;
    let scale = (mid.1 - 1.0).abs().max(1e-12);
    let slope = mid.2.abs().max(1e-3 * a.2.abs().max(b.2.abs())).max(1e-16);
    // n ≈ 1, so a slope from node values carries a round-off of about ε/dh.
    let good = (n - mid.1).abs() <= 1e-7 * scale
        && (dn - mid.2).abs() <= 1e-7 * slope + 4.0 * f64::EPSILON / dh;
    if good || depth >= 40 || dh < 1e-4 {
        nodes.push(b);
        return;
    }
    refine(exact, a, mid, nodes, depth + 1);
    refine(exact, mid, b, nodes, depth + 1);
}

/// Pressures at the nodes by integrating `dP/dh = −g·M·P/(R·T)` (trapezoid in `1/T`) from
/// 101 325 Pa at `h = 0`, with the lowest node's temperature held below it.
fn hydrostatic_pressures(heights: &[f64], temps: &[f64]) -> Vec<f64> {
    let mut ln_p = P_REF_PA.ln() - G_M_OVER_R * heights[0] / temps[0];
    let mut out = vec![ln_p.exp()];
    for k in 1..heights.len() {
        ln_p -= G_M_OVER_R
            * (heights[k] - heights[k - 1])
            * 0.5
            * (1.0 / temps[k] + 1.0 / temps[k - 1]);
        out.push(ln_p.exp());
    }
    out
}

/// Fritsch–Carlson slopes with the shape-preserving three-point ends (as SciPy's PCHIP).
fn pchip_slopes(x: &[f64], y: &[f64]) -> Vec<f64> {
    let k = x.len();
    let h: Vec<f64> = x.windows(2).map(|w| w[1] - w[0]).collect();
    let d: Vec<f64> = (0..k - 1).map(|i| (y[i + 1] - y[i]) / h[i]).collect();
    if k == 2 {
        return vec![d[0], d[0]];
    }
    let mut m = vec![0.0; k];
    for i in 1..k - 1 {
        if d[i - 1] * d[i] > 0.0 {
            let w1 = 2.0 * h[i] + h[i - 1];
            let w2 = h[i] + 2.0 * h[i - 1];
            m[i] = (w1 + w2) / (w1 / d[i - 1] + w2 / d[i]);
        }
    }
    let end = |h0: f64, h1: f64, d0: f64, d1: f64| {
        let m = ((2.0 * h0 + h1) * d0 - h0 * d1) / (h0 + h1);
        if m.signum() != d0.signum() || d0 == 0.0 {
            0.0
        } else if d0.signum() != d1.signum() && m.abs() > 3.0 * d0.abs() {
            3.0 * d0
        } else {
            m
        }
    };
    m[0] = end(h[0], h[1], d[0], d[1]);
    m[k - 1] = end(h[k - 2], h[k - 3], d[k - 2], d[k - 3]);
    m
}

#[cfg(test)]
mod tests {
    use super::super::tests::{check_gradient, sample_points};
    use super::super::{IndexField, Model};
    use super::*;
    use crate::air::IndexFormula;
    use nalgebra::Vector3;

    fn csv_of(f: impl Fn(f64) -> f64, heights: &[f64]) -> String {
        let mut s = String::from("height_m,n\n");
        for h in heights {
            s += &format!("{h},{}\n", f(*h));
        }
        s
    }

    #[test]
    fn reproduces_a_cubic_between_nodes_closely_and_nodes_exactly() {
        let f = |h: f64| 1.0003 - 2e-6 * h + 1e-9 * h * h;
        let heights: Vec<f64> = (0..=40).map(|i| i as f64 * 5.0).collect();
        let p = Profile::from_csv(&csv_of(f, &heights), "t.csv").unwrap();
        for h in &heights {
            assert!((p.index(*h).0 - f(*h)).abs() < 1e-15);
        }
        for i in 0..200 {
            let h = i as f64 * 0.97;
            assert!((p.index(h).0 - f(h)).abs() < 1e-11, "h={h}");
        }
    }

    #[test]
    fn is_monotone_where_the_data_is_and_c1() {
        // A sharp step: a natural spline would overshoot, PCHIP must not.
        let heights = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
        let n = [1.0, 1.0, 1.0, 1.001, 1.001, 1.001];
        let p = Profile::from_nodes(heights.to_vec(), n.to_vec()).unwrap();
        let mut prev = p.index(-1.0).0;
        for i in 0..=700 {
            let h = -1.0 + i as f64 * 0.01;
            let v = p.index(h).0;
            assert!(
                v >= prev - 1e-16 && (1.0 - 1e-16..=1.001 + 1e-16).contains(&v),
                "h={h}"
            );
            prev = v;
        }
        for knot in heights {
            let (l, r) = (p.index(knot - 1e-9).1, p.index(knot + 1e-9).1);
            assert!((l - r).abs() < 1e-6, "slope jumps at {knot}: {l} vs {r}");
        }
        let field = IndexField::new(Model::Profile(p));
        let off_knots: Vec<_> = sample_points()
            .iter()
            .map(|x| x + Vector3::new(0.0, 0.37, 0.0))
            .collect();
        check_gradient(&field, &[], &off_knots);
    }

    #[test]
    fn temperature_profiles_become_the_index_of_real_air() {
        let text = "height_m,temperature_k,pressure_pa\n0,293.15,101325\n10,293.15,101325\n";
        let p = Profile::from_csv(text, "t.csv").unwrap();
        assert_eq!(p.light(), Some(Light::default()));
        assert_eq!(p.temperature(5.0), Some(293.15));
        // NIST's Ciddor value at 633 nm (the air module's own test holds the others).
        let red = Light {
            wavelength_nm: 633.0,
            ..Light::default()
        };
        let p633 = p.with_light(red).unwrap();
        assert!((p633.index(5.0f64).0 - 1.000_271_800).abs() < 3e-9);
        // Gladstone–Dale as the thesis's models use it.
        let gd = Light {
            formula: IndexFormula::GladstoneDale,
            ..Light::default()
        };
        let pgd = p.with_light(gd).unwrap();
        assert!((pgd.index(5.0f64).0 - (1.0 + 2.93e-4 * 288.15 / 293.15)).abs() < 1e-12);
        // Without pressure: hydrostatic, so n falls with height even at constant T.
        let p = Profile::from_csv("height_m,temperature_k\n0,288.15\n1000,288.15\n", "t.csv")
            .unwrap()
            .with_light(gd)
            .unwrap();
        let expected = 1.0 + 2.93e-4 * (-G_M_OVER_R * 1000.0 / 288.15).exp();
        assert!((p.index(1000.0f64).0 - expected).abs() < 1e-12);
        assert_eq!(p.temperature(-5.0), Some(288.15));
        // A profile of n has no sounding to recompute.
        let n = Profile::from_csv("height_m,n\n0,1.0003\n5,1.0002\n", "n.csv").unwrap();
        assert_eq!(
            (n.light(), n.with_light(gd), n.temperature(1.0)),
            (None, None, None)
        );
    }

    #[test]
    fn bad_csv_names_the_line_and_field() {
        let cases = [
            ("height_m,n\n0,1.0003\n5,1.0002\n5,1.0001\n", 4, "height_m"),
            ("height_m,n\n0,1.0003\n5,abc\n", 3, "n"),
            ("height_m,n\n0,1.0003\n5,NaN\n", 3, "n"),
            ("height_m,n,colour\n0,1,2\n", 1, "colour"),
            ("height_m,temperature_k\n0,288\n1,-3\n", 3, "temperature_k"),
            ("height_m,temperature_k\n0,288\n1e308,300\n", 3, "height_m"),
            ("height_m,n\n0,1.0003\n5,300\n", 3, "n"),
            ("n\n1.0\n", 1, "height_m"),
            ("height_m,n\n0,1.0003\n", 1, "height_m"),
        ];
        for (text, line, field) in cases {
            let e = Profile::from_csv(text, "bad.csv").unwrap_err();
            assert_eq!((e.line, e.field.as_str()), (line, field), "{text:?}: {e}");
            assert!(e.to_string().starts_with(&format!("bad.csv:{line}:")));
        }
    }

    #[test]
    fn a_non_finite_height_gives_a_non_finite_index_not_a_panic() {
        let p = Profile::from_csv("height_m,n\n0,1.0003\n5,1.0002\n", "p.csv").unwrap();
        let (n, dn) = p.index(f64::NAN);
        assert!(n.is_nan() && dn.is_nan());
    }

    #[test]
    fn a_tabulated_standard_atmosphere_is_the_model_to_a_ten_millionth() {
        use super::super::Standard;
        let field = IndexField::new(Model::Standard(Standard::default()));
        // A warm, humid day with a cool surface layer and an inversion 18 m up.
        let p = [295.0, 100_800.0, 0.5, 18.0, 0.25, 6.0, 3.0, 2.0];
        let nodes = tabulate(&field, &p);
        assert!(nodes.windows(2).all(|w| w[1].0 > w[0].0));
        assert!(nodes.len() < 20_000, "{} nodes", nodes.len());
        let table = field
            .tabulated(&p)
            .expect("the standard atmosphere is tabulated");
        assert!(table.param_specs().is_empty());
        // Between the nodes, from under sea level to 100 km (the 10⁻⁷ is checked at each
        // interval's midpoint; elsewhere in it the cubic strays further, and a slope near
        // zero is checked against the interval's largest): n − 1 to 10⁻⁷, dn/dh to 2·10⁻⁵ of
        // its largest within half a metre, or of 5·10⁻¹³ /m where it is that small (tens of
        // km up, where round-off in n ≈ 1 is the floor; the ground's is 3·10⁻⁸ /m).
        let (mut worst_n, mut worst_dn) = (0.0f64, 0.0f64);
        for k in 0..4000 {
            let h = -150.0 + (k as f64 * 0.618_034).fract() * 2f64.powf(k as f64 % 17.0);
            let (n, dn) = field.altitude_index::<f64>(&p, h);
            let (tn, tdn) = table.altitude_index::<f64>(&[], h);
            worst_n = worst_n.max((tn - n).abs() / (n - 1.0));
            let near = [-0.5, 0.5]
                .map(|d| field.altitude_index::<f64>(&p, h + d).1.abs())
                .into_iter()
                .fold(dn.abs(), f64::max);
            worst_dn = worst_dn.max((tdn - dn).abs() / (near + 5e-13));
        }
        assert!(
            worst_n < 1e-7 && worst_dn < 2e-5,
            "{worst_n:e}, {worst_dn:e}"
        );
        // Fields that do not go through real air, or not stratified, are not tabulated.
        assert!(
            IndexField::new(Model::Logistic)
                .tabulated(&[0.0; 8])
                .is_none()
        );
    }
}
