//! What a solve achieved, pair by pair, and why pairs that are not met cannot be.
//!
//! The thesis's main limitation was that constraints not coherent with the model gave a
//! silently wrong result. [`diagnose`] reports every pair's residual in metres and in pixels,
//! and for each unmet pair finds out whether the model cannot meet it even alone
//! (`unreachable`) or only together with a specific other pair (`conflicts`), by re-solving
//! the single pair and each two-pair subset from the solution.

use crate::camera::Camera;
use crate::pairs::closest_point;
use crate::solver::{Problem, SolveOptions, solve};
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
    /// Pairs the model cannot meet even on their own.
    pub unreachable: Vec<usize>,
    /// Pairs each of which can be met alone but not together.
    pub conflicts: Vec<[usize; 2]>,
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
    let d = problem.pairs[i].destination() - problem.camera;
    let normal = nalgebra::Vector3::new(-d.z, 0.0, d.x).try_normalize(0.0)?;
    Some(
        (problem.pairs[i].source() - problem.camera)
            .dot(&normal)
            .abs(),
    )
}

/// Most pairs for which the pairwise conflict search runs (it is quadratic).
const MAX_PAIRWISE: usize = 12;

/// Every pair's residual at `params`, in metres and pixels.
pub fn pair_reports(
    problem: &Problem,
    camera: &Camera,
    names: &[Option<String>],
    params: &[f64],
    options: &SolveOptions,
) -> Vec<PairReport> {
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
                residual_px: camera.residual_px(residual_m, (src - camera.position()).norm()),
                met: residual_m <= options.tolerance_m,
                closest: closest.into(),
            }
        })
        .collect()
}

/// Residuals of `params` and, for unmet pairs, what stands in their way.
pub fn diagnose(
    problem: &Problem,
    camera: &Camera,
    names: &[Option<String>],
    params: &[f64],
    options: &SolveOptions,
) -> Diagnosis {
    let pairs = pair_reports(problem, camera, names, params, options);
    let unmet: Vec<usize> = pairs.iter().filter(|p| !p.met).map(|p| p.index).collect();
    let label = |i: usize| match &pairs[i].name {
        Some(n) => format!("pair {i} ({n})"),
        None => format!("pair {i}"),
    };
    let met_by = |which: &[usize]| {
        solve(problem.with_pairs(which), params, options)
            .map(|s| s.state.max_distance_m() <= options.tolerance_m)
            .unwrap_or(false)
    };
    let (mut unreachable, mut conflicts, mut messages) = (Vec::new(), Vec::new(), Vec::new());
    for &i in &unmet {
        if !met_by(&[i]) {
            unreachable.push(i);
            let why = match plane_offset(problem, i) {
                Some(off) if off > options.tolerance_m => format!(
                    "its source lies {off:.3} m off the vertical plane of its line of sight, and a field that varies with altitude only keeps every ray in that plane"
                ),
                _ => "the parameters cannot bend the path that far within their bounds".to_string(),
            };
            messages.push(format!(
                "{} cannot be met by the `{}` model even alone (best miss {:.3} m): {why}",
                label(i),
                problem.field.model.name(),
                pairs[i].residual_m
            ));
        }
    }
    if problem.pairs.len() <= MAX_PAIRWISE {
        for &i in unmet.iter().filter(|i| !unreachable.contains(i)) {
            for j in (0..problem.pairs.len()).filter(|&j| j != i && !unreachable.contains(&j)) {
                let key = [i.min(j), i.max(j)];
                if !conflicts.contains(&key) && !met_by(&key) {
                    conflicts.push(key);
                    messages.push(format!(
                        "{} and {} cannot be met together by the `{}` model",
                        label(key[0]),
                        label(key[1]),
                        problem.field.model.name()
                    ));
                }
            }
        }
    }
    if conflicts.is_empty() && unreachable.is_empty() && !unmet.is_empty() {
        messages.push(format!(
            "pairs {unmet:?} are unmet, but every single pair and every two pairs can be met: the set as a whole asks more of the model than it can give"
        ));
    }
    Diagnosis {
        pairs,
        unreachable,
        conflicts,
        messages,
    }
}
