//! Where around the camera the triangles are: a light path of an altitude-only field, and a
//! straight ray, stay in the vertical plane of their launch azimuth (about the camera's up,
//! [`Upright`]), so a chord of one can meet a triangle only if the triangles of that azimuth
//! reach its distances from the camera's vertical and its heights. Every other chord skips the BVH (the renderer screens
//! its path tables' chords so; a straight ray's one chord is cheaper to query than to
//! screen). The sea demos' ships
//! and coast stand kilometres out in a few degrees of the view; their sky and water walked
//! kilometres of chords through the BVH for nothing otherwise.

use crate::upright::Upright;
use crate::world::World;
use nalgebra::Vector3;
use std::f64::consts::{PI, TAU};

/// Squared distances from the axis and heights (along up, from the camera) that the
/// triangles of one azimuth bin reach:
/// `[d_min², d_max², y_min, y_max]`, empty (`d_min > d_max`) where there are none (squares, so
/// that a chord is screened without a square root).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Extent([f64; 4]);

impl Extent {
    const EMPTY: Extent = Extent([
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ]);

    fn join(&mut self, o: &Extent) {
        let (a, b) = (&mut self.0, o.0);
        a[0] = a[0].min(b[0]);
        a[1] = a[1].max(b[1]);
        a[2] = a[2].min(b[2]);
        a[3] = a[3].max(b[3]);
    }

    /// Whether a chord running out from the axis between squared distances `d2` and heights
    /// `y` (either order) can reach these triangles.
    pub fn may_meet(&self, d2: [f64; 2], y: [f64; 2]) -> bool {
        let [dl, dh, yl, yh] = self.0;
        y[0].min(y[1]) <= yh
            && y[0].max(y[1]) >= yl
            && d2[0].min(d2[1]) <= dh
            && d2[0].max(d2[1]) >= dl
    }
}

/// Azimuth bins around the camera's up, each with the [`Extent`] of the triangles in it.
pub struct Azimuths {
    frame: Upright,
    per_bin: f64,
    bins: Vec<Extent>,
}

/// The angle `a` wrapped into `(−π, π]`.
fn wrap(a: f64) -> f64 {
    a.sin().atan2(a.cos())
}

