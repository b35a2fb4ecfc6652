//! The core end to end, in one test binary: `model = "auto"` (`auto`), the round Earth
//! (`earth`), the equation table
//! (`equations`), plates (`plate`), the shimmer (`shimmer`), the generated suite
//! (`suite`) and camera tracks with plate sequences (`tracks`).
#![allow(clippy::unwrap_used)]

mod auto;
mod earth;
mod equations;
mod plate;
mod sequence;
mod shimmer;
mod suite;
mod tracks;

/// A PNG's signature and header chunk: all that a plate's size is read from.
pub fn png_header(path: &std::path::Path, width: u32, height: u32) {
    let mut bytes = vec![0x89, b'P', b'N', b'G', 0x0D, 0x0A, 0x1A, 0x0A, 0, 0, 0, 13];
    bytes.extend_from_slice(b"IHDR");
    bytes.extend_from_slice(&width.to_be_bytes());
    bytes.extend_from_slice(&height.to_be_bytes());
    bytes.extend_from_slice(&[8, 2, 0, 0, 0, 0, 0, 0, 0]);
    std::fs::write(path, bytes).unwrap();
}
