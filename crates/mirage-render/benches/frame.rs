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

criterion_group!(benches, bench_frames);
criterion_main!(benches);
