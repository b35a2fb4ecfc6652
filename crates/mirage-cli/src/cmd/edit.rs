//! `mirage edit`: the interactive editor, where the binary is built with it (cargo feature
//! `edit`).

use super::{Failure, SceneArg};
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct EditArgs {
    /// Scene file (TOML) or `builtin:NAME`; default `builtin:sea`.
    pub scene: Option<SceneArg>,
}

#[cfg(feature = "edit")]
pub fn run(args: EditArgs) -> Result<ExitCode, Failure> {
    let arg = args.scene.unwrap_or(SceneArg::Builtin("sea"));
    let (scene, _) = super::load_scene(Some(&arg), None)?;
    mirage_edit::run(scene, arg.file().map(std::path::Path::to_path_buf))
        .map(|_| ExitCode::SUCCESS)
        .map_err(|e| match e {
            mirage_edit::EditError::Scene(e) => super::input(e),
            e => super::runtime(e),
        })
}

#[cfg(not(feature = "edit"))]
pub fn run(_: EditArgs) -> Result<ExitCode, Failure> {
    Err(super::input(
        "this mirage was built without the editor; build it with the cargo feature `edit`: \
         cargo install --path crates/mirage-cli --features edit",
    ))
}
