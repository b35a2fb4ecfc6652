//! Scenes that are solvable by construction, for measuring the solver rather than tuning it.
//!
//! A [`Case`] starts from a random *truth* field (logistic hot road, cold sea or both, a 2D
//! backdrop scene, APM hot road or inversion, constant gradient; strong and weak; near and
//! far; the standard atmosphere's inversion over the round Earth on request), places 1–4
//! destinations, traces the truth's light path toward each and puts the
//! source on that path. Truths are plausible air: drawn from ranges real air spans (hot
//! layers of a few to ~55 K, inversions of 3–25 K), and a case whose truth comes within 5 %
//! of a plausibility limit ([`crate::physical::Limits`]) is not drawn. A case's problem
//! keeps to the limits and carries the least-change rows, as a scene's does by default. Anchors are kept only where the truth's path passes within
//! [`ANCHOR_MISS_M`] of the anchor point itself. The truth therefore meets every pair to
//! within a tenth of a millimetre, so a solver that misses a pair (or calls it infeasible)
//! has failed, not the scene. The solve starts from the model's defaults, as a new user's
//! scene does. Cases are reproducible from their seed (PCG64 from `rand_pcg`).

use crate::camera::{Camera, toml_point};
use crate::earth::{EARTH_RADIUS_M, Earth};
use crate::field::{Apm, IndexField, Model, Pressure, Standard};
use crate::pairs::PointPair;
use crate::path::TraceSettings;
use crate::physical::Limits;
use crate::solver::{Problem, REGULARIZATION};
use nalgebra::Vector3;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;
use std::fmt::Write;

/// Largest miss of an anchor by the truth's path that a case accepts, metres.
pub const ANCHOR_MISS_M: f64 = 1e-4;

/// How close to the plausibility limits a truth may come: within 95 % of each.
const TRUTH_MARGIN: f64 = 0.95;

/// The kind of truth field and pair layout.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Family {
    /// Logistic hot layer: destinations on the road 40–250 m out, sources beyond.
    HotRoad,
    /// Logistic inversion: destinations above it 0.8–5 km out.
    ColdSea,
    /// Both layers, destinations of either kind.
    Mixed,
    /// An inversion with every pair on one backdrop plane (thesis Fig. 6.6).
    Backdrop,
    /// The APM model: a hot spot over the road.
    ApmRoad,
    /// The APM model: a temperature inversion over the sea.
    ApmSea,
    /// The constant-gradient model.
    Gradient,
    /// The standard atmosphere over the sphere with an inversion 2–15 km out: the solver
    /// designs its temperature terms. Not in [`Family::ALL`] (which fixes the seeds of the
    /// logistic, APM and gradient suite); drawn by [`case_of`].
    StandardSea,
}

impl Family {
    pub const ALL: [Family; 7] = [
        Family::HotRoad,
        Family::ColdSea,
        Family::Mixed,
        Family::Backdrop,
        Family::ApmRoad,
        Family::ApmSea,
        Family::Gradient,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Family::HotRoad => "hot-road",
            Family::ColdSea => "cold-sea",
            Family::Mixed => "mixed",
            Family::Backdrop => "backdrop",
            Family::ApmRoad => "apm-road",
            Family::ApmSea => "apm-sea",
            Family::Gradient => "gradient",
            Family::StandardSea => "standard-sea",
        }
    }

    /// The family of a name [`Family::name`] gives.
    pub fn from_name(name: &str) -> Option<Family> {
        Family::ALL
            .into_iter()
            .chain([Family::StandardSea])
            .find(|f| f.name() == name)
    }

    /// Whether destinations sit on the road (inferior) rather than above a layer (superior).
    fn road(self) -> bool {
        matches!(self, Family::HotRoad | Family::ApmRoad)
    }
}

/// One solvable scene.
#[derive(Clone, Debug)]
pub struct Case {
    pub seed: u64,
    pub family: Family,
    pub problem: Problem,
    pub camera: Camera,
    /// The field that meets every pair (effective parameters).
    pub truth: Vec<f64>,
    /// Where a solve starts: the model's defaults.
    pub start: Vec<f64>,
}

impl Case {
    /// The case after a 5 cm drag that keeps it solvable by construction: the first
    /// non-anchor pair's destination moves 5 cm up and its source follows the truth's path
    /// (to the same horizontal range as before). `None` where the case has no such pair or the
    /// moved path no longer reaches that range.
    pub fn dragged(&self) -> Option<Problem> {
        let (i, moved) = self.drifted(1, 0.05)?;
        let mut problem = self.problem.clone();
        problem.pairs[i] = moved[1];
        Some(problem)
    }

