//! The GPU passes — the rasterized straight view, the march over it, whole frames — against
//! the CPU renderer, on whatever adapter there is (Mesa's lavapipe in CI, which
//! `scripts/test.sh` installs).
#![allow(clippy::unwrap_used)]

use mirage_core::camera::Camera;
use mirage_core::field::{Bump, IndexField, Layered, Model, Profile};
use mirage_core::scene::Scene;
use mirage_gpu::{Display, Gpu, GpuField, GpuRenderer, GpuWorld, Job, March, Raster, StraightView};
use mirage_render::image_io::to_display_rgba8;
use mirage_render::mesh::{Material, Mesh, Texture};
use mirage_render::render::{Aovs, Frame, Renderer, SKY_DEPTH_M};
use mirage_render::scene_world::world;
use mirage_render::spectrum::luminance;
use mirage_render::view::{ViewTransform, display8};
use mirage_render::world::World;

fn gpu() -> Gpu {
    Gpu::new().unwrap()
}

/// A colour difference (mean over RGB, levels of 255) that tells a moved pixel from the
/// straight view's; the hazy distance of a physical sky keeps it to a few tens of levels.
const MOVED: f64 = 12.0;

/// How a GPU picture agrees with the CPU's curved frame, |Δ| in levels of 255 averaged over RGB.
#[derive(Clone, Copy)]
struct Agreement {
    /// Pixels where the CPU's curved ray shows geometry the straight view also sees clearly.
    geometry: usize,
    /// Mean |Δ| on those.
    geometry_mad: f64,
    /// Mean |Δ| over the frame.
    frame_mad: f64,
    /// Pixels the field moves by more than a pixel: the CPU's curved colour is more than
    /// [`MOVED`]
    /// from the straight frame's at that pixel and at all its eight neighbours.
    bent: usize,
    /// Of those, the share where the GPU is within [`MOVED`] of the curved CPU frame.
    bent_agree: f64,
}

/// The CPU renderer of `scene` as the GPU draws it: the sun's shadows without sky
/// occlusion.
fn cpu<'a>(w: &'a World, scene: &'a Scene, camera: Camera, straight: bool) -> Renderer<'a> {
    Renderer::of_scene(w, scene, camera, straight).with_sky_occlusion(false)
}

/// The CPU renderer's straight frame (with depth) and curved frame (with STMap and depth)
/// of `scene`.
fn cpu_frames(w: &World, scene: &Scene, camera: Camera) -> (Frame, Frame) {
    let render = |straight, aovs| cpu(w, scene, camera, straight).render(aovs, &|_| {});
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
            depth: true,
            stmap: true,
        },
    );
    (straight, curved)
}

/// `gpu` (RGBA, `w`×`h`) against the CPU's frames of the same view.
fn agreement(gpu: &[u8], straight: &Frame, curved: &Frame, w: usize, h: usize) -> Agreement {
    let rgba = to_display_rgba8(straight.view, &straight.color);
    let stmap = curved.stmap.as_ref().unwrap();
    let geometry = |x: i64, y: i64| {
        (0..w as i64).contains(&x)
            && (0..h as i64).contains(&y)
            && straight.hit_geometry[y as usize * w + x as usize]
    };
    let mad = |a: &[u8], b: &[u8]| {
        (0..3)
            .map(|k| (a[k] as f64 - b[k] as f64).abs())
            .sum::<f64>()
            / 3.0
    };
    let (mut n, mut sum, mut all, mut bent, mut agree) = (0, 0.0, 0.0, 0, 0);
    for i in 0..w * h {
        let cpu = display8(curved.view, curved.color[i]);
        let diff = mad(&gpu[4 * i..], &cpu);
        all += diff;
        let (x, y) = ((i % w) as i64, (i / w) as i64);
        let moved = (-1..=1).all(|dy| {
            (-1..=1).all(|dx| {
                let (nx, ny) = (
                    (x + dx).clamp(0, w as i64 - 1),
                    (y + dy).clamp(0, h as i64 - 1),
                );
                mad(&rgba[4 * (ny as usize * w + nx as usize)..], &cpu) > MOVED
            })
        });
        // A moved pixel whose curved ray meets a surface the straight view does not show
        // where the STMap points (a deck seen from above, the far side of a hull) is the
        // march's known gap (thesis ch. 5), not a disagreement: it is left out.
        let hidden = curved.hit_geometry[i]
            && match (stmap[i], &curved.depth, &straight.depth) {
                (Some([u, v]), Some(dc), Some(ds)) => {
                    let (sx, sy) = (
                        ((u * w as f32) as usize).min(w - 1),
                        (((1.0 - v) * h as f32) as usize).min(h - 1),
                    );
                    let seen = ds[sy * w + sx];
                    (dc[i] - seen).abs() > 0.05 * seen
                }
                _ => false,
            };
        if moved && !hidden {
            bent += 1;
            agree += (diff <= MOVED) as usize;
        }
        // Geometry the curved ray sees where the straight view also sees it clearly.
        let Some([u, v]) = stmap[i] else { continue };
        let (sx, sy) = ((u * w as f32) as i64, ((1.0 - v) * h as f32) as i64);
        if curved.hit_geometry[i]
            && (-1..=1).all(|dy| (-1..=1).all(|dx| geometry(sx + dx, sy + dy)))
        {
            n += 1;
            sum += diff;
        }
    }
    Agreement {
        geometry: n,
        geometry_mad: sum / n.max(1) as f64,
        frame_mad: all / (w * h) as f64,
        bent,
        bent_agree: agree as f64 / bent.max(1) as f64,
    }
}

/// Asserts that the GPU picture agrees with the CPU's.
fn check(name: &str, a: &Agreement) {
    check_share(name, a, 0.65)
}

