//! A finished solve as `mirage solve` reports it: the JSON object (which `--params` reads
//! back), the text report, and the solve that makes them — shared by the command line and the
//! Python package, so both give the same answer for the same scene.

use crate::diagnostics::{Diagnosis, diagnose_held_back};
use crate::physical::Reading;
use crate::scene::Scene;
use crate::solver::{Cost, Method, Problem, SolveError, SolveOptions, Termination, solve};
use nalgebra::{Vector2, Vector3};
use serde::Serialize;
use std::collections::BTreeMap;
use std::io::Write;
use std::time::Instant;

/// Exit code of a run whose solve left some pair unmet.
pub const UNMET: u8 = 3;

/// The JSON a solve prints and `--params` reads back.
#[derive(Clone, Serialize)]
pub struct SolutionReport {
    pub scene: String,
    pub model: &'static str,
    pub solver: Method,
    pub cost: Cost,
    /// Effective parameter values by name (the values that enter the model equations).
    pub params: BTreeMap<String, f64>,
    pub cost_m: f64,
    pub max_residual_m: f64,
    /// Every pair is met, and the field is plausible where the solve kept to the limits.
    pub converged: bool,
    pub termination: Termination,
    /// The distance within which a pair counts as met, metres (`null`: set in pixels only).
    pub tolerance_m: Option<f64>,
    /// The miss in pixels within which a pair counts as met, where the scene sets one.
    pub tolerance_px: Option<f64>,
    /// What the field means physically: temperatures, plausibility and the limits that
    /// bind ([`crate::physical::Reading`]).
    pub physical: Reading,
    /// The ground the air is stratified over: `{"shape": "flat"}` or
    /// `{"shape": "sphere", "radius_m": R}`.
    pub earth: crate::earth::Earth,
    pub evaluations: usize,
    pub iterations: usize,
    /// Starts the global strategy tried.
    pub starts: usize,
    /// What ended the work: every pair met (`"met"`), the work budget (`"work"`: starts,
    /// iterations, evaluations; the same on any machine), or the wall-clock safety net
    /// (`"time"`: the answer then depends on the machine's speed and load).
    pub stopped_by: StoppedBy,
    pub solve_ms: f64,
    #[serde(flatten)]
    pub diagnosis: Diagnosis,
    /// Each segment pair's outcome (`[[segments]]`), in the file's order.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub segments: Vec<SegmentReport>,
    /// The frame of a sequence this solve is (`solve --frames`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub frame: Option<i64>,
    /// Under `model = "auto"`: each model tried, in order, the one reported marked `chosen`.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub auto: Vec<ModelTried>,
}

/// One model a `model = "auto"` solve tried ([`SolutionReport::auto`]).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ModelTried {
    /// `logistic`, `standard`, `standard, 2 inversions`.
    pub model: String,
    /// Whether it met every pair within the plausibility limits.
    pub converged: bool,
    pub max_residual_px: f64,
    pub evaluations: usize,
    pub solve_ms: f64,
    /// Whether this is the model the report is of.
    pub chosen: bool,
}

impl SolutionReport {
    /// The model solved for: under `model = "auto"` the one chosen
    /// (`standard, 2 inversions`), else the scene's.
    pub fn model_label(&self) -> String {
        self.auto
            .iter()
            .find(|m| m.chosen)
            .map_or(self.model.to_string(), |m| m.model.clone())
    }
}

/// What ended a solve's work ([`SolutionReport::stopped_by`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StoppedBy {
    Met,
    Work,
    Time,
}

/// How a segment pair came out: its worst sample's miss, and how the field really images
/// the source segment along the destination.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SegmentReport {
    pub name: Option<String>,
    pub max_residual_m: f64,
    pub max_residual_px: f64,
    /// The source segment's image length over the destination's: 1 when the destination's
    /// lines of sight see the whole source segment end to end.
    pub scale: f64,
    /// +1 where the image is upright (the source's ends appear in the order the straight view
    /// shows them), −1 where it is inverted; 0 where the lines of sight see one point.
    pub orientation: i32,
}

/// A finished solve: the full parameter vector and its report.
#[derive(Clone)]
pub struct Solved {
    pub params: Vec<f64>,
    pub report: SolutionReport,
    /// Under `model = "auto"`: which of [`Scene::auto`] the parameters are for.
    pub chosen: Option<usize>,
    /// Whether some unmet pair's light path stops on the integrator's `max_steps` short of
    /// its source ([`cut_short`]).
    pub cut_short: bool,
}

