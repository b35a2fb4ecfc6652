//! Plate scenes: the camera from the horizon row, pairs in plate pixels, and what is refused.
#![allow(clippy::unwrap_used)]

use crate::png_header;
use mirage_core::diagnostics::pair_reports;
use mirage_core::plate::ProxySurface;
use mirage_core::scene::Scene;
use mirage_core::solver::solve;
use std::path::Path;

const HOT_ROAD: &str = r#"
[atmosphere]
model = "logistic"

[atmosphere.params]
n_bg = 0.2
n_inv = 0.0
n_hotspot = 1.0
a_hotspot = 0.15
k_s = 5e-5
"#;

/// A 960×540 road plate seen from 1.5 m with a 4° field, the horizon at row 262.3, and
/// `rest` (cards, pairs, overrides) after its keys.
fn road_plate(dir: &Path, plate_keys: &str, rest: &str) -> Result<Scene, String> {
    png_header(&dir.join("road.png"), 960, 540);
    let text = format!(
        "[plate]\nimage = \"road.png\"\nhorizon_px = 262.3\ncamera_height_m = 1.5\n\
         fov_y_deg = 4.0\nbackdrop_m = 2000.0\n{plate_keys}\n{HOT_ROAD}\n{rest}"
    );
    Scene::parse(&text, "road-plate.toml", dir).map_err(|e| e.to_string())
}

const CARD: &str = r#"
[[plate.cards]]
name = "car"
rect_px = [468.0, 259.0, 493.0, 282.0]
"#;

#[test]
fn pixel_pairs_land_where_the_camera_geometry_puts_them_and_solve_to_a_tenth_of_a_pixel() {
    let dir = tempfile::tempdir().unwrap();
    let pairs = r#"
[[pairs]]
name = "car onto the road"
source_px = [480.5, 270.0]
destination_px = [480.5, 296.0]

[[pairs]]
name = "car roof"
source_px = [480.5, 261.5]
destination_px = [480.5, 261.5]

[[pairs]]
name = "hills"
source_px = [200.0, 160.0]
destination_px = [200.0, 160.0]
"#;
    let scene = road_plate(dir.path(), CARD, pairs).unwrap();
    let cam = scene.camera;
    assert_eq!((cam.width, cam.height), (960, 540));
    // The destination: on the road, h / tan(angle below the horizon) out along the view.
    let f = cam.focal_px();
    let below = ((296.0 - 270.0) / f).atan() - ((262.3 - 270.0) / f).atan();
    let dst = scene.pairs[0].pair.destination;
    assert!(dst[1].abs() < 1e-9, "on the ground: {dst:?}");
    let along = (dst[0] * dst[0] + dst[2] * dst[2]).sqrt();
    let slant = 1.5 / below.tan();
    let sideways = (480.5 - 480.0) / f * slant;
    assert!(
        (along - slant.hypot(sideways)).abs() < 1e-6 * slant,
        "{along} m vs {slant} m"
    );
    // The source: on the card, which stands where its bottom edge meets the road.
    let (_, on) = scene.plate_point([480.5, 270.0]).unwrap();
    assert_eq!(on, ProxySurface::Card(0));
    let card_at = 1.5 / (((282.0 - 270.0) / f).atan() - ((262.3 - 270.0) / f).atan()).tan();
    let src = scene.pairs[0].pair.source;
    assert!(
        (src[2] - card_at).abs() < 0.01 * card_at,
        "{src:?} vs {card_at}"
    );
    assert_eq!(scene.pairs[0].destination_px, Some([480.5, 296.0]));
    let (_, on) = scene.plate_point([200.0, 160.0]).unwrap();
    assert_eq!(on, ProxySurface::Backdrop);

    let solution = solve(scene.problem(), &scene.params, &scene.working()).unwrap();
    let names: Vec<_> = scene.pairs.iter().map(|p| p.name.clone()).collect();
    let reports = pair_reports(
        &scene.problem(),
        &scene.camera,
        &names,
        &solution.state.params,
        &scene.solver,
    );
    for r in &reports {
        assert!(
            r.residual_px < 0.1,
            "pair {} misses by {} px",
            r.index,
            r.residual_px
        );
    }
}

#[test]
fn a_plate_saved_keeps_its_pixel_pairs_in_pixels_and_follows_a_new_horizon() {
    let dir = tempfile::tempdir().unwrap();
    let pairs = "[[pairs]]\nsource_px = [480.5, 270.0]\ndestination_px = [480.5, 296.0]\n";
    let mut scene = road_plate(dir.path(), CARD, pairs).unwrap();
    let before = scene.pairs[0].pair.destination;
    scene.set_horizon(250.0, 3.0);
    let after = scene.pairs[0].pair.destination;
    assert!(
        after[2] > before[2],
        "a higher camera puts the same row farther out"
    );
    let saved = scene.to_toml();
    assert!(saved.contains("destination_px = [480.5, 296.0]"), "{saved}");
    let back = Scene::parse(&saved, "saved.toml", dir.path()).unwrap();
    assert_eq!(back.camera, scene.camera);
    assert_eq!(back.pairs, scene.pairs);
}