/// [`check`], with `share` of the moved pixels matched.
fn check_share(name: &str, a: &Agreement, share: f64) {
    let Agreement {
        geometry: n,
        geometry_mad: mad,
        frame_mad: mad_all,
        bent,
        bent_agree,
    } = *a;
    eprintln!(
        "{name}: {n} geometry pixels, mean |Δ| {mad:.2} levels there, {mad_all:.2} over the \
         frame; {bent} pixels moved by the field, {:.1} % of them matched",
        bent_agree * 100.0
    );
    assert!(n > 300, "{name}: only {n} comparable pixels");
    assert!(bent > 40, "{name}: the field moves only {bent} pixels");
    // Not all: where a ray meets a surface the straight view hides (the superior mirage shows
    // the sea's ships from above), the depth buffer has nothing to show (thesis ch. 5).
    assert!(
        bent_agree > share,
        "{name}: the GPU matches {:.1} % of the pixels the field moves",
        bent_agree * 100.0
    );
    assert!(mad < 3.5, "{name}: mean |Δ| {mad:.2} of 255 on geometry");
    assert!(
        mad_all < 2.0,
        "{name}: mean |Δ| {mad_all:.2} of 255 over the frame"
    );
}

/// A radiance texture of the GPU read back and put through `view` as the CPU's pictures
/// are (RGBA).
fn picture(gpu: &Gpu, texture: &wgpu::Texture, view: ViewTransform) -> Vec<u8> {
    to_display_rgba8(view, &gpu.read_radiance(texture).unwrap())
}

/// The GPU's straight view of `scene` (in `world`) through `camera`.
fn gpu_straight(gpu: &Gpu, world: &World, scene: &Scene, camera: &Camera) -> StraightView {
    let (device, queue) = (&gpu.device, &gpu.queue);
    let gpu_world = GpuWorld::new(device, queue, world).expect("the world fits the device");
    Raster::new(device).draw(
        device,
        queue,
        &gpu_world,
        camera,
        &scene.settings,
        scene.field.earth,
    )
}

/// Checks the GPU's straight view of `scene` at 160×90 against the CPU's: colour within a
/// few levels and mesh depth to 0.1 % on nearly all pixels (edges may fall either way).
fn straight_check(name: &str, gpu: &Gpu, w: &World, scene: &Scene) {
    let camera = Camera {
        width: 160,
        height: 90,
        ..scene.camera
    };
    let (cpu, _) = cpu_frames(w, scene, camera);
    let view = gpu_straight(gpu, w, scene, &camera);
    let color = picture(gpu, &view.color, cpu.view);
    let depth: Vec<f32> = bytemuck::cast_slice(&gpu.read_texture(&view.depth).unwrap()).to_vec();
    let rgba = to_display_rgba8(cpu.view, &cpu.color);
    let (mut close, mut mad, mut depth_ok) = (0, 0.0, 0);
    let cpu_depth = cpu.depth.as_ref().unwrap();
    for i in 0..160 * 90 {
        let d = (0..3)
            .map(|k| (color[4 * i + k] as f64 - rgba[4 * i + k] as f64).abs())
            .fold(0.0, f64::max);
        mad += d / (160.0 * 90.0);
        close += (d <= 3.0) as usize;
        depth_ok += if cpu.hit_geometry[i] {
            ((depth[i] - cpu_depth[i]) / cpu_depth[i]).abs() < 1e-3
        } else {
            depth[i] == SKY_DEPTH_M
        } as usize;
    }
    let n = 160.0 * 90.0;
    eprintln!(
        "{name} straight: {:.1} % of pixels within 3 levels, mean largest |Δ| {mad:.2}; depth \
         right on {:.1} %",
        close as f64 / n * 100.0,
        depth_ok as f64 / n * 100.0
    );
    assert!(
        close as f64 / n > 0.97,
        "{name}: colour off on too many pixels"
    );
    assert!(mad < 1.5, "{name}: mean |Δ| {mad:.2}");
    assert!(
        depth_ok as f64 / n > 0.98,
        "{name}: depth off on too many pixels"
    );
}

/// Marches `scene` at 160×90 over the GPU's straight view and checks it against the CPU, and
/// that the split view is the straight picture left of the middle and the curved one right.
fn march_and_check(name: &str, gpu: &Gpu, scene: &Scene) {
    let camera = Camera {
        width: 160,
        height: 90,
        ..scene.camera
    };
    let w = world(scene).unwrap();
    let (straight, curved) = cpu_frames(&w, scene, camera);
    let view = gpu_straight(gpu, &w, scene, &camera);
    let rgba = picture(gpu, &view.color, straight.view);
    let curved_gpu = picture(gpu, &march_over(gpu, scene, &view, 0), straight.view);
    check(name, &agreement(&curved_gpu, &straight, &curved, 160, 90));
    let halves = picture(gpu, &march_over(gpu, scene, &view, 80), straight.view);
    assert!(
        halves.chunks(4).enumerate().all(|(i, px)| {
            let whole = if i % 160 < 80 { &rgba } else { &curved_gpu };
            px[..3] == whole[4 * i..4 * i + 3]
        }),
        "{name}: the split view is not straight | curved"
    );
}

/// The march of `scene`'s field over `view`, its first `straight_columns` straight, into a
/// new output of the view's size.
fn march_over(
    gpu: &Gpu,
    scene: &Scene,
    view: &StraightView,
    straight_columns: u32,
) -> wgpu::Texture {
    let (device, queue) = (&gpu.device, &gpu.queue);
    let mut march = March::new(device);
    march.set_straight(view);
    let out = March::output(device, view.camera.width, view.camera.height);
    let field = GpuField::new(&scene.field, &scene.params).expect("a GPU field");
    let job = Job {
        field: &field,
        ground: scene.settings.ground,
        s_max_m: scene.settings.s_max_m,
        straight_columns,
        write_aov: false,
    };
    march.run(device, queue, &job, &out).unwrap();
    out
}

/// The demo solved, without its shimmer (the GPU draws the mean field).
fn solved(name: &str) -> Scene {
    let mut scene = mirage_render::demo::scene(name).unwrap().solved().unwrap();
    scene.field = scene.field.mean();
    scene
}

