//! Cameras from other tools' tracks (`[camera] from_chan`, `from_gltf`), the lens keys, and
//! plates that are image sequences.
#![allow(clippy::unwrap_used)]

use crate::png_header;
use mirage_core::scene::{Scene, SceneError};
use std::path::Path;

const AIR: &str = "[atmosphere]\nmodel = \"logistic\"\n";

fn parse(dir: &Path, text: &str) -> Result<Scene, SceneError> {
    Scene::parse(text, "shot.toml", dir)
}

fn close(a: [f64; 3], b: [f64; 3]) -> bool {
    (0..3).all(|i| (a[i] - b[i]).abs() < 1e-9)
}

/// A Nuke track of three frames: the camera 1.5 m up looking down −z, then panned 90° left
/// (ry = 90: looking down −x), then tilted 10° up; the main camera is the first frame's,
/// every frame is a key of the camera path, and the lens keys travel with each pose.
#[test]
fn a_chan_track_gives_the_camera_of_every_frame() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("track.chan"),
        "101 0 1.5 0 0 0 0 20\n102 0 1.5 0 0 90 0 21\n103 0 1.5 0 10 0 0 22\n",
    )
    .unwrap();
    let scene = parse(
        dir.path(),
        &format!(
            "[camera]\nfrom_chan = \"track.chan\"\nwidth = 320\nheight = 180\nshift_x = 0.1\n\
             pixel_aspect = 1.5\n{AIR}"
        ),
    )
    .unwrap();
    let c = scene.camera;
    assert!(close(c.position, [0.0, 1.5, 0.0]) && c.fov_y_deg == 20.0);
    assert_eq!(
        (c.width, c.height, c.shift, c.pixel_aspect),
        (320, 180, [0.1, 0.0], 1.5)
    );
    let (f, _, u) = c.basis();
    assert!(close(f.into(), [0.0, 0.0, -1.0]) && close(u.into(), [0.0, 1.0, 0.0]));
    assert_eq!(scene.geometry.camera_path.len(), 3);
    let panned = scene.camera_at_frame(102);
    let (f, _, _) = panned.basis();
    assert!(close(f.into(), [-1.0, 0.0, 0.0]) && panned.fov_y_deg == 21.0);
    assert_eq!(panned.shift, [0.1, 0.0]);
    let tilted = scene.camera_at_frame(103);
    let (f, _, _) = tilted.basis();
    let e = 10f64.to_radians();
    assert!(close(f.into(), [0.0, e.sin(), -e.cos()]), "{f:?}");
}

#[test]
fn track_keys_that_conflict_or_are_missing_are_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("t.chan"), "1 0 1.5 0 0 0 0 20\n").unwrap();
    std::fs::write(dir.path().join("nofov.chan"), "1 0 1.5 0 0 0 0\n").unwrap();
    std::fs::write(
        dir.path().join("bad.chan"),
        "1 0 1.5 0 0 0 0 20\n2 0 x 0 0 0 0 20\n",
    )
    .unwrap();
    let base = "width = 64\nheight = 32\n";
    let cases = [
        (
            "from_chan = \"t.chan\"\nposition = [0.0, 1.0, 0.0]",
            "camera.position",
            "gives the pose",
        ),
        (
            "from_chan = \"t.chan\"\nfov_y_deg = 3.0",
            "camera.fov_y_deg",
            "gives the field of view",
        ),
        (
            "from_chan = \"nofov.chan\"",
            "camera.fov_y_deg",
            "no vertical_fov column",
        ),
        (
            "from_chan = \"t.chan\"\nchan_rotation_order = \"ABC\"",
            "camera.chan_rotation_order",
            "not one of",
        ),
        (
            "from_chan = \"t.chan\"\ngltf_camera = \"cam\"",
            "camera.gltf_camera",
            "only with camera.from_gltf",
        ),
        (
            "from_chan = \"missing.chan\"",
            "camera.from_chan",
            "cannot read",
        ),
        ("from_gltf = \"t.chan\"", "camera.gltf_camera", "missing"),
        (
            "position = [0.0, 1.0, 0.0]\nfov_y_deg = 3.0",
            "camera.look_at",
            "missing",
        ),
        (
            "from_chan = \"t.chan\"\nshift_y = 3.0",
            "camera.shift_y",
            "outside",
        ),
        (
            "from_chan = \"t.chan\"\npixel_aspect = 0.0",
            "camera.pixel_aspect",
            "outside",
        ),
    ];
    for (keys, field, says) in cases {
        let e = parse(dir.path(), &format!("[camera]\n{keys}\n{base}{AIR}")).unwrap_err();
        assert_eq!(e.field, field, "{keys}: {e}");
        assert!(e.message.contains(says), "{keys}: {e}");
        assert_eq!(e.file, "shot.toml");
        assert!(e.line >= 1, "{e}");
    }
    // An error inside the track names the track's own file and line.
    let e = parse(
        dir.path(),
        &format!("[camera]\nfrom_chan = \"bad.chan\"\n{base}{AIR}"),
    )
    .unwrap_err();
    assert!(
        e.file.ends_with("bad.chan") && e.line == 2 && e.field == "camera.from_chan",
        "{e}"
    );
    // A camera path beside a track is refused.
    let e = parse(
        dir.path(),
        &format!(
            "[camera]\nfrom_chan = \"t.chan\"\n{base}{AIR}[[camera_path]]\nframe = 1\n\
             position = [0.0, 1.0, 0.0]\nlook_at = [0.0, 1.0, 5.0]\n"
        ),
    )
    .unwrap_err();
    assert_eq!(e.field, "camera_path[0].frame", "{e}");
}

