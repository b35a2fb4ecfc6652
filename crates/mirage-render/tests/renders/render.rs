//! Renderer tests against independent expectations: a brute-force ray cast, the solver's own
//! targets, an analytic parabola, small golden images, and the STMap round trip.
#![allow(clippy::unwrap_used)]

use mirage_core::camera::Camera;
use mirage_core::field::{IndexField, Model};
use mirage_core::path::TraceSettings;
use mirage_core::scene::Scene;
use mirage_render::image_io::{self, Rgb};
use mirage_render::mesh::Mesh;
use mirage_render::render::{Aovs, Frame, Outcome, Renderer};
use mirage_render::scene_world::world;
use mirage_render::sky::Sky;
use mirage_render::view::ViewTransform;
use mirage_render::world::World;
use nalgebra::Vector3;
use std::path::{Path, PathBuf};

fn demo(name: &str) -> Scene {
    mirage_render::demo::scene(name).unwrap()
}

fn solved(name: &str) -> Scene {
    demo(name).solved().unwrap()
}

fn small(camera: Camera, w: u32, h: u32) -> Camera {
    Camera {
        width: w,
        height: h,
        ..camera
    }
}

fn render(world: &World, scene: &Scene, camera: Camera, straight: bool, aovs: Aovs) -> Frame {
    Renderer::of_scene(world, scene, camera, straight).render(aovs, &|_| {})
}

/// Möller–Trumbore in f64 over every triangle: the reference for straight rays.
fn brute_force(world: &World, o: &Vector3<f64>, d: &Vector3<f64>) -> Option<(usize, f64)> {
    let mut best: Option<(usize, f64)> = None;
    for (i, t) in world.mesh.triangles.iter().enumerate() {
        let v = |k: usize| Vector3::new(t[k][0] as f64, t[k][1] as f64, t[k][2] as f64);
        let (e1, e2) = (v(1) - v(0), v(2) - v(0));
        let p = d.cross(&e2);
        let det = e1.dot(&p);
        if det.abs() < 1e-12 {
            continue;
        }
        let s = o - v(0);
        let u = s.dot(&p) / det;
        let q = s.cross(&e1);
        let w = d.dot(&q) / det;
        let dist = e2.dot(&q) / det;
        if u >= 0.0 && w >= 0.0 && u + w <= 1.0 && dist > 0.0 && best.is_none_or(|b| dist < b.1) {
            best = Some((i, dist));
        }
    }
    best
}

#[test]
fn straight_mode_equals_a_plain_ray_cast() {
    let scene = demo("road");
    let w = world(&scene).unwrap();
    let camera = small(scene.named_camera("wide").unwrap(), 160, 90);
    let renderer = Renderer::of_scene(&w, &scene, camera, true);
    let (mut same, mut total, mut hits) = (0, 0, 0);
    for y in 0..90 {
        for x in 0..160 {
            let d = camera.direction(x as f64 + 0.5, y as f64 + 0.5);
            let reference = brute_force(&w, &camera.position(), &d);
            let got = renderer.trace_direction(&d);
            total += 1;
            let agree = match (reference, got) {
                (
                    Some((tri, dist)),
                    Outcome::Surface {
                        triangle, point, ..
                    },
                ) => {
                    hits += 1;
                    (tri == triangle || ((point - camera.position()).norm() - dist).abs() < 1e-3)
                        && ((point - camera.position()).norm() - dist).abs() < 0.05
                }
                (None, Outcome::Ground { point, .. }) => point.y.abs() < 1e-6 && d.y < 0.0,
                (None, Outcome::Sky { .. }) => d.y >= 0.0,
                _ => false,
            };
            same += agree as usize;
        }
    }
    assert!(hits > 200, "the view sees geometry ({hits} hits)");
    assert!(
        same as f64 >= 0.995 * total as f64,
        "{same} of {total} pixels agree"
    );
}

#[test]
fn curved_rays_in_a_uniform_field_render_the_straight_image() {
    let mut scene = demo("road");
    scene.field = IndexField::new(Model::Gradient);
    scene.params = vec![1.000_293, 0.0];
    let w = world(&scene).unwrap();
    let camera = small(scene.camera, 160, 90);
    let straight = render(&w, &scene, camera, true, Aovs::default());
    let curved = render(&w, &scene, camera, false, Aovs::default());
    let differ = straight
        .hit_geometry
        .iter()
        .zip(&curved.hit_geometry)
        .filter(|(a, b)| a != b)
        .count();
    // Paths come from a table by nearest launch elevation (a quarter pixel apart), so a few
    // pixels right on an edge may fall to the other side.
    assert!(
        differ * 1000 <= straight.hit_geometry.len(),
        "{differ} pixels changed class"
    );
    let mad: f32 = straight
        .color
        .iter()
        .zip(&curved.color)
        .map(|(a, b)| (0..3).map(|k| (a[k] - b[k]).abs()).sum::<f32>())
        .sum::<f32>()
        / (3.0 * straight.color.len() as f32);
    assert!(mad < 2e-3, "mean absolute difference {mad}");
}

/// A lens shift only moves the frame across the image plane: a shifted camera's render is a
/// crop of the render of a larger, unshifted camera with the same focal length centred on
/// its axis (here 32 columns in), curved rays and all.
#[test]
fn a_shifted_lens_renders_a_crop_of_a_wider_view() {
    let mut scene = solved("road");
    scene.field.turbulence = None;
    let w = world(&scene).unwrap();
    let shifted = Camera {
        shift: [0.1, 0.2],
        ..small(scene.camera, 160, 90)
    };
    // Axis at (80 − 0.1·160, 45 + 0.2·160) = (64, 77): a 192 × 154 view centred there.
    assert_eq!(shifted.principal_point(), [64.0, 77.0]);
    let f = shifted.focal_px();
    let wide = Camera {
        fov_y_deg: 2.0 * (77.0 / f).atan().to_degrees(),
        ..small(scene.camera, 192, 154)
    };
    let a = render(&w, &scene, shifted, false, Aovs::default());
    let b = render(&w, &scene, wide, false, Aovs::default());
    let mut differ = 0;
    let mut mad = 0.0;
    for j in 0..90 {
        for i in 0..160 {
            let (p, q) = (j * 160 + i, j * 192 + i + 32);
            differ += usize::from(a.hit_geometry[p] != b.hit_geometry[q]);
            mad += (0..3)
                .map(|k| (a.color[p][k] - b.color[q][k]).abs())
                .sum::<f32>();
        }
    }
    let mad = mad / (3.0 * 160.0 * 90.0);
    // Each camera tabulates its own launch elevations (a quarter pixel apart, from its own
    // lowest), so a few pixels right on an edge fall to the other side (most of them on the
    // far hills' thin silhouettes, which the mirage lifts and mirrors).
    assert!(
        differ * 250 <= 160 * 90,
        "{differ} pixels changed class (mad {mad})"
    );
    assert!(mad < 2e-3, "mean absolute difference {mad}");
}

#[test]
fn after_solving_each_destination_shows_the_object_at_its_source() {
    for name in ["road", "sea", "fata-morgana", "flat"] {
        // The solve is of the mean field: without the demo's shimmer.
        let mut scene = solved(name);
        scene.field = scene.field.mean();
        let w = world(&scene).unwrap();
        let renderer = Renderer::of_scene(&w, &scene, scene.camera, false);
        let straight = Renderer::of_scene(&w, &scene, scene.camera, true);
        let cam = scene.camera.position();
        for (i, p) in scene.pairs.iter().enumerate() {
            let (src, dst) = (p.pair.source(), p.pair.destination());
            // Along the exact direction of the destination.
            let hit = renderer
                .trace_direction(&(dst - cam).normalize())
                .point()
                .unwrap();
            let miss = (hit - src).norm();
            assert!(
                miss < 0.1,
                "{name} pair {i}: the ray toward the destination hits {hit:?}, {miss:.3} m from the source"
            );
            // At the destination's pixel, within the pixel's own footprint of the source.
            let [px, py] = scene.camera.project(&dst).unwrap();
            let d = scene.camera.direction(px.floor() + 0.5, py.floor() + 0.5);
            let at_pixel = renderer.trace_direction(&d).point().unwrap();
            let footprint = (src - cam).norm() / scene.camera.focal_px();
            assert!(
                (at_pixel - src).norm() < 0.1 + 8.0 * footprint,
                "{name} pair {i}: pixel shows {at_pixel:?}"
            );
            if !p.pair.is_anchor() {
                // Without the mirage the same direction shows something else.
                let plain = straight
                    .trace_direction(&(dst - cam).normalize())
                    .point()
                    .map_or(f64::INFINITY, |x| (x - src).norm());
                assert!(
                    plain > 1.0,
                    "{name} pair {i}: straight rays already show the source ({plain} m)"
                );
            }
        }
    }
}

