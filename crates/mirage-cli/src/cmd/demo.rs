//! `mirage demo`: every built-in demo solved and rendered (straight, curved, with markers, the
//! shimmer animated), the rising ship's keyed sequence animated, with an index page.

use super::render::{DEFAULT_TIME_LIMIT_S, check_size, markers, refused, render_job};
use super::{Failure, input, runtime, solve_scene};
use mirage_core::scene::Scene;
use mirage_render::files::write_atomic;
use mirage_render::output::{FrameFiles, ImageFormat, write_frame};
use mirage_render::scene_world::world;
use mirage_render::shot::{Request, Shot};
use mirage_render::world::World;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Frames of a demo's shimmer animation.
const ANIMATION_FRAMES: i64 = 16;

/// The keyed sequence the demo animates: a ship rising into a looming image.
const RISING: &str = include_str!("../../../../examples/sea-rising.toml");

/// The rising ship solved as a sequence over its 48 frames and every other frame rendered at
/// a quarter of `size` (one sample a pixel) into an animated PNG; the index's caption.
fn rising_animation(size: (Option<u32>, Option<u32>), out: &Path) -> Result<String, Failure> {
    let scene = Scene::parse(RISING, "examples/sea-rising.toml", Path::new(".")).map_err(input)?;
    let t0 = std::time::Instant::now();
    let solved =
        mirage_core::sequence::solve_frames(&scene, "sea-rising", 1..=48).map_err(runtime)?;
    let solve_ms = t0.elapsed().as_secs_f64() * 1e3;
    let world = world(&scene).map_err(input)?;
    let mut shot = quarter_shot(scene, size, 1)?;
    shot.fields = (solved.iter())
        .filter_map(|s| Some((s.report.frame?, s.params.clone())))
        .collect();
    let mut frames = Vec::new();
    for f in (1..=48).step_by(2) {
        let job = shot.frame(Some(f));
        frames.push(render_job(&world, &job, "rising", DEFAULT_TIME_LIMIT_S)?.color);
    }
    let small = shot.frame(None).camera;
    let scene = &shot.scene;
    mirage_render::image_io::write_apng(
        out,
        small.width as usize,
        small.height as usize,
        &frames,
        scene.geometry.fps / 2.0,
        world.view,
    )?;
    let met = solved.iter().filter(|s| s.report.converged).count();
    Ok(format!(
        "rising: a ship rising into a looming image, one keyed pair over 48 frames solved as a sequence ({met}/48 met, {solve_ms:.0} ms)"
    ))
}

/// The curved view of `scene`'s shimmer over [`ANIMATION_FRAMES`] frames at its fps, at a
/// quarter of the size `size` gives the main camera and two samples a pixel, as an animated
/// PNG.
fn shimmer_animation(
    world: &World,
    scene: &Scene,
    size: (Option<u32>, Option<u32>),
    out: &Path,
) -> Result<(), Failure> {
    let shot = quarter_shot(scene.clone(), size, 2)?;
    let mut frames = Vec::new();
    for f in 0..ANIMATION_FRAMES {
        let job = shot.frame(Some(f));
        frames.push(render_job(world, &job, "shimmer", DEFAULT_TIME_LIMIT_S)?.color);
    }
    let small = shot.frame(None).camera;
    Ok(mirage_render::image_io::write_apng(
        out,
        small.width as usize,
        small.height as usize,
        &frames,
        scene.geometry.fps,
        world.view,
    )?)
}

/// `scene` at a quarter of the size `size` gives its main camera, `spp` samples a pixel.
fn quarter_shot(scene: Scene, size: (Option<u32>, Option<u32>), spp: u32) -> Result<Shot, Failure> {
    let full = scene.camera.sized(size.0, size.1);
    let request = Request {
        width: Some((full.width / 4).max(1)),
        height: Some((full.height / 4).max(1)),
        spp: Some(spp),
        ..Request::default()
    };
    Shot::new(scene, &request).map_err(refused)
}

#[derive(clap::Args)]
pub struct DemoArgs {
    /// Output folder.
    #[arg(long, default_value = "mirage-demo")]
    pub out: PathBuf,
    /// Image width in pixels; alone, the height follows each demo's aspect ratio.
    #[arg(long)]
    pub width: Option<u32>,
    /// Image height in pixels; alone, the width follows each demo's aspect ratio.
    #[arg(long)]
    pub height: Option<u32>,
}

