//! mirage's sky, shadows and sun disc beside Blender's: `tests/cycles-sky.csv` holds what
//! Cycles 5.0.1 renders under its multiple-scattering sky at its default densities (made by
//! `scripts/compare-cycles.py --sky-table`, an outside reference); here mirage renders the
//! same scenes at its default densities (Blender's) and measures them the same way: the
//! sky's luminance over the sunlit ground's and its blue/red at 2°, 10°, 30° and 60°
//! elevation toward and away from the sun, the shadowed ground over the sunlit, the disc's
//! linear blue/red and green/red.

use mirage_core::camera::Camera;
use mirage_core::scene::Scene;
use mirage_render::mesh::Mesh;
use mirage_render::render::{Aovs, Renderer};
use mirage_render::sky::Sky;
use mirage_render::world::{Ground, World};
use nalgebra::Vector3;
use std::collections::BTreeMap;

const LUMA: [f64; 3] = [0.2126, 0.7152, 0.0722];
/// The script's block beside the view toward the sun (mirage's axes), whose shadow falls
/// toward the camera.
const BLOCK: ([f64; 3], [f64; 3]) = ([4.0, 0.0, 10.0], [10.0, 5.0, 13.0]);

/// The Cycles column of the reference, by (sun elevation, view, quantity).
fn reference() -> BTreeMap<(String, String, String), f64> {
    let text = include_str!("../cycles-sky.csv");
    let mut rows = BTreeMap::new();
    for line in text.lines().filter(|l| !l.starts_with('#')).skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let cycles: f64 = f[4].parse().expect("a number");
        rows.insert((f[0].into(), f[1].into(), f[2].into()), cycles);
    }
    rows
}

/// Where the ray from `o` along `d` enters the block, if it meets it.
fn meets_block(o: &Vector3<f64>, d: &Vector3<f64>) -> Option<f64> {
    let (mut near, mut far) = (0.0f64, f64::INFINITY);
    for k in 0..3 {
        let (a, b) = ((BLOCK.0[k] - o[k]) / d[k], (BLOCK.1[k] - o[k]) / d[k]);
        near = near.max(a.min(b));
        far = far.min(a.max(b));
    }
    (near <= far).then_some(near)
}

/// mirage's straight render of the script's view from 2 m at `azimuth_deg`, `pitch_deg` up,
/// `fov_deg` tall, the sun at `sun_deg` toward +z: the camera, the sun and the pixels'
/// linear colour.
fn view(
    sun_deg: f64,
    azimuth_deg: f64,
    (pitch_deg, fov_deg): (f64, f64),
    (width, height): (u32, u32),
    block: bool,
) -> (Camera, Vector3<f64>, Vec<[f64; 3]>) {
    let (a, p) = (azimuth_deg.to_radians(), pitch_deg.to_radians());
    let text = format!(
        "[camera]\nposition = [0.0, 2.0, 0.0]\nlook_at = [{}, {}, {}]\nfov_y_deg = {fov_deg}\n\
         width = {width}\nheight = {height}\n[atmosphere]\nmodel = \"logistic\"\n",
        1000.0 * a.sin() * p.cos(),
        2.0 + 1000.0 * p.sin(),
        1000.0 * a.cos() * p.cos()
    );
    let scene = Scene::parse(&text, "sky.toml", std::path::Path::new(".")).expect("parses");
    let mesh = if block {
        let [l, h] = [BLOCK.0, BLOCK.1].map(|c| c.map(|x| x as f32));
        Mesh::cuboid(l, h, [0.8; 3])
    } else {
        Mesh::default()
    };
    let sky = Sky::new(sun_deg, 0.0);
    let world = World::new(mesh, Some(Ground::Plain([0.3; 3])), sky);
    let frame = Renderer::of_scene(&world, &scene, scene.camera, true)
        .with_spp(4)
        .render(Aovs::default(), &|_| {});
    let color = frame.color.iter().map(|c| c.map(f64::from)).collect();
    (scene.camera, sky.sun, color)
}

fn luma(c: &[f64; 3]) -> f64 {
    (0..3).map(|k| c[k] * LUMA[k]).sum()
}

fn mean(colors: &[[f64; 3]]) -> [f64; 3] {
    let n = colors.len().max(1) as f64;
    std::array::from_fn(|k| colors.iter().map(|c| c[k]).sum::<f64>() / n)
}