#[test]
fn a_curved_path_does_not_step_over_thin_plates() {
    // n² = n0² + α·h bends rays into parabolas h = h0 + x·tanθ + α·x²/(4β²).
    let (n0, alpha, h0) = (1.000_293, -2e-5, 60.0);
    let field = IndexField::new(Model::Gradient);
    let params = [n0, alpha];
    let camera = Camera {
        position: [0.0, h0, 0.0],
        look_at: [0.0, h0, 1000.0],
        up: [0.0, 1.0, 0.0],
        fov_y_deg: 1.0,
        width: 64,
        height: 64,
        shift: [0.0, 0.0],
        pixel_aspect: 1.0,
    };
    let settings = TraceSettings {
        ground: false,
        ..TraceSettings::default()
    };
    let beta = (n0 * n0 + alpha * h0).sqrt();
    let path_height = |z: f64| h0 + alpha * z * z / (4.0 * beta * beta);
    for k in 0..40 {
        let z = 137.0 + 71.3 * k as f64;
        let y = path_height(z) as f32;
        // A plate of zero thickness along the ray, 1 m tall, centred on the curved path.
        let mut mesh = Mesh::cuboid([-1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.5; 3]);
        mesh.triangles.iter_mut().flatten().for_each(|p| {
            p[1] += y - 0.5;
            p[2] = z as f32;
        });
        let world = World::new(mesh, None, Sky::new(40.0, 0.0));
        let renderer = Renderer::new(&world, &field, &params, settings, camera, false);
        let outcome = renderer.trace_direction(&Vector3::z());
        let Outcome::Surface { point, .. } = outcome else {
            panic!("plate at z = {z} m missed: {outcome:?}")
        };
        assert!((point.z - z).abs() < 1e-3 && (point.y - y as f64).abs() < 0.5);
        let straight = Renderer::new(&world, &field, &params, settings, camera, true)
            .trace_direction(&Vector3::z());
        assert!(
            z < 300.0 || !matches!(straight, Outcome::Surface { .. }),
            "a straight ray should miss the plate at {z}"
        );
    }
}

fn golden_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden")
}

#[test]
fn demos_match_their_golden_images() {
    let accept = std::env::var_os("MIRAGE_ACCEPT_GOLDEN").is_some();
    for name in ["road", "sea", "fata-morgana", "flat"] {
        let scene = solved(name);
        let w = world(&scene).unwrap();
        let frame = render(
            &w,
            &scene,
            small(scene.camera, 160, 90),
            false,
            Aovs::default(),
        );
        let image = Rgb {
            width: 160,
            height: 90,
            pixels: frame.color,
        };
        let path = golden_dir().join(format!("{name}.png"));
        if accept {
            image_io::write_png(&path, &image, frame.view).unwrap();
            continue;
        }
        let golden = image_io::read_image(&path)
            .unwrap_or_else(|e| panic!("{e}; run scripts/accept-golden.sh to create it"));
        assert_eq!(
            (golden.width, golden.height),
            (160, 90),
            "{name}: golden image size"
        );
        let shown = image_io::to_display_rgb8(frame.view, &image.pixels);
        let kept = image_io::to_display_rgb8(ViewTransform::Standard, &golden.pixels);
        let diffs: Vec<i32> = shown
            .iter()
            .zip(&kept)
            .map(|(a, b)| (*a as i32 - *b as i32).abs())
            .collect();
        let mean = diffs.iter().sum::<i32>() as f64 / diffs.len() as f64;
        let big = diffs.iter().filter(|d| **d > 40).count() as f64 / diffs.len() as f64;
        assert!(
            mean < 1.5 && big < 0.01,
            "{name}: mean |Δ| {mean:.2} levels, {:.2} % of samples off by > 40 (accept a deliberate change with scripts/accept-golden.sh)",
            big * 100.0
        );
    }
}

#[test]
fn warping_the_straight_render_by_the_stmap_reproduces_the_curved_render() {
    for name in ["road", "flat"] {
        let scene = solved(name);
        let w = world(&scene).unwrap();
        let camera = small(scene.camera, 320, 180);
        let straight = render(&w, &scene, camera, true, Aovs::default());
        let curved = render(
            &w,
            &scene,
            camera,
            false,
            Aovs {
                stmap: true,
                depth: true,
            },
        );
        let stmap = curved.stmap.as_ref().unwrap();
        let plate = Rgb {
            width: 320,
            height: 180,
            pixels: straight.color.clone(),
        };
        let map = image_io::StMap {
            width: 320,
            height: 180,
            uv: stmap.clone(),
        };
        let (warped, mask) = mirage_render::warp::warp(&plate, &map);
        let geometry_at = |x: i64, y: i64| {
            (0..320).contains(&x)
                && (0..180).contains(&y)
                && straight.hit_geometry[(y * 320 + x) as usize]
        };
        let (mut n, mut sum) = (0, 0.0f32);
        for i in 0..320 * 180 {
            let Some([u, v]) = stmap[i] else { continue };
            let (sx, sy) = ((u * 320.0) as i64, ((1.0 - v) * 180.0) as i64);
            // Both see geometry, away from its edges in the straight image.
            let interior = (-1..=1).all(|dy| (-1..=1).all(|dx| geometry_at(sx + dx, sy + dy)));
            if curved.hit_geometry[i] && mask[i] && interior {
                n += 1;
                sum += (0..3)
                    .map(|k| (warped.pixels[i][k] - curved.color[i][k]).abs())
                    .sum::<f32>()
                    / 3.0;
            }
        }
        assert!(n > 500, "{name}: only {n} comparable pixels");
        let mad = sum / n as f32;
        assert!(
            mad < 0.01,
            "{name}: mean absolute difference {mad} over {n} pixels"
        );
        let depth = curved.depth.as_ref().unwrap();
        assert!(depth.iter().all(|d| d.is_finite() && *d > 0.0));
    }
}

#[test]
fn a_cancelled_render_gives_nothing_and_an_uncancelled_one_the_same_frame() {
    use std::sync::atomic::AtomicBool;
    let scene = solved("road");
    let w = world(&scene).unwrap();
    let camera = small(scene.camera, 64, 36);
    let renderer = Renderer::of_scene(&w, &scene, camera, false);
    let rows = std::sync::atomic::AtomicUsize::new(0);
    let cancelled = AtomicBool::new(true);
    let progress = |_| {
        rows.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    };
    assert!(
        renderer
            .render_unless(Aovs::default(), &progress, &cancelled)
            .is_none()
    );
    assert_eq!(rows.into_inner(), 0, "a cancelled render traced rows");
    let whole = renderer
        .render_unless(Aovs::default(), &|_| {}, &AtomicBool::new(false))
        .unwrap();
    assert_eq!(whole.color, renderer.render(Aovs::default(), &|_| {}).color);
}

