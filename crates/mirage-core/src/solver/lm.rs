//! Projected Levenberg–Marquardt on the pair residuals.
//!
//! Each step solves `(JᵀJ + λ·D) δ = −Jᵀr` with Marquardt's scaling `D = diag(JᵀJ)` over the
//! free variables that are not held at a bound by the gradient, clamps the step into the box and
//! accepts it if `|r|²` decreases; `λ` follows Nielsen's update. Steps carry the geodesic
//! acceleration correction, which matters here: the logistic model's parameters are sloppy
//! (several combinations bend light alike) and plain LM zig-zags along their valleys.
//!
//! # References
//! - H. B. Nielsen, "Damping parameter in Marquardt's method", IMM-REP-1999-05, DTU, 1999.
//! - M. K. Transtrum, J. P. Sethna, "Improvements to the Levenberg–Marquardt algorithm for
//!   nonlinear least-squares minimization", arXiv:1201.5885, 2012.

use super::{
    Problem, SolveError, SolveOptions, SolveState, Solver, Termination, clamped, stop_before_step,
};
use nalgebra::{DMatrix, DVector};

/// Levenberg–Marquardt solver state.
pub struct Lm {
    problem: Problem,
    options: SolveOptions,
    state: SolveState,
    u: Vec<f64>,
    r: DVector<f64>,
    jac: DMatrix<f64>,
    lambda: f64,
    /// Nielsen's growth factor for `λ` after a rejected step.
    nu: f64,
    stalls: usize,
    /// Iteration and `|r|²` at the last progress check.
    checkpoint: (usize, f64),
    /// The least-change weight the run started with ([`Lm::release_least_change`]).
    first_regularization: f64,
    done: Option<Termination>,
}

/// Iterations between progress checks, and the relative decrease of `|r|²` expected over them.
/// Chosen on the solvability suite (seeds 0, 10000, 20000, 30000; 500 each, every scene met
/// at each): windows of 6 iterations against 15 cut the evaluations' p95 by 16–40 %; 5
/// gained no more. Keeping 15 and every least-change stage for the caller's start alone
/// (the generated starts cut short) put the p95 back up by 35–79 %.
const PROGRESS_WINDOW: usize = 6;
const PROGRESS_MIN: f64 = 0.05;
/// How far above the tolerance a run's |r|², extrapolated at its present rate to its last
/// iteration, may stay before it stops: far enough that a run which speeds up as it nears its
/// valley's floor (Levenberg–Marquardt's usual course) is not cut off.
const CRAWL_SLACK: f64 = 1e2;
/// The least-change rows' least share of a stalled run's pair misses (in `|r|²`) for
/// dropping them to give the run another stage ([`Lm::release_least_change`]): chosen on
/// the solvability suite, where 0.01 to 1 cut the evaluations' p95 alike (by 30 %).
const HELD: f64 = 0.1;
/// Probe length (in steps) and largest accepted `2|a|/|v|` of the geodesic acceleration.
const GEODESIC_H: f64 = 0.1;
const GEODESIC_MAX_RATIO: f64 = 0.75;

impl Lm {
    pub fn new(problem: Problem, start: &[f64], options: &SolveOptions) -> Result<Lm, SolveError> {
        let params = clamped(&problem, start);
        problem.check_start(&params)?;
        let lin = problem.residuals_and_jacobian(&params)?;
        let u = problem.to_internal(&params);
        let checkpoint = (0, fit(&problem, &lin.residuals));
        let done = problem.nothing_to_solve();
        let first_regularization = problem.regularization;
        Ok(Lm {
            state: SolveState::initial(params, lin.distances_m, lin.violation),
            r: lin.residuals,
            jac: lin.jacobian,
            problem,
            options: *options,
            u,
            lambda: 1e-3,
            nu: 2.0,
            stalls: 0,
            checkpoint,
            first_regularization,
            done,
        })
    }

    /// Ends the run with `t` — unless the least-change rows are still on: then a run that
    /// meets the pairs goes on with them a tenth as heavy from where it stands (after three
    /// tenths, without them), so the pairs come first: the rows have chosen the valley's
    /// point nearest the start, and each lighter stage moves the misses' balance point a
    /// hundred times closer to the pairs' own, in a few small steps. One short of the pairs
    /// goes on without them, or ends ([`Lm::release_least_change`]).
    fn finish(&mut self, t: Termination) -> Option<Termination> {
        if t != Termination::MaxEvaluations && self.release_least_change() {
            return None;
        }
        self.done = Some(t);
        Some(t)
    }

