//! `render`, `demo` and `warp`: images of scenes, the built-in demos, STMaps applied to plates.

use crate::run::{Failure, input, load_scene, runtime, solve_scene};
use indicatif::{ProgressBar, ProgressStyle};
use mirage_core::camera::Camera;
use mirage_core::scene::{MAX_SPP, Scene, ViewTransform};
use mirage_render::image_io;
use mirage_render::image_io::ExrOptions;
use mirage_render::output::{
    FrameFiles, ImageFormat, frame_path, write_atomic, write_frame, write_image,
};
use mirage_render::overlay::Marker;
use mirage_render::render::{
    Aovs, DEFAULT_SPP, Frame, RGB_WAVELENGTHS_NM, Renderer, combine_channels,
};
use mirage_render::scene_world::world;
use mirage_render::world::World;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

#[derive(clap::Args)]
pub struct RenderArgs {
    /// Scene file (TOML) or `builtin:NAME` (road, sea, fata-morgana, flat).
    pub scene: PathBuf,
    /// Parameters from a saved solution (else the scene's own).
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// Solve the scene first and render the solution.
    #[arg(long, conflicts_with = "params")]
    pub solve: bool,
    /// Image width in pixels; alone, the height follows the scene's aspect ratio.
    #[arg(long)]
    pub width: Option<u32>,
    /// Image height in pixels; alone, the width follows the scene's aspect ratio.
    #[arg(long)]
    pub height: Option<u32>,
    /// Output image: .png (8-bit sRGB) or .exr (linear float). With --frames, `####` in the
    /// name becomes the frame number.
    #[arg(long)]
    pub out: PathBuf,
    /// Straight rays (no refraction), for comparison.
    #[arg(long)]
    pub straight: bool,
    /// Extra planes, comma-separated: depth, stmap (written as NAME.depth.exr, NAME.stmap.exr).
    #[arg(long, value_delimiter = ',')]
    pub aov: Vec<String>,
    /// Draw the pair markers (thesis Table 6.1) into the image (PNG only).
    #[arg(long)]
    pub overlay: bool,
    /// Render from the named camera (`main` is [camera]).
    #[arg(long)]
    pub camera: Option<String>,
    /// Render frames A-B of the scene's camera path, one file per frame.
    #[arg(long)]
    pub frames: Option<String>,
    /// Render on the GPU (the straight view rasterized, the curved rays marched over its
    /// depth buffer; 8-bit colour): much faster on a real GPU, but a curved ray shows only what
    /// the straight view also sees.
    #[arg(long)]
    pub gpu: bool,
    /// Trace red, green and blue at their own wavelengths (612, 550, 465 nm), for the coloured
    /// fringes of a mirage's edge; needs a model whose index depends on the wavelength
    /// (`standard`). CPU only.
    #[arg(long, conflicts_with = "gpu")]
    pub dispersion: bool,
    /// Give up on a frame that takes longer than this (seconds): an absurd scene or size
    /// fails with exit code 2 instead of running for hours.
    #[arg(long, default_value_t = DEFAULT_TIME_LIMIT_S, value_parser = positive_s)]
    pub time_limit_s: f64,
    /// Write one multi-layer EXR (beauty `R G B A`, `depth.Z`, `stmap.R G B A`) instead of
    /// separate plane files; implies `--aov depth,stmap`. EXR output only.
    #[arg(long)]
    pub exr_layers: bool,
    /// Store EXR channels as 16-bit half floats (EXR output only).
    #[arg(long)]
    pub half: bool,
    /// Samples per pixel, stratified (else `[render] spp`, else 4); the GPU takes one.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=MAX_SPP as i64))]
    pub spp: Option<u32>,
}

/// How long one frame may take by default, seconds.
pub const DEFAULT_TIME_LIMIT_S: f64 = 1800.0;

/// A `--time-limit-s` value: a finite positive number of seconds.
fn positive_s(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 && v < 1e9 => Ok(v),
        _ => Err(format!("`{s}` is not a positive number of seconds")),
    }
}

