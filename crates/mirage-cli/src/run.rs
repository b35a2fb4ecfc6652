//! The subcommands: load and validate input, run the core, write outputs.

use crate::plot;
use mirage_core::diagnostics::{Diagnosis, diagnose};
use mirage_core::earth::Earth;
use mirage_core::path::trace as trace_path;
use mirage_core::scene::Scene;
use mirage_core::solver::{Cost, Method, Solution, SolveOptions, solve as run_solve};
use mirage_render::output::write_atomic;
use nalgebra::Vector3;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// The built-in default scene.
pub const DEFAULT_SCENE: &str = include_str!("../../../examples/sea-superior.toml");

/// A failure with its exit code.
pub struct Failure {
    pub code: u8,
    pub message: String,
}

impl From<mirage_render::output::FileError> for Failure {
    /// A bad input file exits 2, a failed write 1.
    fn from(e: mirage_render::output::FileError) -> Failure {
        if e.is_input() { input(e) } else { runtime(e) }
    }
}

pub fn input(message: impl ToString) -> Failure {
    Failure {
        code: 2,
        message: message.to_string(),
    }
}

pub fn runtime(message: impl ToString) -> Failure {
    Failure {
        code: 1,
        message: message.to_string(),
    }
}

const UNMET: u8 = 3;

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
    pub scene: Option<PathBuf>,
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

#[derive(clap::Args)]
pub struct TraceArgs {
    /// Scene file (TOML) or `builtin:NAME`; the built-in default scene when omitted.
    pub scene: Option<PathBuf>,
    /// Parameters from a saved solution (else the scene's own).
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// Solve the scene first and trace the solution.
    #[arg(long, conflicts_with = "params")]
    pub solve: bool,
    /// Output file: .svg, .png or .json.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print the paths' sample points as JSON on stdout.
    #[arg(long)]
    pub json: bool,
    /// Extra rays fanned over the camera's vertical field of view.
    #[arg(long, default_value_t = 9)]
    pub rays: usize,
    /// Follow the fan's rays out of the air: 2000 km of arc, long steps where the air is
    /// thin. Each fan ray's total bend is in the JSON (`bend_arcmin`); over the round Earth
    /// that is the astronomical refraction at its elevation.
    #[arg(long)]
    pub to_space: bool,
}

/// How far `--to-space` follows a ray, metres of arc: far past the top of any model's air.
const TO_SPACE_M: f64 = 2_000_000.0;

pub fn load_scene(
    path: &Option<PathBuf>,
    params: &Option<PathBuf>,
) -> Result<(Scene, String), Failure> {
    let builtin = path
        .as_ref()
        .and_then(|p| p.to_str())
        .and_then(|p| p.strip_prefix("builtin:"));
    let (mut scene, name) = match path {
        Some(_) if builtin.is_some() => {
            let name = builtin.unwrap_or_default();
            let scene = mirage_render::demo::scene(name).ok_or_else(|| {
                let names: Vec<&str> = mirage_render::demo::names().collect();
                input(format!(
                    "no built-in scene `{name}`; there are {}",
                    names.join(", ")
                ))
            })?;
            (scene, format!("built-in {name}"))
        }
        Some(p) => (Scene::load(p).map_err(input)?, p.display().to_string()),
        None => (
            Scene::parse(
                DEFAULT_SCENE,
                "<built-in sea-superior.toml>",
                Path::new("."),
            )
            .map_err(input)?,
            "built-in sea-superior".to_string(),
        ),
    };
    if let Some(file) = params {
        let values = read_params(file)?;
        scene
            .set_params(&values, &file.display().to_string())
            .map_err(input)?;
    }
    Ok((scene, name))
}

/// Reads the `params` object of a saved solution.
fn read_params(file: &Path) -> Result<BTreeMap<String, f64>, Failure> {
    let text = std::fs::read_to_string(file)
        .map_err(|e| input(format!("{}: cannot read: {e}", file.display())))?;
    mirage_core::scene::params_from_json(&text, &file.display().to_string()).map_err(input)
}

