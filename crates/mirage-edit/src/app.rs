//! The editor window: a viewport with the pair markers, the pair list with residuals, the
//! parameter sliders and the `n(h)` plot, files, undo and redo.
//!
//! The viewport is the GPU pass (`mirage_gpu`) where eframe runs on a hardware adapter;
//! elsewhere the CPU renderer, off the UI thread: a quarter-resolution preview whenever the
//! view or the field changes, then the full resolution once they rest.

use crate::state::{Placing, Session, SolveStatus};
use egui::{Color32, Key, Pos2, Rect, Sense, Stroke, Vec2};
use mirage_core::camera::Camera;
use mirage_core::field::Model;
use mirage_core::scene::Scene;
use mirage_render::overlay::legend;
use mirage_render::render::{Aovs, Outcome, Renderer};
use mirage_render::scene_world::world;
use mirage_render::world::World;
use nalgebra::Vector3;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, channel};

/// Straight, curved, or both halves of one frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ViewMode {
    Straight,
    Curved,
    Split,
}

const fn colour(c: [u8; 3]) -> Color32 {
    Color32::from_rgb(c[0], c[1], c[2])
}
const LIGHT_TRACE: Color32 = colour(legend::LIGHT_TRACE);
const LINE_OF_SIGHT: Color32 = colour(legend::LINE_OF_SIGHT);
const DESTINATION: Color32 = colour(legend::DESTINATION);
const SOURCE: Color32 = colour(legend::SOURCE);
const UNMET: Color32 = Color32::from_rgb(230, 40, 40);

/// The viewport's size in physical pixels (within what a picture may be).
fn pixel_size(ctx: &egui::Context, rect: Rect) -> [u32; 2] {
    let ppp = ctx.pixels_per_point();
    [
        ((rect.width() * ppp) as u32).clamp(16, 3840),
        ((rect.height() * ppp) as u32).clamp(9, 2160),
    ]
}

/// A rendered viewport picture and the view it shows.
struct Preview {
    key: u64,
    size: [usize; 2],
    rgba: Vec<u8>,
}

/// Which marker a drag holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Grab {
    pair: usize,
    source_end: bool,
}

/// Something waiting for "discard unsaved changes?".
#[derive(Clone, Debug, PartialEq)]
enum Pending {
    Open(PathBuf),
    Quit,
}

/// The editor.
pub struct Editor {
    pub session: Session,
    world: Arc<World>,
    /// The view's camera (navigation changes it; the scene's camera stays as saved).
    pub camera: Camera,
    pub mode: ViewMode,
    pub path: Option<PathBuf>,
    pub path_text: String,
    /// Where "Export" writes the current view (`.png` or `.exr`, plus `NAME.stmap.exr`).
    pub export_text: String,
    pub recent: Vec<PathBuf>,
    /// Where the recent-files list is kept between runs (none in tests).
    recent_file: Option<PathBuf>,
    pub error: Option<String>,
    confirm: Option<Pending>,
    /// The user chose to quit without saving.
    quitting: bool,
    texture: Option<egui::TextureHandle>,
    /// The view (key) the texture shows, and the one the viewport wants.
    rendered: Option<u64>,
    wanted: Option<u64>,
    /// Where the picture of a render in flight on a worker thread arrives.
    /// The render in flight: its view, and the flag that cancels it where it is a
    /// full-resolution one.
    rendering: Option<(Receiver<Preview>, u64, Option<Arc<AtomicBool>>)>,
    grab: Option<Grab>,
    viewport: Option<Rect>,
    pub show: Markers,
    /// The GPU pass, where eframe runs on wgpu.
    gpu: Option<GpuView>,
}

/// The GPU viewport: the march pass, its output registered with egui, and the cached
/// straight view it reads (which changes only with the camera).
struct GpuView {
    state: egui_wgpu::RenderState,
    march: mirage_gpu::March,
    output: Option<(egui_wgpu::wgpu::Texture, egui::TextureId, [usize; 2])>,
    raster: mirage_gpu::Raster,
    /// Which world is on the GPU (held, so that it stays that world), and it there (`None`
    /// where it does not fit).
    world: Option<(Arc<World>, Option<mirage_gpu::GpuWorld>)>,
    /// The camera of the straight view the march has.
    straight: Option<Camera>,
    /// What the output shows.
    shown: Option<(mirage_gpu::GpuField, ViewMode)>,
}

/// Which markers the viewport draws (thesis Table 6.1).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Markers {
    pub destinations: bool,
    pub sources: bool,
    pub sight: bool,
    pub traces: bool,
}

