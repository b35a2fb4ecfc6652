//! The global strategy over the local Levenberg–Marquardt solver: multi-start from a
//! deterministic, screened low-discrepancy set.
//!
//! 1. The first run starts where the caller says (the scene's parameters, or the current
//!    solution while a marker is dragged) and runs alone, on the scene's integrator: most
//!    re-solves end there in a few iterations.
//! 2. If it stops short of the targets, [`SCREEN`] Sobol points per remaining start are
//!    drawn from the start box ([`Problem::start_point`]: the free variables' bounds in
//!    the solver's coordinates — logarithmic widths, layer amplitudes spread over their
//!    decades, layer heights where the paths are), each is scored by one value-only trace
//!    of every pair (in parallel; a point already worse than the [`KEEP`]-th best after
//!    some of its pairs is not traced further), and the best-scored become the starts. After
//!    [`WIDEN_AFTER`] of them have failed, [`WIDEN`] more points per remaining start join
//!    the screened pool, once.
//! 3. Those runs use a looser integrator ([`SEARCH_TOLERANCE`]); the best-scored runs alone,
//!    then the others advance [`BATCH`] at a time, one iteration each per [`Solver::step`],
//!    in parallel (rayon). A run that stops with every pair within `tolerance_m` is
//!    polished on the scene's integrator; if that still meets every pair, it wins — the
//!    fewest iterations, then the lowest start index — and the rest are dropped. A run that
//!    stalls is replaced by the next start.
//! 4. When the starts are used up, BOBYQA runs from the best field found: derivative-free
//!    and bound-aware, it finishes some of the fields where every Levenberg–Marquardt run
//!    stalled.
//!
//! Runs advance in lockstep and each is deterministic, so the same scene gives the same
//! answer on any number of cores. The search ends when [`SolveOptions::starts`] have been
//! tried or [`SolveOptions::time_limit_ms`] has passed, with the best field found.
//!
//! Chosen by measurement on the solvability suite (`examples/solve-suite.rs`), not on the
//! examples. Also tried there and left out because they did not pay: continuation (targets
//! moved from each path's closest point to the source in stages, warm-started: it won 12
//! of 200 scenes, yet without it the screened starts met the same 199 of 200, in 30 %
//! less time overall) and adding pairs one at a time (it won none of the 200). Screening,
//! looser search tracing, layer heights drawn where the paths are, the closing BOBYQA and the
//! widened pool each raised the share met or cut the time; figures in README.md.
//!
//! # References
//! - I. M. Sobol', "On the distribution of points in a cube and the approximate evaluation
//!   of integrals", USSR Comput. Math. Math. Phys. 7(4), 1967; direction numbers of Joe & Kuo
//!   2008 (the `sobol` crate).

use super::{
    Bobyqa, Lm, Problem, SolveError, SolveOptions, SolveState, Solver, Termination, better,
};
use crate::path::Integrator;
use rayon::prelude::*;
use sobol::Sobol;
use sobol::params::JoeKuoD6;
use std::time::Instant;

/// Runs advanced side by side once the first has failed. Fixed (not the core count), so the
/// answer does not depend on the machine.
pub const BATCH: usize = 4;

/// Sobol points screened per generated start.
const SCREEN: usize = 4;

/// Screened points scored together, against the [`KEEP`]-th best score of those before.
const SCREEN_CHUNK: usize = 32;
/// Screened points scored in full; a point whose partial score (its pairs' squared distances
/// summed in turn) already passes the `KEEP`-th best stops there, and queues behind them.
const KEEP: usize = 16;

/// Generated starts that may fail before the screening widens, once, by [`WIDEN`] further
/// points per remaining start: a scene whose best-screened starts all fail is a hard one,
/// whose solution's valley a larger pool finds more often; an easy one never pays for it.
const WIDEN_AFTER: usize = 16;
/// Further Sobol points per remaining start once the screening widens.
const WIDEN: usize = 12;

/// Most Sobol points screened at once; a queue used up is refilled from the next ones, so a
/// scene asking for very many starts screens them in steps, not in one long step.
const MAX_SCREEN: usize = 1024;

/// Iterations allowed to a run from a generated start (the caller's start gets
/// [`SolveOptions::max_iterations`]). A run that has not met its targets by then is
/// more likely in the wrong valley than slow.
const START_ITERATIONS: usize = 200;

/// The Dormand–Prince tolerance of the search runs: 26 µm over a 10 km path in half the time
/// of the default `1e-8` (README's path benchmark). A search run that meets its targets at
/// this accuracy is then polished with the scene's own integrator.
const SEARCH_TOLERANCE: f64 = 1e-6;

/// Iterations of the polish on the scene's integrator: the search run has met its targets
/// already, so this only tightens them (a Levenberg–Marquardt state never gets worse).
const POLISH_ITERATIONS: usize = 10;

/// Most integrator steps of a search run's path. Runs advance in lockstep, so one start
/// whose field is extreme (a centimetre-thin, strong layer the integrator crawls through)
/// would hold back the whole batch; its paths end short instead, and it loses.
const SEARCH_MAX_STEPS: usize = 2000;

