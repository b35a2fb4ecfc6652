//! Shots over time: keyed pairs read between keys, and a looming sequence solved frame by
//! frame without jumps (segments: the renderer's tests).
#![allow(clippy::unwrap_used)]

use mirage_core::scene::Scene;
use mirage_core::sequence::solve_frames;
use std::path::Path;

const SEA: &str = r#"
[camera]
position = [0.0, 2.0, 0.0]
look_at = [0.0, 4.0, 3000.0]
fov_y_deg = 3.0
width = 1280
height = 720

[atmosphere]
model = "logistic"

[atmosphere.params]
n_inv = 1.0
h_ciso = 8.0
a_inv = 2.0
"#;

fn parse(text: &str) -> Scene {
    Scene::parse(text, "shot.toml", Path::new(".")).unwrap()
}

/// A linear and a smooth key pair, read at frames between keys as docs/scene-file.md says.
#[test]
fn keyed_destinations_are_interpolated_between_keys() {
    let scene = parse(&format!(
        "{SEA}
[[pairs]]
source = [0.0, 6.0, 3000.0]
destination = [0.0, 6.0, 3000.0]
[[pairs.keys]]
frame = 10
destination = [0.0, 6.0, 3000.0]
[[pairs.keys]]
frame = 20
destination = [0.0, 16.0, 3000.0]
[[pairs.keys]]
frame = 40
destination = [0.0, 6.0, 3000.0]

[[pairs]]
source = [0.0, 6.0, 3000.0]
destination = [0.0, 6.0, 3000.0]
interpolation = \"smooth\"
[[pairs.keys]]
frame = 10
destination = [0.0, 6.0, 3000.0]
[[pairs.keys]]
frame = 20
destination = [0.0, 16.0, 3000.0]
[[pairs.keys]]
frame = 40
source = [0.0, 5.0, 3000.0]
destination = [0.0, 6.0, 3000.0]
"
    ));
    let height = |f: i64, i: usize| scene.at_frame(f).pairs[i].pair.destination[1];
    // Linear: half-way 10 → 20 is 11 m, a quarter of 20 → 40 is 13.5 m; held outside.
    assert_eq!(
        (height(15, 0), height(25, 0), height(5, 0), height(60, 0)),
        (11.0, 13.5, 6.0, 6.0)
    );
    // Smooth (Catmull–Rom in frames, worked in keys.rs): 6 + 6.25 at both half-ways.
    assert!((height(15, 1) - 12.25).abs() < 1e-12 && (height(30, 1) - 12.25).abs() < 1e-12);
    // A key's omitted end holds the last value: the source is 6 m at the keys of frames 10
    // and 20 and 5 m at 40. Half-way 20 → 40 (tangents (5 − 6)/30 and (5 − 6)/20, Δt = 20):
    // ½·6 + ⅛·20·(−1/30) + ½·5 − ⅛·20·(−1/20) = 5.541 666…
    let source = |f: i64| scene.at_frame(f).pairs[1].pair.source[1];
    assert_eq!((source(20), source(40)), (6.0, 5.0));
    assert!(
        (source(30) - (5.5 - 1.0 / 12.0 + 0.125)).abs() < 1e-12,
        "{}",
        source(30)
    );
    assert_eq!(scene.keyed_frames(), Some((10, 40)));
}

/// The ship's destination keyed at `(frame, height)`s (read smoothly where `smooth`), a buoy
/// anchored nearer the camera.
fn shot(keys: &[(i64, f64)], smooth: bool) -> Scene {
    let keys: String = keys
        .iter()
        .map(|(f, h)| format!("[[pairs.keys]]\nframe = {f}\ndestination = [0.0, {h}, 3000.0]\n"))
        .collect();
    let interpolation = if smooth { "smooth" } else { "linear" };
    parse(&format!(
        "{SEA}
[[pairs]]
name = \"ship\"
source = [0.0, 6.0, 3000.0]
destination = [0.0, 6.5, 3000.0]
interpolation = \"{interpolation}\"
{keys}
[[pairs]]
name = \"buoy\"
source = [0.0, 1.0, 1200.0]
destination = [0.0, 1.0, 1200.0]
"
    ))
}

/// The ship's destination keyed from 0.5 m above it at frame 1 to 8.5 m at frame `last`.
fn rising(last: i64) -> Scene {
    shot(&[(1, 6.5), (last, 14.5)], false)
}

