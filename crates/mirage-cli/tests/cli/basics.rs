//! End-to-end runs of the `mirage` binary.

use crate::common::{code, examples, mirage};
use serde_json::Value;
use std::path::Path;
use std::process::{Command, Output};

fn json(o: &Output) -> Value {
    serde_json::from_slice(&o.stdout).unwrap_or_else(|e| {
        panic!(
            "stdout is not JSON ({e}): {}",
            String::from_utf8_lossy(&o.stdout)
        )
    })
}

fn residuals(v: &Value) -> Vec<f64> {
    v["pairs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["residual_m"].as_f64().unwrap())
        .collect()
}

/// `mirage render SCENE --out OUT` with `extra` arguments.
fn render_to(scene: &str, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["render", scene, "--out", out.to_str().unwrap()];
    args.extend(extra);
    mirage(&args)
}

fn example(name: &str) -> String {
    examples().join(name).display().to_string()
}

const SOLVABLE: [&str; 8] = [
    "sea-looming.toml",
    "sea-superior.toml",
    "sea-fata-morgana.toml",
    "road-inferior.toml",
    "road-inferior-tight.toml",
    "road-apm.toml",
    "layered-berger.toml",
    "plume-profile.toml",
];

#[test]
fn default_scene_solves_with_the_documented_json_fields() {
    let o = mirage(&["solve", "--json"]);
    assert_eq!(code(&o), 0, "{}", String::from_utf8_lossy(&o.stderr));
    let v = json(&o);
    for key in [
        "params",
        "cost_m",
        "pairs",
        "evaluations",
        "starts",
        "solve_ms",
        "converged",
        "termination",
        "unreachable",
        "conflicts",
        "unresolved",
    ] {
        assert!(v.get(key).is_some(), "missing `{key}`");
    }
    assert_eq!(v["converged"], Value::Bool(true));
    let params = v["params"].as_object().unwrap();
    assert_eq!(params.len(), 8);
    assert!(params["k_s"].as_f64().unwrap() > 0.0);
    for p in v["pairs"].as_array().unwrap() {
        assert!(p["residual_m"].as_f64().unwrap() < 1e-3);
        assert!(p["residual_px"].as_f64().is_some());
    }
}

#[test]
fn every_solvable_example_is_met_to_a_millimetre_by_both_solvers() {
    for name in SOLVABLE {
        let o = mirage(&["solve", &example(name), "--json"]);
        assert_eq!(
            code(&o),
            0,
            "{name}: {}",
            String::from_utf8_lossy(&o.stdout)
        );
        let r = residuals(&json(&o));
        assert!(r.iter().all(|&d| d < 1e-3), "{name}: {r:?}");
    }
    let o = mirage(&[
        "solve",
        &example("sea-superior.toml"),
        "--json",
        "--solver",
        "bobyqa",
    ]);
    assert_eq!(code(&o), 0);
    assert!(residuals(&json(&o)).iter().all(|&d| d < 1e-3));
}

#[test]
fn the_unsolvable_example_exits_3_and_names_the_conflict() {
    let o = mirage(&["solve", &example("unsolvable.toml"), "--json"]);
    assert_eq!(code(&o), 3);
    let v = json(&o);
    assert_eq!(v["converged"], Value::Bool(false));
    let conflicts = v["conflicts"].as_array().unwrap();
    assert!(
        conflicts.contains(&serde_json::json!([0, 1])),
        "{conflicts:?}"
    );
    let o = mirage(&["solve", &example("unsolvable.toml")]);
    assert_eq!(code(&o), 3);
    assert!(String::from_utf8_lossy(&o.stdout).contains("cannot be met together"));
}

#[test]
fn a_saved_solution_warm_starts_and_feeds_trace() {
    let dir = tempfile::tempdir().unwrap();
    let sol = dir.path().join("sol.json");
    let o = mirage(&[
        "solve",
        &example("road-inferior.toml"),
        "--out",
        sol.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 0);
    let o = mirage(&[
        "solve",
        &example("road-inferior.toml"),
        "--params",
        sol.to_str().unwrap(),
        "--json",
    ]);
    let v = json(&o);
    assert_eq!(
        v["iterations"],
        Value::from(0),
        "a solved start needs no iteration"
    );
    let o = mirage(&[
        "trace",
        &example("road-inferior.toml"),
        "--params",
        sol.to_str().unwrap(),
        "--json",
        "--rays",
        "0",
    ]);
    assert_eq!(code(&o), 0);
    let t = json(&o);
    let paths = t["paths"].as_array().unwrap();
    assert_eq!(paths.len(), 6, "a light path and a line of sight per pair");
    // Independent check of the light path: its polyline passes the car's source closely.
    let light0 = paths
        .iter()
        .find(|p| p["kind"] == "light" && p["pair"] == 0)
        .unwrap();
    let pts: Vec<[f64; 3]> = serde_json::from_value(light0["points"].clone()).unwrap();
    let src = [0.0, 1.1, 600.0];
    let best = pts
        .windows(2)
        .map(|w| {
            let ab: Vec<f64> = (0..3).map(|i| w[1][i] - w[0][i]).collect();
            let ap: Vec<f64> = (0..3).map(|i| src[i] - w[0][i]).collect();
            let t = (ap.iter().zip(&ab).map(|(a, b)| a * b).sum::<f64>()
                / ab.iter().map(|a| a * a).sum::<f64>())
            .clamp(0.0, 1.0);
            (0..3)
                .map(|i| (w[0][i] + t * ab[i] - src[i]).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .fold(f64::INFINITY, f64::min);
    assert!(best < 0.01, "{best}");
}

#[test]
fn trace_writes_svg_png_and_json() {
    let dir = tempfile::tempdir().unwrap();
    for ext in ["svg", "png", "json"] {
        let out = dir.path().join(format!("t.{ext}"));
        let o = mirage(&["trace", "--solve", "--out", out.to_str().unwrap()]);
        assert_eq!(code(&o), 0, "{}", String::from_utf8_lossy(&o.stderr));
        let bytes = std::fs::read(&out).unwrap();
        match ext {
            "svg" => {
                let s = String::from_utf8(bytes).unwrap();
                for colour in ["#f5c400", "#6ec6f0", "#1f4fff", "#ff8c1a"] {
                    assert!(s.contains(colour), "legend colour {colour} missing");
                }
            }
            "png" => {
                assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
                let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
                assert_eq!(w, 1100);
            }
            _ => {
                let v: Value = serde_json::from_slice(&bytes).unwrap();
                assert!(v["profile"].as_array().unwrap().len() > 100);
            }
        }
    }
}

/// Writes `text` as a scene and runs `solve` on it.
fn solve_text(dir: &Path, name: &str, text: &str) -> Output {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    mirage(&["solve", p.to_str().unwrap()])
}

const GOOD: &str = r#"[camera]
position = [0.0, 1.7, 0.0]
look_at = [0.0, 1.7, 1000.0]
fov_y_deg = 30.0
width = 1280
height = 720
[atmosphere]
model = "logistic"
[atmosphere.params]
k_s = 0.0003
[[pairs]]
source = [0.0, 3.0, 600.0]
destination = [0.0, 1.2, 600.0]
"#;

#[test]
fn a_minimal_scene_with_one_pair_is_met() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("ok.toml");
    std::fs::write(&p, GOOD).unwrap();
    let o = mirage(&["solve", p.to_str().unwrap(), "--json"]);
    assert_eq!(code(&o), 0, "{}", String::from_utf8_lossy(&o.stderr));
    assert!(o.stderr.is_empty());
    let v = json(&o);
    assert_eq!(v["converged"], Value::Bool(true));
    assert!(residuals(&v).iter().all(|&d| d < 1e-3), "{v}");
}

#[test]
fn bad_scenes_exit_2_naming_file_line_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let cases: Vec<(&str, String, &str, &str)> = vec![
        (
            "time-limit",
            format!("{GOOD}[solver]\ntime_limit_ms = -5.0\n"),
            ":15:",
            "solver.time_limit_ms",
        ),
        (
            "bump-amplitude",
            format!(
                "{GOOD}[[atmosphere.bumps]]\ncenter = [0.0, 30.0, 500.0]\nradius_m = 20.0\namplitude = 1e308\n"
            ),
            ":17:",
            "atmosphere.bumps[0].amplitude",
        ),
        (
            "tolerance",
            format!("{GOOD}[integrator]\ntolerance = 1e-300\n"),
            ":15:",
            "integrator.tolerance",
        ),
        (
            "fixed-param-out-of-bounds",
            format!("{GOOD}[solver]\nfree = [\"k_s\"]\n")
                .replace("k_s = 0.0003", "k_s = 0.0003\na_bg = 1e9"),
            ":11:",
            "atmosphere.params.a_bg",
        ),
        (
            "wavelength",
            GOOD.replace(
                "model = \"logistic\"",
                "model = \"standard\"\nwavelength_nm = 2500.0",
            )
            .replace("k_s = 0.0003", "rh = 0.5"),
            ":9:",
            "atmosphere.wavelength_nm",
        ),
        (
            "humidity",
            GOOD.replace("model = \"logistic\"", "model = \"standard\"")
                .replace("k_s = 0.0003", "rh = 1.5"),
            ":10:",
            "atmosphere.params.rh",
        ),
        (
            "index-formula",
            GOOD.replace(
                "model = \"logistic\"",
                "model = \"standard\"\nindex = \"lorentz\"",
            )
            .replace("k_s = 0.0003", "rh = 0.5"),
            ":9:",
            "atmosphere.index",
        ),
        (
            "index-on-logistic",
            GOOD.replace(
                "model = \"logistic\"",
                "model = \"logistic\"\nco2_ppm = 400.0",
            ),
            ":9:",
            "atmosphere.co2_ppm",
        ),
        (
            "water-wind",
            format!("{GOOD}[render]\nwater_wind_m_s = 90.0\n"),
            ":15:",
            "render.water_wind_m_s",
        ),
        (
            "moon-elevation",
            format!("{GOOD}[render]\nmoon_elevation_deg = 95.0\n"),
            ":15:",
            "render.moon_elevation_deg",
        ),
        (
            "earth-radius-zero",
            format!("{GOOD}[world]\nearth = \"sphere\"\nearth_radius_m = 0.0\n"),
            ":16:",
            "world.earth_radius_m",
        ),
        (
            "earth-radius-absurd",
            format!("{GOOD}[world]\nearth = \"sphere\"\nearth_radius_m = 1e12\n"),
            ":16:",
            "world.earth_radius_m",
        ),
        (
            "earth-shape",
            format!("{GOOD}[world]\nearth = \"torus\"\n"),
            ":15:",
            "world.earth",
        ),
        (
            "radius-on-flat",
            format!("{GOOD}[world]\nearth_radius_m = 6371000.0\n"),
            ":15:",
            "world.earth_radius_m",
        ),
        (
            "camera-under-the-sphere",
            format!("{GOOD}[world]\nearth = \"sphere\"\n")
                .replace("position = [0.0, 1.7, 0.0]", "position = [0.0, -0.5, 0.0]"),
            ":2:",
            "camera.position",
        ),
        (
            "sun-elevation",
            format!("[render]\nsun_elevation_deg = 100.0\n{GOOD}"),
            ":2:",
            "render.sun_elevation_deg",
        ),
        (
            "starts",
            format!("{GOOD}[solver]\nstarts = 0\n"),
            ":15:",
            "solver.starts",
        ),
        (
            "malformed",
            GOOD.replace("fov_y_deg = 30.0", "fov_y_deg = = 30"),
            ":4:",
            "fov_y_deg",
        ),
        (
            "unknown-key",
            GOOD.replace("width = 1280", "width = 1280\nzoom = 2"),
            ":6:",
            "zoom",
        ),
        (
            "nan",
            GOOD.replace("k_s = 0.0003", "k_s = nan"),
            ":10:",
            "atmosphere.params.k_s",
        ),
        (
            "inf",
            GOOD.replace("[0.0, 3.0, 600.0]", "[0.0, inf, 600.0]"),
            ":12:",
            "pairs[0].source",
        ),
        (
            "behind",
            GOOD.replace(
                "destination = [0.0, 1.2, 600.0]",
                "destination = [0.0, 1.2, -600.0]",
            ),
            ":13:",
            "pairs[0].destination",
        ),
        (
            "look-at",
            GOOD.replace("look_at = [0.0, 1.7, 1000.0]", "look_at = [0.0, 1.7, 0.0]"),
            ":3:",
            "camera.look_at",
        ),
        (
            "fov-high",
            GOOD.replace("fov_y_deg = 30.0", "fov_y_deg = 180.0"),
            ":4:",
            "camera.fov_y_deg",
        ),
        (
            "fov-zero",
            GOOD.replace("fov_y_deg = 30.0", "fov_y_deg = 0"),
            ":4:",
            "camera.fov_y_deg",
        ),
        (
            "bounds",
            format!(
                "{GOOD}[world]\nbounds_min = [0.0, 0.0, 0.0]\nbounds_max = [10.0, -5.0, 10.0]\n"
            ),
            ":16:",
            "world.bounds_max",
        ),
        (
            "model",
            GOOD.replace("\"logistic\"", "\"magic\""),
            ":8:",
            "atmosphere.model",
        ),
        (
            "param",
            GOOD.replace("k_s = 0.0003", "k_z = 0.0003"),
            ":10:",
            "atmosphere.params.k_z",
        ),
        (
            "width",
            GOOD.replace("width = 1280", "width = 0"),
            ":5:",
            "camera.width",
        ),
    ];
    for (name, text, line, field) in cases {
        let o = solve_text(dir.path(), &format!("{name}.toml"), &text);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(code(&o), 2, "{name}: {err}");
        assert!(
            err.contains(&format!("{name}.toml{line}")),
            "{name}: no file:line in {err}"
        );
        assert!(
            err.contains(field),
            "{name}: field `{field}` not named in {err}"
        );
        assert!(!err.contains("panicked"), "{name}: {err}");
    }
}

#[test]
fn bad_profiles_exit_2_naming_the_csv_line() {
    let dir = tempfile::tempdir().unwrap();
    let scene = GOOD
        .replace(
            "model = \"logistic\"",
            "model = \"profile\"\nprofile = \"p.csv\"",
        )
        .replace("[atmosphere.params]\nk_s = 0.0003\n", "");
    let o = solve_text(dir.path(), "missing.toml", &scene);
    assert_eq!(code(&o), 2);
    assert!(String::from_utf8_lossy(&o.stderr).contains("p.csv"));
    std::fs::write(
        dir.path().join("p.csv"),
        "height_m,n\n0,1.0003\n10,1.0002\n5,1.0001\n",
    )
    .unwrap();
    let o = solve_text(dir.path(), "nonmono.toml", &scene);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(code(&o), 2);
    assert!(
        err.contains("p.csv:4:") && err.contains("height_m"),
        "{err}"
    );
}

#[test]
fn failed_runs_leave_no_output_file() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "[camera]\n").unwrap();
    let out = dir.path().join("trace.svg");
    let o = mirage(&[
        "trace",
        bad.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 2);
    assert!(!out.exists());
    let nowhere = dir.path().join("no/such/dir/sol.json");
    let o = mirage(&["solve", "--out", nowhere.to_str().unwrap()]);
    // A folder that is not there is the user's to make: refused before the solve.
    assert_eq!(code(&o), 2);
    assert!(!nowhere.exists());
    let o = mirage(&["trace", "--out", dir.path().join("t.bmp").to_str().unwrap()]);
    assert_eq!(code(&o), 2);
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        1,
        "only bad.toml remains"
    );
}

#[test]
fn bad_params_files_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("p.json");
    for (text, needle) in [
        ("{\"params\": {\"k_s\": \"x\"}}", "params.k_s"),
        ("{\"params\": {\"zz\": 1}}", "zz"),
        ("{nope", "p.json:1:"),
        ("{}", "params"),
    ] {
        std::fs::write(&p, text).unwrap();
        let o = mirage(&["solve", "--params", p.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(code(&o), 2, "{text}: {err}");
        assert!(err.contains(needle), "{text}: {err}");
    }
}

#[test]
fn render_writes_images_planes_and_frame_sequences() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("road.png");
    let o = mirage(&[
        "render",
        "builtin:road",
        "--solve",
        "--width",
        "160",
        "--height",
        "90",
        "--overlay",
        "--aov",
        "depth,stmap",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 0, "{}", String::from_utf8_lossy(&o.stderr));
    let png = std::fs::read(&out).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert_eq!(u32::from_be_bytes(png[16..20].try_into().unwrap()), 160);
    assert!(
        dir.path().join("road.depth.exr").exists() && dir.path().join("road.stmap.exr").exists()
    );
    let exr = dir.path().join("sea.exr");
    let o = mirage(&[
        "render",
        "builtin:sea",
        "--straight",
        "--width",
        "64",
        "--height",
        "36",
        "--out",
        exr.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 0);
    assert_eq!(
        &std::fs::read(&exr).unwrap()[..4],
        &[0x76, 0x2f, 0x31, 0x01],
        "OpenEXR magic number"
    );
    let seq = dir.path().join("f.####.png");
    let o = mirage(&[
        "render",
        "builtin:road",
        "--width",
        "32",
        "--height",
        "18",
        "--frames",
        "1-3",
        "--out",
        seq.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 0, "{}", String::from_utf8_lossy(&o.stderr));
    for f in 1..=3 {
        assert!(dir.path().join(format!("f.{f:04}.png")).exists());
    }
    let o = mirage(&[
        "render",
        "builtin:road",
        "--camera",
        "wide",
        "--width",
        "32",
        "--height",
        "18",
        "--out",
        dir.path().join("w.png").to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 0);
    // The STMap applied to the straight image by `mirage warp`.
    let plain = dir.path().join("plain.png");
    assert_eq!(
        code(&mirage(&[
            "render",
            "builtin:road",
            "--straight",
            "--width",
            "160",
            "--height",
            "90",
            "--out",
            plain.to_str().unwrap()
        ])),
        0
    );
    let warped = dir.path().join("warped.png");
    let o = mirage(&[
        "warp",
        plain.to_str().unwrap(),
        "--stmap",
        dir.path().join("road.stmap.exr").to_str().unwrap(),
        "--out",
        warped.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 0, "{}", String::from_utf8_lossy(&o.stderr));
    assert!(warped.exists());
    // One size alone keeps the scene's 16:9: 96 wide is 54 high, 45 high is 80 wide.
    for (flag, value, size) in [("--width", "96", (96, 54)), ("--height", "45", (80, 45))] {
        let one = dir.path().join("one.png");
        let o = mirage(&[
            "render",
            "builtin:road",
            "--straight",
            flag,
            value,
            "--out",
            one.to_str().unwrap(),
        ]);
        assert_eq!(code(&o), 0, "{}", String::from_utf8_lossy(&o.stderr));
        let png = std::fs::read(&one).unwrap();
        let dims = [16, 20].map(|k| u32::from_be_bytes(png[k..k + 4].try_into().unwrap()));
        assert_eq!((dims[0], dims[1]), size, "{flag} {value}");
    }
}

#[test]
fn demo_solves_and_renders_every_built_in_scene_with_an_index() {
    let dir = tempfile::tempdir().unwrap();
    let o = mirage(&[
        "demo",
        "--out",
        dir.path().to_str().unwrap(),
        "--width",
        "96",
        "--height",
        "54",
    ]);
    assert_eq!(code(&o), 0, "{}", String::from_utf8_lossy(&o.stderr));
    let html = std::fs::read_to_string(dir.path().join("index.html")).unwrap();
    for name in ["road", "sea", "fata-morgana", "flat", "hull-down", "sunset"] {
        for kind in ["straight", "curved", "overlay", "shimmer"] {
            let f = format!("{name}-{kind}.png");
            assert!(dir.path().join(&f).exists() && html.contains(&f), "{f}");
        }
    }
    // The shimmer is an animated PNG whose frames move (decoded with the png crate).
    let file = std::fs::File::open(dir.path().join("road-shimmer.png")).unwrap();
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .unwrap();
    let frames = reader.info().animation_control().unwrap().num_frames;
    assert_eq!(frames, 16);
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let mut decoded = Vec::new();
    for _ in 0..frames {
        reader.next_frame(&mut buf).unwrap();
        decoded.push(buf.clone());
    }
    assert!(
        decoded.windows(2).any(|w| w[0] != w[1]),
        "the road's shimmer moves"
    );
    assert!(dir.path().join("index.md").exists());
    // The rising ship: 24 frames of a solved sequence, every one met, in the index.
    assert!(
        html.contains("rising.png") && html.contains("(48/48 met"),
        "{html}"
    );
    let file = std::fs::File::open(dir.path().join("rising.png")).unwrap();
    let reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .unwrap();
    assert_eq!(reader.info().animation_control().unwrap().num_frames, 24);
    // A size that is no image size: exit 2, naming the flag, before anything is written.
    let none = dir.path().join("none");
    let o = mirage(&["demo", "--out", none.to_str().unwrap(), "--width", "0"]);
    assert_eq!(code(&o), 2);
    assert!(String::from_utf8_lossy(&o.stderr).contains("--width"));
    assert!(!none.exists());
}

#[test]
fn bad_render_inputs_exit_2_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let scene = |extra: &str| format!("{GOOD}{extra}");
    std::fs::write(dir.path().join("bad.glb"), "this is not a glb").unwrap();
    std::fs::write(dir.path().join("m.stl"), "solid x").unwrap();
    let cases: Vec<(&str, String, Vec<&str>, &str)> = vec![
        (
            "missing-mesh",
            scene("[[meshes]]\npath = \"nope.obj\"\n"),
            vec![],
            "nope.obj",
        ),
        (
            "corrupt-mesh",
            scene("[[meshes]]\npath = \"bad.glb\"\n"),
            vec![],
            "bad.glb",
        ),
        (
            "unsupported",
            scene("[[meshes]]\npath = \"m.stl\"\n"),
            vec![],
            "unsupported",
        ),
        (
            "nan-transform",
            scene("[[meshes]]\npath = \"bad.glb\"\ntranslate = [nan, 0.0, 0.0]\n"),
            vec![],
            "meshes[0].translate",
        ),
        (
            "zero-size",
            GOOD.to_string(),
            vec!["--width", "0"],
            "--width",
        ),
        (
            "absurd-size",
            GOOD.to_string(),
            vec!["--height", "100000"],
            "--height",
        ),
        (
            "frames-backwards",
            GOOD.to_string(),
            vec!["--frames", "5-2"],
            "--frames",
        ),
        (
            "no-camera",
            GOOD.to_string(),
            vec!["--camera", "nope"],
            "--camera",
        ),
        (
            "format",
            GOOD.to_string(),
            vec![],
            "unsupported image format",
        ),
    ];
    for (name, text, extra, needle) in cases {
        let p = dir.path().join(format!("{name}.toml"));
        std::fs::write(&p, text).unwrap();
        let out = dir.path().join(if name == "format" {
            "out.tiff"
        } else {
            "out.png"
        });
        let o = render_to(p.to_str().unwrap(), &out, &extra);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(code(&o), 2, "{name}: {err}");
        assert!(err.contains(needle), "{name}: `{needle}` not in {err}");
        assert!(!out.exists(), "{name} left an output");
    }
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(".mirage-") || n.ends_with(".png"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn generated_solvable_scenes_are_met_from_their_files_and_never_called_infeasible() {
    let dir = tempfile::tempdir().unwrap();
    let cases = mirage_core::suite::suite(2000, 4);
    let mut met = 0;
    for case in &cases {
        let path = dir.path().join(format!("case-{}.toml", case.seed));
        std::fs::write(&path, case.to_toml()).unwrap();
        let o = mirage(&["solve", path.to_str().unwrap(), "--json"]);
        let v = json(&o);
        assert!(v["starts"].as_u64().unwrap() >= 1);
        assert_eq!(
            v["unreachable"],
            serde_json::json!([]),
            "seed {}",
            case.seed
        );
        assert_eq!(v["conflicts"], serde_json::json!([]), "seed {}", case.seed);
        if code(&o) == 0 {
            assert!(residuals(&v).iter().all(|&d| d < 1e-3));
            assert_eq!(v["unresolved"], serde_json::json!([]));
            met += 1;
        } else {
            assert_eq!(code(&o), 3);
            assert!(!v["unresolved"].as_array().unwrap().is_empty());
        }
    }
    assert!(met >= 3, "{met} of {} met", cases.len());
}

#[test]
fn the_time_limit_returns_the_best_field_found() {
    let o = mirage(&[
        "solve",
        &example("unsolvable.toml"),
        "--json",
        "--time-limit-ms",
        "1",
    ]);
    assert_eq!(code(&o), 3);
    let v = json(&o);
    assert_eq!(v["termination"], "time_limit");
    let params = v["params"].as_object().unwrap();
    assert!(params.values().all(|p| p.as_f64().unwrap().is_finite()));
    // A budget beyond what the clock can hold is simply unlimited.
    let o = mirage(&["solve", "--time-limit-ms", "1e300"]);
    assert_eq!(code(&o), 0, "{}", String::from_utf8_lossy(&o.stderr));
    for bad in ["0", "-5", "nan", "inf", "soon"] {
        let o = mirage(&["solve", "--time-limit-ms", bad]);
        assert_eq!(code(&o), 2, "--time-limit-ms {bad}");
    }
}

/// `render` of the solved road at 160×90 into `dir/NAME.png` with depth and STMap, on the
/// GPU or not.
fn render_road(dir: &Path, name: &str, gpu: bool) -> Output {
    let out = dir.join(format!("{name}.png"));
    // The demo without its shimmer, which only the CPU draws, at the GPU's one sample.
    let text = std::fs::read_to_string(examples().join("demo-road.toml")).unwrap();
    let (head, rest) = text.split_once("[atmosphere.turbulence]").unwrap();
    let calm = format!("{head}{}", &rest[rest.find("[[pairs]]").unwrap()..]);
    let scene = dir.join("calm-road.toml");
    std::fs::write(&scene, calm).unwrap();
    let mut extra = vec![
        "--solve",
        "--width",
        "160",
        "--height",
        "90",
        "--aov",
        "depth,stmap",
    ];
    if gpu {
        extra.push("--gpu");
    } else {
        extra.extend(["--spp", "1"]);
    }
    render_to(scene.to_str().unwrap(), &out, &extra)
}

#[test]
fn render_on_the_gpu_writes_the_cpus_picture_depth_and_stmap() {
    let dir = tempfile::tempdir().unwrap();
    for (name, gpu) in [("cpu", false), ("gpu", true)] {
        let o = render_road(dir.path(), name, gpu);
        assert_eq!(code(&o), 0, "{}", String::from_utf8_lossy(&o.stderr));
    }
    let read = |name: &str| {
        image::open(dir.path().join(format!("{name}.png")))
            .unwrap()
            .to_rgb8()
    };
    let (cpu, gpu) = (read("cpu"), read("gpu"));
    let mad = cpu
        .as_raw()
        .iter()
        .zip(gpu.as_raw())
        .map(|(a, b)| (*a as f64 - *b as f64).abs())
        .sum::<f64>()
        / cpu.as_raw().len() as f64;
    assert!(
        mad < 2.0,
        "GPU and CPU pictures differ by {mad:.2} levels on average"
    );
    let stmap = |name: &str| {
        mirage_render::image_io::read_stmap(&dir.path().join(format!("{name}.stmap.exr"))).unwrap()
    };
    let (a, b) = (stmap("cpu"), stmap("gpu"));
    let close =
        a.uv.iter()
            .zip(&b.uv)
            .filter(|(p, q)| match (p, q) {
                (Some(p), Some(q)) => ((p[0] - q[0]) * 160.0).hypot((p[1] - q[1]) * 90.0) < 1.5,
                (None, None) => true,
                _ => false,
            })
            .count();
    assert!(
        close as f64 / a.uv.len() as f64 > 0.95,
        "STMaps agree on {close} of {} pixels",
        a.uv.len()
    );
    assert!(dir.path().join("gpu.depth.exr").exists());
}

#[test]
fn render_on_the_gpu_refuses_layers_with_bumps_naming_the_flag() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(examples().join("layered-berger.toml")).unwrap()
        + "\n[[atmosphere.bumps]]\ncenter = [0.0, 3.0, 500.0]\nradius_m = 20.0\namplitude = 1e-6\n";
    let scene = dir.path().join("bumped.toml");
    std::fs::write(&scene, text).unwrap();
    let out = dir.path().join("x.png");
    let o = mirage(&[
        "render",
        scene.to_str().unwrap(),
        "--gpu",
        "--width",
        "32",
        "--height",
        "18",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 2, "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--gpu"));
    assert!(!out.exists());
}

#[test]
fn a_render_past_its_time_limit_exits_2_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("big.png");
    let started = std::time::Instant::now();
    let o = mirage(&[
        "render",
        "builtin:road",
        "--width",
        "8000",
        "--height",
        "6000",
        "--time-limit-s",
        "0.3",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 2, "{}", String::from_utf8_lossy(&o.stderr));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("--time-limit-s"), "{stderr}");
    assert!(!out.exists());
    // It stopped near the limit, not after the whole frame (minutes on this machine).
    assert!(started.elapsed().as_secs_f64() < 60.0);
    let o = mirage(&[
        "render",
        "builtin:road",
        "--time-limit-s",
        "-1",
        "--out",
        "x.png",
    ]);
    assert_eq!(code(&o), 2);
}

#[test]
fn the_solution_json_says_which_earth_and_a_sphere_scene_solves() {
    let o = mirage(&["solve", "--json"]);
    assert_eq!(json(&o)["earth"]["shape"], "flat");
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(examples().join("sea-superior.toml")).unwrap();
    assert!(text.contains("[world]\nground = true\n"));
    let scene = dir.path().join("round.toml");
    let round = text.replace(
        "[world]\nground = true\n",
        "[world]\nground = true\nearth = \"sphere\"\n",
    );
    std::fs::write(&scene, round).unwrap();
    let o = mirage(&["solve", scene.to_str().unwrap(), "--json"]);
    assert_eq!(code(&o), 0, "{}", String::from_utf8_lossy(&o.stderr));
    let v = json(&o);
    assert_eq!(v["earth"]["shape"], "sphere");
    assert_eq!(v["earth"]["radius_m"], 6_371_000.0);
    assert!(residuals(&v).iter().all(|r| *r < 1e-3));
    // The side view over the sphere: distance along the surface, height above it.
    let svg = dir.path().join("round.svg");
    let o = mirage(&[
        "trace",
        scene.to_str().unwrap(),
        "--solve",
        "--out",
        svg.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 0, "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains("height above the surface") && text.contains("along the surface"));
}

#[test]
fn dispersion_traces_each_channel_at_its_wavelength() {
    let dir = tempfile::tempdir().unwrap();
    // A hot road in the standard atmosphere (550 nm, the green channel's wavelength).
    let scene = dir.path().join("hot.toml");
    std::fs::write(
        &scene,
        "[render]\nbuiltin = \"road\"\n[camera]\nposition = [0.0, 1.5, 0.0]\n\
         look_at = [0.0, 1.0, 500.0]\nfov_y_deg = 4.0\nwidth = 160\nheight = 90\n\
         [atmosphere]\nmodel = \"standard\"\n[atmosphere.params]\ndt_surface_k = 25.0\n\
         d_surface_m = 0.2\n",
    )
    .unwrap();
    let render = |name: &str, extra: &[&str]| {
        let out = dir.path().join(name);
        let o = render_to(scene.to_str().unwrap(), &out, extra);
        assert_eq!(code(&o), 0, "{}", String::from_utf8_lossy(&o.stderr));
        mirage_render::image_io::read_image(&out).unwrap()
    };
    let plain = render("plain.exr", &[]);
    let split = render("split.exr", &["--dispersion"]);
    let channel = |img: &mirage_render::image_io::Rgb, k: usize| -> Vec<f32> {
        img.pixels.iter().map(|p| p[k]).collect()
    };
    // Green is traced at the scene's own wavelength: exactly the plain render's.
    assert_eq!(channel(&plain, 1), channel(&split, 1));
    // Red and blue bend differently at the mirage: some pixels change, most do not.
    for k in [0, 2] {
        let changed = channel(&plain, k)
            .iter()
            .zip(channel(&split, k))
            .filter(|(a, b)| (*a - b).abs() > 1e-4)
            .count();
        assert!(
            changed > 0 && changed < plain.pixels.len() / 4,
            "channel {k}: {changed} pixels"
        );
    }
    // The trace of a standard atmosphere gives its temperature profile in kelvin.
    let o = mirage(&["trace", scene.to_str().unwrap(), "--json"]);
    assert_eq!(code(&o), 0, "{}", String::from_utf8_lossy(&o.stderr));
    let t = json(&o)["temperature"].as_array().unwrap().clone();
    let ground = t.iter().find(|p| p[0].as_f64() == Some(0.0)).unwrap();
    assert!((ground[1].as_f64().unwrap() - (288.15 + 25.0)).abs() < 1e-9);
    // A model without a wavelength says so.
    let o = mirage(&[
        "render",
        "builtin:road",
        "--dispersion",
        "--width",
        "16",
        "--height",
        "9",
        "--out",
        dir.path().join("x.png").to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 2);
    assert!(String::from_utf8_lossy(&o.stderr).contains("--dispersion"));
}

#[test]
fn a_standard_atmosphere_with_nothing_free_reports_nothing_to_solve() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("fixed.toml");
    std::fs::write(
        &scene,
        "[camera]\nposition = [0.0, 1.5, 0.0]\nlook_at = [0.0, 1.2, 200.0]\nfov_y_deg = 2.0\n\
         width = 1280\nheight = 720\n[atmosphere]\nmodel = \"standard\"\n[solver]\nfree = []\n\
         [[pairs]]\nsource = [0.0, 1.0, 150.0]\ndestination = [0.0, 1.0, 150.0]\n",
    )
    .unwrap();
    let o = mirage(&["solve", scene.to_str().unwrap(), "--json"]);
    assert_eq!(code(&o), 0, "{}", String::from_utf8_lossy(&o.stderr));
    let v = json(&o);
    assert_eq!(v["termination"], "nothing_to_solve");
    // The standard air alone bends the anchor's ray by well under the tolerance at 150 m.
    assert!(residuals(&v)[0] < 1e-3);
}

#[test]
fn a_temperature_profile_takes_the_index_of_real_air_and_an_n_profile_refuses_it() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("t.csv"),
        "height_m,temperature_k\n0,310\n0.5,296\n2,292\n50,291\n",
    )
    .unwrap();
    std::fs::write(
        dir.path().join("n.csv"),
        "height_m,n\n0,1.00027\n50,1.00028\n",
    )
    .unwrap();
    let scene = |csv: &str, extra: &str| {
        let path = dir.path().join(format!("{csv}{}.toml", extra.len()));
        std::fs::write(
            &path,
            format!(
                "[render]\nbuiltin = \"road\"\n[camera]\nposition = [0.0, 1.5, 0.0]\n\
                 look_at = [0.0, 1.0, 500.0]\nfov_y_deg = 4.0\nwidth = 160\nheight = 90\n\
                 [atmosphere]\nmodel = \"profile\"\nprofile = \"{csv}.csv\"\n{extra}"
            ),
        )
        .unwrap();
        path
    };
    let trace = |path: &Path| {
        let o = mirage(&["trace", path.to_str().unwrap(), "--json"]);
        assert_eq!(code(&o), 0, "{}", String::from_utf8_lossy(&o.stderr));
        json(&o)
    };
    let n_at_ground =
        |v: &serde_json::Value| v["profile"].as_array().unwrap()[0][1].as_f64().unwrap();
    let green = trace(&scene("t", ""));
    let blue = trace(&scene("t", "wavelength_nm = 450.0\n"));
    // Shorter light, higher index (Ciddor's dispersion of air, ~1.5 % of n − 1 at 450 nm).
    let ratio = (n_at_ground(&blue) - 1.0) / (n_at_ground(&green) - 1.0);
    assert!(ratio > 1.005 && ratio < 1.03, "{ratio}");
    // The sounding's temperature comes back in kelvin.
    let t = green["temperature"].as_array().unwrap();
    assert!((t[0][1].as_f64().unwrap() - 310.0).abs() < 1e-9);
    // Dispersion works for it.
    let out = dir.path().join("d.png");
    let o = render_to(scene("t", "").to_str().unwrap(), &out, &["--dispersion"]);
    assert_eq!(code(&o), 0, "{}", String::from_utf8_lossy(&o.stderr));
    // A profile of n has no temperatures for a formula to use.
    let o = mirage(&["solve", scene("n", "index = \"edlen\"\n").to_str().unwrap()]);
    assert_eq!(code(&o), 2);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains(":12:") && e.contains("atmosphere.index"), "{e}");
}

#[test]
fn trace_follows_a_ray_to_space_and_plots_the_temperature() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("space.toml");
    std::fs::write(
        &scene,
        "[camera]\nposition = [0.0, 2.0, 0.0]\nlook_at = [0.0, 2.0, 1000.0]\nfov_y_deg = 2.0\n\
         width = 160\nheight = 90\n[atmosphere]\nmodel = \"standard\"\n[world]\nearth = \"sphere\"\n\
         [solver]\nfree = []\n",
    )
    .unwrap();
    let o = mirage(&[
        "trace",
        scene.to_str().unwrap(),
        "--to-space",
        "--rays",
        "1",
        "--json",
    ]);
    assert_eq!(code(&o), 0, "{}", String::from_utf8_lossy(&o.stderr));
    let v = json(&o);
    let fan = v["paths"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["kind"] == "fan")
        .unwrap();
    assert!(fan["elevation_deg"].as_f64().unwrap().abs() < 1e-9);
    // The horizon's astronomical refraction, ~33′ (the core's test checks it to 0.5 %
    // against the refraction integral).
    let bend = fan["bend_arcmin"].as_f64().unwrap();
    assert!((31.0..35.0).contains(&bend), "{bend}′");
    // The ray left the air: its last point is over 100 km above the sphere.
    let last = fan["points"].as_array().unwrap().last().unwrap().clone();
    let p: Vec<f64> = (0..3).map(|k| last[k].as_f64().unwrap()).collect();
    let r = 6_371_000.0;
    let altitude = (p[0] * p[0] + (p[1] + r) * (p[1] + r) + p[2] * p[2]).sqrt() - r;
    assert!(altitude > 100_000.0, "{altitude} m");
    // The side view has the T(h) panel beside n(h).
    let svg = dir.path().join("space.svg");
    let o = mirage(&[
        "trace",
        scene.to_str().unwrap(),
        "--to-space",
        "--out",
        svg.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 0, "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains("T(h) profile") && text.contains("temperature (K)"));
}

#[cfg(unix)]
#[test]
fn outputs_follow_the_process_umask() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    for (umask, mode) in [("022", 0o644), ("077", 0o600)] {
        let out = dir.path().join(format!("u{umask}.png"));
        let o = Command::new("sh")
            .arg("-c")
            .arg(format!(
                "umask {umask} && exec \"$0\" render builtin:flat --width 32 --height 18 --aov depth --out \"$1\""
            ))
            .arg(env!("CARGO_BIN_EXE_mirage"))
            .arg(&out)
            .output()
            .unwrap();
        assert_eq!(code(&o), 0, "{}", String::from_utf8_lossy(&o.stderr));
        for file in [out.clone(), out.with_extension("depth.exr")] {
            let got = std::fs::metadata(&file).unwrap().permissions().mode() & 0o777;
            assert_eq!(got, mode, "{} under umask {umask}", file.display());
        }
    }
}

/// The channels of an EXR file as `(name, samples)`, with whether every picture channel (of
/// no layer) is half, and the file's compression; a layer's planes (`depth.Z`) are float.
fn exr_channels(path: &Path) -> (Vec<(String, Vec<f32>)>, bool, exr::prelude::Compression) {
    use exr::prelude::*;
    let image = read_all_flat_layers_from_file(path).unwrap();
    let layer = &image.layer_data[0];
    let list = &layer.channel_data.list;
    let half = (list.iter())
        .filter(|c| !c.name.to_string().contains('.'))
        .all(|c| matches!(c.sample_data, FlatSamples::F16(_)));
    assert!(
        (list.iter())
            .filter(|c| c.name.to_string().contains('.'))
            .all(|c| matches!(c.sample_data, FlatSamples::F32(_))),
        "a layer's planes are float"
    );
    let channels = layer
        .channel_data
        .list
        .iter()
        .map(|c| {
            (
                c.name.to_string(),
                c.sample_data.values_as_f32().collect::<Vec<f32>>(),
            )
        })
        .collect();
    (channels, half, layer.encoding.compression)
}

#[test]
fn exr_layers_put_beauty_depth_and_stmap_in_one_zip_file_half_or_full() {
    let dir = tempfile::tempdir().unwrap();
    let size = ["--width", "64", "--height", "36"];
    let plain = dir.path().join("plain.exr");
    let mut extra = size.to_vec();
    extra.extend(["--aov", "depth,stmap"]);
    let o = render_to("builtin:road", &plain, &extra);
    assert_eq!(code(&o), 0, "{}", String::from_utf8_lossy(&o.stderr));
    for (name, half) in [("layers.exr", false), ("half.exr", true)] {
        let out = dir.path().join(name);
        let mut extra = size.to_vec();
        extra.push("--exr-layers");
        if half {
            extra.push("--half");
        }
        let o = render_to("builtin:road", &out, &extra);
        assert_eq!(code(&o), 0, "{}", String::from_utf8_lossy(&o.stderr));
        // One file: no plane files beside it.
        assert!(!out.with_extension("depth.exr").exists());
        let (channels, is_half, compression) = exr_channels(&out);
        assert_eq!(is_half, half);
        assert_eq!(compression, exr::prelude::Compression::ZIP16);
        let names: Vec<&str> = channels.iter().map(|c| c.0.as_str()).collect();
        assert_eq!(
            names,
            [
                "A", "B", "G", "R", "depth.Z", "stmap.A", "stmap.B", "stmap.G", "stmap.R"
            ]
        );
        // The same values as the separate files, to half's precision where half.
        let get = |list: &[(String, Vec<f32>)], n: &str| {
            list.iter().find(|c| c.0 == n).unwrap().1.clone()
        };
        let (beauty, _, zip) = exr_channels(&plain);
        assert_eq!(zip, exr::prelude::Compression::ZIP16);
        let (depth, _, _) = exr_channels(&plain.with_extension("depth.exr"));
        let (stmap, _, _) = exr_channels(&plain.with_extension("stmap.exr"));
        for (layer, plane, from) in [
            ("R", "R", &beauty),
            ("G", "G", &beauty),
            ("depth.Z", "Z", &depth),
            ("stmap.R", "R", &stmap),
            ("stmap.A", "A", &stmap),
        ] {
            let (a, b) = (get(&channels, layer), get(from, plane));
            for (x, y) in a.iter().zip(&b) {
                // Half for the picture alone; the planes keep the separate files' floats.
                let halved = half && !layer.contains('.');
                let y = if halved { y.min(65504.0) } else { *y };
                let tolerance = if halved { 1e-3 * y.abs().max(1.0) } else { 0.0 };
                assert!((x - y).abs() <= tolerance, "{layer}: {x} against {y}");
            }
        }
        // An independent reader (OpenEXR's own exrheader) sees the same channels; CI installs
        // it (scripts/test.sh sets MIRAGE_REQUIRE_EXR_TOOLS).
        match Command::new("exrheader").arg(&out).output() {
            Ok(o) => {
                let text = String::from_utf8_lossy(&o.stdout);
                assert!(o.status.success(), "{text}");
                for n in &names {
                    assert!(text.contains(&format!("    {n}, ")), "{n} in {text}");
                }
                assert!(text.contains("32-bit floating-point"), "the planes: {text}");
                assert_eq!(text.contains("16-bit floating-point"), half, "{text}");
                assert!(text.contains("compression (type compression): zip"));
            }
            Err(_) => assert!(
                std::env::var_os("MIRAGE_REQUIRE_EXR_TOOLS").is_none(),
                "exrheader is not installed"
            ),
        }
    }
    // They apply to EXR only.
    for flag in ["--exr-layers", "--half"] {
        let mut extra = size.to_vec();
        extra.push(flag);
        let o = render_to("builtin:road", &dir.path().join("x.png"), &extra);
        assert_eq!(code(&o), 2);
        assert!(String::from_utf8_lossy(&o.stderr).contains(flag));
    }
}

#[test]
fn a_bad_environment_map_exits_2_naming_the_file_line_and_field() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("junk.exr"), "not an exr").unwrap();
    for (env, needle) in [
        ("environment = \"none.hdr\"", "none.hdr"),
        ("environment = \"junk.exr\"", "junk.exr"),
        (
            "environment_intensity = 2.0",
            "render.environment_intensity",
        ),
    ] {
        let scene = dir.path().join("env.toml");
        std::fs::write(
            &scene,
            format!("{GOOD}[render]\nbuiltin = \"sea\"\n{env}\n"),
        )
        .unwrap();
        let o = render_to(
            scene.to_str().unwrap(),
            &dir.path().join("out.png"),
            &["--width", "16", "--height", "9"],
        );
        assert_eq!(code(&o), 2, "{env}");
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(
            e.contains(needle) && e.contains("env.toml:16:"),
            "{env}: {e}"
        );
        assert!(!dir.path().join("out.png").exists());
    }
}

#[test]
fn export_writes_a_glb_of_the_world_and_refuses_other_names() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("world.glb");
    let o = mirage(&["export", "builtin:road", "--out", out.to_str().unwrap()]);
    assert_eq!(code(&o), 0, "{}", String::from_utf8_lossy(&o.stderr));
    let bytes = std::fs::read(&out).unwrap();
    // The GLB header: magic, version 2, the file's length.
    assert_eq!(&bytes[0..4], b"glTF");
    assert_eq!(u32::from_le_bytes(bytes[4..8].try_into().unwrap()), 2);
    assert_eq!(
        u32::from_le_bytes(bytes[8..12].try_into().unwrap()) as usize,
        bytes.len()
    );
    let text = String::from_utf8_lossy(&bytes);
    assert!(text.contains("KHR_lights_punctual") && text.contains("\"perspective\""));
    let bad = dir.path().join("world.gltf");
    let o = mirage(&["export", "builtin:road", "--out", bad.to_str().unwrap()]);
    assert_eq!(code(&o), 2);
    assert!(String::from_utf8_lossy(&o.stderr).contains("--out"));
    assert!(!bad.exists());
}
