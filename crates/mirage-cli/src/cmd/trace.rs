//! `mirage trace`: the light paths in a side view with markers and the n(h) profile, or as
//! JSON.

use super::{Failure, SceneArg, UNMET, input, load_scene, named_params, runtime, solve_for_output};
use crate::plot;
use mirage_core::earth::Earth;
use mirage_core::scene::Scene;
use mirage_core::sightlines::{fan_settings, sightlines};
use mirage_render::files::write_atomic;
use nalgebra::Vector3;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct TraceArgs {
    /// Scene file (TOML) or `builtin:NAME`; the built-in default scene when omitted.
    pub scene: Option<SceneArg>,
    /// Parameters from a saved solution (else the scene's own).
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// Solve the scene first and trace the solution; the per-pair report goes to stderr, and
    /// the exit code is 3 (after the output is written) when some pair is not met.
    #[arg(long, conflicts_with = "params")]
    pub solve: bool,
    /// Output file: .svg, .png or .json.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print the paths' sample points as JSON on stdout.
    #[arg(long)]
    pub json: bool,
    /// Extra rays fanned over the camera's vertical field of view.
    #[arg(long, default_value_t = 9)]
    pub rays: usize,
    /// Follow the fan's rays out of the air: 2000 km of arc, long steps where the air is
    /// thin. Each fan ray's total bend is in the JSON (`bend_arcmin`); over the round Earth
    /// that is the astronomical refraction at its elevation.
    #[arg(long)]
    pub to_space: bool,
}

/// How far `--to-space` follows a ray, metres of arc: far past the top of any model's air.
const TO_SPACE_M: f64 = 2_000_000.0;

/// What `--out` writes, from its extension.
#[derive(Clone, Copy, PartialEq, Eq)]
enum TraceFormat {
    Svg,
    Png,
    Json,
}

impl TraceFormat {
    fn of(out: &Path) -> Result<TraceFormat, Failure> {
        let ext = out
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("svg") => Ok(TraceFormat::Svg),
            Some("png") => Ok(TraceFormat::Png),
            Some("json") => Ok(TraceFormat::Json),
            _ => Err(input(format!(
                "{}: field `--out`: unsupported format; use .svg, .png or .json",
                out.display()
            ))),
        }
    }
}

/// One traced polyline for JSON output.
#[derive(Serialize)]
struct PathJson {
    kind: plot::Kind,
    pair: Option<usize>,
    points: Vec<[f64; 3]>,
    /// A fan ray's elevation at the camera and its total bend (between the first and last
    /// tangent), arcminutes.
    #[serde(skip_serializing_if = "Option::is_none")]
    elevation_deg: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    bend_arcmin: Option<f64>,
}

#[derive(Serialize)]
struct TraceJson<'a> {
    scene: &'a str,
    params: BTreeMap<String, f64>,
    paths: Vec<PathJson>,
    /// `[height_m, n]` of the altitude profile.
    profile: Vec<[f64; 2]>,
    /// `[height_m, T_k]` where the model has a temperature (APM, standard): the profile the
    /// solve designed, in kelvin.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    temperature: Vec<[f64; 2]>,
    /// What the field means physically, as in `mirage solve --json`.
    physical: mirage_core::physical::Reading,
}

pub fn run(args: TraceArgs) -> Result<ExitCode, Failure> {
    let (mut scene, name) = load_scene(args.scene.as_ref(), args.params.as_deref())?;
    if args.out.is_none() && !args.json {
        return Err(input("trace needs --out FILE.svg|png|json or --json"));
    }
    let format = args.out.as_deref().map(TraceFormat::of).transpose()?;
    if let Some(out) = &args.out {
        mirage_render::files::check_writable(out, "--out")?;
    }
    let met = !args.solve || solve_for_output(&mut scene, &name)?;
    let fan_settings = if args.to_space {
        to_space(&scene)
    } else {
        fan_settings(&scene)
    };
    let paths: Vec<PathJson> = sightlines(&scene, args.rays, &fan_settings)
        .map_err(|(i, e)| runtime(format!("pair {i}: {e}")))?
        .into_iter()
        .map(|s| PathJson {
            kind: s.kind,
            pair: s.pair,
            points: s.points,
            elevation_deg: s.fan.map(|f| f.0),
            bend_arcmin: s.fan.map(|f| f.1),
        })
        .collect();
    let (profile, temperature) = profiles(&scene, &paths);
    let data = TraceJson {
        scene: &name,
        params: named_params(&scene, &scene.params),
        paths,
        profile,
        temperature,
        physical: scene.physical(&scene.params, &scene.solver),
    };
    let json = || serde_json::to_string_pretty(&data).map_err(runtime);
    if args.json {
        let text = json()?;
        super::to_stdout(|out| writeln!(out, "{text}"))?;
    }
    if let (Some(out), Some(format)) = (&args.out, format) {
        let bytes = match format {
            TraceFormat::Json => json()?.into_bytes(),
            TraceFormat::Svg | TraceFormat::Png => {
                let svg = plot::svg(&side_view(&data, &scene, &name, args.to_space));
                if format == TraceFormat::Svg {
                    svg.into_bytes()
                } else {
                    plot::png(&svg).map_err(runtime)?
                }
            }
        };
        write_atomic(out, &bytes)?;
        eprintln!("mirage: wrote {}", out.display());
    }
    Ok(if met {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(UNMET)
    })
}

