//! The camera's upright frame: its position, its up — the Earth's radial there, the vertical
//! over a plane — and two horizontal axes. An altitude-only field is symmetric about that
//! axis (over a sphere, any axis through the centre), so a light path launched at some
//! elevation is the same curve in every azimuth's vertical plane: one path table in the
//! plane of `north` and `up` serves every pixel, and the triangles are binned by azimuth
//! about the same axis ([`crate::azimuths`]).

use mirage_core::earth::Earth;
use nalgebra::Vector3;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Upright {
    pub origin: Vector3<f64>,
    pub up: Vector3<f64>,
    /// The world's `+z` made horizontal, and `up × north`: exactly `+z` and `+x` over a
    /// plane.
    pub north: Vector3<f64>,
    pub east: Vector3<f64>,
}

impl Upright {
    /// The upright frame at `origin` over `earth`.
    pub fn of(earth: &Earth, origin: &Vector3<f64>) -> Upright {
        let up = earth.up(origin);
        let z = Vector3::z();
        let north = (z - up * up.dot(&z))
            .try_normalize(1e-12)
            .unwrap_or_else(|| up.cross(&Vector3::x()).normalize());
        Upright {
            origin: *origin,
            up,
            north,
            east: up.cross(&north),
        }
    }

    /// `p` relative to the origin: its `[east, north]` coordinates and its height along up.
    pub fn local(&self, p: &Vector3<f64>) -> ([f64; 2], f64) {
        let r = p - self.origin;
        ([r.dot(&self.east), r.dot(&self.north)], r.dot(&self.up))
    }

    /// A direction's elevation (radians) and its horizontal part as a unit vector (`north`
    /// for straight up or down).
    pub fn split(&self, dir: &Vector3<f64>) -> (f64, Vector3<f64>) {
        let along = dir.dot(&self.up);
        let elevation = (along / dir.norm()).clamp(-1.0, 1.0).asin();
        let horizontal = (dir - self.up * along)
            .try_normalize(1e-12)
            .unwrap_or(self.north);
        (elevation, horizontal)
    }

    /// The point `d` out along the unit horizontal `horizontal` and `h` up from the origin.
    pub fn point(&self, horizontal: &Vector3<f64>, d: f64, h: f64) -> Vector3<f64> {
        self.origin + horizontal * d + self.up * h
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn over_a_plane_the_frame_is_the_worlds_and_over_a_sphere_its_up_is_the_radial() {
        let o = Vector3::new(3.0, 2.0, -4.0);
        let flat = Upright::of(&Earth::Flat, &o);
        assert_eq!(
            (flat.up, flat.north, flat.east),
            (Vector3::y(), Vector3::z(), Vector3::x())
        );
        let p = Vector3::new(5.0, 7.0, 1.0);
        assert_eq!(flat.local(&p), ([2.0, 5.0], 5.0));
        let earth = Earth::Sphere { radius_m: 6.371e6 };
        let far = Vector3::new(20_000.0, 10.0, 5_000.0);
        let round = Upright::of(&earth, &far);
        let radial = (far - Vector3::new(0.0, -6.371e6, 0.0)).normalize();
        assert!((round.up - radial).norm() < 1e-15);
        for (a, b) in [
            (round.up, round.north),
            (round.north, round.east),
            (round.east, round.up),
        ] {
            assert!(a.dot(&b).abs() < 1e-15 && (b.norm() - 1.0).abs() < 1e-15);
        }
        // A direction rebuilt from its elevation and horizontal part.
        let dir = Vector3::new(0.3, 0.01, 0.9).normalize();
        let (e, hz) = round.split(&dir);
        let back = round.point(&hz, e.cos(), e.sin()) - far;
        assert!((back - dir).norm() < 1e-10);
    }
}
