//! The editor's window driven headless (`ui`) and its GPU viewport against the GPU renderer
//! (`gpu_viewport`), in one test binary (each links egui and wgpu).

mod gpu_viewport;
mod ui;