    /// A shot of `frames + 1` frames that stays solvable by construction: the first
    /// non-anchor pair's destination rises `step_m` a frame and its source follows the
    /// truth's path (to the same horizontal range). The pair's index and its pair at each
    /// frame, the first the case's own; `None` where the case has no such pair or a moved
    /// path no longer reaches that range.
    pub fn drifted(&self, frames: usize, step_m: f64) -> Option<(usize, Vec<PointPair>)> {
        let i = self.problem.pairs.iter().position(|p| !p.is_anchor())?;
        let pair = self.problem.pairs[i];
        let range = (pair.source() - self.problem.camera).xz().norm();
        let mut out = vec![pair];
        let mut problem = self.problem.clone();
        for f in 1..=frames {
            let mut destination = pair.destination;
            destination[1] += step_m * f as f64;
            let source = path_point_at_range(&self.problem, &self.truth, destination, range)?;
            problem.pairs[i] = PointPair {
                source: source.into(),
                destination,
            };
            let d = problem.distances(&self.truth).ok()?;
            if d.iter().any(|&d| d > ANCHOR_MISS_M) {
                return None;
            }
            out.push(problem.pairs[i]);
        }
        Some((i, out))
    }

    /// The case as a scene file for `mirage solve` (truth not included).
    pub fn to_toml(&self) -> String {
        let mut s = format!(
            "# suite case {} ({}): solvable by construction\n{}\n[atmosphere]\nmodel = \"{}\"\n",
            self.seed,
            self.family.name(),
            self.camera.to_toml(),
            self.problem.field.model.name()
        );
        if let Earth::Sphere { radius_m } = self.problem.field.earth {
            let _ = write!(
                s,
                "\n[world]\nearth = \"sphere\"\nearth_radius_m = {radius_m:?}\n"
            );
        }
        for p in &self.problem.pairs {
            let _ = write!(
                s,
                "\n[[pairs]]\nsource = {}\ndestination = {}\n",
                toml_point(p.source),
                toml_point(p.destination)
            );
        }
        s
    }
}

pub(crate) fn log_uniform(rng: &mut Pcg64, lo: f64, hi: f64) -> f64 {
    (rng.random_range(lo.ln()..hi.ln())).exp()
}

/// Logistic parameters (Eq. 4.3) from the three layer amplitudes `A_i = k_s·n_i/Σn`.
pub(crate) fn logistic(amp: [f64; 3], h_ciso: f64, widths: [f64; 3]) -> Vec<f64> {
    let k_s: f64 = amp.iter().sum();
    let top = amp.iter().copied().fold(0.0, f64::max);
    let [a_bg, a_inv, a_hs] = widths;
    vec![
        amp[0] / top,
        amp[1] / top,
        amp[2] / top,
        h_ciso,
        a_bg,
        a_inv,
        a_hs,
        k_s,
    ]
}

/// A random truth field of the family, and the height of its bending layer.
fn truth(rng: &mut Pcg64, family: Family) -> (IndexField, Vec<f64>, f64) {
    let weak_bg = |rng: &mut Pcg64| log_uniform(rng, 1e-7, 2e-5);
    match family {
        Family::HotRoad => {
            let p = logistic(
                [weak_bg(rng), 0.0, log_uniform(rng, 1.5e-5, 1e-4)],
                rng.random_range(5.0..30.0),
                [
                    log_uniform(rng, 30.0, 1000.0),
                    1.0,
                    log_uniform(rng, 0.05, 0.5),
                ],
            );
            (IndexField::new(Model::Logistic), p, 0.0)
        }
        Family::ColdSea | Family::Backdrop | Family::Mixed => {
            let h = rng.random_range(3.0..30.0);
            let hot = if family == Family::Mixed {
                log_uniform(rng, 1.5e-5, 1e-4)
            } else {
                0.0
            };
            let p = logistic(
                [weak_bg(rng), log_uniform(rng, 3e-6, 2.5e-5), hot],
                h,
                [
                    log_uniform(rng, 30.0, 1000.0),
                    log_uniform(rng, 0.5, 5.0),
                    log_uniform(rng, 0.05, 0.5),
                ],
            );
            (IndexField::new(Model::Logistic), p, h)
        }
        Family::ApmRoad | Family::ApmSea => {
            let field = IndexField::new(Model::Apm(Apm::new(Pressure::Hydrostatic)));
            let t0 = rng.random_range(275.0..315.0);
            let r_t = rng.random_range(-0.01..-0.002);
            let p = if family == Family::ApmRoad {
                vec![
                    t0,
                    r_t,
                    0.0,
                    10.0,
                    1.0,
                    rng.random_range(3.0..30.0),
                    0.0,
                    log_uniform(rng, 0.05, 1.0),
                ]
            } else {
                vec![
                    t0,
                    r_t,
                    rng.random_range(-15.0..-2.0),
                    rng.random_range(3.0..30.0),
                    log_uniform(rng, 0.3, 5.0),
                    0.0,
                    0.0,
                    0.5,
                ]
            };
            let h = p[3];
            (field, p, if family == Family::ApmRoad { 0.0 } else { h })
        }
        Family::StandardSea => {
            let mut field = IndexField::new(Model::Standard(Standard::default()));
            field.earth = Earth::Sphere {
                radius_m: EARTH_RADIUS_M,
            };
            let h = rng.random_range(5.0..40.0);
            let p = vec![
                288.15,
                101_325.0,
                0.0,
                rng.random_range(-3.0..0.0),
                log_uniform(rng, 0.5, 5.0),
                rng.random_range(2.0..15.0),
                h,
                log_uniform(rng, 2.0, 20.0),
            ];
            (field, p, h)
        }
        Family::Gradient => {
            let alpha =
                log_uniform(rng, 1e-8, 2e-6) * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            (
                IndexField::new(Model::Gradient),
                vec![1.000_293 + rng.random_range(-5e-5..5e-5), alpha],
                10.0,
            )
        }
    }
}