#[test]
fn over_a_sphere_the_path_table_draws_what_per_pixel_rays_draw() {
    // The sea demo over the round Earth, seen from its camera and from 4.3 km aside at the
    // same altitude (its radial tilted 0.7 mrad from the world's vertical: the table turns
    // about the camera's own radial); a bump of zero amplitude leaves the field as it is but
    // makes the renderer trace every pixel.
    let mut scene = solved("sea");
    let earth = mirage_core::earth::Earth::Sphere {
        radius_m: mirage_core::earth::EARTH_RADIUS_M,
    };
    scene.field.earth = earth;
    let w = world(&scene).unwrap();
    let home = small(scene.camera, 160, 90);
    for (dx, dz) in [(0.0, 0.0), (4000.0, -1500.0)] {
        let mut camera = home;
        let r = mirage_core::earth::EARTH_RADIUS_M + earth.altitude(&home.position());
        camera.position[0] += dx;
        camera.position[2] += dz;
        let (x, z) = (camera.position[0], camera.position[2]);
        camera.position[1] = (r * r - x * x - z * z).sqrt() - mirage_core::earth::EARTH_RADIUS_M;
        let table = Renderer::of_scene(&w, &scene, camera, false).render(Aovs::default(), &|_| {});
        let mut per_pixel = scene.clone();
        per_pixel.field.bumps.push(mirage_core::field::Bump {
            center: Vector3::new(0.0, 1.0, 100.0),
            radius_m: 1.0,
            amplitude: 0.0,
        });
        per_pixel.params.push(0.0);
        let traced =
            Renderer::of_scene(&w, &per_pixel, camera, false).render(Aovs::default(), &|_| {});
        let close = table
            .color
            .iter()
            .zip(&traced.color)
            .filter(|(a, b)| (0..3).all(|k| (a[k] - b[k]).abs() < 0.02))
            .count();
        let share = close as f64 / table.color.len() as f64;
        assert!(
            share > 0.97,
            "camera {dx}, {dz} m aside: {:.1} % of pixels agree",
            share * 100.0
        );
    }
}

#[test]
fn the_scene_places_the_sun_and_its_disk_is_drawn_there() {
    // A low sun straight ahead of the sea camera.
    let mut scene = solved("sea");
    scene.geometry.sun_deg = Some((0.4, 0.0));
    let w = world(&scene).unwrap();
    let want = Vector3::new(0.0, 0.4f64.to_radians().sin(), 0.4f64.to_radians().cos());
    assert!((w.sky.sun - want).norm() < 1e-12);
    // A straight ray at the disk's centre sees the sun's own radiance.
    let r = Renderer::of_scene(&w, &scene, scene.camera, true);
    let centre = r.shade(&r.trace_direction(&want));
    let exposed = |c: [f32; 3]| c.map(|v| v * w.exposure);
    assert_eq!(Some(centre), w.light.sun_radiance(&want).map(exposed));
}

#[test]
fn the_scene_places_the_moon_behind_the_sun() {
    let mut scene = solved("sea");
    scene.geometry.moon_deg = Some((2.0, 10.0));
    let w = world(&scene).unwrap();
    let moon = mirage_render::sky::direction(2.0, 10.0);
    assert!((w.sky.moon.unwrap() - moon).norm() < 1e-12);
    let r = Renderer::of_scene(&w, &scene, scene.camera, true);
    let sees = |d: &Vector3<f64>| r.shade(&r.trace_direction(d));
    let exposed = |c: [f32; 3]| c.map(|v| v * w.exposure);
    assert_eq!(sees(&moon), exposed(mirage_render::sky::MOON_RADIANCE));
    // Just outside its radius, the sky.
    let beside =
        mirage_render::sky::direction(2.0 + 1.05 * mirage_render::sky::MOON_RADIUS_DEG, 10.0);
    assert_ne!(sees(&beside), exposed(mirage_render::sky::MOON_RADIANCE));
    assert_eq!(sees(&beside), exposed(w.background.radiance(&beside)));
    // An eclipse: the sun is in front.
    scene.geometry.sun_deg = Some((2.0, 10.0));
    let w = world(&scene).unwrap();
    let r = Renderer::of_scene(&w, &scene, scene.camera, true);
    assert_eq!(
        Some(r.shade(&r.trace_direction(&moon))),
        w.light
            .sun_radiance(&moon)
            .map(|c| c.map(|v| v * w.exposure))
    );
}

#[test]
fn samples_per_pixel_soften_edges_and_converge_to_a_supersampled_reference() {
    let scene = solved("road");
    let w = world(&scene).unwrap();
    let (cw, ch) = (64u32, 36u32);
    let camera = small(scene.camera, cw, ch);
    let at = |spp: u32, camera: Camera| {
        Renderer::of_scene(&w, &scene, camera, false)
            .with_spp(spp)
            .render(Aovs::default(), &|_| {})
    };
    let one = at(1, camera);
    let four = at(4, camera);
    // More distinct colours at 4 spp: edges take values between the sides'.
    let distinct = |f: &Frame| {
        f.color
            .iter()
            .map(|c| c.map(image_io::linear_to_srgb8))
            .collect::<std::collections::BTreeSet<_>>()
            .len()
    };
    eprintln!(
        "distinct 8-bit colours: {} at 1 spp, {} at 4",
        distinct(&one),
        distinct(&four)
    );
    assert!(
        distinct(&four) as f64 > 1.5 * distinct(&one) as f64,
        "{} against {}",
        distinct(&four),
        distinct(&one)
    );
    // The reference: one centre sample per sub-pixel of an 8× larger image, box-filtered.
    let k = 8u32;
    let big = at(1, small(scene.camera, cw * k, ch * k));
    let reference: Vec<[f32; 3]> = (0..ch)
        .flat_map(|y| (0..cw).map(move |x| (x, y)))
        .map(|(x, y)| {
            let mut sum = [0.0f32; 3];
            for j in 0..k {
                for i in 0..k {
                    let c = big.color[((y * k + j) * cw * k + x * k + i) as usize];
                    (0..3).for_each(|c_| sum[c_] += c[c_]);
                }
            }
            sum.map(|s| s / (k * k) as f32)
        })
        .collect();
    let mean_error = |f: &Frame| {
        f.color
            .iter()
            .zip(&reference)
            .map(|(a, b)| (0..3).map(|c| (a[c] - b[c]).abs()).sum::<f32>() / 3.0)
            .sum::<f32>()
            / f.color.len() as f32
    };
    let (e1, e4, e64) = (
        mean_error(&one),
        mean_error(&four),
        mean_error(&at(64, camera)),
    );
    eprintln!("mean |Δ| from the 8× supersampled frame: {e1} at 1 spp, {e4} at 4, {e64} at 64");
    assert!(e4 < 0.7 * e1 && e64 < 0.35 * e1, "{e1} {e4} {e64}");
    assert!(e64 < 0.004, "{e64}");
    // Edge pixels of the 64-spp frame hold intermediate values: not every pixel is one of
    // the 1-spp frame's colours.
    let ones: std::collections::BTreeSet<_> = one
        .color
        .iter()
        .map(|c| c.map(|v| (v * 4096.0) as i32))
        .collect();
    let between = at(64, camera)
        .color
        .iter()
        .filter(|c| !ones.contains(&c.map(|v| (v * 4096.0) as i32)))
        .count();
    assert!(between > 20, "{between}");
}