impl Solved {
    /// `scene` (the one solved) with the solved field: its parameters, and under
    /// `model = "auto"` the model chosen.
    pub fn apply(&self, scene: &mut Scene) {
        if let Some(c) = self.chosen.and_then(|k| scene.auto.get(k)) {
            *scene = scene.trying(c);
        }
        scene.params.clone_from(&self.params);
    }
}

/// Why a solve gave no report.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// The solve could not start (bad start values, too many free parameters).
    #[error(transparent)]
    Solve(#[from] SolveError),
    #[error("the solver produced a non-finite parameter; nothing was written")]
    NonFinite,
}

/// Whether a solve met its wish: every pair within its tolerance, and the field plausible
/// where the solve keeps to the limits. The one rule the report, the editor's live search and
/// every front-end judge by.
pub fn met(diagnosis: &Diagnosis, plausible: bool, options: &SolveOptions) -> bool {
    diagnosis.all_met() && (plausible || !options.plausible)
}

/// Solves `scene` (called `name` in the report) with `options`: the working tolerance over
/// its pairs, the diagnosis of unmet pairs, and the physical reading with the limits that
/// hold the solve back. Under `model = "auto"` each of [`Scene::auto`] is solved in turn
/// until one meets the wish, each under the whole work budget; the report is the first
/// that meets it, else the one that comes closest (plausible first, then the smallest miss
/// in pixels), and lists what was tried.
pub fn solve_scene(
    scene: &Scene,
    name: &str,
    options: &SolveOptions,
) -> Result<Solved, ReportError> {
    // One safety net for the solves and their diagnoses.
    let options = &options.until_deadline();
    let mut solved = if scene.auto.is_empty() {
        solve_model(scene, name, options)?
    } else {
        solve_auto(scene, name, options)?
    };
    if !solved.report.converged {
        let mut chosen = scene.clone();
        solved.apply(&mut chosen);
        let lacks = what_the_field_lacks(&chosen, name, options, &solved)?;
        solved.report.diagnosis.messages.extend(lacks);
    }
    Ok(solved)
}

/// For an unmet solve, what the field lacks and what to try, each from a solve: the
/// segments' ends and middles alone met (so the images asked are more even than the model
/// makes them), or, for a named model, the fields with more layers `model = "auto"` goes on
/// to.
fn what_the_field_lacks(
    scene: &Scene,
    name: &str,
    options: &SolveOptions,
    solved: &Solved,
) -> Result<Vec<String>, ReportError> {
    let mut found = Vec::new();
    let model = scene.field.model.label();
    let diagnosis = &solved.report.diagnosis;
    // Paths that stop short of their sources say nothing of what the field lacks.
    if solved.cut_short {
        return Ok(found);
    }
    let unexplained = !diagnosis.unresolved.is_empty()
        && diagnosis.unreachable.is_empty()
        && diagnosis.conflicts.is_empty();
    if unexplained && scene.segments.iter().any(|s| s.samples > 3) && !options.past_deadline() {
        let mut thinned = scene.clone();
        thinned.params.clone_from(&solved.params);
        let mut samples = Vec::new();
        for s in &mut thinned.segments {
            samples.push(s.samples);
            s.samples = s.samples.min(3);
        }
        let quarter = SolveOptions {
            starts: options.starts.div_ceil(4),
            ..*options
        };
        let loose = solve_model(&thinned, name, &quarter)?;
        if loose.report.converged {
            let most = samples.iter().max().copied().unwrap_or(3);
            found.push(format!(
                "a `{model}` field meets each segment's ends and middle ({} evaluations) but none found meets all {most} samples: the images asked are more even along their length than this field makes them; ask for the ends and middle alone (`samples = 3`) or let the images stretch",
                loose.report.evaluations
            ));
        }
    }
    let more_layers = match &scene.field.model {
        crate::field::Model::Logistic => true,
        crate::field::Model::Standard(s) => s.inversions < crate::field::MAX_INVERSIONS,
        _ => false,
    };
    if unexplained && scene.auto.is_empty() && more_layers {
        found.push(format!(
            "`model = \"auto\"` goes on from `{model}` to fields with more layers (the standard atmosphere's surface layer under one and two inversions)"
        ));
    }
    Ok(found)
}

