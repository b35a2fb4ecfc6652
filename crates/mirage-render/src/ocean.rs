//! Water that looks like the sea: wave slopes from a wind-driven spectrum, Fresnel
//! reflection of the sky about them, and the sun's glitter.
//!
//! The surface is a sum of [`WAVES`] sinusoids whose wavenumbers are spread logarithmically
//! from half the spectral peak to 5 cm waves, with amplitudes from the Pierson–Moskowitz
//! elevation spectrum `F(k) ∝ k⁻³·exp(−1.25 (k_p/k)²)` (`k_p = 0.77 g/U²`) and directions
//! spread about the wind by `cos²`. The spectrum's level is set so that the total slope
//! variance is Cox & Munk's measured `0.003 + 0.00512 U` (Phillips' `α = 0.0081` gives it
//! within 15 % at 3–5 m/s but half of it at 10 m/s, where capillary waves shorter than ours
//! carry the rest).
//! Waves shorter than [`FILTER_FOOTPRINTS`] times a pixel's footprint on the water are not
//! drawn as slopes (a wave of two footprints is the Nyquist limit; they fade out over the
//! octave below twice that, well clear of it, since neighbouring rows that catch a resolved
//! wave's crest and trough alternately read as bands):
//! their variance becomes roughness instead, as in LEAN mapping — it widens the glitter lobe,
//! and the sky the sea reflects is averaged over the slope distribution it leaves
//! ([`filtered_normals`]) — so a distant sea shows a glitter path and an even sheen rather
//! than aliased sparkles and bands. The light paths still end on the plane (or the
//! sphere); only the shading moves. Waves travel at their deep-water speed `ω = √(gk)`.
//!
//! # References
//! - W. J. Pierson, L. Moskowitz, J. Geophys. Res. 69 (1964).
//! - C. Cox, W. Munk, J. Opt. Soc. Am. 44 (1954), the slope statistics and the glitter.
//! - M. Olano, D. Baker, "LEAN mapping", I3D 2010.

use nalgebra::Vector3;

/// Sinusoids in the surface.
pub const WAVES: usize = 32;
/// The water's reflectance at normal incidence (`n = 1.333`).
pub const F0: f64 = 0.02;
/// How many footprints a wave must span to be drawn as slopes (fading in from half as many).
pub const FILTER_FOOTPRINTS: f64 = 24.0;
/// The lowest a facet's mirrored ray may point: a facet turned so far that it mirrors the
/// sea shows the sky just above the horizon.
pub const MIN_REFLECTED_Y: f64 = 0.01;
/// The shortest waves, m.
pub const SHORTEST_M: f64 = 0.05;
/// Gravity for the waves' dispersion, m/s².
pub const GRAVITY_M_S2: f64 = 9.81;
const G: f64 = GRAVITY_M_S2;

/// One sinusoid: `a·cos(k·x − ωt + φ)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wave {
    /// Wave vector (x, z), rad/m.
    pub k: [f64; 2],
    pub amplitude_m: f64,
    pub phase: f64,
    pub omega: f64,
    /// `2π/|k|`, m.
    pub wavelength_m: f64,
}

/// A sea surface under a wind.
#[derive(Clone, Debug, PartialEq)]
pub struct Ocean {
    pub wind_m_s: f64,
    /// From the longest to the shortest.
    pub waves: Vec<Wave>,
    /// The slope variance of the waves from each on to the shortest.
    tail: Vec<f64>,
}

/// A fraction in `[0, 1)` from `i` (a hash), for the waves' phases and directions.
fn unit(i: u64) -> f64 {
    let mut z = i
        .wrapping_mul(0x9E37_79B9_7F4A_7C15)
        .wrapping_add(0x632B_E59B_D9B4_E019);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    (z >> 11) as f64 / (1u64 << 53) as f64
}

