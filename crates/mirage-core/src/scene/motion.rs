//! What moves over a shot: keyed pairs (`[[pairs.keys]]`), segment pairs (`[[segments]]`
//! with their keys) and keyed fixed parameters (`[[atmosphere.keys]]`), and the scene as it
//! is at one frame.

use super::raw::{RawAtmosphere, RawKey, RawPair, RawSegment, S};
use super::validate::{Ctx, ModelParams};
use super::{Scene, SceneError};
use crate::camera::Camera;
use crate::keys::{Interpolation, Track};
use crate::pairs::PointPair;
use nalgebra::Vector3;
use std::ops::Range;

/// The most samples a segment takes.
pub const MAX_SEGMENT_SAMPLES: usize = 33;
/// A segment's samples when the file gives none.
pub const DEFAULT_SEGMENT_SAMPLES: usize = 5;

/// "The source segment must appear along the destination segment": `samples` evenly spaced
/// points of the source, first to last, each a pair with the point of the destination at the
/// same fraction; reversed ends ask for an inverted image.
#[derive(Clone, Debug, PartialEq)]
pub struct Segment {
    pub name: Option<String>,
    /// First and last point, metres.
    pub source: [[f64; 3]; 2],
    pub destination: [[f64; 3]; 2],
    /// 2–33.
    pub samples: usize,
    /// Keys of `[source, destination]` (12 numbers: the four points).
    pub track: Track<12>,
}

impl Segment {
    /// The segment's sample pairs, first end to last.
    pub fn pairs(&self) -> Vec<PointPair> {
        let lerp = |e: &[[f64; 3]; 2], t: f64| -> [f64; 3] {
            std::array::from_fn(|j| e[0][j] + t * (e[1][j] - e[0][j]))
        };
        (0..self.samples)
            .map(|k| {
                let t = k as f64 / (self.samples - 1) as f64;
                PointPair {
                    source: lerp(&self.source, t),
                    destination: lerp(&self.destination, t),
                }
            })
            .collect()
    }

    /// This segment with its ends at `frame`.
    pub fn at(&self, frame: i64) -> Segment {
        let v = self.track.at(frame, pack(self.source, self.destination));
        let point = |i: usize| [v[3 * i], v[3 * i + 1], v[3 * i + 2]];
        Segment {
            source: [point(0), point(1)],
            destination: [point(2), point(3)],
            ..self.clone()
        }
    }
}

fn pack(source: [[f64; 3]; 2], destination: [[f64; 3]; 2]) -> [f64; 12] {
    let mut v = [0.0; 12];
    for (i, p) in [source[0], source[1], destination[0], destination[1]]
        .iter()
        .enumerate()
    {
        v[3 * i..3 * i + 3].copy_from_slice(p);
    }
    v
}

/// Keys of everything but the camera, which keeps its own (`[[camera_path]]`, tracks).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Motion {
    /// One track per pair, in the scene's pair order: `[source, destination]`.
    pub pairs: Vec<Track<6>>,
    /// Keyed fixed parameters: the parameter's index and its track.
    pub params: Vec<(usize, Track<1>)>,
}

impl Motion {
    /// `from` copied into `into`, but for the keyed parameters, which keep `into`'s values.
    pub fn copy_unkeyed(&self, from: &[f64], into: &mut [f64]) {
        for (i, (to, v)) in into.iter_mut().zip(from).enumerate() {
            if !self.params.iter().any(|(k, _)| *k == i) {
                *to = *v;
            }
        }
    }
}

impl Scene {
    /// Every frame anything is keyed at — pairs, segments, fixed parameters, the camera
    /// path — in order, each once; empty when nothing moves.
    pub fn key_frames(&self) -> Vec<i64> {
        let mut frames: Vec<i64> = self
            .motion
            .pairs
            .iter()
            .flat_map(|t| t.keys.iter().map(|k| k.0))
            .chain(
                self.segments
                    .iter()
                    .flat_map(|s| s.track.keys.iter().map(|k| k.0)),
            )
            .chain(
                self.motion
                    .params
                    .iter()
                    .flat_map(|(_, t)| t.keys.iter().map(|k| k.0)),
            )
            .chain(self.geometry.camera_path.iter().map(|k| k.frame))
            .collect();
        frames.sort_unstable();
        frames.dedup();
        frames
    }

