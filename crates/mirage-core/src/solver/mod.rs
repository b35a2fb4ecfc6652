//! Finding field parameters for which every pair's light path passes through its source.
//!
//! A [`Problem`] holds the field, the camera position, the pairs and which parameters are free.
//! Two solvers step over explicit state ([`Solver::step`]), so a GUI can run a few steps per
//! frame, show progress and drop a solve when the user edits again:
//! - [`Lm`]: Levenberg–Marquardt on the per-pair residual vectors, with the exact Jacobian of the
//!   closest path point with respect to the parameters (forward-mode AD through the
//!   integrator). The default: it reaches solvable targets to well under a millimetre.
//! - [`Bobyqa`]: Powell's derivative-free BOBYQA with bounds, as in the thesis, on either the
//!   thesis cost `Σ dist_i` (Eq. 4.1) or the smooth `Σ dist_i²`.
//!
//! Both warm start from any parameter vector, so re-solving after a small edit takes a few
//! iterations.
//!
//! # References
//! - M. J. D. Powell, "The BOBYQA algorithm for bound constrained optimization without
//!   derivatives", Cambridge NA Report NA2009/06, 2009.
//! - D. W. Marquardt, "An algorithm for least-squares estimation of nonlinear parameters",
//!   SIAM J. Appl. Math. 11(2), 1963.

mod bobyqa;
mod global;
mod lm;
mod nearest;
mod problem;

pub use self::bobyqa::Bobyqa;
pub use self::global::{BATCH, Global};
pub use self::lm::Lm;
pub use self::nearest::{change, corrected, nearest};
pub use self::problem::{Linearization, Problem};

use crate::camera::Camera;
use crate::field::FieldError;
use crate::pairs::PointPair;
use crate::path::TraceError;
use crate::real::MAX_FREE;
use serde::{Deserialize, Serialize};

/// Which solver.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Levenberg–Marquardt with exact derivatives.
    #[default]
    Lm,
    /// Derivative-free BOBYQA.
    Bobyqa,
}

impl Method {
    /// Every method by the name scene files (`[solver] method`), `--solver` and Python's
    /// `solver=` give it.
    pub const NAMES: [(&'static str, Method); 2] = [("lm", Method::Lm), ("bobyqa", Method::Bobyqa)];
}

impl Cost {
    /// Every cost by the name scene files (`[solver] cost`) and `--cost` give it.
    pub const NAMES: [(&'static str, Cost); 2] = [
        ("least_squares", Cost::LeastSquares),
        ("thesis", Cost::Thesis),
    ];
}

/// What BOBYQA minimizes (Levenberg–Marquardt always minimizes `Σ |r_i|²`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Cost {
    /// `Σ dist_i²`: smooth at the solution.
    #[default]
    LeastSquares,
    /// The thesis's `Σ dist_i` (Eq. 4.1), which has a corner at zero.
    Thesis,
}

/// Solver settings.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SolveOptions {
    pub method: Method,
    pub cost: Cost,
    /// A solve is converged when every pair's distance is at most this (metres).
    pub converge_m: f64,
    /// A pair counts as met when its distance is at most this (metres).
    pub tolerance_m: f64,
    /// Per run: the caller's start and each generated start are runs of their own.
    pub max_iterations: usize,
    pub max_evaluations: usize,
    /// The wall-clock safety net of a whole solve, its diagnosis included: far above a
    /// normal solve, which its work budget ([`SolveOptions::starts`], `max_iterations`,
    /// `max_evaluations`) ends, so that the same scene gives the same field at any load.
    /// When it fires the best field found is returned with [`Termination::TimeLimit`], and
    /// the report says so.
    pub time_limit_ms: f64,
    /// The instant the safety net fires, where a caller has fixed it for a solve and
    /// everything after it ([`SolveOptions::until_deadline`]): the diagnosis's searches then
    /// share the solve's one net rather than each starting its own.
    #[serde(skip)]
    pub until: Option<std::time::Instant>,
    /// Most starts the global strategy tries, the caller's included ([`Global`]).
    pub starts: usize,
    /// A pair counts as met only when its miss is also at most this many pixels; the
    /// solver works to the smallest tolerance in metres this gives over the pairs
    /// ([`SolveOptions::working`]).
    pub tolerance_px: Option<f64>,
    /// Whether the search keeps to the plausibility limits ([`crate::physical::Limits`]).
    pub plausible: bool,
    /// Weight of the least-change rows ([`Problem::regularization`]).
    pub regularization: f64,
    /// Weight of the same rows toward the neighbouring frame's field in a sequence
    /// (`[solver] continuity`, default the scene's `regularization`): [`crate::sequence`].
    pub continuity: f64,
}

impl SolveOptions {
    /// Each pair's tolerance in metres: `tolerance_m`, and where `tolerance_px` is set, no
    /// more than the miss at the pair's source that many pixels make as `camera` sees it.
    pub fn pair_tolerances_m(&self, camera: &Camera, pairs: &[PointPair]) -> Vec<f64> {
        pairs
            .iter()
            .map(|p| {
                let px = self.tolerance_px.map_or(f64::INFINITY, |px| {
                    px * (p.source() - camera.position()).norm() / camera.focal_px()
                });
                self.tolerance_m.min(px)
            })
            .collect()
    }

