//! The global strategy over the local Levenberg–Marquardt solver: multi-start from a
//! deterministic, screened low-discrepancy set.
//!
//! 1. The first run starts where the caller says (the scene's parameters, or the current
//!    solution while a marker is dragged) and runs alone: most re-solves end there in a few
//!    iterations.
//! 2. If it stops short of the targets, [`FIRST_POOL`] Sobol points are drawn from the
//!    start box ([`Problem::start_point`]: the free variables' bounds in the solver's
//!    coordinates — logarithmic widths, layer amplitudes spread over their decades, layer
//!    heights where the paths are), each is scored by one value-only trace of every pair
//!    (in parallel; a point already worse than the [`KEEP`]-th best after some of its pairs
//!    is not traced further), and the best-scored become the starts. After [`WIDEN_AFTER`]
//!    of them have failed, the screened pool grows [`GROW`]-fold; after `GROW` times as
//!    many, again, and so on ([`Global::next_start`]).
//! 3. Every run, the first too, uses a looser integrator ([`SEARCH_TOLERANCE`]); the
//!    best-scored runs alone, then the others [`BATCH`] at a time, each batch in one
//!    [`Solver::step`]: its runs in parallel (rayon), each on its own to its end, so that
//!    a thread hand-over is paid once per run, not once per iteration; when every run of a
//!    batch has ended, the next batch starts. Levenberg–Marquardt checks its progress every few iterations
//!    and, stalled short of the pairs, drops its least-change rows at once or ends ([`Lm`]):
//!    most starts are in the wrong valley, and the next start is cheaper than a plateau. A
//!    run is polished on the scene's integrator (Newton's projection from its own field,
//!    then Levenberg–Marquardt where that does not reach `converge_m`) as soon as every pair
//!    is within `tolerance_m`; if the polish still meets every pair, it wins — the fewest
//!    iterations, then the lowest start index — and the rest of its batch stop as soon as
//!    they could no longer win, their work counted only as far as the winner's iteration.
//! 4. A run that stops short of the targets but within [`RESCUE`] tolerances of them is
//!    handed to Newton's projection onto the fields that meet the pairs
//!    ([`super::nearest`], from its own field): Levenberg–Marquardt crawls along the
//!    logistic model's sloppy valleys where the projection converges quadratically; if it
//!    meets every pair, the search ends there.
//! 5. A run that stops short of the targets leaves its pair distances as a trap: a run of
//!    a later batch whose every pair misses by the same amount ([`TRAP_BAND`]) for
//!    [`TRAPPED_STEPS`] iterations is in the same local minimum, and stops there.
//! 6. When the starts are used up, BOBYQA runs from the best field found: derivative-free
//!    and bound-aware, it finishes some of the fields where every Levenberg–Marquardt run
//!    stalled.
//!
//! Each run is deterministic and reads only what its batch began with, and the winner is
//! chosen by its iterations and index, not by which thread finished first, so the same
//! scene gives the same answer on any number of cores. The search ends when [`SolveOptions::starts`] have been
//! tried, with the best field found: a budget of work, so the answer does not depend on the
//! machine's speed or load either. [`SolveOptions::time_limit_ms`] is only a safety net,
//! checked before every step of every run and every chunk of the screening, so that when it
//! fires the solve ends within a step of it.
//!
//! Chosen by measurement on the solvability suite (`examples/solve-suite.rs`), not on the
//! examples. Also tried there and left out because they did not pay: continuation (targets
//! moved from each path's closest point to the source in stages, warm-started: it won 12
//! of 200 scenes, yet without it the screened starts met the same 199 of 200, in 30 %
//! less time overall) and adding pairs one at a time (it won none of the 200). Screening,
//! looser search tracing, layer heights drawn where the paths are, the closing BOBYQA and the
//! widened pool each raised the share met or cut the time; figures in docs/solver.md. So did,
//! later, the early polish, the traps and Levenberg–Marquardt's crawl stop (its
//! `CRAWL_SLACK`): 20 % fewer evaluations over seeds 0–499; and the staged pool with 256
//! starts in place of 64 (2 000 of 2 000 scenes met on four sets, against 1 992). Tried then and left out:
//! screening on a looser integrator (10⁻⁵ to 10⁻³: the screening took 0–10 % less time,
//! and the scores, less exact, picked starts that needed 11–22 % more evaluations), fewer
//! screened points (medians down, evaluations up 15–20 %), refilling a batch as each run
//! stops, and advancing each run several iterations per parallel step (both within noise);
//! a first pool of 64 or 128 points, widened to 256 after the first failed start (medians
//! −15 to −35 %, summed time −4 to −14 %, but p95 up to 12 % higher on two of three sets).
//! The first run on the scene's own integrator, as it was once, took 7–25 % more time at
//! the median and up to 24 % more at the p95 (fastest of three per scene, three sets side
//! by side). Also left out: search runs on a looser integrator still (3·10⁻⁶, 10⁻⁵: within
//! noise), the rescue within 30, 100 or 300 tolerances (more evaluations on every set), and
//! the pairs traced in parallel within a run (p95 up 50–90 %: a path is too short for the
//! thread pool's hand-over).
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
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

