//! The core end to end, in one test binary: the round Earth (`earth`), the equation table
//! (`equations`), plates (`plate`), the shimmer (`shimmer`), the generated suite
//! (`suite`) and camera tracks with plate sequences (`tracks`).

mod earth;
mod equations;
mod plate;
mod shimmer;
mod suite;
mod tracks;
