//! A pinhole camera: the viewpoint of every pair's light path and the pixel scale of residuals.
//!
//! Pixel coordinates have their origin at the top-left corner of the image, `x` to the right
//! and `y` down; pixel `(i, j)` covers `[i, i+1) × [j, j+1)`.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// A pinhole camera.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Camera {
    pub position: [f64; 3],
    pub look_at: [f64; 3],
    pub up: [f64; 3],
    pub fov_y_deg: f64,
    pub width: u32,
    pub height: u32,
    /// Lens shift, `[x, y]` (right, up), as fractions of the image's larger side measured
    /// in pixel heights: Blender's convention, which moves the image across the lens's axis
    /// without turning the camera.
    #[serde(default)]
    pub shift: [f64; 2],
    /// A pixel's width over its height (anamorphic footage: 2 for a 2× squeeze).
    #[serde(default = "square")]
    pub pixel_aspect: f64,
}

fn square() -> f64 {
    1.0
}

/// A camera's directions through image points: its basis and the angle of a pixel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pinhole {
    forward: Vector3<f64>,
    right: Vector3<f64>,
    up: Vector3<f64>,
    /// Radians per pixel, across and down (at the axis).
    per_px: [f64; 2],
    /// Where the lens's axis meets the image, pixels.
    centre: [f64; 2],
}

impl Pinhole {
    /// The (unit) direction through image point `(px, py)`.
    pub fn direction(&self, px: f64, py: f64) -> Vector3<f64> {
        (self.forward + self.right * ((px - self.centre[0]) * self.per_px[0])
            - self.up * ((py - self.centre[1]) * self.per_px[1]))
            .normalize()
    }
}

/// The largest image side a render takes, pixels.
pub const MAX_SIZE_PX: u32 = 16_384;

/// A point as a TOML array, `[x, y, z]`, each number as Rust's shortest round trip.
pub fn toml_point(x: [f64; 3]) -> String {
    format!("[{:?}, {:?}, {:?}]", x[0], x[1], x[2])
}

impl Camera {
    /// The scene file's `[camera]` table for this camera (its `up` is the file's default).
    pub fn to_toml(&self) -> String {
        let mut t = format!(
            "[camera]\nposition = {}\nlook_at = {}\nfov_y_deg = {:?}\nwidth = {}\nheight = {}\n",
            toml_point(self.position),
            toml_point(self.look_at),
            self.fov_y_deg,
            self.width,
            self.height
        );
        if self.shift != [0.0, 0.0] {
            t += &format!(
                "shift_x = {:?}\nshift_y = {:?}\n",
                self.shift[0], self.shift[1]
            );
        }
        if self.pixel_aspect != 1.0 {
            t += &format!("pixel_aspect = {:?}\n", self.pixel_aspect);
        }
        t
    }

    /// A camera with no lens shift and square pixels.
    pub fn looking(
        position: [f64; 3],
        look_at: [f64; 3],
        fov_y_deg: f64,
        width: u32,
        height: u32,
    ) -> Camera {
        Camera {
            position,
            look_at,
            up: [0.0, 1.0, 0.0],
            fov_y_deg,
            width,
            height,
            shift: [0.0, 0.0],
            pixel_aspect: 1.0,
        }
    }

    /// This camera at `width` × `height` pixels; a side not given follows the other by the
    /// camera's aspect (at least 1, at most [`MAX_SIZE_PX`]).
    pub fn sized(mut self, width: Option<u32>, height: Option<u32>) -> Camera {
        let aspect = self.width as f64 / self.height as f64;
        let scaled = |v: f64| (v.round() as u32).clamp(1, MAX_SIZE_PX);
        (self.width, self.height) = match (width, height) {
            (Some(w), Some(h)) => (w, h),
            (Some(w), None) => (w, scaled(w as f64 / aspect)),
            (None, Some(h)) => (scaled(h as f64 * aspect), h),
            (None, None) => (self.width, self.height),
        };
        self
    }

    pub fn position(&self) -> Vector3<f64> {
        Vector3::from(self.position)
    }