impl Editor {
    /// An editor on `scene` (read from `path`, if it came from a file).
    pub fn new(scene: Scene, path: Option<PathBuf>) -> Result<Editor, crate::EditError> {
        let world = world(&scene)?;
        let mut session = Session::new(scene);
        // Show the scene's pairs solved from the start.
        session.solve();
        Ok(Editor {
            camera: session.scene.camera,
            session,
            world: Arc::new(world),
            mode: ViewMode::Curved,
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
            texture: None,
            rendered: None,
            wanted: None,
            rendering: None,
            grab: None,
            viewport: None,
            gpu: None,
            show: Markers {
                destinations: true,
                sources: true,
                sight: true,
                traces: true,
            },
        })
    }

    /// Keeps the recent-files list in `file` (one path per line), merging what it holds.
    pub fn remember_recent_in(&mut self, file: PathBuf) {
        let stored = std::fs::read_to_string(&file).unwrap_or_default();
        for line in stored.lines().filter(|l| !l.trim().is_empty()) {
            let p = PathBuf::from(line);
            if !self.recent.contains(&p) {
                self.recent.push(p);
            }
        }
        self.recent_file = Some(file);
        self.store_recent();
    }

    fn note_recent(&mut self, path: &std::path::Path) {
        self.recent.retain(|p| p != path);
        self.recent.insert(0, path.to_path_buf());
        self.recent.truncate(12);
        self.store_recent();
    }

    fn store_recent(&self) {
        if let Some(file) = &self.recent_file {
            let text: String = self
                .recent
                .iter()
                .map(|p| format!("{}\n", p.display()))
                .collect();
            // The list is a convenience: failing to keep it must not disturb editing.
            let _ = file.parent().map(std::fs::create_dir_all);
            let _ = std::fs::write(file, text);
        }
    }

    /// Opens a scene file; a bad file leaves the session as it was and shows the error.
    pub fn open(&mut self, path: PathBuf, discard: bool) {
        if self.session.dirty && !discard {
            self.confirm = Some(Pending::Open(path));
            return;
        }
        let loaded = Scene::load(&path)
            .map_err(|e| e.to_string())
            .and_then(|s| world(&s).map(|w| (s, w)).map_err(|e| e.to_string()));
        match loaded {
            Ok((scene, w)) => {
                self.camera = scene.camera;
                self.session = Session::new(scene);
                self.session.solve();
                self.world = Arc::new(w);
                self.path_text = path.display().to_string();
                self.note_recent(&path);
                self.path = Some(path);
                self.rendered = None;
                self.error = None;
            }
            Err(e) => self.error = Some(e),
        }
    }

    /// Saves the scene (pairs and current parameters) to `path`, atomically.
    pub fn save(&mut self, path: PathBuf) {
        let mut scene = self.session.scene.clone();
        scene.camera = self.session.scene.camera;
        let result = mirage_render::output::write_atomic(&path, scene.to_toml().as_bytes());
        match result {
            Ok(_) => {
                self.note_recent(&path);
                self.session.dirty = false;
                self.path_text = path.display().to_string();
                self.path = Some(path);
            }
            Err(e) => self.error = Some(e.to_string()),
        }
    }

    /// Renders the current view at the scene camera's full resolution with curved rays (or
    /// straight ones in the Straight mode) to `path` (.png or .exr), with its STMap beside it.
    pub fn export(&mut self, path: PathBuf) {
        use mirage_render::output::{ImageFormat, write_frame};
        let s = &self.session.scene;
        let cam = Camera {
            width: s.camera.width,
            height: s.camera.height,
            ..self.camera
        };
        let frame = Renderer::of_scene(&self.world, s, cam, self.mode == ViewMode::Straight)
            .render(
                Aovs {
                    depth: false,
                    stmap: true,
                },
                &|_| {},
            );
        let written = ImageFormat::of(&path, "export")
            .and_then(|format| write_frame(&frame, &path, format, None));
        if let Err(e) = written {
            self.error = Some(e.to_string());
        }
    }

    /// The camera sized to the viewport rectangle (in points).
    fn view_camera(&self, rect: Rect) -> Camera {
        Camera {
            width: rect.width().max(1.0) as u32,
            height: rect.height().max(1.0) as u32,
            ..self.camera
        }
    }