#[test]
fn the_gpu_straight_view_agrees_with_the_cpu_render() {
    let gpu = gpu();
    for name in mirage_render::demo::names() {
        let scene = solved(name);
        straight_check(name, &gpu, &world(&scene).unwrap(), &scene);
    }
    // A textured board (a 4×4 checker of colours) in front of the road camera.
    let scene = solved("road");
    let mut w = world(&scene).unwrap();
    let texels = (0..16)
        .map(|i| {
            [
                (i % 4) as f32 / 3.0,
                (i / 4) as f32 / 3.0,
                ((i * 7) % 5) as f32 / 4.0,
            ]
        })
        .collect();
    let mut board = Mesh::default();
    board.materials.push(Material {
        base_color: [1.0, 0.9, 0.8],
        texture: Some(Texture {
            width: 4,
            height: 4,
            texels,
        }),
        ..Material::color([1.0, 0.9, 0.8])
    });
    let [a, b, c, d] = [
        [-2.0, 0.6, 80.0],
        [2.0, 0.6, 80.0],
        [2.0, 2.4, 80.0],
        [-2.0, 2.4, 80.0],
    ];
    board.triangles = vec![[a, b, c], [a, c, d]];
    board.uvs = vec![
        Some([[0.0, 1.0], [1.0, 1.0], [1.0, 0.0]]),
        Some([[0.0, 1.0], [1.0, 0.0], [0.0, 0.0]]),
    ];
    board.material_of = vec![0, 0];
    let mut mesh = w.mesh.clone();
    mesh.append(board);
    w = World::new(mesh, w.ground, w.sky);
    straight_check("textured", &gpu, &w, &scene);
}

#[test]
fn the_gpu_view_agrees_with_the_cpu_render_for_the_demos() {
    let gpu = gpu();
    for name in ["road", "sea", "flat"] {
        march_and_check(name, &gpu, &solved(name));
    }
}

#[test]
fn the_gpu_view_agrees_with_the_cpu_render_for_profiles_layers_and_bumps() {
    let gpu = gpu();
    let road = solved("road");
    let n = |h: f64| road.field.altitude_index(&road.params, h).0;

    let mut profile = road.clone();
    let heights: Vec<f64> = (0..=120).map(|i| i as f64 * 0.25).collect();
    let nodes = heights.iter().map(|&h| n(h)).collect();
    profile.field = IndexField::new(Model::Profile(Profile::from_nodes(heights, nodes).unwrap()));
    profile.params = Vec::new();
    march_and_check("profile", &gpu, &profile);

    let mut layered = road.clone();
    let layers = [(0.0, n(0.05)), (0.15, n(0.4)), (0.8, n(1.5)), (3.0, n(6.0))];
    layered.field = IndexField::new(Model::Layered(Layered::new(&layers).unwrap()));
    layered.params = layers.iter().map(|l| l.1).collect();
    march_and_check("layered", &gpu, &layered);

    let mut bumped = road.clone();
    // Over the road in front of the red car, clear of the poles and bushes beside it.
    bumped.field.bumps.push(Bump {
        center: nalgebra::Vector3::new(0.0, 1.0, 550.0),
        radius_m: 15.0,
        amplitude: 5e-4,
    });
    bumped.params.push(5e-4);
    march_and_check("bump", &gpu, &bumped);
}

#[test]
fn a_world_too_big_for_the_device_is_refused_not_a_crash() {
    let adapter = pollster::block_on(
        wgpu::Instance::default().request_adapter(&wgpu::RequestAdapterOptions::default()),
    )
    .unwrap();
    let small = wgpu::Limits {
        max_storage_buffer_binding_size: 1 << 16,
        ..wgpu::Limits::default()
    };
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        required_limits: small,
        ..Default::default()
    }))
    .unwrap();
    let scene = mirage_render::demo::scene("road").unwrap();
    let base = world(&scene).unwrap();
    let textured = |side: usize| {
        let mut mesh = base.mesh.clone();
        let mut board = Mesh::default();
        board.materials.push(Material {
            base_color: [1.0; 3],
            texture: Some(Texture {
                width: side,
                height: side,
                texels: vec![[0.5; 3]; side * side],
            }),
            ..Material::color([1.0; 3])
        });
        board.push([[0.0, 1.0, 50.0], [1.0, 1.0, 50.0], [1.0, 2.0, 50.0]], 0);
        mesh.append(board);
        World::new(mesh, base.ground, base.sky)
    };
    // 8 bytes a texel: 16² fits in 64 KiB, 256² does not.
    assert!(GpuWorld::new(&device, &queue, &textured(16)).is_some());
    assert!(GpuWorld::new(&device, &queue, &textured(256)).is_none());
}

/// Share of `pixels` for which `ok` holds.
fn share(pixels: impl Iterator<Item = bool>) -> f64 {
    let (mut n, mut good) = (0, 0);
    for ok in pixels {
        n += 1;
        good += ok as usize;
    }
    good as f64 / n.max(1) as f64
}