    /// These options with `tolerance_m` the smallest of the pairs' tolerances: what the
    /// solver works to, so that each pair is met on its own terms.
    pub fn working(&self, camera: &Camera, pairs: &[PointPair]) -> SolveOptions {
        let tolerance_m = self
            .pair_tolerances_m(camera, pairs)
            .into_iter()
            .fold(f64::INFINITY, f64::min);
        SolveOptions {
            tolerance_m: if tolerance_m.is_finite() {
                tolerance_m
            } else {
                SolveOptions::default().tolerance_m
            },
            ..*self
        }
    }

    /// When the safety net fires: [`SolveOptions::until`] where fixed, else
    /// [`SolveOptions::time_limit_ms`] from now; `None` where that is beyond what the clock
    /// can represent (an effectively unlimited budget).
    pub fn deadline(&self) -> Option<std::time::Instant> {
        if self.until.is_some() {
            return self.until;
        }
        let budget = std::time::Duration::try_from_secs_f64(self.time_limit_ms / 1e3).ok()?;
        std::time::Instant::now().checked_add(budget)
    }

    /// These options with the safety net fixed from now ([`SolveOptions::until`]), for a
    /// solve and the searches that follow it.
    pub fn until_deadline(&self) -> SolveOptions {
        SolveOptions {
            until: self.deadline(),
            ..*self
        }
    }

