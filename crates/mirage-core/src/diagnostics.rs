//! What a solve achieved, pair by pair, and what is known about the pairs it did not meet.
//!
//! The thesis's main limitation was that constraints not coherent with the model gave a
//! silently wrong result. [`diagnose`] reports every pair's residual in metres and in pixels
//! and sorts each unmet pair into one of two kinds, never mixing them:
//! - **established**: `unreachable` (impossible alone) and `conflicts` (impossible together),
//!   only where it is proved — a destination or source under the ground; in a stratified
//!   field, a source off the vertical plane of its line of sight (every ray stays in that
//!   plane), or two pairs that share a line of sight with their sources at one horizontal
//!   distance but different heights (the ray's horizontal distance grows monotonically,
//!   `dr/ds = n·cos(e)/n > 0`, so one ray meets each distance once);
//! - **unresolved**: the search found no field, which proves nothing. A bounded search
//!   over single pairs and two-pair subsets names the smallest sets it could not meet:
//!   "no field found meeting pairs 1 and 3 together after 256 starts; best miss 0.8 px".

use crate::camera::Camera;
use crate::pairs::closest_point;
use crate::solver::{Problem, SolveOptions, SolveState, solve};
use serde::Serialize;

/// One pair's outcome.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PairReport {
    pub index: usize,
    pub name: Option<String>,
    pub anchor: bool,
    /// Distance of the light path to the source (Eq. 4.1), metres.
    pub residual_m: f64,
    /// The same miss as seen by the camera, pixels.
    pub residual_px: f64,
    pub met: bool,
    /// The path's closest point to the source.
    pub closest: [f64; 3],
}

/// The report over all pairs.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Diagnosis {
    pub pairs: Vec<PairReport>,
    /// Pairs proved impossible to meet, even on their own.
    pub unreachable: Vec<usize>,
    /// Two pairs proved impossible to meet together.
    pub conflicts: Vec<[usize; 2]>,
    /// Unmet pairs that nothing proves impossible: the search found no field for them.
    pub unresolved: Vec<usize>,
    /// Human-readable findings, one per problem.
    pub messages: Vec<String>,
}

impl Diagnosis {
    pub fn all_met(&self) -> bool {
        self.pairs.iter().all(|p| p.met)
    }
}

/// For stratified fields: how far pair `i`'s source is from the vertical plane through the
/// camera and the destination.
fn plane_offset(problem: &Problem, i: usize) -> Option<f64> {
    if !problem.field.is_stratified() {
        return None;
    }
    // The plane of the line of sight and the vertical (over a sphere: the centre).
    let d = problem.pairs[i].destination() - problem.camera;
    let up = problem.field.earth.up(&problem.camera);
    let normal = up.cross(&d).try_normalize(0.0)?;
    Some(
        (problem.pairs[i].source() - problem.camera)
            .dot(&normal)
            .abs(),
    )
}

/// Why pair `i` cannot be met even alone, where that is proved.
fn impossible_alone(problem: &Problem, i: usize, tolerance_m: f64) -> Option<String> {
    let pair = &problem.pairs[i];
    let earth = &problem.field.earth;
    if problem.settings.ground {
        if earth.altitude(&pair.destination()) < 0.0 {
            return Some("its destination lies under the ground, which stops every ray".into());
        }
        if earth.altitude(&pair.source()) < -tolerance_m {
            return Some("its source lies under the ground, which stops every ray".into());
        }
    }
    match plane_offset(problem, i) {
        Some(off) if off > tolerance_m => Some(format!(
            "its source lies {off:.3} m off the vertical plane of its line of sight, and a field that varies with altitude only keeps every ray in that plane"
        )),
        _ => None,
    }
}