    /// How a shot's field is read between its key frames ([`crate::sequence`]): smooth
    /// where every keyed pair, segment and parameter track is, linear otherwise (and where
    /// only the camera is keyed).
    pub fn key_interpolation(&self) -> Interpolation {
        let mut keyed = (self
            .motion
            .pairs
            .iter()
            .map(|t| (t.keys.len(), t.interpolation)))
        .chain((self.segments.iter()).map(|s| (s.track.keys.len(), s.track.interpolation)))
        .chain((self.motion.params.iter()).map(|(_, t)| (t.keys.len(), t.interpolation)))
        .filter(|&(keys, _)| keys > 0)
        .peekable();
        if keyed.peek().is_some() && keyed.all(|(_, i)| i == Interpolation::Smooth) {
            Interpolation::Smooth
        } else {
            Interpolation::Linear
        }
    }

    /// The first and last frame anything is keyed at; `None` when nothing moves.
    pub fn keyed_frames(&self) -> Option<(i64, i64)> {
        let keys = self.key_frames();
        Some((*keys.first()?, *keys.last()?))
    }

    /// This scene as it is at `frame`: its pairs, segments and keyed parameters there, the
    /// camera of its path, and the shimmer's time.
    pub fn at_frame(&self, frame: i64) -> Scene {
        let mut scene = self.clone();
        let (camera, time_s) = self.frame_view(self.camera, frame);
        scene.camera = camera;
        for (pair, track) in scene.pairs.iter_mut().zip(&self.motion.pairs) {
            pair.pair = PointPair::unpacked(&track.at(frame, pair.pair.packed()));
        }
        for s in &mut scene.segments {
            *s = s.at(frame);
        }
        for (i, track) in &self.motion.params {
            scene.params[*i] = track.at(frame, [self.params[*i]])[0];
        }
        if let Some(t) = &mut scene.field.turbulence {
            t.time_s = time_s;
        }
        scene
    }

    /// Every pair the solver meets: the scene's pairs, then each segment's samples.
    pub fn solved_pairs(&self) -> Vec<PointPair> {
        self.pairs
            .iter()
            .map(|p| p.pair)
            .chain(self.segments.iter().flat_map(Segment::pairs))
            .collect()
    }

    /// The names of [`Scene::solved_pairs`], a segment's samples as `NAME k/n`.
    pub fn solved_pair_names(&self) -> Vec<Option<String>> {
        let mut names: Vec<Option<String>> = self.pairs.iter().map(|p| p.name.clone()).collect();
        for (i, s) in self.segments.iter().enumerate() {
            let base = s.name.clone().unwrap_or_else(|| format!("segment {i}"));
            names.extend((0..s.samples).map(|k| Some(format!("{base} {}/{}", k + 1, s.samples))));
        }
        names
    }
}

