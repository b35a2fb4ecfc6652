//! `mirage`: solve and trace mirage scenes from the command line.
//!
//! Exit codes: 0 success; 1 an output could not be written or another runtime failure;
//! 2 bad input (scene, parameter file, profile CSV or arguments), with the file, line and
//! field named; 3 the solve finished but some pair is not met (the report says which and why).
//!
//! Cargo feature `edit` (default) links the interactive editor; without it the binary has
//! no GUI or GPU libraries (`cargo install --path crates/mirage-cli --no-default-features`).
//!
//! Crates: `clap` (derive) for arguments, `serde_json` for the solution files, `resvg` to
//! rasterize the SVG trace view to PNG. Outputs are written through
//! `mirage_render::output` (atomic).

mod plot;
mod render_cmd;
mod run;

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

/// Direct mirages: solve point pairs for a refractive-index field, trace its light paths.
#[derive(Parser)]
#[command(
    name = "mirage",
    version,
    after_help = "Exit codes: 0 ok, 1 runtime/output failure, 2 bad input, 3 some pair not met.\nWithout SCENE the built-in cold-sea superior mirage scene is used."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Find the field parameters that bend each pair's line of sight through its source.
    Solve(run::SolveArgs),
    /// Draw the light paths: side view with markers and the n(h) profile.
    Trace(run::TraceArgs),
    /// Render the scene's view with curved (or straight) rays to PNG or EXR.
    Render(render_cmd::RenderArgs),
    /// Open the interactive editor on a scene (a built-in demo when omitted).
    Edit {
        /// Scene file (TOML) or `builtin:NAME`; default `builtin:sea`.
        scene: Option<PathBuf>,
    },
    /// Solve and render every built-in demo (straight, curved, with markers) with an index page.
    Demo {
        /// Output folder.
        #[arg(long, default_value = "mirage-demo")]
        out: PathBuf,
        /// Image width in pixels; alone, the height follows each demo's aspect ratio.
        #[arg(long)]
        width: Option<u32>,
        /// Image height in pixels; alone, the width follows each demo's aspect ratio.
        #[arg(long)]
        height: Option<u32>,
    },
    /// Write the scene's world — geometry, a ground patch, the camera, the sun — as one binary
    /// glTF (`.glb`) that Blender opens.
    Export {
        /// Scene file (TOML) or `builtin:NAME`.
        scene: PathBuf,
        /// Output: a `.glb` file.
        #[arg(long)]
        out: PathBuf,
    },
    /// Apply an STMap to an image (a plate), bilinearly.
    Warp {
        /// The image to warp: PNG, JPEG or EXR.
        plate: PathBuf,
        /// The STMap: EXR (A = 0 marks undefined pixels) or PNG.
        #[arg(long)]
        stmap: PathBuf,
        /// Output: .png or .exr.
        #[arg(long)]
        out: PathBuf,
    },
}

#[cfg(feature = "edit")]
fn edit(scene: Option<PathBuf>) -> Result<ExitCode, run::Failure> {
    let scene = scene.or_else(|| Some(PathBuf::from("builtin:sea")));
    run::load_scene(&scene, &None).and_then(|(s, _)| {
        let path = scene.filter(|p| !p.to_string_lossy().starts_with("builtin:"));
        mirage_edit::run(s, path)
            .map(|_| ExitCode::SUCCESS)
            .map_err(|e| match e {
                mirage_edit::EditError::Scene(e) => run::input(e),
                e => run::runtime(e),
            })
    })
}

#[cfg(not(feature = "edit"))]
fn edit(_: Option<PathBuf>) -> Result<ExitCode, run::Failure> {
    Err(run::input(
        "this mirage was built without the editor (cargo feature `edit`); rebuild with default features",
    ))
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Solve(args) => run::solve(args),
        Command::Trace(args) => run::trace(args),
        Command::Render(args) => render_cmd::render(args),
        Command::Demo { out, width, height } => {
            render_cmd::demo(render_cmd::DemoArgs { out, width, height })
        }
        Command::Warp { plate, stmap, out } => render_cmd::warp(&plate, &stmap, &out),
        Command::Export { scene, out } => render_cmd::export(&scene, &out),
        Command::Edit { scene } => edit(scene),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("mirage: error: {}", e.message);
            ExitCode::from(e.code)
        }
    }
}