    /// The world point under a viewport position: the straight ray's first hit (mesh or ground).
    fn pick(&self, rect: Rect, pos: Pos2) -> Option<[f64; 3]> {
        let cam = self.view_camera(rect);
        let d = cam.direction((pos.x - rect.left()) as f64, (pos.y - rect.top()) as f64);
        let renderer = Renderer::of_scene(&self.world, &self.session.scene, cam, true);
        renderer
            .trace_direction(&d)
            .point()
            .map(|p| p.into())
            .or_else(|| {
                // Sky: a point on the ray as far as the farthest pair, so it can still be a target.
                let reach = self
                    .session
                    .scene
                    .pairs
                    .iter()
                    .map(|p| (p.pair.destination() - cam.position()).norm())
                    .fold(500.0, f64::max);
                let p = cam.position() + d * reach;
                (p.y >= 0.0).then(|| p.into())
            })
    }

    fn view_key(&self, size: [usize; 2]) -> u64 {
        use std::hash::{Hash, Hasher};
        let mut h = std::collections::hash_map::DefaultHasher::new();
        for v in self
            .session
            .scene
            .params
            .iter()
            .chain(&self.camera.position)
            .chain(&self.camera.look_at)
        {
            v.to_bits().hash(&mut h);
        }
        self.camera.fov_y_deg.to_bits().hash(&mut h);
        (self.mode as u8).hash(&mut h);
        size.hash(&mut h);
        h.finish()
    }

    /// Lets the curved view run on the GPU of eframe's wgpu renderer.
    pub fn use_gpu(&mut self, state: egui_wgpu::RenderState) {
        let march = mirage_gpu::March::new(&state.device);
        let raster = mirage_gpu::Raster::new(&state.device);
        self.gpu = Some(GpuView {
            state,
            march,
            output: None,
            raster,
            world: None,
            straight: None,
            shown: None,
        });
    }

    /// Whether the viewport currently draws on the GPU.
    pub fn on_gpu(&self) -> bool {
        self.gpu.as_ref().is_some_and(|gpu| {
            gpu.world
                .as_ref()
                .is_none_or(|(w, on_gpu)| !Arc::ptr_eq(w, &self.world) || on_gpu.is_some())
        }) && mirage_gpu::GpuField::supports(&self.session.scene.field)
    }

    /// The view by the GPU: the straight view rasterized whenever the camera (or the view's
    /// size) changes, then the march through the field over it whenever either or the field
    /// changes.
    fn render_gpu(&mut self, ctx: &egui::Context, rect: Rect) -> Option<egui::TextureId> {
        let s = &self.session.scene;
        let field = mirage_gpu::GpuField::new(&s.field, &s.params)?;
        let [width, height] = pixel_size(ctx, rect);
        let cam = Camera {
            width,
            height,
            ..self.camera
        };
        let gpu = self.gpu.as_mut()?;
        let (device, queue) = (&gpu.state.device, &gpu.state.queue);
        if gpu
            .world
            .as_ref()
            .is_none_or(|(w, _)| !Arc::ptr_eq(w, &self.world))
        {
            gpu.world = Some((
                self.world.clone(),
                mirage_gpu::GpuWorld::new(device, queue, &self.world),
            ));
            gpu.straight = None;
        }
        if gpu.straight != Some(cam) {
            let (_, world) = gpu.world.as_ref()?;
            let world = world.as_ref()?;
            let view = gpu.raster.draw(
                device,
                queue,
                world,
                &cam,
                s.settings.ground,
                s.settings.s_max_m,
            );
            gpu.march.set_straight(&view);
            gpu.straight = Some(cam);
            gpu.shown = None;
        }
        let size = [cam.width as usize, cam.height as usize];
        if gpu.output.as_ref().is_none_or(|o| o.2 != size) {
            let texture = mirage_gpu::March::output(device, cam.width, cam.height);
            let view = texture.create_view(&Default::default());
            let mut renderer = gpu.state.renderer.write();
            if let Some((_, old, _)) = gpu.output.take() {
                renderer.free_texture(&old);
            }
            let id = renderer.register_native_texture(
                device,
                &view,
                egui_wgpu::wgpu::FilterMode::Linear,
            );
            gpu.output = Some((texture, id, size));
            gpu.shown = None;
        }
        let (texture, id, _) = gpu.output.as_ref()?;
        let key = (field.clone(), self.mode);
        if gpu.shown.as_ref() != Some(&key) {
            let straight_columns = match self.mode {
                ViewMode::Straight => cam.width,
                ViewMode::Split => cam.width / 2,
                ViewMode::Curved => 0,
            };
            gpu.march
                .run(
                    device,
                    &gpu.state.queue,
                    &mirage_gpu::Job {
                        field: &field,
                        ground: s.settings.ground,
                        s_max_m: s.settings.s_max_m,
                        straight_columns,
                        write_aov: false,
                    },
                    texture,
                )
                .ok()?;
            gpu.shown = Some(key);
        }
        Some(*id)
    }

