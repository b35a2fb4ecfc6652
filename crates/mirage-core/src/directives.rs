//! The iconic mirages as an artist asks for them, drawn from known plausible fields so that
//! a truth exists: the directives suite.
//!
//! A [`Directive`] is one object — a vertical mast, tower or cliff 1–30 km out (a car or
//! post a few hundred metres out for the road's double image) — seen through a random
//! *truth* field drawn for its [`Kind`], flat or round Earth. A fan of rays from the camera
//! toward the object finds where the truth shows it: each run of rays whose height at the
//! object's range climbs (or falls) through the object is one image, erect (or inverted).
//! Each image is written as an artist writes it, a segment from the image's first to its
//! last point (reversed ends for an inverted image) plus its middle point as a pair, every
//! source on the truth's path, so the truth meets them all. The images say which kind the
//! directive is ([`classify`]); a draw that does not give the kind asked for is redrawn.
//! The solve starts from the model's defaults, under the limits, as a new scene's does.

use crate::camera::{Camera, toml_point};
use crate::earth::{EARTH_RADIUS_M, Earth};
use crate::field::{IndexField, Model};
use crate::pairs::PointPair;
use crate::path::TraceSettings;
use crate::physical::Limits;
use crate::solver::{Problem, REGULARIZATION};
use crate::suite::{at, log_uniform, logistic, path_point_at_range};
use nalgebra::Vector3;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;
use std::fmt::Write;

/// The mirages an artist names.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Kind {
    /// Stacked images of one object, erect / inverted (/ erect), over an elevated inversion.
    FataMorgana,
    /// One erect image lifted, its height kept (within ±25 %).
    Looming,
    /// One erect image stretched taller (by more than 25 %).
    Towering,
    /// One erect image squashed (to less than 80 %).
    Stooping,
    /// One erect image lowered, over air warmer below.
    Sinking,
    /// Over the round Earth: an object whose foot the straight view hides below the
    /// horizon, seen whole.
    HullDownRestored,
    /// Over a hot road: an erect image with an inverted one below it.
    DoubleInferior,
}

impl Kind {
    pub const ALL: [Kind; 7] = [
        Kind::FataMorgana,
        Kind::Looming,
        Kind::Towering,
        Kind::Stooping,
        Kind::Sinking,
        Kind::HullDownRestored,
        Kind::DoubleInferior,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Kind::FataMorgana => "fata-morgana",
            Kind::Looming => "looming",
            Kind::Towering => "towering",
            Kind::Stooping => "stooping",
            Kind::Sinking => "sinking",
            Kind::HullDownRestored => "hull-down-restored",
            Kind::DoubleInferior => "double-inferior",
        }
    }

    pub fn from_name(name: &str) -> Option<Kind> {
        Kind::ALL.into_iter().find(|k| k.name() == name)
    }
}

/// One image of the object: the fan's rays from `first` to `last` (elevations, radians)
/// land on the object between heights `from` and `to` (altitudes, m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Image {
    pub first: f64,
    pub last: f64,
    pub from: f64,
    pub to: f64,
}

impl Image {
    /// Whether higher rays land lower: an inverted image.
    pub fn inverted(&self) -> bool {
        self.to < self.from
    }
}

/// One directive, solvable by construction.
#[derive(Clone, Debug)]
pub struct Directive {
    pub seed: u64,
    pub kind: Kind,
    /// The object's range from the camera, m, and its foot and top altitudes.
    pub range_m: f64,
    pub object: [f64; 2],
    /// The images the truth shows, lowest rays first.
    pub images: Vec<Image>,
    /// Per image: its segment's two pairs (first and last point), then its middle pair.
    pub problem: Problem,
    pub camera: Camera,
    pub truth: Vec<f64>,
    pub start: Vec<f64>,
}

/// Rays of the fan over the object's straight-view extent and the margins around it.
const FAN: usize = 400;

/// Fewest rays an image spans to be written: a run shorter than this is a sliver no artist
/// would place a segment on.
const MIN_RAYS: usize = 6;

