//! Nothing silent, nothing wasted: mistakes caught before the work, reports that do not
//! contradict themselves, and every file announced.

use crate::common::{code, examples, mirage};
use std::io::Read;
use std::process::{Command, Stdio};

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn an_output_folder_that_is_missing_is_refused_before_the_work_and_nothing_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("nodir");
    for args in [
        vec!["render", "builtin:sea", "--width", "32", "--out"],
        vec!["solve", "--out"],
        vec!["trace", "--out"],
        vec!["export", "builtin:road", "--out"],
    ] {
        let ext = match args[0] {
            "solve" => "json",
            "trace" => "svg",
            "export" => "glb",
            _ => "png",
        };
        let out = missing.join(format!("x.{ext}"));
        let mut all = args.clone();
        all.push(out.to_str().unwrap());
        let o = mirage(&all);
        let e = stderr(&o);
        assert_eq!(code(&o), 2, "{args:?}: {e}");
        assert!(
            e.contains("field `--out`") && e.contains("does not exist"),
            "{args:?}: {e}"
        );
        // Refused before the work: no solve report, no render.
        assert!(!e.contains("met:") && !e.contains("wrote"), "{args:?}: {e}");
    }
    assert!(!missing.exists());
}

#[test]
fn paths_an_integrator_ends_short_of_the_pairs_are_refused_naming_its_key() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(examples().join("sea-lighthouse.toml")).unwrap()
        + "\n[integrator]\nmethod = \"rk4\"\nstep_m = 0.01\n";
    let scene = dir.path().join("rk4.toml");
    std::fs::write(&scene, text).unwrap();
    let o = mirage(&["solve", scene.to_str().unwrap()]);
    let e = stderr(&o);
    assert_eq!(code(&o), 2, "{e}");
    assert!(
        e.contains("rk4.toml:") && e.contains("`integrator.step_m`") && e.contains("1000 m"),
        "{e}"
    );
}

