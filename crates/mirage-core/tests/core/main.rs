//! The core end to end, in one test binary: the round Earth (`earth`), the equation table
//! (`equations`), plates (`plate`), the shimmer (`shimmer`) and the generated suite
//! (`suite`).

mod earth;
mod equations;
mod plate;
mod shimmer;
mod suite;