/// The JSON a solve prints and `--params` reads back.
#[derive(Serialize)]
struct SolutionReport<'a> {
    scene: &'a str,
    model: &'a str,
    solver: Method,
    cost: Cost,
    /// Effective parameter values by name (the values that enter the model equations).
    params: BTreeMap<String, f64>,
    cost_m: f64,
    max_residual_m: f64,
    converged: bool,
    termination: mirage_core::solver::Termination,
    /// The ground the air is stratified over: `{"shape": "flat"}` or
    /// `{"shape": "sphere", "radius_m": R}`.
    earth: mirage_core::earth::Earth,
    evaluations: usize,
    iterations: usize,
    /// Starts the global strategy tried.
    starts: usize,
    solve_ms: f64,
    #[serde(flatten)]
    diagnosis: &'a Diagnosis,
}

/// A `--time-limit-ms` value: a finite positive number of milliseconds.
fn positive_ms(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("`{s}` is not a positive number of milliseconds")),
    }
}

pub fn solve_scene(scene: &Scene, options: &SolveOptions) -> Result<(Solution, f64), Failure> {
    let t0 = Instant::now();
    let solution = run_solve(scene.problem(), &scene.params, options).map_err(input)?;
    Ok((solution, t0.elapsed().as_secs_f64() * 1e3))
}

fn named_params(scene: &Scene, params: &[f64]) -> BTreeMap<String, f64> {
    scene
        .param_names()
        .into_iter()
        .zip(params.iter().copied())
        .collect()
}

pub fn solve(args: SolveArgs) -> Result<ExitCode, Failure> {
    let (scene, name) = load_scene(&args.scene, &args.params)?;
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
    let (solution, solve_ms) = solve_scene(&scene, &options)?;
    let params = &solution.state.params;
    if params.iter().any(|v| !v.is_finite()) {
        return Err(runtime(
            "the solver produced a non-finite parameter; nothing was written",
        ));
    }
    let names: Vec<Option<String>> = scene.pairs.iter().map(|p| p.name.clone()).collect();
    let diagnosis = diagnose(
        &scene.problem(),
        &scene.camera,
        &names,
        &solution.state,
        &options,
    );
    let report = SolutionReport {
        scene: &name,
        model: scene.field.model.name(),
        solver: options.method,
        cost: options.cost,
        params: named_params(&scene, params),
        cost_m: diagnosis.pairs.iter().map(|p| p.residual_m).sum(),
        max_residual_m: diagnosis
            .pairs
            .iter()
            .map(|p| p.residual_m)
            .fold(0.0, f64::max),
        converged: diagnosis.all_met(),
        termination: solution.termination,
        earth: scene.field.earth,
        evaluations: solution.state.evaluations,
        iterations: solution.state.iterations,
        starts: solution.state.starts,
        solve_ms,
        diagnosis: &diagnosis,
    };
    let json = serde_json::to_string_pretty(&report).map_err(runtime)?;
    if let Some(out) = &args.out {
        write_atomic(out, format!("{json}\n").as_bytes())?;
    }
    if args.json {
        println!("{json}");
    } else {
        print_report(&report, &scene);
    }
    Ok(if diagnosis.all_met() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(UNMET)
    })
}

fn print_report(r: &SolutionReport, scene: &Scene) {
    println!(
        "mirage solve: {} (model {}, solver {:?})",
        r.scene, r.model, r.solver
    );
    println!(
        "  {:?} after {} iterations, {} evaluations, {} starts, {:.2} ms; cost {:.3e} m",
        r.termination, r.iterations, r.evaluations, r.starts, r.solve_ms, r.cost_m
    );
    println!(
        "  {:>4}  {:>12}  {:>11}  {:<4} name",
        "pair", "residual_m", "residual_px", "met"
    );
    for p in &r.diagnosis.pairs {
        let name = p.name.clone().unwrap_or_default();
        let anchor = if p.anchor { " (anchor)" } else { "" };
        println!(
            "  {:>4}  {:>12.3e}  {:>11.4}  {:<4} {name}{anchor}",
            p.index,
            p.residual_m,
            p.residual_px,
            if p.met { "yes" } else { "NO" }
        );
    }
    let params: Vec<String> = r
        .params
        .iter()
        .map(|(k, v)| format!("{k} = {v:.6e}"))
        .collect();
    println!("  params: {}", params.join(", "));
    for m in &r.diagnosis.messages {
        println!("  ! {m}");
    }
    if !r.converged {
        println!(
            "  not every pair is met within {} m (exit code {UNMET})",
            scene.solver.tolerance_m
        );
    }
}

