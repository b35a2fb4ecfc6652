//! The editing session as plain state, free of any GUI: the scene, the point pairs being
//! placed, undo and redo, and the solve running in the background.
//!
//! Solving runs on its own thread over the core's stepwise solver, reporting progress
//! through a channel; every edit supersedes the running solve (its cancel flag is set and its
//! channel dropped) and starts a new one warm from the current parameters, so dragging a
//! point re-solves live. The field shown is never worse than the one it had: the viewport
//! and sliders follow the best field the search has found (the start is one), a solve that
//! ends unmet keeps the last met field where that misses the current pairs less, and each
//! edit's search stops within [`STEP_BUDGET_MS`], resuming only once the artist rests
//! ([`REST_MS`]).
//!
//! The pairs' light traces the viewport draws are cached here ([`Session::traces`]), so that
//! painting a frame traces nothing unless the pairs or the parameters changed.

use mirage_core::diagnostics::{Diagnosis, PairReport, diagnose_held_back, pair_reports};
use mirage_core::keys::Track;
use mirage_core::pairs::{PointPair, closest_point};
use mirage_core::physical::Reading;
use mirage_core::report::{self, Solved, solve_scene};
use mirage_core::scene::{Motion, NamedPair, Scene};
use mirage_core::solver::{SolveOptions, SolveState, Termination, settle, start};
use nalgebra::Vector3;
use std::collections::BTreeMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, channel};
use std::time::{Duration, Instant};

/// What a click in the viewport does.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Placing {
    /// The next click places a pair's destination.
    Destination,
    /// The next click places the source of the pending destination.
    Source,
}

/// The undoable part of the session.
#[derive(Clone, Debug, PartialEq)]
pub struct Snapshot {
    pub pairs: Vec<NamedPair>,
    pub params: Vec<f64>,
    /// The model the parameters are for (`model = "auto"` may have changed it since).
    pub model: String,
    /// A plate's horizon row and camera height, where the plate gives the camera.
    pub horizon: Option<(f64, f64)>,
    /// The shot's own pairs and keys ([`Shot`]).
    pub keyed_pairs: Vec<NamedPair>,
    pub motion: Motion,
}

/// The shot behind the view: the scene as the file has it, with its keys, and the frame
/// the view shows ([`Scene::at_frame`]). A pair without keys is the same in both; a keyed
/// pair moved in the view keeps its keys until [`Session::key_pair`] keys it there.
#[derive(Clone, Debug)]
pub struct Shot {
    pub frame: i64,
    pub keyed: Scene,
    /// The solved sequence ([`Session::solve_sequence`]), until an edit changes the shot.
    pub solved: Option<SolvedShot>,
}

/// A shot solved as a sequence: its fields by frame, how many frames miss their pairs, and
/// how evenly the field moves ([`mirage_core::sequence::unevenness`]).
#[derive(Clone, Debug, PartialEq)]
pub struct SolvedShot {
    pub fields: BTreeMap<i64, Vec<f64>>,
    pub unmet: usize,
    pub unevenness: Option<f64>,
}

impl Shot {
    /// The frames the timeline spans: the keys' (at least 48 frames from the first), or
    /// 1–48 for a shot without keys.
    pub fn range(&self) -> (i64, i64) {
        let (a, b) = self.keyed.keyed_frames().unwrap_or((1, 48));
        (a, b.max(a + 47))
    }

    /// Every frame some pair is keyed at, with whether pair `selected` is keyed there.
    pub fn key_ticks(&self, selected: Option<usize>) -> Vec<(i64, bool)> {
        let mut ticks: BTreeMap<i64, bool> = BTreeMap::new();
        for (i, t) in self.keyed.motion.pairs.iter().enumerate() {
            for (f, _) in &t.keys {
                *ticks.entry(*f).or_default() |= Some(i) == selected;
            }
        }
        ticks.into_iter().collect()
    }
}

/// A message from the solver thread.
enum Progress {
    Step(SolveState),
    Done(Box<Finished>),
    Failed(String),
}

/// A finished solve as the editor takes it.
struct Finished {
    params: Vec<f64>,
    termination: Termination,
    /// What is known about unmet pairs.
    diagnosis: Diagnosis,
    /// The limits that held it back (where the search without them did better).
    held: Vec<String>,
    /// Every pair met within the plausibility limits.
    met: bool,
    worst_m: f64,
    /// Under `model = "auto"`, the model the parameters are for ([`Solved::apply`]).
    solved: Option<Solved>,
}

impl Finished {
    /// A live search's end: its state, judged as the command line judges one
    /// ([`report::met`], with the field's physical reading).
    fn of_state(
        state: SolveState,
        termination: Termination,
        (diagnosis, held): (Diagnosis, Vec<String>),
        (scene, options): (&Scene, &SolveOptions),
    ) -> Finished {
        let plausible = scene.physical(&state.params, options).plausible;
        Finished {
            met: report::met(&diagnosis, plausible, options),
            worst_m: state.max_distance_m(),
            params: state.params,
            termination,
            diagnosis,
            held,
            solved: None,
        }
    }

