//! The panels around the viewport: the toolbar (files, undo, view, solve), the side panel
//! (pairs, markers, sliders, the `n(h)` plot), the dialogs and the keyboard shortcuts.

use super::markers::{HELD, PLAUSIBLE, UNMET};
use super::{Editor, Pending, ViewMode};
use crate::state::{Placing, SolveStatus};
use egui::{Color32, Key, Pos2, Sense, Stroke, Vec2};
use std::path::PathBuf;

impl Editor {
    pub(super) fn toolbar(&mut self, ui: &mut egui::Ui) {
        ui.horizontal_wrapped(|ui| {
            let label = ui.label("Scene file:");
            ui.add(egui::TextEdit::singleline(&mut self.path_text).desired_width(260.0))
                .labelled_by(label.id);
            if ui
                .button("New")
                .on_hover_text("a new scene from this camera")
                .clicked()
            {
                self.new_scene(false);
            }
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
                self.session.solve_in_full();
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
                SolveStatus::Paused { max_residual_m } => format!(
                    "search paused at worst {max_residual_m:.2e} m: it goes on when you rest"
                ),
                SolveStatus::Failed(e) => format!("solve failed: {e}"),
            };
            ui.label(status);
            let physical = &self.session.physical;
            let (color, badge) = if !physical.plausible {
                (
                    UNMET,
                    format!("beyond physics: {}", physical.exceeded.join(", ")),
                )
            } else if !physical.binding.is_empty() {
                (
                    HELD,
                    format!("plausible · held back by {}", physical.binding.join(", ")),
                )
            } else {
                (PLAUSIBLE, "plausible".to_string())
            };
            ui.colored_label(color, badge)
                .on_hover_text(format!("physical reading: {}", physical.summary()));
            ui.label(if self.on_gpu() {
                "· viewport: GPU"
            } else {
                "· viewport: CPU"
            });
        });
    }

    pub(super) fn side_panel(&mut self, ui: &mut egui::Ui) {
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
                let text = if met { text } else { text.color(UNMET) };
                if ui
                    .selectable_label(self.selected == Some(i), text)
                    .on_hover_text("Select this pair (the timeline's Key button keys it)")
                    .clicked()
                {
                    self.selected = (self.selected != Some(i)).then_some(i);
                }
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
            self.selected = None;
        }
        if let Some(d) = &self.session.diagnosis {
            for m in &d.messages {
                ui.colored_label(UNMET, m);
            }
        }
        ui.separator();
        if self.session.scene.field.turbulence.is_some() {
            ui.checkbox(&mut self.playing, "Play shimmer")
                .on_hover_text("run the shimmer's time (drawn by the CPU renderer)");
            ui.separator();
        }
        if let Some((row, height)) = self.session.horizon() {
            ui.heading("Plate");
            let rows = self.session.scene.plate.as_ref().map_or(1, |p| p.height) as f64;
            let (mut r, mut h) = (row, height);
            let a = ui.add(egui::Slider::new(&mut r, 0.0..=rows).text("horizon row (px)"));
            let b = ui.add(
                egui::Slider::new(&mut h, 0.05..=500.0)
                    .logarithmic(true)
                    .text("camera height (m)"),
            );
            if a.changed() || b.changed() {
                let begin = [&a, &b].iter().any(|r| r.drag_started() || !r.dragged());
                self.session.set_horizon(r, h, begin);
            }
            ui.separator();
        }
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
        let physical = &self.session.physical;
        ui.label(format!(
            "Read as air (up to {:.0} m): {}",
            physical.top_m,
            physical.summary()
        ));
        ui.separator();
        self.profile_plot(ui);
    }

    /// The timeline: the frame shown (a slider over the shot), a tick at every key (bright
    /// for the selected pair's), Key for the selected pair at this frame, and Play, which
    /// solves the shot as a sequence and plays it at `[render] fps`.
    pub(super) fn timeline(&mut self, ui: &mut egui::Ui) {
        let (a, b) = self.session.shot.range();
        ui.horizontal(|ui| {
            let playing = self.playback.is_some();
            if ui
                .button(if playing { "Stop" } else { "Play" })
                .on_hover_text("Solve every frame of the shot and play it")
                .clicked()
            {
                self.toggle_playback();
            }
            let key = ui.add_enabled(self.selected.is_some(), egui::Button::new("Key"));
            if key
                .on_hover_text("Key the selected pair here, where the view has it")
                .clicked()
                && let Some(i) = self.selected
            {
                self.session.key_pair(i);
            }
            let mut frame = self.session.shot.frame;
            let width = (ui.available_width() - 110.0).max(120.0);
            ui.spacing_mut().slider_width = width;
            let slider = ui.add(egui::Slider::new(&mut frame, a..=b).text("frame"));
            // The keys as ticks over the slider's track.
            let rail = slider.rect.with_max_x(slider.rect.min.x + width);
            for (f, mine) in self.session.shot.key_ticks(self.selected) {
                let x = rail.min.x + rail.width() * (f - a) as f32 / (b - a).max(1) as f32;
                let colour = if mine { Color32::YELLOW } else { Color32::GRAY };
                ui.painter().line_segment(
                    [egui::pos2(x, rail.min.y), egui::pos2(x, rail.min.y + 5.0)],
                    egui::Stroke::new(2.0, colour),
                );
            }
            if slider.changed() {
                self.playback = None;
                self.session.set_frame(frame);
            }
        });
        if let Some(played) = &self.session.shot.solved {
            let met = match played.unmet {
                0 => "every frame met".to_string(),
                n => format!("{n} frames NOT met"),
            };
            let evenness = played.unevenness.map_or(String::new(), |u| {
                format!("; the field's largest step {u:.2}× its median")
            });
            ui.label(format!("sequence: {met}{evenness}"));
        }
    }

    /// Starts playback (solving the shot first) or stops it.
    pub fn toggle_playback(&mut self) {
        if self.playback.take().is_some() {
            return;
        }
        match self.session.solve_sequence() {
            Ok(()) => self.playback = Some(0.0),
            Err(e) => self.error = Some(format!("the shot could not be solved: {e}")),
        }
    }

    /// Moves playback on by `dt` seconds at the shot's frame rate, looping over the shot.
    pub(super) fn advance_playback(&mut self, dt: f64) {
        let Some(t) = self.playback.as_mut() else {
            return;
        };
        *t += dt * self.session.scene.geometry.fps;
        let steps = t.floor() as i64;
        if steps == 0 {
            return;
        }
        *t -= steps as f64;
        let (a, b) = self.session.shot.range();
        let next = a + (self.session.shot.frame + steps - a).rem_euclid(b - a + 1);
        self.session.set_frame(next);
    }

    /// `n(h)` (thesis Fig. 4.2) and, for models with one (APM, standard), the temperature.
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
        let t: Vec<(f64, f64)> = samples
            .iter()
            .filter_map(|&(h, _)| Some((h, scene.field.temperature(&scene.params, h)?)))
            .collect();
        if !t.is_empty() {
            ui.label("T(h): temperature (K) against height");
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

    pub(super) fn dialogs(&mut self, ui: &mut egui::Ui) {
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
        if let Some(pending @ (Pending::Open(_) | Pending::New)) = self.confirm.clone() {
            egui::Window::new("Unsaved changes")
                .collapsible(false)
                .show(ui.ctx(), |ui| {
                    ui.label("The scene has unsaved changes. Discard them?");
                    ui.horizontal(|ui| {
                        if ui.button("Discard").clicked() {
                            self.confirm = None;
                            match &pending {
                                Pending::Open(path) => self.open(path.clone(), true),
                                _ => self.new_scene(true),
                            }
                        }
                        if ui.button("Cancel").clicked() {
                            self.confirm = None;
                        }
                    });
                });
        }
    }

    pub(super) fn keys(&mut self, ui: &egui::Ui) {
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
}