/// For each unmet pair whose light path took the integrator's whole `max_steps` before it
/// came as far out as its source, a finding that says so: the field is not to blame.
fn cut_short(
    scene: &Scene,
    problem: &Problem,
    params: &[f64],
    diagnosis: &Diagnosis,
) -> Vec<String> {
    let max_steps = scene.settings.integrator.max_steps();
    let camera = scene.camera.position();
    let pairs = diagnosis.pairs.iter().filter(|r| !r.met);
    pairs
        .filter_map(|r| {
            let path = problem.trace_pair(params, r.index).ok()?;
            let end = path.samples.last()?.x;
            let (reached, wanted) = (
                (end - camera).norm(),
                (problem.pairs[r.index].source() - camera).norm(),
            );
            (path.stop == crate::path::Stop::StepLimit && reached < wanted).then(|| {
                let name = r.name.clone().unwrap_or_else(|| format!("pair {}", r.index));
                format!(
                    "{name}: its light path stops after the integrator's max_steps ({max_steps}) {reached:.0} m out, short of its source {wanted:.0} m out; raise `[integrator] max_steps` (or its step)"
                )
            })
        })
        .collect()
}

/// [`solve_scene`] under `model = "auto"`.
fn solve_auto(scene: &Scene, name: &str, options: &SolveOptions) -> Result<Solved, ReportError> {
    let t0 = Instant::now();
    let mut tried = Vec::new();
    let mut best: Option<(usize, Solved)> = None;
    for (k, candidate) in scene.auto.iter().enumerate() {
        let mut trying = scene.trying(candidate);
        // The scene's own model starts where the scene is (its parameters may have moved
        // since it was read: a saved solution, the editor).
        if candidate.field.model.label() == scene.field.model.label() {
            trying.params.clone_from(&scene.params);
        }
        let solved = solve_model(&trying, name, options)?;
        let r = &solved.report;
        let worst_px = r
            .diagnosis
            .pairs
            .iter()
            .map(|p| p.residual_px)
            .fold(0.0, f64::max);
        tried.push(ModelTried {
            model: candidate.field.model.label(),
            converged: r.converged,
            max_residual_px: worst_px,
            evaluations: r.evaluations,
            solve_ms: r.solve_ms,
            chosen: false,
        });
        let standing = |r: &SolutionReport, px: f64| (!r.converged, !r.physical.plausible, px);
        // The best so far's worst miss is the one recorded when it was tried.
        let better = best.as_ref().is_none_or(|(kb, b)| {
            standing(r, worst_px) < standing(&b.report, tried[*kb].max_residual_px)
        });
        let met = r.converged;
        if better {
            best = Some((k, solved));
        }
        if met || options.past_deadline() {
            break;
        }
    }
    let (k, mut solved) = best.expect("auto tries at least one model");
    solved.chosen = Some(k);
    tried[k].chosen = true;
    let r = &mut solved.report;
    // The whole search's cost: every model tried.
    r.evaluations = tried.iter().map(|t| t.evaluations).sum();
    r.solve_ms = t0.elapsed().as_secs_f64() * 1e3;
    r.auto = tried;
    Ok(solved)
}

/// [`solve_scene`] of the scene's own model.
fn solve_model(scene: &Scene, name: &str, options: &SolveOptions) -> Result<Solved, ReportError> {
    let t0 = Instant::now();
    let problem = scene.problem_for(options);
    let working = options.working(&scene.camera, &problem.pairs);
    let solution = solve(problem.clone(), &scene.params, &working)?;
    let solve_ms = t0.elapsed().as_secs_f64() * 1e3;
    let params = solution.state.params.clone();
    if params.iter().any(|v| !v.is_finite()) {
        return Err(ReportError::NonFinite);
    }
    let names = scene.solved_pair_names();
    let (mut diagnosis, held) =
        diagnose_held_back(&problem, &scene.camera, &names, &solution.state, options);
    // A path cut short is the first thing to know: the field is not to blame.
    let cut = cut_short(scene, &problem, &params, &diagnosis);
    let cut_short = !cut.is_empty();
    diagnosis.messages.splice(0..0, cut);
    let mut physical = scene.physical(&params, options);
    if !held.is_empty() {
        physical.binding = held;
    }
    let residuals = || diagnosis.pairs.iter().map(|p| p.residual_m);
    let segments = segment_reports(scene, &problem, &params, &diagnosis);
    let report = SolutionReport {
        scene: name.to_string(),
        model: scene.field.model.name(),
        solver: options.method,
        cost: options.cost,
        params: named_params(scene, &params),
        cost_m: residuals().sum(),
        max_residual_m: residuals().fold(0.0, f64::max),
        converged: met(&diagnosis, physical.plausible, options),
        termination: solution.termination,
        tolerance_m: options
            .tolerance_m
            .is_finite()
            .then_some(options.tolerance_m),
        tolerance_px: options.tolerance_px,
        physical,
        earth: scene.field.earth,
        evaluations: solution.state.evaluations,
        iterations: solution.state.iterations,
        starts: solution.state.starts,
        stopped_by: if solution.termination == Termination::TimeLimit || options.past_deadline() {
            StoppedBy::Time
        } else if diagnosis.all_met() {
            StoppedBy::Met
        } else {
            StoppedBy::Work
        },
        solve_ms,
        diagnosis,
        segments,
        frame: None,
        auto: Vec::new(),
    };
    Ok(Solved {
        params,
        report,
        chosen: None,
        cut_short,
    })
}

