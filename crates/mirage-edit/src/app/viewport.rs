//! The viewport: its rectangle, the picture in it (by the GPU or the CPU), the markers over
//! it, and the pointer: navigation, grabbing and dragging markers, clicking points.

use super::{Editor, ViewMode};
use egui::{Color32, Key, Pos2, Rect, Sense, Stroke, Vec2};
use mirage_core::camera::Camera;
use mirage_render::render::Renderer;
use nalgebra::Vector3;

/// Where the viewport is and what the pointer holds in it.
#[derive(Default)]
pub(super) struct Viewport {
    /// Where the viewport was drawn last frame.
    pub(super) rect: Option<Rect>,
    grab: Option<Grab>,
}

/// Which marker a drag holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Grab {
    pair: usize,
    source_end: bool,
}

/// The viewport's size in physical pixels (within what a picture may be).
pub(super) fn pixel_size(ctx: &egui::Context, rect: Rect) -> [u32; 2] {
    let ppp = ctx.pixels_per_point();
    [
        ((rect.width() * ppp) as u32).clamp(16, 3840),
        ((rect.height() * ppp) as u32).clamp(9, 2160),
    ]
}

impl Editor {
    /// The camera sized to the viewport rectangle (in points); a plate's camera as it is,
    /// so that the viewport maps exactly onto the photograph's pixels.
    fn view_camera(&self, rect: Rect) -> Camera {
        if self.session.scene.plate.is_some() {
            return self.camera;
        }
        Camera {
            width: rect.width().max(1.0) as u32,
            height: rect.height().max(1.0) as u32,
            ..self.camera
        }
    }

    /// Image points of the view camera per viewport point, across and down.
    fn scale(cam: &Camera, rect: Rect) -> [f64; 2] {
        [
            cam.width as f64 / rect.width().max(1.0) as f64,
            cam.height as f64 / rect.height().max(1.0) as f64,
        ]
    }

    /// The camera sized to `rect` and the direction of its ray through `pos`.
    pub(super) fn ray(&self, rect: Rect, pos: Pos2) -> (Camera, Vector3<f64>) {
        let cam = self.view_camera(rect);
        let [sx, sy] = Editor::scale(&cam, rect);
        let d = cam.direction(
            (pos.x - rect.left()) as f64 * sx,
            (pos.y - rect.top()) as f64 * sy,
        );
        (cam, d)
    }

    /// Where the view camera `cam` shows image point `[x, y]` in `rect`.
    fn on_screen(cam: &Camera, rect: Rect, [x, y]: [f64; 2]) -> Pos2 {
        let [sx, sy] = Editor::scale(cam, rect);
        Pos2::new(rect.left() + (x / sx) as f32, rect.top() + (y / sy) as f32)
    }

    /// Where a plate's horizon is in the viewport: the straight line of sight ahead at the
    /// horizon's dip; `None` without a plate.
    fn horizon_row(&self, rect: Rect) -> Option<f32> {
        self.session.scene.plate.as_ref()?;
        let cam = self.view_camera(rect);
        let (forward, _, _) = cam.basis();
        let ahead = Vector3::new(forward.x, 0.0, forward.z).try_normalize(1e-9)?;
        let h = self.session.scene.field.earth.altitude(&cam.position());
        let dip = self.session.scene.field.earth.dip(h);
        let dir = ahead * dip.cos() - Vector3::y() * dip.sin();
        let p = cam.project(&(cam.position() + dir * 1e6))?;
        Some(Editor::on_screen(&cam, rect, p).y)
    }

