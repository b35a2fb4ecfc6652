//! A shot and its frames: what "frame f of this shot" is — the camera's pose, the time, that
//! frame's field, its plate photograph, the size, samples and planes — worked out in one
//! place for every front-end (the command line's `render` and `demo`, Python's `render` and
//! its farm, the editor's export), and the one CPU render of a frame.

use crate::render::{Aovs, DEFAULT_SPP, Frame, RGB_WAVELENGTHS_NM, Renderer, combine_channels};
use crate::world::World;
use mirage_core::camera::{Camera, MAX_SIZE_PX};
use mirage_core::report::{ReportError, Solved};
use mirage_core::scene::{FrameParams, MAX_SPP, Scene, SceneError};
use std::collections::BTreeMap;
use std::sync::atomic::AtomicBool;

/// How a shot's frames are drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Look {
    /// Straight rays (no refraction), for comparison.
    pub straight: bool,
    /// Red, green and blue traced at their own wavelengths ([`RGB_WAVELENGTHS_NM`]).
    pub dispersion: bool,
    pub planes: Aovs,
    /// Samples per pixel.
    pub spp: u32,
}

/// What a front-end asks of a shot; `None` takes the scene's own.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Request {
    /// A named camera (`main` is `[camera]`).
    pub camera: Option<String>,
    pub width: Option<u32>,
    pub height: Option<u32>,
    pub spp: Option<u32>,
    pub straight: bool,
    pub dispersion: bool,
    pub planes: Aovs,
}

/// A shot: a scene seen from one of its cameras at one size, and the field of each frame
/// where its frames have their own.
#[derive(Clone, Debug)]
pub struct Shot {
    pub scene: Scene,
    /// The camera frames are seen from where the scene has no camera path.
    pub camera: Camera,
    pub width: Option<u32>,
    pub height: Option<u32>,
    pub look: Look,
    /// Each frame's own parameters (a solved sequence, a sequence's saved solutions); a frame
    /// without takes the scene's, its keyed ones at that frame.
    pub fields: BTreeMap<i64, Vec<f64>>,
}

/// A request a shot cannot take: the request's key (`camera`, `width`, `spp`, …) and why.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{key}: {message}")]
pub struct ShotError {
    pub key: &'static str,
    pub message: String,
}

/// One frame, everything it needs resolved: [`render_frame`] draws it in the world of its
/// own scene (`scene_world::world(&job.scene)`: the sun as this frame's field bends it
/// toward this frame's camera, this frame's plate photograph).
#[derive(Clone, Debug)]
pub struct FrameJob {
    /// The scene at this frame: its pairs and keyed parameters, this frame's field, the
    /// shimmer's time, and the plate's photograph projected from this frame's camera.
    pub scene: Scene,
    /// This frame's camera, at the shot's size.
    pub camera: Camera,
    /// Seconds into the shot (the waves'; the shimmer's is in the scene's field).
    pub time_s: f64,
    pub frame: Option<i64>,
    pub look: Look,
}

impl Shot {
    /// The shot of `scene` that `request` asks for: its camera named, the size and samples
    /// within their bounds, dispersion only where the field has a wavelength.
    pub fn new(scene: Scene, request: &Request) -> Result<Shot, ShotError> {
        check_size(request.width, request.height)?;
        let spp = request.spp.or(scene.geometry.spp).unwrap_or(DEFAULT_SPP);
        if !(1..=MAX_SPP).contains(&spp) {
            return Err(ShotError {
                key: "spp",
                message: format!("{spp} samples per pixel is outside 1..={MAX_SPP}"),
            });
        }
        let camera = match &request.camera {
            Some(name) => scene.named_camera(name).ok_or_else(|| {
                let names: Vec<&str> = std::iter::once("main")
                    .chain(scene.geometry.cameras.iter().map(|c| c.name.as_str()))
                    .collect();
                ShotError {
                    key: "camera",
                    message: format!(
                        "no camera `{name}` in the scene; it has {}",
                        names.join(", ")
                    ),
                }
            })?,
            None => scene.camera,
        };
        if request.dispersion && !request.straight && scene.field.at_wavelength(550.0).is_none() {
            return Err(ShotError {
                key: "dispersion",
                message: format!(
                    "model `{}` has no wavelength; use model \"standard\", or an index of real air (ciddor, edlen)",
                    scene.field.model.name()
                ),
            });
        }
        Ok(Shot {
            scene,
            camera,
            width: request.width,
            height: request.height,
            look: Look {
                straight: request.straight,
                dispersion: request.dispersion,
                planes: request.planes,
                spp,
            },
            fields: BTreeMap::new(),
        })
    }

    /// Whether the plate is each frame's own photograph from that frame's camera: a plate
    /// sequence, or a plate seen by a moving camera.
    fn plate_per_frame(&self) -> bool {
        self.scene
            .plate
            .as_ref()
            .is_some_and(|p| p.sequence.is_some() || !self.scene.geometry.camera_path.is_empty())
    }