impl Ctx<'_> {
    fn interpolation(
        &self,
        v: &Option<S<String>>,
        field: &str,
    ) -> Result<Interpolation, SceneError> {
        match v {
            Some(v) => Ok(self.pick(v, field, &Interpolation::ALL, |o| o.1)?.0),
            None => Ok(Interpolation::default()),
        }
    }

    /// Checks that key frames increase (no two keys at one frame).
    fn key_frame(
        &self,
        frame: &S<i64>,
        previous: Option<i64>,
        field: &str,
    ) -> Result<i64, SceneError> {
        let f = *frame.get_ref();
        if let Some(p) = previous
            && f <= p
        {
            return Err(self.err(
                frame.span(),
                field,
                if f == p {
                    format!("two keys at frame {f}; each key needs a frame of its own")
                } else {
                    format!("keys must have increasing frames; {f} follows {p}")
                },
            ));
        }
        Ok(f)
    }

    /// A keyed or segment point: finite, in front of the camera, inside the world.
    pub(super) fn placed(
        &self,
        x: [f64; 3],
        span: Range<usize>,
        field: &str,
        camera: &Camera,
        inside: &dyn Fn(&Vector3<f64>) -> bool,
    ) -> Result<(), SceneError> {
        let v = Vector3::from(x);
        if !v.iter().all(|c| c.is_finite()) {
            return Err(self.err(span, field, format!("{x:?} is not finite")));
        }
        let (fwd, _, _) = camera.basis();
        if (v - camera.position()).dot(&fwd) <= 0.0 {
            return Err(self.err(
                span,
                field,
                format!("{x:?} is behind the camera (or in its plane)"),
            ));
        }
        if !inside(&v) {
            return Err(self.err(
                span,
                field,
                "lies outside the world bounds or below the ground".into(),
            ));
        }
        Ok(())
    }

    /// The keys of a pair or segment at `at` (`pairs[2]`): increasing frames, each giving
    /// source, destination or both (checked by `place`), an end a key leaves out holding its
    /// last value (from `own` before the first key). Each key's frame and both ends.
    fn keyed_ends<T: Copy>(
        &self,
        raw: &[S<RawKey<T>>],
        at: &str,
        own: (T, T),
        place: impl Fn(&S<T>, &str) -> Result<(), SceneError>,
    ) -> Result<Vec<(i64, T, T)>, SceneError> {
        let mut keys: Vec<(i64, T, T)> = Vec::new();
        let (mut source, mut destination) = own;
        for (k, key) in raw.iter().enumerate() {
            let rk = key.get_ref();
            let field = |f: &str| format!("{at}.keys[{k}].{f}");
            let frame = self.key_frame(&rk.frame, keys.last().map(|k| k.0), &field("frame"))?;
            if rk.source.is_none() && rk.destination.is_none() {
                return Err(self.err(
                    key.span(),
                    &field("source"),
                    "a key gives source, destination or both".into(),
                ));
            }
            for (v, end, name) in [
                (&rk.source, &mut source, "source"),
                (&rk.destination, &mut destination, "destination"),
            ] {
                if let Some(v) = v {
                    place(v, &field(name))?;
                    *end = *v.get_ref();
                }
            }
            keys.push((frame, source, destination));
        }
        Ok(keys)
    }

    /// The keys of `[[pairs]]` entry `i` (metres only), an omitted end holding its last value.
    pub(super) fn pair_track(
        &self,
        rp: &RawPair,
        i: usize,
        own: PointPair,
        camera: &Camera,
        inside: &dyn Fn(&Vector3<f64>) -> bool,
    ) -> Result<Track<6>, SceneError> {
        let interpolation =
            self.interpolation(&rp.interpolation, &format!("pairs[{i}].interpolation"))?;
        let place = |v: &S<[f64; 3]>, field: &str| {
            self.placed(*v.get_ref(), v.span(), field, camera, inside)
        };
        let keys: Vec<(i64, [f64; 6])> = self
            .keyed_ends(
                &rp.keys,
                &format!("pairs[{i}]"),
                (own.source, own.destination),
                place,
            )?
            .into_iter()
            .map(|(f, source, destination)| {
                (
                    f,
                    PointPair {
                        source,
                        destination,
                    }
                    .packed(),
                )
            })
            .collect();
        if rp.interpolation.is_some() && keys.is_empty() {
            let v = rp.interpolation.as_ref().map_or(0..0, |v| v.span());
            return Err(self.err(
                v,
                &format!("pairs[{i}].interpolation"),
                "applies to keyed pairs ([[pairs.keys]])".into(),
            ));
        }
        Ok(Track {
            keys,
            interpolation,
        })
    }

    /// `[[segments]]`: their ends, samples and keys.
    pub(super) fn segments(
        &self,
        raw: &[S<RawSegment>],
        camera: &Camera,
        inside: &dyn Fn(&Vector3<f64>) -> bool,
    ) -> Result<Vec<Segment>, SceneError> {
        let mut out = Vec::new();
        for (i, rs) in raw.iter().enumerate() {
            let r = rs.get_ref();
            let at = |f: &str| format!("segments[{i}].{f}");
            let ends = |v: &S<[[f64; 3]; 2]>, field: &str| -> Result<[[f64; 3]; 2], SceneError> {
                for p in v.get_ref() {
                    self.placed(*p, v.span(), field, camera, inside)?;
                }
                Ok(*v.get_ref())
            };
            let source = ends(&r.source, &at("source"))?;
            let destination = ends(&r.destination, &at("destination"))?;
            if source[0] == source[1] {
                return Err(self.err(
                    r.source.span(),
                    &at("source"),
                    "its two ends are one point; a segment needs two".into(),
                ));
            }
            let samples = match &r.samples {
                Some(v) => {
                    let n = *v.get_ref();
                    if !(2..=MAX_SEGMENT_SAMPLES as i64).contains(&n) {
                        return Err(self.err(
                            v.span(),
                            &at("samples"),
                            format!("{n} is outside 2–{MAX_SEGMENT_SAMPLES}"),
                        ));
                    }
                    n as usize
                }
                None => DEFAULT_SEGMENT_SAMPLES,
            };
            let interpolation = self.interpolation(&r.interpolation, &at("interpolation"))?;
            let place = |v: &S<[[f64; 3]; 2]>, field: &str| ends(v, field).map(|_| ());
            let keys = self
                .keyed_ends(
                    &r.keys,
                    &format!("segments[{i}]"),
                    (source, destination),
                    place,
                )?
                .into_iter()
                .map(|(f, src, dst)| (f, pack(src, dst)))
                .collect();
            out.push(Segment {
                name: r.name.clone(),
                source,
                destination,
                samples,
                track: Track {
                    keys,
                    interpolation,
                },
            });
        }
        Ok(out)
    }

    /// `[[atmosphere.keys]]`: fixed parameters keyed at frames (linear between keys; a
    /// parameter a key leaves out holds its last value).
    pub(super) fn param_tracks(
        &self,
        atm: &RawAtmosphere,
        known: &ModelParams,
        free: &[usize],
        lower: &[f64],
        upper: &[f64],
    ) -> Result<Vec<(usize, Track<1>)>, SceneError> {
        let mut tracks: Vec<(usize, Track<1>)> = Vec::new();
        let mut last: Option<i64> = None;
        for (k, key) in atm.keys.iter().enumerate() {
            let rk = key.get_ref();
            let at = |f: &str| format!("atmosphere.keys[{k}].{f}");
            let frame = self.key_frame(&rk.frame, last, &at("frame"))?;
            last = Some(frame);
            for (name, v) in &rk.params {
                let field = at(&format!("params.{name}"));
                let i = self.param_index(known, name, v.span(), &at("params"))?;
                if free.contains(&i) {
                    return Err(self.err(
                        v.span(),
                        &field,
                        format!("`{name}` is solved; key only fixed parameters (leave it out of [solver] free)"),
                    ));
                }
                let x = self.finite(v, &field)?;
                if !(lower[i]..=upper[i]).contains(&x) {
                    return Err(self.err(
                        v.span(),
                        &field,
                        format!("{x} is outside the bounds [{}, {}]", lower[i], upper[i]),
                    ));
                }
                match tracks.iter_mut().find(|(j, _)| *j == i) {
                    Some((_, t)) => t.keys.push((frame, [x])),
                    None => tracks.push((
                        i,
                        Track {
                            keys: vec![(frame, [x])],
                            interpolation: Interpolation::Linear,
                        },
                    )),
                }
            }
        }
        Ok(tracks)
    }
}
