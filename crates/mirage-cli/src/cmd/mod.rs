//! The subcommands, one module each, and what they share: the scene argument, failures with
//! their exit codes, and the solve with its per-pair report. A command is thin over the
//! libraries: no function here is longer than a screen (`clippy::too_many_lines`, 80).
#![warn(clippy::too_many_lines)]

pub mod demo;
pub mod edit;
pub mod export;
pub mod render;
pub mod solve;
pub mod trace;
pub mod warp;

use mirage_core::report::ReportError;
pub use mirage_core::report::{Solved, UNMET, named_params, print_report};
use mirage_core::scene::Scene;
use mirage_core::solver::SolveOptions;
use std::path::{Path, PathBuf};
use std::str::FromStr;

/// The built-in default scene.
pub const DEFAULT_SCENE: &str = include_str!("../../../../examples/sea-superior.toml");

/// A failure with its exit code.
pub struct Failure {
    pub code: u8,
    pub message: String,
}

impl From<mirage_render::files::FileError> for Failure {
    /// A bad input file exits 2, a failed write 1.
    fn from(e: mirage_render::files::FileError) -> Failure {
        if e.is_input() { input(e) } else { runtime(e) }
    }
}

/// Bad input: exit code 2.
pub fn input(message: impl ToString) -> Failure {
    Failure {
        code: 2,
        message: message.to_string(),
    }
}

/// A runtime or output failure: exit code 1.
pub fn runtime(message: impl ToString) -> Failure {
    Failure {
        code: 1,
        message: message.to_string(),
    }
}

/// A scene named on the command line: a TOML file, or `builtin:NAME` (checked against the
/// demos' names when the arguments are parsed).
#[derive(Clone, Debug)]
pub enum SceneArg {
    Builtin(&'static str),
    File(PathBuf),
}

impl FromStr for SceneArg {
    type Err = String;

    fn from_str(s: &str) -> Result<SceneArg, String> {
        let Some(name) = s.strip_prefix("builtin:") else {
            return Ok(SceneArg::File(PathBuf::from(s)));
        };
        mirage_render::demo::names()
            .find(|n| *n == name)
            .map(SceneArg::Builtin)
            .ok_or_else(|| {
                let names: Vec<&str> = mirage_render::demo::names().collect();
                format!("no built-in scene `{name}`; there are {}", names.join(", "))
            })
    }
}

impl SceneArg {
    /// The scene file, where it is one (the editor saves back to it).
    #[cfg(feature = "edit")]
    pub fn file(&self) -> Option<&Path> {
        match self {
            SceneArg::File(p) => Some(p),
            SceneArg::Builtin(_) => None,
        }
    }
}

/// The scene of `arg` (the built-in default scene when `None`) and its name for reports, with
/// the parameters of a saved solution `params` set where given.
pub fn load_scene(
    arg: Option<&SceneArg>,
    params: Option<&Path>,
) -> Result<(Scene, String), Failure> {
    let (mut scene, name) = match arg {
        Some(SceneArg::Builtin(name)) => {
            let scene = mirage_render::demo::scene(name)
                .ok_or_else(|| input(format!("no built-in scene `{name}`")))?;
            (scene, format!("built-in {name}"))
        }
        Some(SceneArg::File(p)) => (Scene::load(p).map_err(input)?, p.display().to_string()),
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
        let text = std::fs::read_to_string(file)
            .map_err(|e| input(format!("{}: cannot read: {e}", file.display())))?;
        let values = mirage_core::scene::params_from_json(&text, &file.display().to_string())
            .map_err(input)?;
        scene
            .set_params(&values, &file.display().to_string())
            .map_err(input)?;
    }
    Ok((scene, name))
}

/// Solves `scene` (called `name` in the report) with `options`
/// ([`mirage_core::report::solve_scene`]): a solve that cannot start is bad input, a
/// non-finite result a runtime failure.
pub fn solve_scene(scene: &Scene, name: &str, options: &SolveOptions) -> Result<Solved, Failure> {
    mirage_core::report::solve_scene(scene, name, options).map_err(unsolved)
}

/// Writes to stdout by `write`; a reader that has gone (`mirage solve --json | head`) ends
/// the output quietly rather than as a failure.
pub fn to_stdout(
    write: impl FnOnce(&mut dyn std::io::Write) -> std::io::Result<()>,
) -> Result<(), Failure> {
    let mut out = std::io::stdout().lock();
    match write(&mut out).and_then(|()| std::io::Write::flush(&mut out)) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(runtime(e)),
        _ => Ok(()),
    }
}

/// A solve that gave no report: bad input where it could not start, else a runtime failure.
pub fn unsolved(e: ReportError) -> Failure {
    match e {
        ReportError::Solve(e) => input(e),
        ReportError::NonFinite => runtime(e),
    }
}

/// Solves `scene` for a command that then draws it (`trace --solve`, `render --solve`): the
/// report goes to stderr, and whether every pair is met comes back.
pub fn solve_for_output(scene: &mut Scene, name: &str) -> Result<bool, Failure> {
    let solved = solve_scene(scene, name, &scene.solver)?;
    print_report(&solved.report, &mut std::io::stderr()).map_err(runtime)?;
    solved.apply(scene);
    Ok(solved.report.converged)
}

/// `A-B` or `A`, with `A ≤ B`.
pub(super) fn parse_frames(s: &str) -> Result<(i64, i64), Failure> {
    let bad = |why: &str| {
        input(format!(
            "field `--frames`: `{s}` {why}; write A-B with A ≤ B, e.g. 1-48"
        ))
    };
    // A leading `-` is a negative first frame (`--frames=-3-2`), not the separator.
    let split = s
        .char_indices()
        .skip(1)
        .find(|&(_, c)| c == '-')
        .map(|(i, _)| (&s[..i], &s[i + 1..]));
    let (a, b) = match split {
        Some((a, b)) => (
            a.trim().parse::<i64>().map_err(|_| bad("is not a range"))?,
            b.trim().parse::<i64>().map_err(|_| bad("is not a range"))?,
        ),
        None => {
            let a = s
                .trim()
                .parse::<i64>()
                .map_err(|_| bad("is not a frame number"))?;
            (a, a)
        }
    };
    if a > b {
        return Err(bad("runs backwards"));
    }
    if b - a > 1_000_000 {
        return Err(bad("is absurdly long"));
    }
    Ok((a, b))
}
