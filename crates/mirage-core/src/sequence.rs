//! A shot solved frame by frame, keyframes first, so that its field moves smoothly.
//!
//! A frame's field depends only on the scene, never on which frames a job asks for:
//! - the frames before the first key share one solve (from the scene's start values) of the
//!   scene as it is before its keys;
//! - from the first key (of any pair, segment, fixed parameter or the camera path) to the
//!   last, every frame is solved in order from the previous frame's field, the least-change
//!   rows ([`crate::solver::Problem`]) pulling toward it by `[solver] continuity`: the
//!   nearest field that meets the frame's pairs, carried there from the previous frame's
//!   by Newton projections ([`carried`]), so the sequence follows one branch of solutions
//!   without a jump;
//! - after the last key, the last key's field holds.
//!
//! Frames outside the keys re-solve from the field they share, which meets at once. A scene
//! with no keys has one field for every frame.

use crate::pairs::PointPair;
use crate::report::{ReportError, Solved, solve_scene};
use crate::scene::Scene;
use crate::solver::{Problem, nearest};
use std::ops::RangeInclusive;

/// Into how many equal parts a frame's pair motion is split, in turn, when carrying the
/// previous frame's field to it ([`carried`]).
const CARRY_STAGES: [usize; 2] = [1, 4];

/// Frame `f − 1`'s field `previous` carried to frame `f`: projected ([`nearest`], the
/// least change measured from `previous`) onto the fields that meet frame `f`'s pairs —
/// where one projection does not get there, through the pairs moved a quarter of the way
/// at a time, so that the field stays on its branch of solutions rather than
/// leave the solver to find the frame's pairs met on another. `previous` itself where
/// none gets there, or where the camera or the pairs' count changes between the frames;
/// with the evaluations the projections spent.
fn carried(scene: &Scene, f: i64, previous: &[f64]) -> (Vec<f64>, usize) {
    let options = scene.solver;
    let (a, b) = (scene.at_frame(f - 1), scene.at_frame(f));
    let (from, to) = (a.problem_for(&options), b.problem_for(&options));
    if from.pairs.len() != to.pairs.len() || from.camera != to.camera {
        return (previous.to_vec(), 0);
    }
    let working = options.working(&b.camera, &to.pairs);
    let lerp = |x: [f64; 3], y: [f64; 3], t: f64| std::array::from_fn(|k| x[k] + t * (y[k] - x[k]));
    let mut evaluations = 0;
    for stages in CARRY_STAGES {
        let mut p = previous.to_vec();
        let reached = (1..=stages).all(|k| {
            let t = k as f64 / stages as f64;
            let problem = Problem {
                pairs: (from.pairs.iter().zip(&to.pairs))
                    .map(|(x, y)| PointPair {
                        source: lerp(x.source, y.source, t),
                        destination: lerp(x.destination, y.destination, t),
                    })
                    .collect(),
                ..to.clone()
            };
            let Some(s) = nearest(&problem, &p, previous, &working) else {
                return false;
            };
            evaluations += s.evaluations;
            let met = s.meets(working.converge_m);
            p = s.params;
            met
        });
        if reached {
            return (p, evaluations);
        }
    }
    (previous.to_vec(), evaluations)
}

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
        let t0 = std::time::Instant::now();
        let (start, evaluations) = carried(scene, f, &previous);
        let carry_ms = t0.elapsed().as_secs_f64() * 1e3;
        let mut solved = frame_solve(f, &start, options.continuity)?;
        // The frame's solve began with the carry.
        solved.report.solve_ms += carry_ms;
        solved.report.evaluations += evaluations;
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