#[test]
fn whole_gpu_frames_agree_with_the_cpu_render_in_colour_depth_and_stmap() {
    let gpu = gpu();
    let aovs = Aovs {
        depth: true,
        stmap: true,
    };
    // The sea through a shifted lens with wide pixels: the GPU's camera is the CPU's.
    for (name, shift, pixel_aspect) in [("road", [0.0, 0.0], 1.0), ("sea", [0.05, -0.1], 1.25)] {
        let scene = solved(name);
        let camera = Camera {
            width: 160,
            height: 90,
            shift,
            pixel_aspect,
            ..scene.camera
        };
        let w = world(&scene).unwrap();
        let mut renderer = GpuRenderer::new(gpu.clone(), &w).unwrap();
        let frame = renderer.render(&scene, camera, false, aovs).unwrap();
        let cpu = cpu(&w, &scene, camera, false).render(aovs, &|_| {});
        let (straight, _) = cpu_frames(&w, &scene, camera);
        let rgba = to_display_rgba8(frame.view, &frame.color);
        check(name, &agreement(&rgba, &straight, &cpu, 160, 90));
        // Depth and STMap where both see geometry (edges and hidden surfaces may differ).
        let (d, cd) = (frame.depth.as_ref().unwrap(), cpu.depth.as_ref().unwrap());
        let both: Vec<usize> = (0..160 * 90)
            .filter(|&i| frame.hit_geometry[i] && cpu.hit_geometry[i])
            .collect();
        assert!(both.len() > 200, "{name}: {} geometry pixels", both.len());
        let depth_ok = share(both.iter().map(|&i| ((d[i] - cd[i]) / cd[i]).abs() < 0.02));
        let (st, cst) = (frame.stmap.as_ref().unwrap(), cpu.stmap.as_ref().unwrap());
        let stmap_ok = share(both.iter().map(|&i| match (st[i], cst[i]) {
            (Some(a), Some(b)) => ((a[0] - b[0]) * 160.0).hypot((a[1] - b[1]) * 90.0) < 1.5,
            _ => false,
        }));
        eprintln!(
            "{name}: depth within 2 % on {:.1} %, STMap within 1.5 px on {:.1} % of {} pixels",
            depth_ok * 100.0,
            stmap_ok * 100.0,
            both.len()
        );
        assert!(depth_ok > 0.9, "{name}: depth");
        assert!(stmap_ok > 0.9, "{name}: STMap");
        // Sky pixels have the sky's depth, as on the CPU (but at the horizon, where a ray that
        // grazes the ground at the end of its path may fall either way).
        let sky = share(
            (0..160 * 90)
                .filter(|&i| cd[i] == SKY_DEPTH_M)
                .map(|i| d[i] == SKY_DEPTH_M),
        );
        assert!(
            sky > 0.98,
            "{name}: sky depth on {:.1} % of sky pixels",
            sky * 100.0
        );
        // Straight rays: the STMap is the identity (pixel centres) wherever geometry shows.
        let flat = renderer.render(&scene, camera, true, aovs).unwrap();
        let st = flat.stmap.as_ref().unwrap();
        let identity = share((0..160 * 90).filter(|&i| flat.hit_geometry[i]).map(|i| {
            let (x, y) = ((i % 160) as f32 + 0.5, (i / 160) as f32 + 0.5);
            st[i].is_some_and(|[u, v]| (u * 160.0 - x).hypot((1.0 - v) * 90.0 - y) < 0.75)
        }));
        assert!(
            identity > 0.95,
            "{name}: straight STMap identity on {identity}"
        );
    }
}

/// The road over the sphere, frame against frame (the sea over the sphere, whose looming rays
/// meet water beyond the straight view's horizon, is checked by
/// `over_the_sphere_the_march_turns_its_rows_about_the_cameras_radial` and the sphere demos).
#[test]
fn gpu_frames_over_the_round_earth_agree_with_the_cpu_render() {
    let gpu = gpu();
    let mut scene = solved("road");
    scene.field.earth = mirage_core::earth::Earth::Sphere {
        radius_m: mirage_core::earth::EARTH_RADIUS_M,
    };
    let camera = Camera {
        width: 160,
        height: 90,
        ..scene.camera
    };
    let w = world(&scene).unwrap();
    straight_check("road over the sphere", &gpu, &w, &scene);
    let frame = GpuRenderer::new(gpu.clone(), &w)
        .unwrap()
        .render(&scene, camera, false, Aovs::default())
        .unwrap();
    let (straight, curved) = cpu_frames(&w, &scene, camera);
    check(
        "road over the sphere",
        &agreement(
            &to_display_rgba8(frame.view, &frame.color),
            &straight,
            &curved,
            160,
            90,
        ),
    );
}

#[test]
fn the_gpu_draws_the_moon_where_the_cpu_does() {
    let gpu = gpu();
    let mut scene = solved("sea");
    let camera = Camera {
        width: 160,
        height: 90,
        ..scene.camera
    };
    // The moon a little above the view's centre, where the field bends little.
    let d = camera.direction(80.0, 30.0);
    scene.geometry.moon_deg = Some((d.y.asin().to_degrees(), d.x.atan2(d.z).to_degrees()));
    let w = world(&scene).unwrap();
    let mut renderer = GpuRenderer::new(gpu.clone(), &w).unwrap();
    let frame = renderer
        .render(&scene, camera, false, Aovs::default())
        .unwrap();
    let cpu = cpu(&w, &scene, camera, false).render(Aovs::default(), &|_| {});
    let at = |f: &Frame, x: usize, y: usize| display8(f.view, f.color[y * 160 + x]);
    let moon = display8(
        cpu.view,
        mirage_render::sky::MOON_RADIANCE.map(|c| c * w.exposure),
    );
    assert_eq!(at(&cpu, 80, 30), moon);
    let gpu_moon = at(&frame, 80, 30);
    assert!(
        (0..3).all(|k| (gpu_moon[k] as i32 - moon[k] as i32).abs() <= 2),
        "{gpu_moon:?} against {moon:?}"
    );
    // The disk's extent agrees: pixels of moon colour in each frame, counted in the rows
    // around it.
    let count = |f: &Frame| {
        (15..45)
            .flat_map(|y| (60..100).map(move |x| (x, y)))
            .filter(|&(x, y)| {
                let c = at(f, x, y);
                (0..3).all(|k| (c[k] as i32 - moon[k] as i32).abs() <= 2)
            })
            .count()
    };
    let (n_cpu, n_gpu) = (count(&cpu), count(&frame));
    assert!(n_cpu > 50, "{n_cpu} moon pixels");
    assert!(
        (n_gpu as f64 / n_cpu as f64 - 1.0).abs() < 0.15,
        "{n_gpu} against {n_cpu}"
    );
}

