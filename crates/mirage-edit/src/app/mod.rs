//! The editor window: a viewport with the pair markers, the pair list with residuals, the
//! parameter sliders and the `n(h)` plot, files, undo and redo.
//!
//! The viewport is the GPU pass (`mirage_gpu`) where eframe runs on a hardware adapter;
//! elsewhere the CPU renderer, off the UI thread: a quarter-resolution preview whenever the
//! view or the field changes, then the full resolution once they rest.
//!
//! Here: [`Editor`] (its state, [`Editor::new`], [`Editor::ui`] laying out the window) and the
//! accessors tests and tools use. Each part of the window in its own file, all of them
//! methods of `Editor`:
//!
//! - `viewport`: the viewport's rectangle, the picture in it, the pointer (grabbing and
//!   dragging markers, clicking points, picking the world point under it) and navigation.
//! - `cpu`: the picture by the CPU renderer on a worker thread, preview then full resolution.
//! - `gpu`: the picture by `mirage_gpu` on eframe's wgpu device.
//! - `markers`: the pair markers and light traces over the picture (thesis Table 6.1).
//! - `files`: open, save, export and the recent-files list.
//! - `panels`: the toolbar, the side panel (pairs, markers, sliders, `n(h)` plot), the
//!   dialogs and the keyboard shortcuts.

mod cpu;
mod files;
mod gpu;
mod markers;
mod panels;
mod viewport;

pub use markers::Markers;

use crate::state::Session;
use cpu::CpuView;
use egui::{Pos2, Rect};
use gpu::GpuView;
use mirage_core::camera::Camera;
use mirage_core::scene::Scene;
use mirage_render::render::{Outcome, Renderer};
use mirage_render::scene_world::{plate_world_of, world};
use mirage_render::world::World;
use std::path::PathBuf;
use std::sync::Arc;
use viewport::Viewport;

/// Straight, curved, or both halves of one frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ViewMode {
    Straight,
    Curved,
    Split,
}

/// Something waiting for "discard unsaved changes?".
#[derive(Clone, Debug, PartialEq)]
enum Pending {
    Open(PathBuf),
    New,
    Quit,
}

/// The editor.
pub struct Editor {
    // What is edited, and how it is looked at.
    pub session: Session,
    /// The scene's meshes as the renderers draw them.
    world: Arc<World>,
    /// The view's camera (navigation changes it; the scene's camera stays as saved).
    pub camera: Camera,
    pub mode: ViewMode,
    pub show: Markers,
    /// The shimmer plays: its time runs on with the clock (the CPU renderer draws it).
    pub playing: bool,
    /// The shimmer's time, s.
    pub time_s: f64,
    /// The pair the pair list has selected (the timeline keys it).
    pub selected: Option<usize>,
    /// The timeline plays the solved sequence, and how far into the current frame it is.
    pub playback: Option<f64>,
    /// A plate's camera that `world`'s proxy was built for: the horizon sliders move the
    /// scene's, and the world follows.
    plate_camera: Option<Camera>,

    // The viewport: where it is and what the pointer holds, and its picture by the CPU
    // renderer or, where eframe runs on wgpu, by the GPU.
    viewport: Viewport,
    cpu: CpuView,
    gpu: Option<GpuView>,

    // Files.
    pub path: Option<PathBuf>,
    pub path_text: String,
    /// Where "Export" writes the current view (`.png` or `.exr`, plus `NAME.stmap.exr`).
    pub export_text: String,
    pub recent: Vec<PathBuf>,
    /// Where the recent-files list is kept between runs (none in tests).
    recent_file: Option<PathBuf>,

    // Dialogs.
    pub error: Option<String>,
    confirm: Option<Pending>,
    /// The user chose to quit without saving.
    quitting: bool,
}

