//! The GPU viewport pass at 1280×720 on whatever adapter there is (lavapipe here), against the
//! CPU renderer's curved frame of the same view, in one run. The GPU time is a re-march after a
//! parameter change (the straight view it reads is cached while the camera stands still).
//!
//! Run: `cargo bench -p mirage-edit --bench viewport`.

use criterion::{Criterion, criterion_group, criterion_main};
use egui_wgpu::wgpu;
use mirage_core::solver::solve;
use mirage_edit::gpu::{GpuField, Job, March, Straight, mesh_depth};
use mirage_render::render::{Aovs, Renderer};
use mirage_render::scene_world::world;

fn bench_viewport(c: &mut Criterion) {
    let instance = wgpu::Instance::default();
    let Ok(adapter) =
        pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default()))
    else {
        eprintln!("no wgpu adapter: nothing to measure");
        return;
    };
    eprintln!("adapter: {:?}", adapter.get_info());
    let (device, queue) =
        pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor::default()))
            .expect("a device");
    let mut march = March::new(&device);
    let mut group = c.benchmark_group("viewport_1280x720");
    group.sample_size(10);
    for name in ["road", "sea"] {
        let mut scene = mirage_render::demo::scene(name).expect("a demo");
        scene.params = solve(scene.problem(), &scene.params, &scene.solver)
            .expect("solves")
            .state
            .params;
        let w = world(&scene).expect("geometry");
        let camera = scene.camera;
        let straight = Renderer::new(
            &w,
            &scene.field,
            &scene.params,
            scene.settings,
            camera,
            true,
        )
        .render(
            Aovs {
                depth: true,
                stmap: false,
            },
            &|_| {},
        );
        let rgba: Vec<u8> = mirage_render::image_io::to_srgba8(&straight.color);
        march.set_straight(
            &device,
            &queue,
            &Straight {
                camera: &camera,
                rgba: &rgba,
                depth: &mesh_depth(&straight),
            },
        );
        let out = March::output(&device, camera.width, camera.height);
        let field = GpuField::new(&scene.field, &scene.params).expect("a GPU field");
        group.bench_function(format!("{name}/gpu_march"), |b| {
            b.iter(|| {
                let job = Job {
                    field: &field,
                    ground: scene.settings.ground,
                    s_max_m: scene.settings.s_max_m,
                    straight_columns: 0,
                };
                march
                    .run(&device, &queue, &job, &out)
                    .expect("a straight view");
                device
                    .poll(wgpu::PollType::wait_indefinitely())
                    .expect("the GPU finishes");
            })
        });
        group.bench_function(format!("{name}/cpu_curved"), |b| {
            b.iter(|| {
                Renderer::new(
                    &w,
                    &scene.field,
                    &scene.params,
                    scene.settings,
                    camera,
                    false,
                )
                .render(Aovs::default(), &|_| {})
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_viewport);
criterion_main!(benches);