/// How many tries a kind gets before [`directive`] gives up on a seed.
const TRIES: usize = 40;

/// A truth field, camera height, object range and object for `kind`.
fn draw(rng: &mut Pcg64, kind: Kind) -> (IndexField, Vec<f64>, f64, f64, [f64; 2]) {
    let weak_bg = |rng: &mut Pcg64| log_uniform(rng, 1e-7, 1e-5);
    let mut field = IndexField::new(Model::Logistic);
    if kind == Kind::HullDownRestored || rng.random_bool(0.4) {
        field.earth = Earth::Sphere {
            radius_m: EARTH_RADIUS_M,
        };
    }
    let height = |rng: &mut Pcg64| rng.random_range(15.0..60.0);
    match kind {
        Kind::FataMorgana => {
            let cam: f64 = rng.random_range(2.0..20.0);
            let h: f64 = cam + rng.random_range(-2.0..10.0);
            let p = logistic(
                [weak_bg(rng), log_uniform(rng, 8e-6, 3e-5), 0.0],
                h.max(1.0),
                [
                    log_uniform(rng, 100.0, 1000.0),
                    log_uniform(rng, 0.3, 4.0),
                    0.3,
                ],
            );
            let range = rng.random_range(5000.0..25_000.0);
            (field, p, cam, range, [0.0, height(rng)])
        }
        Kind::Looming | Kind::Towering | Kind::Stooping | Kind::HullDownRestored => {
            let cam = rng.random_range(2.0..30.0);
            let h = rng.random_range(1.0..60.0);
            let p = logistic(
                [weak_bg(rng), log_uniform(rng, 2e-6, 2.5e-5), 0.0],
                h,
                [
                    log_uniform(rng, 30.0, 1000.0),
                    log_uniform(rng, 0.5, 20.0),
                    0.3,
                ],
            );
            let range = match kind {
                Kind::HullDownRestored => rng.random_range(15_000.0..30_000.0),
                _ => log_uniform(rng, 1000.0, 30_000.0),
            };
            (field, p, cam, range, [0.0, height(rng)])
        }
        Kind::Sinking => {
            let cam = rng.random_range(2.0..15.0);
            let p = logistic(
                [weak_bg(rng), 0.0, log_uniform(rng, 5e-6, 4e-5)],
                10.0,
                [
                    log_uniform(rng, 100.0, 1000.0),
                    1.0,
                    log_uniform(rng, 1.0, 10.0),
                ],
            );
            let range = log_uniform(rng, 1000.0, 15_000.0);
            (field, p, cam, range, [0.0, height(rng)])
        }
        Kind::DoubleInferior => {
            field.earth = Earth::Flat;
            let cam = rng.random_range(1.2..3.0);
            let p = logistic(
                [weak_bg(rng), 0.0, log_uniform(rng, 3e-5, 1e-4)],
                10.0,
                [
                    log_uniform(rng, 30.0, 1000.0),
                    1.0,
                    log_uniform(rng, 0.05, 0.5),
                ],
            );
            let range = rng.random_range(150.0..1000.0);
            (field, p, cam, range, [0.0, rng.random_range(1.2..6.0)])
        }
    }
}

/// The altitude of `x` over `earth`.
fn altitude(earth: Earth, x: &Vector3<f64>) -> f64 {
    match earth {
        Earth::Flat => x.y,
        Earth::Sphere { radius_m: r } => (x + Vector3::new(0.0, r, 0.0)).norm() - r,
    }
}

/// The destination of elevation `e` (radians) toward azimuth `az`: its line of sight's
/// point at horizontal range `range`.
fn sight(cam: &Vector3<f64>, range: f64, e: f64, az: f64) -> [f64; 3] {
    [
        cam.x + range * az.sin(),
        cam.y + range * e.tan(),
        cam.z + range * az.cos(),
    ]
}