#[test]
fn shimmer_moves_smoothly_in_time_and_is_the_seeds_own() {
    let mut scene = solved("road");
    let camera = small(scene.camera, 96, 54);
    let w = world(&scene).unwrap();
    let frame = |scene: &Scene, t: f64, straight: bool| {
        let mut seen = scene.clone();
        if let Some(turbulence) = &mut seen.field.turbulence {
            turbulence.time_s = t;
        }
        Renderer::of_scene(&w, &seen, camera, straight).render(Aovs::default(), &|_| {})
    };
    // The demo's own shimmer off: the mean field's frame.
    scene.field = scene.field.mean();
    let still = frame(&scene, 0.0, false);
    scene.field.turbulence = Some(mirage_core::field::Turbulence::new(
        4e-6,
        0.3,
        [0.3, 0.0, 0.0],
        0.5,
        1,
    ));
    let mad = |a: &Frame, b: &Frame| {
        a.color
            .iter()
            .zip(&b.color)
            .map(|(p, q)| (0..3).map(|k| (p[k] - q[k]).abs()).sum::<f32>())
            .sum::<f32>()
            / a.color.len() as f32
    };
    let frames: Vec<Frame> = (0..6)
        .map(|f| frame(&scene, f as f64 / 24.0, false))
        .collect();
    // Frames differ, and consecutive ones less than frames further apart.
    let near = mad(&frames[0], &frames[1]);
    let far = mad(&frames[0], &frames[5]);
    eprintln!("shimmer: mean |Δ| {near} between consecutive frames, {far} five apart");
    assert!(near > 0.0 && far > 2.0 * near, "{near} {far}");
    // The shimmer moves the picture but keeps it: close to the still frame.
    assert!(mad(&frames[0], &still) < 0.05);
    // The same seed gives the same frames; another seed others.
    assert_eq!(frame(&scene, 2.0 / 24.0, false).color, frames[2].color);
    let mut other = scene.clone();
    other.field.turbulence = Some(mirage_core::field::Turbulence::new(
        4e-6,
        0.3,
        [0.3, 0.0, 0.0],
        0.5,
        2,
    ));
    assert_ne!(frame(&other, 0.0, false).color, frames[0].color);
    // Straight rays see no air: their frames are all the same.
    assert_eq!(
        frame(&scene, 0.0, true).color,
        frame(&scene, 0.2, true).color
    );
    // No strength, no shimmer: the still frame.
    let mut calm = scene.clone();
    calm.field.turbulence = Some(mirage_core::field::Turbulence::new(
        0.0,
        0.3,
        [0.3, 0.0, 0.0],
        0.5,
        1,
    ));
    assert_eq!(frame(&calm, 0.5, false).color, still.color);
    // The solver works on the mean field.
    assert!(scene.problem().field.turbulence.is_none());
}

/// A `w × w/2` latitude–longitude map: `up_left`/`up_right` above the horizon (the left half
/// of the image is longitudes −180°…0°, toward −x), `down` below.
fn env_map(w: usize, up_left: [f32; 3], up_right: [f32; 3], down: [f32; 3]) -> image_io::Rgb {
    let h = w / 2;
    image_io::Rgb {
        width: w,
        height: h,
        pixels: (0..w * h)
            .map(|k| match (k / w < h / 2, k % w < w / 2) {
                (true, true) => up_left,
                (true, false) => up_right,
                (false, _) => down,
            })
            .collect(),
    }
}

#[test]
fn an_environment_map_is_the_sky_the_water_reflects_and_it_turns() {
    let dir = tempfile::tempdir().unwrap();
    let map = dir.path().join("env.exr");
    let (red, yellow, green) = ([1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]);
    image_io::write_exr(&map, &env_map(256, red, yellow, green), Default::default()).unwrap();
    let mut scene = solved("sea");
    scene.field = scene.field.mean();
    scene.geometry.environment = Some(mirage_core::scene::EnvironmentRef {
        path: map.clone(),
        rotate_deg: 0.0,
        intensity: 1.0,
        origin: "test".into(),
    });
    let w = world(&scene).unwrap();
    let r = Renderer::of_scene(&w, &scene, scene.camera, true);
    let sees = |r: &Renderer, d: Vector3<f64>| r.shade(&r.trace_direction(&d.normalize()));
    // Up and toward −x: the upper left quarter, red; toward +x, yellow (no sun disk); as
    // exposed.
    let exposed = |c: [f32; 3]| c.map(|v| v * w.exposure);
    assert_eq!(sees(&r, Vector3::new(-1.0, 1.0, 0.2)), exposed(red));
    assert_eq!(sees(&r, Vector3::new(1.0, 1.0, 0.2)), exposed(yellow));
    // The water reflects the upper half at Fresnel's weight over its own deep colour (lit
    // by the map's irradiance). Seen in a footprint wider than every wave, every wave is
    // roughness: the mirror is the mean of four facets tilted ±σ in each slope about the
    // level, each at its own Fresnel weight, all of which see the red quarter here; the
    // rendered water shows the red sky too.
    let d = Vector3::new(-0.3, -2.0 / 20.0, 1.0).normalize();
    let sigma = (0.5 * w.ocean.slope_variance()).sqrt();
    let got = w.ground_color(
        mirage_render::world::Ground::Water,
        &Vector3::new(0.0, 0.0, 20.0),
        &d,
        1e6,
        0.0,
        mirage_render::world::Seen::ALL,
    );
    let deep = w.lit(mirage_render::world::WATER_ALBEDO, &Vector3::y());
    let mut want = [0.0f32; 3];
    for (a, b) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
        let m = Vector3::new(-a * sigma, 1.0, -b * sigma).normalize();
        // Schlick's weight; a facet the view meets from behind (grazing) mirrors wholly.
        let fresnel = (0.02 + 0.98 * (1.0 - (-d.dot(&m)).clamp(0.0, 1.0)).powi(5)) as f32;
        let mut mirrored = d - m * (2.0 * d.dot(&m));
        // Toward −x; one facet mirrors below the horizon and shows the sky just above it,
        // where the map's texels blend into its lower half.
        assert!(mirrored.x < 0.0, "{mirrored:?}");
        mirrored.y = mirrored.y.max(0.01);
        let sky = w.background.radiance(&mirrored.normalize());
        for k in 0..3 {
            want[k] += 0.25 * (deep[k] * (1.0 - fresnel) + sky[k] * fresnel);
        }
    }
    for k in 0..3 {
        assert!(
            (got[k] - want[k]).abs() < 1e-5,
            "{k}: {got:?} against {want:?}"
        );
    }
    let seen = sees(&r, d);
    assert!(
        seen[0] > seen[2] + 0.05 * w.exposure,
        "the red sky shows in the water: {seen:?}"
    );
    // The map lights the scene: a surface facing up sees about π·(mean of red and yellow).
    let up = w.lit([1.0; 3], &Vector3::y());
    assert!(
        (up[0] - 1.0).abs() < 0.1 && (up[1] - 0.5).abs() < 0.1,
        "{up:?}"
    );
    // Turned 180°, the halves swap.
    scene.geometry.environment.as_mut().unwrap().rotate_deg = 180.0;
    let w = world(&scene).unwrap();
    let r = Renderer::of_scene(&w, &scene, scene.camera, true);
    let exposed = |c: [f32; 3]| c.map(|v| v * w.exposure);
    assert_eq!(sees(&r, Vector3::new(-1.0, 1.0, 0.2)), exposed(yellow));
    assert_eq!(sees(&r, Vector3::new(1.0, 1.0, 0.2)), exposed(red));
    // Bad maps name the file: missing, not 2:1, not an image.
    let bad = |name: &str| {
        let mut s = scene.clone();
        s.geometry.environment.as_mut().unwrap().path = dir.path().join(name);
        world(&s).err().unwrap().to_string()
    };
    image_io::write_exr(
        &dir.path().join("square.exr"),
        &image_io::Rgb {
            width: 8,
            height: 8,
            pixels: vec![[1.0; 3]; 64],
        },
        Default::default(),
    )
    .unwrap();
    std::fs::write(dir.path().join("junk.hdr"), "not an image").unwrap();
    assert!(bad("none.exr").contains("none.exr"));
    assert!(bad("square.exr").contains("twice its height"));
    assert!(bad("junk.hdr").contains("junk.hdr"));
}