/// The point of the truth's path toward `destination` at horizontal range `range`, or `None`
/// where the path ends before it.
pub(crate) fn path_point_at_range(
    problem: &Problem,
    truth: &[f64],
    destination: [f64; 3],
    range: f64,
) -> Option<Vector3<f64>> {
    let mut probe = problem.clone();
    // A far provisional source lets the path run past `range`.
    let far = problem.camera + (Vector3::from(destination) - problem.camera) * 4.0;
    probe.pairs = vec![PointPair {
        source: far.into(),
        destination,
    }];
    let path = probe.trace_pair::<f64>(truth, 0).ok()?;
    let r = |x: &Vector3<f64>| (x - problem.camera).xz().norm();
    let k = path.samples.iter().position(|s| r(&s.x) >= range)?;
    if k == 0 {
        return None;
    }
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if r(&path.position_in_segment(k - 1, mid)) < range {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(path.position_in_segment(k - 1, 0.5 * (lo + hi)))
}

/// A point at horizontal range `range`, altitude `h` over `earth` and azimuth `az`
/// (radians, about +z).
pub(crate) fn at(earth: Earth, camera: &Vector3<f64>, range: f64, h: f64, az: f64) -> [f64; 3] {
    let (x, z) = (camera.x + range * az.sin(), camera.z + range * az.cos());
    let y = match earth {
        Earth::Flat => h,
        Earth::Sphere { radius_m: r } => ((r + h).powi(2) - x * x - z * z).sqrt() - r,
    };
    [x, y, z]
}

/// One non-anchor pair of the family, if the truth's path allows it.
fn lifted_pair(
    rng: &mut Pcg64,
    family: Family,
    problem: &Problem,
    truth: &[f64],
    layer_h: f64,
    backdrop: f64,
) -> Option<PointPair> {
    let cam = problem.camera;
    let road = family.road() || (family == Family::Mixed && rng.random_bool(0.5));
    let az = rng.random_range(-0.08..0.08);
    let destination = if road {
        let range = rng.random_range(40.0..250.0);
        at(
            problem.field.earth,
            &cam,
            range,
            rng.random_range(0.0..0.2),
            az,
        )
    } else {
        let range = match family {
            Family::Backdrop => backdrop,
            Family::StandardSea => rng.random_range(2000.0..15_000.0),
            _ => rng.random_range(800.0..5000.0),
        };
        let h = (layer_h + rng.random_range(-0.2..1.5) * (layer_h + 5.0)).max(0.5);
        at(
            problem.field.earth,
            &cam,
            range,
            h,
            if family == Family::Backdrop {
                2.0 * az
            } else {
                az
            },
        )
    };
    let d_range = (Vector3::from(destination) - cam).xz().norm();
    // Road images show what lies beyond them; a superior image shows what is at its range.
    let range = if road {
        d_range * rng.random_range(1.1..3.0)
    } else {
        d_range
    };
    let source = path_point_at_range(problem, truth, destination, range)
        .or_else(|| path_point_at_range(problem, truth, destination, 0.7 * d_range))?;
    let source: [f64; 3] = source.into();
    (source[1] > 0.0 && (Vector3::from(source) - Vector3::from(destination)).norm() > 0.01)
        .then_some(PointPair {
            source,
            destination,
        })
}

/// An anchor the truth meets, if one is found in a few tries.
fn anchor(
    rng: &mut Pcg64,
    family: Family,
    problem: &Problem,
    truth: &[f64],
    backdrop: f64,
) -> Option<PointPair> {
    let cam = problem.camera;
    for _ in 0..24 {
        let range = match family {
            Family::Backdrop => backdrop,
            Family::StandardSea => log_uniform(rng, 500.0, 10_000.0),
            f if f.road() => rng.random_range(20.0..300.0),
            _ => log_uniform(rng, 100.0, 3000.0),
        };
        let h = rng.random_range(0.3..(cam.y + 3.0));
        let az = rng.random_range(-0.1..0.1);
        let x = at(problem.field.earth, &cam, range, h, az);
        let mut probe = problem.clone();
        probe.pairs = vec![PointPair {
            source: x,
            destination: x,
        }];
        if probe.distances(truth).is_ok_and(|d| d[0] <= ANCHOR_MISS_M) {
            return Some(probe.pairs[0]);
        }
    }
    None
}

/// The case of `seed`, or `None` where the drawn truth admits no such scene (the suite
/// then draws the next seed).
pub fn case(seed: u64) -> Option<Case> {
    let mut rng = Pcg64::seed_from_u64(seed);
    let family = Family::ALL[rng.random_range(0..Family::ALL.len())];
    build(rng, seed, family)
}

/// The case of `seed` in `family`, or `None` as for [`case`].
pub fn case_of(seed: u64, family: Family) -> Option<Case> {
    build(Pcg64::seed_from_u64(seed), seed, family)
}

fn build(mut rng: Pcg64, seed: u64, family: Family) -> Option<Case> {
    let (field, truth, layer_h) = truth(&mut rng, family);
    let cam = Vector3::new(0.0, rng.random_range(1.2..3.0), 0.0);
    let mut problem = Problem::new(field, cam, Vec::new(), TraceSettings::default());
    let count = rng.random_range(1..=4);
    let anchors = if count > 1 {
        rng.random_range(0..count)
    } else {
        0
    };
    let backdrop = rng.random_range(800.0..4000.0);
    for _ in 0..count - anchors {
        let pair = (0..8)
            .find_map(|_| lifted_pair(&mut rng, family, &problem, &truth, layer_h, backdrop))?;
        problem.pairs.push(pair);
    }
    for _ in 0..anchors {
        if let Some(a) = anchor(&mut rng, family, &problem, &truth, backdrop) {
            problem.pairs.push(a);
        }
    }
    // The construction's own check: the truth meets every pair of the final problem.
    let d = problem.distances(&truth).ok()?;
    if d.iter().any(|&d| d > ANCHOR_MISS_M) {
        return None;
    }
    // Plausible by a margin over the heights the pairs use, then held to the limits.
    problem.limits = Some(Limits::default().scaled(TRUTH_MARGIN));
    if problem.violation(&truth) > 0.0 {
        return None;
    }
    problem.limits = Some(Limits::default());
    problem.regularization = REGULARIZATION;
    let first = problem.pairs[0].destination;
    let camera = Camera {
        position: cam.into(),
        look_at: [first[0], cam.y + (first[1] - cam.y) * 0.5, first[2]],
        up: [0.0, 1.0, 0.0],
        fov_y_deg: 4.0,
        width: 1280,
        height: 720,
        shift: [0.0, 0.0],
        pixel_aspect: 1.0,
    };
    let start = problem.field.default_params();
    Some(Case {
        seed,
        family,
        problem,
        camera,
        truth,
        start,
    })
}

/// `count` cases from the seeds `first, first + 1, …` (seeds that give no case are skipped).
pub fn suite(first: u64, count: usize) -> Vec<Case> {
    (first..).filter_map(case).take(count).collect()
}

/// As [`suite`], every case of `family`.
pub fn suite_of(family: Family, first: u64, count: usize) -> Vec<Case> {
    (first..)
        .filter_map(|seed| case_of(seed, family))
        .take(count)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cases_are_met_by_their_truth_and_reproducible() {
        let cases = suite(0, 60);
        assert_eq!(cases.len(), 60);
        for c in &cases {
            let d = c.problem.distances(&c.truth).unwrap();
            assert!(d.iter().all(|&d| d <= ANCHOR_MISS_M), "{}: {d:?}", c.seed);
            let again = case(c.seed).unwrap();
            assert_eq!(again.problem.pairs, c.problem.pairs);
        }
        let families: std::collections::BTreeSet<_> = cases.iter().map(|c| c.family).collect();
        assert_eq!(families.len(), Family::ALL.len());
    }
}