    /// Lightens the least-change rows tenfold (below a thousandth of their first weight,
    /// drops them) and relinearizes; whether they were on. A run that has stopped short
    /// of the pairs drops them at once, and only where they weigh at least [`HELD`] of its
    /// pairs' misses: lighter rows cannot be what holds it there, and the nearest met field
    /// is found after the search anyway ([`super::settle`]).
    fn release_least_change(&mut self) -> bool {
        if self.problem.regularization == 0.0 || self.problem.toward.is_none() {
            return false;
        }
        if self.state.meets(self.options.tolerance_m) {
            self.problem.regularization *= 0.1;
            if self.problem.regularization < 1e-3 * self.first_regularization {
                self.problem.regularization = 0.0;
            }
        } else {
            let misses = fit(&self.problem, &self.r);
            if self.r.norm_squared() - misses < HELD * misses {
                return false;
            }
            self.problem.regularization = 0.0;
        }
        let Ok(lin) = self.problem.residuals_and_jacobian(&self.state.params) else {
            return false;
        };
        self.state.evaluations += 1;
        self.checkpoint = (self.state.iterations, fit(&self.problem, &lin.residuals));
        (self.r, self.jac) = (lin.residuals, lin.jacobian);
        self.state.distances_m = lin.distances_m;
        self.state.violation = lin.violation;
        (self.lambda, self.nu, self.stalls) = (1e-3, 2.0, 0);
        true
    }
}

/// `|r|²` over the rows that measure the fit ([`Problem::fit_rows`]): the least-change rows
/// never reach zero, so progress and stopping look past them.
fn fit(problem: &Problem, r: &DVector<f64>) -> f64 {
    r.rows(0, problem.fit_rows()).norm_squared()
}

