//! Procedural ground materials: asphalt (fine aggregate and worn patches), desert sand (wind
//! ripples and grain) and grass (blades, and clumps gone dry), their colours varied by value noise that fades to its mean
//! where a pixel's footprint is wider than the noise's cells (so the far road does not
//! alias), and asphalt's sheen: a GGX highlight of the sun at grazing angles.
//!
//! The noise hashes integer lattice points with 32-bit integer arithmetic, which the GPU's
//! `straight.wgsl` repeats exactly.
//!
//! # References
//! - B. Walter et al., "Microfacet models for refraction through rough surfaces", EGSR 2007
//!   (the GGX distribution).

use nalgebra::Vector3;

/// Asphalt's base colour (linear).
pub const ASPHALT: [f32; 3] = [0.045, 0.045, 0.05];
/// Road paint.
pub const PAINT: [f32; 3] = [0.75, 0.72, 0.6];
/// Desert sand.
pub const SAND: [f32; 3] = [0.55, 0.42, 0.28];
/// Green grass, and the dry grass its clumps fade toward.
pub const GRASS: [f32; 3] = [0.07, 0.13, 0.035];
pub const DRY_GRASS: [f32; 3] = [0.2, 0.17, 0.08];
/// How far the clumps go toward dry grass, at most.
pub const DRY_SHARE: f32 = 0.3;
/// Half the road's width: a 7 m carriageway, m.
pub const ROAD_HALF_WIDTH_M: f64 = 3.5;
/// Cell sizes of the grass's blades and clumps, m.
pub const BLADE_M: f64 = 0.015;
pub const CLUMP_M: f64 = 1.6;
/// Cell sizes of the asphalt's aggregate and wear, and of the sand's grain, m.
pub const AGGREGATE_M: f64 = 0.02;
pub const WEAR_M: f64 = 0.8;
pub const GRAIN_M: f64 = 0.006;
/// Wavelength of the sand's ripples, m.
pub const RIPPLE_M: f64 = 0.12;
/// GGX roughness (α) and normal-incidence reflectance of asphalt.
pub const ASPHALT_ALPHA: f64 = 0.35;
pub const ASPHALT_F0: f64 = 0.04;

/// A hash of a lattice point to `[0, 1)` (32-bit: the GPU's too).
pub fn lattice_hash(i: i32, j: i32, seed: u32) -> f32 {
    let mut h = (i as u32).wrapping_mul(0x8da6_b343)
        ^ (j as u32).wrapping_mul(0xd816_3841)
        ^ seed.wrapping_mul(0xcb1a_b31f);
    h ^= h >> 16;
    h = h.wrapping_mul(0x7feb_352d);
    h ^= h >> 15;
    h = h.wrapping_mul(0x846c_a68b);
    h ^= h >> 16;
    (h >> 8) as f32 / (1u32 << 24) as f32
}

/// How much of a pattern of `cell` metres a pixel's `footprint` resolves: all of it up to
/// the cell, fading to none at twice it.
pub fn detail(cell: f64, footprint: f64) -> f64 {
    (2.0 - footprint / cell).clamp(0.0, 1.0)
}

/// Schlick's weight of the grazing reflectance, `(1 − cos)⁵`.
pub fn schlick_weight(cos: f64) -> f64 {
    (1.0 - cos.clamp(0.0, 1.0)).powi(5)
}

/// Schlick's Fresnel reflectance of a surface reflecting `f0` at normal incidence, at `cos`
/// of the incidence angle.
pub fn schlick(f0: f64, cos: f64) -> f64 {
    f0 + (1.0 - f0) * schlick_weight(cos)
}

/// Value noise in `[0, 1]` at `(x, z)` for cells of `cell` metres, faded to its mean ½ as the
/// footprint grows past the cell (fully at twice it).
pub fn value_noise(x: f64, z: f64, cell: f64, footprint: f64, seed: u32) -> f32 {
    let detail = detail(cell, footprint) as f32;
    if detail == 0.0 {
        return 0.5;
    }
    let (u, v) = (x / cell, z / cell);
    let (i, j) = (u.floor(), v.floor());
    let smooth = |t: f64| (t * t * (3.0 - 2.0 * t)) as f32;
    let (fx, fz) = (smooth(u - i), smooth(v - j));
    let (i, j) = (i as i32, j as i32);
    let h = |di: i32, dj: i32| lattice_hash(i.wrapping_add(di), j.wrapping_add(dj), seed);
    let top = h(0, 0) + (h(1, 0) - h(0, 0)) * fx;
    let bottom = h(0, 1) + (h(1, 1) - h(0, 1)) * fx;
    0.5 + (top + (bottom - top) * fz - 0.5) * detail
}

