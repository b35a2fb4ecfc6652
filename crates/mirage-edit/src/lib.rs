//! The interactive mirage editor (thesis ch. 5): place source-to-destination pairs on the
//! scene, watch the solver bend the light, adjust the field by hand.
//!
//! - [`state`]: [`state::Session`] — pairs, undo/redo and the background solve, no GUI.
//! - [`app`]: [`app::Editor`] — the eframe/egui window: viewport, markers, pair list,
//!   sliders, `n(h)` plot, files.
//!
//! The viewport runs on the GPU through `mirage-gpu` where eframe has a hardware adapter,
//! else on the CPU renderer.
//!
//! Crates: `eframe`/`egui` 0.37 (wgpu backend) for the window, `egui_kittest` for headless
//! UI tests, `egui-wgpu` for sharing eframe's wgpu device with `mirage-gpu`.

pub mod app;
pub mod state;

use std::path::PathBuf;

/// Why the editor could not open.
#[derive(Debug, thiserror::Error)]
pub enum EditError {
    /// The scene's meshes cannot be loaded (the user's input).
    #[error(transparent)]
    Scene(#[from] mirage_render::mesh::MeshError),
    /// No window or no graphics for it.
    #[error("cannot open the editor window: {0}")]
    Window(#[from] eframe::Error),
}

/// Opens the editor window on `scene` (a built-in demo when `None`).
pub fn run(scene: mirage_core::scene::Scene, path: Option<PathBuf>) -> Result<(), EditError> {
    let mut editor = app::Editor::new(scene, path)?;
    if let Some(config) = std::env::var_os("XDG_CONFIG_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".config")))
    {
        editor.remember_recent_in(config.join("mirage").join("recent.txt"));
    }
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_inner_size([1400.0, 820.0])
            .with_title("mirage"),
        ..Default::default()
    };
    eframe::run_native(
        "mirage",
        options,
        Box::new(|cc| {
            // A software adapter (lavapipe) marches far slower than the CPU renderer
            // draws, so the GPU pass is for real GPUs only.
            if let Some(state) = cc.wgpu_render_state.clone()
                && (state.adapter.get_info().device_type != egui_wgpu::wgpu::DeviceType::Cpu
                    || std::env::var_os("MIRAGE_GPU").is_some())
            {
                editor.use_gpu(state);
            }
            Ok(Box::new(editor))
        }),
    )?;
    Ok(())
}