    /// Whether the safety net has fired.
    pub fn past_deadline(&self) -> bool {
        self.until.is_some_and(|d| std::time::Instant::now() >= d)
    }
}

/// The default weight of the least-change rows: a millimetre of pair miss per unit of the
/// solver's variables (a decade of a width or `k_s` is 2.3 units; a logistic amplitude's
/// unit is 10⁻⁴). Measured on the solvability suite (docs/solver.md, "Least change").
pub const REGULARIZATION: f64 = 1e-3;

/// The miss, in the camera's pixels, within which a scene's pair is met unless its file
/// sets `tolerance_m` or `tolerance_px`: a quarter pixel, below what a viewer sees and what
/// the editor shows. (A scene always has a camera; a [`Problem`] built without one, as the
/// solve suite's, is judged by [`SolveOptions::default`]'s `tolerance_m`.)
pub const TOLERANCE_PX: f64 = 0.25;

/// The default wall-clock safety net of a solve: 30 times the longest a default solve's
/// work budget took on the solve suite and the directives (docs/solver.md), so that it fires
/// only on a scene whose every trace is slow (tiny integrator steps), never as the budget.
pub const TIME_LIMIT_MS: f64 = 60_000.0;

impl Default for SolveOptions {
    fn default() -> Self {
        SolveOptions {
            method: Method::Lm,
            cost: Cost::LeastSquares,
            converge_m: 1e-5,
            tolerance_m: 1e-3,
            max_iterations: 200,
            max_evaluations: 4000,
            time_limit_ms: TIME_LIMIT_MS,
            until: None,
            starts: 256,
            tolerance_px: None,
            plausible: true,
            regularization: REGULARIZATION,
            continuity: REGULARIZATION,
        }
    }
}

/// Why a solve stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Termination {
    /// Every pair is within `converge_m`.
    Converged,
    /// No further progress is possible from here: a (local) best fit that misses some pair.
    Stalled,
    MaxIterations,
    /// Every pair met; the closing polish on the scene's own integrator reached its few
    /// iterations before `converge_m` (not the solve's `max_iterations`).
    Polished,
    MaxEvaluations,
    /// There are no free parameters or no pairs.
    NothingToSolve,
    /// BOBYQA's interpolation model degenerated.
    ModelDegenerate,
    /// The wall-clock budget ran out.
    TimeLimit,
}

/// Where a solver stands.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SolveState {
    /// Full effective parameter vector.
    pub params: Vec<f64>,
    /// Distance of each pair's path to its source (Eq. 4.1), metres.
    pub distances_m: Vec<f64>,
    /// Number of times the whole set of pair paths was traced.
    pub evaluations: usize,
    pub iterations: usize,
    /// Starts tried ([`Global`]; 1 for a single local run).
    pub starts: usize,
    /// The largest relative excess of the field over the problem's plausibility limits; 0
    /// when they hold or none are set.
    #[serde(skip)]
    pub violation: f64,
}

impl SolveState {
    /// A solver's state before its first step: the start, traced once.
    pub fn initial(params: Vec<f64>, distances_m: Vec<f64>, violation: f64) -> SolveState {
        SolveState {
            params,
            distances_m,
            evaluations: 1,
            iterations: 0,
            starts: 1,
            violation,
        }
    }

    /// Whether every pair is within `tolerance_m` and the field within the limits.
    pub fn meets(&self, tolerance_m: f64) -> bool {
        self.max_distance_m() <= tolerance_m && self.violation <= 0.0
    }

    /// The thesis cost `Σ dist_i`.
    pub fn cost_m(&self) -> f64 {
        self.distances_m.iter().sum()
    }

    pub fn max_distance_m(&self) -> f64 {
        self.distances_m.iter().copied().fold(0.0, f64::max)
    }
}

/// A solve that cannot start.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SolveError {
    #[error("{count} parameters are free, but at most {MAX_FREE} can be solved for at once")]
    TooManyFree { count: usize },
    #[error("invalid start parameters: {0}")]
    Field(#[from] FieldError),
    #[error("pair {pair}: {error}")]
    Trace { pair: usize, error: TraceError },
}

/// The stop every solver checks before a step: already over, converged, or out of
/// iterations. Latches the outcome in `done` so later steps repeat it.
fn stop_before_step(
    done: &mut Option<Termination>,
    state: &SolveState,
    options: &SolveOptions,
) -> Option<Termination> {
    if done.is_none() {
        *done = if state.meets(options.converge_m) {
            Some(Termination::Converged)
        } else if state.iterations >= options.max_iterations {
            Some(Termination::MaxIterations)
        } else {
            None
        };
    }
    *done
}

/// A stepwise solver.
pub trait Solver: Send {
    /// Advances by one iteration (one trial step); `Some` once the solve is over.
    fn step(&mut self) -> Option<Termination>;
    fn state(&self) -> &SolveState;
}

impl<S: Solver + ?Sized> Solver for Box<S> {
    fn step(&mut self) -> Option<Termination> {
        (**self).step()
    }
    fn state(&self) -> &SolveState {
        (**self).state()
    }
}

