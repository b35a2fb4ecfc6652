//! Plates: a photograph as the scene, warped by the curved rays.
#![allow(clippy::unwrap_used)]

use mirage_core::camera::Camera;
use mirage_core::scene::Scene;
use mirage_render::image_io::{self, ExrOptions, Rgb};
use mirage_render::mesh::{Material, Mesh};
use mirage_render::render::{Aovs, Frame, Renderer};
use mirage_render::scene_world::world;
use mirage_render::sky::Sky;
use mirage_render::world::{Ground, World};
use std::path::Path;

fn render(world: &World, scene: &Scene, camera: Camera, straight: bool, spp: u32) -> Frame {
    Renderer::of_scene(world, scene, camera, straight)
        .with_spp(spp)
        .render(Aovs::default(), &|_| {})
}

fn rgb(frame: &Frame) -> Rgb {
    Rgb {
        width: frame.width,
        height: frame.height,
        pixels: frame.color.clone(),
    }
}

fn mean_abs(a: &[[f32; 3]], b: &[[f32; 3]]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (0..3).map(|k| (p[k] - q[k]).abs() as f64).sum::<f64>() / 3.0)
        .sum::<f64>()
        / a.len() as f64
}

/// The road demo's hot-road field, solved, with its own camera at `w × h`.
fn road(w: u32, h: u32) -> Scene {
    let mut scene = mirage_render::demo::scene("road")
        .unwrap()
        .solved()
        .unwrap();
    scene.camera.width = w;
    scene.camera.height = h;
    scene.field.turbulence = None;
    scene
}

/// A backdrop of coloured tiles on a cylinder of radius `r` about the camera's vertical:
/// 0.5° facets, 5 m rows up to 45 m, each tile its own colour.
fn tiled_backdrop(r: f64) -> Mesh {
    let mut mesh = Mesh::default();
    let (rows, cols) = (10usize, 120usize);
    for j in 0..rows {
        for i in 0..cols {
            let a = |k: usize| (-30.0 + 0.5 * k as f64).to_radians();
            let hash = (i * 7919 + j * 104_729) % 97;
            let colour = [
                0.1 + 0.8 * (hash % 7) as f32 / 6.0,
                0.1 + 0.8 * ((hash / 7) % 5) as f32 / 4.0,
                0.1 + 0.8 * (j % 3) as f32 / 2.0,
            ];
            let m = mesh.materials.len() as u32;
            mesh.materials.push(Material::color(colour));
            let p = |k: usize, y: f64| [(r * a(k).sin()) as f32, y as f32, (r * a(k).cos()) as f32];
            let (y0, y1) = (-5.0 + 5.0 * j as f64, 5.0 * j as f64);
            let q = [p(i, y0), p(i + 1, y0), p(i + 1, y1), p(i, y1)];
            mesh.push([q[0], q[1], q[2]], m);
            mesh.push([q[0], q[2], q[3]], m);
        }
    }
    mesh
}

/// A plate scene whose `[camera]` is `camera`, with the road field's atmosphere.
fn plate_scene(dir: &Path, image: &str, camera: &Camera, backdrop_m: f64, road: &Scene) -> Scene {
    let params: String = road
        .param_names()
        .iter()
        .zip(&road.params)
        .map(|(n, v)| format!("{n} = {v:e}\n"))
        .collect();
    let text = format!(
        "[plate]\nimage = \"{image}\"\nbackdrop_m = {backdrop_m:?}\n\
         [camera]\nposition = {:?}\nlook_at = {:?}\nfov_y_deg = {:?}\n\
         [atmosphere]\nmodel = \"logistic\"\n[atmosphere.params]\n{params}",
        camera.position, camera.look_at, camera.fov_y_deg
    );
    Scene::parse(&text, "plate.toml", dir).unwrap()
}

#[test]
fn a_plate_rendered_straight_comes_out_exactly_as_it_went_in() {
    let dir = tempfile::tempdir().unwrap();
    let road = road(160, 90);
    let plate = Rgb {
        width: 160,
        height: 90,
        pixels: (0..160 * 90)
            .map(|k| {
                let (i, j) = ((k % 160) as f32, (k / 160) as f32);
                [
                    i / 160.0,
                    j / 90.0,
                    ((i * 0.37 + j * 1.3).sin() + 1.0) / 2.0,
                ]
            })
            .collect(),
    };
    image_io::write_exr(&dir.path().join("p.exr"), &plate, ExrOptions::default()).unwrap();
    let scene = plate_scene(dir.path(), "p.exr", &road.camera, 1000.0, &road);
    let world = world(&scene).unwrap();
    for spp in [1, 4] {
        let frame = render(&world, &scene, scene.camera, true, spp);
        let worst = frame
            .color
            .iter()
            .zip(&plate.pixels)
            .map(|(a, b)| (0..3).map(|k| (a[k] - b[k]).abs()).fold(0.0, f32::max))
            .fold(0.0, f32::max);
        assert!(worst < 1e-5, "{spp} spp: worst {worst}");
    }
}