/// The segments' outcomes: their samples follow the scene's pairs in `diagnosis`.
fn segment_reports(
    scene: &Scene,
    problem: &Problem,
    params: &[f64],
    diagnosis: &Diagnosis,
) -> Vec<SegmentReport> {
    let mut first = scene.pairs.len();
    let camera = &scene.camera;
    let pixel = |x: &Vector3<f64>| camera.project(x).map(Vector2::from);
    scene
        .segments
        .iter()
        .map(|seg| {
            let samples = first..first + seg.samples;
            first += seg.samples;
            let rows = &diagnosis.pairs[samples.clone()];
            let (a, b) = (Vector3::from(seg.source[0]), Vector3::from(seg.source[1]));
            // Where along the source line each end's line of sight passes closest.
            let seen = |i: usize| {
                problem
                    .trace_pair(params, i)
                    .ok()
                    .map(|path| line_parameter(&path.points(), &a, &b))
            };
            let (d0, d1) = (
                Vector3::from(seg.destination[0]),
                Vector3::from(seg.destination[1]),
            );
            let (scale, orientation) = match (
                seen(samples.start),
                seen(samples.end - 1),
                pixel(&d0),
                pixel(&d1),
                pixel(&a),
                pixel(&b),
            ) {
                (Some(s0), Some(s1), Some(p0), Some(p1), Some(q0), Some(q1)) => {
                    let ds = s1 - s0;
                    let shown = (p1 - p0) * ds.signum();
                    let dot = shown.dot(&(q1 - q0));
                    let orientation = if ds == 0.0 || dot == 0.0 {
                        0
                    } else {
                        dot.signum() as i32
                    };
                    (1.0 / ds.abs(), orientation)
                }
                _ => (f64::NAN, 0),
            };
            SegmentReport {
                name: seg.name.clone(),
                max_residual_m: rows.iter().map(|r| r.residual_m).fold(0.0, f64::max),
                max_residual_px: rows.iter().map(|r| r.residual_px).fold(0.0, f64::max),
                scale,
                orientation,
            }
        })
        .collect()
}

/// The parameter `s` along the line `a + s (b − a)` of the point where the polyline `path`
/// passes closest to that line.
fn line_parameter(path: &[Vector3<f64>], a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    let u = b - a;
    let mut best = (f64::INFINITY, 0.0);
    for w in path.windows(2) {
        // Closest points of the path's piece p + t (q − p), t ∈ [0, 1], and the line.
        let (p, v) = (w[0], w[1] - w[0]);
        let r = p - a;
        let (aa, bb, cc) = (v.dot(&v), v.dot(&u), u.dot(&u));
        let (dd, ee) = (v.dot(&r), u.dot(&r));
        let den = aa * cc - bb * bb;
        let t = if den > 1e-18 {
            ((bb * ee - cc * dd) / den).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let x = p + v * t;
        let s = (x - a).dot(&u) / cc;
        let d = (a + u * s - x).norm();
        if d < best.0 {
            best = (d, s);
        }
    }
    best.1
}

/// The scene's parameter values by name.
pub fn named_params(scene: &Scene, params: &[f64]) -> BTreeMap<String, f64> {
    scene
        .param_names()
        .into_iter()
        .zip(params.iter().copied())
        .collect()
}

/// Why the search stopped, in words.
fn stopped(t: Termination) -> &'static str {
    match t {
        Termination::Converged => "it converged",
        Termination::Stalled => "no step improved the fit",
        Termination::MaxIterations => "it reached its iteration limit (`max_iterations`)",
        Termination::Polished => {
            "every pair was met and its closing polish reached its own iteration limit"
        }
        Termination::MaxEvaluations => "it reached its evaluation limit",
        Termination::NothingToSolve => "there is nothing free to solve for",
        Termination::ModelDegenerate => "BOBYQA's interpolation model degenerated",
        Termination::TimeLimit => "its wall-clock safety net fired (time_limit_ms)",
    }
}