/// Why pairs `i` and `j` cannot be met together, where that is proved: in a stratified field,
/// one line of sight and sources at one horizontal distance but different heights.
fn impossible_together(problem: &Problem, i: usize, j: usize, tolerance_m: f64) -> Option<String> {
    if !problem.field.is_stratified() {
        return None;
    }
    let (a, b) = (&problem.pairs[i], &problem.pairs[j]);
    let cam = problem.camera;
    let (da, db) = (a.destination() - cam, b.destination() - cam);
    let same_ray = da.normalize().cross(&db.normalize()).norm() < 1e-12;
    // How far out along the ground: along one ray it only grows (over a sphere by the
    // conservation of n·r·sin ψ).
    let earth = &problem.field.earth;
    let (ra, rb) = (
        earth.distance_along(&cam, &a.source()),
        earth.distance_along(&cam, &b.source()),
    );
    let dh = (earth.altitude(&a.source()) - earth.altitude(&b.source())).abs();
    // A line of sight straight up or down has no ground distance to go by.
    let sideways = earth.up(&cam).cross(&da).norm();
    (same_ray && sideways > 0.0 && (ra - rb).abs() <= tolerance_m && dh > 2.0 * tolerance_m)
        .then(|| {
            format!(
                "they share one line of sight, and its ray passes {ra:.1} m out once, at one height, not at two {dh:.3} m apart"
            )
        })
}

/// A miss of `residual_m` at `source` as the camera sees it, pixels.
fn miss_px(camera: &Camera, residual_m: f64, source: &nalgebra::Vector3<f64>) -> f64 {
    camera.residual_px(residual_m, (source - camera.position()).norm())
}

/// Every pair's residual at `params`, in metres and pixels.
pub fn pair_reports(
    problem: &Problem,
    camera: &Camera,
    names: &[Option<String>],
    params: &[f64],
    options: &SolveOptions,
) -> Vec<PairReport> {
    let tolerances = options.pair_tolerances_m(camera, &problem.pairs);
    (0..problem.pairs.len())
        .map(|i| {
            let src = problem.pairs[i].source();
            let (residual_m, closest) = match problem.trace_pair::<f64>(params, i) {
                Ok(path) => {
                    let c = closest_point(&path, &src);
                    (c.distance(&src), c.point)
                }
                Err(_) => (f64::INFINITY, camera.position()),
            };
            PairReport {
                index: i,
                name: names.get(i).cloned().flatten(),
                anchor: problem.pairs[i].is_anchor(),
                residual_m,
                residual_px: miss_px(camera, residual_m, &src),
                met: residual_m <= tolerances[i],
                closest: closest.into(),
            }
        })
        .collect()
}

/// The starts of one of the diagnosis's searches (a subset of the pairs, or the pairs
/// without the limits): a quarter of the solve's.
fn subset_starts(options: &SolveOptions) -> usize {
    (options.starts / 4).max(1)
}

/// Residuals of the solve's `state` and, for unmet pairs, what is established about them
/// and which sets the search could not meet. The subset searches share one budget of
/// `options.starts` starts (each at most a quarter of it), and the solve's safety net
/// (`options.until`, where the caller fixed it).
pub fn diagnose(
    problem: &Problem,
    camera: &Camera,
    names: &[Option<String>],
    state: &SolveState,
    options: &SolveOptions,
) -> Diagnosis {
    let params = &state.params;
    let pairs = pair_reports(problem, camera, names, params, options);
    // The proofs and searches work to the smallest pair tolerance, as the solver did.
    let options = &options.working(camera, &problem.pairs);
    let unmet: Vec<usize> = pairs.iter().filter(|p| !p.met).map(|p| p.index).collect();
    let label = |i: usize| match &pairs[i].name {
        Some(n) => format!("pair {i} ({n})"),
        None => format!("pair {i}"),
    };
    let model = problem.field.model.label();
    let (mut unreachable, mut conflicts, mut messages) = (Vec::new(), Vec::new(), Vec::new());
    for &i in &unmet {
        if let Some(why) = impossible_alone(problem, i, options.tolerance_m) {
            unreachable.push(i);
            messages.push(format!("{} cannot be met by any field: {why}", label(i)));
        }
    }
    for &i in &unmet {
        for j in (0..problem.pairs.len()).filter(|&j| j != i) {
            let key = [i.min(j), i.max(j)];
            if conflicts.contains(&key) || unreachable.contains(&i) || unreachable.contains(&j) {
                continue;
            }
            if let Some(why) = impossible_together(problem, i, j, options.tolerance_m) {
                conflicts.push(key);
                messages.push(format!(
                    "{} and {} cannot be met together by any field: {why}",
                    label(key[0]),
                    label(key[1])
                ));
            }
        }
    }
    let unresolved: Vec<usize> = unmet
        .iter()
        .copied()
        .filter(|i| !unreachable.contains(i) && !conflicts.iter().any(|c| c.contains(i)))
        .collect();
    if !unresolved.is_empty() {
        messages.extend(unresolved_messages(
            problem,
            camera,
            &pairs,
            &unresolved,
            &unreachable,
            state,
            options,
            &label,
            &model,
        ));
    }
    Diagnosis {
        pairs,
        unreachable,
        conflicts,
        unresolved,
        messages,
    }
}

