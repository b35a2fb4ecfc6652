//! From scene-linear radiance to a picture: the exposure, metered from the scene's light
//! (never from the image, so a sequence does not flicker and a straight and a curved render
//! of one scene share it), and the display transforms of [`ViewTransform`].
//!
//! # Exposure
//! An exposure of `EV100` scales radiance (nits) by `k = 1.44 / 2^EV100`: a reflected-light
//! meter (calibration constant `K = 12.5`) reads `EV100` for ISO 100 where the average
//! luminance is `L = 12.5 · 2^EV100 / 100`, and `k` brings that average to 0.18, the
//! scene-linear mid grey view transforms are built around. The metered exposure is that of
//! the log-average luminance (Reinhard et al.'s key) of the scene's *light* over the
//! camera's view: the sky and the sun where a straight ray from the camera leaves, the level
//! ground lit by the sun and the sky where it falls. Neither the field nor the geometry
//! enters, so a straight and a curved render of one scene share it, and shimmer cannot make
//! a sequence flicker. A clear day's average scene meters near EV100 15 ("sunny 16").
//!
//! # AgX
//! As Blender 4+ ships it ("AgX Base sRGB", T. Sobotka's AgX as E. Chow's LUT generator
//! builds it): linear Rec.709 to Rec.2020 and AgX's inset (one matrix), a log2 encoding of
//! 16.5 stops around mid grey (−10 to +6.5 EV), a tunable sigmoid through the fulcrum
//! `(10/16.5, 0.18^(1/2.4))` of slope 2.4 with toe and shoulder powers 1.5 that meets 0 and
//! 1 at the ends, the inverse of the 2.4 power, the outset back to Rec.709, and the display's
//! 2.4 power encoding. Mid grey 0.18 shows as `0.18^(1/2.4)` = 0.4894; 16.3 and above as
//! white — where mirage departs from it: past 16.3 a highlight shows its own hue at full
//! brightness, fully from a stop over ([`agx_keeping_hue`]), so that a low sun is
//! orange-red and a high one white-yellow rather than both white.
//!
//! # References
//! - S. Lagarde, C. de Rousiers, "Moving Frostbite to physically based rendering", 2014
//!   (EV100 and exposure).
//! - ISO 2720:1974, incident-light meter calibration.
//! - E. Chow, "AgX_LUT_Gen" (AgXBasesRGB.py), and A. Pedersen's simplification of it
//!   (allenwp/AgX-GLSL-Shaders): the matrices and the sigmoid's parameters.

pub use mirage_core::scene::ViewTransform;

/// The calibration constant of a reflected-light meter, cd·s/m².
pub const METER_CONSTANT: f64 = 12.5;
/// The scene-linear value the metered average is brought to.
pub const MID_GREY: f64 = 0.18;

/// The EV100 a reflected-light meter reads where the average luminance is `nits`.
pub fn ev100_of_luminance(nits: f64) -> f64 {
    (nits.max(1e-9) * 100.0 / METER_CONSTANT).log2()
}

/// The factor from radiance (nits) to the exposed scene-linear image at `ev100`.
pub fn exposure_scale(ev100: f64) -> f64 {
    MID_GREY * 100.0 / METER_CONSTANT / 2f64.powf(ev100)
}

/// The log-average (`exp(mean(ln L))`) of luminances.
pub fn log_average(nits: impl Iterator<Item = f64>) -> f64 {
    let (mut sum, mut n) = (0.0, 0usize);
    for l in nits {
        sum += l.max(1e-6).ln();
        n += 1;
    }
    if n == 0 { 1.0 } else { (sum / n as f64).exp() }
}