/// The per-pair report of a solve, as `mirage solve` prints it.
pub fn print_report(r: &SolutionReport, out: &mut dyn Write) -> std::io::Result<()> {
    writeln!(
        out,
        "mirage solve: {} (model {}, solver {:?})",
        r.scene,
        r.model_label(),
        r.solver
    )?;
    if !r.auto.is_empty() {
        let tried: Vec<String> = r
            .auto
            .iter()
            .map(|m| {
                let how = if m.converged {
                    "met".to_string()
                } else {
                    format!("{:.2} px", m.max_residual_px)
                };
                format!("{} ({how}, {} evaluations)", m.model, m.evaluations)
            })
            .collect();
        writeln!(out, "  model auto tried: {}", tried.join(", then "))?;
    }
    let unmet = r.diagnosis.pairs.iter().filter(|p| !p.met).count();
    let within = match (r.tolerance_m, r.tolerance_px) {
        (Some(m), Some(px)) => format!("{m} m and {px} px"),
        (Some(m), None) => format!("{m} m"),
        (None, Some(px)) => format!("{px} px"),
        (None, None) => "the tolerance".into(),
    };
    let physical = &r.physical;
    let held = if physical.binding.is_empty() {
        String::new()
    } else if !physical.plausible {
        // The search pressed against the limits and still ended beyond one: say both.
        format!(
            "; held back by the plausibility limit on {}, and the field found still goes beyond {}",
            physical.binding.join(", "),
            physical.exceeded.join(", ")
        )
    } else {
        format!(
            "; held back by the plausibility limit on {} (the best plausible field is returned; `[solver] plausible = false` goes beyond physics)",
            physical.binding.join(", ")
        )
    };
    let verdict = if r.diagnosis.pairs.is_empty() {
        "nothing to meet: the scene has no pairs".to_string()
    } else if unmet > 0 {
        format!(
            "NOT MET: {unmet} of {} pairs miss by more than {within}{held}",
            r.diagnosis.pairs.len(),
        )
    } else if !r.converged {
        format!(
            "NOT MET: every pair within {within}, but the field is beyond physics ({})",
            physical.exceeded.join(", ")
        )
    } else if !physical.plausible {
        format!(
            "met: every pair within {within}, beyond physics as asked (`plausible = false`: {})",
            physical.exceeded.join(", ")
        )
    } else {
        format!("met: every pair within {within}")
    };
    writeln!(
        out,
        "  {verdict}; the search stopped because {} ({} iterations, {} evaluations, {} starts, {:.2} ms; cost {:.3e} m)",
        stopped(r.termination),
        r.iterations,
        r.evaluations,
        r.starts,
        r.solve_ms,
        r.cost_m
    )?;
    if r.stopped_by == StoppedBy::Time {
        writeln!(
            out,
            "  ! the wall-clock safety net ended the work before its budget: this field depends on the machine's speed and load; raise `[solver] time_limit_ms` (or `--time-limit-ms`), or lower `[solver] starts`, for an answer that does not"
        )?;
    }
    writeln!(
        out,
        "  {:>4}  {:>12}  {:>11}  {:<4} name",
        "pair", "residual_m", "residual_px", "met"
    )?;
    for p in &r.diagnosis.pairs {
        let name = p.name.clone().unwrap_or_default();
        let anchor = if p.anchor { " (anchor)" } else { "" };
        writeln!(
            out,
            "  {:>4}  {:>12.3e}  {:>11.4}  {:<4} {name}{anchor}",
            p.index,
            p.residual_m,
            p.residual_px,
            if p.met { "yes" } else { "NO" }
        )?;
    }
    let params: Vec<String> = r
        .params
        .iter()
        .map(|(k, v)| format!("{k} = {v:.6e}"))
        .collect();
    writeln!(out, "  params: {}", params.join(", "))?;
    writeln!(
        out,
        "  physical (up to {:.1} m): {}",
        physical.top_m,
        physical.summary()
    )?;
    for (i, g) in r.segments.iter().enumerate() {
        let name = g.name.clone().unwrap_or_else(|| format!("segment {i}"));
        let how = match g.orientation {
            1 => "upright",
            -1 => "inverted",
            _ => "seen as one point",
        };
        writeln!(
            out,
            "  segment {name}: worst miss {:.3e} m ({:.4} px), scale {:.3}, {how}",
            g.max_residual_m, g.max_residual_px, g.scale
        )?;
    }
    for m in &r.diagnosis.messages {
        writeln!(out, "  ! {m}")?;
    }
    if !r.converged {
        let why = if unmet > 0 {
            "not every pair is met"
        } else {
            "the field is beyond the plausibility limits"
        };
        writeln!(out, "  exit code {UNMET}: {why}")?;
    }
    Ok(())
}