#[test]
fn the_sea_glitters_under_the_sun_and_its_waves_move() {
    let mut scene = solved("sea");
    scene.field = scene.field.mean();
    scene.geometry.sun_deg = Some((10.0, 0.0));
    let camera = Camera {
        position: [0.0, 10.0, 0.0],
        look_at: [0.0, 0.0, 300.0],
        fov_y_deg: 40.0,
        width: 120,
        height: 68,
        ..scene.camera
    };
    let w = world(&scene).unwrap();
    let frame = |t: f64| {
        Renderer::of_scene(&w, &scene, camera, true)
            .with_time(t)
            .render(Aovs::default(), &|_| {})
    };
    let f = frame(0.0);
    // Mean brightness of the water below the horizon in a column band.
    let band = |f: &Frame, x0: usize, x1: usize| {
        let rows = 40..68;
        let n = (rows.len() * (x1 - x0)) as f32;
        rows.flat_map(|y| (x0..x1).map(move |x| (x, y)))
            .map(|(x, y)| f.color[y * 120 + x].iter().sum::<f32>())
            .sum::<f32>()
            / n
    };
    // Under the sun (straight ahead) the glitter path; off to the side, the sky's mirror.
    let path = band(&f, 55, 65);
    let aside = band(&f, 0, 10);
    assert!(path > 1.3 * aside, "{path} against {aside}");
    // The waves move: a later frame differs on the water, not in the sky.
    let later = frame(0.5);
    let changed = |y0: usize, y1: usize| {
        (y0 * 120..y1 * 120)
            .filter(|&i| f.color[i] != later.color[i])
            .count()
    };
    assert!(changed(40, 68) > 500);
    assert_eq!(changed(0, 20), 0);
}