#[test]
fn the_gpu_straight_view_under_an_environment_map_is_the_cpus() {
    let gpu = gpu();
    let dir = tempfile::tempdir().unwrap();
    let map = dir.path().join("env.exr");
    // A map with structure in longitude and latitude: a warm band low in the east, sky blue
    // above, dark ground below.
    let (w, h) = (512usize, 256usize);
    let pixels = (0..w * h)
        .map(|k| {
            let (i, j) = (k % w, k / w);
            if j >= h / 2 {
                [0.05, 0.04, 0.03]
            } else if j > h / 3 && i > w / 2 {
                [1.2, 0.6, 0.2]
            } else {
                [0.3, 0.5, 0.9 * (1.0 - j as f32 / h as f32)]
            }
        })
        .collect();
    mirage_render::image_io::write_exr(
        &map,
        &mirage_render::image_io::Rgb {
            width: w,
            height: h,
            pixels,
        },
        Default::default(),
    )
    .unwrap();
    let mut scene = solved("sea");
    scene.camera.look_at = [2000.0, 60.0, 2000.0];
    scene.camera.fov_y_deg = 20.0;
    scene.geometry.environment = Some(mirage_core::scene::EnvironmentRef {
        path: map,
        rotate_deg: 30.0,
        intensity: 0.8,
        origin: "test".into(),
    });
    straight_check(
        "sea under an environment",
        &gpu,
        &world(&scene).unwrap(),
        &scene,
    );
}

#[test]
fn the_gpu_shades_metallic_rough_materials_as_the_cpu_does() {
    let gpu = gpu();
    let scene = solved("road");
    let base = world(&scene).unwrap();
    let mut mesh = base.mesh.clone();
    // A polished copper panel and a rough plastic one beside the road, facing the camera
    // and tilted up toward the sun.
    for (x, metallic, roughness) in [(-3.0, 1.0, 0.25), (3.0, 0.0, 0.6)] {
        let mut board = Mesh::default();
        board.materials.push(Material {
            metallic,
            roughness,
            ..Material::color([0.9, 0.5, 0.3])
        });
        let [a, b, c, d] = [
            [x - 1.5, 0.2, 60.0],
            [x + 1.5, 0.2, 60.0],
            [x + 1.5, 2.4, 61.5],
            [x - 1.5, 2.4, 61.5],
        ];
        board.push([a, b, c], 0);
        board.push([a, c, d], 0);
        mesh.append(board);
    }
    let w = World::new(mesh, base.ground, base.sky);
    straight_check("metallic and rough panels", &gpu, &w, &scene);
}

/// The sea over the sphere from its camera and from 4.3 km aside (the radial there leans
/// 0.7 mrad from the world's y, about a pixel at this size): the march's table rows are
/// traced and turned about the camera's own radial, as the CPU's. Turned about the world's y
/// instead, the aside view's geometry was 82 levels off and none of its bent pixels matched.
#[test]
fn over_the_sphere_the_march_turns_its_rows_about_the_cameras_radial() {
    let gpu = gpu();
    let mut scene = solved("sea");
    let earth = mirage_core::earth::Earth::Sphere {
        radius_m: mirage_core::earth::EARTH_RADIUS_M,
    };
    scene.field.earth = earth;
    let w = world(&scene).unwrap();
    let home = Camera {
        width: 320,
        height: 180,
        ..scene.camera
    };
    let r = mirage_core::earth::EARTH_RADIUS_M + earth.altitude(&home.position());
    for (name, dx, dz) in [
        ("sea over the sphere", 0.0, 0.0),
        ("4.3 km aside", 4000.0, -1500.0),
    ] {
        let mut camera = home;
        camera.position[0] += dx;
        camera.position[2] += dz;
        let (x, z) = (camera.position[0], camera.position[2]);
        camera.position[1] = (r * r - x * x - z * z).sqrt() - mirage_core::earth::EARTH_RADIUS_M;
        let a = whole_frames_agreement(&gpu, &w, &scene, camera);
        if dx == 0.0 {
            // At 320×180 the liners' thin bands (boot top, rails, windows) are finer than
            // where the march lands a looming ray on them, a pixel either way.
            check_share(name, &a, 0.55);
            continue;
        }
        // Aside, the ships are at the frame's edge: fewer pixels, the same bounds.
        eprintln!(
            "{name}: {} geometry pixels, mean |Δ| {:.2} there, {:.2} over the frame; {} bent, \
             {:.1} % matched",
            a.geometry,
            a.geometry_mad,
            a.frame_mad,
            a.bent,
            a.bent_agree * 100.0
        );
        assert!(
            a.geometry > 100 && a.bent > 40,
            "{name}: too few pixels to compare"
        );
        assert!(
            a.geometry_mad < 3.5,
            "{name}: mean |Δ| {:.2} on geometry",
            a.geometry_mad
        );
        assert!(
            a.bent_agree > 0.65,
            "{name}: {:.1} % of bent pixels",
            a.bent_agree * 100.0
        );
        assert!(
            a.frame_mad < 2.0,
            "{name}: mean |Δ| {:.2} over the frame",
            a.frame_mad
        );
    }
}

/// The GPU's whole frame of `scene` through `camera` (320×180) against the CPU's.
fn whole_frames_agreement(gpu: &Gpu, w: &World, scene: &Scene, camera: Camera) -> Agreement {
    let frame = GpuRenderer::new(gpu.clone(), w)
        .unwrap()
        .render(scene, camera, false, Aovs::default())
        .unwrap();
    let (straight, curved) = cpu_frames(w, scene, camera);
    agreement(
        &to_display_rgba8(frame.view, &frame.color),
        &straight,
        &curved,
        320,
        180,
    )
}

