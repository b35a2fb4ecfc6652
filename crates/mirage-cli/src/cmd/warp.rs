//! `mirage warp`: an STMap applied to a plate, bilinearly.

use super::{Failure, input};
use mirage_core::scene::ViewTransform;
use mirage_render::image_io;
use mirage_render::output::{ImageFormat, write_image};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct WarpArgs {
    /// The image to warp: PNG, JPEG or EXR.
    pub plate: PathBuf,
    /// The STMap: a float OpenEXR (R = u, G = v, A = 0 marks undefined pixels), as
    /// `mirage render --aov stmap` writes it, of the plate's size.
    #[arg(long)]
    pub stmap: PathBuf,
    /// Output: .png or .exr, of the STMap's size.
    #[arg(long)]
    pub out: PathBuf,
    /// Accept an STMap of another size than the plate: the plate is sampled at the map's
    /// normalized positions, and the output has the map's size.
    #[arg(long)]
    pub resample: bool,
}

pub fn run(args: WarpArgs) -> Result<ExitCode, Failure> {
    ImageFormat::of(&args.out, "--out")?;
    mirage_render::files::check_writable(&args.out, "--out")?;
    let plate = image_io::read_image(&args.plate)?;
    let map = image_io::read_stmap(&args.stmap)?;
    if let Some(why) = mirage_render::warp::not_an_stmap(&map) {
        return Err(input(format!(
            "{}: field `--stmap`: not an STMap: {why}",
            args.stmap.display()
        )));
    }
    if let Some(why) = mirage_render::warp::size_mismatch(&plate, &map).filter(|_| !args.resample) {
        return Err(input(format!(
            "{}: field `--stmap`: {why} (--resample; the plate is {})",
            args.stmap.display(),
            args.plate.display(),
        )));
    }
    let (warped, _) = mirage_render::warp::warp(&plate, &map);
    // A plate goes out as it came in: no view transform.
    write_image(&args.out, &warped, "--out", ViewTransform::Standard)?;
    eprintln!("mirage: wrote {}", args.out.display());
    Ok(ExitCode::SUCCESS)
}
