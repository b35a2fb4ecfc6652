//! `mirage render`: the scene's view with curved (or straight) rays to PNG or EXR, with its
//! planes, over frame ranges, on the CPU or the GPU.

use super::solve::{print_sequence, solve_sequence};
use super::{Failure, SceneArg, UNMET, input, load_scene, parse_frames, runtime, solve_for_output};
use indicatif::{ProgressBar, ProgressStyle};
use mirage_core::camera::{Camera, MAX_SIZE_PX};
use mirage_core::scene::{MAX_SPP, Scene};
use mirage_render::image_io::ExrOptions;
use mirage_render::output::{FrameFiles, ImageFormat, frame_path, write_frame};
use mirage_render::overlay::Marker;
use mirage_render::render::{
    Aovs, DEFAULT_SPP, Frame, RGB_WAVELENGTHS_NM, Renderer, combine_channels,
};
use mirage_render::scene_world::world;
use mirage_render::spectrum;
use mirage_render::world::World;
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

#[derive(clap::Args)]
pub struct RenderArgs {
    /// Scene file (TOML) or `builtin:NAME` (road, sea, fata-morgana, flat, hull-down, sunset).
    pub scene: SceneArg,
    /// Parameters from a saved solution (else the scene's own).
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// Solve the scene first and render the solution; the per-pair report goes to stderr,
    /// and the exit code is 3 (after the images are written) when some pair is not met.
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
    /// Extra planes, comma-separated (written as NAME.depth.exr, NAME.stmap.exr).
    #[arg(long, value_delimiter = ',')]
    pub aov: Vec<AovArg>,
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
    /// depth buffer; shadow maps, no sky occlusion): much faster on a real GPU, but a curved
    /// ray shows only what the straight view also sees.
    #[arg(long)]
    pub gpu: bool,
    /// Trace red, green and blue at their own wavelengths (612, 550, 465 nm), for the coloured
    /// fringes of a mirage's edge; needs a model whose index depends on the wavelength
    /// (`standard`, or `apm` and temperature profiles through Ciddor or Edlén). CPU only.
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
    /// Refuse a render whose estimated peak memory exceeds this many GiB (default: three
    /// quarters of this machine's memory).
    #[arg(long, value_parser = positive_gb)]
    pub memory_limit_gb: Option<f64>,
    /// Samples per pixel, stratified (else `[render] spp`, else 4); the GPU takes one.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=MAX_SPP as i64))]
    pub spp: Option<u32>,
}

/// An extra image plane.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum AovArg {
    /// Camera-space depth, metres.
    Depth,
    /// Where each pixel's point lies in the straight view (a Nuke/Fusion STMap).
    Stmap,
}

/// How long one frame may take by default, seconds.
pub const DEFAULT_TIME_LIMIT_S: f64 = 1800.0;

/// A finite positive number below 10⁹, for the limits.
fn positive(s: &str, unit: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 && v < 1e9 => Ok(v),
        _ => Err(format!("`{s}` is not a positive number of {unit}")),
    }
}

/// A `--time-limit-s` value.
fn positive_s(s: &str) -> Result<f64, String> {
    positive(s, "seconds")
}

/// A `--memory-limit-gb` value.
fn positive_gb(s: &str) -> Result<f64, String> {
    positive(s, "GiB")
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
            Err(no_gpu())
        }
    }

    fn render(&mut self, world: &World, scene: &Scene, view: View) -> Result<Frame, Failure> {
        match self {
            Backend::Cpu => render_view(world, scene, view),
            #[cfg(feature = "gpu")]
            Backend::Gpu(r) => r
                .render(scene, view.camera, view.straight, view.aovs)
                .map_err(|e| match e {
                    mirage_gpu::GpuError::Unsupported(e) => gpu_refuses(e),
                    e => runtime(e),
                }),
        }
    }
}

/// The scene as the GPU renderer draws it: refused where [`mirage_gpu::supports`] says it
/// cannot, its mean field (with a note) where the CPU alone draws the shimmer.
#[cfg(feature = "gpu")]
fn for_gpu(scene: &mut Scene) -> Result<(), Failure> {
    if let Err(mirage_gpu::Unsupported::Shimmer) = mirage_gpu::supports(scene) {
        eprintln!(
            "mirage: note: --gpu renders the mean field; {}",
            mirage_gpu::Unsupported::Shimmer
        );
        scene.field = scene.field.mean();
    }
    mirage_gpu::supports(scene).map_err(gpu_refuses)
}

#[cfg(feature = "gpu")]
fn gpu_refuses(e: mirage_gpu::Unsupported) -> Failure {
    input(format!("field `--gpu`: {e}; render without --gpu"))
}

#[cfg(not(feature = "gpu"))]
fn for_gpu(_: &mut Scene) -> Result<(), Failure> {
    Err(no_gpu())
}