impl Solver for Lm {
    fn step(&mut self) -> Option<Termination> {
        if let Some(t) = stop_before_step(&mut self.done, &self.state, &self.options) {
            return Some(t);
        }
        if self.state.evaluations >= self.options.max_evaluations {
            return self.finish(Termination::MaxEvaluations);
        }
        let it = self.state.iterations;
        if it >= self.checkpoint.0 + PROGRESS_WINDOW {
            let now = fit(&self.problem, &self.r);
            if now > (1.0 - PROGRESS_MIN) * self.checkpoint.1 {
                return self.finish(Termination::Stalled);
            }
            // Crawling toward an asymptote (the logistic model's amplitudes are scale-free, so
            // some targets are met only as one of them tends to zero): once every pair is
            // well inside the tolerance, slow progress is as good as converged.
            if now > 0.5 * self.checkpoint.1 && self.state.meets(0.1 * self.options.tolerance_m) {
                return self.finish(Termination::Converged);
            }
            // Crawling toward a far target: at this window's rate, the iterations left would
            // not bring |r|² within CRAWL_SLACK·tolerance² (every pair met has |r|² under
            // pairs·tolerance²), so the run stops now rather than at its iteration limit.
            let windows_left =
                self.options.max_iterations.saturating_sub(it) as f64 / PROGRESS_WINDOW as f64;
            let rate = now / self.checkpoint.1;
            let tolerance2 = self.options.tolerance_m * self.options.tolerance_m;
            if now * rate.powf(windows_left) > CRAWL_SLACK * tolerance2 {
                return self.finish(Termination::Stalled);
            }
            self.checkpoint = (it, now);
        }
        self.state.iterations += 1;
        let (lo, hi) = self.problem.internal_bounds();
        let a = self.jac.transpose() * &self.jac;
        let g = self.jac.transpose() * &self.r;
        let n = self.u.len();
        // Variables pinned at a bound by a descent direction pointing outward stay put.
        let active: Vec<usize> = (0..n)
            .filter(|&j| {
                !((self.u[j] <= lo[j] && g[j] > 0.0) || (self.u[j] >= hi[j] && g[j] < 0.0))
            })
            .collect();
        let max_diag = active.iter().map(|&j| a[(j, j)]).fold(0.0, f64::max);
        if active.is_empty() || max_diag == 0.0 {
            return self.finish(Termination::Stalled);
        }
        let k = active.len();
        let mut sys = DMatrix::zeros(k, k);
        let mut rhs = DVector::zeros(k);
        for (p, &i) in active.iter().enumerate() {
            rhs[p] = -g[i];
            for (q, &j) in active.iter().enumerate() {
                sys[(p, q)] = a[(i, j)];
            }
            sys[(p, p)] += self.lambda * a[(i, i)].max(1e-9 * max_diag);
        }
        let Some(chol) = sys.cholesky() else {
            self.lambda *= 10.0;
            return None;
        };
        let velocity = chol.solve(&rhs);
        let full = |d: &DVector<f64>| {
            let mut v = DVector::zeros(n);
            for (p, &j) in active.iter().enumerate() {
                v[j] = d[p];
            }
            v
        };
        // Geodesic acceleration (Transtrum & Sethna): the second directional derivative of the
        // residuals along the step, by one cheap value-only trace, bends the step along the
        // curved valleys this model's parameters form.
        let probe: Vec<f64> = (0..n)
            .map(|j| (self.u[j] + GEODESIC_H * full(&velocity)[j]).clamp(lo[j], hi[j]))
            .collect();
        self.state.evaluations += 1;
        let accel = match self
            .problem
            .residual_vector(&self.problem.from_internal(&probe, &self.state.params))
        {
            Ok(r_h) => {
                let probe_step =
                    DVector::from_iterator(n, probe.iter().zip(&self.u).map(|(a, b)| a - b));
                let rvv =
                    (r_h - &self.r - &self.jac * probe_step) * (2.0 / (GEODESIC_H * GEODESIC_H));
                let jt_rvv = self.jac.transpose() * rvv;
                let a = chol.solve(&DVector::from_iterator(
                    k,
                    active.iter().map(|&j| -jt_rvv[j]),
                ));
                (2.0 * a.norm() <= GEODESIC_MAX_RATIO * velocity.norm()).then_some(a)
            }
            Err(_) => None,
        };
        let delta = match accel {
            Some(a) => &velocity + a * 0.5,
            None => velocity,
        };
        let mut u_new = self.u.clone();
        for (p, &j) in active.iter().enumerate() {
            u_new[j] = (self.u[j] + delta[p]).clamp(lo[j], hi[j]);
        }
        let moved = u_new
            .iter()
            .zip(&self.u)
            .map(|(a, b)| (a - b).abs() / (1.0 + b.abs()))
            .fold(0.0, f64::max);
        if moved < 1e-14 {
            return self.finish(Termination::Stalled);
        }
        let p_new = self.problem.from_internal(&u_new, &self.state.params);
        self.state.evaluations += 1;
        let old = self.r.norm_squared();
        // Predicted decrease of ½|r|² by the damped linear model, ½ δᵀ(λDδ − g).
        let damped = DVector::from_iterator(
            k,
            active
                .iter()
                .enumerate()
                .map(|(p, &i)| self.lambda * a[(i, i)].max(1e-9 * max_diag) * delta[p]),
        );
        let predicted = 0.5 * delta.dot(&(damped + &rhs));
        // A step into an unphysical field (e.g. an APM temperature under 100 K anywhere in
        // the scene, even where no path goes) is rejected like a worse one. The trial is
        // judged on plain values; only an accepted step pays for the dual-number trace.
        let improves = self
            .problem
            .check_start(&p_new)
            .and_then(|()| self.problem.cost_within(&p_new, old))
            .is_ok_and(|c| c < old);
        if improves {
            self.state.evaluations += 1;
        }
        let lin = improves
            .then(|| self.problem.residuals_and_jacobian(&p_new).ok())
            .flatten();
        match lin {
            Some(lin) if lin.residuals.norm_squared() < old => {
                let new = lin.residuals.norm_squared();
                let rho = 0.5 * (old - new) / predicted.max(f64::MIN_POSITIVE);
                self.stalls = if (old - new) / old < 1e-9 {
                    self.stalls + 1
                } else {
                    0
                };
                (self.u, self.r, self.jac) = (u_new, lin.residuals, lin.jacobian);
                self.state.params = p_new;
                self.state.distances_m = lin.distances_m;
                self.state.violation = lin.violation;
                // Nielsen's update: shrink λ by how well the model predicted the decrease.
                self.lambda = (self.lambda
                    * (1.0 / 3.0f64).max(1.0 - (2.0 * rho.min(1.0) - 1.0).powi(3)))
                .max(1e-12);
                self.nu = 2.0;
                if self.stalls >= 3 {
                    return self.finish(Termination::Stalled);
                }
                // The pairs met and the balance with the least-change rows flattening out
                // (a step that no longer halves |r|²): the next, lighter stage.
                if self.state.max_distance_m() <= self.options.tolerance_m && new > 0.5 * old {
                    self.release_least_change();
                }
            }
            // A worse point, or one where the field breaks down: damp harder.
            _ => {
                self.lambda *= self.nu;
                self.nu *= 2.0;
                if self.lambda > 1e12 {
                    return self.finish(Termination::Stalled);
                }
            }
        }
        None
    }

    fn state(&self) -> &SolveState {
        &self.state
    }
}
