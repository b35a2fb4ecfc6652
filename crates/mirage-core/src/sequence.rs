//! A shot solved frame by frame, keyframes first, so that its field moves smoothly.
//!
//! A frame's field depends only on the scene, never on which frames a job asks for:
//! - the frames before the first key share one solve (from the scene's start values) of the
//!   scene as it is before its keys;
//! - from the first key (of any pair, segment, fixed parameter or the camera path) to the
//!   last, every frame is solved in order from the previous frame's field, the least-change
//!   rows ([`crate::solver::Problem`]) pulling toward it by `[solver] continuity`: the
//!   nearest field that meets the frame's pairs, so the sequence follows one branch of
//!   solutions without a jump;
//! - after the last key, the last key's field holds.
//!
//! Frames outside the keys re-solve from the field they share, which meets at once. A scene
//! with no keys has one field for every frame.

use crate::report::{ReportError, Solved, solve_scene};
use crate::scene::Scene;
use std::ops::RangeInclusive;

/// Frames `frames` of `scene` (called `name` in each report), each with its solve; every
/// report carries its frame.
pub fn solve_frames(
    scene: &Scene,
    name: &str,
    frames: RangeInclusive<i64>,
) -> Result<Vec<Solved>, ReportError> {
    let options = scene.solver;
    let frame_solve = |f: i64, start: &[f64], weight: f64| {
        let mut at = scene.at_frame(f);
        at.params = start.to_vec();
        let mut o = options;
        o.regularization = weight;
        let mut solved = solve_scene(&at, name, &o)?;
        solved.report.frame = Some(f);
        Ok::<Solved, ReportError>(solved)
    };
    let Some((first, last)) = scene.keyed_frames() else {
        let one = solve_scene(scene, name, &options)?;
        return frames
            .map(|f| frame_solve(f, &one.params, options.regularization))
            .collect();
    };
    let before = frame_solve(first - 1, &scene.params, options.regularization)?.params;
    let (a, b) = (*frames.start(), *frames.end());
    // From the first key to the frame asked for (or the last key), each frame in order from
    // its predecessor's field: one branch of solutions, traced without a jump.
    let mut out: Vec<Solved> = Vec::new();
    let mut previous = before.clone();
    for f in first..=b.min(last) {
        let solved = frame_solve(f, &previous, options.continuity)?;
        previous.clone_from(&solved.params);
        if f >= a {
            out.push(solved);
        }
    }
    let mut held = Vec::new();
    for f in a..=b.min(first - 1) {
        held.push(frame_solve(f, &before, options.regularization)?);
    }
    for f in a.max(last + 1)..=b {
        out.push(frame_solve(f, &previous, options.regularization)?);
    }
    held.append(&mut out);
    Ok(held)
}