    /// The command line's solve ([`solve_scene`]), its model choice included.
    fn of_solved(solved: Solved) -> Finished {
        let r = &solved.report;
        Finished {
            params: solved.params.clone(),
            termination: r.termination,
            diagnosis: r.diagnosis.clone(),
            held: r.physical.binding.clone(),
            met: r.converged,
            worst_m: r.max_residual_m,
            solved: Some(solved),
        }
    }
}

/// The budget of a search resumed while the artist rests (the scene's `[solver]
/// time_limit_ms` when that is smaller): a search that finds nothing in a second hands the
/// artist its best field rather than keep the toolbar busy; any edit starts a new one.
pub const EDITOR_TIME_LIMIT_MS: f64 = 1000.0;

/// The budget of the search each edit starts: short, so that a drag stays live whatever it
/// asks for. A search that has not met the pairs by then pauses until the artist rests.
pub const STEP_BUDGET_MS: f64 = 250.0;

/// How long the scene must be left alone before a paused search resumes, from its best
/// field, with [`EDITOR_TIME_LIMIT_MS`].
pub const REST_MS: u64 = 300;

/// The background solve.
struct Job {
    cancel: Arc<AtomicBool>,
    rx: Receiver<Progress>,
    /// The budget it was started with.
    budget_ms: f64,
}

/// Where the last solve stands.
#[derive(Clone, Debug, PartialEq)]
pub enum SolveStatus {
    Idle,
    Running {
        iterations: usize,
        /// Starts the global strategy has tried so far.
        starts: usize,
        max_residual_m: f64,
    },
    Finished {
        termination: Termination,
    },
    /// An edit's search ran out of its step budget short of the pairs; it resumes once the
    /// artist rests.
    Paused {
        max_residual_m: f64,
    },
    Failed(String),
}

/// A pair's light path from the camera up to its closest approach to the source (what the
/// viewport draws), or `None` where the path cannot be traced.
pub type PairTrace = Option<Vec<Vector3<f64>>>;

/// Every pair's trace, and the pairs and parameters it was traced with.
struct Traces {
    pairs: Vec<PointPair>,
    params: Vec<f64>,
    /// A plate's camera moves with its horizon.
    camera: [f64; 3],
    paths: Arc<[PairTrace]>,
}

impl Traces {
    fn of(scene: &Scene) -> Traces {
        Traces {
            pairs: scene.pairs.iter().map(|p| p.pair).collect(),
            params: scene.params.clone(),
            camera: scene.camera.position,
            paths: trace_pairs(scene).into(),
        }
    }

    /// Whether these are the traces of `scene`'s pairs, parameters and camera position. The
    /// field and trace settings stay the scene's for a session's whole life (opening a scene
    /// starts a new session), and only a plate's horizon moves the camera, so nothing else
    /// changes a trace.
    fn are_of(&self, scene: &Scene) -> bool {
        self.params == scene.params
            && self.camera == scene.camera.position
            && self.pairs.iter().eq(scene.pairs.iter().map(|p| &p.pair))
    }
}

/// Traces every pair of `scene` afresh.
fn trace_pairs(scene: &Scene) -> Vec<PairTrace> {
    let problem = scene.problem();
    scene
        .pairs
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let path = problem.trace_pair::<f64>(&scene.params, i).ok()?;
            let reach = closest_point(&path, &p.pair.source()).s_m;
            Some(
                path.samples
                    .iter()
                    .filter(|s| s.s_m <= reach)
                    .map(|s| s.x)
                    .collect(),
            )
        })
        .collect()
}

/// The whole editing session.
pub struct Session {
    pub scene: Scene,
    pub placing: Placing,
    /// A destination waiting for its source.
    pub pending: Option<[f64; 3]>,
    undo: Vec<Snapshot>,
    redo: Vec<Snapshot>,
    pub status: SolveStatus,
    /// Per-pair residuals of the current parameters.
    pub reports: Vec<PairReport>,
    /// What the last finished solve found out about unmet pairs.
    pub diagnosis: Option<Diagnosis>,
    /// What the current field means physically, with the limits that hold the last solve
    /// back.
    pub physical: Reading,
    pub dirty: bool,
    job: Option<Job>,
    /// When a paused search resumes.
    resume_at: Option<Instant>,
    /// The last field a finished solve met every pair with.
    last_met: Option<Vec<f64>>,
    /// The last traces handed out; `None` until the first are asked for.
    traces: Option<Traces>,
    /// The shot's keys and the frame shown.
    pub shot: Shot,
}

impl Session {
    pub fn new(scene: Scene) -> Session {
        let keyed = scene.clone();
        let frame = keyed.keyed_frames().map_or(1, |k| k.0);
        // A shot with keys is shown at its first key; one without is the scene itself.
        let scene = match keyed.keyed_frames() {
            Some(_) => keyed.at_frame(frame),
            None => scene,
        };
        let mut s = Session {
            shot: Shot {
                frame,
                keyed,
                solved: None,
            },
            placing: Placing::Destination,
            pending: None,
            undo: Vec::new(),
            redo: Vec::new(),
            status: SolveStatus::Idle,
            reports: Vec::new(),
            diagnosis: None,
            physical: scene_reading(&scene),
            dirty: false,
            job: None,
            resume_at: None,
            last_met: None,
            traces: None,
            scene,
        };
        s.rediagnose();
        s
    }