    /// The world point under a viewport position: the straight ray's first hit (mesh or ground);
    /// on a plate only inside the photograph.
    fn pick(&self, rect: Rect, pos: Pos2) -> Option<[f64; 3]> {
        if self.session.scene.plate.is_some() && !rect.contains(pos) {
            return None;
        }
        let (cam, d) = self.ray(rect, pos);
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

    /// What the viewport's picture shows, at `size` pixels: equal keys, equal pictures.
    pub fn view_key(&self, size: [usize; 2]) -> u64 {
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
        self.time_s.to_bits().hash(&mut h);
        (self.mode as u8).hash(&mut h);
        size.hash(&mut h);
        h.finish()
    }

    /// The viewport filling `ui`: the picture, the markers over it, and the pointer. A
    /// plate's picture keeps the photograph's shape, centred in the space.
    pub(super) fn draw_viewport(&mut self, ui: &mut egui::Ui) {
        let (space, response) =
            ui.allocate_exact_size(ui.available_size(), Sense::click_and_drag());
        let rect = match &self.session.scene.plate {
            Some(p) => {
                let aspect = p.width as f32 / p.height as f32;
                let size = if space.width() / space.height() > aspect {
                    Vec2::new(space.height() * aspect, space.height())
                } else {
                    Vec2::new(space.width(), space.width() / aspect)
                };
                Rect::from_center_size(space.center(), size)
            }
            None => space,
        };
        self.viewport.rect = Some(rect);
        if !self.on_gpu() {
            self.render_view(ui.ctx(), rect);
        }
        let gpu_texture = if self.on_gpu() {
            self.render_gpu(ui.ctx(), rect)
        } else {
            None
        };
        if let Some(id) = gpu_texture.or(self.cpu.texture_id()) {
            ui.painter().image(
                id,
                rect,
                Rect::from_min_max(Pos2::ZERO, Pos2::new(1.0, 1.0)),
                Color32::WHITE,
            );
        }
        // Markers are placed and grabbed where this frame's camera shows them.
        let cam = self.view_camera(rect);
        let to_screen = |p: &Vector3<f64>| cam.project(p).map(|q| Editor::on_screen(&cam, rect, q));
        let painter = ui.painter_at(rect);
        self.paint_markers(&painter, &to_screen);
        if self.mode == ViewMode::Split {
            painter.line_segment(
                [rect.center_top(), rect.center_bottom()],
                Stroke::new(1.0, Color32::WHITE),
            );
        }
        if let Some(y) = self.horizon_row(rect) {
            painter.line_segment(
                [Pos2::new(rect.left(), y), Pos2::new(rect.right(), y)],
                Stroke::new(1.0, Color32::from_rgb(255, 200, 0)),
            );
        }
        // A plate's cards, outlined where they stand in the photograph.
        for card in self.session.scene.plate.iter().flat_map(|p| &p.cards) {
            let [l, t, r, b] = card.rect_px;
            let corner = |x, y| Editor::on_screen(&cam, rect, [x, y]);
            painter.rect_stroke(
                Rect::from_two_pos(corner(l, t), corner(r, b)),
                0.0,
                Stroke::new(1.0, Color32::from_rgb(255, 200, 0)),
                egui::StrokeKind::Middle,
            );
        }
        // A plate is seen from the camera that took it: no navigation.
        if self.session.scene.plate.is_none() {
            self.navigate(ui, &response);
        }
        self.pointer(ui, &response, rect, &to_screen);
    }

    /// The primary button: a press near a marker grabs it and a drag moves it; a click
    /// elsewhere places a point.
    fn pointer(
        &mut self,
        ui: &egui::Ui,
        response: &egui::Response,
        rect: Rect,
        to_screen: &impl Fn(&Vector3<f64>) -> Option<Pos2>,
    ) {
        let shift = ui.input(|i| i.modifiers.shift);
        if response.drag_started_by(egui::PointerButton::Primary)
            && let Some(pos) = response.interact_pointer_pos()
        {
            let near = |x: &Vector3<f64>| to_screen(x).is_some_and(|q| q.distance(pos) < 10.0);
            self.viewport.grab = self
                .session
                .scene
                .pairs
                .iter()
                .enumerate()
                .find_map(|(i, p)| {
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
            if let Some(g) = self.viewport.grab
                && let Some(to) = self.pick(rect, pos)
            {
                self.session.move_point(g.pair, g.source_end, to, true);
            }
        } else if let (Some(g), true) = (
            self.viewport.grab,
            response.dragged_by(egui::PointerButton::Primary),
        ) {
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
            self.viewport.grab = None;
        }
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
}