/// The fan's settings for `--to-space`: out to [`TO_SPACE_M`] with adaptive steps whatever
/// the scene integrates with (in thin air they grow long).
fn to_space(scene: &Scene) -> mirage_core::path::TraceSettings {
    use mirage_core::path::{Bounds, Integrator, TraceSettings};
    let reach = TO_SPACE_M * 3.0;
    TraceSettings {
        s_max_m: TO_SPACE_M,
        integrator: Integrator::DormandPrince {
            tolerance: match scene.settings.integrator {
                Integrator::DormandPrince { tolerance, .. } => tolerance,
                Integrator::Rk4 { .. } => 1e-8,
            },
            max_step_m: TO_SPACE_M / 10.0,
            max_steps: 1_000_000,
        },
        bounds: Bounds {
            min: [-reach; 3],
            max: [reach; 3],
        },
        ..scene.settings
    }
}

/// `n(h)` and, where the model has one, `T(h)` over the heights the paths span (from the
/// ground where it stops light), at 201 heights.
fn profiles(scene: &Scene, paths: &[PathJson]) -> (Vec<[f64; 2]>, Vec<[f64; 2]>) {
    let earth = scene.field.earth;
    let heights = paths
        .iter()
        .flat_map(|p| p.points.iter().map(|q| earth.altitude(&Vector3::from(*q))));
    let floor = if scene.settings.ground {
        0.0
    } else {
        f64::INFINITY
    };
    let (hmin, hmax) = heights.fold((floor, f64::NEG_INFINITY), |a, h| (a.0.min(h), a.1.max(h)));
    let profile: Vec<[f64; 2]> = (0..=200)
        .map(|i| {
            let h = hmin + (hmax - hmin) * i as f64 / 200.0;
            [h, scene.field.altitude_index(&scene.params, h).0]
        })
        .collect();
    let temperature = profile
        .iter()
        .filter_map(|&[h, _]| Some([h, scene.field.temperature(&scene.params, h)?]))
        .collect();
    (profile, temperature)
}

fn side_view(data: &TraceJson, scene: &Scene, name: &str, frame_fan: bool) -> plot::View {
    let cam = scene.camera.position();
    let earth = scene.field.earth;
    // Distance out along the ground and height above it: over a sphere the arc of the central
    // angle and the altitude, where a straight line of sight curves up away from the ground.
    let flat = |p: &[f64; 3]| {
        let x = Vector3::from(*p);
        [earth.distance_along(&cam, &x), earth.altitude(&x)]
    };
    let series = data
        .paths
        .iter()
        .map(|p| {
            let kind = p.kind;
            let points: Vec<[f64; 2]> = match (kind, earth, &p.points[..]) {
                (plot::Kind::Sight, Earth::Sphere { .. }, [a, b]) => (0..=64)
                    .map(|k| {
                        let t = k as f64 / 64.0;
                        flat(&[0, 1, 2].map(|i| a[i] + t * (b[i] - a[i])))
                    })
                    .collect(),
                _ => p.points.iter().map(flat).collect(),
            };
            plot::Series { kind, points }
        })
        .collect();
    plot::View {
        title: format!("{name} — model {}", scene.field.model.name()),
        note: format!(
            "physical (up to {:.1} m): {}",
            data.physical.top_m,
            data.physical.summary()
        ),
        series,
        // Every wish the solve meets: the pairs, then each segment's samples.
        destinations: (scene.solved_pairs().iter())
            .map(|p| flat(&p.destination))
            .collect(),
        sources: (scene.solved_pairs().iter())
            .map(|p| flat(&p.source))
            .collect(),
        profile: if scene.field.is_stratified() || !data.profile.is_empty() {
            data.profile.clone()
        } else {
            Vec::new()
        },
        temperature: data.temperature.clone(),
        frame_fan,
        ground: scene.settings.ground,
        round: earth != Earth::Flat,
    }
}
