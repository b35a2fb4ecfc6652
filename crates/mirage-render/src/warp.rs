//! STMaps: the mirage as a 2D warp that compositors apply to live-action plates.
//!
//! Convention (that of Nuke's STMap node, Natron and Fusion): a pixel's `(u, v)` is the
//! normalized position, in the *straight-ray* image, of what the pixel shows in the curved
//! render. `u` runs 0 → 1 from the left edge to the right edge, `v` 0 → 1 from the bottom edge
//! to the top edge, both measured to pixel corners, so pixel `(i, j)` (row `j` from the top)
//! has its centre at `((i + 0.5)/W, 1 − (j + 0.5)/H)`. Where a curved ray ends in the sky the
//! map holds the straight image position of its final direction, so reflected sky warps
//! correctly too. Pixels whose point is behind the camera are undefined (`A = 0` in the EXR).
//! [`warp`] samples the plate bilinearly at those positions, clamped to the edge.

use crate::image_io::{Rgb, StMap};

/// Bilinear sample at continuous pixel coordinates (pixel centres at `i + 0.5`), clamped.
pub fn sample_bilinear(img: &Rgb, x: f32, y: f32) -> [f32; 3] {
    let x = (x - 0.5).clamp(0.0, (img.width - 1) as f32);
    let y = (y - 0.5).clamp(0.0, (img.height - 1) as f32);
    // Truncation is the floor here (both clamped to ≥ 0), without a call into libm.
    let (x0, y0) = (x as usize, y as usize);
    let (x1, y1) = ((x0 + 1).min(img.width - 1), (y0 + 1).min(img.height - 1));
    let (fx, fy) = (x - x0 as f32, y - y0 as f32);
    let p = |i: usize, j: usize| img.pixels[j * img.width + i];
    let (a, b, c, d) = (p(x0, y0), p(x1, y0), p(x0, y1), p(x1, y1));
    [0, 1, 2].map(|k| {
        (a[k] * (1.0 - fx) + b[k] * fx) * (1.0 - fy) + (c[k] * (1.0 - fx) + d[k] * fx) * fy
    })
}

/// Why an STMap of another size than its plate is refused (unless the caller asks to
/// resample): almost always the wrong file, a map rendered at another size or the beauty
/// pass beside it. `None` where the sizes agree.
pub fn size_mismatch(plate: &Rgb, map: &StMap) -> Option<String> {
    ((map.width, map.height) != (plate.width, plate.height)).then(|| {
        format!(
            "the STMap is {}×{} but the plate is {}×{}; render the STMap at the plate's size, or resample",
            map.width, map.height, plate.width, plate.height
        )
    })
}

/// Why `map` is not an STMap (a beauty pass or depth chosen by mistake), where it is not:
/// an STMap's defined positions lie within the frame (R and G in [0, 1], 95 % of them within
/// a twentieth of it), and `u` grows along rows (90 % of the steps between defined
/// neighbours), which a picture's red channel does not. `None` for an STMap.
pub fn not_an_stmap(map: &StMap) -> Option<String> {
    let defined: Vec<[f32; 2]> = map.uv.iter().flatten().copied().collect();
    if defined.is_empty() {
        return Some("no pixel of it is defined (its alpha is 0 everywhere)".into());
    }
    let inside = |x: f32| (-0.05..=1.05).contains(&x);
    let within = defined
        .iter()
        .filter(|p| inside(p[0]) && inside(p[1]))
        .count();
    if (within as f64) < 0.95 * defined.len() as f64 {
        return Some(format!(
            "{:.0} % of its R and G values lie outside [0, 1]; an STMap's are positions in the frame (a beauty pass or depth?)",
            100.0 * (1.0 - within as f64 / defined.len() as f64)
        ));
    }
    let (mut steps, mut growing) = (0usize, 0usize);
    for row in map.uv.chunks(map.width.max(1)) {
        for w in row.windows(2) {
            if let [Some(a), Some(b)] = w {
                steps += 1;
                growing += usize::from(b[0] > a[0]);
            }
        }
    }
    (steps > 0 && (growing as f64) < 0.9 * steps as f64).then(|| {
        format!(
            "its R does not grow along rows ({:.0} % of steps do); an STMap's u grows from the frame's left to its right (a beauty pass?)",
            100.0 * growing as f64 / steps as f64
        )
    })
}

/// Applies an STMap to `plate`, which may have any resolution. Undefined or out-of-frame
/// positions give black and `false` in the mask.
pub fn warp(plate: &Rgb, map: &StMap) -> (Rgb, Vec<bool>) {
    let (pw, ph) = (plate.width as f32, plate.height as f32);
    let (pixels, mask) = map
        .uv
        .iter()
        .map(|uv| match uv {
            Some([u, v]) if (0.0..=1.0).contains(u) && (0.0..=1.0).contains(v) => {
                (sample_bilinear(plate, u * pw, (1.0 - v) * ph), true)
            }
            _ => ([0.0; 3], false),
        })
        .unzip();
    (
        Rgb {
            width: map.width,
            height: map.height,
            pixels,
        },
        mask,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identity_map_reproduces_the_plate_and_a_shift_shifts_it() {
        let (w, h) = (8, 5);
        let plate = Rgb {
            width: w,
            height: h,
            pixels: (0..w * h)
                .map(|i| [i as f32, (i % w) as f32, (i / w) as f32])
                .collect(),
        };
        let identity: Vec<Option<[f32; 2]>> = (0..w * h)
            .map(|i| {
                Some([
                    ((i % w) as f32 + 0.5) / w as f32,
                    1.0 - ((i / w) as f32 + 0.5) / h as f32,
                ])
            })
            .collect();
        let (out, mask) = warp(
            &plate,
            &StMap {
                width: w,
                height: h,
                uv: identity.clone(),
            },
        );
        assert!(mask.iter().all(|m| *m));
        for (a, b) in out.pixels.iter().zip(&plate.pixels) {
            assert!((0..3).all(|k| (a[k] - b[k]).abs() < 1e-4), "{a:?} vs {b:?}");
        }
        // Every pixel looks one pixel to its right: column i shows column i + 1.
        let shifted: Vec<_> = identity
            .iter()
            .map(|uv| uv.map(|[u, v]| [u + 1.0 / w as f32, v]))
            .collect();
        let (out, mask) = warp(
            &plate,
            &StMap {
                width: w,
                height: h,
                uv: shifted,
            },
        );
        assert!((out.pixels[2][1] - 3.0).abs() < 1e-4);
        assert!(!mask[w - 1], "looking past the right edge is undefined");
    }
}
