//! GPU frames at 1280×720 on whatever adapter there is (lavapipe here; run it on a machine
//! with a real GPU for real figures), against the CPU renderer's curved frame of the same
//! view, in one run: the straight view's raster (each camera move), the march over it (each
//! field change), both (a frame while navigating), the march of a field with a 3D bump
//! (integrated per pixel), and a whole `render --gpu` frame read back with depth and STMap.
//! It prints the adapter first.
//!
//! Run: `cargo bench -p mirage-gpu --bench frame`.

use criterion::{Criterion, criterion_group, criterion_main};
use mirage_core::field::Bump;
use mirage_gpu::{Gpu, GpuField, GpuRenderer, GpuWorld, Job, March, Raster};
use mirage_render::render::{Aovs, Renderer};
use mirage_render::scene_world::world;

fn bench_frames(c: &mut Criterion) {
    let gpu = match Gpu::new() {
        Ok(gpu) => gpu,
        Err(e) => {
            eprintln!("{e}: nothing to measure");
            return;
        }
    };
    eprintln!("adapter: {}", gpu.describe());
    let (device, queue) = (&gpu.device, &gpu.queue);
    let wait = || gpu.wait().expect("the GPU finishes");
    let mut march = March::new(device);
    let raster = Raster::new(device);
    let mut group = c.benchmark_group("frame_1280x720");
    group.sample_size(10);
    for name in ["road", "sea"] {
        let mut scene = mirage_render::demo::scene(name)
            .expect("a demo")
            .solved()
            .expect("solves");
        // The GPU draws the mean field.
        scene.field = scene.field.mean();
        let w = world(&scene).expect("geometry");
        let gpu_world = GpuWorld::new(device, queue, &w).expect("the world fits the device");
        let camera = scene.camera;
        let (ground, s_max) = (scene.settings.ground, scene.settings.s_max_m);
        let draw = || {
            raster.draw(
                device,
                queue,
                &gpu_world,
                &camera,
                &scene.settings,
                scene.field.earth,
            )
        };
        let out = March::output(device, camera.width, camera.height);
        let field = GpuField::new(&scene.field, &scene.params).expect("a GPU field");
        let job = Job {
            field: &field,
            ground,
            s_max_m: s_max,
            straight_columns: 0,
            write_aov: false,
        };
        group.bench_function(format!("{name}/gpu_straight"), |b| {
            b.iter(|| {
                draw();
                wait();
            })
        });
        march.set_straight(&draw());
        group.bench_function(format!("{name}/gpu_march"), |b| {
            b.iter(|| {
                march
                    .run(device, queue, &job, &out)
                    .expect("a straight view");
                wait();
            })
        });
        group.bench_function(format!("{name}/gpu_frame"), |b| {
            b.iter(|| {
                march.set_straight(&draw());
                march
                    .run(device, queue, &job, &out)
                    .expect("a straight view");
                wait();
            })
        });
        if name == "road" {
            let mut bumped = scene.field.clone();
            bumped.bumps.push(Bump {
                center: nalgebra::Vector3::new(0.0, 1.0, 350.0),
                radius_m: 15.0,
                amplitude: 5e-4,
            });
            let params: Vec<f64> = scene.params.iter().copied().chain([5e-4]).collect();
            let field = GpuField::new(&bumped, &params).expect("a GPU field");
            group.bench_function(format!("{name}/gpu_march_bump"), |b| {
                b.iter(|| {
                    let job = Job {
                        field: &field,
                        ..job
                    };
                    march
                        .run(device, queue, &job, &out)
                        .expect("a straight view");
                    wait();
                })
            });
        }
        let mut renderer = GpuRenderer::new(gpu.clone(), &w).expect("the world fits the device");
        let all = Aovs {
            depth: true,
            stmap: true,
        };
        group.bench_function(format!("{name}/gpu_render_with_aovs"), |b| {
            b.iter(|| {
                renderer
                    .render(&scene, camera, false, all)
                    .expect("a frame")
            })
        });
        group.bench_function(format!("{name}/cpu_curved"), |b| {
            b.iter(|| {
                Renderer::of_scene(&w, &scene, camera, false).render(Aovs::default(), &|_| {})
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_frames);
criterion_main!(benches);
