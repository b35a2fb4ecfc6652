//! Frame time at 1280×720, straight and curved (over the flat and the round Earth), at 1 and
//! 4 samples per pixel, for every built-in demo, side by side in one run. The curved time includes building the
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
        let scene = mirage_render::demo::scene(name)
            .expect("a demo")
            .solved()
            .expect("demos solve");
        let w = world(&scene).expect("demo geometry builds");
        let camera = scene.camera;
        for (mode, straight) in [("straight", true), ("curved", false)] {
            for spp in [1, 4] {
                let suffix = if spp == 1 {
                    String::new()
                } else {
                    format!("-{spp}spp")
                };
                group.bench_function(format!("{name}/{mode}{suffix}"), |b| {
                    b.iter(|| {
                        Renderer::of_scene(&w, &scene, camera, straight)
                            .with_spp(spp)
                            .render(Aovs::default(), &|_| {})
                    })
                });
            }
        }
        // The same view over the round Earth (the sea demos' ranges are where it shows).
        let mut round = scene.clone();
        round.field.earth = mirage_core::earth::Earth::Sphere {
            radius_m: mirage_core::earth::EARTH_RADIUS_M,
        };
        group.bench_function(format!("{name}/curved-sphere"), |b| {
            b.iter(|| {
                Renderer::of_scene(&w, &round, camera, false).render(Aovs::default(), &|_| {})
            })
        });
        // The editor's CPU viewport: a quarter of a 1280×720 view.
        let preview = mirage_core::camera::Camera {
            width: 320,
            height: 180,
            ..camera
        };
        group.bench_function(format!("{name}/preview320"), |b| {
            b.iter(|| {
                Renderer::of_scene(&w, &scene, preview, false).render(Aovs::default(), &|_| {})
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_frames);
criterion_main!(benches);