/// Writes a glTF quad (y = 0, 2 m square about the origin, UVs over it) whose material is
/// `metallic`/`roughness` with a 2×2 normal map of one normal `map` (RGB bytes).
fn gltf_quad(dir: &Path, metallic: f32, roughness: f32, map: [u8; 3]) -> PathBuf {
    let positions: [[f32; 3]; 4] = [
        [-1.0, 0.0, -1.0],
        [1.0, 0.0, -1.0],
        [1.0, 0.0, 1.0],
        [-1.0, 0.0, 1.0],
    ];
    let uvs: [[f32; 2]; 4] = [[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]];
    let indices: [u16; 6] = [0, 2, 1, 0, 3, 2];
    let mut bin = Vec::new();
    positions
        .iter()
        .flatten()
        .for_each(|v| bin.extend(v.to_le_bytes()));
    uvs.iter()
        .flatten()
        .for_each(|v| bin.extend(v.to_le_bytes()));
    indices.iter().for_each(|v| bin.extend(v.to_le_bytes()));
    std::fs::write(dir.join("quad.bin"), &bin).unwrap();
    let img = image::RgbImage::from_fn(2, 2, |_, _| image::Rgb(map));
    img.save(dir.join("normal.png")).unwrap();
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":[{{"mesh":0}}],
"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0,"TEXCOORD_0":1}},"indices":2,"material":0}}]}}],
"materials":[{{"pbrMetallicRoughness":{{"baseColorFactor":[0.8,0.3,0.1,1.0],"metallicFactor":{metallic},"roughnessFactor":{roughness}}},"normalTexture":{{"index":0}}}}],
"textures":[{{"source":0}}],"images":[{{"uri":"normal.png"}}],
"buffers":[{{"uri":"quad.bin","byteLength":{}}}],
"bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":48}},{{"buffer":0,"byteOffset":48,"byteLength":32}},{{"buffer":0,"byteOffset":80,"byteLength":12}}],
"accessors":[{{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3","min":[-1,0,-1],"max":[1,0,1]}},{{"bufferView":1,"componentType":5126,"count":4,"type":"VEC2"}},{{"bufferView":2,"componentType":5123,"count":6,"type":"SCALAR"}}]}}"#,
        bin.len()
    );
    let path = dir.join("quad.gltf");
    std::fs::write(&path, json).unwrap();
    path
}

#[test]
fn gltf_metallic_roughness_materials_shade_with_ggx_and_their_normal_maps() {
    let dir = tempfile::tempdir().unwrap();
    let load = |metallic, roughness, map| {
        let path = gltf_quad(dir.path(), metallic, roughness, map);
        Mesh::load(&mirage_core::scene::MeshRef {
            path,
            translate: [0.0; 3],
            rotate_y_deg: 0.0,
            scale: [1.0; 3],
            origin: "test".into(),
        })
        .unwrap()
    };
    let flat = [128, 128, 255];
    let mesh = load(1.0, 0.3, flat);
    let m = &mesh.materials[mesh.material_of[0] as usize];
    assert_eq!((m.metallic, m.roughness), (1.0, 0.3));
    assert_eq!(m.base_color, [0.8, 0.3, 0.1]);
    assert_eq!(
        m.normal_map.as_ref().map(|t| (t.width, t.height)),
        Some((2, 2))
    );
    // A sun 30° up toward +z over the quad.
    let sky = Sky::new(30.0, 0.0);
    let world_of = |mesh: Mesh| World::new(mesh, None, sky);
    let w = world_of(mesh);
    let at = Vector3::new(0.1, 0.0, 0.2);
    let looking = |e_deg: f64, az_deg: f64| -mirage_render::sky::direction(e_deg, az_deg);
    // Looking down from the sun's mirror direction: the GGX highlight; away from it, none.
    let mirror = w.surface_color(
        0,
        &at,
        &looking(30.0, 180.0),
        mirage_render::world::Seen::ALL,
    );
    let aside = w.surface_color(
        0,
        &at,
        &looking(30.0, 90.0),
        mirage_render::world::Seen::ALL,
    );
    assert!(mirror[0] > 3.0 * aside[0], "{mirror:?} against {aside:?}");
    // A metal tints its reflection with its base colour.
    assert!(aside[0] > aside[2]);
    // A flat normal map leaves the normal as it is; a tilted one turns it.
    let bumped = world_of(load(1.0, 0.3, [230, 128, 180]));
    let turned = bumped.surface_color(
        0,
        &at,
        &looking(30.0, 180.0),
        mirage_render::world::Seen::ALL,
    );
    assert!(
        (turned[0] - mirror[0]).abs() > 0.05 * mirror[0],
        "{turned:?} {mirror:?}"
    );
    // Roughness 1 is matte: the diffuse light alone, as for generated meshes.
    let matte = world_of(load(0.0, 1.0, flat));
    let c = matte.surface_color(
        0,
        &at,
        &looking(30.0, 180.0),
        mirage_render::world::Seen::ALL,
    );
    // (128/255 is not quite 0: the map's own normal leans by 0.4 %.)
    let diffuse = matte.lit([0.8, 0.3, 0.1], &Vector3::y());
    assert!(
        (0..3).all(|k| (c[k] - diffuse[k]).abs() < 0.01 * diffuse[k]),
        "{c:?} {diffuse:?}"
    );
}

#[test]
fn a_low_sun_is_lifted_most_in_blue_and_least_in_red_by_the_ratio_of_the_refractivities() {
    // The green flash's order: a sun 3° over the horizon seen through the standard atmosphere
    // over the round Earth, traced at the red, green and blue wavelengths. Refraction scales
    // with the refractivity n − 1 for a given air (Ciddor: 1.1 % more in blue than in red at
    // these wavelengths), so the upper limb's lift in each channel must differ in that ratio,
    // blue's the most: the green-blue rim on top.
    let text = "[render]\nsun_elevation_deg = 3.0\nsun_azimuth_deg = 0.0\n\
        [camera]\nposition = [0.0, 10.0, 0.0]\nlook_at = [0.0, 69.2, 1000.0]\n\
        fov_y_deg = 0.5\nwidth = 96\nheight = 512\n\
        [atmosphere]\nmodel = \"standard\"\n[world]\nearth = \"sphere\"\nground = false\n\
        bounds_min = [-600000.0, -30000.0, -600000.0]\nbounds_max = [600000.0, 300000.0, 600000.0]\n\
        [integrator]\ns_max_m = 600000.0\nmax_step_m = 5000.0\n";
    let scene = Scene::parse(text, "flash.toml", Path::new(".")).unwrap();
    let w = world(&scene).unwrap();
    // The row (fractional, from 8 samples a pixel) where the centre column, from the top,
    // first gets a tenth of the way from the sky above the sun to the disk's brightest in
    // channel `k`: the limb (40 % of the centre, limb-darkened) is brighter than that, so the
    // level is crossed inside the pixel the edge is in, not inside the disk.
    let top_edge = |field: &IndexField, straight: bool, k: usize| -> f64 {
        let frame = Renderer::new(
            &w,
            field,
            &scene.params,
            scene.settings,
            scene.camera,
            straight,
        )
        .with_spp(8)
        .render(Aovs::default(), &|_| {});
        let column: Vec<f64> = (0..frame.height)
            .map(|y| frame.color[y * frame.width + frame.width / 2][k] as f64)
            .collect();
        let (sky, peak) = (column[0], column.iter().copied().fold(0.0, f64::max));
        assert!(
            peak > 2.0 * sky,
            "the disk outshines the sky: {peak} vs {sky}"
        );
        let level = sky + 0.1 * (peak - sky);
        let y = column.iter().position(|v| *v > level).unwrap();
        let (a, b) = (column[y - 1], column[y]);
        (y - 1) as f64 + (level - a) / (b - a) + 0.5
    };
    let lift: Vec<f64> = mirage_render::render::RGB_WAVELENGTHS_NM
        .iter()
        .enumerate()
        .map(|(k, &nm)| {
            top_edge(&scene.field, true, k)
                - top_edge(&scene.field.at_wavelength(nm).unwrap(), false, k)
        })
        .collect();
    let refractivity = |nm: f64| {
        let light = mirage_core::air::Light {
            wavelength_nm: nm,
            ..Default::default()
        };
        mirage_core::air::refractivity(&light, 288.15, 101_325.0, 0.0)
    };
    let [r, g, b] = mirage_render::render::RGB_WAVELENGTHS_NM.map(refractivity);
    let want = (b - r) / g;
    let got = (lift[2] - lift[0]) / lift[1];
    // Green's lift is the refraction at the upper limb: Bennett's (1982) formula,
    // `R = cot(h + 7.31/(h + 4.4))′` at apparent altitude `h`, scaled from his 1010 hPa and
    // 10 °C to the standard atmosphere's 1013.25 hPa and 15 °C, puts it at 12.7′.
    let per_px = scene.camera.fov_y_deg / scene.camera.height as f64;
    let bennett = |h: f64| {
        let r = 1.0 / (h + 7.31 / (h + 4.4)).to_radians().tan();
        r * (1013.25 / 1010.0) * (283.15 / 288.15) / 60.0
    };
    let limb = 3.0 + mirage_render::sunlight::SUN_RADIUS_DEG;
    let apparent = (0..20).fold(limb, |h, _| limb + bennett(h));
    let refraction = apparent - limb;
    assert!(
        (lift[1] * per_px - refraction).abs() < 0.03 * refraction,
        "{:.2}′ vs Bennett's {:.2}′",
        lift[1] * per_px * 60.0,
        refraction * 60.0
    );
    assert!(lift[2] > lift[1] && lift[1] > lift[0], "{lift:?}");
    assert!(
        (got - want).abs() < 0.2 * want,
        "blue − red over green: {got:.4} vs {want:.4}"
    );
}

#[test]
fn a_cube_casts_a_soft_shadow_and_hides_sky_from_the_ground_beside_it() {
    // A 4 m cube under a 30° sun toward +z on plain grey ground: its shadow falls toward
    // −z, 6.9 m long. Ground in it sees only the sky (occluded in part), ground beside it
    // the sun as well.
    let mut scene = solved("flat");
    scene.field = IndexField::new(Model::Gradient);
    scene.params = vec![1.0003, 0.0];
    let mesh = Mesh::cuboid([-2.0, 0.0, -2.0], [2.0, 4.0, 2.0], [0.5; 3]);
    let w = World::new(
        mesh,
        Some(mirage_render::world::Ground::Plain([0.3; 3])),
        Sky::new(30.0, 0.0),
    );
    let camera = Camera {
        position: [9.0, 12.0, -22.0],
        look_at: [0.0, 0.0, -4.0],
        fov_y_deg: 40.0,
        width: 160,
        height: 120,
        ..scene.camera
    };
    let frame = Renderer::of_scene(&w, &scene, camera, true)
        .with_spp(16)
        .render(Aovs::default(), &|_| {});
    let at = |p: Vector3<f64>| {
        let [x, y] = camera.project(&p).unwrap();
        let (x, y) = (x as usize, y as usize);
        // A 3×3 mean, the samples' noise averaged.
        let mut sum = 0.0;
        for dy in 0..3 {
            for dx in 0..3 {
                sum += mirage_render::spectrum::luminance(
                    frame.color[(y + dy - 1) * 160 + x + dx - 1],
                );
            }
        }
        sum / 9.0
    };
    let (shadow, open) = (
        at(Vector3::new(0.0, 0.0, -4.5)),
        at(Vector3::new(7.0, 0.0, -4.5)),
    );
    eprintln!("shadow / open ground: {:.3}", shadow / open);
    assert!(
        shadow < 0.6 * open,
        "shadow {shadow} against open ground {open}"
    );
    // Its depth is the sun's share of the light: direct over direct + sky, nearly.
    let e_sun = mirage_render::spectrum::luminance(w.light.sun_irradiance) * 0.5;
    let e_sky = mirage_render::spectrum::luminance(mirage_render::background::irradiance(
        &w.sh,
        &Vector3::y(),
    ));
    let want = e_sky / (e_sun + e_sky);
    assert!(
        shadow / open < want * 1.05,
        "{} against sky / (sun + sky) = {want}",
        shadow / open
    );
    // Near the cube's foot the sky is hidden too: darker than the shadow's far end (0.8 m
    // off the face, the 3×3 window clear of the face's own pixels).
    let foot = at(Vector3::new(0.0, 0.0, -2.8));
    let far = at(Vector3::new(0.0, 0.0, -6.0));
    assert!(foot < far, "foot {foot} far end {far}");
}

#[test]
fn the_sea_shows_no_banding_and_the_setting_sun_outshines_an_orange_to_blue_sky() {
    for name in ["sea", "fata-morgana", "hull-down", "sunset"] {
        let mut scene = solved(name);
        scene.field = scene.field.mean();
        let w = world(&scene).unwrap();
        // At the size the demos render (finer pixels resolve more waves).
        let camera = small(scene.camera, 1280, 720);
        let frame = Renderer::of_scene(&w, &scene, camera, false)
            .with_spp(4)
            .render(Aovs::default(), &|_| {});
        let b = mirage_render::picture::banding(&frame, 432..720);
        assert!(b < 0.006, "{name}: banding {:.2} %", 100.0 * b);
        if name != "sunset" {
            continue;
        }
        // The sun is the brightest thing by far: its disk over the median sky.
        let rows = mirage_render::picture::sky_rows(&w, &scene, camera);
        let median = mirage_render::picture::median(rows.sky);
        let peak = rows.sun_peak;
        assert!(
            peak > 50.0 * median,
            "sun {peak} against the sky's median {median}"
        );
        // And it shows its colour: the disc's pixels (20 times the frame's median) after
        // the view transform are orange-red, not white.
        let luminance = mirage_render::spectrum::luminance;
        let mut l: Vec<f64> = frame.color.iter().map(|c| luminance(*c)).collect();
        l.sort_by(f64::total_cmp);
        let bright = 20.0 * l[l.len() / 2];
        let disc: Vec<[f32; 3]> = (frame.color.iter())
            .filter(|c| luminance(**c) > bright)
            .map(|c| mirage_render::view::display(frame.view, *c))
            .collect();
        assert!(disc.len() > 50, "{} disc pixels", disc.len());
        let n = disc.len() as f32;
        let m: [f32; 3] = std::array::from_fn(|k| disc.iter().map(|c| c[k]).sum::<f32>() / n);
        assert!(
            m[1] / m[0] <= 0.75 && m[2] / m[0] <= 0.45,
            "the setting disc's display RGB {m:?}"
        );
        // Its wide camera shows the whole glow: blue over red rising up the sky's rows,
        // from deep orange at the horizon to blue above.
        let wide = small(scene.named_camera("wide").unwrap(), 160, 90);
        let ratios: Vec<f64> = mirage_render::picture::sky_rows(&w, &scene, wide)
            .blue_over_red
            .into_iter()
            .filter(|(y, _)| y % 9 == 0)
            .map(|(_, q)| q)
            .collect();
        assert!(
            ratios.windows(2).all(|w| w[0] > w[1]),
            "blue/red from the top row down: {ratios:?}"
        );
        assert!(
            ratios[0] > 1.0 && *ratios.last().unwrap() < 0.1,
            "{ratios:?}"
        );
    }
}

/// A scene without built-in geometry whose `[render]` ends with `render_keys`, looking down at
/// the ground with the sun behind the camera, as a small straight frame.
fn ground_frame(render_keys: &str) -> (World, Frame) {
    let text = format!(
        "[camera]\nposition = [0.0, 1.7, 0.0]\nlook_at = [0.0, 0.0, 8.0]\nfov_y_deg = 20.0\nwidth = 48\nheight = 32\n\
         [atmosphere]\nmodel = \"logistic\"\n[render]\nsun_elevation_deg = 40.0\nsun_azimuth_deg = 180.0\nexposure_ev = 14.0\n{render_keys}"
    );
    let scene = Scene::parse(&text, "ground.toml", Path::new(".")).unwrap();
    let world = world(&scene).unwrap();
    let frame = render(&world, &scene, scene.camera, true, Aovs::default());
    (world, frame)
}

fn mean_rgb(frame: &Frame) -> [f64; 3] {
    let n = frame.color.len() as f64;
    [0, 1, 2].map(|k| frame.color.iter().map(|c| c[k] as f64).sum::<f64>() / n)
}

#[test]
fn ground_materials_have_their_colour_and_a_tint_keeps_the_pattern() {
    use mirage_render::materials::Pattern;
    use mirage_render::world::Ground;
    let (w, grass) = ground_frame("ground_material = \"grass\"\n");
    assert!(matches!(
        w.ground,
        Some(Ground::Patterned(Pattern::Grass, _))
    ));
    let g = mean_rgb(&grass);
    assert!(
        g[1] > 1.3 * g[0] && g[1] > 2.0 * g[2],
        "grass is green: {g:?}"
    );
    let (_, sand) = ground_frame("ground_material = \"sand\"\n");
    let s = mean_rgb(&sand);
    assert!(s[0] > s[1] && s[1] > s[2], "sand is warm: {s:?}");
    // A tint scales the pattern to the asked mean colour: under the same light and exposure
    // the frame's colours follow the ratios of the asked albedo to the pattern's own (but
    // for the little the ground's albedo adds to the sky's light).
    let (w, tinted) = ground_frame("ground_material = \"sand\"\nground_color = [0.3, 0.3, 0.3]\n");
    let mean = w.ground.unwrap().mean_albedo();
    assert!(mean.iter().all(|&c| (c - 0.3).abs() < 1e-6), "{mean:?}");
    let t = mean_rgb(&tinted);
    let own = Pattern::Sand.mean();
    for k in 0..3 {
        let expected = s[k] * 0.3 / own[k] as f64;
        assert!(
            (t[k] / expected - 1.0).abs() < 0.05,
            "channel {k}: {} vs {expected}",
            t[k]
        );
    }
    // The pattern is kept: neighbouring pixels differ as the untinted sand's do.
    let spread = |f: &Frame| {
        let y: Vec<f32> = f.color.iter().map(|c| c[0] + c[1] + c[2]).collect();
        let m = y.iter().sum::<f32>() / y.len() as f32;
        (y.iter().map(|v| (v - m).powi(2)).sum::<f32>() / y.len() as f32).sqrt() / m
    };
    assert!(spread(&tinted) > 0.5 * spread(&sand) && spread(&sand) > 0.01);
    // Plain takes the colour as it is, and asphalt is dark.
    let (w, _) = ground_frame("ground_color = [0.1, 0.5, 0.2]\n");
    assert_eq!(w.ground, Some(Ground::Plain([0.1, 0.5, 0.2])));
    let (_, asphalt) = ground_frame("ground_material = \"asphalt\"\n");
    let a = mean_rgb(&asphalt);
    assert!(a[1] < 0.5 * s[1], "asphalt {a:?} against sand {s:?}");
    let (w, _) = ground_frame("ground_material = \"water\"\n");
    assert_eq!(w.ground, Some(Ground::Water));
}

#[test]
fn ground_material_keys_are_refused_where_they_cannot_apply() {
    let base = "[camera]\nposition = [0.0, 1.7, 0.0]\nlook_at = [0.0, 1.7, 8.0]\nfov_y_deg = 30.0\nwidth = 32\nheight = 18\n[atmosphere]\nmodel = \"logistic\"\n[render]\n";
    for (keys, field, words) in [
        (
            "builtin = \"road\"\nground_material = \"sand\"\n",
            "render.ground_material",
            "built-in",
        ),
        (
            "ground_material = \"gravel\"\n",
            "render.ground_material",
            "grass",
        ),
        (
            "ground_material = \"water\"\nground_color = [0.1, 0.1, 0.1]\n",
            "render.ground_color",
            "water",
        ),
        (
            "ground_color = [0.1, 1.5, 0.1]\n",
            "render.ground_color",
            "0..=1",
        ),
    ] {
        let e = Scene::parse(&format!("{base}{keys}"), "g.toml", Path::new("."))
            .unwrap_err()
            .to_string();
        assert!(e.contains(field) && e.contains(words), "{keys}: {e}");
    }
}

#[test]
fn a_mesh_without_materials_is_shaded_by_the_light_on_each_face() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("cube.obj"),
        "v -1 0 -1\nv 1 0 -1\nv 1 2 -1\nv -1 2 -1\nv -1 0 1\nv 1 0 1\nv 1 2 1\nv -1 2 1\n\
         f 1 2 3 4\nf 5 8 7 6\nf 1 5 6 2\nf 2 6 7 3\nf 3 7 8 4\nf 4 8 5 1\n",
    )
    .unwrap();
    // Seen from above the (−x, −z) corner, with the sun high behind the camera: three faces
    // show, lit by the sun at cosines 0.87 (top), 0.41 (−x) and 0.29 (−z).
    let text = "[camera]\nposition = [-4.0, 4.0, -4.0]\nlook_at = [0.0, 1.0, 0.0]\nfov_y_deg = 40.0\nwidth = 64\nheight = 64\n\
        [atmosphere]\nmodel = \"logistic\"\n[render]\nsun_elevation_deg = 60.0\nsun_azimuth_deg = 235.0\nexposure_ev = 14.0\n\
        [[meshes]]\npath = \"cube.obj\"\n";
    let scene = Scene::parse(text, "cube.toml", dir.path()).unwrap();
    let world = world(&scene).unwrap();
    let frame = render(&world, &scene, scene.camera, true, Aovs::default());
    let lum = |c: [f32; 3]| 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2];
    // The top face (centre top) and the two side faces (lower left and right); their
    // brightness follows their normals' cosines to the sun, the sky's light alike on all.
    let at = |i: usize, j: usize| {
        assert!(
            frame.hit_geometry[j * 64 + i],
            "pixel ({i}, {j}) shows the cube"
        );
        lum(frame.color[j * 64 + i])
    };
    let (top, left, right) = (at(32, 22), at(24, 40), at(40, 40));
    let (x_face, z_face) = (left.max(right), left.min(right));
    assert!(
        top > 1.3 * x_face && x_face > 1.1 * z_face,
        "top {top}, left {left}, right {right}"
    );
}

