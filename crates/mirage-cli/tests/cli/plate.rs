//! End-to-end runs of plate scenes: a photograph warped by a solved mirage.

use crate::common::{code, examples, mirage};
use std::path::{Path, PathBuf};

/// The example plate scene and its photograph copied into `dir`, the scene's text changed
/// by `edit`.
fn plate_in(dir: &Path, edit: impl Fn(String) -> String) -> PathBuf {
    std::fs::copy(
        examples().join("plate-road.jpg"),
        dir.join("plate-road.jpg"),
    )
    .unwrap();
    let text = std::fs::read_to_string(examples().join("plate-road.toml")).unwrap();
    let scene = dir.join("plate.toml");
    std::fs::write(&scene, edit(text)).unwrap();
    scene
}

fn read_png(path: &Path) -> image::RgbImage {
    image::open(path).unwrap().to_rgb8()
}

#[test]
fn the_example_plate_is_solved_and_warped_with_its_stmap_and_a_shimmering_sequence() {
    let dir = tempfile::tempdir().unwrap();
    let scene = examples().join("plate-road.toml");
    let scene = scene.to_str().unwrap();
    let o = mirage(&["solve", scene, "--json"]);
    assert_eq!(code(&o), 0, "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for p in v["pairs"].as_array().unwrap() {
        assert!(p["residual_px"].as_f64().unwrap() < 0.1, "{p}");
    }
    let warped = dir.path().join("warped.exr");
    let o = mirage(&[
        "render",
        scene,
        "--solve",
        "--out",
        warped.to_str().unwrap(),
        "--aov",
        "stmap",
        "--width",
        "480",
        "--height",
        "270",
    ]);
    assert_eq!(code(&o), 0, "{}", String::from_utf8_lossy(&o.stderr));
    assert!(warped.exists() && dir.path().join("warped.stmap.exr").exists());

    // Straight, the plate comes back as it was; curved, the red car is mirrored onto the
    // road below itself.
    let straight = dir.path().join("straight.png");
    let curved = dir.path().join("curved.png");
    for (out, extra) in [(&straight, Some("--straight")), (&curved, None)] {
        let mut args = vec!["render", scene, "--solve", "--out", out.to_str().unwrap()];
        args.extend(extra);
        let o = mirage(&args);
        assert_eq!(code(&o), 0, "{}", String::from_utf8_lossy(&o.stderr));
    }
    let plate = image::open(examples().join("plate-road.jpg"))
        .unwrap()
        .to_rgb8();
    let (s, c) = (read_png(&straight), read_png(&curved));
    let worst = s
        .pixels()
        .zip(plate.pixels())
        .map(|(a, b)| (0..3).map(|k| a[k].abs_diff(b[k])).max().unwrap())
        .max()
        .unwrap();
    assert!(worst <= 1, "the straight plate differs by {worst} levels");
    let red = |p: &image::Rgb<u8>| p[0] > 120 && p[1] < 60 && p[2] < 60;
    let column = |img: &image::RgbImage, y0: u32, y1: u32| {
        (y0..y1).filter(|&y| red(img.get_pixel(480, y))).count()
    };
    assert_eq!(column(&s, 284, 300), 0, "no red on the road in the plate");
    assert!(
        column(&c, 284, 300) >= 3,
        "the car's mirror image on the road"
    );

    let frames = dir.path().join("shimmer.####.png");
    let o = mirage(&[
        "render",
        scene,
        "--solve",
        "--frames",
        "1-2",
        "--out",
        frames.to_str().unwrap(),
        "--aov",
        "stmap",
        "--width",
        "320",
        "--height",
        "180",
    ]);
    assert_eq!(code(&o), 0, "{}", String::from_utf8_lossy(&o.stderr));
    let a = read_png(&dir.path().join("shimmer.0001.png"));
    let b = read_png(&dir.path().join("shimmer.0002.png"));
    assert!(a != b, "the shimmer moves the warped plate");
    assert!(dir.path().join("shimmer.0002.stmap.exr").exists());
}