/// Multi-start Levenberg–Marquardt.
pub struct Global {
    problem: Problem,
    options: SolveOptions,
    /// The problem and options the search runs (all but the caller's start) use.
    search: Problem,
    search_options: SolveOptions,
    /// The caller's start: the values of the parameters that are not free in every start.
    start: Vec<f64>,
    sobol: Sobol<f64>,
    /// Screened generated starts with their scores and Sobol indices, the best last
    /// ([`Global::next_start`]).
    queue: Vec<(f64, usize, Vec<f64>)>,
    /// Sobol points drawn so far, and whether the screening has widened.
    drawn: usize,
    widened: bool,
    /// Live runs with their start index.
    runs: Vec<(usize, Box<dyn Solver>)>,
    tried: usize,
    best: SolveState,
    /// Evaluations and iterations spent by finished runs.
    spent: (usize, usize),
    state: SolveState,
    deadline: Option<Instant>,
    /// Whether the closing BOBYQA run has started.
    bobyqa_started: bool,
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
        if let Integrator::DormandPrince {
            tolerance,
            max_steps,
            ..
        } = &mut coarse.settings.integrator
        {
            *tolerance = tolerance.max(SEARCH_TOLERANCE);
            *max_steps = (*max_steps).min(SEARCH_MAX_STEPS);
        }
        let search_options = SolveOptions {
            converge_m: options.converge_m.max(0.1 * options.tolerance_m),
            max_iterations: START_ITERATIONS.min(options.max_iterations),
            ..*options
        };
        let best = first.state().clone();
        let dims = problem.dimension().max(1);
        Ok(Global {
            sobol: Sobol::<f64>::new(dims, &JoeKuoD6::minimal()),
            start: start.to_vec(),
            queue: Vec::new(),
            drawn: 0,
            widened: false,
            runs: vec![(0, Box::new(first))],
            tried: 1,
            state: SolveState {
                starts: 1,
                ..best.clone()
            },
            best,
            spent: (0, 0),
            deadline: options.deadline(),
            bobyqa_started: false,
            done: problem.nothing_to_solve(),
            last: Termination::Stalled,
            problem,
            options: *options,
            search: coarse,
            search_options,
        })
    }

    /// The next generated start. With the queue empty, [`SCREEN`] times as many Sobol points
    /// as starts remain (at most [`MAX_SCREEN`]) are screened; after [`WIDEN_AFTER`]
    /// generated starts, [`WIDEN`] times as many more join them, once. The best-scored
    /// start left is next.
    fn next_start(&mut self) -> Option<Vec<f64>> {
        let remaining = self.options.starts.saturating_sub(self.tried);
        if self.queue.is_empty() {
            self.screen((SCREEN * remaining).min(MAX_SCREEN));
        } else if !self.widened && self.tried > WIDEN_AFTER {
            self.widened = true;
            self.screen((WIDEN * remaining).min(MAX_SCREEN));
        }
        self.queue.pop().map(|(_, _, p)| p)
    }

    /// Draws `count` more Sobol points, mapped into the start box over the caller's start for
    /// the parameters that are not free, scores each by one value-only trace of every pair
    /// (in parallel) and queues them with those already queued, best last: a start whose
    /// light paths already pass near their sources is more often in the solution's valley.
    fn screen(&mut self, count: usize) {
        let base = &self.start;
        let first = self.drawn;
        let candidates: Vec<Vec<f64>> = (&mut self.sobol)
            .take(count)
            .map(|t| {
                self.problem
                    .from_internal(&self.problem.start_point(&t), base)
            })
            .collect();
        self.drawn += candidates.len();
        let search = &self.search;
        for (c, chunk) in candidates.chunks(SCREEN_CHUNK).enumerate() {
            // The score to beat: the KEEP-th best so far. Fixed per chunk, so the scores, and
            // the order of the starts, do not depend on the number of cores.
            let mut scores: Vec<f64> = self.queue.iter().map(|q| q.0).collect();
            let cap = if scores.len() < KEEP {
                f64::INFINITY
            } else {
                *scores.select_nth_unstable_by(KEEP - 1, f64::total_cmp).1
            };
            let scored: Vec<(f64, usize, Vec<f64>)> = chunk
                .par_iter()
                .enumerate()
                .filter_map(|(k, p)| {
                    search.check_start(p).ok()?;
                    let score = search.cost_within(p, cap).ok()?;
                    Some((score, first + c * SCREEN_CHUNK + k, p.clone()))
                })
                .collect();
            self.queue.extend(scored);
        }
        self.queue
            .sort_by(|a, b| b.0.total_cmp(&a.0).then(b.1.cmp(&a.1)));
    }

    /// Tops the batch up with runs from new starts (those the field rejects are skipped).
    fn refill(&mut self) {
        let mut rejected = 0;
        // The best-screened start runs alone first: it is the one that wins most often.
        let batch = if self.tried == 1 { 1 } else { BATCH };
        while self.runs.len() < batch && self.tried < self.options.starts && rejected < 64 {
            let Some(p) = self.next_start() else { return };
            match Lm::new(self.search.clone(), &p, &self.search_options) {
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
        if self.deadline.is_some_and(|d| Instant::now() >= d) {
            return self.finish(Termination::TimeLimit);
        }
        // The caller's start runs alone; generated ones only after it has failed.
        if self.runs.is_empty() {
            self.refill();
        }
        if self.runs.is_empty() && !self.bobyqa_started {
            // Last, BOBYQA from the best field found: derivative-free and bound-aware, it
            // gets on where every Levenberg–Marquardt run stalled against the bounds.
            self.bobyqa_started = true;
            if let Ok(b) = Bobyqa::new(self.problem.clone(), &self.best.params, &self.options) {
                self.runs.push((self.tried, Box::new(b)));
            }
        }
        if self.runs.is_empty() {
            return self.finish(self.last);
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
            let polish = SolveOptions {
                max_iterations: POLISH_ITERATIONS,
                ..self.options
            };
            if let Ok(polished) =
                super::solve_with(Lm::new(self.problem.clone(), &run.state().params, &polish))
                && polished.state.max_distance_m() <= tolerance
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