    /// Keeps the viewport texture current: renders off the UI thread (one render in flight;
    /// when it lands and the view has changed meanwhile, the next starts), so dragging and
    /// solving never wait for the picture.
    fn render_view(&mut self, ctx: &egui::Context, rect: Rect) {
        if let Some((rx, _, _)) = &self.rendering
            && let Ok(Preview { key, size, rgba }) = rx.try_recv()
        {
            let image = egui::ColorImage::from_rgba_unmultiplied(size, &rgba);
            match &mut self.texture {
                Some(t) => t.set(image, egui::TextureOptions::LINEAR),
                None => {
                    self.texture =
                        Some(ctx.load_texture("viewport", image, egui::TextureOptions::LINEAR))
                }
            }
            self.rendered = Some(key);
            self.rendering = None;
        }
        let full = pixel_size(ctx, rect).map(|n| n as usize);
        let quarter = [(full[0] / 4).max(16), (full[1] / 4).max(9)];
        let (key_quarter, key_full) = (self.view_key(quarter), self.view_key(full));
        self.wanted = Some(key_full);
        if self.rendered == Some(key_full) {
            return;
        }
        ctx.request_repaint();
        match &self.rendering {
            // A full-resolution picture of a view that has changed since: drop it, so that the
            // new view's preview need not wait.
            Some((_, in_flight, Some(cancel))) if *in_flight != key_full => {
                cancel.store(true, Ordering::Relaxed);
                self.rendering = None;
            }
            Some(_) => return,
            None => {}
        }
        // A quarter-resolution preview first, the full picture once the view rests.
        let (size, key) = if self.rendered == Some(key_quarter) {
            (full, key_full)
        } else {
            (quarter, key_quarter)
        };
        let cancel = Arc::new(AtomicBool::new(false));
        let cam = Camera {
            width: size[0] as u32,
            height: size[1] as u32,
            ..self.camera
        };
        let s = &self.session.scene;
        let (world, field, params, settings, mode) = (
            self.world.clone(),
            s.field.clone(),
            s.params.clone(),
            s.settings,
            self.mode,
        );
        let (tx, rx) = channel();
        let repaint = ctx.clone();
        let stop = cancel.clone();
        std::thread::spawn(move || {
            let frame = |straight| {
                Renderer::new(&world, &field, &params, settings, cam, straight)
                    .render_unless(Aovs::default(), &|_| {}, &stop)
                    .map(|f| f.color)
            };
            let pixels = match mode {
                ViewMode::Straight => frame(true),
                ViewMode::Curved => frame(false),
                ViewMode::Split => frame(true).zip(frame(false)).map(|(a, b)| {
                    a.iter()
                        .zip(&b)
                        .enumerate()
                        .map(|(i, (l, r))| if i % size[0] < size[0] / 2 { *l } else { *r })
                        .collect()
                }),
            };
            let Some(pixels) = pixels else { return };
            let rgba: Vec<u8> = mirage_render::image_io::to_srgba8(&pixels);
            if tx.send(Preview { key, size, rgba }).is_ok() {
                repaint.request_repaint();
            }
        });
        self.rendering = Some((rx, key, (size == full).then_some(cancel)));
    }

