//! The editor driven headless through egui's own harness: clicks, keys, buttons, files.
#![allow(clippy::unwrap_used)]

use egui::{Pos2, Rect, Vec2};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use mirage_edit::app::{Editor, ViewMode};
use nalgebra::Vector3;

fn editor(name: &str) -> Editor {
    let mut scene = mirage_render::demo::scene(name).unwrap();
    scene.pairs.clear();
    Editor::new(scene, None).unwrap()
}

fn harness(e: Editor) -> Harness<'static, Editor> {
    let mut h = Harness::builder()
        .with_size(Vec2::new(1400.0, 820.0))
        .build_ui_state(|ui, e: &mut Editor| e.ui(ui), e);
    h.run_steps(2);
    h
}

fn screen(e: &Editor, rect: Rect, p: [f64; 3]) -> Pos2 {
    let cam = mirage_core::camera::Camera {
        width: rect.width() as u32,
        height: rect.height() as u32,
        ..e.camera
    };
    let [x, y] = cam.project(&Vector3::from(p)).unwrap();
    Pos2::new(rect.left() + x as f32, rect.top() + y as f32)
}

fn click(h: &mut Harness<'static, Editor>, pos: Pos2) {
    h.drag_at(pos);
    h.step();
    h.drop_at(pos);
    h.run_steps(2);
}

fn settle(h: &mut Harness<'static, Editor>) {
    h.state_mut().session.wait();
    h.run_steps(3);
}

#[test]
fn clicks_add_a_pair_the_solve_meets_and_undo_redo_work() {
    let mut h = harness(editor("sea"));
    let rect = h.state().viewport_rect().unwrap();
    // The ship's superstructure face, seen straight, and a point above it in the sky.
    let src = screen(h.state(), rect, [0.0, 8.0, 3000.0]);
    let dst = src - Vec2::new(0.0, 40.0);
    click(&mut h, dst);
    assert!(h.state().session.pending.is_some());
    click(&mut h, src);
    assert_eq!(h.state().session.scene.pairs.len(), 1);
    settle(&mut h);
    let pair = h.state().session.scene.pairs[0].pair;
    assert!(
        (pair.source[2] - 3000.0).abs() < 1e-3,
        "the source is on the ship's face: {:?}",
        pair.source
    );
    assert!(
        h.state().session.reports[0].met,
        "{:?}",
        h.state().session.reports
    );
    // The residual label is shown in pixels.
    h.get_by_label_contains("pair 0: 0.00 px");
    h.get_by_label("Undo").click();
    h.run_steps(2);
    assert!(h.state().session.scene.pairs.is_empty());
    h.get_by_label("Redo").click();
    h.run_steps(2);
    assert_eq!(h.state().session.scene.pairs.len(), 1);
    // Shift-click: an anchor in one click.
    h.event_modifiers(
        egui::Event::PointerButton {
            pos: screen(h.state(), rect, [0.0, 1.0, 1200.0]),
            button: egui::PointerButton::Primary,
            pressed: true,
            modifiers: egui::Modifiers::SHIFT,
        },
        egui::Modifiers::SHIFT,
    );
    h.event_modifiers(
        egui::Event::PointerButton {
            pos: screen(h.state(), rect, [0.0, 1.0, 1200.0]),
            button: egui::PointerButton::Primary,
            pressed: false,
            modifiers: egui::Modifiers::SHIFT,
        },
        egui::Modifiers::SHIFT,
    );
    h.run_steps(2);
    let pairs = &h.state().session.scene.pairs;
    assert_eq!(pairs.len(), 2);
    assert!(pairs[1].pair.is_anchor());
}