/// A bad input: its name, the edit of the example that makes it, extra arguments and what
/// the error must say.
type Case = (
    &'static str,
    fn(String) -> String,
    &'static [&'static str],
    &'static str,
);

/// A plate sequence: each frame of `render --frames` is that frame's own photograph (here
/// the example and its negative), unbent with `--straight` exactly as it went in; a range
/// with a frame missing on disk exits 2 naming it before anything is written.
#[test]
fn a_plate_sequence_renders_each_frame_from_its_own_image() {
    let dir = tempfile::tempdir().unwrap();
    let mut photo = image::open(examples().join("plate-road.jpg"))
        .unwrap()
        .to_rgb8();
    photo.save(dir.path().join("road.0001.png")).unwrap();
    image::imageops::colorops::invert(&mut photo);
    photo.save(dir.path().join("road.0002.png")).unwrap();
    let scene = plate_in(dir.path(), |t| {
        t.replace("\"plate-road.jpg\"", "\"road.####.png\"")
    });
    let out = dir.path().join("out.####.png");
    let run = |frames: &str| {
        mirage(&[
            "render",
            scene.to_str().unwrap(),
            "--straight",
            "--frames",
            frames,
            "--out",
            out.to_str().unwrap(),
        ])
    };
    let o = run("1-2");
    assert_eq!(code(&o), 0, "{}", String::from_utf8_lossy(&o.stderr));
    for f in [1, 2] {
        let a = read_png(&dir.path().join(format!("road.{f:04}.png")));
        let b = read_png(&dir.path().join(format!("out.{f:04}.png")));
        let mad: f64 = a
            .pixels()
            .zip(b.pixels())
            .map(|(p, q)| {
                (0..3)
                    .map(|k| (p[k] as f64 - q[k] as f64).abs())
                    .sum::<f64>()
            })
            .sum::<f64>()
            / (3.0 * a.len() as f64 / 3.0);
        assert!(mad < 1.0, "frame {f}: mean difference {mad} levels");
    }
    std::fs::remove_file(dir.path().join("out.0001.png")).unwrap();
    let o = run("1-3");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(code(&o), 2, "{err}");
    assert!(
        err.contains("`plate.image`") && err.contains("road.0003.png"),
        "{err}"
    );
    assert!(!dir.path().join("out.0001.png").exists());
}

#[test]
fn bad_plate_inputs_exit_2_naming_the_file_and_field_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    // A PNG whose header is whole but whose data is cut off: the size reads, the pixels
    // do not.
    let whole = dir.path().join("whole.png");
    image::open(examples().join("plate-road.jpg"))
        .unwrap()
        .save(&whole)
        .unwrap();
    let png = std::fs::read(&whole).unwrap();
    std::fs::write(dir.path().join("cut.png"), &png[..png.len() / 3]).unwrap();
    let cases: [Case; 5] = [
        (
            "missing",
            |t| t.replace("\"plate-road.jpg\"", "\"nowhere.jpg\""),
            &[],
            "`plate.image`: cannot read the image",
        ),
        (
            "cut",
            |t| t.replace("\"plate-road.jpg\"", "\"cut.png\""),
            &[],
            "cut.png",
        ),
        (
            "horizon",
            |t| t.replace("horizon_px = 262.3", "horizon_px = 900.0"),
            &[],
            ":12:14: `plate.horizon_px`",
        ),
        (
            "height",
            |t| t.replace("camera_height_m = 1.5", "camera_height_m = 0.0"),
            &[],
            ":13:19: `plate.camera_height_m`",
        ),
        ("gpu", |t| t, &["--gpu"], "`--gpu`"),
    ];
    for (name, edit, extra, needle) in cases {
        let scene = plate_in(dir.path(), edit);
        let out = dir.path().join(format!("out-{name}.png"));
        let mut args = vec![
            "render",
            scene.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend(extra);
        let o = mirage(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(code(&o), 2, "{name}: {err}");
        assert!(err.contains(needle), "{name}: `{needle}` not in {err}");
        assert!(!out.exists(), "{name} left an output");
    }
}