/// One traced polyline for JSON output.
#[derive(Serialize)]
struct PathJson {
    kind: &'static str,
    pair: Option<usize>,
    points: Vec<[f64; 3]>,
    /// A fan ray's elevation at the camera and its total bend (between the first and last
    /// tangent), arcminutes.
    #[serde(skip_serializing_if = "Option::is_none")]
    elevation_deg: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    bend_arcmin: Option<f64>,
}

#[derive(Serialize)]
struct TraceJson<'a> {
    scene: &'a str,
    params: BTreeMap<String, f64>,
    paths: Vec<PathJson>,
    /// `[height_m, n]` of the altitude profile.
    profile: Vec<[f64; 2]>,
    /// `[height_m, T_k]` where the model has a temperature (APM, standard): the profile the
    /// solve designed, in kelvin.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    temperature: Vec<[f64; 2]>,
}

pub fn trace(args: TraceArgs) -> Result<ExitCode, Failure> {
    let (mut scene, name) = load_scene(&args.scene, &args.params)?;
    if args.out.is_none() && !args.json {
        return Err(input("trace needs --out FILE.svg|png|json or --json"));
    }
    let format = match &args.out {
        Some(out) => match out
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            Some(f @ ("svg" | "png" | "json")) => Some(f.to_string()),
            _ => {
                return Err(input(format!(
                    "{}: field `--out`: unsupported format; use .svg, .png or .json",
                    out.display()
                )));
            }
        },
        None => None,
    };
    if args.solve {
        let (solution, _) = solve_scene(&scene, &scene.solver)?;
        scene.params = solution.state.params;
    }
    let problem = scene.problem();
    let cam = scene.camera.position();
    let mut paths = Vec::new();
    for i in 0..problem.pairs.len() {
        let path = problem
            .trace_pair::<f64>(&scene.params, i)
            .map_err(|e| runtime(format!("pair {i}: {e}")))?;
        paths.push(PathJson {
            kind: "light",
            pair: Some(i),
            points: path.points().iter().map(|p| [p.x, p.y, p.z]).collect(),
            elevation_deg: None,
            bend_arcmin: None,
        });
        paths.push(PathJson {
            kind: "sight",
            pair: Some(i),
            points: vec![scene.camera.position, problem.pairs[i].destination],
            elevation_deg: None,
            bend_arcmin: None,
        });
    }
    let reach = problem
        .pairs
        .iter()
        .map(|p| {
            (p.destination() - cam)
                .norm()
                .max((p.source() - cam).norm())
        })
        .fold(0.0, f64::max);
    let fan_settings = if args.to_space {
        let reach = TO_SPACE_M * 3.0;
        mirage_core::path::TraceSettings {
            s_max_m: TO_SPACE_M,
            // Adaptive steps whatever the scene integrates with: in thin air they grow long.
            integrator: mirage_core::path::Integrator::DormandPrince {
                tolerance: match scene.settings.integrator {
                    mirage_core::path::Integrator::DormandPrince { tolerance, .. } => tolerance,
                    mirage_core::path::Integrator::Rk4 { .. } => 1e-8,
                },
                max_step_m: TO_SPACE_M / 10.0,
                max_steps: 1_000_000,
            },
            bounds: mirage_core::path::Bounds {
                min: [-reach; 3],
                max: [reach; 3],
            },
            ..scene.settings
        }
    } else {
        mirage_core::path::TraceSettings {
            s_max_m: if reach > 0.0 { 1.3 * reach } else { 3000.0 },
            ..scene.settings
        }
    };
    let up = scene.field.earth.up(&cam);
    for k in 0..args.rays {
        let py = scene.camera.height as f64 * (k as f64 + 0.5) / args.rays as f64;
        let dir = scene.camera.direction(0.5 * scene.camera.width as f64, py);
        if let Ok(path) = trace_path::<f64>(&scene.field, &scene.params, &cam, &dir, &fan_settings)
        {
            let last = path.samples.last().map_or(dir, |s| s.tangent());
            paths.push(PathJson {
                kind: "fan",
                pair: None,
                points: path.points().iter().map(|p| [p.x, p.y, p.z]).collect(),
                elevation_deg: Some(dir.dot(&up).clamp(-1.0, 1.0).asin().to_degrees()),
                bend_arcmin: Some(last.angle(&dir).to_degrees() * 60.0),
            });
        }
    }
    let earth = scene.field.earth;
    let heights: Vec<f64> = paths
        .iter()
        .flat_map(|p| p.points.iter().map(|q| earth.altitude(&Vector3::from(*q))))
        .collect();
    let (hmin, hmax) = heights.iter().fold(
        (
            if scene.settings.ground {
                0.0
            } else {
                f64::INFINITY
            },
            f64::NEG_INFINITY,
        ),
        |a, &h| (a.0.min(h), a.1.max(h)),
    );
    let profile: Vec<[f64; 2]> = (0..=200)
        .map(|i| {
            let h = hmin + (hmax - hmin) * i as f64 / 200.0;
            [h, scene.field.altitude_index(&scene.params, h).0]
        })
        .collect();
    let temperature = profile
        .iter()
        .filter_map(|&[h, _]| Some([h, scene.field.temperature(&scene.params, h)?]))
        .collect();
    let data = TraceJson {
        scene: &name,
        params: named_params(&scene, &scene.params),
        paths,
        profile,
        temperature,
    };
    let json = || serde_json::to_string_pretty(&data).map_err(runtime);
    if args.json {
        println!("{}", json()?);
    }
    if let (Some(out), Some(format)) = (&args.out, format) {
        let bytes = match format.as_str() {
            "json" => json()?.into_bytes(),
            f => {
                let svg = plot::svg(&side_view(&data, &scene, &name, args.to_space));
                if f == "svg" {
                    svg.into_bytes()
                } else {
                    plot::png(&svg).map_err(runtime)?
                }
            }
        };
        write_atomic(out, &bytes)?;
    }
    Ok(ExitCode::SUCCESS)
}

