//! The CPU renderer end to end, in one test binary: frames against independent expectations
//! (`render`) and plates (`plate`).

mod plate;
mod render;
