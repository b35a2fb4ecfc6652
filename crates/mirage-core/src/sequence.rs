//! A shot solved frame by frame, keyframes first, so that its field moves smoothly.
//!
//! A frame's field depends only on the scene, never on which frames a job asks for:
//! - the frames before the first key share one solve (from the scene's start values) of the
//!   scene as it is before its keys;
//! - from the first key (of any pair, segment, fixed parameter or the camera path) to the
//!   last, each key frame is solved from the previous key's field (the first from the
//!   field before the keys), the least-change rows ([`crate::solver::Problem`]) pulling
//!   toward it by `[solver] continuity`: the nearest field that meets the key's pairs,
//!   carried there by Newton projections ([`carried`]) through the frames between only
//!   where a direct carry leaves the branch ([`walk`]), so the sequence follows one branch
//!   of solutions without a jump and a key costs the frames its branch needs;
//! - a frame between two keys is the straight line (or, where every keyed track is smooth,
//!   the Catmull–Rom spline) through the fields known around it, read at the frame and
//!   brought onto the fields that meet its pairs with the least change ([`in_between`]),
//!   found by halving the keys' interval ([`between_keys`]); so the field moves evenly
//!   between keys, even where the nearest met field to each predecessor would not (a lift
//!   whose sensitivity to the field grows along the shot would have the walk move fastest
//!   where the lift begins). Where that correction does not meet the pairs, the frame is
//!   solved from the straight line between the key fields around it;
//! - after the last key, the last key's field holds.
//!
//! Frames outside the keys re-solve from the field they share, which meets at once. A scene
//! with no keys has one field for every frame.

use crate::keys::{Interpolation, Track};
use crate::pairs::PointPair;
use crate::report::{ReportError, Solved, solve_scene};
use crate::scene::Scene;
use crate::solver::{Problem, SolveState, corrected, nearest};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::ops::RangeInclusive;

/// Into how many equal parts the pairs' motion from one frame to another is split, in
/// turn, when carrying the first frame's field to the second ([`carried`]).
const CARRY_STAGES: [usize; 3] = [1, 4, 16];

/// Frame `a`'s field `previous` carried to frame `b`: projected ([`nearest`], the least
/// change measured from `previous`) onto the fields that meet frame `b`'s pairs — where one
/// projection does not get there, through the pairs moved a quarter (then a sixteenth) of
/// the way at a time, so that the field stays on its branch of solutions rather than leave
/// the solver to find the frame's pairs met on another. `None` where none gets there, or
/// where the camera or the pairs' count changes between the frames; with the evaluations
/// the projections spent either way.
fn carried(scene: &Scene, a: i64, b: i64, previous: &[f64]) -> (Option<Vec<f64>>, usize) {
    let options = scene.solver;
    let (sa, sb) = (scene.at_frame(a), scene.at_frame(b));
    let (from, to) = (sa.problem_for(&options), sb.problem_for(&options));
    if from.pairs.len() != to.pairs.len() || from.camera != to.camera {
        return (None, 0);
    }
    let working = options.working(&sb.camera, &to.pairs);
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
            return (Some(p), evaluations);
        }
    }
    (None, evaluations)
}

/// A frame's solve from a start: `(frame, start) -> Solved`.
type FrameSolve<'a> = dyn Fn(i64, &[f64]) -> Result<Solved, ReportError> + 'a;

/// Key frame `b`'s solve, reached from frame `a`'s field `from`: carried there at once
/// where the carry stays on the branch ([`carried`]); otherwise through the frame halfway,
/// and so on down to neighbouring frames, where the frame is solved from its
/// predecessor's field as it stands (the solver may then find another branch). So a key
/// costs the frames its branch needs, not every frame before it, and depends only on the
/// scene. The report's time and evaluations are the whole walk's from `a`.
fn walk(
    scene: &Scene,
    solve_at: &FrameSolve,
    (a, b): (i64, i64),
    from: &[f64],
) -> Result<Solved, ReportError> {
    let t0 = std::time::Instant::now();
    let (start, evaluations) = carried(scene, a, b, from);
    let (mut solved, before) = match start {
        Some(start) => (solve_at(b, &start)?, None),
        None if b - a >= 2 => {
            let m = a + (b - a) / 2;
            let half = walk(scene, solve_at, (a, m), from)?;
            (
                walk(scene, solve_at, (m, b), &half.params)?,
                Some(half.report),
            )
        }
        None => (solve_at(b, from)?, None),
    };
    solved.report.evaluations += evaluations + before.map_or(0, |r| r.evaluations);
    solved.report.solve_ms = t0.elapsed().as_secs_f64() * 1e3;
    Ok(solved)
}