/// Runs advanced side by side once the first has failed. Fixed (not the core count), so the
/// answer does not depend on the machine.
pub const BATCH: usize = 4;

/// Sobol points screened before the first generated start.
const FIRST_POOL: usize = 256;
/// Most Sobol points screened per start the search may try.
const SCREEN_PER_START: usize = 16;

/// Screened points scored together, against the [`KEEP`]-th best score of those before.
const SCREEN_CHUNK: usize = 32;
/// Screened points scored in full; a point whose partial score (its pairs' squared distances
/// summed in turn) already passes the `KEEP`-th best stops there, and queues behind them.
const KEEP: usize = 16;

/// Generated starts that may fail before the screened pool widens [`GROW`]-fold; it widens
/// again after `GROW` times as many, and so on: a scene whose best-screened starts all fail
/// is a hard one, whose solution's valley a larger pool finds more often; an easy one never
/// pays for it.
const WIDEN_AFTER: usize = 16;
const GROW: usize = 4;

/// Most Sobol points screened at once; a queue used up is refilled from the next ones, so a
/// scene asking for very many starts screens them in steps, not in one long step.
const MAX_SCREEN: usize = 1024;

/// Iterations allowed to a run from a generated start (the caller's start gets
/// [`SolveOptions::max_iterations`]). A run that has not met its targets by then is
/// more likely in the wrong valley than slow.
const START_ITERATIONS: usize = 200;

/// The Dormand–Prince tolerance of the search runs: 26 µm over a 10 km path in half the time
/// of the default `1e-8` (the path benchmark in docs/performance.md). A search run that meets its targets at
/// this accuracy is then polished with the scene's own integrator.
const SEARCH_TOLERANCE: f64 = 1e-6;

/// Iterations of the polish on the scene's integrator: the search run has met its targets
/// already, so this only tightens them (a Levenberg–Marquardt state never gets worse).
const POLISH_ITERATIONS: usize = 10;

/// Most integrator steps of a search run's path. A batch ends when its last run does, so
/// one start whose field is extreme (a centimetre-thin, strong layer the integrator crawls
/// through) would hold back the whole batch; its paths end short instead, and it loses.
const SEARCH_MAX_STEPS: usize = 2000;

/// How many tolerances a stopped run may miss by and still be handed to Newton's
/// projection ([`super::nearest`]): chosen on three suite sets (seeds 0, 7000, 12000, 300
/// scenes each), where 1000 cut the p95 solve time by 10–30 % and 100 or 10 less.
const RESCUE: f64 = 1000.0;

/// Relative band, per pair, within which a run's distances match a trap's: two runs whose
/// every pair misses by the same amount (to a few per cent) are in the same local minimum.
const TRAP_BAND: f64 = 0.05;
/// Steps in a row a run must match a trap before it is stopped: one on its way through the
/// band to the solution moves out of it at the next step.
const TRAPPED_STEPS: usize = 2;

