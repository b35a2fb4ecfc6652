//! The global strategy over the local Levenberg–Marquardt solver: multi-start from a
//! deterministic low-discrepancy set.
//!
//! The first run starts where the caller says (the scene's parameters, or the current
//! solution while a marker is dragged) and runs alone: most re-solves end there in a few
//! iterations. If it stops short of the targets, further runs start from the points of a
//! Sobol sequence over the free variables' box in the solver's internal coordinates
//! (logarithmic for widths and strengths, [`Problem::to_internal`]) and advance
//! [`BATCH`] at a time, one iteration each per [`Solver::step`], in parallel (rayon).
//! The first run to meet every pair — the fewest iterations, then the lowest start index —
//! wins and the rest are dropped. Because runs advance in lockstep and each is
//! deterministic, the same scene gives the same answer on any number of cores. A run that
//! stalls is replaced by the next start, until [`SolveOptions::starts`] have been tried or
//! [`SolveOptions::time_limit_ms`] has passed; then the best field found is returned.
//!
//! Measured on the solvability suite (`examples/solve-suite.rs`), not on the examples.
//!
//! # References
//! - I. M. Sobol', "On the distribution of points in a cube and the approximate evaluation
//!   of integrals", USSR Comput. Math. Math. Phys. 7(4), 1967; direction numbers of Joe & Kuo
//!   2008 (the `sobol` crate).

use super::{Integrator, Lm, Problem, SolveError, SolveOptions, SolveState, Solver, Termination, better};
use nalgebra::Vector3;
use rayon::prelude::*;
use sobol::Sobol;
use sobol::params::JoeKuoD6;
use std::time::{Duration, Instant};

/// Runs advanced side by side once the first has failed. Fixed (not the core count), so the
/// answer does not depend on the machine.
pub const BATCH: usize = 4;

/// Iterations allowed to a run from a generated start (the caller's start gets
/// [`SolveOptions::max_iterations`]). A run that has not met its targets by then is
/// more likely in the wrong valley than slow.
const START_ITERATIONS: usize = 200;

/// The Dormand–Prince tolerance of the search runs: about 25 µm over a 10 km path, four times
/// cheaper than the default `1e-8`. A search run that meets its targets at this accuracy is
/// then polished with the scene's own integrator.
const SEARCH_TOLERANCE: f64 = 1e-6;

/// Multi-start Levenberg–Marquardt.
pub struct Global {
    problem: Problem,
    options: SolveOptions,
    /// The problem and options the search runs (all but the caller's start) use.
    search: (Problem, SolveOptions),
    /// The caller's start, then the Sobol points.
    first: Option<Vec<f64>>,
    sobol: Sobol<f64>,
    /// Live runs with their start index.
    runs: Vec<(usize, Box<dyn Solver>)>,
    tried: usize,
    best: SolveState,
    /// Evaluations and iterations spent by finished runs.
    spent: (usize, usize),
    state: SolveState,
    deadline: Instant,
    done: Option<Termination>,
    last: Termination,
}

impl Global {
    pub fn new(
        problem: Problem,
        start: &[f64],
        options: &SolveOptions,
    ) -> Result<Global, SolveError> {
        let first = Lm::new(problem.clone(), start, options)?;
        let mut coarse = problem.clone();
        if let Integrator::DormandPrince { tolerance, .. } = &mut coarse.settings.integrator {
            *tolerance = tolerance.max(SEARCH_TOLERANCE);
        }
        let search = (
            coarse,
            SolveOptions {
                converge_m: options.converge_m.max(0.1 * options.tolerance_m),
                max_iterations: START_ITERATIONS.min(options.max_iterations),
                ..*options
            },
        );
        let best = first.state().clone();
        let dims = problem.dimension().max(1);
        Ok(Global {
            sobol: Sobol::<f64>::new(dims, &JoeKuoD6::minimal()),
            first: Some(start.to_vec()),
            runs: vec![(0, Box::new(first))],
            tried: 1,
            state: SolveState {
                starts: 1,
                ..best.clone()
            },
            best,
            spent: (0, 0),
            deadline: Instant::now() + Duration::from_secs_f64(options.time_limit_ms / 1e3),
            done: problem.nothing_to_solve(),
            last: Termination::Stalled,
            problem,
            options: *options,
            search,
        })
    }

    /// The next generated start: a Sobol point mapped into the internal box, over the
    /// caller's start for the parameters that are not free.
    fn next_start(&mut self) -> Option<Vec<f64>> {
        let base = self.first.as_ref()?;
        let point = self.sobol.next()?;
        Some(
            self.problem
                .from_internal(&self.problem.start_point(&point), base),
        )
    }