    fn snapshot(&self) -> Snapshot {
        Snapshot {
            pairs: self.scene.pairs.clone(),
            params: self.scene.params.clone(),
            model: self.scene.field.model.label(),
            horizon: self.horizon(),
            keyed_pairs: self.shot.keyed.pairs.clone(),
            motion: self.shot.keyed.motion.clone(),
        }
    }

    /// The plate's horizon row and camera height, where a plate gives the camera.
    pub fn horizon(&self) -> Option<(f64, f64)> {
        let h = self.scene.plate.as_ref()?.horizon?;
        Some((h.horizon_px, h.camera_height_m))
    }

    /// Moves a plate's horizon row and camera height (its sliders): the camera follows and
    /// the pairs placed in pixels are placed again; `begin` starts a drag (one undo step).
    pub fn set_horizon(&mut self, horizon_px: f64, camera_height_m: f64, begin: bool) {
        if self.horizon().is_none() {
            return;
        }
        if begin {
            self.checkpoint();
        }
        self.scene.set_horizon(horizon_px, camera_height_m);
        self.shot.keyed.set_horizon(horizon_px, camera_height_m);
        self.dirty = true;
        self.solve();
    }

    fn restore(&mut self, s: Snapshot) {
        if let Some((row, height)) = s.horizon {
            self.scene.set_horizon(row, height);
            self.shot.keyed.set_horizon(row, height);
        }
        self.scene.take_model(&s.model);
        self.shot.keyed.take_model(&s.model);
        self.scene.pairs = s.pairs;
        self.scene.params = s.params;
        self.shot.keyed.pairs = s.keyed_pairs;
        self.shot.keyed.motion = s.motion;
        self.shot.solved = None;
        self.dirty = true;
        self.cancel_solve();
        self.rediagnose();
    }

    /// Records the current state before an edit (which makes the solved sequence stale).
    fn checkpoint(&mut self) {
        self.undo.push(self.snapshot());
        self.redo.clear();
        self.dirty = true;
        self.shot.solved = None;
    }

    /// Pair `i` of the view made the shot's own where it has no keys.
    fn sync_pair(&mut self, i: usize) {
        let unkeyed = self
            .shot
            .keyed
            .motion
            .pairs
            .get(i)
            .is_none_or(|t| t.keys.is_empty());
        if unkeyed
            && let (Some(own), Some(p)) =
                (self.shot.keyed.pairs.get_mut(i), self.scene.pairs.get(i))
        {
            *own = p.clone();
        }
    }

    /// Shows frame `frame` of the shot: its pairs, camera and keyed parameters, with the
    /// solved sequence's field there if it has one, else solving from the current field.
    pub fn set_frame(&mut self, frame: i64) {
        self.shot.frame = frame;
        let params = std::mem::take(&mut self.scene.params);
        self.scene = self.shot.keyed.at_frame(frame);
        match (self.shot.solved.as_ref()).and_then(|s| s.fields.get(&frame)) {
            Some(p) => {
                self.scene.params.clone_from(p);
                self.cancel_solve();
                self.rediagnose();
            }
            None => {
                self.shot
                    .keyed
                    .motion
                    .copy_unkeyed(&params, &mut self.scene.params);
                self.solve();
            }
        }
    }

    /// Keys pair `i` at the current frame where the view has it (replacing a key there).
    pub fn key_pair(&mut self, i: usize) {
        let Some(value) = self.scene.pairs.get(i).map(|p| p.pair.packed()) else {
            return;
        };
        if i < self.shot.keyed.motion.pairs.len() {
            self.checkpoint();
            self.shot.keyed.motion.pairs[i].set_key(self.shot.frame, value);
        }
    }

    /// Solves the shot over the timeline's frames ([`mirage_core::sequence`]) from the
    /// current field, for playback; the view shows the current frame's.
    pub fn solve_sequence(&mut self) -> Result<(), String> {
        let (a, b) = self.shot.range();
        let shot = self.saved();
        let solved = mirage_core::sequence::solve_frames(&shot, "editor", a..=b)
            .map_err(|e| e.to_string())?;
        self.shot.solved = Some(SolvedShot {
            unmet: solved.iter().filter(|s| !s.report.converged).count(),
            unevenness: mirage_core::sequence::unevenness(&shot, &solved),
            fields: (solved.into_iter())
                .filter_map(|s| Some((s.report.frame?, s.params)))
                .collect(),
        });
        self.set_frame(self.shot.frame.clamp(a, b));
        Ok(())
    }

