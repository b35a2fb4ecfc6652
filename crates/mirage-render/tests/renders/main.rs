//! The CPU renderer end to end, in one test binary: frames against independent expectations
//! (`render`), plates (`plate`), and the crate's import structure (`modules`).

mod cycles;
mod modules;
mod plate;
mod render;
