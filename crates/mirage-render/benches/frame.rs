//! Frame time at 1280×720 for every built-in demo, side by side in one run: straight and
//! curved (the mean field) at 1 and 4 samples per pixel, curved with the demo's shimmer at
//! 4, curved over the round Earth, and the editor's 320×180 preview. The curved time includes building the
//! frame's path table.
//!
//! Run: `cargo bench -p mirage-render --bench frame`; `scripts/bench-table.py` prints the table.

use criterion::{Criterion, criterion_group, criterion_main};
use mirage_render::render::{Aovs, Renderer};
use mirage_render::scene_world::world;

fn bench_frames(c: &mut Criterion) {
    let mut group = c.benchmark_group("frame_1280x720");
    group.sample_size(10);
    for name in mirage_render::demo::names() {
        let shimmering = mirage_render::demo::scene(name)
            .expect("a demo")
            .solved()
            .expect("demos solve");
        // Without its shimmer: the mean field, as the targets for plain frames are set.
        let mut scene = shimmering.clone();
        scene.field = scene.field.mean();
        let w = world(&scene).expect("demo geometry builds");
        let camera = scene.camera;
        let frame = |scene: &mirage_core::scene::Scene, straight: bool, spp: u32, camera| {
            Renderer::of_scene(&w, scene, camera, straight)
                .with_spp(spp)
                .render(Aovs::default(), &|_| {})
        };
        for (mode, straight) in [("straight", true), ("curved", false)] {
            for spp in [1, 4] {
                group.bench_function(format!("{name}/{mode}/{spp}spp"), |b| {
                    b.iter(|| frame(&scene, straight, spp, camera))
                });
            }
        }
        if shimmering.field.turbulence.is_some() {
            group.bench_function(format!("{name}/shimmer/4spp"), |b| {
                b.iter(|| frame(&shimmering, false, 4, camera))
            });
        }
        // The same view over the round Earth (the sea demos' ranges are where it shows).
        let mut round = scene.clone();
        round.field.earth = mirage_core::earth::Earth::Sphere {
            radius_m: mirage_core::earth::EARTH_RADIUS_M,
        };
        group.bench_function(format!("{name}/curved-sphere/1spp"), |b| {
            b.iter(|| frame(&round, false, 1, camera))
        });
        // The editor's CPU viewport: a quarter of a 1280×720 view, one sample.
        let preview = mirage_core::camera::Camera {
            width: 320,
            height: 180,
            ..camera
        };
        group.bench_function(format!("{name}/preview320/1spp"), |b| {
            b.iter(|| frame(&scene, false, 1, preview))
        });
    }
    group.finish();
}

/// The plate example at 1920×1080: its photograph doubled (bilinearly) and everything given in
/// its pixels doubled with it, the proxy placed anew.
fn full_hd_plate(dir: &std::path::Path) -> mirage_core::scene::Scene {
    use mirage_render::image_io::{Rgb, write_png};
    use mirage_render::warp::sample_bilinear;
    let mut scene = mirage_render::demo::plate_scene(dir)
        .expect("the plate example")
        .solved()
        .expect("the plate example solves");
    let plate = scene.plate.as_mut().expect("a plate scene");
    let small = mirage_render::image_io::read_image(&plate.image).expect("the plate reads");
    let (w, h) = (2 * small.width, 2 * small.height);
    let big = Rgb {
        width: w,
        height: h,
        pixels: (0..w * h)
            .map(|k| {
                sample_bilinear(
                    &small,
                    (k % w) as f32 / 2.0 + 0.25,
                    (k / w) as f32 / 2.0 + 0.25,
                )
            })
            .collect(),
    };
    plate.image = dir.join("plate-1080.png");
    write_png(
        &plate.image,
        &big,
        mirage_render::view::ViewTransform::Standard,
    )
    .expect("the doubled plate writes");
    (plate.width, plate.height) = (w as u32, h as u32);
    for card in &mut plate.cards {
        card.rect_px = card.rect_px.map(|x| 2.0 * x);
    }
    let horizon = plate.horizon.expect("the example gives its horizon");
    for pair in &mut scene.pairs {
        pair.source_px = pair.source_px.map(|p| p.map(|x| 2.0 * x));
        pair.destination_px = pair.destination_px.map(|p| p.map(|x| 2.0 * x));
    }
    scene.set_horizon(2.0 * horizon.horizon_px, horizon.camera_height_m);
    scene
}

/// A 1920×1080 plate warped: straight (the plate as it went in), curved, and shimmering, at
/// 4 samples per pixel; the curved time includes the path table, as for the demos.
fn bench_plate(c: &mut Criterion) {
    let dir = tempfile::tempdir().expect("a temporary folder");
    let shimmering = full_hd_plate(dir.path());
    let mut scene = shimmering.clone();
    scene.field = scene.field.mean();
    let w = world(&scene).expect("the plate world builds");
    let mut group = c.benchmark_group("plate_1920x1080");
    group.sample_size(10);
    for (name, scene, straight) in [
        ("straight", &scene, true),
        ("curved", &scene, false),
        ("shimmer", &shimmering, false),
    ] {
        group.bench_function(format!("{name}/4spp"), |b| {
            b.iter(|| {
                Renderer::of_scene(&w, scene, scene.camera, straight)
                    .with_spp(4)
                    .render(Aovs::default(), &|_| {})
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_frames, bench_plate);
criterion_main!(benches);
