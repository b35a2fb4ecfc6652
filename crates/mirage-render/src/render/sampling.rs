//! Where in a pixel its samples fall: stratified (van der Corput) offsets, rotated per
//! pixel by a fixed hash so that a sequence does not crawl.

/// The radical inverse of `i` in base 2 (van der Corput).
fn radical_inverse(i: u32) -> f64 {
    i.reverse_bits() as f64 / (1u64 << 32) as f64
}

/// A per-pixel offset in `[0, 1)²` from the pixel's coordinates (a hash), fixed from frame
/// to frame so that a sequence does not crawl.
fn pixel_rotation(x: u32, y: u32) -> [f64; 2] {
    let mut h = (x as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (y as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
    h ^= h >> 31;
    h = h.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    h ^= h >> 29;
    [
        (h >> 40) as f64 / (1u64 << 24) as f64,
        (h & 0xFF_FFFF) as f64 / (1u64 << 24) as f64,
    ]
}

/// Where pixel `(x, y)`'s `spp` samples fall inside it, in `[0, 1)²`: the Hammersley set
/// (stratified in both axes for powers of two) turned by the pixel's own offset
/// (Cranley–Patterson), so neighbouring pixels do not share a pattern. A single sample is the
/// pixel's centre.
pub fn sample_offsets(spp: u32, x: u32, y: u32) -> impl Iterator<Item = [f64; 2]> {
    let turn = pixel_rotation(x, y);
    (0..spp).map(move |i| {
        if spp == 1 {
            return [0.5, 0.5];
        }
        let p = [(i as f64 + 0.5) / spp as f64, radical_inverse(i)];
        [0, 1].map(|k| (p[k] + turn[k]).fract())
    })
}