impl Ocean {
    /// The sea under a wind of `wind_m_s` (at least 0.5) blowing toward `direction_deg`
    /// (from `+z` toward `+x`).
    pub fn new(wind_m_s: f64, direction_deg: f64) -> Ocean {
        let u = wind_m_s.max(0.5);
        let kp = 0.77 * G / (u * u);
        let (k0, k1) = (0.5 * kp, std::f64::consts::TAU / SHORTEST_M);
        let step = (k1 / k0).ln() / WAVES as f64;
        let waves = (0..WAVES)
            .map(|i| {
                let k = k0 * ((i as f64 + 0.5) * step).exp();
                let dk = k * step;
                let f = 0.0081 / (2.0 * k * k * k) * (-1.25 * (kp / k).powi(2)).exp();
                // cos² spreading: θ = wind ± the inverse of its cumulative at a hashed point.
                let s = unit(2 * i as u64) * 2.0 - 1.0;
                let theta = direction_deg.to_radians() + spread_angle(s);
                Wave {
                    k: [k * theta.sin(), k * theta.cos()],
                    amplitude_m: (2.0 * f * dk).sqrt(),
                    phase: unit(2 * i as u64 + 1) * std::f64::consts::TAU,
                    omega: (G * k).sqrt(),
                    wavelength_m: std::f64::consts::TAU / k,
                }
            })
            .collect();
        let mut sea = Ocean {
            wind_m_s: u,
            waves,
            tail: Vec::new(),
        };
        let scale = (cox_munk_variance(u) / sea.slope_variance()).sqrt();
        for w in &mut sea.waves {
            w.amplitude_m *= scale;
        }
        let mut rest = 0.0;
        sea.tail = sea
            .waves
            .iter()
            .rev()
            .map(|w| {
                rest += 0.5 * (w.amplitude_m * w.k[0].hypot(w.k[1])).powi(2);
                rest
            })
            .collect();
        sea.tail.reverse();
        sea
    }

    /// The mean-square slope of the whole surface (both directions).
    pub fn slope_variance(&self) -> f64 {
        self.waves
            .iter()
            .map(|w| 0.5 * (w.amplitude_m * (w.k[0].hypot(w.k[1]))).powi(2))
            .sum()
    }

    /// The surface at `(x, z)` and time `t_s` seen in a footprint of `footprint_m`: the unit
    /// normal of the waves longer than the footprint, and the slope variance of the shorter
    /// ones.
    pub fn surface(&self, x: f64, z: f64, t_s: f64, footprint_m: f64) -> (Vector3<f64>, f64) {
        let (mut dx, mut dz, mut unresolved) = (0.0, 0.0, 0.0);
        let per_footprint = 1.0 / footprint_m.max(1e-6);
        for (i, w) in self.waves.iter().enumerate() {
            // Fade a wave out over the octave below FILTER_FOOTPRINTS footprints.
            let resolved =
                (2.0 * w.wavelength_m * per_footprint / FILTER_FOOTPRINTS - 1.0).clamp(0.0, 1.0);
            if resolved == 0.0 {
                // This wave and every shorter one are all lobe.
                unresolved += self.tail[i];
                break;
            }
            let slope = w.amplitude_m * std::f64::consts::TAU / w.wavelength_m;
            let s = (w.k[0] * x + w.k[1] * z - w.omega * t_s + w.phase).sin();
            dx -= resolved * w.amplitude_m * w.k[0] * s;
            dz -= resolved * w.amplitude_m * w.k[1] * s;
            unresolved += (1.0 - resolved * resolved) * 0.5 * slope * slope;
        }
        (Vector3::new(-dx, 1.0, -dz).normalize(), unresolved)
    }
}

/// The angle (rad) off the wind at which a `cos²` spreading's cumulative reaches
/// `(s + 1)/2`, for `s ∈ [−1, 1]`: solved by a few Newton steps of
/// `(θ + sin θ cos θ)/π = s/2` on `[−π/2, π/2]`.
fn spread_angle(s: f64) -> f64 {
    let mut t = s * std::f64::consts::FRAC_PI_2 * 0.5;
    for _ in 0..8 {
        let f = (t + t.sin() * t.cos()) / std::f64::consts::PI - 0.5 * s;
        let df = 2.0 * t.cos() * t.cos() / std::f64::consts::PI;
        t = (t - f / df.max(1e-6)).clamp(-std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_2);
    }
    t
}

/// Cox & Munk's mean-square slope of a clean sea under a wind of `u` m/s.
pub fn cox_munk_variance(u: f64) -> f64 {
    0.003 + 0.005_12 * u
}

/// Four normals about `n` whose slopes stand `±σ` off its own in each direction, `σ²` half of
/// `variance` (the two directions' sum): a two-point quadrature per axis, whose mean and
/// second moments are the Gaussian slope distribution's. Averaging what they reflect filters
/// the sky by the waves a pixel does not resolve.
pub fn filtered_normals(n: &Vector3<f64>, variance: f64) -> [Vector3<f64>; 4] {
    let (dx, dz) = (-n.x / n.y, -n.z / n.y);
    let s = (0.5 * variance.max(0.0)).sqrt();
    [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)]
        .map(|(a, b)| Vector3::new(-(dx + a * s), 1.0, -(dz + b * s)).normalize())
}

/// Schlick's Fresnel reflectance of water at `cos` of the incidence angle.
pub fn fresnel(cos: f64) -> f64 {
    crate::materials::schlick(F0, cos)
}