/// The sRGB transfer function of a linear value (clipped to `[0, 1]`).
pub fn srgb_encode(c: f32) -> f32 {
    let c = c.clamp(0.0, 1.0);
    if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// Linear sRGB to Rec.2020 combined with AgX's inset (rows).
pub const AGX_INSET: [[f64; 3]; 3] = [
    [
        0.544_908_136_763_630_9,
        0.373_779_459_598_122_7,
        0.081_384_976_686_407_54,
    ],
    [
        0.140_440_058_840_012_9,
        0.754_109_598_640_137_6,
        0.105_433_585_368_577_7,
    ],
    [
        0.088_827_411_851_915_37,
        0.178_877_124_650_438_1,
        0.732_249_999_569_483_8,
    ],
];
/// AgX's outset combined with Rec.2020 to linear sRGB (rows).
pub const AGX_OUTSET: [[f64; 3]; 3] = [
    [
        1.964_550_960_273_332_6,
        -0.855_858_451_178_075_1,
        -0.108_867_108_268_316_1,
    ],
    [
        -0.299_322_433_909_110_8,
        1.326_451_074_150_235_7,
        -0.027_084_020_983_874_83,
    ],
    [
        -0.164_368_338_060_804_04,
        -0.238_224_640_688_605_95,
        1.402_665_347_143_272,
    ],
];
/// The log encoding's range around mid grey, stops.
pub const AGX_MIN_STOPS: f64 = -10.0;
pub const AGX_MAX_STOPS: f64 = 6.5;
/// The sigmoid's slope at its fulcrum and its toe and shoulder powers.
pub const AGX_SLOPE: f64 = 2.4;
pub const AGX_POWER: f64 = 1.5;

/// The sigmoid's fulcrum `(x₀, y₀)` in log-encoded and display units.
pub fn agx_fulcrum() -> (f64, f64) {
    (
        -AGX_MIN_STOPS / (AGX_MAX_STOPS - AGX_MIN_STOPS),
        MID_GREY.powf(1.0 / 2.4),
    )
}

/// The sigmoid's widths `w` below and above its fulcrum, set so that it meets `(0, 0)` and
/// `(1, 1)`: solving `y_e = y₀ + Δ/(1 + (|Δ|/w)^p)^(1/p)` with `Δ = s(x_e − x₀)`.
pub fn agx_widths() -> (f64, f64) {
    let (x0, y0) = agx_fulcrum();
    let width = |xe: f64, ye: f64| {
        let delta = AGX_SLOPE * (xe - x0);
        let q = (delta / (ye - y0)).powf(AGX_POWER) - 1.0;
        delta.abs() / q.powf(1.0 / AGX_POWER)
    };
    (width(0.0, 0.0), width(1.0, 1.0))
}

/// The tunable sigmoid `y = y₀ + s(x − x₀) / (1 + |s(x − x₀)/w|^p)^(1/p)` of
/// [`agx_widths`].
pub fn agx_curve(x: f64) -> f64 {
    let (x0, y0) = agx_fulcrum();
    let (toe, shoulder) = agx_widths();
    let w = if x < x0 { toe } else { shoulder };
    let d = AGX_SLOPE * (x - x0);
    y0 + d / (1.0 + (d / w).abs().powf(AGX_POWER)).powf(1.0 / AGX_POWER)
}

fn mul(m: &[[f64; 3]; 3], c: [f64; 3]) -> [f64; 3] {
    std::array::from_fn(|r| m[r][0] * c[0] + m[r][1] * c[1] + m[r][2] * c[2])
}

/// AgX of a linear Rec.709 colour: display values in `[0, 1]` (the 2.4 power encoding).
pub fn agx(c: [f32; 3]) -> [f32; 3] {
    let inset = mul(&AGX_INSET, c.map(|v| (v as f64).max(2e-10)));
    let range = AGX_MAX_STOPS - AGX_MIN_STOPS;
    let curved = inset.map(|v| {
        let x = ((v.max(1e-10) / 0.18).log2() - AGX_MIN_STOPS) / range;
        agx_curve(x.clamp(0.0, 1.0)).powf(2.4)
    });
    mul(&AGX_OUTSET, curved).map(|v| v.clamp(0.0, 1.0).powf(1.0 / 2.4) as f32)
}

/// The brightest channel past which AgX shows white: 6.5 stops over mid grey (16.3).
pub fn agx_white() -> f64 {
    MID_GREY * 2f64.powf(AGX_MAX_STOPS)
}

/// How many stops past AgX's white a highlight takes to show its own hue
/// ([`agx_keeping_hue`]).
pub const HUE_STOPS: f64 = 1.0;
/// The exposed value of a highlight's brightest channel whose AgX gives the hue it shows:
/// low enough that AgX still tells an orange from a yellow (at 0.7 its display is 0.72).
pub const HUE_LEVEL: f64 = 0.7;

/// AgX, except past its white: there a highlight shows its hue at full brightness — AgX of
/// its colour at a brightest channel of [`HUE_LEVEL`], scaled so that its brightest display
/// channel is 1 — blended in over [`HUE_STOPS`]. AgX alone turns everything past its white to white,
/// so a setting sun, orange-red in the scene and a thousand times its exposure's grey,
/// would show as a white disc; only suns, their glints and the like are that bright.
pub fn agx_keeping_hue(c: [f32; 3]) -> [f32; 3] {
    let plain = agx(c);
    let m = c.into_iter().fold(0.0f32, f32::max) as f64;
    let over = ((m / agx_white()).max(1e-12).log2() / HUE_STOPS).clamp(0.0, 1.0) as f32;
    if over <= 0.0 {
        return plain;
    }
    let hue = agx(c.map(|v| (v as f64 * HUE_LEVEL / m) as f32));
    let top = hue.into_iter().fold(1e-6f32, f32::max);
    std::array::from_fn(|k| plain[k] + (hue[k] / top - plain[k]) * over)
}

/// A scene-linear colour as display values in `[0, 1]` through `view`.
pub fn display(view: ViewTransform, c: [f32; 3]) -> [f32; 3] {
    match view {
        ViewTransform::Agx => agx_keeping_hue(c),
        ViewTransform::Standard => c.map(srgb_encode),
    }
}

/// A scene-linear colour as 8-bit display values through `view`.
pub fn display8(view: ViewTransform, c: [f32; 3]) -> [u8; 3] {
    display(view, c).map(|v| (v * 255.0 + 0.5) as u8)
}

/// sRGB-encoded byte to linear.
pub fn srgb_to_linear(v: u8) -> f32 {
    let c = v as f32 / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn agx_meets_its_published_construction() {
        // The fulcrum: mid grey shows as 0.18^(1/2.4), and the curve's slope there is 2.4
        // in log-encoded units.
        let grey = agx([0.18; 3]);
        for g in grey {
            assert!((g - 0.489_437).abs() < 2e-4, "{grey:?}");
        }
        let x0 = 10.0 / 16.5;
        let slope = (agx_curve(x0 + 1e-6) - agx_curve(x0 - 1e-6)) / 2e-6;
        assert!((slope - 2.4).abs() < 1e-4, "{slope}");
        // Its ends: 6.5 stops over mid grey is white, 10 under is black.
        assert!((agx_curve(1.0) - 1.0).abs() < 1e-9 && agx_curve(0.0).abs() < 1e-9);
        let white = agx([0.18 * 2f32.powf(6.5); 3]);
        assert!(white.iter().all(|&v| v > 0.999), "{white:?}");
        assert!(agx([0.18 * 2f32.powf(-10.0); 3]).iter().all(|&v| v < 1e-3));
        // Monotonic in exposure, and greys stay grey (the matrices keep white).
        let mut last = -1.0;
        for k in 0..200 {
            let v = 1e-4 * 1.07f32.powi(k);
            let d = agx([v; 3]);
            assert!(d[0] >= last && (d[0] - d[2]).abs() < 1e-3, "{v}: {d:?}");
            last = d[0];
        }
        // Bright saturated colours are rolled toward white (film's highlight desaturation).
        let red = agx([8.0, 0.5, 0.5]);
        assert!(red[0] > red[1] && red[1] > 0.4, "{red:?}");
    }

    #[test]
    fn past_agx_white_a_highlight_keeps_its_hue() {
        let view = ViewTransform::Agx;
        // Below AgX's white, AgX itself.
        let c = [8.0, 0.5, 0.5];
        assert_eq!(display(view, c), agx(c));
        // A setting sun's disc, a thousand times grey: AgX alone shows it white, mirage
        // orange-red at full brightness.
        let sun = [1000.0, 250.0, 5.0];
        assert!(agx(sun).iter().all(|&v| v > 0.99), "{:?}", agx(sun));
        let shown = display(view, sun);
        assert!((shown[0] - 1.0).abs() < 1e-6, "{shown:?}");
        assert!(
            shown[1] / shown[0] < 0.75 && shown[2] / shown[0] < 0.45,
            "{shown:?}"
        );
        // A high sun's disc, white-yellow; white stays white.
        let high = display(view, [1e5, 0.83e5, 0.65e5]);
        assert!(
            high[1] > 0.95 && high[2] > 0.9 && high[2] < high[1],
            "{high:?}"
        );
        assert!(display(view, [1e4; 3]).iter().all(|&v| v > 0.999));
        // Continuous at the white and monotonic in the blend: halfway there, between the two.
        let w = agx_white() as f32;
        let at = [w, 0.25 * w, 0.005 * w];
        let d = display(view, at);
        assert!((0..3).all(|k| (d[k] - agx(at)[k]).abs() < 1e-5), "{d:?}");
        let half = display(view, at.map(|v| v * 2.0));
        assert!(half[1] < agx(at.map(|v| v * 2.0))[1], "{half:?}");
    }

    #[test]
    fn exposure_meters_sunny_sixteen_and_brings_the_average_to_grey() {
        // An average scene under a clear sun: 18 % grey under ~100 klx, ~5 700 nits,
        // meters at about EV100 15 (f/16 at 1/100 s, ISO 100).
        let ev = ev100_of_luminance(0.18 * 1.0e5 / std::f64::consts::PI);
        assert!((14.5..16.0).contains(&ev), "{ev}");
        // The metered average shows as mid grey.
        let nits = 3.0e3;
        let k = exposure_scale(ev100_of_luminance(nits));
        assert!((nits * k - 0.18).abs() < 1e-12);
        // A log-average is the geometric mean: a sun a million times its sky in one sample
        // of a thousand moves it by 1.4 %.
        let key = log_average((0..1000).map(|i| if i == 0 { 1e9 } else { 1e3 }));
        assert!((key / 1e3 - 1.0).abs() < 0.015, "{key}");
        // One stop more EV halves the image.
        assert!((exposure_scale(10.0) / exposure_scale(11.0) - 2.0).abs() < 1e-12);
        // The standard view is the sRGB curve.
        assert_eq!(display8(ViewTransform::Standard, [0.18; 3]), [118; 3]);
        assert_eq!(display8(ViewTransform::Standard, [2.0; 3]), [255; 3]);
    }
}
