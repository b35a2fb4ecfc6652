//! The thesis's Table 6.1 markers drawn into a rendered image, projected with its camera:
//! destination blue `+`, source orange square, light trace yellow. In the camera's own view the
//! line of sight toward a destination is a single point, drawn as a sky-blue ring around it.

use image::{Rgb, RgbImage};
use imageproc::drawing::{draw_hollow_circle_mut, draw_hollow_rect_mut, draw_line_segment_mut};
use imageproc::rect::Rect;
use mirage_core::camera::Camera;
use nalgebra::Vector3;

/// The thesis's Table 6.1 colours (sRGB bytes): the one definition the rendered overlay, the
/// light-trace view and the editor all draw with.
pub mod legend {
    pub const LIGHT_TRACE: [u8; 3] = [245, 196, 0];
    pub const LINE_OF_SIGHT: [u8; 3] = [110, 198, 240];
    pub const DESTINATION: [u8; 3] = [31, 79, 255];
    pub const SOURCE: [u8; 3] = [255, 140, 26];

    /// `#rrggbb`, for SVG.
    pub fn hex(c: [u8; 3]) -> String {
        format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
    }
}

const LIGHT_TRACE: Rgb<u8> = Rgb(legend::LIGHT_TRACE);
const LINE_OF_SIGHT: Rgb<u8> = Rgb(legend::LINE_OF_SIGHT);
const DESTINATION: Rgb<u8> = Rgb(legend::DESTINATION);
const SOURCE: Rgb<u8> = Rgb(legend::SOURCE);

/// One pair as drawn: its light path's points, source and destination.
pub struct Marker {
    pub path: Vec<Vector3<f64>>,
    pub source: Vector3<f64>,
    pub destination: Vector3<f64>,
}

fn thick_line(img: &mut RgbImage, a: [f64; 2], b: [f64; 2], colour: Rgb<u8>) {
    for (dx, dy) in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)] {
        draw_line_segment_mut(
            img,
            ((a[0] + dx) as f32, (a[1] + dy) as f32),
            ((b[0] + dx) as f32, (b[1] + dy) as f32),
            colour,
        );
    }
}

/// Draws every marker into `img` (which has `camera`'s size).
pub fn draw(img: &mut RgbImage, camera: &Camera, markers: &[Marker]) {
    for m in markers {
        let pts: Vec<[f64; 2]> = m.path.iter().filter_map(|p| camera.project(p)).collect();
        for w in pts.windows(2) {
            thick_line(img, w[0], w[1], LIGHT_TRACE);
        }
        if let Some([x, y]) = camera.project(&m.destination) {
            draw_hollow_circle_mut(img, (x as i32, y as i32), 11, LINE_OF_SIGHT);
            draw_hollow_circle_mut(img, (x as i32, y as i32), 12, LINE_OF_SIGHT);
            thick_line(img, [x - 8.0, y], [x + 8.0, y], DESTINATION);
            thick_line(img, [x, y - 8.0], [x, y + 8.0], DESTINATION);
        }
        if let Some([x, y]) = camera.project(&m.source) {
            for k in 0..2 {
                let s = 12 - 2 * k;
                draw_hollow_rect_mut(
                    img,
                    Rect::at(x as i32 - s as i32 / 2, y as i32 - s as i32 / 2).of_size(s, s),
                    SOURCE,
                );
            }
        }
    }
}