/// A ground pattern that covers the whole plane.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pattern {
    Asphalt,
    Sand,
    Grass,
}

impl Pattern {
    /// The albedo at `(x, z)` for a pixel footprint of `footprint` metres.
    pub fn albedo(self, x: f64, z: f64, footprint: f64) -> [f32; 3] {
        match self {
            Pattern::Asphalt => asphalt_albedo(x, z, footprint),
            Pattern::Sand => sand_albedo(x, z, footprint),
            Pattern::Grass => grass_albedo(x, z, footprint),
        }
    }

    /// The pattern's mean albedo (its noise averages ½).
    pub fn mean(self) -> [f32; 3] {
        match self {
            Pattern::Asphalt => ASPHALT,
            Pattern::Sand => SAND,
            Pattern::Grass => {
                let dry = 0.5 * DRY_SHARE;
                [0, 1, 2].map(|k| GRASS[k] * (1.0 - dry) + DRY_GRASS[k] * dry)
            }
        }
    }
}

/// Asphalt: aggregate stones and worn patches.
pub fn asphalt_albedo(x: f64, z: f64, footprint: f64) -> [f32; 3] {
    let stones = 0.7 + 0.6 * value_noise(x, z, AGGREGATE_M, footprint, 1);
    let wear = 0.85 + 0.3 * value_noise(x, z, WEAR_M, footprint, 2);
    ASPHALT.map(|c| c * stones * wear)
}

/// Sand: ripples across the wind (along x), their crests wandering with the noise, and grain.
pub fn sand_albedo(x: f64, z: f64, footprint: f64) -> [f32; 3] {
    let wander = 3.0 * value_noise(x, z, 0.5, footprint, 3) as f64;
    let ripple = (std::f64::consts::TAU * z / RIPPLE_M + wander).sin();
    let fade = detail(RIPPLE_M, footprint);
    let ripples = 1.0 + (0.08 * ripple * fade) as f32;
    let grain = 0.85 + 0.3 * value_noise(x, z, GRAIN_M, footprint, 4);
    SAND.map(|c| c * ripples * grain)
}

/// Grass: blades of varied brightness, and clumps a metre or two across gone part dry.
pub fn grass_albedo(x: f64, z: f64, footprint: f64) -> [f32; 3] {
    let dry = DRY_SHARE * value_noise(x, z, CLUMP_M, footprint, 5);
    let blades = 0.6 + 0.8 * value_noise(x, z, BLADE_M, footprint, 6);
    [0, 1, 2].map(|k| (GRASS[k] * (1.0 - dry) + DRY_GRASS[k] * dry) * blades)
}

/// The road's albedo at `(x, z)`: a 7 m carriageway of asphalt with a dashed centre line,
/// sand beyond.
pub fn road_albedo(x: f64, z: f64, footprint: f64) -> [f32; 3] {
    let ax = x.abs();
    if ax < 0.08 && z.rem_euclid(12.0) < 4.0 {
        PAINT
    } else if ax < ROAD_HALF_WIDTH_M {
        asphalt_albedo(x, z, footprint)
    } else {
        sand_albedo(x, z, footprint)
    }
}

/// GGX's normal distribution for roughness `alpha` at `cos` of the half vector's angle to
/// the normal.
pub fn ggx(cos: f64, alpha: f64) -> f64 {
    let a2 = alpha * alpha;
    let d = cos * cos * (a2 - 1.0) + 1.0;
    a2 / (std::f64::consts::PI * d * d)
}