/// [`sight`] as an artist places it: a line of sight that meets the ground before `range`
/// (an inferior image, seen on the road) has its point pulled in along it to 1 cm above the
/// ground, where a scene file takes it; the line of sight, all a destination says, is kept.
fn destination(earth: Earth, cam: &Vector3<f64>, range: f64, e: f64, az: f64) -> [f64; 3] {
    const ABOVE_M: f64 = 0.01;
    let at = |r: f64| Vector3::from(sight(cam, r, e, az));
    if altitude(earth, &at(range)) >= ABOVE_M {
        return sight(cam, range, e, az);
    }
    // The camera is above the ground: bisect for the range where the sight is ABOVE_M up.
    let (mut lo, mut hi) = (0.0, range);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if altitude(earth, &at(mid)) >= ABOVE_M {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    sight(cam, lo, e, az)
}

/// A ray of the fan: its elevation (radians) and where it lands on the object.
type Landing = (f64, Vector3<f64>);

/// The images of the object (altitudes `object` at range `range`, azimuth `az`) the truth
/// shows: the fan's runs of rays landing on it, each monotonic in height, with the point
/// where each ray of the run lands.
fn images(
    problem: &Problem,
    truth: &[f64],
    range: f64,
    az: f64,
    object: [f64; 2],
) -> Vec<(Image, Vec<Landing>)> {
    let cam = problem.camera;
    let earth = problem.field.earth;
    let elevation = |h: f64| {
        let x = Vector3::from(at(earth, &cam, range, h, az));
        (x.y - cam.y).atan2((x - cam).xz().norm())
    };
    let (lo, hi) = (elevation(object[0]), elevation(object[1]));
    let span = hi - lo;
    let (e0, e1) = (lo - 1.5 * span, hi + 2.5 * span);
    let landed: Vec<(f64, Option<Vector3<f64>>)> = (0..FAN)
        .map(|k| {
            let e = e0 + (e1 - e0) * k as f64 / (FAN - 1) as f64;
            let x = path_point_at_range(problem, truth, sight(&cam, range, e, az), range);
            (e, x)
        })
        .collect();
    let mut out = Vec::new();
    let mut run: Vec<Landing> = Vec::new();
    let mut close = |run: &mut Vec<Landing>| {
        if run.len() >= MIN_RAYS {
            let (first, last) = (run[0], run[run.len() - 1]);
            out.push((
                Image {
                    first: first.0,
                    last: last.0,
                    from: altitude(earth, &first.1),
                    to: altitude(earth, &last.1),
                },
                std::mem::take(run),
            ));
        }
        run.clear();
    };
    for (e, x) in landed {
        let on = x.filter(|x| (object[0]..=object[1]).contains(&altitude(earth, x)));
        let Some(x) = on else {
            close(&mut run);
            continue;
        };
        let h = altitude(earth, &x);
        let turned = match run.as_slice() {
            [.., a, b] => {
                let (ha, hb) = (altitude(earth, &a.1), altitude(earth, &b.1));
                (hb - ha) * (h - hb) < 0.0
            }
            _ => false,
        };
        if turned {
            // The fold is the last ray of one image and the first of the next.
            let fold = run[run.len() - 1];
            close(&mut run);
            run.push(fold);
        }
        run.push((e, x));
    }
    close(&mut run);
    out
}

/// The kind the images of an object (altitudes `object`) show: the object's straight
/// elevations `straight` (foot, top), whether the straight view hides its foot below the
/// horizon, and whether the layer is a hot road's.
pub fn classify(
    images: &[Image],
    straight: [f64; 2],
    object: [f64; 2],
    hidden_foot: bool,
    road: bool,
) -> Option<Kind> {
    let inverted = images.iter().filter(|i| i.inverted()).count();
    match (images.len(), inverted) {
        (2, 1) if road && images[0].inverted() => return Some(Kind::DoubleInferior),
        (2..=3, 1..) if !road => return Some(Kind::FataMorgana),
        (1, 0) => {}
        _ => return None,
    }
    let image = images[0];
    let whole = straight[1] - straight[0];
    // The straight view's angular size of the part of the object the image shows.
    let shown = whole * (image.to - image.from) / (object[1] - object[0]);
    let scale = (image.last - image.first) / shown.max(1e-12);
    let lift = 0.5 * (image.first + image.last) - 0.5 * (straight[0] + straight[1]);
    if hidden_foot && image.from < 1.0 {
        return Some(Kind::HullDownRestored);
    }
    if scale > 1.25 {
        Some(Kind::Towering)
    } else if scale < 0.8 {
        Some(Kind::Stooping)
    } else if lift > 0.25 * whole {
        Some(Kind::Looming)
    } else if lift < -0.25 * whole {
        Some(Kind::Sinking)
    } else {
        None
    }
}

/// The directive of `seed` of `kind`, or `None` where [`TRIES`] draws give no such scene
/// in plausible air.
pub fn directive(seed: u64, kind: Kind) -> Option<Directive> {
    let mut rng = Pcg64::seed_from_u64(seed ^ ((kind as u64) << 48));
    (0..TRIES).find_map(|_| build(&mut rng, seed, kind))
}

/// `count` directives of every kind from the seeds `first, first + 1, …` (seeds that
/// give none are skipped).
pub fn suite(first: u64, count: usize) -> Vec<Directive> {
    Kind::ALL
        .into_iter()
        .flat_map(|k| {
            (first..first + 4 * count as u64)
                .filter_map(move |s| directive(s, k))
                .take(count)
        })
        .collect()
}

fn build(rng: &mut Pcg64, seed: u64, kind: Kind) -> Option<Directive> {
    let (field, truth, cam_h, range, object) = draw(rng, kind);
    let cam = Vector3::new(0.0, cam_h, 0.0);
    let az = rng.random_range(-0.02..0.02);
    let mut problem = Problem::new(field, cam, Vec::new(), TraceSettings::default());
    let found = images(&problem, &truth, range, az, object);
    let earth = problem.field.earth;
    let elevation = |x: Vector3<f64>| (x.y - cam.y).atan2((x - cam).xz().norm());
    let foot = Vector3::from(at(earth, &cam, range, object[0], az));
    let top = Vector3::from(at(earth, &cam, range, object[1], az));
    // The straight view hides the foot where its line of sight dips below the horizon
    // before it.
    let hidden_foot = match earth {
        Earth::Flat => false,
        Earth::Sphere { radius_m: r } => {
            let dip = -((r / (r + cam_h)).acos());
            elevation(foot) < dip
        }
    };
    let road = kind == Kind::DoubleInferior;
    let list: Vec<Image> = found.iter().map(|(i, _)| *i).collect();
    if classify(
        &list,
        [elevation(foot), elevation(top)],
        object,
        hidden_foot,
        road,
    ) != Some(kind)
    {
        return None;
    }
    for (_, rays) in &found {
        let mid = rays[rays.len() / 2];
        for (e, x) in [rays[0], rays[rays.len() - 1], mid] {
            problem.pairs.push(PointPair {
                source: x.into(),
                destination: destination(earth, &cam, range, e, az),
            });
        }
    }
    if problem
        .distances(&truth)
        .ok()?
        .iter()
        .any(|&d| d > crate::suite::ANCHOR_MISS_M)
    {
        return None;
    }
    problem.limits = Some(Limits::default().scaled(0.95));
    if problem.violation(&truth) > 0.0 {
        return None;
    }
    problem.limits = Some(Limits::default());
    problem.regularization = REGULARIZATION;
    // Framed as an artist frames the shot: every image in view, with room around them.
    let (e_lo, e_hi) = list
        .iter()
        .flat_map(|i| [i.first, i.last])
        .chain([elevation(foot), elevation(top)])
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), e| {
            (a.min(e), b.max(e))
        });
    let centre = 0.5 * (e_lo + e_hi);
    let camera = Camera {
        position: cam.into(),
        look_at: sight(&cam, range, centre, az),
        up: [0.0, 1.0, 0.0],
        fov_y_deg: (2.0 * (e_hi - e_lo)).to_degrees().max(0.2),
        width: 1280,
        height: 720,
        shift: [0.0, 0.0],
        pixel_aspect: 1.0,
    };
    let start = problem.field.default_params();
    Some(Directive {
        seed,
        kind,
        range_m: range,
        object,
        images: list,
        problem,
        camera,
        truth,
        start,
    })
}