#[test]
fn a_lens_gives_the_field_of_view_and_a_sphere_dips_the_horizon() {
    let dir = tempfile::tempdir().unwrap();
    png_header(&dir.path().join("sea.png"), 800, 400);
    let text = format!(
        "[plate]\nimage = \"sea.png\"\nhorizon_px = 200.0\ncamera_height_m = 20.0\n\
         focal_mm = 200.0\n[world]\nearth = \"sphere\"\n{HOT_ROAD}"
    );
    let scene = Scene::parse(&text, "sea.toml", dir.path()).unwrap();
    let fov = 2.0 * (12.0f64 / 200.0).atan().to_degrees();
    assert!((scene.camera.fov_y_deg - fov).abs() < 1e-12);
    // The horizon row looks down by the dip, and the backdrop stands at the horizon.
    let e = scene.camera.direction(400.0, 200.0).y.asin();
    let r = 6_371_000.0;
    assert!((e + (r / (r + 20.0f64)).acos()).abs() < 1e-9);
    let plate = scene.plate.as_ref().unwrap();
    assert!((plate.backdrop_m - (2.0 * r * 20.0 + 400.0f64).sqrt()).abs() < 1.0);
}

/// A road plate's text with `overrides` in place of the plate keys they name, then `rest`.
fn plate_text(overrides: &[(&str, &str)], rest: &str) -> String {
    let plate: Vec<String> = [
        ("image", "\"road.png\""),
        ("horizon_px", "262.3"),
        ("camera_height_m", "1.5"),
        ("fov_y_deg", "4.0"),
        ("backdrop_m", "2000.0"),
    ]
    .iter()
    .map(|(k, v)| {
        let v = overrides.iter().find(|o| o.0 == *k).map_or(*v, |o| o.1);
        format!("{k} = {v}")
    })
    .collect();
    format!("[plate]\n{}\n{HOT_ROAD}\n{rest}\n", plate.join("\n"))
}

/// A bad plate: the plate keys it overrides, the text after them, the field the error
/// must name and what it must say.
type Case = (
    &'static [(&'static str, &'static str)],
    &'static str,
    &'static str,
    &'static str,
);

#[test]
fn bad_plates_are_refused_naming_file_line_and_field() {
    let dir = tempfile::tempdir().unwrap();
    png_header(&dir.path().join("road.png"), 960, 540);
    std::fs::write(dir.path().join("junk.png"), b"not an image at all").unwrap();
    let cases: [Case; 11] = [
        (
            &[("image", "\"nowhere.png\"")],
            "",
            "plate.image",
            "cannot read the image",
        ),
        (
            &[("image", "\"junk.png\"")],
            "",
            "plate.image",
            "cannot read the image",
        ),
        (
            &[("horizon_px", "600.0")],
            "",
            "plate.horizon_px",
            "outside the image's rows",
        ),
        (
            &[("horizon_px", "-1.0")],
            "",
            "plate.horizon_px",
            "outside the image's rows",
        ),
        (
            &[("camera_height_m", "0.0")],
            "",
            "plate.camera_height_m",
            "must be positive",
        ),
        (
            &[("camera_height_m", "-2.0")],
            "",
            "plate.camera_height_m",
            "must be positive",
        ),
        (
            &[],
            "[[pairs]]\nsource_px = [961.0, 300.0]\ndestination_px = [480.0, 300.0]",
            "pairs[0].source_px",
            "outside the 960×540 plate",
        ),
        (
            &[],
            "[[plate.cards]]\nrect_px = [400.0, 250.0, 420.0, 270.0]\ndistance_m = 2500.0",
            "plate.cards[0].distance_m",
            "behind the backdrop",
        ),
        (
            &[],
            "[[plate.cards]]\nrect_px = [400.0, 250.0, 1000.0, 270.0]",
            "plate.cards[0].rect_px",
            "inside the 960×540 image",
        ),
        (
            &[],
            "[camera]\nposition = [0.0, 1.5, 0.0]\nlook_at = [0.0, 1.5, 10.0]\nfov_y_deg = 4.0",
            "plate.horizon_px",
            "not both",
        ),
        (
            &[],
            "[[pairs]]\nsource_px = [10.0, 300.0]\nsource = [0.0, 1.0, 100.0]\n\
             destination = [0.0, 0.1, 100.0]",
            "pairs[0].source_px",
            "not both",
        ),
    ];
    for (overrides, rest, field, says) in cases {
        let text = plate_text(overrides, rest);
        let e = match Scene::parse(&text, "road-plate.toml", dir.path()) {
            Ok(_) => panic!("{field}: accepted"),
            Err(e) => e,
        };
        assert_eq!(e.file, "road-plate.toml");
        assert_eq!(e.field, field, "{e}");
        assert!(e.message.contains(says), "{field}: {e}");
        // The line the error names is the line of the key it blames.
        let key = field.rsplit('.').next().unwrap();
        let line = text.lines().position(|l| l.starts_with(key)).unwrap() + 1;
        assert_eq!(e.line, line, "{e}");
    }
    // A lens whose field of view is no camera's.
    let text = plate_text(&[], "").replace("fov_y_deg = 4.0", "focal_mm = 1e-9");
    let e = Scene::parse(&text, "road-plate.toml", dir.path()).unwrap_err();
    assert_eq!((e.field.as_str(), e.line), ("plate.focal_mm", 5), "{e}");
    assert!(e.message.contains("outside 10⁻⁴–170°"), "{e}");
}
