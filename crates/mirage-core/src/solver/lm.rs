//! Projected Levenberg–Marquardt on the pair residuals.
//!
//! Each step solves `(JᵀJ + λ·D) δ = −Jᵀr` with Marquardt's scaling `D = diag(JᵀJ)` over the
//! free variables that are not held at a bound by the gradient, clamps the step into the box and
//! accepts it if `|r|²` decreases; `λ` shrinks on success and grows on failure.

use super::{Problem, SolveError, SolveOptions, SolveState, Solver, Termination, clamped};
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
    stalls: usize,
    /// Iteration and `|r|²` at the last progress check.
    checkpoint: (usize, f64),
    done: Option<Termination>,
}

/// Iterations between progress checks, and the relative decrease of `|r|²` expected over them.
const PROGRESS_WINDOW: usize = 15;
const PROGRESS_MIN: f64 = 0.05;

impl Lm {
    pub fn new(problem: Problem, start: &[f64], options: &SolveOptions) -> Result<Lm, SolveError> {
        let params = clamped(&problem, start);
        let (r, jac, distances_m) = problem.residuals_and_jacobian(&params)?;
        let u = problem.to_internal(&params);
        let checkpoint = (0, r.norm_squared());
        let done = (problem.free.is_empty() || problem.pairs.is_empty())
            .then_some(Termination::NothingToSolve);
        Ok(Lm {
            state: SolveState {
                params,
                distances_m,
                evaluations: 1,
                iterations: 0,
            },
            problem,
            options: *options,
            u,
            r,
            jac,
            lambda: 1e-3,
            stalls: 0,
            checkpoint,
            done,
        })
    }

    fn finish(&mut self, t: Termination) -> Option<Termination> {
        self.done = Some(t);
        Some(t)
    }
}

impl Solver for Lm {
    fn step(&mut self) -> Option<Termination> {
        if let Some(t) = self.done {
            return Some(t);
        }
        if self.state.max_distance_m() <= self.options.converge_m {
            return self.finish(Termination::Converged);
        }
        if self.state.iterations >= self.options.max_iterations {
            return self.finish(Termination::MaxIterations);
        }
        if self.state.evaluations >= self.options.max_evaluations {
            return self.finish(Termination::MaxEvaluations);
        }
        let it = self.state.iterations;
        if it >= self.checkpoint.0 + PROGRESS_WINDOW {
            let now = self.r.norm_squared();
            if now > (1.0 - PROGRESS_MIN) * self.checkpoint.1 {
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
        let Some(delta) = sys.cholesky().map(|c| c.solve(&rhs)) else {
            self.lambda *= 10.0;
            return None;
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
        match self.problem.residuals_and_jacobian(&p_new) {
            Ok((r, jac, dist)) if r.norm_squared() < old => {
                let gain = (old - r.norm_squared()) / old;
                self.stalls = if gain < 1e-9 { self.stalls + 1 } else { 0 };
                (self.u, self.r, self.jac) = (u_new, r, jac);
                self.state.params = p_new;
                self.state.distances_m = dist;
                self.lambda = (self.lambda / 3.0).max(1e-12);
                if self.stalls >= 3 {
                    return self.finish(Termination::Stalled);
                }
            }
            // A worse point, or one where the field breaks down: damp harder.
            _ => {
                self.lambda *= 4.0;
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