pub fn run(args: DemoArgs) -> Result<ExitCode, Failure> {
    check_size(args.width, args.height)?;
    std::fs::create_dir_all(&args.out)
        .map_err(|e| runtime(format!("{}: {e}", args.out.display())))?;
    let mut html = String::from(
        "<!doctype html><meta charset=utf-8><title>mirage demos</title><style>body{font-family:sans-serif;margin:2em}img{width:32%;margin-right:1%}</style><h1>mirage demos</h1>\n",
    );
    let mut md = String::from("# mirage demos\n\n");
    for name in mirage_render::demo::names() {
        let Some(scene) = mirage_render::demo::scene(name) else {
            continue;
        };
        demo_entry(name, scene, &args, (&mut html, &mut md))?;
    }
    // The plate demo: the shipped photograph warped, before and after.
    let plate = mirage_render::demo::plate_scene(&args.out).map_err(input)?;
    demo_entry("plate", plate, &args, (&mut html, &mut md))?;
    let caption = rising_animation((args.width, args.height), &args.out.join("rising.png"))?;
    eprintln!("mirage demo: {caption}");
    html += &format!("<h2>{caption}</h2><p><img src=\"rising.png\" alt=\"rising.png\"></p>\n");
    md += &format!("## {caption}\n\n![rising.png](rising.png)\n\n");
    write_atomic(&args.out.join("index.html"), html.as_bytes())?;
    write_atomic(&args.out.join("index.md"), md.as_bytes())?;
    eprintln!(
        "mirage demo: wrote {}",
        args.out.join("index.html").display()
    );
    Ok(ExitCode::SUCCESS)
}

/// One demo's solve and renders into `args.out`, and its section of the index pages.
fn demo_entry(
    name: &str,
    mut scene: Scene,
    args: &DemoArgs,
    (html, md): (&mut String, &mut String),
) -> Result<(), Failure> {
    let solved = solve_scene(&scene, name, &scene.solver)?;
    let solve_ms = solved.report.solve_ms;
    let residual = solved.report.max_residual_m;
    solved.apply(&mut scene);
    let world = world(&scene).map_err(input)?;
    let look = |straight: bool| {
        let request = Request {
            width: args.width,
            height: args.height,
            straight,
            ..Request::default()
        };
        Shot::new(scene.clone(), &request).map_err(refused)
    };
    let straight_shot = look(true)?.frame(None);
    let camera = straight_shot.camera;
    let marks = markers(&scene);
    let straight = render_job(
        &world,
        &straight_shot,
        &format!("{name} straight"),
        DEFAULT_TIME_LIMIT_S,
    )?;
    let curved_shot = look(false)?.frame(None);
    let curved = render_job(
        &world,
        &curved_shot,
        &format!("{name} curved"),
        DEFAULT_TIME_LIMIT_S,
    )?;
    let mut files = vec![
        format!("{name}-straight.png"),
        format!("{name}-curved.png"),
        format!("{name}-overlay.png"),
    ];
    if scene.field.turbulence.is_some() {
        files.push(format!("{name}-shimmer.png"));
        shimmer_animation(
            &world,
            &scene,
            (args.width, args.height),
            &args.out.join(&files[3]),
        )?;
    }
    let png = FrameFiles::plain(ImageFormat::Png);
    write_frame(&straight, &args.out.join(&files[0]), png, None)?;
    write_frame(&curved, &args.out.join(&files[1]), png, None)?;
    write_frame(
        &curved,
        &args.out.join(&files[2]),
        png,
        Some((&camera, &marks)),
    )?;
    eprintln!(
        "mirage demo: {name}: solved in {solve_ms:.1} ms (worst pair {residual:.1e} m), rendered {}×{}",
        camera.width, camera.height
    );
    let caption = format!(
        "{name}: {} pairs, worst residual {residual:.1e} m, solved in {solve_ms:.1} ms",
        scene.pairs.len()
    );
    index_section(&caption, &files, (html, md));
    Ok(())
}

/// A demo's section of the index pages: its caption over its pictures `files`.
fn index_section(caption: &str, files: &[String], (html, md): (&mut String, &mut String)) {
    *html += &format!(
        "<h2>{caption}</h2><p>straight · curved · curved with markers{}</p><p>{}</p>\n",
        if files.len() > 3 {
            " · the shimmer, animated"
        } else {
            ""
        },
        files
            .iter()
            .map(|f| format!("<img src=\"{f}\" alt=\"{f}\">"))
            .collect::<String>()
    );
    *md += &format!(
        "## {caption}\n\n| straight | curved | with markers |{} \n|---|---|---|{}\n| {} |\n\n",
        if files.len() > 3 { " shimmer |" } else { "" },
        if files.len() > 3 { "---|" } else { "" },
        files
            .iter()
            .map(|f| format!("![{f}]({f})"))
            .collect::<Vec<_>>()
            .join(" | ")
    );
}
