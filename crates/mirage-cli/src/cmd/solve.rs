//! `mirage solve`: the field parameters that bend each pair's line of sight through its
//! source, with the per-pair report.

use super::{
    Failure, SceneArg, UNMET, load_scene, parse_frames, print_report, runtime, solve_scene,
    to_stdout,
};
use mirage_core::report::SolutionReport;
use mirage_core::solver::{Cost, Method};
use mirage_render::files::{check_writable, write_atomic};
use std::path::PathBuf;
use std::process::ExitCode;

/// `--solver`'s value, by [`Method::NAMES`].
fn method(s: &str) -> Result<Method, String> {
    mirage_core::names::named(&Method::NAMES, "solver", s)
}

/// `--cost`'s value, by [`Cost::NAMES`].
fn cost(s: &str) -> Result<Cost, String> {
    mirage_core::names::named(&Cost::NAMES, "cost", s)
}

#[derive(clap::Args)]
pub struct SolveArgs {
    /// Scene file (TOML) or `builtin:NAME`; the built-in default scene when omitted.
    pub scene: Option<SceneArg>,
    /// Solver: lm or bobyqa (default: the scene's `[solver] method`, else lm).
    #[arg(long, value_parser = method)]
    pub solver: Option<Method>,
    /// What BOBYQA minimizes: least_squares or thesis.
    #[arg(long, value_parser = cost)]
    pub cost: Option<Cost>,
    /// Start from a saved solution (the JSON `mirage solve --json` prints).
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// Wall-clock budget of the solve in milliseconds (default: the scene's
    /// `[solver] time_limit_ms`, else 2000); the best field found is returned when it runs out.
    #[arg(long, value_parser = positive_ms)]
    pub time_limit_ms: Option<f64>,
    /// Print one JSON object instead of the report.
    #[arg(long)]
    pub json: bool,
    /// Also write the JSON solution to this file.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Solve frames A-B of a keyed scene, each from its neighbour's field; with --json one
    /// array of solutions, each with its `frame` (what `render --frames --params` reads).
    #[arg(long, allow_hyphen_values = true)]
    pub frames: Option<String>,
}

/// A `--time-limit-ms` value: a finite positive number of milliseconds.
fn positive_ms(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("`{s}` is not a positive number of milliseconds")),
    }
}

pub fn run(args: SolveArgs) -> Result<ExitCode, Failure> {
    if let Some(out) = &args.out {
        check_writable(out, "--out")?;
    }
    let (scene, name) = load_scene(args.scene.as_ref(), args.params.as_deref())?;
    let mut options = scene.solver;
    options.method = args.solver.unwrap_or(options.method);
    options.cost = args.cost.unwrap_or(options.cost);
    if let Some(ms) = args.time_limit_ms {
        options.time_limit_ms = ms;
    }
    if let Some(spec) = &args.frames {
        let (a, b) = parse_frames(spec)?;
        let mut scene = scene;
        scene.solver = options;
        let sequence = solve_sequence(&scene, &name, a, b)?;
        let reports = &sequence.reports;
        let json = serde_json::to_string_pretty(reports).map_err(runtime)?;
        if let Some(out) = &args.out {
            write_atomic(out, format!("{json}\n").as_bytes())?;
        }
        if args.json {
            to_stdout(|out| writeln!(out, "{json}"))?;
        } else {
            to_stdout(|out| print_sequence(&name, &sequence, out))?;
        }
        return Ok(if reports.iter().all(|r| r.converged) {
            ExitCode::SUCCESS
        } else {
            ExitCode::from(UNMET)
        });
    }
    let solved = solve_scene(&scene, &name, &options)?;
    let json = serde_json::to_string_pretty(&solved.report).map_err(runtime)?;
    if let Some(out) = &args.out {
        write_atomic(out, format!("{json}\n").as_bytes())?;
    }
    if args.json {
        to_stdout(|out| writeln!(out, "{json}"))?;
    } else {
        to_stdout(|out| print_report(&solved.report, out))?;
    }
    Ok(if solved.report.converged {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(UNMET)
    })
}

/// A shot's solves, a report a frame, how evenly its field moves
/// ([`mirage_core::sequence::unevenness`]) and the wall-clock time the whole took (the
/// walk from the first key, which a range that starts later still pays, included).
pub(super) struct Sequence {
    pub reports: Vec<SolutionReport>,
    pub unevenness: Option<f64>,
    pub wall_ms: f64,
}

/// Frames `a`–`b` of `scene` solved as a sequence ([`mirage_core::sequence`]).
pub(super) fn solve_sequence(
    scene: &mirage_core::scene::Scene,
    name: &str,
    a: i64,
    b: i64,
) -> Result<Sequence, Failure> {
    let t0 = std::time::Instant::now();
    let solved =
        mirage_core::sequence::solve_frames(scene, name, a..=b).map_err(super::unsolved)?;
    Ok(sequence(scene, solved, t0))
}

/// A sequence's solutions as its report: `t0` when the solve began.
pub(super) fn sequence(
    scene: &mirage_core::scene::Scene,
    solved: Vec<mirage_core::report::Solved>,
    t0: std::time::Instant,
) -> Sequence {
    Sequence {
        wall_ms: t0.elapsed().as_secs_f64() * 1e3,
        unevenness: mirage_core::sequence::unevenness(scene, &solved),
        reports: solved.into_iter().map(|s| s.report).collect(),
    }
}

/// A sequence's solves, a line a frame and a summary.
pub(super) fn print_sequence(
    name: &str,
    sequence: &Sequence,
    out: &mut dyn std::io::Write,
) -> std::io::Result<()> {
    let reports = &sequence.reports;
    writeln!(out, "mirage solve: {name}, {} frames", reports.len())?;
    writeln!(
        out,
        "  {:>6}  {:<6}  {:>14}  {:>11}  {:>10}  {:>8}",
        "frame", "met", "max_residual_m", "residual_px", "iterations", "ms"
    )?;
    for r in reports {
        let px = r
            .diagnosis
            .pairs
            .iter()
            .map(|p| p.residual_px)
            .fold(0.0, f64::max);
        writeln!(
            out,
            "  {:>6}  {:<6}  {:>14.3e}  {:>11.4}  {:>10}  {:>8.2}",
            r.frame.unwrap_or_default(),
            if r.converged { "yes" } else { "NO" },
            r.max_residual_m,
            px,
            r.iterations,
            r.solve_ms
        )?;
    }
    let unmet = reports.iter().filter(|r| !r.converged).count();
    let total = sequence.wall_ms;
    if unmet == 0 {
        writeln!(out, "  met: every frame, {total:.1} ms in all")?;
    } else {
        writeln!(
            out,
            "  NOT MET: {unmet} of {} frames ({total:.1} ms in all)",
            reports.len()
        )?;
        writeln!(out, "  exit code {UNMET}: not every frame is met")?;
    }
    if let Some(u) = sequence.unevenness {
        writeln!(
            out,
            "  the field's largest step from frame to frame: {u:.2}× its median step"
        )?;
    }
    Ok(())
}
