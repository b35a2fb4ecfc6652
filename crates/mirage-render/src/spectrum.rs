//! Light by wavelength, and its colour: the bands the sky is computed in, the sun's
//! extraterrestrial spectrum, the CIE 1931 colour-matching functions and the conversion of a
//! spectral radiance to the renderer's RGB.
//!
//! # Units
//! The renderer's colours are **linear Rec.709 (sRGB primaries, D65 white) with `Y` in
//! cd/m²** for radiances (nits) and lux for irradiances: `Y = 683 lm/W · ∫ L(λ) ȳ(λ) dλ`.
//! A white surface of albedo 1 under an illuminance of `E` lux shows `E/π` nits.
//!
//! The atmosphere is computed in [`BANDS`] bands of [`BAND_NM`] from [`FIRST_NM`]; a band's
//! weights in [`to_rgb`] integrate the colour-matching functions times the sun's spectrum
//! across the band (at 1 nm), divided by the sun at the band's centre, so that the
//! unattenuated sun comes out exactly as its whole spectrum would, and attenuation and
//! scattering change the colour band by band.
//!
//! # References
//! - ASTM G-173-03, extraterrestrial spectrum (as binned to 10 nm by E. Bruneton,
//!   "precomputed_atmospheric_scattering", 2017).
//! - C. Wyman, P.-P. Sloan, P. Shirley, "Simple analytic approximations to the CIE XYZ color
//!   matching functions", JCGT 2(2), 2013 (the multi-lobe fit).
//! - IEC 61966-2-1 (sRGB): the XYZ → linear Rec.709 matrix.

/// Number of spectral bands.
pub const BANDS: usize = 12;
/// The first band's lower edge, nm.
pub const FIRST_NM: f64 = 380.0;
/// Width of a band, nm.
pub const BAND_NM: f64 = 30.0;
/// The maximum luminous efficacy of radiation, lm/W.
pub const LUMINOUS_EFFICACY: f64 = 683.0;

/// A quantity per band.
pub type Spectrum = [f64; BANDS];

/// The centre of band `i`, nm.
pub fn band_centre_nm(i: usize) -> f64 {
    FIRST_NM + (i as f64 + 0.5) * BAND_NM
}

/// The extraterrestrial solar spectral irradiance, W/(m²·nm), at 10 nm from 360 nm
/// (ASTM G-173 ETR, each value the mean over its 10 nm bin).
const SOLAR_W_M2_NM: [f64; 48] = [
    1.11776, 1.14259, 1.01249, 1.14716, 1.72765, 1.73054, 1.6887, 1.61253, 1.91198, 2.03474,
    2.02042, 2.02212, 1.93377, 1.95809, 1.91686, 1.8298, 1.8685, 1.8931, 1.85149, 1.8504, 1.8341,
    1.8345, 1.8147, 1.78158, 1.7533, 1.6965, 1.68194, 1.64654, 1.6048, 1.52143, 1.55622, 1.5113,
    1.474, 1.4482, 1.41018, 1.36775, 1.34188, 1.31429, 1.28303, 1.26758, 1.2367, 1.2082, 1.18737,
    1.14683, 1.12362, 1.1058, 1.07124, 1.04992,
];

/// The ozone absorption cross-section, m², at 10 nm from 360 nm (Serdyuchenko et al. 2014
/// at 233 K, binned as [`SOLAR_W_M2_NM`]).
const OZONE_M2: [f64; 48] = [
    1.18e-27, 2.182e-28, 2.818e-28, 6.636e-28, 1.527e-27, 2.763e-27, 5.52e-27, 8.451e-27,
    1.582e-26, 2.316e-26, 3.669e-26, 4.924e-26, 7.752e-26, 9.016e-26, 1.48e-25, 1.602e-25,
    2.139e-25, 2.755e-25, 3.091e-25, 3.5e-25, 4.266e-25, 4.672e-25, 4.398e-25, 4.701e-25,
    5.019e-25, 4.305e-25, 3.74e-25, 3.215e-25, 2.662e-25, 2.238e-25, 1.852e-25, 1.473e-25,
    1.209e-25, 9.423e-26, 7.455e-26, 6.566e-26, 5.105e-26, 4.15e-26, 4.228e-26, 3.237e-26,
    2.451e-26, 2.801e-26, 2.534e-26, 1.624e-26, 1.465e-26, 2.078e-26, 1.383e-26, 7.105e-27,
];

/// A 10 nm table from 360 nm, linear between its points.
fn table(values: &[f64; 48], nm: f64) -> f64 {
    let x = ((nm - 360.0) / 10.0).clamp(0.0, 47.0);
    let i = (x.floor() as usize).min(46);
    let f = x - i as f64;
    values[i] * (1.0 - f) + values[i + 1] * f
}

/// The sun's extraterrestrial spectral irradiance at `nm`, W/(m²·nm).
pub fn solar_irradiance(nm: f64) -> f64 {
    table(&SOLAR_W_M2_NM, nm)
}

/// Ozone's absorption cross-section at `nm`, m².
pub fn ozone_cross_section(nm: f64) -> f64 {
    table(&OZONE_M2, nm)
}