#[test]
fn saving_and_opening_round_trips_and_a_bad_file_keeps_the_session() {
    let dir = tempfile::tempdir().unwrap();
    let mut e = editor("road");
    e.session.add_pair([0.0, 1.1, 600.0], [0.0, 0.15, 300.0]);
    e.session.wait();
    let path = dir.path().join("saved.toml");
    e.path_text = path.display().to_string();
    let mut h = harness(e);
    h.get_by_label("Save").click();
    h.run_steps(2);
    assert!(path.exists() && !h.state().session.dirty);
    let saved_params = h.state().session.scene.params.clone();
    // Change something, then reopen the saved file, discarding the change.
    h.state_mut().session.delete_pair(0);
    h.state_mut().session.wait();
    h.get_by_label("Open").click();
    h.run_steps(2);
    h.get_by_label("Discard").click();
    h.run_steps(2);
    assert_eq!(h.state().session.scene.pairs.len(), 1);
    assert_eq!(h.state().session.scene.params, saved_params);
    // A malformed scene shows an error and changes nothing.
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "[camera]\nposition = [0, 1\n").unwrap();
    h.state_mut().path_text = bad.display().to_string();
    h.get_by_label("Open").click();
    h.run_steps(2);
    h.get_by_label_contains("bad.toml:2");
    assert_eq!(h.state().session.scene.pairs.len(), 1);
    h.get_by_label("OK").click();
    h.run_steps(2);
    assert!(h.state().error.is_none());
    // So does a scene whose mesh is missing.
    let text = std::fs::read_to_string(&path).unwrap();
    let missing = dir.path().join("missing-mesh.toml");
    std::fs::write(
        &missing,
        format!("{text}\n[[meshes]]\npath = \"nope.obj\"\n"),
    )
    .unwrap();
    h.state_mut().path_text = missing.display().to_string();
    h.get_by_label("Open").click();
    h.run_steps(2);
    h.get_by_label_contains("nope.obj");
    assert_eq!(h.state().session.scene.pairs.len(), 1);
    h.get_by_label("OK").click();
    h.run_steps(2);
    // Export the view with its STMap.
    let view = dir.path().join("view.exr");
    h.state_mut().export_text = view.display().to_string();
    h.get_by_label("Export").click();
    h.run_steps(2);
    assert!(
        view.exists() && dir.path().join("view.stmap.exr").exists(),
        "{:?}",
        h.state().error
    );
}

#[test]
fn view_modes_and_sliders_follow_at_once() {
    let mut h = harness(editor("flat"));
    h.get_by_label("Split").click();
    h.run_steps(2);
    assert_eq!(h.state().mode, ViewMode::Split);
    let before = h.state().session.scene.params.clone();
    h.state_mut().session.set_param(7, before[7] * 2.0, true);
    h.run_steps(2);
    assert_ne!(h.state().session.scene.params, before);
    h.get_by_label("Undo").click();
    h.run_steps(2);
    assert_eq!(h.state().session.scene.params, before);
}

#[test]
fn closing_with_unsaved_changes_asks_first() {
    let mut e = editor("sea");
    e.session.add_pair([0.0, 1.0, 1200.0], [0.0, 1.0, 1200.0]);
    let mut h = harness(e);
    h.input_mut()
        .viewports
        .entry(egui::ViewportId::ROOT)
        .or_default()
        .events
        .push(egui::ViewportEvent::Close);
    h.run_steps(2);
    assert!(h.state().asking_to_quit());
    h.get_by_label("Keep editing").click();
    h.run_steps(2);
    assert!(!h.state().asking_to_quit());
}

#[test]
fn recent_files_are_kept_between_runs() {
    let dir = tempfile::tempdir().unwrap();
    let list = dir.path().join("config/recent.txt");
    let saved = dir.path().join("a.toml");
    let mut e = editor("sea");
    e.remember_recent_in(list.clone());
    e.save(saved.clone());
    assert!(e.error.is_none(), "{:?}", e.error);
    let mut next = editor("road");
    next.remember_recent_in(list);
    assert_eq!(next.recent.first(), Some(&saved));
}

#[test]
fn the_editor_window_matches_its_snapshot() {
    let scene = mirage_render::demo::scene("sea").unwrap();
    let mut h = harness(Editor::new(scene, None).unwrap());
    for _ in 0..4000 {
        h.state_mut().session.wait();
        h.run_steps(1);
        if h.state().settled() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    assert!(h.state().settled(), "the view never settled");
    // Settled means the full-resolution picture, not the quarter-resolution preview.
    let rect = h.state().viewport_rect().unwrap();
    assert_eq!(
        h.state().picture_size(),
        Some([rect.width() as usize, rect.height() as usize])
    );
    h.run_steps(2);
    // Rendered by wgpu (lavapipe in CI); accept a deliberate change with scripts/accept-golden.sh.
    h.snapshot("sea_editor");
}

#[test]
fn the_play_toggle_runs_the_shimmer_and_the_view_follows() {
    let mut h = harness(editor("road"));
    assert!(h.state().session.scene.field.turbulence.is_some());
    assert_eq!(h.state().time_s, 0.0);
    // The toggle is there for a shimmering scene; clicking it plays.
    h.get_by_label("Play shimmer").click();
    h.run_steps(4);
    assert!(h.state().playing);
    let t = h.state().time_s;
    assert!(t > 0.0, "{t}");
    // The view is redrawn for the new time: its key moved on, and the CPU renders it.
    let rect = h.state().viewport_rect().unwrap();
    let size = [rect.width() as usize, rect.height() as usize];
    let key = h.state().view_key(size);
    h.run_steps(2);
    assert!(h.state().time_s > t);
    assert_ne!(h.state().view_key(size), key);
    assert!(!h.state().on_gpu());
    // Stopped, time stands.
    h.get_by_label("Play shimmer").click();
    h.run_steps(2);
    let stopped = h.state().time_s;
    h.run_steps(3);
    assert_eq!(h.state().time_s, stopped);
}