/// Asphalt's sheen toward `-incoming` from a sun in `sun` of solid angle `omega` (sr): the
/// share of the sun's radiance a level GGX surface reflects, `F·D·Ω / (4·cos θᵥ)` (with
/// `G ≈ 1`).
pub fn sheen(incoming: &Vector3<f64>, sun: &Vector3<f64>, omega: f64) -> f64 {
    let v = -incoming;
    if v.y <= 0.0 || sun.y <= 0.0 {
        return 0.0;
    }
    let h = (sun + v).normalize();
    let f = schlick(ASPHALT_F0, h.dot(&v));
    f * ggx(h.y, ASPHALT_ALPHA) * omega / (4.0 * v.y.max(0.02))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_is_in_range_smooth_and_fades_with_the_footprint() {
        let mut sum = 0.0;
        for k in 0..2000 {
            let (x, z) = (k as f64 * 0.0137, k as f64 * 0.0291 - 7.0);
            let n = value_noise(x, z, 0.02, 0.0, 1);
            assert!((0.0..=1.0).contains(&n));
            sum += n;
        }
        assert!((sum / 2000.0 - 0.5).abs() < 0.05, "mean {}", sum / 2000.0);
        // Continuous across a cell edge.
        let (a, b) = (
            value_noise(0.04 - 1e-9, 0.3, 0.02, 0.0, 1),
            value_noise(0.04 + 1e-9, 0.3, 0.02, 0.0, 1),
        );
        assert!((a - b).abs() < 1e-5);
        // A footprint twice the cell or more: the mean.
        assert_eq!(value_noise(1.234, 5.678, 0.02, 0.05, 1), 0.5);
        // Seeds differ.
        assert_ne!(lattice_hash(3, 4, 1), lattice_hash(3, 4, 2));
    }

    #[test]
    fn each_pattern_averages_its_mean_near_and_is_its_mean_far() {
        for p in [Pattern::Asphalt, Pattern::Sand, Pattern::Grass] {
            let mean = p.mean();
            let far = p.albedo(3.7, -11.2, 100.0);
            assert!((0..3).all(|k| (far[k] - mean[k]).abs() < 1e-6), "{p:?}");
            // Near, over 40 000 points of a 40 m square: the pattern varies and averages
            // its mean.
            let n = 200;
            let mut sum = [0.0f64; 3];
            let mut values = std::collections::BTreeSet::new();
            for i in 0..n {
                for j in 0..n {
                    let a = p.albedo(0.2011 * i as f64, 0.1987 * j as f64, 1e-4);
                    (0..3).for_each(|k| sum[k] += a[k] as f64 / (n * n) as f64);
                    values.insert(a[1].to_bits());
                }
            }
            assert!(values.len() > 1000, "{p:?} varies");
            for k in 0..3 {
                let rel = (sum[k] / mean[k] as f64 - 1.0).abs();
                assert!(
                    rel < 0.03,
                    "{p:?} channel {k}: mean {} vs {}",
                    sum[k],
                    mean[k]
                );
            }
        }
    }

    #[test]
    fn the_road_is_asphalt_paint_and_sand_and_its_sheen_faces_the_sun() {
        let far = 10.0;
        let close = |a: [f32; 3], b: [f32; 3]| (0..3).all(|k| (a[k] - b[k]).abs() < 1e-6);
        assert_eq!(road_albedo(0.0, 1.0, far), PAINT);
        // Seen from far, the noise's mean: the base colours.
        assert!(close(road_albedo(2.0, 1.0, far), ASPHALT));
        assert!(close(road_albedo(6.0, 1.0, far), SAND));
        // Near, the asphalt varies.
        let near: Vec<[f32; 3]> = (0..50)
            .map(|k| road_albedo(1.0 + 0.013 * k as f64, 2.0, 1e-3))
            .collect();
        assert!(near.windows(2).any(|w| w[0] != w[1]));
        // The sheen peaks toward the sun's mirror direction and is gone away from it.
        let sun = Vector3::new(0.0, 0.1, 1.0).normalize();
        let mirror = Vector3::new(0.0, -0.1, 1.0).normalize();
        let behind = Vector3::new(0.0, -0.1, -1.0).normalize();
        assert!(sheen(&mirror, &sun, 7e-5) > 50.0 * sheen(&behind, &sun, 7e-5));
        // GGX integrates to 1 over the hemisphere (∫ D cos dω).
        let n = 2000;
        let mut integral = 0.0;
        for k in 0..n {
            let t = (k as f64 + 0.5) / n as f64 * std::f64::consts::FRAC_PI_2;
            integral += ggx(t.cos(), 0.35)
                * t.cos()
                * t.sin()
                * std::f64::consts::TAU
                * std::f64::consts::FRAC_PI_2
                / n as f64;
        }
        assert!((integral - 1.0).abs() < 1e-3, "{integral}");
    }
}