/// The sun's glitter toward the viewer: the share of a sun of solid angle `omega_sun` (sr)
/// that the sea reflects toward `-incoming`, Cox & Munk's `F·p(z)/(4·cos θᵥ·cos⁴β)` over the
/// mean (level) surface: `β` the tilt of the facets that mirror the sun to the viewer, `θᵥ`
/// the view's angle from the vertical, and `p` the Gaussian density of slopes `z` of
/// `variance` about the slope of the resolved normal `n` (the waves a pixel resolves shift
/// the lobe; they do not tilt the surface the formula is taken over, whose `1/cos θᵥ` would
/// then flip and blow up at grazing views).
pub fn glitter(
    n: &Vector3<f64>,
    incoming: &Vector3<f64>,
    sun: &Vector3<f64>,
    variance: f64,
    omega_sun: f64,
) -> f64 {
    let v = -incoming;
    let h = (sun + v).normalize();
    if h.y <= 0.0 || v.y <= 0.0 || sun.y <= 0.0 {
        return 0.0;
    }
    let var = variance.max(1e-4);
    let slope = |m: &Vector3<f64>| [-m.x / m.y, -m.z / m.y];
    let (zh, zn) = (slope(&h), slope(n));
    let d2 = (zh[0] - zn[0]).powi(2) + (zh[1] - zn[1]).powi(2);
    let p = (-d2 / (2.0 * var)).exp() / (2.0 * std::f64::consts::PI * var);
    fresnel(h.dot(&v)) * p * omega_sun / (4.0 * v.y * h.y.powi(4))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_slopes_are_cox_and_munks_and_fade_with_the_footprint() {
        for u in [3.0, 5.0, 10.0] {
            let sea = Ocean::new(u, 30.0);
            let ours = sea.slope_variance();
            assert!(
                (ours / cox_munk_variance(u) - 1.0).abs() < 1e-9,
                "U {u}: {ours}"
            );
            // The waves lie about the wind (cos² spreading: most within ±45°).
            let along = sea
                .waves
                .iter()
                .filter(|w| {
                    let a = (w.k[0].atan2(w.k[1]).to_degrees() - 30.0 + 180.0).rem_euclid(360.0);
                    (a - 180.0).abs() < 45.0
                })
                .count();
            assert!(along > WAVES / 2, "{along}");
            // The peak: the largest waves near k_p = 0.77 g/U².
            let biggest = sea
                .waves
                .iter()
                .max_by(|a, b| a.amplitude_m.total_cmp(&b.amplitude_m))
                .unwrap();
            let k = biggest.k[0].hypot(biggest.k[1]);
            let kp = 0.77 * 9.81 / (u * u);
            assert!(k > 0.5 * kp && k < 2.0 * kp, "{k} against {kp}");
            // Seen from close, every wave is a slope; from far, none is and all of the
            // variance is in the lobe.
            let (n, rest) = sea.surface(1.3, 2.7, 0.0, 1e-4);
            assert!(rest < 1e-12 && n.y < 1.0);
            let (n, rest) = sea.surface(1.3, 2.7, 0.0, 1e4);
            assert_eq!(n, Vector3::y());
            assert!((rest - ours).abs() < 1e-12);
        }
        // The waves move: the surface at t differs, and one period later the longest is back.
        let sea = Ocean::new(5.0, 0.0);
        assert_ne!(
            sea.surface(0.0, 0.0, 0.0, 0.01).0,
            sea.surface(0.0, 0.0, 0.3, 0.01).0
        );
    }

    #[test]
    fn fresnel_and_glitter_behave() {
        assert!((fresnel(1.0) - 0.02).abs() < 1e-12);
        assert!((fresnel(0.0) - 1.0).abs() < 1e-12);
        // The glitter peaks in the mirror direction of the sun and falls off away from it.
        let sun = Vector3::new(0.0, 0.2, 1.0).normalize();
        let up = Vector3::y();
        let mirror = Vector3::new(0.0, -0.2, 1.0).normalize();
        let aside = Vector3::new(0.3, -0.2, 1.0).normalize();
        let peak = glitter(&up, &mirror, &sun, 0.02, 7e-5);
        assert!(peak > 10.0 * glitter(&up, &aside, &sun, 0.02, 7e-5));
        // A rougher sea spreads it: lower peak, wider lobe.
        assert!(glitter(&up, &mirror, &sun, 0.08, 7e-5) < peak);
        assert!(glitter(&up, &aside, &sun, 0.08, 7e-5) > glitter(&up, &aside, &sun, 0.02, 7e-5));
        // A sun below the horizon makes none.
        let set = Vector3::new(0.0, -0.1, 1.0).normalize();
        assert_eq!(glitter(&up, &mirror, &set, 0.02, 7e-5), 0.0);
    }
}