/// The rows of one view: (quantity, mirage's value), measured as the script measures.
fn sky_rows(sun_deg: f64, toward: bool) -> Vec<(String, f64)> {
    let (w, h) = (48, 72);
    let azimuth = if toward { 0.0 } else { 180.0 };
    let (camera, sun, color) = view(sun_deg, azimuth, (20.0, 110.0), (w, h), toward);
    let o = camera.position();
    let forward = camera.direction(w as f64 / 2.0, h as f64 / 2.0);
    let (mut lit, mut shadow, mut sky) = (vec![], vec![false; (w * h) as usize], vec![]);
    for y in 0..h {
        for x in 0..w {
            let d = camera.direction(x as f64 + 0.5, y as f64 + 0.5);
            let i = (y * w + x) as usize;
            let block = if toward { meets_block(&o, &d) } else { None };
            if d.y >= 0.0 {
                if block.is_none() {
                    sky.push((d, color[i]));
                }
                continue;
            }
            let t = -o.y / d.y;
            if block.is_some_and(|b| b < t) {
                continue;
            }
            let p = o + d * t + Vector3::y() * 1e-3;
            if toward && meets_block(&p, &sun).is_some() {
                shadow[i] = true;
            } else {
                lit.push(color[i]);
            }
        }
    }
    let ground = luma(&mean(&lit));
    let mut rows = vec![];
    for e in [2.0f64, 10.0, 30.0, 60.0] {
        let window: Vec<[f64; 3]> = (sky.iter())
            .filter(|(d, _)| {
                let across = Vector3::new(d.x, 0.0, d.z)
                    .angle(&Vector3::new(forward.x, 0.0, forward.z))
                    .to_degrees();
                (d.y.asin().to_degrees() - e).abs() < 1.5
                    && across < 10.0
                    && d.angle(&sun).to_degrees() > 3.0
            })
            .map(|(_, c)| *c)
            .collect();
        if window.is_empty() {
            continue;
        }
        let m = mean(&window);
        rows.push((format!("sky {e}°"), luma(&m) / ground));
        rows.push((format!("sky {e}° blue/red"), m[2] / m[0]));
    }
    // The shadow's inside: pixels whose eight neighbours are shadow too.
    let inside: Vec<[f64; 3]> = (1..h as usize - 1)
        .flat_map(|y| (1..w as usize - 1).map(move |x| (x, y)))
        .filter(|&(x, y)| (0..9).all(|k| shadow[(y + k / 3 - 1) * w as usize + x + k % 3 - 1]))
        .map(|(x, y)| color[y * w as usize + x])
        .collect();
    if !inside.is_empty() {
        rows.push(("shadow / lit ground".into(), luma(&mean(&inside)) / ground));
    }
    rows
}

/// The disc's linear blue/red and green/red: a 1.5° view of the sun, its pixels those
/// brighter than 20 times the frame's median.
fn disc_rows(sun_deg: f64) -> Vec<(String, f64)> {
    let (_, _, color) = view(sun_deg, 0.0, (sun_deg, 1.5), (32, 32), false);
    let mut l: Vec<f64> = color.iter().map(luma).collect();
    l.sort_by(f64::total_cmp);
    let median = l[l.len() / 2];
    let disc: Vec<[f64; 3]> = color
        .iter()
        .filter(|c| luma(c) > 20.0 * median)
        .copied()
        .collect();
    let m = mean(&disc);
    if sun_deg >= 30.0 {
        // A high sun, far past the view's white, shows white-yellow.
        let c = m.map(|x| x as f32);
        let shown = mirage_render::view::display(mirage_render::view::ViewTransform::Agx, c);
        assert!(
            shown[1] / shown[0] > 0.9 && shown[2] / shown[0] > 0.75,
            "the {sun_deg}° disc shows {shown:?}"
        );
    }
    vec![
        ("disc blue/red".into(), m[2] / m[0]),
        ("disc green/red".into(), m[1] / m[0]),
    ]
}

/// The rows that are not within 0.8–1.25 of Cycles', with the band they are held to
/// instead (docs/rendering.md says why): the aureole of a 5° sun, which mirage renders
/// 0.7–0.75 of Cycles' and bluer; the shadows of a low and a high sun, which lack the light
/// the block sends back onto them; the red disc of a low sun, whose blue is nearly zero in
/// both.
fn band(sun: &str, view: &str, quantity: &str) -> (f64, f64) {
    match (sun, view, quantity) {
        ("5.0", "toward the sun", q) if !q.contains("blue") => (0.6, 1.25),
        ("5.0", "toward the sun", "sky 2° blue/red") => (0.8, 1.5),
        (_, _, "shadow / lit ground") => (0.65, 1.25),
        ("1.0", "the disc", "disc blue/red") => (0.0, 2.0),
        ("5.0", "the disc", "disc blue/red") => (0.8, 1.7),
        _ => (0.8, 1.25),
    }
}

#[test]
fn the_sky_shadows_and_sun_stand_beside_cycles() {
    let reference = reference();
    assert!(reference.len() >= 50, "the reference has its rows");
    let mut measured = vec![];
    for sun in ["5.0", "30.0", "60.0"] {
        for (toward, view) in [(true, "toward the sun"), (false, "away from the sun")] {
            let rows = sky_rows(sun.parse().expect("a number"), toward);
            measured.extend(rows.into_iter().map(|(q, v)| (sun, view, q, v)));
        }
    }
    for sun in ["1.0", "5.0", "30.0"] {
        let rows = disc_rows(sun.parse().expect("a number"));
        measured.extend(rows.into_iter().map(|(q, v)| (sun, "the disc", q, v)));
    }
    let mut out_of_band = vec![];
    let mut compared = 0;
    for (sun, view, q, ours) in &measured {
        let Some(cycles) = reference.get(&(sun.to_string(), view.to_string(), q.clone())) else {
            continue;
        };
        compared += 1;
        let (lo, hi) = band(sun, view, q);
        let ratio = ours / cycles;
        if !(lo..=hi).contains(&ratio) || !ratio.is_finite() {
            out_of_band.push(format!(
                "sun {sun}° {view} {q}: {ours:.4} against Cycles' {cycles:.4} ({ratio:.2}, band {lo}–{hi})"
            ));
        }
    }
    assert!(
        compared >= 50,
        "{compared} rows compared of {}",
        measured.len()
    );
    assert!(out_of_band.is_empty(), "{}", out_of_band.join("\n"));
}