/// A sphere demo's whole GPU frame at 320×180 against the CPU's, on the pixels the field
/// moves: at least `bent` of them, a share over `matched` within [`MOVED`] levels, and a mean |Δ|
/// over the frame under `frame_mad`.
fn sphere_demo_agrees(name: &str, bent: usize, matched: f64, frame_mad: f64) {
    let scene = solved(name);
    let w = world(&scene).unwrap();
    let camera = Camera {
        width: 320,
        height: 180,
        ..scene.camera
    };
    let a = whole_frames_agreement(&gpu(), &w, &scene, camera);
    eprintln!(
        "{name}: {} bent pixels, {:.1} % matched; mean |Δ| {:.2} over the frame",
        a.bent,
        a.bent_agree * 100.0,
        a.frame_mad
    );
    assert!(
        a.bent > bent,
        "{name}: the field moves only {} pixels",
        a.bent
    );
    assert!(
        a.bent_agree > matched,
        "{name}: {:.1} % of bent pixels",
        a.bent_agree * 100.0
    );
    assert!(
        a.frame_mad < frame_mad,
        "{name}: mean |Δ| {:.2} over the frame",
        a.frame_mad
    );
}

/// The hull-down demo: its ship beyond the straight horizon is lifted into view by the
/// inversion, on rays bent over the curvature. The ground hides the hull from the straight
/// view, so the march finds it in the hidden layer (the meshes behind the ground along the
/// straight rays); without that layer only 13 % of the pixels the field moves matched. The
/// sea those rays meet beyond the straight horizon is shaded where they land, along their
/// own direction: while it took the straight view's colour at the pixel the landing point
/// projects to (nearer sea, seen along another direction), 64 % matched, with a mean |Δ| of
/// 4.4 levels over the frame.
#[test]
fn a_hull_beyond_the_straight_horizon_is_met_in_the_hidden_layer() {
    sphere_demo_agrees("hull-down", 500, 0.95, 1.0);
}

/// The sunset demo: its sun, 0.3° under the horizon, is lifted and flattened by 500 km of
/// air and shows on rays that leave the scene, shaded with the sky toward their final
/// direction; the tanker hull-down 30 km out is stretched up into the duct (the hidden
/// layer). Before the table rows were traced in segments, lavapipe cut them short after
/// some 40 km and 1 % of the bent pixels matched; before the march shaded the sea it meets,
/// 83 %.
#[test]
fn the_sunset_demos_sun_is_lifted_on_the_gpu_as_on_the_cpu() {
    sphere_demo_agrees("sunset", 3000, 0.93, 1.0);
}

/// `render --gpu` frames hold exposed scene-linear radiance as the CPU's do, past the
/// picture's range: the sunset's flattened sun reads tens of times the display's white on
/// both, and its brightest pixels agree; the display pass makes of the GPU's radiance the
/// picture the CPU's view transform makes, level for level.
#[test]
fn gpu_frames_carry_the_cpus_hdr_radiance_and_the_display_pass_its_picture() {
    let scene = solved("sunset");
    let w = world(&scene).unwrap();
    let camera = Camera {
        width: 320,
        height: 180,
        ..scene.camera
    };
    let gpu = gpu();
    let frame = GpuRenderer::new(gpu.clone(), &w)
        .unwrap()
        .render(&scene, camera, false, Aovs::default())
        .unwrap();
    let (_, cpu) = cpu_frames(&w, &scene, camera);
    assert_eq!(frame.view, cpu.view);
    let brightest = |f: &Frame| {
        let mut y: Vec<f64> = f.color.iter().map(|&c| luminance(c)).collect();
        y.sort_by(f64::total_cmp);
        y[y.len() - 20]
    };
    let (g, c) = (brightest(&frame), brightest(&cpu));
    eprintln!("sunset: 20th brightest pixel {g:.1} on the GPU, {c:.1} on the CPU");
    assert!(c > 10.0, "the CPU's sun reads only {c}");
    assert!((g / c - 1.0).abs() < 0.1, "GPU {g} against CPU {c}");
    // The display pass over a march's output.
    let (device, queue) = (&gpu.device, &gpu.queue);
    let out = march_over(&gpu, &scene, &gpu_straight(&gpu, &w, &scene, &camera), 0);
    for transform in [ViewTransform::Agx, ViewTransform::Standard] {
        let shown = Display::picture(device, 320, 180);
        Display::new(device).run(device, queue, &out, transform, &shown);
        let on_gpu = gpu.read_texture(&shown).unwrap();
        let on_cpu = picture(&gpu, &out, transform);
        let worst = on_gpu
            .iter()
            .zip(&on_cpu)
            .map(|(a, b)| (*a as i32 - *b as i32).abs())
            .max()
            .unwrap();
        assert!(
            worst <= 1,
            "{transform:?}: the display pass is {worst} levels off"
        );
    }
}

