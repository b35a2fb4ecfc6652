//! The GPU renderer against the CPU's, in one test binary (each links wgpu): whole frames
//! and passes (`agree`), the field models point by point (`models`).

mod agree;
mod models;