    /// Orbit, pan, zoom and fly.
    fn navigate(&mut self, ui: &egui::Ui, response: &egui::Response) {
        let eye = Vector3::from(self.camera.position);
        let target = Vector3::from(self.camera.look_at);
        let mut offset = eye - target;
        if response.dragged_by(egui::PointerButton::Secondary) {
            let d = response.drag_delta();
            let r = offset.norm();
            let yaw = -d.x as f64 * 0.005;
            let pitch = (offset.y / r).asin() + d.y as f64 * 0.005;
            let horizontal = Vector3::new(offset.x, 0.0, offset.z).norm();
            let (cy, sy) = (yaw.cos(), yaw.sin());
            let (x, z) = (offset.x * cy - offset.z * sy, offset.x * sy + offset.z * cy);
            let pitch = pitch.clamp(-1.4, 1.4);
            let scale = if horizontal > 0.0 {
                r * pitch.cos() / horizontal
            } else {
                1.0
            };
            offset = Vector3::new(x * scale, r * pitch.sin(), z * scale);
        }
        let (fwd, right, up) = self.camera.basis();
        let mut shift = Vector3::zeros();
        if response.dragged_by(egui::PointerButton::Middle) {
            let d = response.drag_delta();
            let k = offset.norm() / self.camera.focal_px().max(1.0) * 4.0;
            shift += (-right * d.x as f64 + up * d.y as f64) * k;
        }
        if response.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y) as f64;
            if scroll != 0.0 {
                offset *= (-scroll * 0.002).exp();
            }
        }
        let step = offset.norm() * 0.02;
        ui.input(|i| {
            let keys = [
                (Key::W, fwd),
                (Key::S, -fwd),
                (Key::D, right),
                (Key::A, -right),
                (Key::E, up),
                (Key::Q, -up),
            ];
            for (k, dir) in keys {
                if i.key_down(k) && !i.modifiers.any() {
                    shift += dir * step;
                }
            }
        });
        let new_target = target + shift;
        let mut new_eye = new_target + offset;
        new_eye.y = new_eye.y.max(0.01);
        if new_eye != eye || new_target != target {
            self.camera.position = new_eye.into();
            self.camera.look_at = new_target.into();
        }
    }

    fn viewport(&mut self, ui: &mut egui::Ui) {
        let (rect, response) = ui.allocate_exact_size(ui.available_size(), Sense::click_and_drag());
        self.viewport = Some(rect);
        if !self.on_gpu() {
            self.render_view(ui.ctx(), rect);
        }
        let gpu_texture = if self.on_gpu() {
            self.render_gpu(ui.ctx(), rect)
        } else {
            None
        };
        if let Some(id) = gpu_texture {
            ui.painter().image(
                id,
                rect,
                Rect::from_min_max(Pos2::ZERO, Pos2::new(1.0, 1.0)),
                Color32::WHITE,
            );
        } else if let Some(t) = &self.texture {
            ui.painter().image(
                t.id(),
                rect,
                Rect::from_min_max(Pos2::ZERO, Pos2::new(1.0, 1.0)),
                Color32::WHITE,
            );
        }
        let cam = self.view_camera(rect);
        let to_screen = |p: &Vector3<f64>| {
            cam.project(p)
                .map(|[x, y]| Pos2::new(rect.left() + x as f32, rect.top() + y as f32))
        };
        let painter = ui.painter_at(rect);
        let reports = &self.session.reports;
        for (i, p) in self.session.scene.pairs.iter().enumerate() {
            let (src, dst) = (p.pair.source(), p.pair.destination());
            if self.show.traces
                && let Ok(path) = self
                    .session
                    .scene
                    .problem()
                    .trace_pair::<f64>(&self.session.scene.params, i)
            {
                let reach = mirage_core::pairs::closest_point(&path, &src).s_m;
                let pts: Vec<Pos2> = path
                    .samples
                    .iter()
                    .filter(|s| s.s_m <= reach)
                    .filter_map(|s| to_screen(&s.x))
                    .collect();
                painter.add(egui::Shape::line(pts, Stroke::new(2.0, LIGHT_TRACE)));
            }
            if let Some(d) = to_screen(&dst) {
                if self.show.sight {
                    painter.circle_stroke(d, 11.0, Stroke::new(1.5, LINE_OF_SIGHT));
                }
                if self.show.destinations {
                    painter.line_segment(
                        [d - Vec2::new(8.0, 0.0), d + Vec2::new(8.0, 0.0)],
                        Stroke::new(2.0, DESTINATION),
                    );
                    painter.line_segment(
                        [d - Vec2::new(0.0, 8.0), d + Vec2::new(0.0, 8.0)],
                        Stroke::new(2.0, DESTINATION),
                    );
                }
                if reports.get(i).is_some_and(|r| !r.met) {
                    painter.circle_stroke(d, 16.0, Stroke::new(2.5, UNMET));
                }
            }
            if self.show.sources
                && let Some(s) = to_screen(&src)
            {
                painter.rect_stroke(
                    Rect::from_center_size(s, Vec2::splat(11.0)),
                    0.0,
                    Stroke::new(2.0, SOURCE),
                    egui::StrokeKind::Middle,
                );
            }
        }
        if let Some(d) = self
            .session
            .pending
            .and_then(|p| to_screen(&Vector3::from(p)))
        {
            painter.circle_stroke(d, 6.0, Stroke::new(2.0, DESTINATION));
        }
        if self.mode == ViewMode::Split {
            painter.line_segment(
                [rect.center_top(), rect.center_bottom()],
                Stroke::new(1.0, Color32::WHITE),
            );
        }
        self.navigate(ui, &response);
        let shift = ui.input(|i| i.modifiers.shift);
        // A press near a marker grabs it; a click elsewhere places a point.
        if response.drag_started_by(egui::PointerButton::Primary)
            && let Some(pos) = response.interact_pointer_pos()
        {
            self.grab = self
                .session
                .scene
                .pairs
                .iter()
                .enumerate()
                .find_map(|(i, p)| {
                    let near =
                        |x: &Vector3<f64>| to_screen(x).is_some_and(|q| q.distance(pos) < 10.0);
                    if near(&p.pair.destination()) {
                        Some(Grab {
                            pair: i,
                            source_end: false,
                        })
                    } else if near(&p.pair.source()) {
                        Some(Grab {
                            pair: i,
                            source_end: true,
                        })
                    } else {
                        None
                    }
                });
            if let Some(g) = self.grab
                && let Some(to) = self.pick(rect, pos)
            {
                self.session.move_point(g.pair, g.source_end, to, true);
            }
        } else if let (Some(g), true) =
            (self.grab, response.dragged_by(egui::PointerButton::Primary))
        {
            if response.drag_delta() != Vec2::ZERO
                && let Some(to) = response
                    .interact_pointer_pos()
                    .and_then(|pos| self.pick(rect, pos))
            {
                self.session.move_point(g.pair, g.source_end, to, false);
            }
        } else if response.clicked()
            && let Some(pos) = response.interact_pointer_pos()
            && let Some(point) = self.pick(rect, pos)
        {
            self.session.click(point, shift);
        }
        if response.drag_stopped() {
            self.grab = None;
        }
    }

    fn toolbar(&mut self, ui: &mut egui::Ui) {
        ui.horizontal_wrapped(|ui| {
            let label = ui.label("Scene file:");
            ui.add(egui::TextEdit::singleline(&mut self.path_text).desired_width(260.0))
                .labelled_by(label.id);
            if ui.button("Open").clicked() {
                self.open(PathBuf::from(&self.path_text), false);
            }
            if ui.button("Save").clicked() && !self.path_text.is_empty() {
                self.save(PathBuf::from(&self.path_text));
            }
            let label = ui.label("Export to:");
            ui.add(egui::TextEdit::singleline(&mut self.export_text).desired_width(120.0))
                .labelled_by(label.id);
            if ui.button("Export").clicked() {
                self.export(PathBuf::from(&self.export_text));
            }
            ui.menu_button("Recent", |ui| {
                for p in self.recent.clone() {
                    if ui.button(p.display().to_string()).clicked() {
                        self.open(p, false);
                        ui.close();
                    }
                }
            });
            ui.separator();
            if ui
                .add_enabled(self.session.can_undo(), egui::Button::new("Undo"))
                .clicked()
            {
                self.session.undo();
            }
            if ui
                .add_enabled(self.session.can_redo(), egui::Button::new("Redo"))
                .clicked()
            {
                self.session.redo();
            }
            ui.separator();
            ui.selectable_value(&mut self.mode, ViewMode::Straight, "Straight");
            ui.selectable_value(&mut self.mode, ViewMode::Curved, "Curved");
            ui.selectable_value(&mut self.mode, ViewMode::Split, "Split");
            let mut cameras = vec!["main".to_string()];
            cameras.extend(
                self.session
                    .scene
                    .geometry
                    .cameras
                    .iter()
                    .map(|c| c.name.clone()),
            );
            ui.menu_button("Camera", |ui| {
                for name in cameras {
                    if ui.button(&name).clicked() {
                        if let Some(c) = self.session.scene.named_camera(&name) {
                            self.camera = c;
                        }
                        ui.close();
                    }
                }
            });
            if ui.button("Reset view").clicked() {
                self.camera = self.session.scene.camera;
            }
            ui.separator();
            if ui.button("Solve").clicked() {
                self.session.solve();
            }
            let status = match &self.session.status {
                SolveStatus::Idle => "idle".to_string(),
                SolveStatus::Running {
                    iterations,
                    starts,
                    max_residual_m,
                } => format!(
                    "solving: start {starts}, iteration {iterations}, worst {max_residual_m:.2e} m"
                ),
                SolveStatus::Finished { termination } => format!("solved: {termination:?}"),
                SolveStatus::Failed(e) => format!("solve failed: {e}"),
            };
            ui.label(status);
            ui.label(if self.on_gpu() {
                "· viewport: GPU"
            } else {
                "· viewport: CPU"
            });
        });
    }

    fn side_panel(&mut self, ui: &mut egui::Ui) {
        ui.heading("Pairs");
        ui.label(match (self.session.placing, self.session.pending) {
            (Placing::Source, Some(_)) => "Click the source (Enter: make it an anchor)",
            _ => "Click a destination (Shift-click: anchor)",
        });
        let mut delete = None;
        let px: Vec<(bool, f64)> = self
            .session
            .reports
            .iter()
            .map(|r| (r.met, r.residual_px))
            .collect();
        for (i, p) in self.session.scene.pairs.iter().enumerate() {
            ui.horizontal(|ui| {
                let name = p.name.clone().unwrap_or_else(|| format!("pair {i}"));
                let kind = if p.pair.is_anchor() { " (anchor)" } else { "" };
                let (met, residual) = px.get(i).copied().unwrap_or((true, 0.0));
                let text = egui::RichText::new(format!("{name}{kind}: {residual:.2} px"));
                ui.label(if met { text } else { text.color(UNMET) });
                if ui
                    .small_button("Delete")
                    .on_hover_text("Delete this pair")
                    .clicked()
                {
                    delete = Some(i);
                }
            });
        }
        if let Some(i) = delete {
            self.session.delete_pair(i);
        }
        if let Some(d) = &self.session.diagnosis {
            for m in &d.messages {
                ui.colored_label(UNMET, m);
            }
        }
        ui.separator();
        ui.heading("Markers");
        ui.horizontal_wrapped(|ui| {
            ui.checkbox(&mut self.show.destinations, "destinations");
            ui.checkbox(&mut self.show.sources, "sources");
            ui.checkbox(&mut self.show.sight, "lines of sight");
            ui.checkbox(&mut self.show.traces, "light traces");
        });
        ui.separator();
        ui.heading(format!("Field: {}", self.session.scene.field.model.name()));
        let specs = self.session.scene.field.param_specs();
        for (i, spec) in specs.iter().enumerate() {
            let mut v = self.session.scene.params[i];
            let (lo, hi) = (self.session.scene.lower[i], self.session.scene.upper[i]);
            let r = ui.add(
                egui::Slider::new(&mut v, lo..=hi)
                    .text(&spec.name)
                    .logarithmic(lo > 0.0 && hi / lo > 100.0),
            );
            if r.changed() {
                self.session
                    .set_param(i, v, r.drag_started() || !r.dragged());
            }
        }
        ui.separator();
        self.profile_plot(ui);
    }

    /// `n(h)` (thesis Fig. 4.2) and, for APM, the temperature.
    fn profile_plot(&self, ui: &mut egui::Ui) {
        let scene = &self.session.scene;
        let top = scene
            .pairs
            .iter()
            .flat_map(|p| [p.pair.source[1], p.pair.destination[1]])
            .fold(10.0, f64::max)
            * 1.5;
        let samples: Vec<(f64, f64)> = (0..=120)
            .map(|k| {
                let h = top * k as f64 / 120.0;
                (h, scene.field.altitude_index(&scene.params, h).0)
            })
            .collect();
        ui.label("n(h): (n − 1)·10⁶ against height");
        self.curve(
            ui,
            &samples
                .iter()
                .map(|&(h, n)| (h, (n - 1.0) * 1e6))
                .collect::<Vec<_>>(),
            Color32::LIGHT_GRAY,
            top,
        );
        if let Model::Apm(apm) = &scene.field.model {
            ui.label("T(h): temperature (K) against height");
            let t: Vec<(f64, f64)> = samples
                .iter()
                .map(|&(h, _)| (h, apm.temperature(&scene.params, h).0))
                .collect();
            self.curve(ui, &t, Color32::from_rgb(240, 120, 80), top);
        }
    }

    fn curve(&self, ui: &mut egui::Ui, pts: &[(f64, f64)], colour: Color32, top: f64) {
        let (rect, _) =
            ui.allocate_exact_size(Vec2::new(ui.available_width(), 140.0), Sense::hover());
        let painter = ui.painter_at(rect);
        painter.rect_filled(rect, 2.0, Color32::from_gray(25));
        let (lo, hi) = pts.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, p| {
            (a.0.min(p.1), a.1.max(p.1))
        });
        let span = (hi - lo).max(1e-9);
        let line: Vec<Pos2> = pts
            .iter()
            .map(|&(h, v)| {
                Pos2::new(
                    rect.left() + 4.0 + ((v - lo) / span) as f32 * (rect.width() - 8.0),
                    rect.bottom() - 4.0 - (h / top) as f32 * (rect.height() - 8.0),
                )
            })
            .collect();
        painter.add(egui::Shape::line(line, Stroke::new(1.5, colour)));
        painter.text(
            rect.left_top() + Vec2::new(4.0, 2.0),
            egui::Align2::LEFT_TOP,
            format!("{top:.0} m"),
            egui::FontId::monospace(10.0),
            Color32::GRAY,
        );
        painter.text(
            rect.right_bottom() - Vec2::new(4.0, 2.0),
            egui::Align2::RIGHT_BOTTOM,
            format!("{lo:.2} … {hi:.2}"),
            egui::FontId::monospace(10.0),
            Color32::GRAY,
        );
    }

    fn dialogs(&mut self, ui: &mut egui::Ui) {
        if let Some(e) = self.error.clone() {
            egui::Window::new("Error")
                .collapsible(false)
                .show(ui.ctx(), |ui| {
                    ui.label(e);
                    if ui.button("OK").clicked() {
                        self.error = None;
                    }
                });
        }
        if self.confirm == Some(Pending::Quit) {
            egui::Window::new("Quit")
                .collapsible(false)
                .show(ui.ctx(), |ui| {
                    ui.label("The scene has unsaved changes. Quit without saving?");
                    ui.horizontal(|ui| {
                        if ui.button("Quit without saving").clicked() {
                            self.confirm = None;
                            self.quitting = true;
                            ui.ctx().send_viewport_cmd(egui::ViewportCommand::Close);
                        }
                        if ui.button("Keep editing").clicked() {
                            self.confirm = None;
                        }
                    });
                });
        }
        if let Some(Pending::Open(path)) = self.confirm.clone() {
            egui::Window::new("Unsaved changes")
                .collapsible(false)
                .show(ui.ctx(), |ui| {
                    ui.label("The scene has unsaved changes. Discard them?");
                    ui.horizontal(|ui| {
                        if ui.button("Discard").clicked() {
                            self.confirm = None;
                            self.open(path, true);
                        }
                        if ui.button("Cancel").clicked() {
                            self.confirm = None;
                        }
                    });
                });
        }
    }

    fn keys(&mut self, ui: &egui::Ui) {
        let (enter, undo, redo, source) = ui.input(|i| {
            let cmd = i.modifiers.command;
            (
                i.key_pressed(Key::Enter),
                cmd && !i.modifiers.shift && i.key_pressed(Key::Z),
                cmd && (i.key_pressed(Key::Y) || (i.modifiers.shift && i.key_pressed(Key::Z))),
                i.modifiers.alt && i.key_pressed(Key::S),
            )
        });
        if enter {
            self.session.finalize();
        }
        if source && self.session.pending.is_some() {
            self.session.placing = Placing::Source;
        }
        if undo {
            self.session.undo();
        }
        if redo {
            self.session.redo();
        }
    }

    /// The whole editor inside `ui`.
    pub fn ui(&mut self, ui: &mut egui::Ui) {
        if self.session.poll() || self.session.solving() {
            ui.ctx().request_repaint();
        }
        self.keys(ui);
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
        egui::CentralPanel::default().show(ui, |ui| self.viewport(ui));
        self.dialogs(ui);
    }

    /// Whether the viewport shows the current view, with no solve or render pending.
    pub fn settled(&self) -> bool {
        if self.session.solving() {
            return false;
        }
        match &self.gpu {
            Some(gpu) if self.on_gpu() => gpu.straight.is_some() && gpu.shown.is_some(),
            _ => self.rendering.is_none() && self.wanted.is_some() && self.rendered == self.wanted,
        }
    }

    /// Whether the quit prompt is up.
    pub fn asking_to_quit(&self) -> bool {
        self.confirm == Some(Pending::Quit)
    }

    /// Where the viewport was drawn last frame.
    pub fn viewport_rect(&self) -> Option<Rect> {
        self.viewport
    }

    /// The size in pixels of the CPU viewport's picture, once there is one.
    pub fn picture_size(&self) -> Option<[usize; 2]> {
        self.texture.as_ref().map(|t| t.size())
    }

    /// What a viewport position shows (tests and tools).
    pub fn outcome_at(&self, rect: Rect, pos: Pos2) -> Outcome {
        let cam = self.view_camera(rect);
        let d = cam.direction((pos.x - rect.left()) as f64, (pos.y - rect.top()) as f64);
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
