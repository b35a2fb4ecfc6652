//! Measures of how a rendered picture holds up, shared by the tests and the
//! `picture-metrics` example: banding across rows, the sun against its sky, how the sky's
//! colour runs with height, and a shadow's depth.

use crate::render::Frame;
use crate::spectrum::luminance;

/// The mean luminance of each of `rows` of `frame`.
pub fn row_means(frame: &Frame, rows: std::ops::Range<usize>) -> Vec<f64> {
    rows.map(|y| {
        let row = &frame.color[y * frame.width..(y + 1) * frame.width];
        row.iter().map(|c| luminance(*c)).sum::<f64>() / frame.width as f64
    })
    .collect()
}

/// Banding over `rows`: the mean absolute second difference of the row means over their
/// mean (a smooth gradient scores 0, rows alternating by ±x % score about 4x %).
pub fn banding(frame: &Frame, rows: std::ops::Range<usize>) -> f64 {
    let m = row_means(frame, rows);
    if m.len() < 3 {
        return 0.0;
    }
    let mean = m.iter().sum::<f64>() / m.len() as f64;
    let second: f64 = m
        .windows(3)
        .map(|w| (w[0] - 2.0 * w[1] + w[2]).abs())
        .sum::<f64>()
        / (m.len() - 2) as f64;
    second / mean.max(1e-12)
}

/// The ratio of the mean vertical to the mean horizontal difference of neighbouring pixels'
/// luminance over `rows` (1 for isotropic texture, large for horizontal stripes).
pub fn anisotropy(frame: &Frame, rows: std::ops::Range<usize>) -> f64 {
    let w = frame.width;
    let l = |x: usize, y: usize| luminance(frame.color[y * w + x]);
    let (mut v, mut h, mut n) = (0.0, 0.0, 0usize);
    for y in rows.start..rows.end.saturating_sub(1) {
        for x in 0..w - 1 {
            v += (l(x, y + 1) - l(x, y)).abs();
            h += (l(x + 1, y) - l(x, y)).abs();
            n += 1;
        }
    }
    if n == 0 { 1.0 } else { v / h.max(1e-12) }
}

/// The median of `values` (0 for none).
pub fn median(mut values: Vec<f64>) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    values.sort_by(f64::total_cmp);
    values[values.len() / 2]
}
