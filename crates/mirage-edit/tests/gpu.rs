//! The GPU viewport pass against the CPU renderer, on whatever adapter there is (Mesa's
//! lavapipe in CI, which `scripts/test.sh` installs).
#![allow(clippy::unwrap_used)]

use egui_wgpu::wgpu;
use mirage_core::camera::Camera;
use mirage_core::solver::solve;
use mirage_edit::gpu::{Job, March, Straight, model_code};
use mirage_render::image_io::linear_to_srgb8;
use mirage_render::render::{Aovs, Renderer};
use mirage_render::scene_world::world;

fn device() -> (wgpu::Device, wgpu::Queue) {
    let instance = wgpu::Instance::default();
    let adapter =
        pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default()))
            .expect("a wgpu adapter (lavapipe: apt-get install mesa-vulkan-drivers)");
    pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor::default())).unwrap()
}

fn read(device: &wgpu::Device, queue: &wgpu::Queue, t: &wgpu::Texture, w: u32, h: u32) -> Vec<u8> {
    let row = (w * 4).div_ceil(256) * 256;
    let buf = device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: (row * h) as u64,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut enc = device.create_command_encoder(&Default::default());
    enc.copy_texture_to_buffer(
        t.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &buf,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(row),
                rows_per_image: Some(h),
            },
        },
        wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        },
    );
    queue.submit([enc.finish()]);
    buf.slice(..).map_async(wgpu::MapMode::Read, |r| r.unwrap());
    device.poll(wgpu::PollType::wait_indefinitely()).unwrap();
    let data = buf.slice(..).get_mapped_range().unwrap();
    (0..h)
        .flat_map(|y| data[(y * row) as usize..(y * row + w * 4) as usize].to_vec())
        .collect()
}

#[test]
fn the_gpu_view_agrees_with_the_cpu_render() {
    let (device, queue) = device();
    let march = March::new(&device);
    for name in ["road", "sea", "flat"] {
        let mut scene = mirage_render::demo::scene(name).unwrap();
        scene.params = solve(scene.problem(), &scene.params, &scene.solver)
            .unwrap()
            .state
            .params;
        let w = world(&scene).unwrap();
        let camera = Camera {
            width: 160,
            height: 90,
            ..scene.camera
        };
        let render = |straight, aovs| {
            Renderer::new(
                &w,
                &scene.field,
                &scene.params,
                scene.settings,
                camera,
                straight,
            )
            .render(aovs, &|_| {})
        };
        let straight = render(
            true,
            Aovs {
                depth: true,
                stmap: false,
            },
        );
        let curved = render(
            false,
            Aovs {
                depth: false,
                stmap: true,
            },
        );
        let rgba: Vec<u8> = mirage_render::image_io::to_srgba8(&straight.color);
        let out = March::output(&device, 160, 90);
        let model = model_code(&scene.field).unwrap();
        let job = Job {
            camera: &camera,
            model,
            params: &scene.params,
            ground: scene.settings.ground,
            s_max_m: scene.settings.s_max_m,
            straight: Straight {
                rgba: &rgba,
                depth: straight.depth.as_ref().unwrap(),
            },
        };
        march.run(&device, &queue, &job, &out);
        let gpu = read(&device, &queue, &out, 160, 90);
        // Compare where the CPU's curved ray shows geometry the straight view also sees clearly.
        let stmap = curved.stmap.as_ref().unwrap();
        let geometry = |x: i64, y: i64| {
            (0..160).contains(&x)
                && (0..90).contains(&y)
                && straight.hit_geometry[(y * 160 + x) as usize]
        };
        let (mut n, mut sum, mut all) = (0, 0.0, 0.0);
        for i in 0..160 * 90 {
            let cpu = curved.color[i].map(linear_to_srgb8);
            let diff = (0..3)
                .map(|k| (gpu[4 * i + k] as f64 - cpu[k] as f64).abs())
                .sum::<f64>()
                / 3.0;
            all += diff;
            let Some([u, v]) = stmap[i] else { continue };
            let (sx, sy) = ((u * 160.0) as i64, ((1.0 - v) * 90.0) as i64);
            if curved.hit_geometry[i]
                && (-1..=1).all(|dy| (-1..=1).all(|dx| geometry(sx + dx, sy + dy)))
            {
                n += 1;
                sum += diff;
            }
        }
        let (mad, mad_all) = (sum / n.max(1) as f64, all / (160.0 * 90.0));
        eprintln!(
            "{name}: {n} geometry pixels, mean |Δ| {mad:.2} levels there, {mad_all:.2} over the frame"
        );
        assert!(n > 300, "{name}: only {n} comparable pixels");
        assert!(mad < 6.0, "{name}: mean |Δ| {mad:.2} of 255 on geometry");
        assert!(
            mad_all < 5.0,
            "{name}: mean |Δ| {mad_all:.2} of 255 over the frame"
        );
    }
}