/// The field at frame `f` between two key frames, met as the frame's pairs ask: the fields
/// `known` (the key frames', and those found between them so far) read at `f` as the
/// scene's tracks are ([`Scene::key_interpolation`]), then brought onto the fields that meet
/// the frame's pairs by [`corrected`] — the least change of the parameters each scaled by
/// its bound range, the measure a shot's steps are judged by. Where that fails, or changes the interpolated field by more than the two known
/// fields around the frame differ (it slid along a parameter whose bounds leave it loose),
/// [`nearest`] in the solver's variables is tried too and the one that changed the field
/// less kept; `None` where none meets the pairs to their tolerance.
fn in_between(scene: &Scene, known: &BTreeMap<i64, Vec<f64>>, f: i64) -> Option<InBetween> {
    let t0 = std::time::Instant::now();
    let at = scene.at_frame(f);
    let problem = at.problem_for(&scene.solver);
    let interpolation = scene.key_interpolation();
    let mut prior = at.params.clone();
    for &i in &problem.free {
        let track = Track {
            keys: known.iter().map(|(&k, p)| (k, [p[i]])).collect(),
            interpolation,
        };
        prior[i] = track.at(f, [prior[i]])[0];
    }
    let weights = range_weights(scene);
    let working = scene.solver.working(&at.camera, &problem.pairs);
    let change = |p: &[f64], q: &[f64]| squared_change(&weights, p, q);
    // The two known fields around the frame: a correction that changes the interpolated
    // field by more than they differ has slid along a parameter its bounds leave loose.
    let (before, after) = (known.range(..f).next_back()?.1, known.range(f..).next()?.1);
    let span = change(before, after);
    let met = |s: SolveState| {
        s.meets(working.tolerance_m)
            .then(|| (change(&s.params, &prior), s))
    };
    let weighted = corrected(&problem, &prior, &weights, &working);
    let mut evaluations = weighted.as_ref().map_or(0, |s| s.evaluations);
    let mut best = weighted.and_then(met);
    if best.as_ref().is_none_or(|(c, _)| *c > span) {
        let solver = nearest(&problem, &prior, &prior, &working);
        evaluations += solver.as_ref().map_or(0, |s| s.evaluations);
        if let Some((c, s)) = solver.and_then(met)
            && best.as_ref().is_none_or(|(b, _)| c < *b)
        {
            best = Some((c, s));
        }
    }
    best.map(|(_, s)| InBetween {
        miss_m: s.max_distance_m(),
        params: s.params,
        evaluations,
        ms: t0.elapsed().as_secs_f64() * 1e3,
    })
}

/// A frame's field between keys ([`in_between`]) with what finding it took.
struct InBetween {
    params: Vec<f64>,
    evaluations: usize,
    /// The largest miss of the frame's pairs, m.
    miss_m: f64,
    ms: f64,
}

/// A median step below which a shot's field does not move: a billionth of the bounds.
pub const STILL: f64 = 1e-9;

/// Each parameter's weight in the measure of a field's change: one over its bound range
/// squared (0 for a parameter without a finite range).
fn range_weights(scene: &Scene) -> Vec<f64> {
    (scene.lower.iter().zip(&scene.upper))
        .map(|(lo, hi)| match hi - lo {
            r if r > 0.0 && r.is_finite() => r.powi(-2),
            _ => 0.0,
        })
        .collect()
}

/// `Σ weights[i]·(b_i − a_i)²`.
fn squared_change(weights: &[f64], a: &[f64], b: &[f64]) -> f64 {
    (a.iter().zip(b).zip(weights))
        .map(|((x, y), w)| w * (y - x).powi(2))
        .sum()
}