    /// Frame `frame` of the shot (`None`: the scene as it stands, at its shimmer's time:
    /// a scene file's is 0).
    pub fn frame(&self, frame: Option<i64>) -> FrameJob {
        let Some(f) = frame else {
            let time_s = self
                .scene
                .field
                .turbulence
                .as_ref()
                .map_or(0.0, |t| t.time_s);
            return FrameJob {
                scene: self.scene.clone(),
                camera: self.camera.sized(self.width, self.height),
                time_s,
                frame: None,
                look: self.look,
            };
        };
        let mut scene = self.scene.at_frame(f);
        if let Some(p) = self.fields.get(&f) {
            scene.params.clone_from(p);
        }
        let (camera, time_s) = self.scene.frame_view(self.camera, f);
        scene.camera = camera;
        if self.plate_per_frame()
            && let Some(p) = scene.plate.as_mut()
        {
            p.image = p.image_at(f);
            p.frame = f;
        }
        FrameJob {
            scene,
            camera: camera.sized(self.width, self.height),
            time_s,
            frame: Some(f),
            look: self.look,
        }
    }

    /// Takes each of `frames` its field from saved solutions by frame (`mirage solve
    /// --frames --json`, or a sequence just solved); `file` names them in errors.
    pub fn take_fields(
        &mut self,
        saved: &FrameParams,
        frames: impl IntoIterator<Item = i64>,
        file: &str,
    ) -> Result<(), SceneError> {
        for f in frames {
            let values = saved.get(&f).ok_or_else(|| SceneError {
                file: file.to_string(),
                line: 0,
                column: 0,
                field: "frame".into(),
                message: format!("the solutions have no frame {f}"),
            })?;
            let mut at = self.scene.at_frame(f);
            at.set_params(values, file)?;
            self.take(f, at);
        }
        Ok(())
    }

    /// Takes frame `f`'s field from `at`, and its model where that is another of the
    /// scene's `model = "auto"` (a solution names the model it chose).
    fn take(&mut self, f: i64, at: Scene) {
        self.scene.take_model(&at.field.model.label());
        self.fields.insert(f, at.params);
    }

    /// Solves frames `frames` as a sequence ([`mirage_core::sequence::solve_frames`]) and
    /// takes their fields; the solutions come back, one a frame.
    pub fn solve_frames(
        &mut self,
        name: &str,
        frames: std::ops::RangeInclusive<i64>,
    ) -> Result<Vec<Solved>, ReportError> {
        let solved = mirage_core::sequence::solve_frames(&self.scene, name, frames)?;
        for s in &solved {
            let f = s.report.frame.unwrap_or_default();
            let mut at = self.scene.at_frame(f);
            s.apply(&mut at);
            self.take(f, at);
        }
        Ok(solved)
    }

    /// The first of `frames` whose plate photograph is missing, as an error naming the file.
    pub fn missing_plate(&self, frames: impl IntoIterator<Item = i64>) -> Option<String> {
        let p = self.scene.plate.as_ref().filter(|p| p.sequence.is_some())?;
        let f = frames.into_iter().find(|&f| !p.image_at(f).is_file())?;
        Some(format!(
            "{} frame {f} of the plate sequence is missing: {}",
            p.origin,
            p.image_at(f).display()
        ))
    }
}

/// Refuses a width or height outside `1..=MAX_SIZE_PX`.
pub fn check_size(width: Option<u32>, height: Option<u32>) -> Result<(), ShotError> {
    for (v, key) in [(width, "width"), (height, "height")] {
        if let Some(v) = v.filter(|v| !(1..=MAX_SIZE_PX).contains(v)) {
            return Err(ShotError {
                key,
                message: format!("{v} is not a usable image size (1..={MAX_SIZE_PX})"),
            });
        }
    }
    Ok(())
}

/// Draws `job` on the CPU in `world` (its scene's):
/// `progress(rows done, rows in all)` as it goes, `None` once `cancel` is set.
pub fn render_frame(
    job: &FrameJob,
    world: &World,
    progress: &(dyn Fn(usize, usize) + Sync),
    cancel: &AtomicBool,
) -> Option<Frame> {
    let rows = job.camera.height as usize;
    let pass = |scene: &Scene, k: usize, passes: usize| {
        Renderer::of_scene(world, scene, job.camera, job.look.straight)
            .with_spp(job.look.spp)
            .with_time(job.time_s)
            .render_unless(
                job.look.planes,
                &|done| progress(k * rows + done, passes * rows),
                cancel,
            )
    };
    if !job.look.dispersion || job.look.straight {
        return pass(&job.scene, 0, 1);
    }
    let mut channels = Vec::new();
    for (k, nm) in RGB_WAVELENGTHS_NM.into_iter().enumerate() {
        let mut seen = job.scene.clone();
        // Shot::new has checked that the field has a wavelength.
        seen.field = job.scene.field.at_wavelength(nm)?;
        channels.push(pass(&seen, k, RGB_WAVELENGTHS_NM.len())?);
    }
    let [r, g, b]: [Frame; 3] = channels.try_into().ok()?;
    Some(combine_channels([r, g, b]))
}