/// Where frames are rendered.
enum Backend {
    Cpu,
    #[cfg(feature = "gpu")]
    Gpu(Box<mirage_gpu::GpuRenderer>),
}

impl Backend {
    /// The GPU with `world` on it where `gpu` asks for it, else the CPU.
    fn new(gpu: bool, world: &World) -> Result<Backend, Failure> {
        if !gpu {
            return Ok(Backend::Cpu);
        }
        #[cfg(feature = "gpu")]
        {
            let gpu = mirage_gpu::Gpu::new().map_err(runtime)?;
            eprintln!("mirage: GPU {}", gpu.describe());
            let renderer = mirage_gpu::GpuRenderer::new(gpu, world).map_err(runtime)?;
            Ok(Backend::Gpu(Box::new(renderer)))
        }
        #[cfg(not(feature = "gpu"))]
        {
            let _ = world;
            Err(input(
                "field `--gpu`: this mirage was built without the GPU renderer (cargo feature `gpu`)",
            ))
        }
    }

    fn render(&mut self, world: &World, scene: &Scene, view: View) -> Result<Frame, Failure> {
        match self {
            Backend::Cpu => render_view(world, scene, view),
            #[cfg(feature = "gpu")]
            Backend::Gpu(r) => r
                .render(scene, view.camera, view.straight, view.aovs)
                .map_err(|e| match e {
                    mirage_gpu::GpuError::Unsupported(_) => {
                        input(format!("field `--gpu`: {e}; render without --gpu"))
                    }
                    e => runtime(e),
                }),
        }
    }
}

const MAX_SIZE: u32 = 16_384;