/// A segment whose destination's ends are swapped asks for an inverted image: over a hot
/// road the solved field images a wall 600 m out, bottom to top, upside down on the road.
/// The destinations are where a known hot-road field shows those points (so the scene is
/// solvable by construction); the report says −1, and in the render the wall's top shows
/// below its bottom (the STMap at the lower destination reads a higher point of the
/// straight view).
#[test]
fn a_segment_with_swapped_ends_is_imaged_inverted() {
    use mirage_core::path::trace;
    let road = Scene::load(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/road-inferior.toml"),
    )
    .unwrap()
    .solved()
    .unwrap();
    let problem = road.problem();
    let cam = road.camera.position();
    // Launch elevations below the horizon: where each ray is at 600 m, on its way up out of
    // the hot layer (the inverted branch: a lower ray sees a higher point).
    let seen = |e: f64| {
        let d = Vector3::new(0.0, e.to_radians().sin(), e.to_radians().cos());
        let path = trace(&problem.field, &road.params, &cam, &d, &road.settings).unwrap();
        let pts = path.points();
        let k = pts.iter().position(|p| p.z >= 600.0).unwrap();
        let (a, b) = (pts[k - 1], pts[k]);
        a.y + (b.y - a.y) * (600.0 - a.z) / (b.z - a.z)
    };
    let (upper, lower) = (-0.2f64, -0.3f64);
    let (h_upper, h_lower) = (seen(upper), seen(lower));
    assert!(
        h_lower > h_upper,
        "rays {h_lower} {h_upper}: not the inverted branch"
    );
    let at = |e: f64| {
        let d = Vector3::new(0.0, e.to_radians().sin(), e.to_radians().cos());
        cam + d * (200.0 / d.z)
    };
    let p = |v: Vector3<f64>| format!("[{:?}, {:?}, {:?}]", v.x, v.y, v.z);
    let text = road.source.split("[[pairs]]").next().unwrap().to_string()
        + &format!(
            "[[segments]]\nname = \"car side\"\nsource = [[0.0, {h_upper:?}, 600.0], [0.0, {h_lower:?}, 600.0]]\n\
             destination = [{}, {}]\nsamples = 2\n",
            p(at(upper)),
            p(at(lower))
        );
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("wall.obj"),
        "v -30 0 600\nv 30 0 600\nv 30 5 600\nv -30 5 600\nf 1 2 3 4\n",
    )
    .unwrap();
    let text = text + "[[meshes]]\npath = \"wall.obj\"\n";
    let mut scene = Scene::parse(&text, "segment.toml", dir.path()).unwrap();
    scene.params = road.params.clone();
    let solved = mirage_core::report::solve_scene(&scene, "segment", &scene.solver).unwrap();
    let seg = &solved.report.segments[0];
    assert!(solved.report.converged, "{:?}", seg);
    assert_eq!(seg.orientation, -1, "{seg:?}");
    assert!((seg.scale - 1.0).abs() < 1e-3, "{seg:?}");
    let camera = small(scene.camera, 320, 180);
    let w = world(&scene).unwrap();
    let frame = render(
        &w,
        &scene,
        camera,
        false,
        Aovs {
            depth: false,
            stmap: true,
        },
    );
    let stmap = frame.stmap.unwrap();
    let v_at = |d: Vector3<f64>| {
        let [x, y] = camera.project(&d).unwrap();
        (y, stmap[y as usize * 320 + x as usize].unwrap()[1])
    };
    let (row_bottom, v_bottom) = v_at(at(upper));
    let (row_top, v_top) = v_at(at(lower));
    assert!(row_top > row_bottom + 2.0, "rows {row_top} {row_bottom}");
    assert!(
        v_top > v_bottom,
        "the wall's top (v {v_top}) is not above its bottom (v {v_bottom})"
    );
}

