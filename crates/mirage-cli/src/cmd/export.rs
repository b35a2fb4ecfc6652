//! `mirage export`: the scene's world as one binary glTF that Blender opens.

use super::{Failure, SceneArg, input, load_scene};
use mirage_render::scene_world::world;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct ExportArgs {
    /// Scene file (TOML) or `builtin:NAME`.
    pub scene: SceneArg,
    /// Output: a `.glb` file.
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run(args: ExportArgs) -> Result<ExitCode, Failure> {
    let out = &args.out;
    mirage_render::files::check_writable(out, "--out")?;
    let is_glb = out
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("glb"));
    if !is_glb {
        return Err(input(format!(
            "{}: field `--out`: export writes binary glTF; name the file .glb",
            out.display()
        )));
    }
    let (scene, _) = load_scene(Some(&args.scene), None)?;
    let world = world(&scene).map_err(input)?;
    mirage_render::export::write_glb(out, &world, &scene.camera)?;
    eprintln!(
        "mirage: wrote {} ({} triangles, the camera and the sun)",
        out.display(),
        world.mesh.triangles.len()
    );
    Ok(ExitCode::SUCCESS)
}
