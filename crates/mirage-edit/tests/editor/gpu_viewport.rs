//! The editor's viewport on the GPU shows what `mirage-gpu` renders for the same view (the
//! renderer itself is checked against the CPU in `mirage-gpu`'s tests), on whatever adapter
//! there is (lavapipe in CI).
#![allow(clippy::unwrap_used)]

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use mirage_core::camera::Camera;
use mirage_edit::app::{Editor, Markers};
use mirage_gpu::{Gpu, GpuRenderer};
use mirage_render::image_io::to_display_rgba8;
use mirage_render::render::Aovs;
use mirage_render::scene_world::world;

#[test]
fn the_editor_viewport_on_the_gpu_is_the_gpu_render_of_its_view() {
    let state = egui_kittest::wgpu::create_render_state(
        egui_kittest::wgpu::default_wgpu_setup(),
        egui_wgpu::RendererOptions::PREDICTABLE,
    );
    let scene = mirage_render::demo::scene("road")
        .unwrap()
        .solved()
        .unwrap();
    let mut editor = Editor::new(scene, None).unwrap();
    editor.show = Markers {
        destinations: false,
        sources: false,
        sight: false,
        traces: false,
    };
    editor.use_gpu(state.clone());
    let gpu = Gpu {
        device: state.device.clone(),
        queue: state.queue.clone(),
        adapter: state.adapter.get_info(),
    };
    let mut h = Harness::builder()
        .with_size(egui::Vec2::new(1400.0, 820.0))
        .renderer(egui_kittest::wgpu::WgpuTestRenderer::from_render_state(
            state,
        ))
        .build_ui_state(|ui, e: &mut Editor| e.ui(ui), editor);
    check_editor_view("road", &gpu, &mut h);
    // Another scene: its world replaces the first on the GPU.
    let sea = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/demo-sea.toml");
    h.state_mut().open(sea, true);
    assert!(h.state().error.is_none(), "{:?}", h.state().error);
    check_editor_view("sea opened", &gpu, &mut h);
}

/// Waits for the editor's GPU view to settle and compares it with the GPU render.
fn check_editor_view(name: &str, gpu: &Gpu, h: &mut Harness<'static, Editor>) {
    for _ in 0..2000 {
        h.run_steps(1);
        if h.state().settled() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    assert!(h.state().settled(), "{name}: the GPU view never settled");
    assert!(h.state().on_gpu());
    h.get_by_label_contains("viewport: GPU");
    let image = h.render().unwrap();
    let rect = h.state().viewport_rect().unwrap();
    let (x0, y0) = (rect.left().round() as u32, rect.top().round() as u32);
    let (w, hgt) = (rect.width() as u32, rect.height() as u32);
    let camera = Camera {
        width: w,
        height: hgt,
        ..h.state().camera
    };
    // The editor's GPU view draws the mean field (the shimmer plays on the CPU).
    let mut scene = h.state().session.scene.clone();
    scene.field = scene.field.mean();
    let frame = GpuRenderer::new(gpu.clone(), &world(&scene).unwrap())
        .unwrap()
        .render(&scene, camera, false, Aovs::default())
        .unwrap();
    let rendered = to_display_rgba8(frame.view, &frame.color);
    let (mut sum, mut close) = (0.0, 0);
    for y in 0..hgt {
        for x in 0..w {
            let shown = image.get_pixel(x0 + x, y0 + y).0;
            let i = 4 * (y * w + x) as usize;
            let d = (0..3)
                .map(|k| (shown[k] as f64 - rendered[i + k] as f64).abs())
                .fold(0.0, f64::max);
            sum += d;
            close += (d <= 2.0) as usize;
        }
    }
    let n = (w * hgt) as f64;
    eprintln!(
        "{name}: {:.2} % of {w}×{hgt} pixels within 2 levels, mean largest |Δ| {:.3}",
        close as f64 / n * 100.0,
        sum / n
    );
    assert!(
        close as f64 / n > 0.99,
        "{name}: the viewport is not the render"
    );
}