/// Starts the solver `options.method` from `start` (clamped into the bounds):
/// Levenberg–Marquardt under the multi-start strategy of [`Global`], or BOBYQA once, as the
/// thesis ran it. The least change is measured from `start` unless the problem names its
/// own [`Problem::toward`].
pub fn start(
    mut problem: Problem,
    start: &[f64],
    options: &SolveOptions,
) -> Result<Box<dyn Solver>, SolveError> {
    problem.check_start(start)?;
    if problem.toward.is_none() {
        problem.toward = Some(clamped(&problem, start));
    }
    Ok(match options.method {
        Method::Lm => Box::new(Global::new(problem, start, options)?),
        Method::Bobyqa => Box::new(Bobyqa::new(problem, start, options)?),
    })
}

/// Whether `a` is a better fit than `b`: within the limits before beyond them, then a
/// smaller worst miss, then a smaller total.
fn better(a: &SolveState, b: &SolveState) -> bool {
    (a.violation > 0.0, a.max_distance_m(), a.cost_m())
        < (b.violation > 0.0, b.max_distance_m(), b.cost_m())
}

/// A finished solve.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Solution {
    #[serde(flatten)]
    pub state: SolveState,
    pub termination: Termination,
}

/// Runs a solver to termination, where the least-change rows are on, with the field
/// nearest the start that meets the pairs ([`nearest`]): a start that nearly meets them (a
/// frame after its neighbour, a small edit) is projected there at once; otherwise the
/// solver's field is settled there ([`settle`]).
pub fn solve(
    problem: Problem,
    start_params: &[f64],
    options: &SolveOptions,
) -> Result<Solution, SolveError> {
    let mut spent = 0;
    if let Some(toward) = least_change_from(&problem, start_params)
        && problem.check_start(start_params).is_ok()
        && let Some(state) = nearest(&problem, &clamped(&problem, start_params), &toward, options)
    {
        if state.meets(options.converge_m) {
            return Ok(Solution {
                state,
                termination: Termination::Converged,
            });
        }
        spent = state.evaluations;
    }
    let mut solution = solve_with(start(problem.clone(), start_params, options))?;
    solution.state.evaluations += spent;
    solution.state = settle(&problem, start_params, solution.state, options);
    Ok(solution)
}

/// Where the least change of a solve from `start` is measured, if its rows are on.
fn least_change_from(problem: &Problem, start: &[f64]) -> Option<Vec<f64>> {
    (problem.regularization > 0.0 && problem.nothing_to_solve().is_none())
        .then(|| problem.toward.clone())
        .map(|t| t.unwrap_or_else(|| clamped(problem, start)))
}

/// A finished solve's field (`found`, started from `start`) moved, where the least-change
/// rows are on and it meets the pairs, to the nearest met field ([`nearest`]) — kept where
/// that is nearer the start than `found` (or meets the pairs to `converge_m` where `found`
/// does not), misses no pair by more and goes no further beyond the limits.
pub fn settle(
    problem: &Problem,
    start: &[f64],
    found: SolveState,
    options: &SolveOptions,
) -> SolveState {
    let Some(toward) =
        least_change_from(problem, start).filter(|_| found.meets(options.tolerance_m))
    else {
        return found;
    };
    let Some(state) = nearest(problem, &found.params, &toward, options) else {
        return found;
    };
    let nearer = change(problem, &state.params, &toward) <= change(problem, &found.params, &toward);
    let as_met = state.max_distance_m() <= found.max_distance_m().max(options.converge_m);
    if as_met && (nearer || !found.meets(options.converge_m)) && state.violation <= found.violation
    {
        SolveState {
            evaluations: found.evaluations + state.evaluations,
            iterations: found.iterations + state.iterations,
            starts: found.starts,
            ..state
        }
    } else {
        found
    }
}

