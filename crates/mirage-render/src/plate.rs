//! A plate's world: its proxy (the cards as triangles, the backdrop a cylinder met
//! analytically, the ground the world's) textured by projecting the photograph back through
//! its camera, unlit.
//!
//! Whatever a curved ray meets, or wherever it leaves for the sky, the pixel shows the
//! plate where the straight line of sight sees that point or direction: the STMap's lookup
//! ([`crate::warp`]), so a warped plate and a plate warped by the STMap agree. Colours stay
//! in the plate's space: an sRGB PNG or JPEG is linearized when read, an EXR is taken as
//! linear, and outputs are linear EXR or sRGB PNG as for every render.

use crate::mesh::{Material, Mesh};
use crate::render::elevation_span;
use crate::world::Backdrop;
use mirage_core::camera::Camera;
use mirage_core::earth::Earth;
use mirage_core::plate::Plate;
use nalgebra::Vector3;

/// How far cards are sunk below the ground, m, so that no gap shows under one.
const CARD_SINK_M: f64 = 5.0;
/// How far above the image's top the backdrop reaches, degrees: rays that a mirage lifts
/// still find it.
const CEILING_MARGIN_DEG: f64 = 5.0;

/// The proxy's backdrop for `plate` seen by `camera`: a cylinder about the camera's vertical
/// from below the ground at its distance (the sphere's drop there included) to past the
/// image's top.
pub fn backdrop(plate: &Plate, camera: &Camera, earth: &Earth) -> Backdrop {
    let o = camera.position();
    let (_, top) = elevation_span(camera, &nalgebra::Vector3::y());
    let r = plate.backdrop_m;
    let drop = match *earth {
        Earth::Flat => 0.0,
        Earth::Sphere { radius_m } => radius_m - (radius_m * radius_m - r * r).max(0.0).sqrt(),
    };
    let elevation = (top + CEILING_MARGIN_DEG.to_radians()).min(80f64.to_radians());
    Backdrop {
        axis: [o.x, o.z],
        radius_m: r,
        bottom_m: o.y.min(0.0) - drop - CARD_SINK_M,
        top_m: o.y + r * elevation.tan(),
    }
}

/// The proxy's cards for `plate` seen by `camera`, as triangles.
pub fn card_mesh(plate: &Plate, camera: &Camera, earth: &Earth) -> Mesh {
    let mut mesh = Mesh {
        materials: vec![Material::color([1.0; 3])],
        ..Mesh::default()
    };
    for card in &plate.cards {
        // Validation checked that every card has a distance, so every card has corners.
        if let Some(c) = card.corners(camera, earth, CARD_SINK_M) {
            let c = c.map(|p: Vector3<f64>| [p.x as f32, p.y as f32, p.z as f32]);
            mesh.push([c[0], c[1], c[2]], 0);
            mesh.push([c[0], c[2], c[3]], 0);
        }
    }
    mesh
}