impl Directive {
    /// The directive as an artist's scene file: a segment per image (reversed ends for an
    /// inverted one) and the image's middle point as a pair.
    pub fn to_toml(&self) -> String {
        let mut s = format!(
            "# directive {} ({}): an object {:.1} m tall {:.0} m out, {} image(s)\n{}\n[atmosphere]\nmodel = \"logistic\"\n",
            self.seed,
            self.kind.name(),
            self.object[1] - self.object[0],
            self.range_m,
            self.images.len(),
            self.camera.to_toml(),
        );
        if let Earth::Sphere { radius_m } = self.problem.field.earth {
            let _ = write!(
                s,
                "\n[world]\nearth = \"sphere\"\nearth_radius_m = {radius_m:?}\n"
            );
        }
        for (k, triple) in self.problem.pairs.chunks(3).enumerate() {
            let [a, b, m] = [triple[0], triple[1], triple[2]];
            let how = if self.images[k].inverted() {
                "inverted"
            } else {
                "erect"
            };
            let _ = write!(
                s,
                "\n[[segments]]\nname = \"image {k} ({how})\"\nsource = [{}, {}]\ndestination = [{}, {}]\nsamples = 2\n\n[[pairs]]\nname = \"image {k} middle\"\nsource = {}\ndestination = {}\n",
                toml_point(a.source),
                toml_point(b.source),
                toml_point(a.destination),
                toml_point(b.destination),
                toml_point(m.source),
                toml_point(m.destination),
            );
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_kind_is_drawn_met_by_its_truth_and_reproducible() {
        for kind in Kind::ALL {
            let d = (0..8)
                .find_map(|s| directive(s, kind))
                .unwrap_or_else(|| panic!("no {} directive in 8 seeds", kind.name()));
            let miss = d.problem.distances(&d.truth).unwrap();
            assert!(miss.iter().all(|&m| m <= 1e-4), "{}: {miss:?}", kind.name());
            assert_eq!(d.problem.pairs.len(), 3 * d.images.len());
            let again = directive(d.seed, kind).unwrap();
            assert_eq!(again.problem.pairs, d.problem.pairs);
        }
    }

    #[test]
    fn the_images_say_the_kind() {
        let erect = |first, last, from, to| Image {
            first,
            last,
            from,
            to,
        };
        let straight = [0.0, 1e-3];
        // Upright, the object's whole height, twice as tall on the sensor: towering.
        let t = [erect(0.0, 2e-3, 0.0, 30.0)];
        assert_eq!(
            classify(&t, straight, [0.0, 30.0], false, false),
            Some(Kind::Towering)
        );
        // Same size, lifted by its own height: looming.
        let l = [erect(1e-3, 2e-3, 0.0, 30.0)];
        assert_eq!(
            classify(&l, straight, [0.0, 30.0], false, false),
            Some(Kind::Looming)
        );
        // Erect then inverted above it: a Fata Morgana.
        let f = [erect(0.0, 1e-3, 0.0, 30.0), erect(1e-3, 2e-3, 30.0, 0.0)];
        assert_eq!(
            classify(&f, straight, [0.0, 30.0], false, false),
            Some(Kind::FataMorgana)
        );
        // Over the road, inverted below erect: the double inferior image.
        let d = [erect(-1e-3, 0.0, 5.0, 0.0), erect(0.0, 1e-3, 0.0, 5.0)];
        assert_eq!(
            classify(&d, straight, [0.0, 5.0], false, true),
            Some(Kind::DoubleInferior)
        );
    }
}