/// The sun's shadow on the GPU: a 4 m cube under a 30° sun on grey ground (the CPU's
/// shadow test) darkens the ground in its shadow to the sky's share of the light, as the
/// CPU's shadow ray does (without the sky's occlusion, which the GPU does not draw), and
/// leaves the open ground beside it as lit as ground with no cube at all.
#[test]
fn a_cube_casts_its_shadow_on_the_gpu_as_on_the_cpu() {
    let mut scene = solved("flat");
    scene.field = IndexField::new(Model::Gradient);
    scene.params = vec![1.0003, 0.0];
    let sky = mirage_render::sky::Sky::new(30.0, 0.0);
    let ground = Some(mirage_render::world::Ground::Plain([0.3; 3]));
    let cube = World::new(
        Mesh::cuboid([-2.0, 0.0, -2.0], [2.0, 4.0, 2.0], [0.5; 3]),
        ground,
        sky,
    );
    // The same light without the cube: a sliver far off casts nothing near.
    let bare = World::new(
        Mesh::cuboid([500.0, 0.0, 500.0], [500.1, 0.1, 500.1], [0.5; 3]),
        ground,
        sky,
    );
    let camera = Camera {
        position: [9.0, 12.0, -22.0],
        look_at: [0.0, 0.0, -4.0],
        fov_y_deg: 40.0,
        width: 160,
        height: 120,
        ..scene.camera
    };
    let gpu = gpu();
    let frame = |w: &World| {
        GpuRenderer::new(gpu.clone(), w)
            .unwrap()
            .render(&scene, camera, true, Aovs::default())
            .unwrap()
    };
    let (with_cube, without) = (frame(&cube), frame(&bare));
    let cpu = cpu(&cube, &scene, camera, true).render(Aovs::default(), &|_| {});
    let at = |f: &Frame, p: [f64; 3]| {
        let [x, y] = camera.project(&p.into()).unwrap();
        let (x, y) = (x as usize, y as usize);
        (0..9)
            .map(|k| luminance(f.color[(y + k / 3 - 1) * 160 + x + k % 3 - 1]))
            .sum::<f64>()
            / 9.0
    };
    let (shadow, open) = ([0.0, 0.0, -4.5], [7.0, 0.0, -4.5]);
    let gpu_ratio = at(&with_cube, shadow) / at(&with_cube, open);
    let cpu_ratio = at(&cpu, shadow) / at(&cpu, open);
    eprintln!("shadow / open ground: GPU {gpu_ratio:.3}, CPU {cpu_ratio:.3}");
    assert!(
        gpu_ratio < 0.6,
        "the GPU's shadow reads {gpu_ratio} of the open ground"
    );
    assert!(
        (gpu_ratio - cpu_ratio).abs() < 0.03,
        "GPU {gpu_ratio}, CPU {cpu_ratio}"
    );
    let lit = at(&with_cube, open) / at(&without, open);
    assert!(
        (lit - 1.0).abs() < 0.01,
        "the open ground beside the cube: {lit}"
    );
    // The cube's lit and shaded faces as the CPU has them.
    let mad = with_cube
        .color
        .iter()
        .zip(&cpu.color)
        .map(|(g, c)| (display8(cpu.view, *g)[1] as f64 - display8(cpu.view, *c)[1] as f64).abs())
        .sum::<f64>()
        / (160.0 * 120.0);
    assert!(mad < 1.5, "mean |Δ| {mad:.2} levels over the frame");
}

/// The largest relative difference of `gpu` from `cpu` over channels, against a floor of
/// `floor` (values near 0).
fn relative(gpu: [f32; 3], cpu: [f32; 3], floor: f32) -> f32 {
    (0..3)
        .map(|k| (gpu[k] - cpu[k]).abs() / cpu[k].abs().max(floor))
        .fold(0.0, f32::max)
}

#[test]
fn the_shaders_shading_is_the_cpus_point_by_point() {
    use mirage_gpu::probe::{Shade, probe_shading};
    use mirage_render::world::{Ground, Seen};
    let gpu = gpu();
    // Deterministic sample directions over the sphere (a Fibonacci spiral).
    let dirs: Vec<nalgebra::Vector3<f64>> = (0..200)
        .map(|k| {
            let z = 1.0 - 2.0 * (k as f64 + 0.5) / 200.0;
            let a = k as f64 * 2.399_963;
            let s = (1.0 - z * z).sqrt();
            nalgebra::Vector3::new(s * a.cos(), z, s * a.sin())
        })
        .collect();
    let f3 = |v: &nalgebra::Vector3<f64>| [v.x as f32, v.y as f32, v.z as f32];
    use mirage_render::materials::Pattern;
    // The demos' grounds, and the road's world over each `[render] ground_material` pattern,
    // tinted.
    let cases = [
        ("road", None),
        ("sea", None),
        ("sunset", None),
        ("road", Some(Ground::Patterned(Pattern::Asphalt, [1.0; 3]))),
        (
            "road",
            Some(Ground::Patterned(Pattern::Sand, [0.9, 1.1, 1.3])),
        ),
        (
            "road",
            Some(Ground::Patterned(Pattern::Grass, [1.2, 0.8, 1.0])),
        ),
    ];
    for (name, over) in cases {
        let scene = solved(name);
        let mut w = world(&scene).unwrap();
        if over.is_some() {
            w.ground = over;
        }
        let k = w.exposure;
        let exposed = |c: [f32; 3]| c.map(|v| v * k);
        let view = gpu_straight(&gpu, &w, &scene, &scene.camera);
        let ground = w.ground.unwrap();
        let mut shades = Vec::new();
        let mut want = Vec::new();
        // (kind, bound): f32 against f64 for the analytic functions; the sky table is read
        // through half floats and the texture unit's bilinear filter (8-bit weights).
        let mut bounds = Vec::new();
        for d in &dirs {
            shades.push(Shade::Sky { d: f3(d) });
            want.push(exposed(w.radiance(d)));
            bounds.push(("sky", 5e-3));
            let albedo = [0.2, 0.5, 0.8];
            shades.push(Shade::Lit { albedo, n: f3(d) });
            want.push(exposed(w.lit(albedo, d)));
            bounds.push(("lit", 1e-5));
            let down = nalgebra::Vector3::new(d.x, -d.y.abs().max(0.01), d.z).normalize();
            let length_m = 10.0 + 5_000.0 * (1.0 + d.x) as f32;
            let color = [0.1, 0.2, 0.3];
            shades.push(Shade::Hazed {
                color,
                incoming: f3(&down),
                length_m,
            });
            want.push(exposed(w.hazed(
                color.map(|c| c / k),
                &down,
                length_m as f64,
            )));
            bounds.push(("haze", 1e-5));
            let p = [37.0 * d.x as f32, 0.0, 300.0 + 200.0 * d.z as f32];
            let footprint_m = 0.001 + 0.5 * (1.0 + d.y) as f32;
            shades.push(Shade::Ground {
                p,
                incoming: f3(&down),
                footprint_m,
            });
            let point = nalgebra::Vector3::new(p[0] as f64, 0.0, p[2] as f64);
            want.push(exposed(w.ground_color(
                ground,
                &point,
                &down,
                footprint_m as f64,
                0.0,
                Seen::ALL,
            )));
            // The sea mirrors the half-float sky; the patterns' noise hashes are exact, their
            // cells' fractions and the sheen's GGX single precision.
            bounds.push(("ground", if ground == Ground::Water { 5e-3 } else { 5e-4 }));
            // Up to AgX's white and, for the upper half, past it, where highlights keep
            // their hue.
            let over = if d.y > 0.0 {
                1.0 + 60.0 * d.y as f32
            } else {
                1.0
            };
            let c = [
                4.0 * (1.0 + d.x) as f32 * over,
                2.0 * (1.0 + d.y) as f32 * over,
                0.3 * (1.0 + d.z) as f32 * over,
            ];
            shades.push(Shade::Display { c });
            want.push(mirage_render::view::display(w.view, c));
            bounds.push(("display", 3e-5));
            // The material functions alone, over their arguments' ranges.
            let t = (1.0 + d.z) / 2.0;
            let (x, z) = (300.0 * d.x, 300.0 * d.z + 50.0 * d.y);
            let (cell, fine) = (0.02 + 0.5 * t, 1e-4 + 0.1 * t * t);
            shades.push(Shade::Noise {
                x: x as f32,
                z: z as f32,
                cell: cell as f32,
                footprint: fine as f32,
                seed: 1 + (d.y.abs() * 5.0) as u32,
            });
            let seed = 1 + (d.y.abs() * 5.0) as u32;
            let noise = mirage_render::materials::value_noise(x, z, cell, fine, seed);
            want.push([noise, 0.0, 0.0]);
            // f32 coordinates of a few hundred metres over centimetre cells: the cell
            // fraction carries ~10⁻⁵ m of rounding.
            bounds.push(("noise", 5e-3));
            let cos = t.clamp(0.0, 1.0);
            shades.push(Shade::Fresnel { cos: cos as f32 });
            want.push([
                mirage_render::ocean::fresnel(cos) as f32,
                mirage_render::materials::schlick_weight(cos) as f32,
                0.0,
            ]);
            bounds.push(("fresnel", 1e-5));
            let alpha = 0.05 + 0.9 * (1.0 + d.x) / 2.0;
            shades.push(Shade::Ggx {
                cos: cos as f32,
                alpha: alpha as f32,
            });
            want.push([mirage_render::materials::ggx(cos, alpha) as f32, 0.0, 0.0]);
            bounds.push(("ggx", 1e-5));
            let sun = w.sky.light;
            shades.push(Shade::Sheen {
                incoming: f3(&down),
                sun: f3(&sun),
            });
            want.push([
                mirage_render::materials::sheen(&down, &sun, mirage_render::sky::sun_solid_angle())
                    as f32,
                0.0,
                0.0,
            ]);
            bounds.push(("sheen", 1e-5));
        }
        let got = probe_shading(&gpu, &view, &shades).unwrap();
        let mut worst = std::collections::BTreeMap::new();
        for ((g, c), (kind, bound)) in got.iter().zip(&want).zip(&bounds) {
            let r = relative(
                *g,
                *c,
                1e-3 * c.iter().fold(0.0f32, |a, b| a.max(*b)).max(1e-3),
            );
            let e = worst.entry(*kind).or_insert((0.0f32, *bound));
            e.0 = e.0.max(r);
        }
        for (kind, (r, bound)) in &worst {
            eprintln!(
                "{name} {over:?}: {kind} worst relative difference {r:.2e} (bound {bound:.0e})"
            );
            assert!(
                r < &(*bound as f32),
                "{name} {over:?}: {kind}: {r:.2e} over {bound:.0e}"
            );
        }
    }
}