/// How far the field moves from `a` to `b`: each parameter's change over its bound range,
/// the norm over all parameters (the measure a shot's evenness is judged by, and its
/// in-betweens kept even in).
pub fn step(scene: &Scene, a: &[f64], b: &[f64]) -> f64 {
    squared_change(&range_weights(scene), a, b).sqrt()
}

/// A shot's largest [`step`] from frame to frame over its median step; `None` where the
/// field does not move (a median step under [`STILL`]) or there are fewer than two steps.
pub fn unevenness(scene: &Scene, frames: &[Solved]) -> Option<f64> {
    let mut scene = scene.clone();
    frames.first()?.apply(&mut scene);
    let weights = range_weights(&scene);
    let mut steps: Vec<f64> = (frames.windows(2))
        .map(|w| squared_change(&weights, &w[0].params, &w[1].params).sqrt())
        .collect();
    steps.sort_by(f64::total_cmp);
    let median = *steps.get(steps.len() / 2)?;
    (steps.len() >= 2 && median > STILL).then(|| steps[steps.len() - 1] / median)
}

/// The fields of the frames between keys `k0` and `k1`, found by halving: the middle
/// frame's field is the [`in_between`] of the fields known around it — at first the key
/// frames' (`keys`, the walk's), then also those found inside `k0`–`k1` — and each half is
/// halved in turn, the frames of one level in parallel. So each frame's interpolation runs
/// between fields near it, and the correction onto its pairs stays short even where the
/// branch of solutions curves away from the straight line between the keys. Where a
/// correction fails, `stand_in` gives the frame's field for the halving.
fn between_keys(
    scene: &Scene,
    keys: &BTreeMap<i64, Vec<f64>>,
    stand_in: impl Fn(i64) -> Vec<f64> + Sync,
    (k0, k1): (i64, i64),
) -> BTreeMap<i64, Option<InBetween>> {
    let mut known = keys.clone();
    let mut found = BTreeMap::new();
    let mut level = vec![(k0, k1)];
    while !level.is_empty() {
        let middles: Vec<(i64, i64, i64)> = (level.iter())
            .filter(|(l, r)| r - l >= 2)
            .map(|&(l, r)| (l, l + (r - l) / 2, r))
            .collect();
        let results: Vec<(i64, Option<InBetween>)> = (middles.par_iter())
            .map(|&(_, m, _)| (m, in_between(scene, &known, m)))
            .collect();
        for (m, b) in results {
            let field = b.as_ref().map_or_else(|| stand_in(m), |x| x.params.clone());
            known.insert(m, field);
            found.insert(m, b);
        }
        level = (middles.iter())
            .flat_map(|&(l, m, r)| [(l, m), (m, r)])
            .collect();
    }
    found
}