fn side_view(data: &TraceJson, scene: &Scene, name: &str, frame_fan: bool) -> plot::View {
    let cam = scene.camera.position();
    let earth = scene.field.earth;
    // Distance out along the ground and height above it: over a sphere the arc of the central
    // angle and the altitude, where a straight line of sight curves up away from the ground.
    let flat = |p: &[f64; 3]| {
        let x = Vector3::from(*p);
        [earth.distance_along(&cam, &x), earth.altitude(&x)]
    };
    let series = data
        .paths
        .iter()
        .map(|p| {
            let kind = match p.kind {
                "light" => plot::Kind::Light,
                "sight" => plot::Kind::Sight,
                _ => plot::Kind::Fan,
            };
            let points: Vec<[f64; 2]> = match (kind, earth, &p.points[..]) {
                (plot::Kind::Sight, Earth::Sphere { .. }, [a, b]) => (0..=64)
                    .map(|k| {
                        let t = k as f64 / 64.0;
                        flat(&[0, 1, 2].map(|i| a[i] + t * (b[i] - a[i])))
                    })
                    .collect(),
                _ => p.points.iter().map(flat).collect(),
            };
            plot::Series { kind, points }
        })
        .collect();
    plot::View {
        title: format!("{name} — model {}", scene.field.model.name()),
        series,
        destinations: scene
            .pairs
            .iter()
            .map(|p| flat(&p.pair.destination))
            .collect(),
        sources: scene.pairs.iter().map(|p| flat(&p.pair.source)).collect(),
        profile: if scene.field.is_stratified() || !data.profile.is_empty() {
            data.profile.clone()
        } else {
            Vec::new()
        },
        temperature: data.temperature.clone(),
        frame_fan,
        ground: scene.settings.ground,
        round: earth != Earth::Flat,
    }
}