#[test]
fn the_road_demos_mirage_is_a_pool_of_sky_below_the_cars() {
    // README's full size: what is ground in the straight view and sky in the curved one is
    // the mirage's pool; across the road it is at least six rows tall and at least twice as
    // bright as the asphalt in front of it.
    let scene = solved("road");
    let w = world(&scene).unwrap();
    let (width, height) = (scene.camera.width as usize, scene.camera.height as usize);
    let planes = Aovs {
        depth: true,
        stmap: false,
    };
    let straight = render(&w, &scene, scene.camera, true, planes);
    let curved = render(&w, &scene, scene.camera, false, planes);
    let (ds, dc) = (straight.depth.unwrap(), curved.depth.unwrap());
    let sky = mirage_render::render::SKY_DEPTH_M;
    let pool = |i: usize| ds[i] < sky && !straight.hit_geometry[i] && dc[i] >= sky;
    let luminance = |i: usize| mirage_render::spectrum::luminance(curved.color[i]);
    // The road's middle tenth of columns.
    let columns = (width * 9 / 20)..(width * 11 / 20);
    let mut tall = 0;
    for x in columns.clone() {
        let rows: Vec<usize> = (0..height).filter(|&y| pool(y * width + x)).collect();
        let (Some(&top), Some(&bottom)) = (rows.first(), rows.last()) else {
            continue;
        };
        let bright =
            rows.iter().map(|&y| luminance(y * width + x)).sum::<f64>() / rows.len() as f64;
        let below = (bottom + 3..bottom + 13)
            .map(|y| luminance(y.min(height - 1) * width + x))
            .sum::<f64>()
            / 10.0;
        if rows.len() >= 6 {
            tall += 1;
            assert!(
                bright >= 2.0 * below,
                "column {x}: the pool (rows {top}–{bottom}) {bright} against the asphalt {below}"
            );
        }
    }
    // Where the pool is not, the cars' inverted images are: a third of these columns.
    assert!(
        tall * 3 >= columns.len() * 2,
        "{tall} of {} columns hold a pool six rows tall",
        columns.len()
    );
}

#[test]
fn over_the_flat_earth_the_sea_reaches_the_horizon() {
    // From 2 m the plane lies 20 km off (the traced box's edge) at 0.0057° below the
    // horizon; a ray below the horizon but above that still meets the sea, curved (through
    // uniform air) or straight, and one above the horizon the sky.
    let text = "[camera]\nposition = [0.0, 2.0, 0.0]\nlook_at = [0.0, 2.0, 1000.0]\n\
                fov_y_deg = 1.0\nwidth = 64\nheight = 64\n[atmosphere]\nmodel = \"logistic\"\n\
                [atmosphere.params]\nk_s = 1e-7\n[render]\nground_material = \"water\"\n";
    let scene = Scene::parse(text, "flat-sea.toml", Path::new(".")).unwrap();
    let w = world(&scene).unwrap();
    for straight in [true, false] {
        let r = Renderer::of_scene(&w, &scene, scene.camera, straight);
        for e_deg in [-0.005f64, -0.004, -0.0025] {
            let e = e_deg.to_radians();
            let d = Vector3::new(0.0, e.sin(), e.cos());
            let Outcome::Ground { point, .. } = r.trace_direction(&d) else {
                panic!("straight {straight}: {e_deg}° shows sky");
            };
            // Straight, where the plane lies; curved, beyond the box (the path table's rows
            // lie a quarter pixel, 0.004°, apart, so its distance is the nearest row's).
            let want = 2.0 / -e.tan();
            assert!(
                if straight {
                    (point.z / want - 1.0).abs() < 0.02
                } else {
                    point.z > 19_000.0 && point.z < 1e6
                },
                "straight {straight}, {e_deg}°: {point:?} against {want} m"
            );
        }
        let up = Vector3::new(0.0, 0.0002f64.to_radians().sin(), 1.0).normalize();
        assert!(matches!(r.trace_direction(&up), Outcome::Sky { .. }));
    }
}