#[cfg(not(feature = "gpu"))]
fn no_gpu() -> Failure {
    input(
        "field `--gpu`: this mirage was built without the GPU renderer; build it with the cargo \
         feature `gpu` or `edit`: cargo install --path crates/mirage-cli --features edit",
    )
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

/// One frame to render: through `camera`, curved or `straight`, with its planes; `label`
/// names it in the progress bar, and `limit_s` is its time limit.
pub(super) struct View<'a> {
    pub camera: Camera,
    pub straight: bool,
    /// Red, green and blue at their own wavelengths.
    pub dispersion: bool,
    pub aovs: Aovs,
    /// Samples per pixel (the CPU renderer's; the GPU takes one).
    pub spp: u32,
    /// The time shown, s (the waves'; the shimmer's is the scene's field's own).
    pub time_s: f64,
    pub label: &'a str,
    pub limit_s: f64,
}

/// Renders one view on the CPU, with a progress bar, giving up after its time limit.
pub(super) fn render_view(world: &World, scene: &Scene, view: View) -> Result<Frame, Failure> {
    if view.dispersion && !view.straight {
        let mut frames = Vec::new();
        for nm in RGB_WAVELENGTHS_NM {
            let mut seen = scene.clone();
            seen.field = scene.field.at_wavelength(nm).ok_or_else(|| {
                input(format!(
                    "field `--dispersion`: model `{}` has no wavelength; use model \"standard\", or an index of real air (ciddor, edlen)",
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

pub(super) fn markers(scene: &Scene) -> Vec<Marker> {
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

pub fn run(args: RenderArgs) -> Result<ExitCode, Failure> {
    let format = ImageFormat::of(&args.out, "--out")?;
    let mut aovs = Aovs {
        depth: args.aov.contains(&AovArg::Depth),
        stmap: args.aov.contains(&AovArg::Stmap),
    };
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
    // A sequence's solutions (`solve --frames --json`) give each frame its own field.
    let sequence_params = match &args.params {
        Some(file) => {
            let text = std::fs::read_to_string(file)
                .map_err(|e| input(format!("{}: cannot read: {e}", file.display())))?;
            mirage_core::scene::frame_params_from_json(&text, &file.display().to_string())
                .map_err(input)?
        }
        None => None,
    };
    let one_params = args.params.as_deref().filter(|_| sequence_params.is_none());
    let (mut scene, name) = load_scene(Some(&args.scene), one_params)?;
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
    // Every frame has the size of the first (`--width`, `--height` or the scene's).
    let limit_gb = args.memory_limit_gb.unwrap_or_else(default_memory_limit_gb);
    let first = base_camera.sized(args.width, args.height);
    let estimate = estimated_peak_gib(&first, aovs, args.dispersion);
    if estimate > limit_gb {
        return Err(input(format!(
            "field `--width`/`--height`: a {}×{} render needs about {estimate:.1} GiB, over the \
             {limit_gb:.1} GiB limit; render smaller, or raise --memory-limit-gb",
            first.width, first.height
        )));
    }
    if args.gpu {
        for_gpu(&mut scene)?;
    }
    let world = world(&scene).map_err(input)?;
    let mut backend = Backend::new(args.gpu, &world)?;
    // Each frame's parameters where they differ from frame to frame.
    let mut per_frame: BTreeMap<i64, Vec<f64>> = BTreeMap::new();
    let met = if let (true, Some((a, b))) = (args.solve, frames) {
        let sequence = solve_sequence(&scene, &name, a, b)?;
        print_sequence(&name, &sequence, &mut std::io::stderr()).map_err(runtime)?;
        let reports = &sequence.reports;
        for r in reports {
            let mut at = scene.clone();
            at.set_params(&r.params, &name).map_err(input)?;
            per_frame.insert(r.frame.unwrap_or_default(), at.params);
        }
        reports.iter().all(|r| r.converged)
    } else if args.solve {
        solve_for_output(&mut scene, &name)?
    } else if let Some(seq) = &sequence_params {
        let (a, b) = frames.ok_or_else(|| {
            input("field `--params`: a sequence's solutions render with --frames")
        })?;
        let file = args
            .params
            .as_ref()
            .map(|p| p.display().to_string())
            .unwrap_or_default();
        for f in a..=b {
            let values = seq.get(&f).ok_or_else(|| {
                input(format!("{file}: `frame`: the solutions have no frame {f}"))
            })?;
            let mut at = scene.at_frame(f);
            at.set_params(values, &file).map_err(input)?;
            per_frame.insert(f, at.params);
        }
        true
    } else {
        if args.params.is_none() && !args.straight && scene.problem().nothing_to_solve().is_none() {
            eprintln!(
                "mirage: note: rendering the scene's start values; its pairs are solved with --solve (or give a solution with --params)"
            );
        }
        true
    };
    let at_size = |c: Camera| c.sized(args.width, args.height);
    let marks = markers(&scene);
    // Frame f is seen at f / fps seconds (the shimmer's time); without keyframes the camera
    // stands still (`Scene::frame_view`).
    let jobs: Vec<(Camera, PathBuf, f64, Option<i64>)> = match frames {
        Some((a, b)) => (a..=b)
            .map(|f| {
                let (camera, time_s) = scene.frame_view(base_camera, f);
                (at_size(camera), frame_path(&args.out, f), time_s, Some(f))
            })
            .collect(),
        None => vec![(at_size(base_camera), args.out.clone(), 0.0, None)],
    };
    // A plate that is a sequence, or seen by a moving camera, is each frame's own photograph
    // projected from that frame's camera.
    if let (Some(p), Some((a, b))) = (&scene.plate, frames)
        && p.sequence.is_some()
        && let Some(f) = (a..=b).find(|&f| !p.image_at(f).is_file())
    {
        return Err(input(format!(
            "{} frame {f} of the plate sequence is missing: {}",
            p.origin,
            p.image_at(f).display()
        )));
    }
    let plate_per_frame = scene.plate.as_ref().is_some_and(|p| {
        frames.is_some() && (p.sequence.is_some() || !scene.geometry.camera_path.is_empty())
    });
    for (camera, out, time_s, frame) in jobs {
        if let Some(t) = &mut scene.field.turbulence {
            t.time_s = time_s;
        }
        if let Some(p) = frame.and_then(|f| per_frame.get(&f)) {
            scene.params.clone_from(p);
        }
        let frame_world;
        let world = match (plate_per_frame, frame) {
            (true, Some(f)) => {
                let mut at = scene.clone();
                at.camera = scene.frame_view(base_camera, f).0;
                if let Some(p) = at.plate.as_mut() {
                    p.image = p.image_at(f);
                    p.frame = f;
                }
                frame_world = mirage_render::scene_world::world(&at).map_err(input)?;
                &frame_world
            }
            _ => &world,
        };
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
        let frame = backend.render(world, &scene, view)?;
        if let Some(warning) = one_colour(&frame) {
            eprintln!("mirage: warning: {}: {warning}", out.display());
        }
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
    Ok(if met {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(UNMET)
    })
}

/// Rejects a `--width` or `--height` outside `1..=MAX_SIZE_PX`.
pub(super) fn check_size(width: Option<u32>, height: Option<u32>) -> Result<(), Failure> {
    for (v, name) in [(width, "--width"), (height, "--height")] {
        if let Some(v) = v
            && !(1..=MAX_SIZE_PX).contains(&v)
        {
            return Err(input(format!(
                "field `{name}`: {v} is not a usable image size (1..={MAX_SIZE_PX})"
            )));
        }
    }
    Ok(())
}

/// Peak memory of a render beside its pixels, GiB: the world, its tables and the program.
const FIXED_GIB: f64 = 0.3;

/// Bytes a pixel costs at the peak of a render and its writing, colour only and with every
/// plane: the largest growth measured between 1920×1080 and 3840×2160 over the built-in
/// scenes (`/usr/bin/time -v`; docs/performance.md), rounded up.
const BYTES_PER_PIXEL: f64 = 240.0;
const BYTES_PER_PIXEL_PLANES: f64 = 280.0;

/// The estimated peak memory of rendering one `camera` frame, GiB.
fn estimated_peak_gib(camera: &Camera, aovs: Aovs, dispersion: bool) -> f64 {
    let pixels = camera.width as f64 * camera.height as f64;
    let per_pixel = if aovs.depth || aovs.stmap {
        BYTES_PER_PIXEL_PLANES
    } else {
        BYTES_PER_PIXEL
    };
    // Dispersion holds a frame per channel before combining them.
    let frames = if dispersion { 3.0 } else { 1.0 };
    FIXED_GIB + frames * per_pixel * pixels / f64::from(1u32 << 30)
}

/// Three quarters of this machine's memory (`MemTotal` of /proc/meminfo), else 16 GiB.
fn default_memory_limit_gb() -> f64 {
    let total_kib = std::fs::read_to_string("/proc/meminfo").ok().and_then(|m| {
        m.lines()
            .find_map(|l| l.strip_prefix("MemTotal:"))
            .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<f64>().ok())
    });
    total_kib.map_or(16.0, |kib| 0.75 * kib / f64::from(1u32 << 20))
}

/// A warning when the frame shows one flat colour: almost always a scale mistake (a mesh
/// placed in kilometres filling the view, or a camera inside an object).
fn one_colour(frame: &Frame) -> Option<String> {
    let mut luminance: Vec<f64> = frame
        .color
        .iter()
        .map(|&c| spectrum::luminance(c))
        .collect();
    if luminance.len() < 16 {
        return None;
    }
    // Three order statistics in linear time: a 4K frame's eight million values need no sort.
    let mut at = |q: f64| {
        let k = ((luminance.len() - 1) as f64 * q) as usize;
        *luminance.select_nth_unstable_by(k, f64::total_cmp).1
    };
    let (low, median, high) = (at(0.01), at(0.5), at(0.99));
    let flat = high - low <= FLAT_SPREAD * median.abs().max(f64::MIN_POSITIVE);
    let all_geometry = frame.hit_geometry.iter().all(|&h| h);
    flat.then(|| {
        format!(
            "the whole view is one colour{}; check the scene's units (metres: a [[meshes]] translate or scale in kilometres fills the view) and where the camera stands",
            if all_geometry { " of one surface" } else { "" }
        )
    })
}

/// The spread of luminance (1st to 99th percentile, relative to the median) below which a
/// frame counts as one colour: a real view's sky alone spans tens of percent.
const FLAT_SPREAD: f64 = 0.02;
