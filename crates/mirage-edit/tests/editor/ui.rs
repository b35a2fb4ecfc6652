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
    // The ship's superstructure face, seen straight, and a point 6 m above it in the sky.
    let src = screen(h.state(), rect, [0.0, 8.0, 3000.0]);
    let dst = screen(h.state(), rect, [0.0, 14.0, 3000.0]);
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
    // The residual label is shown in pixels, and the field is read as plausible air.
    h.get_by_label_contains("pair 0: 0.00 px");
    h.get_by_label("plausible");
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
    // Move a parameter's slider in the side panel, as assistive technology does (the same
    // path a drag takes: the widget's value changes and the panel passes it on).
    let scene = &h.state().session.scene;
    let k = (0..before.len())
        .find(|&k| scene.lower[k] < scene.upper[k])
        .expect("a free parameter");
    let name = scene.field.param_specs()[k].name.clone();
    let want = scene.lower[k] + 0.37 * (scene.upper[k] - scene.lower[k]);
    h.get_by_role_and_label(egui::accesskit::Role::Slider, &name)
        .set_value_accesskit(want);
    h.run_steps(2);
    let moved = h.state().session.scene.params[k];
    assert!(
        (moved - want).abs() <= 1e-6 * want.abs().max(1e-12),
        "{name}: the slider set {moved}, not {want}"
    );
    // Only that parameter moved.
    for (j, (a, b)) in h
        .state()
        .session
        .scene
        .params
        .iter()
        .zip(&before)
        .enumerate()
    {
        assert!(j == k || a == b, "parameter {j} moved too");
    }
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
fn a_request_beyond_real_air_is_held_back_and_the_badge_names_the_limit() {
    let mut h = harness(editor("sea"));
    // The ship's image asked 120 m up over the sea.
    h.state_mut()
        .session
        .add_pair([0.0, 6.0, 3000.0], [0.0, 120.0, 3000.0]);
    h.state_mut().session.wait_rested();
    h.run_steps(3);
    assert!(!h.state().session.reports[0].met);
    h.get_by_label_contains("plausible · held back by");
    // A new scene starts empty, from the same camera, meeting pairs within a quarter pixel.
    h.get_by_label("New").click();
    h.run_steps(2);
    h.get_by_label("Discard").click();
    h.run_steps(2);
    let scene = &h.state().session.scene;
    assert!(scene.pairs.is_empty());
    assert_eq!(scene.solver.tolerance_px, Some(0.25));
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

#[test]
fn a_plate_shows_its_photograph_takes_pixel_pairs_and_its_horizon_moves_the_camera() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/plate-road.toml");
    let mut scene = mirage_core::scene::Scene::load(&path).unwrap();
    scene.pairs.clear();
    let mut h = harness(Editor::new(scene, None).unwrap());
    settle(&mut h);
    // The viewport keeps the photograph's shape and shows it: a straight ray anywhere meets
    // the proxy (ground, card or backdrop), never the sky.
    let rect = h.state().viewport_rect().unwrap();
    assert!(
        (rect.width() / rect.height() - 960.0 / 540.0).abs() < 1e-3,
        "{rect:?}"
    );
    let at = |px: [f32; 2]| rect.min + Vec2::new(px[0], px[1]) * (rect.width() / 960.0);
    h.state_mut().mode = ViewMode::Straight;
    for px in [[10.0, 10.0], [480.5, 296.0], [950.0, 530.0]] {
        let o = h.state().outcome_at(rect, at(px));
        assert!(o.point().is_some(), "{px:?}: {o:?}");
    }
    assert!(h.query_all_by_label_contains("horizon row").count() > 0);
    // Clicks place a destination on the road and a source on the red car, kept in pixels.
    click(&mut h, at([480.5, 296.0]));
    click(&mut h, at([480.5, 270.0]));
    settle(&mut h);
    let pair = h.state().session.scene.pairs[0].clone();
    for (got, want) in [
        (pair.destination_px.unwrap(), [480.5, 296.0]),
        (pair.source_px.unwrap(), [480.5, 270.0]),
    ] {
        assert!(
            (got[0] - want[0]).abs() < 0.01 && (got[1] - want[1]).abs() < 0.01,
            "{got:?}"
        );
    }
    assert!(
        pair.pair.destination[1].abs() < 1e-6,
        "on the road: {:?}",
        pair.pair
    );
    let (_, on) = h
        .state()
        .session
        .scene
        .plate_point(pair.source_px.unwrap())
        .unwrap();
    assert_eq!(on, mirage_core::plate::ProxySurface::Card(0));
    // A higher camera: the view and the proxy follow, the pixel pair keeps its pixels and
    // its point moves out; undo brings the camera back.
    let before = h.state().camera;
    h.state_mut().session.set_horizon(262.3, 3.0, true);
    h.run_steps(2);
    let scene = &h.state().session.scene;
    assert_eq!(h.state().camera, scene.camera);
    assert!((scene.camera.position[1] - 3.0).abs() < 1e-12);
    assert!(scene.pairs[0].pair.destination[2] > 1.9 * pair.pair.destination[2]);
    assert_eq!(scene.pairs[0].destination_px, pair.destination_px);
    h.get_by_label("Undo").click();
    h.run_steps(2);
    assert_eq!(h.state().camera, before);
}

#[test]
fn the_timeline_keys_the_selected_pair_and_plays_the_solved_shot() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/sea-rising.toml");
    let scene = mirage_core::scene::Scene::load(&path).unwrap();
    let mut h = harness(Editor::new(scene, None).unwrap());
    settle(&mut h);
    assert_eq!(h.state().session.shot.frame, 1);
    // Key is for a selected pair: select the ship by its name, key it at frame 1 (the key
    // there is replaced, not doubled).
    h.get_by_label_contains("ship rising").click();
    h.run_steps(2);
    assert_eq!(h.state().selected, Some(0));
    h.get_by_label("Key").click();
    h.run_steps(2);
    assert_eq!(h.state().session.shot.keyed.motion.pairs[0].keys.len(), 2);
    assert!(h.state().session.can_undo());
    // Play solves the shot and the frames advance at its fps, the view showing each frame's
    // pairs with the sequence's field.
    h.get_by_label("Play").click();
    h.run_steps(30);
    let s = &h.state().session;
    let played = s.shot.solved.as_ref().unwrap();
    assert_eq!(played.fields.len(), 48);
    // The timeline says how the sequence came out: every frame met, and how evenly the
    // field moves (the ship's rise moves it).
    let u = played.unevenness.unwrap();
    h.get_by_label(&format!(
        "sequence: every frame met; the field's largest step {u:.2}× its median"
    ));
    let frame = s.shot.frame;
    assert!(frame > 1, "playback did not advance");
    assert_eq!(
        s.scene.pairs[0].pair,
        s.shot.keyed.at_frame(frame).pairs[0].pair
    );
    assert_eq!(Some(&s.scene.params), played.fields.get(&frame));
    h.get_by_label("Stop").click();
    h.run_steps(2);
    assert!(h.state().playback.is_none());
}