/// Whether pair distances `d` match the trap `f` (see [`TRAP_BAND`]); distances within the
/// tolerance match nothing.
fn in_trap(d: &[f64], f: &[f64], tolerance: f64) -> bool {
    d.len() == f.len()
        && d.iter().any(|&x| x > tolerance)
        && d.iter()
            .zip(f)
            .all(|(x, y)| (x - y).abs() <= TRAP_BAND * y.max(tolerance))
}

/// One local run of the search.
struct Run {
    solver: Box<dyn Solver>,
    /// Whether it has been polished while it went on.
    polished: bool,
    /// Steps in a row it has matched a trap.
    trapped: usize,
}

impl Run {
    fn new(solver: Box<dyn Solver>) -> Run {
        Run {
            solver,
            polished: false,
            trapped: 0,
        }
    }
}

/// Newton's projection of `params` onto the fields that meet the pairs, from and toward
/// itself ([`super::nearest`]), its evaluations and iterations added to `spent`: a rescued
/// or polished run's field, its work counted with the search's.
fn projection(
    problem: &Problem,
    params: &[f64],
    options: &SolveOptions,
    spent: &mut (usize, usize),
) -> Option<SolveState> {
    let p = super::nearest(problem, params, params, options)?;
    spent.0 += p.evaluations;
    spent.1 += p.iterations;
    Some(SolveState {
        evaluations: 0,
        iterations: 0,
        ..p
    })
}

/// `problem` traced with a Dormand–Prince tolerance of at least `tolerance` and at most
/// [`SEARCH_MAX_STEPS`] steps a path.
fn loosened(problem: &Problem, tolerance: f64) -> Problem {
    let mut coarse = problem.clone();
    if let Integrator::DormandPrince {
        tolerance: t,
        max_steps,
        ..
    } = &mut coarse.settings.integrator
    {
        *t = t.max(tolerance);
        *max_steps = (*max_steps).min(SEARCH_MAX_STEPS);
    }
    coarse
}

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
    /// Sobol points drawn so far.
    drawn: usize,
    runs: Vec<Run>,
    /// The pair distances where runs stopped short of the targets: local minima, which
    /// other starts often reach too.
    traps: Vec<Vec<f64>>,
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
        let coarse = loosened(&problem, SEARCH_TOLERANCE);
        let search_options = SolveOptions {
            converge_m: options.converge_m.max(0.1 * options.tolerance_m),
            max_iterations: START_ITERATIONS.min(options.max_iterations),
            ..*options
        };
        let first = Lm::new(coarse.clone(), start, &search_options)?;
        // The best so far is judged on the scene's own integrator (see `step`).
        let best = SolveState {
            distances_m: problem.distances(&first.state().params)?,
            ..first.state().clone()
        };
        let dims = problem.dimension().max(1);
        Ok(Global {
            sobol: Sobol::<f64>::new(dims, &JoeKuoD6::minimal()),
            start: start.to_vec(),
            queue: Vec::new(),
            drawn: 0,
            runs: vec![Run::new(Box::new(first))],
            tried: 1,
            state: SolveState {
                starts: 1,
                ..best.clone()
            },
            best,
            spent: (0, 0),
            deadline: options.deadline(),
            traps: Vec::new(),
            bobyqa_started: false,
            done: problem.nothing_to_solve(),
            last: Termination::Stalled,
            problem,
            options: *options,
            search: coarse,
            search_options,
        })
    }

    /// The next generated start: the best-scored left in the pool, which holds
    /// [`FIRST_POOL`] screened points at first, [`GROW`] times as many once [`WIDEN_AFTER`]
    /// generated starts have failed, `GROW` times as many again after `GROW` times as many
    /// failures, and so on, up to [`SCREEN_PER_START`] per start the search may try. A
    /// widening screens at most [`MAX_SCREEN`] points per call; a pool used up (its points
    /// rejected by the field) takes `FIRST_POOL` more.
    fn next_start(&mut self) -> Option<Vec<f64>> {
        let (mut pool, mut after) = (FIRST_POOL, WIDEN_AFTER);
        while self.tried > after {
            pool *= GROW;
            after *= GROW;
        }
        let cap = SCREEN_PER_START * self.options.starts.saturating_sub(1);
        let mut count = pool.min(cap).saturating_sub(self.drawn);
        if self.queue.is_empty() {
            count = count.max(FIRST_POOL);
        }
        if count > 0 {
            self.screen(count.min(MAX_SCREEN));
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
            if self.deadline.is_some_and(|d| Instant::now() >= d) {
                break;
            }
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
                    self.runs.push(Run::new(Box::new(lm)));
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
}

/// What a batch's runs read while they run on their own: the problems, the options and
/// the traps known when the batch began.
struct Shared<'a> {
    problem: &'a Problem,
    options: &'a SolveOptions,
    traps: &'a [Vec<f64>],
    /// Whether the runs are BOBYQA's, on the scene's own integrator and not trapped.
    closing: bool,
    deadline: Option<Instant>,
    /// The least `(steps, index)` of a run that has won so far, packed by [`key`].
    bound: &'a AtomicU64,
}