/// `A-B` or `A`, with `A ≤ B`.
fn parse_frames(s: &str) -> Result<(i64, i64), Failure> {
    let bad = |why: &str| {
        input(format!(
            "field `--frames`: `{s}` {why}; write A-B with A ≤ B, e.g. 1-48"
        ))
    };
    let (a, b) = match s.split_once('-') {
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

fn progress_bar(len: u64, label: &str) -> ProgressBar {
    let bar = ProgressBar::new(len);
    bar.set_style(
        ProgressStyle::with_template("{prefix:>14} [{bar:40}] {pos}/{len} rows {elapsed}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar.set_prefix(label.to_string());
    bar
}

/// Renders one view on the CPU, with a progress bar, giving up after its time limit.
/// One frame to render: through `camera`, curved or `straight`, with its planes; `label`
/// names it in the progress bar, and `limit_s` is its time limit.
struct View<'a> {
    camera: Camera,
    straight: bool,
    /// Red, green and blue at their own wavelengths.
    dispersion: bool,
    aovs: Aovs,
    /// Samples per pixel (the CPU renderer's; the GPU takes one).
    spp: u32,
    /// The time shown, s (the waves'; the shimmer's is the scene's field's own).
    time_s: f64,
    label: &'a str,
    limit_s: f64,
}

fn render_view(world: &World, scene: &Scene, view: View) -> Result<Frame, Failure> {
    if view.dispersion && !view.straight {
        let mut frames = Vec::new();
        for nm in RGB_WAVELENGTHS_NM {
            let mut seen = scene.clone();
            seen.field = scene.field.at_wavelength(nm).ok_or_else(|| {
                input(format!(
                    "field `--dispersion`: model `{}` has no wavelength; use model \"standard\"",
                    scene.field.model.name()
                ))
            })?;
            let label = format!("{} {nm} nm", view.label);
            frames.push(render_view(
                world,
                &seen,
                View {
                    dispersion: false,
                    label: &label,
                    ..view
                },
            )?);
        }
        let [r, g, b]: [Frame; 3] = frames.try_into().map_err(|_| runtime("three channels"))?;
        return Ok(combine_channels([r, g, b]));
    }
    let View {
        camera,
        straight,
        aovs,
        spp,
        time_s,
        label,
        limit_s,
        ..
    } = view;
    let renderer = Renderer::of_scene(world, scene, camera, straight)
        .with_spp(spp)
        .with_time(time_s);
    let bar = progress_bar(camera.height as u64, label);
    let (cancel, done) = (AtomicBool::new(false), AtomicBool::new(false));
    let frame = std::thread::scope(|scope| {
        let watchdog = scope.spawn(|| {
            let deadline = Instant::now() + Duration::from_secs_f64(limit_s);
            while !done.load(Ordering::Relaxed) {
                let now = Instant::now();
                if now >= deadline {
                    cancel.store(true, Ordering::Relaxed);
                    return;
                }
                std::thread::park_timeout(deadline - now);
            }
        });
        let frame = renderer.render_unless(aovs, &|rows| bar.set_position(rows as u64), &cancel);
        done.store(true, Ordering::Relaxed);
        watchdog.thread().unpark();
        frame
    });
    bar.finish_and_clear();
    frame.ok_or_else(|| {
        input(format!(
            "field `--time-limit-s`: the {}×{} render of {label} ran past {limit_s} s; \
             give more with --time-limit-s, or render smaller",
            camera.width, camera.height
        ))
    })
}

fn markers(scene: &Scene) -> Vec<Marker> {
    let problem = scene.problem();
    (0..problem.pairs.len())
        .map(|i| {
            let source = problem.pairs[i].source();
            // The trace is drawn from the camera to its closest approach to the source.
            let path = problem
                .trace_pair::<f64>(&scene.params, i)
                .map(|p| {
                    let reach = mirage_core::pairs::closest_point(&p, &source).s_m;
                    p.samples
                        .iter()
                        .filter(|s| s.s_m <= reach)
                        .map(|s| s.x)
                        .collect()
                })
                .unwrap_or_default();
            Marker {
                path,
                source,
                destination: problem.pairs[i].destination(),
            }
        })
        .collect()
}

pub fn render(args: RenderArgs) -> Result<ExitCode, Failure> {
    let format = ImageFormat::of(&args.out, "--out")?;
    let mut aovs = Aovs::default();
    for a in args
        .aov
        .iter()
        .flat_map(|a| a.split(','))
        .map(str::trim)
        .filter(|a| !a.is_empty())
    {
        match a {
            "depth" => aovs.depth = true,
            "stmap" => aovs.stmap = true,
            other => {
                return Err(input(format!(
                    "field `--aov`: unknown plane `{other}`; use depth, stmap"
                )));
            }
        }
    }
    if args.overlay && format != ImageFormat::Png {
        return Err(input(
            "field `--overlay`: markers are drawn into 8-bit images; use a .png output",
        ));
    }
    for (set, name) in [(args.exr_layers, "--exr-layers"), (args.half, "--half")] {
        if set && format != ImageFormat::Exr {
            return Err(input(format!(
                "field `{name}`: applies to OpenEXR output; use a .exr output"
            )));
        }
    }
    if args.exr_layers {
        (aovs.depth, aovs.stmap) = (true, true);
    }
    let files = FrameFiles {
        format,
        exr: ExrOptions { half: args.half },
        layers: args.exr_layers,
    };
    check_size(args.width, args.height)?;
    let frames = args.frames.as_deref().map(parse_frames).transpose()?;
    let (mut scene, _) = load_scene(&Some(args.scene.clone()), &args.params)?;
    if args.gpu && args.spp.is_some_and(|n| n > 1) {
        return Err(input(
            "field `--spp`: the GPU renderer takes one sample per pixel; render without --gpu",
        ));
    }
    let spp = args.spp.or(scene.geometry.spp).unwrap_or(DEFAULT_SPP);
    let base_camera = match &args.camera {
        Some(name) => scene.named_camera(name).ok_or_else(|| {
            let names: Vec<&str> = std::iter::once("main")
                .chain(scene.geometry.cameras.iter().map(|c| c.name.as_str()))
                .collect();
            input(format!(
                "field `--camera`: no camera `{name}` in the scene; it has {}",
                names.join(", ")
            ))
        })?,
        None => scene.camera,
    };
    if args.gpu && scene.field.turbulence.is_some() {
        eprintln!(
            "mirage: note: --gpu renders the mean field; the shimmer of [atmosphere.turbulence] is drawn by the CPU renderer only"
        );
    }
    if args.gpu && scene.plate.is_some() {
        return Err(input(
            "field `--gpu`: a plate is projected onto its proxy by the CPU renderer only; render without --gpu",
        ));
    }
    let world = world(&scene).map_err(input)?;
    let mut backend = Backend::new(args.gpu, &world)?;
    if args.solve {
        let (solution, _) = solve_scene(&scene, &scene.solver)?;
        scene.params = solution.state.params;
    }
    let at_size = |c: Camera| sized(c, args.width, args.height);
    let marks = markers(&scene);
    // Frame f is seen at f / fps seconds (the shimmer's time); without keyframes the camera
    // stands still.
    let fps = scene.geometry.fps;
    let jobs: Vec<(Camera, PathBuf, f64)> = match frames {
        Some((a, b)) => (a..=b)
            .map(|f| {
                let camera = if scene.geometry.camera_path.is_empty() {
                    base_camera
                } else {
                    scene.camera_at_frame(f)
                };
                (at_size(camera), frame_path(&args.out, f), f as f64 / fps)
            })
            .collect(),
        None => vec![(at_size(base_camera), args.out.clone(), 0.0)],
    };
    for (camera, out, time_s) in jobs {
        if let Some(t) = &mut scene.field.turbulence {
            t.time_s = time_s;
        }
        let t0 = Instant::now();
        let label = out
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let view = View {
            camera,
            straight: args.straight,
            dispersion: args.dispersion,
            aovs,
            spp,
            time_s,
            label: &label,
            limit_s: args.time_limit_s,
        };
        let frame = backend.render(&world, &scene, view)?;
        write_frame(
            &frame,
            &out,
            files,
            args.overlay.then_some((&camera, &marks[..])),
        )?;
        eprintln!(
            "mirage: wrote {} ({}×{}, {:.2} s)",
            out.display(),
            camera.width,
            camera.height,
            t0.elapsed().as_secs_f64()
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// Frames of a demo's shimmer animation.
const ANIMATION_FRAMES: i64 = 16;

/// The curved view of `scene`'s shimmer over [`ANIMATION_FRAMES`] frames at its fps, at a
/// quarter of `camera`'s size and two samples a pixel, as an animated PNG.
fn shimmer_animation(
    world: &World,
    scene: &Scene,
    camera: Camera,
    out: &Path,
) -> Result<(), Failure> {
    let small = Camera {
        width: (camera.width / 4).max(1),
        height: (camera.height / 4).max(1),
        ..camera
    };
    let mut seen = scene.clone();
    let mut frames = Vec::new();
    for f in 0..ANIMATION_FRAMES {
        let time_s = f as f64 / scene.geometry.fps;
        if let Some(t) = &mut seen.field.turbulence {
            t.time_s = time_s;
        }
        frames.push(
            render_view(
                world,
                &seen,
                View {
                    camera: small,
                    straight: false,
                    dispersion: false,
                    aovs: Aovs::default(),
                    spp: 2,
                    time_s,
                    label: "shimmer",
                    limit_s: DEFAULT_TIME_LIMIT_S,
                },
            )?
            .color,
        );
    }
    Ok(mirage_render::image_io::write_apng(
        out,
        small.width as usize,
        small.height as usize,
        &frames,
        scene.geometry.fps,
        world.view,
    )?)
}

/// Rejects a `--width` or `--height` outside `1..=MAX_SIZE`.
fn check_size(width: Option<u32>, height: Option<u32>) -> Result<(), Failure> {
    for (v, name) in [(width, "--width"), (height, "--height")] {
        if let Some(v) = v
            && !(1..=MAX_SIZE).contains(&v)
        {
            return Err(input(format!(
                "field `{name}`: {v} is not a usable image size (1..={MAX_SIZE})"
            )));
        }
    }
    Ok(())
}

/// `camera` at `width` × `height` pixels; where only one is given, the other keeps the
/// camera's aspect ratio (the same view, scaled), not its old size.
fn sized(mut camera: Camera, width: Option<u32>, height: Option<u32>) -> Camera {
    let aspect = camera.width as f64 / camera.height as f64;
    let scaled = |v: f64| (v.round() as u32).clamp(1, MAX_SIZE);
    (camera.width, camera.height) = match (width, height) {
        (Some(w), Some(h)) => (w, h),
        (Some(w), None) => (w, scaled(w as f64 / aspect)),
        (None, Some(h)) => (scaled(h as f64 * aspect), h),
        (None, None) => (camera.width, camera.height),
    };
    camera
}

pub struct DemoArgs {
    pub out: PathBuf,
    pub width: Option<u32>,
    pub height: Option<u32>,
}

pub fn demo(args: DemoArgs) -> Result<ExitCode, Failure> {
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
    let (solution, solve_ms) = solve_scene(&scene, &scene.solver)?;
    scene.params = solution.state.params.clone();
    let world = world(&scene).map_err(input)?;
    let camera = sized(scene.camera, args.width, args.height);
    let marks = markers(&scene);
    let straight = render_view(
        &world,
        &scene,
        View {
            camera,
            straight: true,
            dispersion: false,
            aovs: Aovs::default(),
            spp: DEFAULT_SPP,
            time_s: 0.0,
            label: &format!("{name} straight"),
            limit_s: DEFAULT_TIME_LIMIT_S,
        },
    )?;
    let curved = render_view(
        &world,
        &scene,
        View {
            camera,
            straight: false,
            dispersion: false,
            aovs: Aovs::default(),
            spp: DEFAULT_SPP,
            time_s: 0.0,
            label: &format!("{name} curved"),
            limit_s: DEFAULT_TIME_LIMIT_S,
        },
    )?;
    let mut files = vec![
        format!("{name}-straight.png"),
        format!("{name}-curved.png"),
        format!("{name}-overlay.png"),
    ];
    if scene.field.turbulence.is_some() {
        files.push(format!("{name}-shimmer.png"));
        shimmer_animation(&world, &scene, camera, &args.out.join(&files[3]))?;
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
    let residual = solution.state.max_distance_m();
    eprintln!(
        "mirage demo: {name}: solved in {solve_ms:.1} ms (worst pair {residual:.1e} m), rendered {}×{}",
        camera.width, camera.height
    );
    let caption = format!(
        "{name}: {} pairs, worst residual {residual:.1e} m, solved in {solve_ms:.1} ms",
        scene.pairs.len()
    );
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
    Ok(())
}

pub fn export(scene: &Path, out: &Path) -> Result<ExitCode, Failure> {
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
    let (scene, _) = load_scene(&Some(scene.to_path_buf()), &None)?;
    let world = world(&scene).map_err(input)?;
    mirage_render::export::write_glb(out, &world, &scene.camera)?;
    eprintln!(
        "mirage: wrote {} ({} triangles, the camera and the sun)",
        out.display(),
        world.mesh.triangles.len()
    );
    Ok(ExitCode::SUCCESS)
}

pub fn warp(plate: &Path, stmap: &Path, out: &Path) -> Result<ExitCode, Failure> {
    ImageFormat::of(out, "--out")?;
    let plate = image_io::read_image(plate)?;
    let map = image_io::read_stmap(stmap)?;
    let (warped, _) = mirage_render::warp::warp(&plate, &map);
    // A plate goes out as it came in: no view transform.
    write_image(out, &warped, "--out", ViewTransform::Standard)?;
    Ok(ExitCode::SUCCESS)
}
