//! `mirage render`: the scene's view with curved (or straight) rays to PNG or EXR, with its
//! planes, over frame ranges, on the CPU or the GPU.

use super::solve::{print_sequence, sequence};
use super::{
    Failure, SceneArg, UNMET, input, load_scene, parse_frames, runtime, solve_for_output, unsolved,
};
use indicatif::{ProgressBar, ProgressStyle};
use mirage_core::camera::Camera;
use mirage_core::scene::{MAX_SPP, Scene};
use mirage_render::image_io::ExrOptions;
use mirage_render::output::{FrameFiles, ImageFormat, frame_path, write_frame};
use mirage_render::overlay::Marker;
use mirage_render::render::{Aovs, Frame, Plane};
use mirage_render::scene_world::world;
use mirage_render::shot::{FrameJob, Request, Shot, ShotError, render_frame};
use mirage_render::spectrum;
use mirage_render::world::World;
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
    /// Extra planes, comma-separated: `depth` (camera-space depth, metres) and `stmap` (where
    /// each pixel's point lies in the straight view, a Nuke/Fusion STMap), written as
    /// NAME.depth.exr, NAME.stmap.exr.
    #[arg(long, value_delimiter = ',', value_parser = plane)]
    pub aov: Vec<Plane>,
    /// Draw the pair markers (thesis Table 6.1) into the image (PNG only).
    #[arg(long)]
    pub overlay: bool,
    /// Render from the named camera (`main` is [camera]).
    #[arg(long)]
    pub camera: Option<String>,
    /// Render frames A-B of the scene's camera path, one file per frame (A may be negative:
    /// `-3-2`).
    #[arg(long, allow_hyphen_values = true)]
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
    /// Store the picture's EXR channels as 16-bit half floats (EXR output only); the depth
    /// and STMap planes stay 32-bit float.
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