    /// Unit forward, right and up vectors (right-handed: right = forward × up).
    pub fn basis(&self) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        let f = (Vector3::from(self.look_at) - self.position()).normalize();
        let r = f.cross(&Vector3::from(self.up)).normalize();
        let u = r.cross(&f);
        (f, r, u)
    }

    /// Focal length in pixel heights (the vertical field of view spans the image's height).
    pub fn focal_px(&self) -> f64 {
        0.5 * self.height as f64 / (0.5 * self.fov_y_deg.to_radians()).tan()
    }

    /// Where the lens's axis meets the image, pixels: the centre moved against the shift.
    /// The shift is in units of the larger side, both sides measured in pixel heights.
    pub fn principal_point(&self) -> [f64; 2] {
        let (w, h) = (self.width as f64, self.height as f64);
        let larger = (w * self.pixel_aspect).max(h);
        [
            0.5 * w - self.shift[0] * larger / self.pixel_aspect,
            0.5 * h + self.shift[1] * larger,
        ]
    }

    /// Pixel coordinates of a world point, `None` behind the camera.
    pub fn project(&self, x: &Vector3<f64>) -> Option<[f64; 2]> {
        let (f, r, u) = self.basis();
        let d = x - self.position();
        let z = d.dot(&f);
        if z <= 0.0 {
            return None;
        }
        let k = self.focal_px() / z;
        let c = self.principal_point();
        Some([
            c[0] + k * d.dot(&r) / self.pixel_aspect,
            c[1] - k * d.dot(&u),
        ])
    }

    /// The (unit) direction through image point `(px, py)`.
    pub fn direction(&self, px: f64, py: f64) -> Vector3<f64> {
        self.pinhole().direction(px, py)
    }

    /// The camera's basis and scale, computed once for many pixels' directions.
    pub fn pinhole(&self) -> Pinhole {
        let (forward, right, up) = self.basis();
        let k = 1.0 / self.focal_px();
        Pinhole {
            forward,
            right,
            up,
            per_px: [k * self.pixel_aspect, k],
            centre: self.principal_point(),
        }
    }

    /// A miss of `residual_m` metres at a point `distance_m` from the camera, in pixels:
    /// the angle it subtends times the focal length.
    pub fn residual_px(&self, residual_m: f64, distance_m: f64) -> f64 {
        self.focal_px() * residual_m / distance_m.max(1e-9)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn projection_and_direction_are_inverse() {
        let square = Camera::looking([1.0, 1.7, -3.0], [20.0, 1.0, 900.0], 30.0, 640, 360);
        let shifted = Camera {
            shift: [0.12, -0.3],
            pixel_aspect: 1.33,
            ..square
        };
        for cam in [square, shifted] {
            for (px, py) in [(320.0, 180.0), (0.5, 0.5), (600.2, 300.7)] {
                let x = cam.position() + cam.direction(px, py) * 357.0;
                let [qx, qy] = cam.project(&x).unwrap();
                assert!((qx - px).abs() < 1e-9 && (qy - py).abs() < 1e-9);
            }
        }
        let cam = square;
        // The top edge of the image is half the vertical field of view above the axis.
        let (f, _, _) = cam.basis();
        let top = cam.direction(320.0, 0.0);
        assert!((top.dot(&f).acos().to_degrees() - 15.0).abs() < 1e-9);
        assert!(cam.project(&(cam.position() - f)).is_none());
    }

    /// A shift of `s` moves the axis by `s` times the larger side (in pixel heights), and a
    /// wide pixel spans `pixel_aspect` times the angle across: worked by hand for a 200 × 100
    /// image of 2:1 pixels (400 pixel heights wide).
    #[test]
    fn shift_and_pixel_aspect_follow_blender() {
        let cam = Camera {
            shift: [0.1, 0.05],
            pixel_aspect: 2.0,
            ..Camera::looking([0.0; 3], [0.0, 0.0, 10.0], 90.0, 200, 100)
        };
        // Axis: 0.1 × 400 pixel heights = 40 heights = 20 pixels left of the centre, and
        // 0.05 × 400 = 20 rows below it.
        assert_eq!(cam.principal_point(), [80.0, 70.0]);
        let [x, y] = cam.project(&Vector3::new(0.0, 0.0, 10.0)).unwrap();
        assert!((x - 80.0).abs() < 1e-12 && (y - 70.0).abs() < 1e-12);
        // Focal length 50 pixel heights: a point 1 m left (−x is the right here) at 10 m is
        // 5 heights = 2.5 pixels right of the axis; 1 m up is 5 rows above it.
        let [x, y] = cam.project(&Vector3::new(-1.0, 1.0, 10.0)).unwrap();
        assert!((x - 82.5).abs() < 1e-12 && (y - 65.0).abs() < 1e-12);
    }
}