/// How far the nearest point of segment `a`–`b` is from the origin (2D).
fn segment_distance(a: [f64; 2], b: [f64; 2]) -> f64 {
    let d = [b[0] - a[0], b[1] - a[1]];
    let len2 = d[0] * d[0] + d[1] * d[1];
    let t = if len2 > 0.0 {
        (-(a[0] * d[0] + a[1] * d[1]) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a[0] + t * d[0]).hypot(a[1] + t * d[1])
}

impl Azimuths {
    /// The triangles of `world` binned by azimuth around the up of `frame`, in
    /// bins of `bin_rad` (a pixel's angle: a path's own azimuth is exact, so finer bins only
    /// cost memory), each triangle widened by a bin either side and a centimetre in
    /// distance and height.
    pub fn of(world: &World, frame: &Upright, bin_rad: f64) -> Azimuths {
        let count = ((TAU / bin_rad).ceil() as usize).clamp(64, 1 << 20);
        let per_bin = TAU / count as f64;
        let mut bins = vec![Extent::EMPTY; count];
        let bin = |a: f64| (((a + PI) / per_bin) as isize).rem_euclid(count as isize) as usize;
        const SLACK_M: f64 = 0.01;
        for t in &world.mesh.triangles {
            let local = t.map(|v| frame.local(&Vector3::new(v[0], v[1], v[2]).cast()));
            let p = local.map(|l| l.0);
            let ys = local.map(|l| l.1);
            let around = contains_origin(&p);
            let near = if around {
                0.0
            } else {
                (0..3)
                    .map(|i| segment_distance(p[i], p[(i + 1) % 3]))
                    .fold(f64::INFINITY, f64::min)
            };
            let far = p.iter().map(|q| q[0].hypot(q[1])).fold(0.0, f64::max);
            let extent = Extent([
                (near - SLACK_M).max(0.0).powi(2),
                (far + SLACK_M).powi(2),
                ys.iter().copied().fold(f64::INFINITY, f64::min) - SLACK_M,
                ys.iter().copied().fold(f64::NEG_INFINITY, f64::max) + SLACK_M,
            ]);
            let (first, span) = if around {
                (0, count)
            } else {
                // Not around the axis, the triangle spans less than half a turn: its azimuths
                // relative to its first vertex's have no wrap.
                let a0 = p[0][0].atan2(p[0][1]);
                let rel = p.map(|q| wrap(q[0].atan2(q[1]) - a0));
                let lo = rel.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = rel.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                let span = ((hi - lo) / per_bin).ceil() as usize + 3;
                ((bin(a0 + lo) + count - 1) % count, span.min(count))
            };
            for k in 0..span {
                bins[(first + k) % count].join(&extent);
            }
        }
        Azimuths {
            frame: *frame,
            per_bin,
            bins,
        }
    }

    /// The bin of the azimuth of `dir` (a direction from the axis), and its horizontal part's
    /// squared length; `None` straight up or down, where every azimuth is.
    fn bin(&self, dir: &Vector3<f64>) -> Option<(usize, f64)> {
        let (x, z) = (dir.dot(&self.frame.east), dir.dot(&self.frame.north));
        if x == 0.0 && z == 0.0 {
            return None;
        }
        let a = x.atan2(z);
        let bin = (((a + PI) / self.per_bin) as usize).min(self.bins.len() - 1);
        Some((bin, x * x + z * z))
    }

    /// The extent of the triangles at every azimuth.
    fn every(&self) -> Extent {
        self.bins.iter().fold(Extent::EMPTY, |mut e, b| {
            e.join(b);
            e
        })
    }

    /// The extent of the triangles at the azimuth of `dir` (a direction from the axis).
    pub fn at(&self, dir: &Vector3<f64>) -> Extent {
        self.bin(dir)
            .map_or_else(|| self.every(), |(bin, _)| self.bins[bin])
    }

    /// The extent of the triangles within `turn` radians of the azimuth of `dir`, for a path
    /// that something (a shimmer) may have moved off its azimuth by up to `turn` as seen
    /// from the axis: an angle that moves a point by `turn·s` shifts its azimuth by up to
    /// `turn / cos(elevation)`.
    pub fn around(&self, dir: &Vector3<f64>, turn: f64) -> Extent {
        let Some((centre, level2)) = self.bin(dir) else {
            return self.every();
        };
        if turn == 0.0 {
            return self.bins[centre];
        }
        let count = self.bins.len();
        let level = (level2.sqrt() / dir.norm()).max(1e-6);
        let k = (turn / level / self.per_bin).ceil();
        if k >= (count / 2) as f64 {
            return self.every();
        }
        let k = k as usize;
        (centre + count - k..=centre + count + k).fold(Extent::EMPTY, |mut e, i| {
            e.join(&self.bins[i % count]);
            e
        })
    }
}

/// Whether the 2D triangle `p` contains (or touches) the origin.
fn contains_origin(p: &[[f64; 2]; 3]) -> bool {
    let side = |a: [f64; 2], b: [f64; 2]| a[0] * b[1] - a[1] * b[0];
    let s = [side(p[0], p[1]), side(p[1], p[2]), side(p[2], p[0])];
    s.iter().all(|x| *x >= 0.0) || s.iter().all(|x| *x <= 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Mesh;
    use crate::sky::Sky;

    fn around(mesh: Mesh) -> Azimuths {
        let world = World::new(mesh, None, Sky::new(45.0, 0.0));
        let frame = Upright::of(
            &mirage_core::earth::Earth::Flat,
            &Vector3::new(0.0, 1.5, 0.0),
        );
        Azimuths::of(&world, &frame, 1e-4)
    }

    fn heading(deg: f64) -> Vector3<f64> {
        let a = deg.to_radians();
        Vector3::new(a.sin(), 0.0, a.cos())
    }

    #[test]
    fn a_chord_may_meet_only_the_triangles_of_its_azimuth_distances_and_heights() {
        // A box 1 km out along +z, 20 m wide (±0.57°), 5 m tall.
        let az = around(Mesh::cuboid(
            [-10.0, 0.0, 1000.0],
            [10.0, 5.0, 1010.0],
            [1.0; 3],
        ));
        // Heights from the camera, 1.5 m up.
        let chord = |deg: f64, d: [f64; 2], y: [f64; 2]| {
            az.at(&heading(deg))
                .may_meet([d[0] * d[0], d[1] * d[1]], [y[0] - 1.5, y[1] - 1.5])
        };
        assert!(chord(0.0, [900.0, 1100.0], [2.0, 2.0]));
        assert!(chord(0.5, [1005.0, 1006.0], [4.0, 6.0]));
        assert!(!chord(0.0, [100.0, 900.0], [2.0, 2.0]), "short of it");
        assert!(!chord(0.0, [1100.0, 2000.0], [2.0, 2.0]), "beyond it");
        assert!(!chord(0.0, [900.0, 1100.0], [6.0, 9.0]), "above it");
        assert!(!chord(0.7, [900.0, 1100.0], [2.0, 2.0]), "beside it");
        assert!(
            !chord(180.0, [900.0, 1100.0], [2.0, 2.0]),
            "behind the camera"
        );
        // Around the ±180° seam, behind the camera.
        let az = around(Mesh::cuboid(
            [-10.0, 0.0, -1010.0],
            [10.0, 5.0, -1000.0],
            [1.0; 3],
        ));
        let holds = |deg: f64| az.at(&heading(deg)).may_meet([0.0, 4e6], [0.0, 3.0]);
        assert!(holds(180.0) && holds(179.5) && holds(-179.5));
        assert!(!holds(178.0) && !holds(0.0));
        // A box around the axis holds every azimuth, from the axis out.
        let az = around(Mesh::cuboid(
            [-10.0, 0.0, -10.0],
            [10.0, 5.0, 10.0],
            [1.0; 3],
        ));
        assert!((0..36).all(|k| {
            az.at(&heading(k as f64 * 10.0))
                .may_meet([0.0, 1.0], [2.0, 2.0])
        }));
    }

    #[test]
    fn a_path_turned_off_its_azimuth_may_meet_what_lies_within_the_turn() {
        // The box of the test above, 0.57° either side of +z.
        let az = around(Mesh::cuboid(
            [-10.0, 0.0, 1000.0],
            [10.0, 5.0, 1010.0],
            [1.0; 3],
        ));
        let holds = |deg: f64, turn_deg: f64| {
            az.around(&heading(deg), turn_deg.to_radians())
                .may_meet([0.0, 4e6], [0.0, 2.0])
        };
        // 0.7° out: beside it unturned, reached by a turn of 0.2° (0.13° needed).
        assert!(!holds(0.7, 0.0) && !holds(0.7, 0.05));
        assert!(holds(0.7, 0.2) && holds(-0.7, 0.2));
        assert!(!holds(5.0, 1.0), "a turn short of it");
        // Looking 60° down, a turn of 0.1° moves the azimuth by up to 0.2°.
        let down = Vector3::new(0.7f64.to_radians().sin() * 0.5, -(3.0f64.sqrt()) / 2.0, 0.5);
        assert!(
            az.around(&down, 0.1f64.to_radians())
                .may_meet([0.0, 4e6], [0.0, 2.0])
        );
        assert!(
            !az.around(&down, 0.05f64.to_radians())
                .may_meet([0.0, 4e6], [0.0, 2.0])
        );
        // Wide turns, across the ±180° seam and beyond half a turn (everything), and straight
        // down (everything).
        assert!(holds(-120.0, 125.0) && !holds(-120.0, 115.0));
        assert!(holds(180.0, 190.0));
        assert!(
            az.around(&Vector3::new(0.0, -1.0, 0.0), 1e-3)
                .may_meet([0.0, 4e6], [0.0, 2.0])
        );
    }
}