/// "Over 48 frames the ship rises into a looming image": the destination climbs 8 m above
/// the ship while a buoy stays anchored. Every frame is met, and the field moves without a
/// jump (steps of the parameters, each scaled by its bound range, as a norm over all).
#[test]
fn a_rising_looming_sequence_is_met_every_frame_and_moves_smoothly() {
    let scene = rising(48);
    let frames = solve_frames(&scene, "looming", 1..=48).unwrap();
    assert_eq!(frames.len(), 48);
    for f in &frames {
        assert!(f.report.converged, "frame {:?} not met", f.report.frame);
    }
    let range: Vec<f64> = (0..scene.params.len())
        .map(|i| scene.upper[i] - scene.lower[i])
        .collect();
    let steps: Vec<f64> = frames
        .windows(2)
        .map(|w| {
            w[0].params
                .iter()
                .zip(&w[1].params)
                .zip(&range)
                .map(|((a, b), r)| ((b - a) / r).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .collect();
    // No jump: no step is larger than 3× the median step. (The nearest met field to each
    // predecessor would move 15× faster as the lift begins than at its end, the lift's
    // sensitivity to the field growing along the shot; between the keys the field follows
    // the line from one key's field to the other's instead.)
    assert!(
        steps.iter().all(|&s| s > 0.0),
        "the field did not move: {steps:?}"
    );
    let mut sorted = steps.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    let largest = sorted[sorted.len() - 1];
    assert!(
        largest <= 3.0 * median,
        "largest step {largest:.3e} over 3 × the median {median:.3e}: {steps:?}"
    );
    // The same frames asked from the middle of the shot are the same fields.
    let late = solve_frames(&scene, "looming", 30..=31).unwrap();
    assert_eq!(late[0].params, frames[29].params);
}

/// Three smooth keys (up 6 m by frame 16, back down by 30): every frame met, and a frame
/// between keys asked alone (whose walk stops one key past it) is the field the whole shot
/// gives it — the in-betweens read the key fields' spline, whose tangent at a key looks at
/// the next key.
#[test]
fn smooth_in_betweens_are_the_same_whichever_frames_are_asked() {
    let scene = shot(&[(1, 6.5), (16, 12.5), (30, 8.5)], true);
    let frames = solve_frames(&scene, "smooth", 1..=30).unwrap();
    assert!(frames.iter().all(|f| f.report.converged));
    for f in [5, 12, 20] {
        let alone = solve_frames(&scene, "smooth", f..=f).unwrap();
        assert_eq!(
            alone[0].params,
            frames[(f - 1) as usize].params,
            "frame {f}"
        );
    }
}

/// A destination that jumps 8 m between two frames: the second frame's field is carried
/// from the first's through the pairs moved part of the way at a time, so it meets the
/// second frame's pairs and changes from the first frame's field (in the solver's
/// variables) no more than a solve of the second frame started from that field does.
#[test]
fn a_pair_that_jumps_between_frames_keeps_the_field_on_its_branch() {
    let scene = rising(2);
    let frames = solve_frames(&scene, "jump", 1..=2).unwrap();
    assert!(frames.iter().all(|f| f.report.converged));
    let mut second = scene.at_frame(2);
    second.params.clone_from(&frames[0].params);
    let direct = mirage_core::report::solve_scene(&second, "jump", &scene.solver).unwrap();
    assert!(direct.report.converged);
    let problem = second.problem_for(&scene.solver);
    let change = |p: &[f64]| mirage_core::solver::change(&problem, p, &frames[0].params);
    assert!(
        change(&frames[1].params) <= change(&direct.params) * (1.0 + 1e-9),
        "carried {:.3e}, solved {:.3e}",
        change(&frames[1].params),
        change(&direct.params)
    );
}

/// "A frame costs a frame": frame 40 of a shot keyed at 1, 16, 32 and 48 costs the key walk
/// to 48 and its own correction, not a walk through every frame before it, and is the field
/// the whole shot gives it. Evaluations (traces of every pair), the figure that is the same
/// on any machine; the reports' evaluations are all the work spent.
#[test]
fn one_frame_of_a_keyed_shot_costs_its_keys_not_every_frame_before_it() {
    let scene = shot(&[(1, 6.5), (16, 9.5), (32, 12.5), (48, 14.5)], false);
    let all = solve_frames(&scene, "keys", 1..=48).unwrap();
    assert!(all.iter().all(|f| f.report.converged));
    let one = solve_frames(&scene, "keys", 40..=40).unwrap();
    assert_eq!(one[0].params, all[39].params);
    let spent = |frames: &[mirage_core::report::Solved]| -> usize {
        frames.iter().map(|f| f.report.evaluations).sum()
    };
    let (one, all) = (spent(&one), spent(&all));
    // The four keys' walks and one in-between, against the same plus 43 more in-betweens.
    assert!(
        4 * one < all,
        "frame 40 alone: {one} evaluations; frames 1-48: {all}"
    );
}

/// "Met" is in the camera's pixels unless the file says metres: a default scene is judged
/// within a quarter pixel, so a far wish missed by a few hundredths of a pixel is met and a
/// near one missed by a millimetre at a metre is not; `tolerance_m` alone judges in metres.
#[test]
fn a_scene_is_met_in_pixels_unless_its_file_sets_metres() {
    let scene = rising(2);
    assert_eq!(scene.solver.tolerance_px, Some(0.25));
    assert!(scene.solver.tolerance_m.is_infinite());
    let near = mirage_core::pairs::PointPair {
        source: [0.0, 2.0, 1.0],
        destination: [0.0, 2.0, 1.0],
    };
    let far = mirage_core::pairs::PointPair {
        source: [0.0, 6.0, 16_000.0],
        destination: [0.0, 6.0, 16_000.0],
    };
    let t = scene.solver.pair_tolerances_m(&scene.camera, &[near, far]);
    // 0.25 px of a 720-row, 3° frame: 0.25 · d / (360 / tan 1.5°).
    let px_m = |d: f64| 0.25 * d * 1.5f64.to_radians().tan() / 360.0;
    assert!((t[0] - px_m(1.0)).abs() < 1e-9 * px_m(1.0) + 1e-12, "{t:?}");
    assert!(
        (t[1] - px_m(16_000f64.hypot(4.0))).abs() < 1e-9 * px_m(16_000.0),
        "{t:?}"
    );
    assert!(t[0] < 1e-3 && t[1] > 1e-3, "{t:?}");
    let metres = parse(&format!("{SEA}\n[solver]\ntolerance_m = 0.002\n"));
    assert_eq!(metres.solver.tolerance_px, None);
    assert_eq!(metres.solver.tolerance_m, 0.002);
    let both = parse(&format!(
        "{SEA}\n[solver]\ntolerance_m = 0.002\ntolerance_px = 0.5\n"
    ));
    assert_eq!(
        (both.solver.tolerance_m, both.solver.tolerance_px),
        (0.002, Some(0.5))
    );
}