    /// Tops the batch up with runs from new starts (those the field rejects are skipped).
    /// Right after the caller's start has failed, the continuation from it runs alone.
    fn refill(&mut self) {
        if self.tried <= 2 {
            self.tried += 1;
            let start = self.first.clone().unwrap_or_default();
            let (problem, options) = (self.search.0.clone(), &self.search.1);
            let run: Result<Box<dyn Solver>, SolveError> = if self.tried == 2 {
                Continuation::new(problem, &start, options).map(|c| Box::new(c) as _)
            } else {
                Incremental::new(problem, &start, options).map(|c| Box::new(c) as _)
            };
            if let Ok(run) = run {
                self.runs.push((self.tried - 1, run));
                return;
            }
        }
        let mut rejected = 0;
        while self.runs.len() < BATCH && self.tried < self.options.starts && rejected < 64 {
            let Some(p) = self.next_start() else { return };
            match Lm::new(self.search.0.clone(), &p, &self.search.1) {
                Ok(lm) => {
                    self.runs.push((self.tried, Box::new(lm)));
                    self.tried += 1;
                }
                Err(_) => rejected += 1,
            }
        }
    }

    fn finish(&mut self, t: Termination) -> Option<Termination> {
        self.done = Some(t);
        Some(t)
    }

    fn totals(&self) -> (usize, usize) {
        self.runs.iter().fold(self.spent, |(e, i), (_, r)| {
            (e + r.state().evaluations, i + r.state().iterations)
        })
    }
}

impl Solver for Global {
    fn step(&mut self) -> Option<Termination> {
        if let Some(t) = self.done {
            return Some(t);
        }
        if Instant::now() >= self.deadline {
            return self.finish(Termination::TimeLimit);
        }
        // The caller's start runs alone; generated ones only after it has failed.
        if self.runs.is_empty() {
            self.refill();
            if self.runs.is_empty() {
                return self.finish(self.last);
            }
        }
        let outcomes: Vec<Option<Termination>> = if self.runs.len() == 1 {
            vec![self.runs[0].1.step()]
        } else {
            self.runs.par_iter_mut().map(|(_, r)| r.step()).collect()
        };
        for (_, run) in &self.runs {
            if better(run.state(), &self.best) {
                self.best = run.state().clone();
            }
        }
        let (evaluations, iterations) = self.totals();
        // A run that has stopped with every pair met ends the search (a run stalled within
        // the tolerance, as where the targets are met only to 0.1 mm, is as good as converged).
        let tolerance = self.options.tolerance_m;
        let mut result = None;
        for ((k, run), t) in self.runs.iter().zip(&outcomes) {
            let Some(t) = *t else { continue };
            if run.state().max_distance_m() > tolerance {
                continue;
            }
            if *k == 0 {
                self.best = run.state().clone();
                result = Some(t);
                break;
            }
            // A search run met its targets: polish it with the scene's own integrator.
            if let Ok(polished) = super::solve_with(Lm::new(
                self.problem.clone(),
                &run.state().params,
                &self.options,
            )) && polished.state.max_distance_m() <= tolerance
            {
                self.best = polished.state;
                result = Some(polished.termination);
                break;
            }
        }
        self.state = SolveState {
            evaluations,
            iterations,
            starts: self.tried,
            ..self.best.clone()
        };
        if let Some(t) = result {
            return self.finish(t);
        }
        if outcomes.contains(&Some(Termination::NothingToSolve)) {
            return self.finish(Termination::NothingToSolve);
        }
        let mut k = 0;
        let mut spent = self.spent;
        self.runs.retain(|(_, r)| {
            let keep = outcomes[k].is_none();
            k += 1;
            if !keep {
                spent.0 += r.state().evaluations;
                spent.1 += r.state().iterations;
            }
            keep
        });
        self.spent = spent;
        if let Some(t) = outcomes.iter().flatten().next() {
            self.last = *t;
        }
        None
    }

    fn state(&self) -> &SolveState {
        &self.state
    }
}

/// Continuation from the caller's start: every pair's target starts at its path's closest
/// point to the source (met trivially) and moves to the source in stages, each solved by
/// Levenberg–Marquardt warm from the last; a stage that fails is retried at half the stride.
/// It follows the targets through the strongly nonlinear bends (ducts, near-critical rays)
/// where a direct solve from far away loses its way.
struct Continuation {
    problem: Problem,
    options: SolveOptions,
    /// Each pair's target at `t = 0`.
    from: Vec<Vector3<f64>>,
    /// The stage reached and the parameters that met it.
    t: f64,
    good: Vec<f64>,
    stride: f64,
    /// The stage being solved and its solver.
    next: f64,
    lm: Lm,
    state: SolveState,
    spent: (usize, usize),
    done: Option<Termination>,
}

/// Stages shorter than this are not tried: the path cannot be followed.
const MIN_STRIDE: f64 = 1.0 / 64.0;