/// The search's own account of the unresolved pairs: the smallest subsets (one pair, then
/// two) that a fresh search within the budget still could not meet, else the whole set.
#[allow(clippy::too_many_arguments)]
fn unresolved_messages(
    problem: &Problem,
    camera: &Camera,
    pairs: &[PairReport],
    unresolved: &[usize],
    unreachable: &[usize],
    state: &SolveState,
    options: &SolveOptions,
    label: &dyn Fn(usize) -> String,
    model: &str,
) -> Vec<String> {
    // One work budget for all the searches, in starts: the same scene gets the same
    // findings at any load. The safety net (`options.until`) still ends them.
    let left = std::cell::Cell::new(options.starts);
    let search = |which: &[usize]| -> Option<(bool, usize, f64)> {
        if left.get() == 0 || options.past_deadline() {
            return None;
        }
        let options = SolveOptions {
            starts: left.get().min(subset_starts(options)),
            ..*options
        };
        let s = solve(problem.with_pairs(which), &state.params, &options).ok()?;
        left.set(left.get().saturating_sub(s.state.starts));
        let miss_px = which
            .iter()
            .zip(&s.state.distances_m)
            .map(|(&i, &d)| miss_px(camera, d, &problem.pairs[i].source()))
            .fold(0.0, f64::max);
        Some((s.state.meets(options.tolerance_m), s.state.starts, miss_px))
    };
    let mut messages = Vec::new();
    let mut named: Vec<usize> = Vec::new();
    // Two pairs found unmet together are one finding, whichever of them it was sought from.
    let mut found: Vec<[usize; 2]> = Vec::new();
    for &i in unresolved {
        match search(&[i]) {
            Some((false, starts, px)) => {
                named.push(i);
                messages.push(format!(
                    "no `{model}` field found meeting {} even alone after {starts} starts; best miss {px:.2} px",
                    label(i)
                ));
                continue;
            }
            None => break,
            _ => {}
        }
        for j in (0..problem.pairs.len()).filter(|&j| j != i && !unreachable.contains(&j)) {
            let both = [i.min(j), i.max(j)];
            if found.contains(&both) {
                named.push(i);
                break;
            }
            match search(&both) {
                Some((false, starts, px)) => {
                    named.push(i);
                    found.push(both);
                    messages.push(format!(
                        "no `{model}` field found meeting {} and {} together after {starts} starts; best miss {px:.2} px",
                        label(i.min(j)),
                        label(i.max(j))
                    ));
                    break;
                }
                None => break,
                _ => {}
            }
        }
    }
    if named.len() < unresolved.len() {
        let rest: Vec<usize> = unresolved
            .iter()
            .copied()
            .filter(|i| !named.contains(i))
            .collect();
        let px = rest
            .iter()
            .map(|&i| pairs[i].residual_px)
            .fold(0.0, f64::max);
        messages.push(format!(
            "no `{model}` field found meeting pairs {rest:?} together with the rest after {} starts; best miss {px:.2} px",
            state.starts
        ));
    }
    messages
}

/// [`diagnose`], and for a solve left unmet under plausibility limits the limits that hold
/// it back ([`limits_holding_back`]), with a finding that says so; none where no limit does.
/// `options` are the scene's own: pairs are judged on their own tolerances, the searches
/// work to the smallest.
pub fn diagnose_held_back(
    problem: &Problem,
    camera: &Camera,
    names: &[Option<String>],
    state: &SolveState,
    options: &SolveOptions,
) -> (Diagnosis, Vec<String>) {
    let mut diagnosis = diagnose(problem, camera, names, state, options);
    if diagnosis.all_met() {
        return (diagnosis, Vec::new());
    }
    let working = options.working(camera, &problem.pairs);
    match limits_holding_back(problem, camera, state, &working) {
        Some((exceeded, px)) if !exceeded.is_empty() => {
            diagnosis.messages.push(format!(
                "without the plausibility limits a `{}` field misses by at most {px:.2} px, but it exceeds {}: the pairs ask for air no real air makes",
                problem.field.model.label(),
                exceeded.join(", ")
            ));
            (diagnosis, exceeded)
        }
        _ => (diagnosis, Vec::new()),
    }
}