    /// The shot as Save writes it: its own pairs and keys, with the view's field (a keyed
    /// parameter keeps the file's value) and the plate's horizon.
    pub fn saved(&self) -> Scene {
        let mut s = self.shot.keyed.clone();
        s.motion.copy_unkeyed(&self.scene.params, &mut s.params);
        s
    }

    pub fn can_undo(&self) -> bool {
        !self.undo.is_empty()
    }

    pub fn can_redo(&self) -> bool {
        !self.redo.is_empty()
    }

    pub fn undo(&mut self) {
        if let Some(s) = self.undo.pop() {
            self.redo.push(self.snapshot());
            self.restore(s);
        }
    }

    pub fn redo(&mut self) {
        if let Some(s) = self.redo.pop() {
            self.undo.push(self.snapshot());
            self.restore(s);
        }
    }

    /// A click on the scene at `point`: places a destination, or the pending pair's source.
    /// With `anchor` the click makes a whole anchor pair at once.
    pub fn click(&mut self, point: [f64; 3], anchor: bool) {
        if anchor {
            self.add_pair(point, point);
            return;
        }
        match self.placing {
            Placing::Destination => {
                self.pending = Some(point);
                self.placing = Placing::Source;
            }
            Placing::Source => {
                if let Some(dst) = self.pending.take() {
                    self.add_pair(point, dst);
                }
                self.placing = Placing::Destination;
            }
        }
    }

    /// Finishes placing: a pending destination without a source becomes an anchor.
    pub fn finalize(&mut self) {
        if let Some(dst) = self.pending.take() {
            self.add_pair(dst, dst);
        }
        self.placing = Placing::Destination;
    }

    pub fn add_pair(&mut self, source: [f64; 3], destination: [f64; 3]) {
        self.checkpoint();
        self.scene.pairs.push(NamedPair {
            name: None,
            pair: PointPair {
                source,
                destination,
            },
            source_px: self.scene.plate_pixel(&source),
            destination_px: self.scene.plate_pixel(&destination),
        });
        if let Some(p) = self.scene.pairs.last() {
            self.shot.keyed.pairs.push(p.clone());
            self.shot.keyed.motion.pairs.push(Track::default());
        }
        self.solve();
    }

    pub fn delete_pair(&mut self, i: usize) {
        if i < self.scene.pairs.len() {
            self.checkpoint();
            self.scene.pairs.remove(i);
            if i < self.shot.keyed.pairs.len() {
                self.shot.keyed.pairs.remove(i);
            }
            if i < self.shot.keyed.motion.pairs.len() {
                self.shot.keyed.motion.pairs.remove(i);
            }
            self.solve();
        }
    }

    /// Moves one end of pair `i`; `begin` starts a drag (one undo step for the whole drag).
    pub fn move_point(&mut self, i: usize, source_end: bool, to: [f64; 3], begin: bool) {
        if i >= self.scene.pairs.len() {
            return;
        }
        if begin {
            self.checkpoint();
        }
        let px = self.scene.plate_pixel(&to);
        let named = &mut self.scene.pairs[i];
        let anchor = named.pair.is_anchor();
        if source_end || anchor {
            named.pair.source = to;
            named.source_px = px;
        }
        if !source_end || anchor {
            named.pair.destination = to;
            named.destination_px = px;
        }
        self.sync_pair(i);
        self.dirty = true;
        self.shot.solved = None;
        self.solve();
    }

    /// Sets one parameter directly (a slider): no solve, the view follows at once.
    pub fn set_param(&mut self, i: usize, v: f64, begin: bool) {
        if begin {
            self.checkpoint();
        }
        self.cancel_solve();
        self.scene.params[i] = v.clamp(self.scene.lower[i], self.scene.upper[i]);
        self.dirty = true;
        self.rediagnose();
    }

    fn cancel_solve(&mut self) {
        if let Some(job) = self.job.take() {
            job.cancel.store(true, Ordering::Relaxed);
        }
        self.status = SolveStatus::Idle;
        self.diagnosis = None;
        self.resume_at = None;
    }

    /// Starts a solve from the current parameters, superseding any running one, within the
    /// step budget ([`STEP_BUDGET_MS`]): what each edit runs, live.
    pub fn solve(&mut self) {
        self.solve_within(STEP_BUDGET_MS);
    }

    /// The Solve button: the command line's solve of the scene as it stands
    /// ([`mirage_core::solver::solve`] under the scene's own work budget and safety net), so
    /// that the field it gives is the one `mirage solve` gives the saved scene.
    pub fn solve_in_full(&mut self) {
        self.solve_within(f64::INFINITY);
    }