/// Runs a solver, if it could start, to termination.
fn solve_with(solver: Result<impl Solver, SolveError>) -> Result<Solution, SolveError> {
    let mut solver = solver?;
    loop {
        if let Some(termination) = solver.step() {
            return Ok(Solution {
                state: solver.state().clone(),
                termination,
            });
        }
    }
}

/// Clamps `start` into the problem's bounds.
fn clamped(problem: &Problem, start: &[f64]) -> Vec<f64> {
    start
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            if problem.free.contains(&i) {
                v.clamp(problem.lower[i], problem.upper[i])
            } else {
                v
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::{IndexField, Model};
    use crate::path::TraceSettings;
    use nalgebra::Vector3;

    /// Pairs that a known parameter vector satisfies exactly: each source is the point of the
    /// true path at the destination's distance.
    pub(super) fn synthetic(truth: &[f64], destinations: &[[f64; 3]]) -> Problem {
        let camera = Vector3::new(0.0, 2.0, 0.0);
        let mut problem = Problem::new(
            IndexField::new(Model::Logistic),
            camera,
            Vec::new(),
            TraceSettings::default(),
        );
        for d in destinations {
            let range = (Vector3::from(*d) - camera).xz().norm();
            let src = crate::suite::path_point_at_range(&problem, truth, *d, range).unwrap();
            problem.pairs.push(PointPair {
                source: src.into(),
                destination: *d,
            });
        }
        problem
    }

    pub(super) fn superior_truth() -> Vec<f64> {
        vec![1.0, 3.0, 0.2, 8.0, 200.0, 1.5, 0.3, 6e-4]
    }

    /// A start a few per cent off a field that meets the pairs: with the least-change rows
    /// on, the solve is the projection alone (no search, a handful of traces), meets the
    /// pairs to the integrator's precision, and is no farther from the start than the
    /// truth (a met field too) is.
    #[test]
    fn a_start_that_nearly_meets_its_pairs_is_projected_without_a_search() {
        let truth = superior_truth();
        let mut problem = synthetic(&truth, &[[0.0, 9.0, 2500.0], [0.0, 1.0, 1500.0]]);
        problem.regularization = REGULARIZATION;
        let start: Vec<f64> = truth
            .iter()
            .zip([1.02, 0.99, 1.01, 1.0, 0.98, 1.01, 1.0, 1.01])
            .map(|(a, b)| a * b)
            .collect();
        let solved = solve(problem.clone(), &start, &SolveOptions::default()).unwrap();
        let s = &solved.state;
        assert_eq!(solved.termination, Termination::Converged);
        assert!(s.max_distance_m() < 1e-8, "{:?}", s.distances_m);
        assert_eq!(s.starts, 1);
        assert!(s.evaluations <= 12, "{} evaluations", s.evaluations);
        assert!(change(&problem, &s.params, &start) <= change(&problem, &truth, &start));
    }

    #[test]
    fn cost_within_stops_at_the_first_pair_that_passes_the_cap() {
        let problem = synthetic(
            &superior_truth(),
            &[[0.0, 9.0, 2500.0], [0.0, 1.0, 1500.0], [0.0, 6.0, 2000.0]],
        );
        let p = problem.field.default_params();
        let d = problem.distances(&p).unwrap();
        let sq: Vec<f64> = d.iter().map(|x| x * x).collect();
        let full: f64 = sq.iter().sum();
        assert!(sq.iter().all(|&x| x > 0.0), "{d:?}");
        assert_eq!(problem.cost_within(&p, f64::INFINITY).unwrap(), full);
        assert_eq!(problem.cost_within(&p, full).unwrap(), full);
        // Under the first pair's own share the sum stops there; between the first two
        // pairs' shares, after the second.
        assert_eq!(problem.cost_within(&p, 0.5 * sq[0]).unwrap(), sq[0]);
        assert_eq!(
            problem.cost_within(&p, sq[0] + 0.5 * sq[1]).unwrap(),
            sq[0] + sq[1]
        );
    }

    #[test]
    fn jacobian_matches_finite_differences_of_the_residual_distance() {
        let mut problem = synthetic(&superior_truth(), &[[0.0, 9.0, 2500.0], [0.0, 1.0, 1500.0]]);
        // Fixed steps, so that the difference quotients see a smooth map (adaptive step-size
        // decisions would jump under the perturbation).
        problem.settings.integrator = crate::path::Integrator::Rk4 {
            step_m: 5.0,
            max_steps: 10_000,
        };
        let p = problem.field.default_params();
        let lin = problem.residuals_and_jacobian(&p).unwrap();
        let (r, jac, dist) = (lin.residuals, lin.jacobian, lin.distances_m);
        let u = problem.to_internal(&p);
        for k in 0..u.len() {
            let h = 1e-6 * u[k].abs().max(1e-2);
            let (mut a, mut b) = (u.clone(), u.clone());
            a[k] -= h;
            b[k] += h;
            let da = problem.distances(&problem.from_internal(&a, &p)).unwrap();
            let db = problem.distances(&problem.from_internal(&b, &p)).unwrap();
            for i in 0..problem.pairs.len() {
                let fd = (db[i] - da[i]) / (2.0 * h);
                // d|r|/du = r̂·∂r/∂u.
                let ri = r.rows(3 * i, 3);
                let analytic = (ri.transpose() * jac.view((3 * i, k), (3, 1)))[(0, 0)] / dist[i];
                assert!(
                    (fd - analytic).abs() <= 1e-4 * fd.abs().max(analytic.abs()) + 1e-7,
                    "pair {i} var {k}: {analytic} vs {fd}"
                );
            }
        }
    }

    #[test]
    fn lm_recovers_a_field_that_satisfies_the_pairs() {
        let problem = synthetic(
            &superior_truth(),
            &[[0.0, 9.0, 2500.0], [0.0, 1.0, 1500.0], [30.0, 5.0, 2000.0]],
        );
        let start = problem.field.default_params();
        let before = problem.distances(&start).unwrap();
        assert!(before.iter().any(|&d| d > 0.5), "{before:?}");
        let sol = solve(problem.clone(), &start, &SolveOptions::default()).unwrap();
        assert_eq!(sol.termination, Termination::Converged, "{sol:?}");
        // Independent check: retrace with the solution.
        let after = problem.distances(&sol.state.params).unwrap();
        assert!(after.iter().all(|&d| d < 1e-4), "{after:?}");
    }

    #[test]
    fn bobyqa_least_squares_reaches_the_target() {
        let problem = synthetic(&superior_truth(), &[[0.0, 9.0, 2500.0], [0.0, 1.0, 1500.0]]);
        let options = SolveOptions {
            method: Method::Bobyqa,
            ..SolveOptions::default()
        };
        let sol = solve(problem.clone(), &problem.field.default_params(), &options).unwrap();
        assert!(sol.state.max_distance_m() < 1e-3, "{sol:?}");
    }

    #[test]
    fn contradictory_pairs_stall_with_a_residual() {
        // One line of sight cannot pass through two points at the same distance.
        let camera = Vector3::new(0.0, 2.0, 0.0);
        let d = [0.0, 6.0, 2000.0];
        let pairs = vec![
            PointPair {
                source: [0.0, 4.0, 2000.0],
                destination: d,
            },
            PointPair {
                source: [0.0, 8.0, 2000.0],
                destination: d,
            },
        ];
        let problem = Problem::new(
            IndexField::new(Model::Logistic),
            camera,
            pairs,
            TraceSettings::default(),
        );
        let sol = solve(
            problem.clone(),
            &problem.field.default_params(),
            &SolveOptions::default(),
        )
        .unwrap();
        assert_ne!(sol.termination, Termination::Converged);
        assert!(sol.state.max_distance_m() > 1.5, "{sol:?}");
    }
}