impl Editor {
    /// An editor on `scene` (read from `path`, if it came from a file).
    pub fn new(scene: Scene, path: Option<PathBuf>) -> Result<Editor, crate::EditError> {
        let world = world(&scene)?;
        let plate_camera = scene.plate.as_ref().map(|_| scene.camera);
        let mut session = Session::new(scene);
        // Show the scene's pairs solved from the start.
        session.solve();
        Ok(Editor {
            camera: session.scene.camera,
            session,
            world: Arc::new(world),
            mode: ViewMode::Curved,
            playing: false,
            time_s: 0.0,
            selected: None,
            playback: None,
            plate_camera,
            show: Markers {
                destinations: true,
                sources: true,
                sight: true,
                traces: true,
            },
            viewport: Viewport::default(),
            cpu: CpuView::default(),
            gpu: None,
            export_text: "view.png".into(),
            path_text: path
                .as_ref()
                .map(|p| p.display().to_string())
                .unwrap_or_default(),
            recent: path.iter().cloned().collect(),
            recent_file: None,
            path,
            error: None,
            confirm: None,
            quitting: false,
        })
    }

    /// The whole editor inside `ui`.
    pub fn ui(&mut self, ui: &mut egui::Ui) {
        if self.session.poll() || self.session.solving() {
            ui.ctx().request_repaint();
        } else if self.session.paused() {
            // Come back when the rest is long enough for the paused search to go on.
            ui.ctx()
                .request_repaint_after(std::time::Duration::from_millis(crate::state::REST_MS));
        }
        if self.playing && self.session.scene.field.turbulence.is_some() {
            self.time_s += ui.input(|i| i.stable_dt).min(0.1) as f64;
            ui.ctx().request_repaint();
        }
        self.advance_playback(ui.input(|i| i.stable_dt).min(0.1) as f64);
        if self.playback.is_some() {
            ui.ctx().request_repaint();
        }
        self.keys(ui);
        self.follow_plate_camera();
        if ui.input(|i| i.viewport().close_requested()) && self.session.dirty && !self.quitting {
            ui.ctx()
                .send_viewport_cmd(egui::ViewportCommand::CancelClose);
            self.confirm = Some(Pending::Quit);
        }
        egui::Panel::top("toolbar").show(ui, |ui| self.toolbar(ui));
        egui::Panel::right("side")
            .default_size(320.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| self.side_panel(ui));
            });
        egui::Panel::bottom("timeline").show(ui, |ui| self.timeline(ui));
        egui::CentralPanel::default().show(ui, |ui| self.draw_viewport(ui));
        self.dialogs(ui);
    }

    /// Rebuilds a plate's proxy and view where its camera has moved (a horizon slider, undo):
    /// the photograph stays, the proxy is placed anew.
    fn follow_plate_camera(&mut self) {
        let camera = self.session.scene.camera;
        if self.plate_camera.is_none_or(|c| c == camera) {
            return;
        }
        let scene = &self.session.scene;
        if let (Some(shown), Some(plate)) = (&self.world.plate, &scene.plate) {
            self.world = Arc::new(plate_world_of(scene, plate, shown.image.clone()));
        }
        self.plate_camera = Some(camera);
        self.camera = camera;
    }

    /// Whether the viewport shows the current view, with no solve or render pending.
    pub fn settled(&self) -> bool {
        if self.session.solving() {
            return false;
        }
        match &self.gpu {
            Some(gpu) if self.on_gpu() => gpu.settled(),
            _ => self.cpu.settled(),
        }
    }

    /// Whether the quit prompt is up.
    pub fn asking_to_quit(&self) -> bool {
        self.confirm == Some(Pending::Quit)
    }

    /// Where the viewport was drawn last frame.
    pub fn viewport_rect(&self) -> Option<Rect> {
        self.viewport.rect
    }

    /// The size in pixels of the CPU viewport's picture, once there is one.
    pub fn picture_size(&self) -> Option<[usize; 2]> {
        self.cpu.picture_size()
    }

    /// What a viewport position shows (tests and tools).
    pub fn outcome_at(&self, rect: Rect, pos: Pos2) -> Outcome {
        let (cam, d) = self.ray(rect, pos);
        Renderer::of_scene(
            &self.world,
            &self.session.scene,
            cam,
            self.mode == ViewMode::Straight,
        )
        .trace_direction(&d)
    }
}

impl eframe::App for Editor {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.ui(ui);
    }
}