    /// Starts a solve from the current parameters within `budget_ms` (at most the scene's
    /// own time limit).
    fn solve_within(&mut self, budget_ms: f64) {
        self.cancel_solve();
        if self.scene.solved_pairs().is_empty() {
            self.rediagnose();
            return;
        }
        let (tx, rx) = channel();
        let cancel = Arc::new(AtomicBool::new(false));
        let flag = cancel.clone();
        let problem = self.scene.problem();
        let params = self.scene.params.clone();
        // The scene's options judge the pairs; the search works to the smallest tolerance.
        let judged = SolveOptions {
            time_limit_ms: self.scene.solver.time_limit_ms.min(budget_ms),
            ..self.scene.solver
        }
        .until_deadline();
        let options = judged.working(&self.scene.camera, &problem.pairs);
        let camera = self.scene.camera;
        let names = self.scene.solved_pair_names();
        let in_full = budget_ms.is_infinite();
        let whole = self.scene.clone();
        std::thread::spawn(move || {
            if in_full {
                let sent = match solve_scene(&whole, "editor", &whole.solver) {
                    Ok(s) => Progress::Done(Box::new(Finished::of_solved(s))),
                    Err(e) => Progress::Failed(e.to_string()),
                };
                let _ = tx.send(sent);
                return;
            }
            let mut solver = match start(problem.clone(), &params, &options) {
                Ok(s) => s,
                Err(e) => {
                    let _ = tx.send(Progress::Failed(e.to_string()));
                    return;
                }
            };
            while !flag.load(Ordering::Relaxed) {
                let done = solver.step();
                let state = solver.state().clone();
                let sent = match done {
                    Some(t) => {
                        let state = settle(&problem, &params, state, &options);
                        // A live search spends its whole budget; its diagnosis gets one of
                        // its own, or a search that ran out of time could never say why.
                        let judged = SolveOptions {
                            until: None,
                            ..judged
                        }
                        .until_deadline();
                        let judgement =
                            diagnose_held_back(&problem, &camera, &names, &state, &judged);
                        let _ = tx.send(Progress::Done(Box::new(Finished::of_state(
                            state,
                            t,
                            judgement,
                            (&whole, &judged),
                        ))));
                        return;
                    }
                    None => tx.send(Progress::Step(state)),
                };
                if sent.is_err() {
                    return;
                }
            }
        });
        self.job = Some(Job {
            cancel,
            rx,
            budget_ms,
        });
        self.status = SolveStatus::Running {
            iterations: 0,
            starts: 1,
            max_residual_m: f64::INFINITY,
        };
    }

    /// Takes what the solver thread reported, and resumes a paused search once the scene
    /// has been left alone for [`REST_MS`]; returns whether anything changed.
    pub fn poll(&mut self) -> bool {
        let Some(job) = &self.job else {
            if self.resume_at.is_some_and(|t| Instant::now() >= t) {
                self.solve_within(EDITOR_TIME_LIMIT_MS);
                return true;
            }
            return false;
        };
        let mut changed = false;
        let mut finished = None;
        let mut binding = Vec::new();
        let mut resume = false;
        while let Ok(msg) = job.rx.try_recv() {
            changed = true;
            match msg {
                Progress::Step(state) => {
                    self.status = SolveStatus::Running {
                        iterations: state.iterations,
                        starts: state.starts,
                        max_residual_m: state.max_distance_m(),
                    };
                    self.scene.params = state.params;
                }
                Progress::Done(done) => {
                    let Finished {
                        params,
                        termination: t,
                        diagnosis,
                        held,
                        met,
                        worst_m,
                        solved,
                    } = *done;
                    if let Some(solved) = &solved {
                        solved.apply(&mut self.scene);
                        solved.apply(&mut self.shot.keyed);
                    }
                    self.scene.params = params;
                    if met {
                        self.last_met = Some(self.scene.params.clone());
                    } else if let Some(last) = self.last_met.clone()
                        && self.standing(&last) < self.standing(&self.scene.params)
                    {
                        self.scene.params = last;
                    }
                    self.diagnosis = Some(diagnosis);
                    binding = held;
                    resume =
                        !met && t == Termination::TimeLimit && job.budget_ms < EDITOR_TIME_LIMIT_MS;
                    finished = Some(if resume {
                        SolveStatus::Paused {
                            max_residual_m: worst_m,
                        }
                    } else {
                        SolveStatus::Finished { termination: t }
                    });
                }
                Progress::Failed(e) => finished = Some(SolveStatus::Failed(e)),
            }
        }
        if let Some(status) = finished {
            self.status = status;
            self.job = None;
            self.rediagnose();
            if !binding.is_empty() {
                self.physical.binding = binding;
            }
            self.resume_at = resume.then(|| Instant::now() + Duration::from_millis(REST_MS));
        }
        changed
    }

    /// How good the field `params` is for the current pairs, in the solver's order (smaller
    /// is better): beyond the plausibility limits (over the heights these pairs use) or
    /// not, then the worst miss in metres (a pair that cannot be traced misses by infinity).
    fn standing(&self, params: &[f64]) -> (bool, f64) {
        let problem = self.scene.problem();
        let worst = problem
            .distances(params)
            .map_or(f64::INFINITY, |d| d.into_iter().fold(0.0, f64::max));
        (problem.violation(params) > 0.0, worst)
    }

    /// Whether a paused search waits for the artist to rest.
    pub fn paused(&self) -> bool {
        self.resume_at.is_some()
    }

    /// Whether a solve is running.
    pub fn solving(&self) -> bool {
        self.job.is_some()
    }