/// texture.wgsl's bilinear, wrapping `sample` against `mesh::Texture::sample` at points over
/// and beyond a 7 × 5 texture of pseudo-random texels (wrapping both ways, texel centres,
/// edges): with the texels rounded to the f16 the shaders store, within 10⁻⁵ relative; the
/// f16 storage itself moves a sample by at most 2⁻¹¹ relative.
#[test]
fn the_shaders_texture_sampling_is_the_cpus_point_by_point() {
    use mirage_gpu::probe::probe_texture;
    use mirage_render::mesh::{Material, Texture};
    let gpu = gpu();
    let (w, h) = (7, 5);
    let mut state = 12345u64;
    let mut next = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 40) as f32 / (1u64 << 24) as f32
    };
    let texels: Vec<[f32; 3]> = (0..w * h)
        .map(|_| [next(), next() * 4.0, next() * 0.01])
        .collect();
    let f16 = |x: f32| half::f16::from_f32(x).to_f32();
    let stored = Texture {
        width: w,
        height: h,
        texels: texels.iter().map(|c| c.map(f16)).collect(),
    };
    let material = Material {
        texture: Some(Texture {
            width: w,
            height: h,
            texels,
        }),
        ..Material::color([1.0; 3])
    };
    let mut uvs = Vec::new();
    for i in -8..=22 {
        for j in -6..=16 {
            uvs.push([i as f32 / 14.0 + 0.013, j as f32 / 10.0 - 0.007]);
        }
    }
    uvs.extend([[0.5 / 7.0, 0.5 / 5.0], [0.0, 0.0], [1.0, 1.0], [-1.0, 2.0]]);
    let got = probe_texture(&gpu, &material, &uvs).unwrap();
    let mut worst = (0.0f32, 0.0f32);
    for (uv, g) in uvs.iter().zip(&got) {
        let want = stored.sample(*uv);
        let exact = material.texture.as_ref().unwrap().sample(*uv);
        for k in 0..3 {
            worst.0 = worst
                .0
                .max((g[k] - want[k]).abs() / want[k].abs().max(1e-3));
            worst.1 = worst
                .1
                .max((want[k] - exact[k]).abs() / exact[k].abs().max(1e-3));
        }
    }
    eprintln!(
        "texture sampling: worst relative {:.2e} (f16 storage {:.2e})",
        worst.0, worst.1
    );
    assert!(worst.0 < 1e-5, "{:.2e}", worst.0);
    assert!(worst.1 < 1.0 / 2048.0, "{:.2e}", worst.1);
}
