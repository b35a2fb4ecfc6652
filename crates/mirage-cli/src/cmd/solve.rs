//! `mirage solve`: the field parameters that bend each pair's line of sight through its
//! source, with the per-pair report.

use super::{Failure, SceneArg, UNMET, load_scene, print_report, runtime, solve_scene};
use mirage_core::solver::{Cost, Method};
use mirage_render::output::write_atomic;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Clone, Copy, clap::ValueEnum)]
pub enum SolverArg {
    Lm,
    Bobyqa,
}

#[derive(Clone, Copy, clap::ValueEnum)]
pub enum CostArg {
    LeastSquares,
    Thesis,
}

#[derive(clap::Args)]
pub struct SolveArgs {
    /// Scene file (TOML) or `builtin:NAME`; the built-in default scene when omitted.
    pub scene: Option<SceneArg>,
    /// Solver (default: the scene's `[solver] method`, else lm).
    #[arg(long)]
    pub solver: Option<SolverArg>,
    /// What BOBYQA minimizes.
    #[arg(long)]
    pub cost: Option<CostArg>,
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
}

/// A `--time-limit-ms` value: a finite positive number of milliseconds.
fn positive_ms(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("`{s}` is not a positive number of milliseconds")),
    }
}

pub fn run(args: SolveArgs) -> Result<ExitCode, Failure> {
    let (scene, name) = load_scene(args.scene.as_ref(), args.params.as_deref())?;
    let mut options = scene.solver;
    if let Some(m) = args.solver {
        options.method = match m {
            SolverArg::Lm => Method::Lm,
            SolverArg::Bobyqa => Method::Bobyqa,
        };
    }
    if let Some(c) = args.cost {
        options.cost = match c {
            CostArg::LeastSquares => Cost::LeastSquares,
            CostArg::Thesis => Cost::Thesis,
        };
    }
    if let Some(ms) = args.time_limit_ms {
        options.time_limit_ms = ms;
    }
    let solved = solve_scene(&scene, &name, &options)?;
    let json = serde_json::to_string_pretty(&solved.report).map_err(runtime)?;
    if let Some(out) = &args.out {
        write_atomic(out, format!("{json}\n").as_bytes())?;
    }
    if args.json {
        println!("{json}");
    } else {
        print_report(&solved.report, &mut std::io::stdout()).map_err(runtime)?;
    }
    Ok(if solved.report.converged {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(UNMET)
    })
}
