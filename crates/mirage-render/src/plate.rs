//! A plate's world: its proxy (the backdrop and the cards as triangles; the ground is the
//! world's) textured by projecting the photograph back through its camera, unlit.
//!
//! Whatever a curved ray meets, or wherever it leaves for the sky, the pixel shows the
//! plate where the straight line of sight sees that point or direction: the STMap's lookup
//! ([`crate::warp`]), so a warped plate and a plate warped by the STMap agree. Colours stay
//! in the plate's space: an sRGB PNG or JPEG is linearized when read, an EXR is taken as
//! linear, and outputs are linear EXR or sRGB PNG as for every render.

use crate::image_io::Rgb;
use crate::mesh::{Material, Mesh};
use crate::render::Outcome;
use crate::warp::sample_bilinear;
use mirage_core::camera::Camera;
use mirage_core::earth::Earth;
use mirage_core::plate::Plate;
use nalgebra::Vector3;

/// How far cards are sunk below the ground, m, so that no gap shows under one.
const CARD_SINK_M: f64 = 5.0;
/// Azimuths the backdrop spans beyond the camera's view on either side, degrees: rays that
/// a shimmer or a wide render camera turns still find it.
const BACKDROP_MARGIN_DEG: f64 = 15.0;
/// Facets of the backdrop cylinder per degree of azimuth.
const FACETS_PER_DEG: f64 = 1.0;

/// The photograph and the camera that took it.
pub struct PlateImage {
    pub image: Rgb,
    pub camera: Camera,
}

impl PlateImage {
    /// The plate's colour for what a ray met, looked up `shift` plate pixels back from where
    /// the straight line of sight sees it: a sample `shift` off its pixel's centre reads the
    /// plate at that pixel's centre wherever the view is not bent, so an unbent plate comes
    /// out exactly as it went in (its pixels are already filtered), while a bent one is still
    /// sampled over the stretch of plate its pixel covers.
    pub fn sample(&self, outcome: &Outcome, shift: [f64; 2]) -> [f32; 3] {
        let target = outcome.target(&self.camera.position());
        match self.camera.project(&target) {
            Some([x, y]) => {
                sample_bilinear(&self.image, (x - shift[0]) as f32, (y - shift[1]) as f32)
            }
            // A ray turned back behind the camera: nothing of the plate shows there.
            None => [0.0; 3],
        }
    }
}

/// The proxy's triangles for `plate` seen by `camera`: the backdrop's facets over the view's
/// azimuths (sunk to the ground's level at its distance) up to past the image's top, and the
/// cards.
pub fn proxy_mesh(plate: &Plate, camera: &Camera, earth: &Earth) -> Mesh {
    let mut mesh = Mesh {
        materials: vec![Material::color([1.0; 3])],
        ..Mesh::default()
    };
    let o = camera.position();
    let (forward, _, _) = camera.basis();
    let ahead = forward.x.atan2(forward.z);
    let (mut lo, mut hi, mut top) = (f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
    let (w, h) = (camera.width as f64, camera.height as f64);
    let n = 32;
    for i in 0..=n {
        let f = i as f64 / n as f64;
        for (px, py) in [(w * f, 0.0), (w * f, h), (0.0, h * f), (w, h * f)] {
            let d = camera.direction(px, py);
            // Relative to the view's azimuth, so that a view along −z does not wrap.
            let turn = d.x.atan2(d.z) - ahead;
            let azimuth = turn.sin().atan2(turn.cos());
            lo = lo.min(azimuth);
            hi = hi.max(azimuth);
            top = top.max(d.y.asin());
        }
    }
    let margin = BACKDROP_MARGIN_DEG.to_radians();
    let (lo, hi) = if hi - lo + 2.0 * margin >= std::f64::consts::TAU {
        (0.0, std::f64::consts::TAU)
    } else {
        (lo - margin, hi + margin)
    };
    let r = plate.backdrop_m;
    let drop = match *earth {
        Earth::Flat => 0.0,
        Earth::Sphere { radius_m } => radius_m - (radius_m * radius_m - r * r).max(0.0).sqrt(),
    };
    let bottom = o.y.min(0.0) - drop - CARD_SINK_M;
    let elevation = (top + 5f64.to_radians()).min(80f64.to_radians());
    let ceiling = o.y + r * elevation.tan();
    let facets = (((hi - lo).to_degrees() * FACETS_PER_DEG).ceil() as usize).max(8);
    let at = |k: usize, y: f64| {
        let a = ahead + lo + (hi - lo) * k as f64 / facets as f64;
        [
            (o.x + r * a.sin()) as f32,
            y as f32,
            (o.z + r * a.cos()) as f32,
        ]
    };
    for k in 0..facets {
        let quad = [
            at(k, bottom),
            at(k + 1, bottom),
            at(k + 1, ceiling),
            at(k, ceiling),
        ];
        mesh.push([quad[0], quad[1], quad[2]], 0);
        mesh.push([quad[0], quad[2], quad[3]], 0);
    }
    for i in 0..plate.cards.len() {
        // Validation checked that every card has a distance, so every card has corners.
        if let Some(c) = plate.card_corners(i, camera, earth, CARD_SINK_M) {
            let c = c.map(|p: Vector3<f64>| [p.x as f32, p.y as f32, p.z as f32]);
            mesh.push([c[0], c[1], c[2]], 0);
            mesh.push([c[0], c[2], c[3]], 0);
        }
    }
    mesh
}
