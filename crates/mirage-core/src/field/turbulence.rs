//! Heat shimmer: a smooth, zero-mean 3D random field added to `n`, carried by the wind
//! (Taylor's frozen turbulence) and fading with height above the ground.
//!
//! `Δn(x, t) = strength · e^(−h/height_m) · N((x − wind·t) / scale_m)`, where `N` is gradient
//! noise (Perlin's improved noise, quintic fade, with its analytic gradient) summed over
//! [`OCTAVES`] octaves whose amplitudes halve with the eddy size, scaled to unit
//! root-mean-square so that `strength` is the rms of Δn at the ground. That spectrum is
//! steeper than Kolmogorov's (`ℓ^(1/3)`), whose gradient the smallest eddies would dominate:
//! here every octave bends light alike, and the largest eddies keep the shimmer coherent
//! from frame to frame while the wind carries the smallest past.
//!
//! It is not solved for: the solver works on the mean field ([`super::IndexField::mean`]), and
//! the renderer bends each mean path to first order ([`Turbulence::bend`]) rather
//! than tracing every pixel through it. Tracing the full field (the tracer accepts it) is the
//! check of that approximation.
//!
//! # References
//! - K. Perlin, "Improving noise", SIGGRAPH 2002.
//! - I. Quilez, "Gradient noise derivatives" (2017), for the analytic gradient.

use crate::earth::Earth;
use nalgebra::Vector3;

/// Octaves of the noise.
pub const OCTAVES: usize = 3;
/// The root-mean-square of the octave sum before scaling (measured over 4·10⁵ points of
/// seeds 0–3; the unit test checks it on other seeds and points to 5 %).
pub const NOISE_RMS: f64 = 0.311;
/// Heights above which the fading term is treated as zero, in `height_m`: `e^−8 ≈ 3·10⁻⁴`.
pub const CEILING_HEIGHTS: f64 = 8.0;

/// The shimmer of `[atmosphere.turbulence]`, and the time it is seen at.
#[derive(Clone, Debug, PartialEq)]
pub struct Turbulence {
    /// Root-mean-square Δn at the ground.
    pub strength: f64,
    /// Correlation length of the largest eddies, m.
    pub scale_m: f64,
    /// Wind carrying the field, m/s.
    pub wind_m_s: [f64; 3],
    /// e-folding height of the strength above the ground, m.
    pub height_m: f64,
    pub seed: u64,
    /// The time the field is evaluated at, s (a frame's `frame / fps`).
    pub time_s: f64,
    perm: Vec<u8>,
}