/// An extra image plane by its name.
fn plane(s: &str) -> Result<Plane, String> {
    mirage_core::names::named(&Plane::NAMES, "plane", s)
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

    fn render(
        &mut self,
        world: &World,
        job: &FrameJob,
        label: &str,
        limit_s: f64,
    ) -> Result<Frame, Failure> {
        match self {
            Backend::Cpu => render_job(world, job, label, limit_s),
            #[cfg(feature = "gpu")]
            Backend::Gpu(r) => r
                .render(&job.scene, job.camera, job.look.straight, job.look.planes)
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

/// Renders one frame on the CPU ([`render_frame`]), with a progress bar labelled `label`,
/// giving up after `limit_s` seconds.
pub(super) fn render_job(
    world: &World,
    job: &FrameJob,
    label: &str,
    limit_s: f64,
) -> Result<Frame, Failure> {
    let passes = if job.look.dispersion && !job.look.straight {
        3
    } else {
        1
    };
    let bar = progress_bar(passes * job.camera.height as u64, label);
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
        let frame = render_frame(
            job,
            world,
            &|rows, _| bar.set_position(rows as u64),
            &cancel,
        );
        done.store(true, Ordering::Relaxed);
        watchdog.thread().unpark();
        frame
    });
    bar.finish_and_clear();
    frame.ok_or_else(|| {
        input(format!(
            "field `--time-limit-s`: the {}×{} render of {label} ran past {limit_s} s; \
             give more with --time-limit-s, or render smaller",
            job.camera.width, job.camera.height
        ))
    })
}

/// A request the shot refuses, as the command line's flag.
pub(super) fn refused(e: ShotError) -> Failure {
    input(format!(
        "field `--{}`: {}",
        e.key.replace('_', "-"),
        e.message
    ))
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
    let files = frame_files(&args)?;
    mirage_render::files::check_writable(&args.out, "--out")?;
    let request = Request {
        camera: args.camera.clone(),
        width: args.width,
        height: args.height,
        spp: args.spp,
        straight: args.straight,
        dispersion: args.dispersion,
        planes: Aovs {
            depth: args.exr_layers || args.aov.contains(&Plane::Depth),
            stmap: args.exr_layers || args.aov.contains(&Plane::Stmap),
        },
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
    let (scene, name) = load_scene(Some(&args.scene), one_params)?;
    if args.gpu && args.spp.is_some_and(|n| n > 1) {
        return Err(input(
            "field `--spp`: the GPU renderer takes one sample per pixel; render without --gpu",
        ));
    }
    let mut shot = Shot::new(scene, &request).map_err(refused)?;
    let limit_gb = args.memory_limit_gb.unwrap_or_else(default_memory_limit_gb);
    let first = shot.frame(frames.map(|(a, _)| a)).camera;
    let estimate = estimated_peak_gib(&first, shot.look.planes, args.dispersion);
    if estimate > limit_gb {
        return Err(input(format!(
            "field `--width`/`--height`: a {}×{} render needs about {estimate:.1} GiB, over the \
             {limit_gb:.1} GiB limit; render smaller, or raise --memory-limit-gb",
            first.width, first.height
        )));
    }
    if let Some(missing) = frames.and_then(|(a, b)| shot.missing_plate(a..=b)) {
        return Err(input(missing));
    }
    if args.gpu {
        for_gpu(&mut shot.scene)?;
    }
    let met = solve_shot(&args, &mut shot, &name, frames, sequence_params.as_ref())?;
    let jobs: Vec<(Option<i64>, PathBuf)> = match frames {
        Some((a, b)) => (a..=b)
            .map(|f| (Some(f), frame_path(&args.out, f)))
            .collect(),
        None => vec![(None, args.out.clone())],
    };
    render_frames(&args, &shot, jobs, files)?;
    Ok(if met {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(UNMET)
    })
}

/// Renders and writes each of `jobs` (a frame of the shot and its file), each in its own
/// scene's world; a frame whose world is the one before's (the same field, camera and
/// plate photograph) keeps it.
fn render_frames(
    args: &RenderArgs,
    shot: &Shot,
    jobs: Vec<(Option<i64>, PathBuf)>,
    files: FrameFiles,
) -> Result<(), Failure> {
    let mut worlds = Worlds::default();
    let first = shot.frame(jobs.first().and_then(|j| j.0));
    if !first.look.straight
        && let Some(warning) = paths_cut_short(&first.scene, &first.camera)
    {
        eprintln!("mirage: warning: {warning}");
    }
    let mut backend = Backend::new(args.gpu, worlds.of(&first.scene)?)?;
    for (frame, out) in jobs {
        let job = shot.frame(frame);
        let world = worlds.of(&job.scene)?;
        let t0 = Instant::now();
        let label = out
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let image = backend.render(world, &job, &label, args.time_limit_s)?;
        if let Some(warning) = one_colour(&image) {
            eprintln!("mirage: warning: {}: {warning}", out.display());
        }
        let marks = args.overlay.then(|| markers(&job.scene));
        let overlay = marks.as_deref().map(|m| (&job.camera, m));
        let written = write_frame(&image, &out, files, overlay)?;
        let planes: Vec<String> = written[1..]
            .iter()
            .map(|p| p.display().to_string())
            .collect();
        eprintln!(
            "mirage: wrote {}{} ({}×{}, {:.2} s)",
            out.display(),
            if planes.is_empty() {
                String::new()
            } else {
                format!(" and {}", planes.join(", "))
            },
            job.camera.width,
            job.camera.height,
            t0.elapsed().as_secs_f64()
        );
    }
    Ok(())
}

/// The last world built, with what it was built from.
#[derive(Default)]
struct Worlds {
    last: Option<(WorldKey, World)>,
}

/// What a scene's world depends on that a frame changes: the field's parameters, the
/// camera (the sun is bent toward its feet; a plate is projected from it) and the plate's
/// photograph.
type WorldKey = (Vec<f64>, Camera, Option<(PathBuf, i64)>);

impl Worlds {
    /// The world of `scene`, built unless it is the last one's.
    fn of(&mut self, scene: &Scene) -> Result<&World, Failure> {
        let key: WorldKey = (
            scene.params.clone(),
            scene.camera,
            scene.plate.as_ref().map(|p| (p.image.clone(), p.frame)),
        );
        let last = match self.last.take() {
            Some((k, w)) if k == key => (k, w),
            _ => (key, world(scene).map_err(input)?),
        };
        Ok(&self.last.insert(last).1)
    }
}

/// How `--out` and its flags write each frame, refusing flags its format does not take.
fn frame_files(args: &RenderArgs) -> Result<FrameFiles, Failure> {
    let format = ImageFormat::of(&args.out, "--out")?;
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
    Ok(FrameFiles {
        format,
        exr: ExrOptions { half: args.half },
        layers: args.exr_layers,
    })
}

/// The field each frame is rendered with: solved (`--solve`, a sequence with `--frames`),
/// a sequence's saved solutions (`--params` of `solve --frames --json`), or the scene's
/// own (with a note where it has pairs to solve); whether every pair is met.
fn solve_shot(
    args: &RenderArgs,
    shot: &mut Shot,
    name: &str,
    frames: Option<(i64, i64)>,
    sequence_params: Option<&mirage_core::scene::FrameParams>,
) -> Result<bool, Failure> {
    if let (true, Some((a, b))) = (args.solve, frames) {
        let t0 = Instant::now();
        let unsolved_scene = shot.scene.clone();
        let solved = shot.solve_frames(name, a..=b).map_err(unsolved)?;
        let sequence = sequence(&unsolved_scene, solved, t0);
        print_sequence(name, &sequence, &mut std::io::stderr()).map_err(runtime)?;
        return Ok(sequence.reports.iter().all(|r| r.converged));
    }
    if args.solve {
        return solve_for_output(&mut shot.scene, name);
    }
    if let Some(saved) = sequence_params {
        let (a, b) = frames.ok_or_else(|| {
            input("field `--params`: a sequence's solutions render with --frames")
        })?;
        let file = args
            .params
            .as_ref()
            .map(|p| p.display().to_string())
            .unwrap_or_default();
        shot.take_fields(saved, a..=b, &file).map_err(input)?;
        return Ok(true);
    }
    if args.params.is_none() && !args.straight && shot.scene.problem().nothing_to_solve().is_none()
    {
        eprintln!(
            "mirage: note: rendering the scene's start values; its pairs are solved with --solve (or give a solution with --params)"
        );
    }
    Ok(true)
}

/// Refuses a `--width` or `--height` outside the sizes a shot takes.
pub(super) fn check_size(width: Option<u32>, height: Option<u32>) -> Result<(), Failure> {
    mirage_render::shot::check_size(width, height).map_err(refused)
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

/// Whether the light paths through a 3×3 grid of `camera`'s image stop on the integrator's
/// `max_steps` inside the traced box: then whatever lies beyond them shows as sky.
fn paths_cut_short(scene: &mirage_core::scene::Scene, camera: &Camera) -> Option<String> {
    use mirage_core::path::{Stop, trace};
    let max_steps = scene.settings.integrator.max_steps();
    let o = camera.position();
    let (w, h) = (camera.width as f64, camera.height as f64);
    let nearest = (0..9)
        .filter_map(|k| {
            let d = camera.direction(
                (0.05 + 0.45 * (k % 3) as f64) * w,
                (0.05 + 0.45 * (k / 3) as f64) * h,
            );
            let path = trace::<f64>(&scene.field, &scene.params, &o, &d, &scene.settings).ok()?;
            let end = path.samples.last()?.x;
            (path.stop == Stop::StepLimit).then(|| (end - o).norm())
        })
        .fold(f64::INFINITY, f64::min);
    nearest.is_finite().then(|| {
        format!(
            "light paths stop after the integrator's max_steps ({max_steps}) {nearest:.0} m out, inside the scene: what lies beyond them shows as sky; raise `[integrator] max_steps` (or its step)"
        )
    })
}

/// The spread of luminance (1st to 99th percentile, relative to the median) below which a
/// frame counts as one colour: a real view's sky alone spans tens of percent.
const FLAT_SPREAD: f64 = 0.02;