impl Continuation {
    fn new(
        problem: Problem,
        start: &[f64],
        options: &SolveOptions,
    ) -> Result<Continuation, SolveError> {
        let closest = problem.closest_points::<f64>(start)?;
        let from: Vec<Vector3<f64>> = closest.iter().map(|c| c.point).collect();
        let distances_m = problem.distances(start)?;
        let mut c = Continuation {
            lm: Lm::new(problem.clone(), start, options)?,
            problem,
            options: *options,
            from,
            t: 0.0,
            good: start.to_vec(),
            stride: 0.25,
            next: 0.0,
            state: SolveState::initial(start.to_vec(), distances_m),
            spent: (0, 0),
            done: None,
        };
        c.stage(0.25)?;
        Ok(c)
    }

    /// The problem whose targets lie the fraction `t` of the way to the sources.
    fn at(&self, t: f64) -> Problem {
        let mut p = self.problem.clone();
        for (pair, from) in p.pairs.iter_mut().zip(&self.from) {
            pair.source = (from + (pair.source() - from) * t).into();
        }
        p
    }

    fn stage(&mut self, t: f64) -> Result<(), SolveError> {
        self.next = t.min(1.0);
        let options = SolveOptions {
            converge_m: if self.next < 1.0 {
                0.1 * self.options.tolerance_m
            } else {
                self.options.converge_m
            },
            ..self.options
        };
        self.spent.0 += self.lm.state().evaluations;
        self.spent.1 += self.lm.state().iterations;
        self.lm = Lm::new(self.at(self.next), &self.good, &options)?;
        Ok(())
    }
}

impl Solver for Continuation {
    fn step(&mut self) -> Option<Termination> {
        if let Some(t) = self.done {
            return Some(t);
        }
        let outcome = self.lm.step();
        self.state.evaluations = self.spent.0 + self.lm.state().evaluations;
        self.state.iterations = self.spent.1 + self.lm.state().iterations;
        let t = outcome?;
        let met = self.lm.state().max_distance_m() <= self.options.tolerance_m;
        if met {
            (self.t, self.good) = (self.next, self.lm.state().params.clone());
            if self.t >= 1.0 {
                self.state.params = self.good.clone();
                self.state.distances_m = self.lm.state().distances_m.clone();
                self.done = Some(t);
                return self.done;
            }
            self.stride = (self.stride * 1.5).min(1.0 - self.t);
        } else {
            self.stride *= 0.5;
        }
        if self.stride < MIN_STRIDE || self.stage(self.t + self.stride).is_err() {
            // Report the last stage met, measured against the real targets.
            if let Ok(d) = self.problem.distances(&self.good) {
                self.state.params = self.good.clone();
                self.state.distances_m = d;
            }
            self.done = Some(Termination::Stalled);
        }
        self.done
    }

    fn state(&self) -> &SolveState {
        &self.state
    }
}

/// Pairs added one at a time: the first pair alone, then the first two warm from that,
/// and so on, each stage by Levenberg–Marquardt. A field that meets a few pairs is a start
/// from which the next pair is a small step more often than a start from nowhere is.
struct Incremental {
    problem: Problem,
    options: SolveOptions,
    /// Pairs in the stage being solved.
    count: usize,
    lm: Lm,
    state: SolveState,
    spent: (usize, usize),
    done: Option<Termination>,
}

impl Incremental {
    fn new(problem: Problem, start: &[f64], options: &SolveOptions) -> Result<Incremental, SolveError> {
        let distances_m = problem.distances(start)?;
        Ok(Incremental {
            lm: Lm::new(problem.with_pairs(&[0]), start, options)?,
            problem,
            options: *options,
            count: 1,
            state: SolveState::initial(start.to_vec(), distances_m),
            spent: (0, 0),
            done: None,
        })
    }
}

impl Solver for Incremental {
    fn step(&mut self) -> Option<Termination> {
        if let Some(t) = self.done {
            return Some(t);
        }
        let outcome = self.lm.step();
        self.state.evaluations = self.spent.0 + self.lm.state().evaluations;
        self.state.iterations = self.spent.1 + self.lm.state().iterations;
        let t = outcome?;
        let params = self.lm.state().params.clone();
        if self.count == self.problem.pairs.len() {
            self.state.params = params;
            self.state.distances_m = self.lm.state().distances_m.clone();
            self.done = Some(t);
            return self.done;
        }
        let met = self.lm.state().max_distance_m() <= self.options.tolerance_m;
        self.spent = (self.state.evaluations, self.state.iterations);
        self.count += 1;
        let which: Vec<usize> = (0..self.count).collect();
        match Lm::new(self.problem.with_pairs(&which), &params, &self.options) {
            Ok(lm) if met => self.lm = lm,
            _ => {
                if let Ok(d) = self.problem.distances(&params) {
                    self.state.params = params;
                    self.state.distances_m = d;
                }
                self.done = Some(Termination::Stalled);
            }
        }
        self.done
    }

    fn state(&self) -> &SolveState {
        &self.state
    }
}