/// SplitMix64: the seed's stream for the permutation.
fn splitmix(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Perlin's twelve edge gradients (and four of them again, for sixteen).
const GRADIENTS: [[f64; 3]; 16] = [
    [1.0, 1.0, 0.0],
    [-1.0, 1.0, 0.0],
    [1.0, -1.0, 0.0],
    [-1.0, -1.0, 0.0],
    [1.0, 0.0, 1.0],
    [-1.0, 0.0, 1.0],
    [1.0, 0.0, -1.0],
    [-1.0, 0.0, -1.0],
    [0.0, 1.0, 1.0],
    [0.0, -1.0, 1.0],
    [0.0, 1.0, -1.0],
    [0.0, -1.0, -1.0],
    [1.0, 1.0, 0.0],
    [0.0, -1.0, 1.0],
    [-1.0, 1.0, 0.0],
    [0.0, -1.0, -1.0],
];

impl Turbulence {
    pub fn new(
        strength: f64,
        scale_m: f64,
        wind_m_s: [f64; 3],
        height_m: f64,
        seed: u64,
    ) -> Turbulence {
        let mut perm: Vec<u8> = (0..=255).collect();
        let mut state = seed;
        for i in (1..256).rev() {
            let j = (splitmix(&mut state) % (i as u64 + 1)) as usize;
            perm.swap(i, j);
        }
        Turbulence {
            strength,
            scale_m,
            wind_m_s,
            height_m,
            seed,
            time_s: 0.0,
            perm,
        }
    }

    fn hash(&self, i: i64, j: i64, k: i64) -> usize {
        let p = |v: i64| self.perm[(v & 255) as usize] as i64;
        (p(p(p(i) + j) + k) & 15) as usize
    }

    /// One octave of gradient noise at `p` (lattice units) and its gradient.
    fn noise(&self, p: &Vector3<f64>) -> (f64, Vector3<f64>) {
        let cell = p.map(f64::floor);
        let f = p - cell;
        let fade = |t: f64| t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
        let dfade = |t: f64| 30.0 * t * t * (t - 1.0) * (t - 1.0);
        let (u, du) = (f.map(fade), f.map(dfade));
        let (i, j, k) = (cell.x as i64, cell.y as i64, cell.z as i64);
        let corner = |dx: i64, dy: i64, dz: i64| {
            let g = Vector3::from(GRADIENTS[self.hash(i + dx, j + dy, k + dz)]);
            let v = g.dot(&(f - Vector3::new(dx as f64, dy as f64, dz as f64)));
            (v, g)
        };
        let (a, b, c, d) = (
            corner(0, 0, 0),
            corner(1, 0, 0),
            corner(0, 1, 0),
            corner(1, 1, 0),
        );
        let (e, ff, g, h) = (
            corner(0, 0, 1),
            corner(1, 0, 1),
            corner(0, 1, 1),
            corner(1, 1, 1),
        );
        let k1 = b.0 - a.0;
        let k2 = c.0 - a.0;
        let k3 = e.0 - a.0;
        let k4 = a.0 - b.0 - c.0 + d.0;
        let k5 = a.0 - c.0 - e.0 + g.0;
        let k6 = a.0 - b.0 - e.0 + ff.0;
        let k7 = -a.0 + b.0 + c.0 - d.0 + e.0 - ff.0 - g.0 + h.0;
        let value = a.0
            + k1 * u.x
            + k2 * u.y
            + k3 * u.z
            + k4 * u.x * u.y
            + k5 * u.y * u.z
            + k6 * u.z * u.x
            + k7 * u.x * u.y * u.z;
        let grad = a.1
            + (b.1 - a.1) * u.x
            + (c.1 - a.1) * u.y
            + (e.1 - a.1) * u.z
            + (a.1 - b.1 - c.1 + d.1) * (u.x * u.y)
            + (a.1 - c.1 - e.1 + g.1) * (u.y * u.z)
            + (a.1 - b.1 - e.1 + ff.1) * (u.z * u.x)
            + (-a.1 + b.1 + c.1 - d.1 + e.1 - ff.1 - g.1 + h.1) * (u.x * u.y * u.z)
            + Vector3::new(
                du.x * (k1 + k4 * u.y + k6 * u.z + k7 * u.y * u.z),
                du.y * (k2 + k5 * u.z + k4 * u.x + k7 * u.z * u.x),
                du.z * (k3 + k6 * u.x + k5 * u.y + k7 * u.x * u.y),
            );
        (value, grad)
    }

    /// The octave sum at `q` (lattice units of the largest octave) and its gradient there.
    fn octaves(&self, q: &Vector3<f64>) -> (f64, Vector3<f64>) {
        let (mut v, mut g) = (0.0, Vector3::zeros());
        for o in 0..OCTAVES {
            let freq = (1u32 << o) as f64;
            let amp = (-(o as f64)).exp2();
            // Each octave's lattice shifted, so that their zeros do not line up (nor the
            // first's with the ground plane).
            let shift =
                Vector3::new(0.53, 0.37, 0.21) + Vector3::new(17.13, 31.71, 5.37) * o as f64;
            let (n, dn) = self.noise(&(q * freq + shift));
            v += amp * n;
            g += dn * (amp * freq);
        }
        (v, g)
    }

    /// The integral scale of the smallest octave's gradient along a line, m: about a quarter
    /// of its lattice spacing (`scale_m / 2^(OCTAVES−1)`), where the gradient noise's
    /// correlation falls off.
    pub fn integral_scale_m(&self) -> f64 {
        0.25 * self.scale_m / (1u32 << (OCTAVES - 1)) as f64
    }

    /// `Δn` and `∇Δn` at `x` over `earth`, at [`Turbulence::time_s`].
    pub fn delta_n(&self, earth: &Earth, x: &Vector3<f64>) -> (f64, Vector3<f64>) {
        let h = earth.altitude(x).max(0.0);
        if h > CEILING_HEIGHTS * self.height_m || self.strength == 0.0 {
            return (0.0, Vector3::zeros());
        }
        let moved = x - Vector3::from(self.wind_m_s) * self.time_s;
        let (v, g) = self.octaves(&(moved / self.scale_m));
        let k = self.strength / NOISE_RMS * (-h / self.height_m).exp();
        let up = earth.up(x);
        (k * v, g * (k / self.scale_m) - up * (k * v / self.height_m))
    }

    /// The first-order bending of a mean light path (the polyline `points` from the camera)
    /// by this field: with `θ(s) = ∫₀ˢ ∇⊥Δn ds'` (the gradient across the path, `n ≈ 1`),
    /// a point at arc length `s` moves by `D(s) = ∫₀ˢ θ ds'`. The integrals take `samples`
    /// steps over the stretch of the path below the field's ceiling (at most `reach_m`
    /// long); beyond it the path runs on straight (`θ` constant). Steps shorter than the
    /// smallest eddy's integral scale `ℓ` ([`Turbulence::integral_scale_m`]) integrate the
    /// field; longer ones sample it, each weighted `√(2ℓ/h)` so that `θ` keeps the variance
    /// of the integral it stands for (`σ²·2ℓ·L` over a length `L`) and still varies smoothly
    /// with time and from ray to ray, though not as the exact integral does.
    pub fn bend(
        &self,
        earth: &Earth,
        points: &[Vector3<f64>],
        samples: usize,
        reach_m: f64,
    ) -> Bend {
        let arcs = arc_lengths(points);
        let total = arcs.last().copied().unwrap_or(0.0);
        let ceiling = CEILING_HEIGHTS * self.height_m;
        // The stretch to integrate: up to the end of the last chord that starts under the
        // ceiling.
        let last_low = points
            .iter()
            .rposition(|p| earth.altitude(p) <= ceiling)
            .map_or(0.0, |k| arcs[(k + 1).min(points.len() - 1)]);
        let span = last_low.min(reach_m).min(total);
        let mut bend = Bend {
            step_m: 0.0,
            d: vec![[0.0; 3]],
            theta_end: [0.0; 3],
            max_angle: 0.0,
        };
        if span <= 0.0 || samples == 0 || self.strength == 0.0 {
            return bend;
        }
        let step = span / samples as f64;
        let weight = (2.0 * self.integral_scale_m() / step).sqrt().min(1.0);
        let (mut theta, mut d) = (Vector3::zeros(), Vector3::zeros());
        let mut seg = 0;
        for k in 0..samples {
            // The path's point and tangent at the step's middle.
            let s = (k as f64 + 0.5) * step;
            while seg + 2 < arcs.len() && arcs[seg + 1] < s {
                seg += 1;
            }
            let len = (arcs[seg + 1] - arcs[seg]).max(1e-12);
            let t = ((s - arcs[seg]) / len).clamp(0.0, 1.0);
            let tangent = (points[seg + 1] - points[seg]) / len;
            let x = points[seg] + (points[seg + 1] - points[seg]) * t;
            let (_, g) = self.delta_n(earth, &x);
            let next = theta + (g - tangent * g.dot(&tangent)) * (step * weight);
            d += (theta + next) * (0.5 * step);
            theta = next;
            bend.d.push(f32s(&d));
            bend.max_angle = bend.max_angle.max(d.norm() / ((k + 1) as f64 * step));
        }
        bend.step_m = step;
        bend.theta_end = f32s(&theta);
        bend.max_angle = bend.max_angle.max(theta.norm());
        bend
    }
}

/// The cumulative arc length at each point of a polyline.
pub fn arc_lengths(points: &[Vector3<f64>]) -> Vec<f64> {
    std::iter::once(0.0)
        .chain(points.windows(2).scan(0.0, |s, w| {
            *s += (w[1] - w[0]).norm();
            Some(*s)
        }))
        .collect()
}

fn f32s(v: &Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

/// The displacement `D(s)` of one path by a shimmer ([`Turbulence::bend`]), tabulated at
/// equal steps of arc length (in `f32`: a frame keeps thousands).
#[derive(Clone, Debug, PartialEq)]
pub struct Bend {
    step_m: f64,
    /// `D` at `0, step, 2·step, …`.
    d: Vec<[f32; 3]>,
    /// `θ` at the end of the table, carrying `D` on linearly beyond it.
    theta_end: [f32; 3],
    /// The largest angle the displacement subtends from the path's start, `|D(s)|/s` or
    /// `|θ|`, radians: what the camera can see of it.
    max_angle: f64,
}

impl Bend {
    /// `D(s)`: linear between the table's entries, straight on beyond its end.
    pub fn at(&self, s: f64) -> Vector3<f64> {
        let v = |a: &[f32; 3]| Vector3::new(a[0] as f64, a[1] as f64, a[2] as f64);
        let last = self.d.len() - 1;
        if last == 0 {
            return Vector3::zeros();
        }
        let u = s / self.step_m;
        if u >= last as f64 {
            return v(&self.d[last]) + v(&self.theta_end) * (s - last as f64 * self.step_m);
        }
        // Truncation is the floor here (u ≥ 0), without a call into libm.
        let k = u.max(0.0) as usize;
        let w = u.max(0.0) - k as f64;
        v(&self.d[k]) * (1.0 - w) + v(&self.d[k + 1]) * w
    }

    /// The largest angle, radians, by which the bend moves any point of the path as seen from
    /// its start: under a small part of a pixel, the bend cannot show.
    pub fn max_angle(&self) -> f64 {
        self.max_angle
    }

    /// How far along the path the table reaches, m.
    pub fn span_m(&self) -> f64 {
        self.step_m * (self.d.len() - 1) as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_gradient_is_the_noises_and_the_rms_is_the_strength() {
        let t = Turbulence::new(2e-6, 0.7, [1.0, 0.0, 0.5], 1.5, 7);
        let earth = Earth::Flat;
        for k in 0..40 {
            let x = Vector3::new(0.37 * k as f64, 0.1 + 0.05 * k as f64, 1.3 * k as f64 - 9.0);
            let (_, g) = t.delta_n(&earth, &x);
            let h = 1e-6;
            for axis in 0..3 {
                let mut e = Vector3::zeros();
                e[axis] = h;
                let fd =
                    (t.delta_n(&earth, &(x + e)).0 - t.delta_n(&earth, &(x - e)).0) / (2.0 * h);
                assert!(
                    (fd - g[axis]).abs() < 1e-4 * g.norm().max(1e-9) + 1e-13,
                    "{axis}: {fd} against {}",
                    g[axis]
                );
            }
        }
        // The octave sum's rms over many points and seeds (with a fade too slow to matter,
        // so Δn has the full strength throughout).
        let mut sum2 = 0.0;
        let count = 400_000;
        for seed in 10..14 {
            let t = Turbulence::new(1.0, 1.0, [0.0; 3], 1e12, seed);
            for i in 0..count / 4 {
                let f = i as f64;
                let x = Vector3::new(
                    f * 0.381_966 % 71.0,
                    f * 0.236_068 % 17.0,
                    f * 0.645_751 % 83.0,
                );
                sum2 += t.delta_n(&earth, &x).0.powi(2);
            }
        }
        let rms = (sum2 / count as f64).sqrt();
        assert!((rms - 1.0).abs() < 0.05, "rms {rms}");
    }

    #[test]
    fn the_field_moves_with_the_wind_and_fades_with_height() {
        let mut t = Turbulence::new(1e-6, 1.0, [2.0, 0.0, 0.0], 2.0, 3);
        let earth = Earth::Flat;
        let x = Vector3::new(1.3, 0.0, 4.2);
        let before = t.delta_n(&earth, &x).0;
        t.time_s = 1.5;
        // After 1.5 s at 2 m/s the same air is 3 m downwind.
        let moved = t.delta_n(&earth, &(x + Vector3::new(3.0, 0.0, 0.0))).0;
        assert!((moved - before).abs() < 1e-12 * before.abs());
        assert_ne!(t.delta_n(&earth, &x).0, before);
        // Above the ceiling, nothing.
        let high = Vector3::new(0.0, CEILING_HEIGHTS * 2.0 + 0.1, 0.0);
        assert_eq!(t.delta_n(&earth, &high), (0.0, Vector3::zeros()));
        // Another seed, another field.
        let other = Turbulence::new(1e-6, 1.0, [2.0, 0.0, 0.0], 2.0, 4);
        assert_ne!(
            other.delta_n(&earth, &x).0,
            Turbulence::new(1e-6, 1.0, [2.0, 0.0, 0.0], 2.0, 3)
                .delta_n(&earth, &x)
                .0
        );
    }
}