    /// Every pair's light trace for the current pairs and parameters, traced afresh only when
    /// they differ from what the last traces were traced with. Comparing them (a few floats
    /// per pair) rather than counting edits keeps the traces current whatever changed
    /// `scene`, whose fields are public.
    pub fn traces(&mut self) -> Arc<[PairTrace]> {
        match &self.traces {
            Some(t) if t.are_of(&self.scene) => t.paths.clone(),
            _ => {
                let t = Traces::of(&self.scene);
                let paths = t.paths.clone();
                self.traces = Some(t);
                paths
            }
        }
    }

    /// Blocks until the running solve finishes (tests, batch use).
    pub fn wait(&mut self) {
        while self.solving() {
            if !self.poll() {
                std::thread::sleep(Duration::from_millis(1));
            }
        }
    }

    /// Blocks until the running solve finishes and a paused one has resumed and finished
    /// too: what the artist sees after resting.
    pub fn wait_rested(&mut self) {
        while self.solving() || self.paused() {
            if !self.poll() {
                std::thread::sleep(Duration::from_millis(1));
            }
        }
    }

    fn rediagnose(&mut self) {
        let names = self.scene.solved_pair_names();
        self.reports = pair_reports(
            &self.scene.problem(),
            &self.scene.camera,
            &names,
            &self.scene.params,
            &self.scene.solver,
        );
        self.physical = scene_reading(&self.scene);
    }
}

/// A new scene seen from `camera`: the logistic model at its defaults, no pairs, and a pair
/// met only within a quarter pixel (`[solver] tolerance_px = 0.25`), so that "met" means
/// what the artist sees.
pub fn new_scene(
    camera: &mirage_core::camera::Camera,
) -> Result<Scene, mirage_core::scene::SceneError> {
    let text = format!(
        "# A new mirage scene: place pairs in the editor, then save.\n\n{}\n[atmosphere]\nmodel = \"logistic\"\n\n[solver]\n# Met means within a quarter pixel as the camera sees it.\ntolerance_px = 0.25\n",
        camera.to_toml()
    );
    Scene::parse(&text, "new scene", std::path::Path::new("."))
}

