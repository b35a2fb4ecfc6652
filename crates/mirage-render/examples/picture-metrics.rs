//! How the built-in demos' pictures hold up, at 1280×720 (or `--width W --height H`): the
//! water's banding below the horizon (the bottom 40 % of the frame), the sun's peak over the
//! sky's median luminance and the sky's blue/red ratio by height in the straight sunset,
//! the ground in a 4 m cube's shadow against the open ground beside it, and the curved
//! 4-spp frame time beside the straight one, and the time to build each demo's world (its
//! sky's tables among it).
//!
//! Run: `cargo run --release -p mirage-render --example picture-metrics [-- --demo NAME]`.

use mirage_render::picture::{anisotropy, banding, median, sky_rows};
use mirage_render::render::{Aovs, Renderer};
use mirage_render::scene_world::world;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let arg = |name: &str, default: u32| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .and_then(|v| v.parse().ok())
            .unwrap_or(default)
    };
    let (width, height) = (arg("--width", 1280), arg("--height", 720));
    println!("{width}×{height}, 4 spp");
    println!(
        "{:<14} {:>26} {:>9} {:>10} {:>10} {:>7} {:>8}",
        "demo", "banding", "vert/hor", "curved s", "straight s", "ratio", "world s"
    );
    let only = args
        .iter()
        .position(|a| a == "--demo")
        .and_then(|i| args.get(i + 1));
    for name in mirage_render::demo::names().filter(|n| only.is_none_or(|o| o == n)) {
        let mut scene = mirage_render::demo::scene(name)
            .expect("a demo")
            .solved()
            .expect("demos solve");
        scene.field = scene.field.mean();
        let built = Instant::now();
        let w = world(&scene).expect("demo geometry builds");
        let build_s = built.elapsed().as_secs_f64();
        let camera = mirage_core::camera::Camera {
            width,
            height,
            ..scene.camera
        };
        let time = |straight| {
            let t = Instant::now();
            let f = Renderer::of_scene(&w, &scene, camera, straight)
                .with_spp(4)
                .render(Aovs::default(), &|_| {});
            (f, t.elapsed().as_secs_f64())
        };
        let (curved, tc) = time(false);
        let (straight, ts) = time(true);
        let h = height as usize;
        let water = matches!(w.ground, Some(mirage_render::world::Ground::Water));
        let rows = h * 6 / 10..h;
        let (b, a) = if water {
            (
                format!(
                    "{:.2} % ({:.2} % straight)",
                    100.0 * banding(&curved, rows.clone()),
                    100.0 * banding(&straight, rows.clone())
                ),
                format!("{:.2}", anisotropy(&curved, rows)),
            )
        } else {
            ("-".into(), "-".into())
        };
        println!(
            "{name:<14} {b:>26} {a:>9} {tc:>10.2} {ts:>10.2} {:>7.2} {build_s:>8.2}",
            tc / ts
        );
        if name == "sunset" {
            // The straight sunset: the sun's peak over the sky's median, and blue/red by
            // height over the sky's rows, through the demo's camera and its wide one.
            for (label, view) in [
                ("sunset", camera),
                (
                    "sunset --camera wide",
                    mirage_core::camera::Camera {
                        width,
                        height,
                        ..scene
                            .named_camera("wide")
                            .expect("the sunset's wide camera")
                    },
                ),
            ] {
                let rows = sky_rows(&w, &scene, view);
                println!(
                    "  {label}: sun peak / median sky = {:.0}; blue/red from the top row down: {}",
                    rows.sun_peak / median(rows.sky),
                    rows.blue_over_red
                        .iter()
                        .step_by((rows.blue_over_red.len() / 6).max(1))
                        .map(|(y, q)| format!("row {y}: {q:.3}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                );
            }
        }
    }
}