/// A still glTF camera node 2 m up, turned 90° about `y` (looking down −x), its field of
/// view the file's `yfov`.
#[test]
fn a_gltf_camera_node_gives_the_camera() {
    let dir = tempfile::tempdir().unwrap();
    let s = std::f64::consts::FRAC_1_SQRT_2;
    std::fs::write(
        dir.path().join("shot.gltf"),
        format!(
            r#"{{"asset": {{"version": "2.0"}}, "scene": 0, "scenes": [{{"nodes": [0]}}],
            "nodes": [{{"name": "Camera", "camera": 0, "translation": [3, 2, 1],
                        "rotation": [0, {s}, 0, {s}]}}],
            "cameras": [{{"type": "perspective", "perspective": {{"yfov": 0.1, "znear": 0.1}}}}]}}"#
        ),
    )
    .unwrap();
    let scene = parse(
        dir.path(),
        &format!(
            "[camera]\nfrom_gltf = \"shot.gltf\"\ngltf_camera = \"Camera\"\nwidth = 64\nheight = 32\n{AIR}"
        ),
    )
    .unwrap();
    let c = scene.camera;
    assert!(close(c.position, [3.0, 2.0, 1.0]));
    assert!((c.fov_y_deg - 0.1f64.to_degrees()).abs() < 1e-5);
    let (f, _, _) = c.basis();
    assert!(close(f.into(), [-1.0, 0.0, 0.0]), "{f:?}");
    let e = parse(
        dir.path(),
        &format!("[camera]\nfrom_gltf = \"shot.gltf\"\ngltf_camera = \"Cam\"\nwidth = 64\nheight = 32\n{AIR}"),
    )
    .unwrap_err();
    assert!(
        e.field == "camera.from_gltf" && e.message.contains("`Camera`"),
        "{e}"
    );
}

/// `plate.####.png` is the sequence's frames; solve and edit see `[plate] frame`, by default
/// the first on disk, and with a track the camera of that frame.
#[test]
fn a_plate_sequence_shows_its_frame_and_the_tracks_camera_there() {
    let dir = tempfile::tempdir().unwrap();
    for f in [12, 13, 14] {
        png_header(&dir.path().join(format!("plate.{f:04}.png")), 64, 32);
    }
    let chan: String = (10..=16)
        .map(|f| format!("{f} 0 1.5 {} 0 0 0 3\n", -f))
        .collect();
    std::fs::write(dir.path().join("t.chan"), chan).unwrap();
    let text = |frame: &str| {
        format!(
            "[plate]\nimage = \"plate.####.png\"\n{frame}\n[camera]\nfrom_chan = \"t.chan\"\n{AIR}"
        )
    };
    let scene = parse(dir.path(), &text("")).unwrap();
    let plate = scene.plate.as_ref().unwrap();
    assert_eq!(plate.frame, 12);
    assert!(plate.image.ends_with("plate.0012.png"));
    assert!(plate.image_at(14).ends_with("plate.0014.png"));
    assert_eq!((scene.camera.width, scene.camera.height), (64, 32));
    assert!(close(scene.camera.position, [0.0, 1.5, -12.0]));
    let scene = parse(dir.path(), &text("frame = 14")).unwrap();
    assert!(close(scene.camera.position, [0.0, 1.5, -14.0]));
    let e = parse(dir.path(), &text("frame = 15")).unwrap_err();
    assert!(
        e.field == "plate.image" && e.message.contains("plate.0015.png"),
        "{e}"
    );
    let e = parse(dir.path(), &text("frame = 9")).unwrap_err();
    assert!(e.field == "plate.image", "{e}");
    let e = parse(dir.path(), &text("").replace("plate.####", "none.####")).unwrap_err();
    assert!(
        e.field == "plate.image" && e.message.contains("no frames"),
        "{e}"
    );
}