/// The CIE 1931 2° colour-matching functions `(x̄, ȳ, z̄)` at `nm` (Wyman et al.'s
/// multi-lobe Gaussian fit).
pub fn cmf(nm: f64) -> [f64; 3] {
    let g = |mu: f64, s1: f64, s2: f64| {
        let t = (nm - mu) / if nm < mu { s1 } else { s2 };
        (-0.5 * t * t).exp()
    };
    [
        1.056 * g(599.8, 37.9, 31.0) + 0.362 * g(442.0, 16.0, 26.7) - 0.065 * g(501.1, 20.4, 26.2),
        0.821 * g(568.8, 46.9, 40.5) + 0.286 * g(530.9, 16.3, 31.1),
        1.217 * g(437.0, 11.8, 36.0) + 0.681 * g(459.0, 26.0, 13.8),
    ]
}

/// CIE XYZ to linear Rec.709 (IEC 61966-2-1).
pub const XYZ_TO_REC709: [[f64; 3]; 3] = [
    [3.2406, -1.5372, -0.4986],
    [-0.9689, 1.8758, 0.0415],
    [0.0557, -0.2040, 1.0570],
];

/// Linear Rec.709 luminance weights (the `Y` row of the inverse of [`XYZ_TO_REC709`]).
pub const LUMINANCE: [f64; 3] = [0.2126, 0.7152, 0.0722];

/// The luminance of a linear Rec.709 colour.
pub fn luminance(c: [f32; 3]) -> f64 {
    (0..3).map(|k| LUMINANCE[k] * c[k] as f64).sum()
}

/// Each band's weights from a spectral quantity at its centre (per nm) to linear Rec.709
/// (see the module's notes): `rgb[c] = Σᵢ w[i][c]·s[i]`.
pub fn band_weights() -> [[f64; 3]; BANDS] {
    std::array::from_fn(|i| {
        let mut xyz = [0.0; 3];
        let lo = FIRST_NM + i as f64 * BAND_NM;
        for k in 0..BAND_NM as usize {
            let nm = lo + k as f64 + 0.5;
            let w = cmf(nm);
            let sun = solar_irradiance(nm);
            (0..3).for_each(|c| xyz[c] += w[c] * sun);
        }
        let centre = solar_irradiance(band_centre_nm(i));
        std::array::from_fn(|c| {
            LUMINOUS_EFFICACY * (0..3).map(|k| XYZ_TO_REC709[c][k] * xyz[k]).sum::<f64>() / centre
        })
    })
}

/// A spectral quantity (per nm, at each band's centre) as linear Rec.709 with `weights` from
/// [`band_weights`].
pub fn to_rgb(weights: &[[f64; 3]; BANDS], s: &Spectrum) -> [f64; 3] {
    std::array::from_fn(|c| (0..BANDS).map(|i| weights[i][c] * s[i]).sum())
}

/// The sun's extraterrestrial spectral irradiance at each band's centre, W/(m²·nm).
pub fn solar_spectrum() -> Spectrum {
    std::array::from_fn(|i| solar_irradiance(band_centre_nm(i)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_colour_matching_fit_follows_the_cie_table() {
        // CIE 1931 2° values (CIE 015:2004, 5 nm table).
        for (nm, want) in [
            (450.0, [0.3362, 0.038, 1.7721]),
            (500.0, [0.0049, 0.323, 0.272]),
            (555.0, [0.5121, 1.0, 0.00575]),
            (600.0, [1.0622, 0.631, 0.0008]),
            (650.0, [0.2835, 0.107, 0.0]),
        ] {
            let got = cmf(nm);
            for c in 0..3 {
                assert!(
                    (got[c] - want[c]).abs() < 0.03 * want[c].max(0.3),
                    "{nm}: {got:?}"
                );
            }
        }
        // Each function integrates to 106.86 nm (the equal-energy white is x = y = 1/3).
        let mut sum = [0.0; 3];
        for k in 360..830 {
            let w = cmf(k as f64 + 0.5);
            (0..3).for_each(|c| sum[c] += w[c]);
        }
        for s in sum {
            assert!((s - 106.86).abs() < 1.5, "{sum:?}");
        }
    }

    #[test]
    fn the_suns_illuminance_and_white() {
        // The solar illuminance constant: 128 klx (IES) to 133.8 klx (Darula et al. 2005);
        // the bands carry it whole.
        let w = band_weights();
        let rgb = to_rgb(&w, &solar_spectrum());
        let y: f64 = (0..3).map(|c| LUMINANCE[c] * rgb[c]).sum();
        assert!((125e3..137e3).contains(&y), "{y}");
        // Sunlight above the air is near white in Rec.709 (its correlated colour temperature
        // is ~5 800 K, a little warmer than D65).
        assert!(rgb[0] > rgb[2] && rgb[0] < 1.25 * rgb[2], "{rgb:?}");
        // Ozone peaks in the Chappuis band near 600 nm at ~5·10⁻²⁵ m².
        assert!((ozone_cross_section(600.0) - 5.019e-25).abs() < 1e-28);
        assert!(ozone_cross_section(450.0) < 0.1 * ozone_cross_section(600.0));
    }
}