/// A run's `(steps, index)` as one number ordered like the pair: the fewest steps, then the
/// lowest start index, wins.
fn key(steps: usize, index: usize) -> u64 {
    ((steps as u64) << 16) | index as u64
}

/// How a run of a batch ended.
struct RunEnd {
    /// Steps it took.
    steps: usize,
    /// Its evaluations and iterations, its polishes and rescues included, after each step.
    work: Vec<(usize, usize)>,
    /// The field that met every pair, and how, where it won.
    won: Option<(SolveState, Termination)>,
    /// Why it stopped short, where it did on its own (not where another run had won first).
    stopped: Option<Termination>,
    /// Its best state, judged on the scene's own integrator, where it betters the best the
    /// batch began with.
    best: Option<SolveState>,
    /// Its pair distances where it ended short of the targets on its own: a trap.
    trap: Option<Vec<f64>>,
}

impl RunEnd {
    /// Its work up to step `steps` (all of it, if it ended before): what it would have
    /// done had every run of the batch advanced in lockstep and stopped at a winner's step.
    fn work_until(&self, steps: usize) -> (usize, usize) {
        match steps.min(self.steps) {
            0 => (0, 0),
            k => self.work[k - 1],
        }
    }
}

impl Shared<'_> {
    /// Advances run `index` of the batch until it wins, stops, can no longer win (another
    /// run won in fewer steps), or the time is up; `best` is the best the batch began with. Each run
    /// is deterministic and reads only what the batch began with, so the batch's outcome
    /// does not depend on how its runs are spread over threads.
    fn run_to_end(&self, mut run: Run, index: usize, best: &SolveState) -> RunEnd {
        let mut end = RunEnd {
            steps: 0,
            work: Vec::new(),
            won: None,
            stopped: None,
            best: None,
            trap: None,
        };
        let mut spent = (0, 0);
        // The run's best state on its own integrator; judged on the scene's once it ends.
        let mut own = run.solver.state().clone();
        loop {
            // Past a winner's step it cannot win; up to it, it goes on (even where it could
            // only tie, with a higher index), so that its work counted to that step is the
            // same however the batch's runs were spread over threads.
            if self.bound.load(Ordering::Relaxed) < key(end.steps + 1, 0) {
                break;
            }
            if self.deadline.is_some_and(|d| Instant::now() >= d) {
                end.stopped = Some(Termination::TimeLimit);
                break;
            }
            let outcome = self.advance(&mut run, &mut spent);
            end.steps += 1;
            let state = run.solver.state();
            end.work
                .push((state.evaluations + spent.0, state.iterations + spent.1));
            if better(state, &own) {
                own.clone_from(state);
            }
            match outcome {
                Advance::Going => {}
                Advance::Won(state, how) => {
                    self.bound
                        .fetch_min(key(end.steps, index), Ordering::Relaxed);
                    end.won = Some((state, how));
                    break;
                }
                Advance::Stopped(t) => {
                    let short =
                        t != Termination::TimeLimit && !state.meets(self.options.tolerance_m);
                    end.trap = short.then(|| state.distances_m.clone());
                    end.stopped = Some(t);
                    break;
                }
            }
        }
        end.best = self.bettering(own, best);
        end
    }

    /// `state` judged on the scene's own integrator (a search run's distances come from
    /// its looser one), where it is better than `best` there: so that the best field never
    /// gets worse there.
    fn bettering(&self, state: SolveState, best: &SolveState) -> Option<SolveState> {
        if !better(&state, best) {
            return None;
        }
        let exact = match self.closing {
            true => state,
            false => SolveState {
                distances_m: self.problem.distances(&state.params).ok()?,
                ..state
            },
        };
        better(&exact, best).then_some(exact)
    }

    /// One step of `run`, with the rescue or polish it calls for; their work is added to
    /// `spent`.
    fn advance(&self, run: &mut Run, spent: &mut (usize, usize)) -> Advance {
        let t = run.solver.step();
        let tolerance = self.options.tolerance_m;
        let state = run.solver.state();
        if !state.meets(tolerance) {
            if let Some(t) = t {
                // A run stopped near the targets, crawling along a sloppy valley: Newton's
                // projection (which converges quadratically there) may finish it.
                let near = state.max_distance_m() <= RESCUE * tolerance;
                if near
                    && let Some(rescued) =
                        projection(self.problem, &state.params, self.options, spent)
                    && rescued.meets(tolerance)
                {
                    return Advance::Won(rescued, Termination::Converged);
                }
                return Advance::Stopped(t);
            }
            // A live run that has sat in a known trap for two steps running stops there too
            // (BOBYQA starts in the best trap found, to get out of it).
            let d = &state.distances_m;
            run.trapped = if !self.closing && self.traps.iter().any(|f| in_trap(d, f, tolerance)) {
                run.trapped + 1
            } else {
                0
            };
            return match run.trapped >= TRAPPED_STEPS {
                true => Advance::Stopped(Termination::Stalled),
                false => Advance::Going,
            };
        }
        // A search run has met its targets: polish it with the scene's own integrator at
        // once, not after it has crept on to its own stop (the looser search integrator
        // often holds it a little short of `converge_m` for a whole progress window).
        // Once per run while it goes on; again where it stops. First by Newton's
        // projection from its own field, which converges quadratically where
        // Levenberg–Marquardt crawls the last decades along a sloppy valley; where that
        // does not reach `converge_m`, by Levenberg–Marquardt from where it got to.
        let going = || t.map_or(Advance::Going, Advance::Stopped);
        if t.is_none() {
            if run.polished {
                return Advance::Going;
            }
            run.polished = true;
        }
        let mut from = state.params.clone();
        if let Some(projected) = projection(self.problem, &from, self.options, spent) {
            if projected.meets(self.options.converge_m) {
                return Advance::Won(projected, Termination::Converged);
            }
            from = projected.params;
        }
        let polish = SolveOptions {
            max_iterations: POLISH_ITERATIONS.min(self.options.max_iterations),
            ..*self.options
        };
        let Ok(polished) = super::solve_with(Lm::new(self.problem.clone(), &from, &polish)) else {
            return going();
        };
        spent.0 += polished.state.evaluations;
        spent.1 += polished.state.iterations;
        if polished.state.meets(tolerance) {
            // Its cap is the polish's, not the solve's `max_iterations`: say so.
            let t = match polished.termination {
                Termination::MaxIterations => Termination::Polished,
                t => t,
            };
            return Advance::Won(polished.state, t);
        }
        going()
    }
}