/// The physical reading of `scene`'s current field under its own `[solver]`.
fn scene_reading(scene: &Scene) -> Reading {
    scene.physical(&scene.params, &scene.solver)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The rising ship (`examples/sea-rising.toml`): a frame between its keys shows the
    /// interpolated pair; a pair moved and keyed there gains a key (undoable); Play solves
    /// every frame so each meets its pairs; Save keeps the keys.
    #[test]
    fn a_shot_is_keyed_at_a_frame_played_as_a_solved_sequence_and_saved_with_its_keys() {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/sea-rising.toml");
        let mut s = Session::new(Scene::load(&path).unwrap());
        assert_eq!((s.shot.frame, s.shot.range()), (1, (1, 48)));
        assert_eq!(s.shot.key_ticks(Some(0)), vec![(1, true), (48, true)]);
        s.set_frame(24);
        s.wait_rested();
        let between = s.shot.keyed.at_frame(24).pairs[0].pair.destination;
        assert_eq!(s.scene.pairs[0].pair.destination, between);
        assert!(between[1] > 6.5 && between[1] < 14.5);
        s.move_point(0, false, [0.0, 12.0, 3000.0], true);
        s.key_pair(0);
        let keys = &s.shot.keyed.motion.pairs[0].keys;
        assert_eq!(keys.len(), 3);
        assert_eq!(keys[1], (24, [0.0, 6.0, 3000.0, 0.0, 12.0, 3000.0]));
        s.undo();
        assert_eq!(s.shot.keyed.motion.pairs[0].keys.len(), 2);
        s.redo();
        assert_eq!(s.shot.keyed.motion.pairs[0].keys.len(), 3);
        s.wait_rested();
        s.solve_sequence().unwrap();
        let played = s.shot.solved.clone().unwrap();
        assert_eq!((played.fields.len(), played.unmet), (48, 0));
        // The ship's destination keyed up 8 m over the shot: the field moves.
        assert!(played.unevenness.is_some_and(f64::is_finite), "{played:?}");
        for f in [1, 12, 24, 48] {
            s.set_frame(f);
            assert!(
                !s.solving(),
                "frame {f} re-solved instead of playing the sequence"
            );
            assert!(
                s.reports.iter().all(|r| r.met),
                "frame {f}: {:?}",
                s.reports
            );
        }
        assert!((s.scene.pairs[0].pair.destination[1] - 14.5).abs() < 1e-12);
        let back = Scene::parse(&s.saved().to_toml(), "saved", std::path::Path::new(".")).unwrap();
        assert_eq!(back.motion, s.shot.keyed.motion);
    }

    /// A scene of `model = "auto"`: Solve takes the command line's choice of model, and the
    /// saved scene reads back as that model.
    #[test]
    fn solve_under_auto_takes_the_model_the_command_line_takes() {
        let text = include_str!("../../../examples/sea-lighthouse.toml")
            .replace("model = \"logistic\"", "model = \"auto\"")
            .replace("\nsource = ", "\nsamples = 3\nsource = ");
        let scene = Scene::parse(&text, "lighthouse.toml", std::path::Path::new(".")).unwrap();
        let cli = solve_scene(&scene, "lighthouse", &scene.solver).unwrap();
        let mut s = Session::new(scene);
        s.wait_rested();
        s.solve_in_full();
        s.wait_rested();
        assert_eq!(s.scene.field.model.label(), "standard, 2 inversions");
        assert_eq!(s.scene.params, cli.params);
        let back = Scene::parse(&s.saved().to_toml(), "saved", std::path::Path::new(".")).unwrap();
        assert_eq!(back.field.model.label(), "standard, 2 inversions");
        assert_eq!(back.params, cli.params);
    }

    fn sea() -> Session {
        let mut scene = mirage_render::demo::scene("sea").unwrap();
        scene.pairs.clear();
        Session::new(scene)
    }

    #[test]
    fn destination_then_source_makes_a_pair_that_the_solve_meets() {
        let mut s = sea();
        s.click([0.0, 14.0, 3000.0], false);
        assert_eq!((s.placing, s.scene.pairs.len()), (Placing::Source, 0));
        s.click([0.0, 6.0, 3000.0], false);
        assert_eq!(s.scene.pairs.len(), 1);
        assert_eq!(s.scene.pairs[0].pair.destination, [0.0, 14.0, 3000.0]);
        s.wait();
        assert!(
            matches!(
                s.status,
                SolveStatus::Finished {
                    termination: Termination::Converged
                }
            ),
            "{:?}",
            s.status
        );
        assert!(s.reports[0].met && s.reports[0].residual_m < 1e-3);
    }

    #[test]
    fn anchors_undo_and_redo() {
        let mut s = sea();
        s.click([0.0, 1.0, 1200.0], true);
        assert!(s.scene.pairs[0].pair.is_anchor());
        s.click([0.0, 14.0, 3000.0], false);
        s.finalize();
        assert_eq!(
            s.scene.pairs.len(),
            2,
            "a destination left without a source becomes an anchor"
        );
        s.wait();
        let solved = s.snapshot();
        s.undo();
        assert_eq!(s.scene.pairs.len(), 1);
        s.undo();
        assert!(s.scene.pairs.is_empty() && !s.can_undo());
        s.redo();
        s.redo();
        assert_eq!(
            s.snapshot(),
            solved,
            "redo returns to the solved state that undo left"
        );
    }

    #[test]
    fn an_edit_supersedes_the_running_solve() {
        let mut s = sea();
        s.add_pair([0.0, 6.0, 3000.0], [0.0, 14.0, 3000.0]);
        assert!(s.solving());
        // Drag the destination twice while solving; only the last position counts.
        s.move_point(0, false, [0.0, 13.0, 3000.0], true);
        s.move_point(0, false, [0.0, 12.0, 3000.0], false);
        s.wait();
        assert_eq!(s.scene.pairs[0].pair.destination, [0.0, 12.0, 3000.0]);
        assert!(s.reports[0].met, "{:?}", s.reports);
        s.undo();
        assert_eq!(
            s.scene.pairs[0].pair.destination,
            [0.0, 14.0, 3000.0],
            "one drag is one undo step"
        );
    }

    #[test]
    fn a_drag_through_an_unmeetable_request_never_shows_a_worse_field() {
        let mut s = sea();
        s.add_pair([0.0, 1.0, 1200.0], [0.0, 1.0, 1200.0]);
        s.add_pair([0.0, 6.0, 3000.0], [0.0, 14.0, 3000.0]);
        s.wait_rested();
        assert!(s.reports.iter().all(|r| r.met), "{:?}", s.reports);
        let mut unmet_steps = 0;
        // The ship's image dragged up to 120 m over the sea: far beyond what an inversion
        // within the limits lifts, then back down.
        let heights = [20.0, 40.0, 70.0, 120.0, 70.0, 20.0];
        for (k, h) in heights.into_iter().enumerate() {
            s.move_point(1, false, [0.0, h, 3000.0], k == 0);
            // Worse is the solver's order: beyond the limits, then a larger worst miss.
            let start = s.standing(&s.scene.params);
            let mut shown = start;
            while s.solving() {
                if s.poll() {
                    let now = s.standing(&s.scene.params);
                    assert!(
                        now <= shown,
                        "at {h} m the shown field got worse, from {shown:?} to {now:?}"
                    );
                    shown = now;
                } else {
                    std::thread::sleep(Duration::from_millis(1));
                }
            }
            if s.reports.iter().any(|r| !r.met) {
                unmet_steps += 1;
                // The miss is shown, and the field shown stays within the limits.
                assert!(s.physical.plausible, "{:?}", s.physical);
            }
        }
        assert!(unmet_steps >= 1, "some step must be beyond plausible air");
        s.wait_rested();
        assert!(
            s.reports.iter().all(|r| r.met),
            "back at 20 m the pairs are met again: {:?}",
            s.reports
        );
    }

    #[test]
    fn a_paused_search_resumes_only_once_the_artist_rests() {
        let mut s = sea();
        // An unreachable pair, and more starts than any machine tries within the step's
        // budget: the search cannot end before it.
        s.scene.solver.starts = 1_000_000;
        s.add_pair([0.0, 6.0, 3000.0], [0.0, 120.0, 3000.0]);
        s.wait();
        assert!(s.paused(), "{:?}", s.status);
        assert!(
            matches!(s.status, SolveStatus::Paused { .. }),
            "{:?}",
            s.status
        );
        // An edit within the rest supersedes the pause.
        s.move_point(0, false, [0.0, 110.0, 3000.0], false);
        assert!(!s.paused() && s.solving());
        s.wait();
        let t0 = Instant::now();
        s.wait_rested();
        assert!(t0.elapsed() >= Duration::from_millis(REST_MS));
        assert!(
            matches!(s.status, SolveStatus::Finished { .. }),
            "{:?}",
            s.status
        );
    }

    #[test]
    fn a_new_scene_meets_pairs_within_a_quarter_pixel() {
        let sea = mirage_render::demo::scene("sea").unwrap();
        let scene = new_scene(&sea.camera).unwrap();
        assert_eq!(scene.solver.tolerance_px, Some(0.25));
        assert!(scene.pairs.is_empty());
        let mut s = Session::new(scene);
        s.add_pair([0.0, 6.0, 3000.0], [0.0, 14.0, 3000.0]);
        s.wait_rested();
        assert!(
            s.reports[0].met && s.reports[0].residual_px <= 0.25,
            "{:?}",
            s.reports
        );
        // Saved, it keeps its tolerance.
        let again = Scene::parse(&s.scene.to_toml(), "saved", std::path::Path::new(".")).unwrap();
        assert_eq!(again.solver.tolerance_px, Some(0.25));
        assert_eq!(again.pairs.len(), 1);
    }

    /// The cached traces, checked against tracing the pairs afresh.
    fn checked_traces(s: &mut Session) -> Arc<[PairTrace]> {
        let cached = s.traces();
        assert_eq!(
            *cached,
            *trace_pairs(&s.scene),
            "the cached traces are stale"
        );
        cached
    }

    #[test]
    fn the_traces_follow_every_kind_of_edit() {
        let mut s = sea();
        assert!(checked_traces(&mut s).is_empty());
        s.add_pair([0.0, 6.0, 3000.0], [0.0, 14.0, 3000.0]);
        s.add_pair([0.0, 1.0, 1200.0], [0.0, 1.0, 1200.0]);
        let added = checked_traces(&mut s);
        assert_eq!(added.len(), 2);
        for (i, trace) in added.iter().enumerate() {
            let path = s.scene.problem().trace_pair::<f64>(&s.scene.params, i);
            let (path, trace) = (path.unwrap().points(), trace.as_ref().unwrap());
            assert!(
                trace.len() > 1 && trace.len() < path.len() && path.starts_with(trace),
                "pair {i}'s trace is its path up to the closest approach, short of its end"
            );
        }
        // Each edit changes the traces, and the cache follows it.
        let mut last = added;
        let mut edit = |s: &mut Session, what: &str, change: &dyn Fn(&mut Session)| {
            change(s);
            let now = checked_traces(s);
            assert_ne!(*now, *last, "{what} changes the traces");
            last = now;
        };
        edit(&mut s, "a finished solve", &|s| s.wait());
        edit(&mut s, "moving a point", &|s| {
            s.move_point(0, false, [0.0, 12.0, 3000.0], true)
        });
        edit(&mut s, "setting a parameter", &|s| {
            let names = s.scene.param_names();
            let i = names.iter().position(|n| n == "h_ciso").unwrap();
            s.set_param(i, s.scene.params[i] + 1.0, true)
        });
        edit(&mut s, "an undo", &|s| s.undo());
        edit(&mut s, "a redo", &|s| s.redo());
        edit(&mut s, "deleting a pair", &|s| s.delete_pair(0));
        assert_eq!(checked_traces(&mut s).len(), 1);
    }

    #[test]
    fn the_traces_are_not_retraced_while_nothing_changes() {
        let mut s = sea();
        s.add_pair([0.0, 6.0, 3000.0], [0.0, 14.0, 3000.0]);
        s.wait();
        let first = s.traces();
        assert!(Arc::ptr_eq(&first, &s.traces()), "asked twice");
        // Edits that leave the pairs and parameters as they were.
        s.poll();
        s.click([0.0, 14.0, 2000.0], false);
        let v = s.scene.params[0];
        s.set_param(0, v, true);
        s.undo();
        assert!(
            Arc::ptr_eq(&first, &s.traces()),
            "after edits that change nothing"
        );
        s.move_point(0, true, [0.0, 7.0, 3000.0], true);
        assert!(!Arc::ptr_eq(&first, &s.traces()), "after a move");
    }
}
