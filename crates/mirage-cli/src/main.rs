//! `mirage`: solve and trace mirage scenes from the command line.
//!
//! Exit codes: 0 success; 1 an output could not be written or another runtime failure;
//! 2 bad input (scene, parameter file, profile CSV or arguments), with the file, line and
//! field named; 3 the solve finished but some pair is not met (the report says which and why).
//!
//! By default the binary has no GUI or GPU libraries; cargo feature `gpu` adds `render --gpu`
//! and `edit` the interactive editor with it (`cargo install --path crates/mirage-cli
//! --features edit`).
//!
//! Crates: `clap` (derive) for arguments, `serde_json` for the solution files, `resvg` to
//! rasterize the SVG trace view to PNG. Outputs are written through
//! `mirage_render::output` (atomic).

mod cmd;
mod plot;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Direct mirages: solve point pairs for a refractive-index field, trace its light paths,
/// render them.
#[derive(Parser)]
#[command(
    name = "mirage",
    version,
    after_help = "Exit codes: 0 ok, 1 runtime/output failure, 2 bad input, 3 some pair not met.\nWithout SCENE the built-in cold-sea superior mirage scene is used; built-in scenes: builtin:road, builtin:sea, builtin:fata-morgana, builtin:flat, builtin:hull-down, builtin:sunset."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Find the field parameters that bend each pair's line of sight through its source.
    Solve(cmd::solve::SolveArgs),
    /// Draw the light paths: side view with markers and the n(h) profile.
    Trace(cmd::trace::TraceArgs),
    /// Render the scene's view with curved (or straight) rays to PNG or EXR. Coordinates:
    /// right-handed, y up; +x is image-left for a camera looking down +z (docs/scene-file.md,
    /// "Coordinates").
    Render(cmd::render::RenderArgs),
    /// Open the interactive editor on a scene (a built-in demo when omitted).
    Edit(cmd::edit::EditArgs),
    /// Solve and render every built-in demo (straight, curved, with markers) with an index page.
    Demo(cmd::demo::DemoArgs),
    /// Write the scene's world — geometry, a ground patch, the camera, the sun — as one binary
    /// glTF (`.glb`) that Blender opens.
    Export(cmd::export::ExportArgs),
    /// Apply an STMap to an image (a plate), bilinearly.
    Warp(cmd::warp::WarpArgs),
}

fn main() -> ExitCode {
    let result = match Cli::parse().command {
        Command::Solve(args) => cmd::solve::run(args),
        Command::Trace(args) => cmd::trace::run(args),
        Command::Render(args) => cmd::render::run(args),
        Command::Edit(args) => cmd::edit::run(args),
        Command::Demo(args) => cmd::demo::run(args),
        Command::Export(args) => cmd::export::run(args),
        Command::Warp(args) => cmd::warp::run(args),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("mirage: error: {}", e.message);
            ExitCode::from(e.code)
        }
    }
}