/// What one step of a run came to.
enum Advance {
    Going,
    /// Every pair met on the scene's own integrator, by this field.
    Won(SolveState, Termination),
    /// Stopped short of the pairs (or, met only on the search's integrator, unpolished).
    Stopped(Termination),
}

impl Solver for Global {
    /// Runs the current batch — the caller's start, then the best-screened start, then
    /// [`BATCH`] starts at a time, then BOBYQA — each run on its own to its end, the runs
    /// of a batch in parallel (rayon): whole runs, not single iterations, so that a thread
    /// hand-over is paid once per run. A run that wins ends the others once they could no
    /// longer win in fewer steps, and each run's work is counted as far as it would have
    /// gone had the batch advanced in lockstep to the winner's step.
    fn step(&mut self) -> Option<Termination> {
        // The caller's start runs alone, here. Later steps screen and run batches in
        // parallel: inside the thread pool, where that work is split among its threads by
        // work stealing, not handed in from outside it (a wake-up and a wait) each time.
        match self.tried == 1 && !self.runs.is_empty() {
            true => self.next_batch(),
            false => rayon::scope(|_| self.next_batch()),
        }
    }

    fn state(&self) -> &SolveState {
        &self.state
    }
}

impl Global {
    /// The step of [`Solver::step`].
    fn next_batch(&mut self) -> Option<Termination> {
        if let Some(t) = self.done {
            return Some(t);
        }
        if self.deadline.is_some_and(|d| Instant::now() >= d) {
            return self.finish(Termination::TimeLimit);
        }
        if self.runs.is_empty() {
            self.refill();
        }
        if self.runs.is_empty() && !self.bobyqa_started {
            // Last, BOBYQA from the best field found: derivative-free and bound-aware, it
            // gets on where every Levenberg–Marquardt run stalled against the bounds.
            self.bobyqa_started = true;
            if let Ok(b) = Bobyqa::new(self.problem.clone(), &self.best.params, &self.options) {
                self.runs.push(Run::new(Box::new(b)));
            }
        }
        if self.runs.is_empty() {
            return self.finish(self.last);
        }
        let bound = AtomicU64::new(u64::MAX);
        let shared = Shared {
            problem: &self.problem,
            options: &self.options,
            traps: &self.traps,
            closing: self.bobyqa_started,
            deadline: self.deadline,
            bound: &bound,
        };
        let best = &self.best;
        let mut runs = std::mem::take(&mut self.runs);
        let ends: Vec<RunEnd> = match runs.len() {
            1 => vec![shared.run_to_end(runs.remove(0), 0, best)],
            _ => (runs.into_par_iter().enumerate())
                .map(|(k, run)| shared.run_to_end(run, k, best))
                .collect(),
        };
        let won = bound.into_inner();
        let winner_steps = match won {
            u64::MAX => usize::MAX,
            k => (k >> 16) as usize,
        };
        for end in &ends {
            let (e, i) = end.work_until(winner_steps);
            self.spent.0 += e;
            self.spent.1 += i;
            if let Some(b) = end.best.as_ref().filter(|b| better(b, &self.best)) {
                self.best = b.clone();
            }
        }
        let winner = (ends.iter().enumerate())
            .filter(|&(k, e)| e.won.is_some() && key(e.steps, k) == won)
            .find_map(|(_, e)| e.won.clone());
        let result = match winner {
            Some((state, how)) => {
                self.best = state;
                Some(how)
            }
            None => {
                self.traps
                    .extend(ends.iter().filter_map(|e| e.trap.clone()));
                let stops = || ends.iter().filter_map(|e| e.stopped);
                if let Some(t) = stops().next() {
                    self.last = t;
                }
                [Termination::NothingToSolve, Termination::TimeLimit]
                    .into_iter()
                    .find(|t| stops().any(|s| s == *t))
            }
        };
        self.state = SolveState {
            evaluations: self.spent.0,
            iterations: self.spent.1,
            starts: self.tried,
            ..self.best.clone()
        };
        match result {
            Some(t) => self.finish(t),
            None => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::in_trap;

    #[test]
    fn a_trap_matches_runs_that_miss_every_pair_by_the_same_amount() {
        let trap = [2.6e-3, 0.4e-3, 12.0e-3];
        // Every pair within 5 % of the trap's miss (or of the tolerance, for one met).
        assert!(in_trap(&[2.65e-3, 0.42e-3, 11.5e-3], &trap, 1e-3));
        // One pair 8 % off: another minimum, or a run passing through on its way.
        assert!(!in_trap(&[2.6e-3, 0.4e-3, 13.0e-3], &trap, 1e-3));
        // Every pair met is a solution, whatever the trap.
        assert!(!in_trap(&[0.9e-3, 0.9e-3], &[0.9e-3, 0.9e-3], 1e-3));
        // Another scene's pair count matches nothing.
        assert!(!in_trap(&[2.6e-3, 0.4e-3], &trap, 1e-3));
    }
}