#[test]
fn a_reader_that_stops_early_ends_the_output_quietly() {
    // 48 frames' reports: more than a pipe holds, so the writer meets the closed pipe.
    let rising = examples().join("sea-rising.toml");
    let mut child = Command::new(env!("CARGO_BIN_EXE_mirage"))
        .args([
            "solve",
            rising.to_str().unwrap(),
            "--frames",
            "1-48",
            "--json",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // `| head -c 1`: one byte read, then the pipe closed.
    let mut first = [0u8; 1];
    let mut pipe = child.stdout.take().unwrap();
    pipe.read_exact(&mut first).unwrap();
    drop(pipe);
    let o = child.wait_with_output().unwrap();
    let e = stderr(&o);
    assert!(!e.contains("panicked"), "{e}");
    assert_eq!(code(&o), 0, "{e}");
}

#[test]
fn a_scene_without_pairs_has_nothing_to_meet() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("empty.toml");
    std::fs::write(
        &scene,
        "[camera]\nposition = [0.0, 2.0, 0.0]\nlook_at = [0.0, 2.0, 100.0]\n\
         fov_y_deg = 3.0\nwidth = 64\nheight = 32\n[atmosphere]\nmodel = \"logistic\"\n",
    )
    .unwrap();
    let o = mirage(&["solve", scene.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("nothing to meet: the scene has no pairs"),
        "{text}"
    );
    assert!(!text.contains("met: every pair"), "{text}");
}

#[test]
fn two_pairs_unmet_together_are_one_finding() {
    let o = mirage(&[
        "solve",
        examples().join("sea-lighthouse.toml").to_str().unwrap(),
        "--json",
    ]);
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let messages: Vec<&str> = report["messages"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|m| m.as_str())
        .collect();
    // Each finding's pairs, without its counts: no two findings name the same pairs.
    let pairs_named: Vec<&str> = messages
        .iter()
        .filter_map(|m| m.split(" after ").next())
        .collect();
    let mut unique = pairs_named.clone();
    unique.sort_unstable();
    unique.dedup();
    assert_eq!(unique.len(), pairs_named.len(), "{messages:#?}");
}

#[test]
fn every_file_a_command_writes_is_announced() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("road.exr");
    let o = mirage(&[
        "render",
        "builtin:road",
        "--width",
        "24",
        "--spp",
        "1",
        "--aov",
        "stmap,depth",
        "--out",
        out.to_str().unwrap(),
    ]);
    let e = stderr(&o);
    assert_eq!(code(&o), 0, "{e}");
    for name in ["road.exr", "road.stmap.exr", "road.depth.exr"] {
        assert!(dir.path().join(name).is_file(), "{name}");
        assert!(e.contains(name), "{name} written unannounced: {e}");
    }
    let warped = dir.path().join("warped.exr");
    let o = mirage(&[
        "warp",
        out.to_str().unwrap(),
        "--stmap",
        dir.path().join("road.stmap.exr").to_str().unwrap(),
        "--out",
        warped.to_str().unwrap(),
    ]);
    assert!(
        stderr(&o).contains("wrote") && warped.is_file(),
        "{}",
        stderr(&o)
    );
    let svg = dir.path().join("road.svg");
    let o = mirage(&["trace", "builtin:road", "--out", svg.to_str().unwrap()]);
    assert!(
        stderr(&o).contains("wrote") && svg.is_file(),
        "{}",
        stderr(&o)
    );
}

#[test]
fn trace_marks_a_segments_samples_as_it_marks_pairs() {
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("lighthouse.svg");
    let scene = examples().join("sea-lighthouse.toml");
    let o = mirage(&[
        "trace",
        scene.to_str().unwrap(),
        "--out",
        svg.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let text = std::fs::read_to_string(&svg).unwrap();
    // Two segments of five samples: ten source squares (and the legend's); the segments'
    // ends meet at the seam, so a source square for every sample, as for pairs.
    let sources = text.matches(r#"height="10" fill="none""#).count();
    assert_eq!(sources, 10 + 1, "source markers");
}

#[test]
fn a_negative_first_frame_is_a_frame_not_a_flag() {
    let rising = examples().join("sea-rising.toml");
    for frames in [["--frames", "-3-2"], ["--frames=-3-2", "--json"]] {
        let o = mirage(&["solve", rising.to_str().unwrap(), frames[0], frames[1]]);
        let out = String::from_utf8_lossy(&o.stdout);
        assert_eq!(code(&o), 0, "{frames:?}: {}", stderr(&o));
        assert!(out.contains("-3") && out.contains("frame"), "{out}");
    }
}

#[test]
fn a_limit_the_report_names_is_the_one_that_stopped_the_search() {
    // The road meets its pairs in a dozen iterations, then its closing polish uses its own
    // few: not the solve's `max_iterations` (200), which the report must not name.
    let o = mirage(&["solve", "builtin:road"]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("met: every pair"), "{text}");
    assert!(!text.contains("(`max_iterations`)"), "{text}");
    let o = mirage(&["solve", "builtin:road", "--json"]);
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(report["iterations"].as_u64().unwrap() < 200);
    assert_ne!(report["termination"], "max_iterations", "{report}");
}

#[test]
fn small_messages_name_the_key_and_the_reason() {
    let dir = tempfile::tempdir().unwrap();
    let camera = "[camera]\nposition = [0.0, 2.0, 0.0]\nlook_at = [0.0, 2.0, 100.0]\n\
                  fov_y_deg = 3.0\nheight = 32\n";
    let scene = dir.path().join("w.toml");
    std::fs::write(
        &scene,
        format!("{camera}width = 1e10\n[atmosphere]\nmodel = \"logistic\"\n"),
    )
    .unwrap();
    let e = stderr(&mirage(&["solve", scene.to_str().unwrap()]));
    assert!(
        e.contains(":6:9: `camera.width`:"),
        "the key, not the value: {e}"
    );
    // A plate whose file is empty says so.
    let empty = dir.path().join("empty.png");
    std::fs::write(&empty, b"").unwrap();
    let text = std::fs::read_to_string(examples().join("plate-road.toml"))
        .unwrap()
        .replace("plate-road.jpg", empty.to_str().unwrap());
    let plate = dir.path().join("plate.toml");
    std::fs::write(&plate, text).unwrap();
    let o = mirage(&["solve", plate.to_str().unwrap()]);
    let e = stderr(&o);
    assert_eq!(code(&o), 2, "{e}");
    assert!(
        e.contains("`plate.image`") && e.contains("empty (0 bytes)"),
        "{e}"
    );
}

#[test]
fn a_gltf_whose_buffer_is_missing_names_the_buffer() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("tri.gltf"),
        r#"{"asset": {"version": "2.0"}, "buffers": [{"uri": "tri.bin", "byteLength": 36}],
            "bufferViews": [{"buffer": 0, "byteLength": 36}],
            "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                           "min": [0, 0, 0], "max": [1, 1, 0]}],
            "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
            "nodes": [{"mesh": 0}], "scenes": [{"nodes": [0]}], "scene": 0}"#,
    )
    .unwrap();
    let scene = dir.path().join("m.toml");
    std::fs::write(
        &scene,
        "[camera]\nposition = [0.0, 2.0, -10.0]\nlook_at = [0.0, 2.0, 100.0]\n\
         fov_y_deg = 30.0\nwidth = 32\nheight = 16\n[atmosphere]\nmodel = \"logistic\"\n\
         [[meshes]]\npath = \"tri.gltf\"\n",
    )
    .unwrap();
    let out = dir.path().join("m.png");
    let o = mirage(&[
        "render",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let e = stderr(&o);
    assert_eq!(code(&o), 2, "{e}");
    assert!(e.contains("tri.bin") && e.contains("missing"), "{e}");
}

#[test]
fn half_is_the_pictures_and_every_beauty_has_alpha() {
    use exr::prelude::*;
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("road.exr");
    let o = mirage(&[
        "render",
        "builtin:road",
        "--width",
        "32",
        "--spp",
        "1",
        "--aov",
        "stmap,depth",
        "--half",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let kinds = |name: &str| {
        let image = read_all_flat_layers_from_file(dir.path().join(name)).unwrap();
        (image.layer_data[0].channel_data.list.iter())
            .map(|c| {
                let half = matches!(c.sample_data, FlatSamples::F16(_));
                (c.name.to_string(), half)
            })
            .collect::<Vec<_>>()
    };
    let beauty = kinds("road.exr");
    let names: Vec<&str> = beauty.iter().map(|c| c.0.as_str()).collect();
    assert_eq!(names, ["A", "B", "G", "R"]);
    assert!(beauty.iter().all(|c| c.1), "the picture in half");
    for plane in ["road.stmap.exr", "road.depth.exr"] {
        assert!(kinds(plane).iter().all(|c| !c.1), "{plane} stays float");
    }
}

#[test]
fn paths_cut_by_max_steps_are_named_not_blamed_on_the_field() {
    // Steps the reach check lets through (40 × 500 m), which the adaptive integrator, held
    // to a tiny error, spends in the first few hundred metres.
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(examples().join("road-inferior.toml")).unwrap()
        + "\n[integrator]\nmethod = \"dormand_prince\"\ntolerance = 1e-14\nmax_step_m = 500.0\nmax_steps = 40\n";
    let scene = dir.path().join("cut.toml");
    std::fs::write(&scene, text).unwrap();
    let s = scene.to_str().unwrap();
    let o = mirage(&["solve", s, "--time-limit-ms", "2000"]);
    let e = String::from_utf8_lossy(&o.stdout).into_owned() + &stderr(&o);
    assert_eq!(code(&o), 3, "{e}");
    // The first finding about the pairs (on a loaded machine the wall-clock safety net's
    // note, which is about the search, may come before it).
    let first = e
        .lines()
        .find(|l| l.trim_start().starts_with('!') && !l.contains("wall-clock safety net"))
        .unwrap_or("");
    assert!(
        first.contains(
            "car on the road: its light path stops after the integrator's max_steps (40)"
        ) && first.contains("short of its source 600 m out"),
        "{e}"
    );
    assert!(!e.contains("model = \"auto\"` goes on"), "{e}");
    let out = dir.path().join("cut.png");
    let o = mirage(&[
        "render",
        s,
        "--width",
        "32",
        "--height",
        "18",
        "--out",
        out.to_str().unwrap(),
    ]);
    let e = stderr(&o);
    assert!(
        code(&o) == 0
            && e.contains("warning: light paths stop after the integrator's max_steps (40)"),
        "{e}"
    );
    // The example itself: no such warning, no such finding.
    let good = examples().join("road-inferior.toml");
    let o = mirage(&[
        "render",
        good.to_str().unwrap(),
        "--width",
        "32",
        "--height",
        "18",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!stderr(&o).contains("max_steps"), "{}", stderr(&o));
}