#[test]
fn a_plate_of_a_ground_and_backdrop_scene_warps_into_that_scenes_curved_render() {
    let dir = tempfile::tempdir().unwrap();
    let road = road(320, 180);
    let backdrop_m = 1500.0;
    let original = World::new(
        tiled_backdrop(backdrop_m),
        Some(Ground::Road),
        Sky::new(30.0, 135.0),
    );
    let straight = render(&original, &road, road.camera, true, 4);
    let curved = render(&original, &road, road.camera, false, 4);
    image_io::write_exr(
        &dir.path().join("p.exr"),
        &rgb(&straight),
        ExrOptions::default(),
    )
    .unwrap();
    let scene = plate_scene(dir.path(), "p.exr", &road.camera, backdrop_m, &road);
    let world = world(&scene).unwrap();
    let warped = render(&world, &scene, scene.camera, false, 4);
    let bent = mean_abs(&straight.color, &curved.color);
    let error = mean_abs(&warped.color, &curved.color);
    let close = warped
        .color
        .iter()
        .zip(&curved.color)
        .filter(|(a, b)| (0..3).all(|k| (a[k] - b[k]).abs() < 0.03))
        .count() as f64
        / curved.color.len() as f64;
    assert!(bent > 0.01, "the mirage changes the picture: {bent}");
    // What differs is the resampling at the tiles' and the road's edges (a few % of pixels).
    assert!(
        error < 0.2 * bent && close > 0.93,
        "warped plate vs curved scene: mean {error:.4} (the mirage itself {bent:.4}), {:.1} % within 0.03",
        close * 100.0
    );
}

#[test]
fn a_hot_layer_mirrors_a_striped_plate_below_the_horizon_in_snells_order() {
    // Every row above the horizon has its own red value (its row number), the ground is
    // black. Warm air below 0.3 m (Berger's two layers) reflects every ray that meets it at
    // less than the critical angle: a row e below the horizon shows what the straight view
    // sees e above it, seen from the backdrop, beyond that angle the ground.
    let dir = tempfile::tempdir().unwrap();
    let (w, h, horizon) = (64usize, 180usize, 60.0);
    let plate = Rgb {
        width: w,
        height: h,
        pixels: (0..w * h)
            .map(|k| {
                let j = (k / w) as f32;
                if j + 0.5 < horizon as f32 {
                    [j + 0.5, 1.0, 0.0]
                } else {
                    [0.0, 0.0, 0.0]
                }
            })
            .collect(),
    };
    image_io::write_exr(
        &dir.path().join("stripes.exr"),
        &plate,
        ExrOptions::default(),
    )
    .unwrap();
    let (n_top, n_low, base, cam_h, backdrop): (f64, f64, f64, f64, f64) =
        (1.000_280, 1.000_270, 0.3, 1.5, 15_000.0);
    let text = format!(
        "[plate]\nimage = \"stripes.exr\"\nhorizon_px = {horizon:?}\ncamera_height_m = {cam_h:?}\n\
         fov_y_deg = 2.0\nbackdrop_m = {backdrop:?}\n\
         [atmosphere]\nmodel = \"layered\"\n\
         [[atmosphere.layers]]\nbase_m = 0.0\nn = {n_low:?}\n\
         [[atmosphere.layers]]\nbase_m = {base:?}\nn = {n_top:?}\n"
    );
    let scene = Scene::parse(&text, "stripes.toml", dir.path()).unwrap();
    let world = world(&scene).unwrap();
    let frame = render(&world, &scene, scene.camera, false, 1);
    let cam = scene.camera;
    let critical = (n_low / n_top).acos();
    let (mut mirrored, mut previous) = (0, f64::INFINITY);
    for py in (horizon as usize + 2)..h {
        let e = -cam.direction(w as f64 / 2.0, py as f64 + 0.5).y.asin();
        let seen = frame.color[py * w + w / 2];
        if e > critical * 1.02 {
            assert!(
                seen[1] < 1e-3,
                "row {py}, {e:.2e} rad down, beyond the critical angle: {seen:?}"
            );
            continue;
        }
        if e > critical * 0.98 {
            continue;
        }
        // Down to the layer, back up at the same angle (Snell: n cos e is kept), then out
        // to the backdrop: 2(h − base)/tan e of the way is spent below the camera.
        let height = cam_h + backdrop * e.tan() - 2.0 * (cam_h - base);
        let [_, row] = cam
            .project(&nalgebra::Vector3::new(0.0, height, backdrop))
            .unwrap();
        assert!(
            seen[1] > 0.999,
            "row {py}, {e:.2e} rad down, is mirrored: {seen:?}"
        );
        assert!(
            (seen[0] as f64 - row).abs() < 0.3,
            "row {py} shows plate row {} where Snell's law puts {row:.2}",
            seen[0]
        );
        assert!(seen[0] as f64 <= previous, "lower rows mirror higher ones");
        previous = seen[0] as f64;
        mirrored += 1;
    }
    assert!(mirrored >= 10, "{mirrored} rows mirrored");
}