/// Frames `frames` of `scene` (called `name` in each report), each with its solve; every
/// report carries its frame.
pub fn solve_frames(
    scene: &Scene,
    name: &str,
    frames: RangeInclusive<i64>,
) -> Result<Vec<Solved>, ReportError> {
    let options = scene.solver;
    if !scene.auto.is_empty() {
        // One model for the whole shot (a model a frame would flicker between them),
        // chosen where the shot starts.
        let at = scene
            .key_frames()
            .first()
            .map_or(scene.clone(), |&k| scene.at_frame(k));
        let pick = solve_scene(&at, name, &options)?;
        let mut one = scene.clone();
        pick.apply(&mut one);
        one.auto.clear();
        let mut solved = solve_frames(&one, name, frames)?;
        for s in &mut solved {
            s.chosen = pick.chosen;
        }
        return Ok(solved);
    }
    let frame_solve = |f: i64, start: &[f64], weight: f64, converge_m: f64| {
        let mut at = scene.at_frame(f);
        at.params = start.to_vec();
        let mut o = options;
        o.regularization = weight;
        o.converge_m = converge_m;
        let mut solved = solve_scene(&at, name, &o)?;
        solved.report.frame = Some(f);
        Ok::<Solved, ReportError>(solved)
    };
    let keys = scene.key_frames();
    let (Some(&first), Some(&last)) = (keys.first(), keys.last()) else {
        let one = solve_scene(scene, name, &options)?;
        return frames
            .map(|f| frame_solve(f, &one.params, options.regularization, options.converge_m))
            .collect();
    };
    let before = frame_solve(
        first - 1,
        &scene.params,
        options.regularization,
        options.converge_m,
    )?
    .params;
    let (a, b) = (*frames.start(), *frames.end());
    // The keys from the first to the one at or after the last frame asked for (one key
    // further for smooth in-betweens, whose tangent at a key looks at the next).
    let end = match b < first {
        true => first - 1,
        false => {
            let smooth = scene.key_interpolation() == Interpolation::Smooth;
            let reach = keys.partition_point(|&k| k < b) + usize::from(smooth);
            keys[reach.min(keys.len() - 1)]
        }
    };
    let walked_keys = &keys[..keys.partition_point(|&k| k <= end)];
    // Key to key: each key's field carried from the one before, through as few frames
    // between them as keep it on one branch.
    let solve_at =
        |f: i64, start: &[f64]| frame_solve(f, start, options.continuity, options.converge_m);
    let mut key_solves: BTreeMap<i64, Solved> = BTreeMap::new();
    let mut previous = (first - 1, before.clone());
    for &k in walked_keys {
        let solved = walk(scene, &solve_at, (previous.0, k), &previous.1)?;
        previous = (k, solved.params.clone());
        key_solves.insert(k, solved);
    }
    let key_fields: BTreeMap<i64, Vec<f64>> = (key_solves.iter())
        .map(|(&k, s)| (k, s.params.clone()))
        .collect();
    // Between keys the field moves evenly from one key frame's field to the next, leaving
    // that line only as far as the frames' pairs need; a frame whose correction fails
    // stands in with the straight line between the key fields around it.
    let stand_in = |f: i64| {
        let (l, lp) = key_fields
            .range(..=f)
            .next_back()
            .expect("a key at or before f");
        let (r, rp) = key_fields.range(f..).next().unwrap_or((l, lp));
        let t = if r > l {
            (f - l) as f64 / (r - l) as f64
        } else {
            0.0
        };
        (lp.iter().zip(rp))
            .map(|(x, y)| x + t * (y - x))
            .collect::<Vec<f64>>()
    };
    let (lo, hi) = (a.max(first), b.min(last));
    let found: BTreeMap<i64, Option<InBetween>> = (walked_keys.windows(2))
        .filter(|w| w[1] - w[0] >= 2 && w[1] > lo && w[0] < hi)
        .flat_map(|w| between_keys(scene, &key_fields, stand_in, (w[0], w[1])))
        .collect();
    let mut out: Vec<Solved> = (lo..=hi)
        .into_par_iter()
        .map(|f| {
            if let Some(key) = key_solves.get(&f) {
                return Ok(key.clone());
            }
            if let Some(Some(between)) = found.get(&f) {
                // Met as closely as the correction brings the pairs: kept, not solved afresh.
                let converge_m = options.converge_m.max(between.miss_m);
                let mut solved = frame_solve(f, &between.params, options.continuity, converge_m)?;
                if solved.report.converged {
                    solved.report.solve_ms += between.ms;
                    solved.report.evaluations += between.evaluations;
                    return Ok(solved);
                }
            }
            frame_solve(f, &stand_in(f), options.continuity, options.converge_m)
        })
        .collect::<Result<_, ReportError>>()?;
    let previous = previous.1;
    let mut held = Vec::new();
    for f in a..=b.min(first - 1) {
        held.push(frame_solve(
            f,
            &before,
            options.regularization,
            options.converge_m,
        )?);
    }
    // After the last key (walked whenever a frame after it is asked), its field holds.
    for f in a.max(last + 1)..=b {
        out.push(frame_solve(
            f,
            &previous,
            options.regularization,
            options.converge_m,
        )?);
    }
    held.append(&mut out);
    // The keys walked that no frame asked for reports (before the range, or past it for a
    // smooth in-between's tangent) were spent for it: their work is the first frame's.
    if let Some(first_report) = held.first_mut().map(|s| &mut s.report) {
        for (_, key) in key_solves.iter().filter(|(k, _)| !(a..=b).contains(*k)) {
            first_report.solve_ms += key.report.solve_ms;
            first_report.evaluations += key.report.evaluations;
        }
    }
    Ok(held)
}