/// What the plausibility limits cost an unmet solve: a search without them, from the field
/// found and with a quarter of its starts, gives the limits its own field exceeds (those that
/// hold the solve back) and its worst miss in pixels. `None` where the solve kept to no
/// limits, or the search without them did not halve the worst miss.
fn limits_holding_back(
    problem: &Problem,
    camera: &Camera,
    state: &SolveState,
    options: &SolveOptions,
) -> Option<(Vec<String>, f64)> {
    let limits = problem.limits.clone()?;
    let free = Problem {
        limits: None,
        ..problem.clone()
    };
    if options.past_deadline() {
        return None;
    }
    let options = SolveOptions {
        starts: subset_starts(options),
        ..*options
    };
    let s = solve(free.clone(), &state.params, &options).ok()?;
    if s.state.max_distance_m() > 0.5 * state.max_distance_m() {
        return None;
    }
    let reading = crate::physical::read(
        &free.field,
        &s.state.params,
        &free.air,
        free.path_top(),
        &limits,
        false,
    );
    let worst_px = free
        .pairs
        .iter()
        .zip(&s.state.distances_m)
        .map(|(p, &d)| miss_px(camera, d, &p.source()))
        .fold(0.0, f64::max);
    Some((reading.exceeded, worst_px))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::{IndexField, Model};
    use crate::pairs::PointPair;
    use crate::path::TraceSettings;
    use crate::solver::SolveState;

    fn camera() -> Camera {
        Camera {
            position: [0.0, 2.0, 0.0],
            look_at: [0.0, 2.0, 1000.0],
            up: [0.0, 1.0, 0.0],
            fov_y_deg: 4.0,
            width: 1280,
            height: 720,
            shift: [0.0, 0.0],
            pixel_aspect: 1.0,
        }
    }

    fn problem(pairs: Vec<PointPair>) -> Problem {
        Problem::new(
            IndexField::new(Model::Logistic),
            camera().position(),
            pairs,
            TraceSettings::default(),
        )
    }

    fn at_start(problem: &Problem) -> SolveState {
        let p = problem.field.default_params();
        let d = problem.distances(&p).unwrap();
        SolveState::initial(p, d, 0.0)
    }

    #[test]
    fn established_findings_are_proved_ones_only() {
        let pairs = vec![
            // Off the vertical plane of its line of sight by 5 m.
            PointPair {
                source: [5.0, 3.0, 1000.0],
                destination: [0.0, 3.0, 1000.0],
            },
            // One line of sight, sources at one range, 4 m apart in height.
            PointPair {
                source: [0.0, 1.0, 2000.0],
                destination: [0.0, 6.0, 2000.0],
            },
            PointPair {
                source: [0.0, 5.0, 2000.0],
                destination: [0.0, 6.0, 2000.0],
            },
        ];
        let problem = problem(pairs);
        let options = SolveOptions {
            time_limit_ms: 200.0,
            ..SolveOptions::default()
        };
        let d = diagnose(&problem, &camera(), &[], &at_start(&problem), &options);
        assert_eq!(d.unreachable, vec![0]);
        assert_eq!(d.conflicts, vec![[1, 2]]);
        assert!(d.unresolved.is_empty(), "{:?}", d.unresolved);
        assert!(d.messages.iter().all(|m| m.contains("cannot be met")));
    }

    #[test]
    fn a_search_that_found_nothing_says_so_and_proves_nothing() {
        // Solvable (one pair, a lift a cold inversion gives), but a search of one start and
        // one iteration finds nothing: unresolved, never "cannot".
        let problem = problem(vec![PointPair {
            source: [0.0, 6.0, 3000.0],
            destination: [0.0, 14.0, 3000.0],
        }]);
        let options = SolveOptions {
            starts: 1,
            max_iterations: 1,
            ..SolveOptions::default()
        };
        let d = diagnose(&problem, &camera(), &[], &at_start(&problem), &options);
        assert!(d.unreachable.is_empty() && d.conflicts.is_empty());
        assert_eq!(d.unresolved, vec![0]);
        assert!(
            d.messages
                .iter()
                .all(|m| m.starts_with("no `logistic` field found") && m.contains("px")),
            "{:?}",
            d.messages
        );
        assert!(!d.messages.iter().any(|m| m.contains("cannot")));
    }
}
