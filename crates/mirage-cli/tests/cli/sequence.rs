//! Sequences end to end: `solve --frames` over a keyed scene, a farm's split ranges giving the
//! same fields, `render --frames` from the solve or its saved solutions, and bad keys.

use crate::common::{code, examples, mirage};

fn solutions(args: &[&str]) -> Vec<serde_json::Value> {
    let o = mirage(args);
    assert_eq!(code(&o), 0, "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice::<Vec<serde_json::Value>>(&o.stdout).unwrap()
}

#[test]
fn a_keyed_scene_solves_every_frame_and_any_range_gives_the_same_fields() {
    let scene = examples().join("sea-rising.toml");
    let scene = scene.to_str().unwrap();
    let all = solutions(&["solve", scene, "--frames", "1-48", "--json"]);
    assert_eq!(all.len(), 48);
    for (i, s) in all.iter().enumerate() {
        assert_eq!(s["frame"], i as i64 + 1);
        assert_eq!(s["converged"], true, "frame {}", i + 1);
    }
    // The destination is keyed 6.5 → 14.5 m: the lift grows, so a parameter moves.
    assert_ne!(all[0]["params"], all[47]["params"]);
    // A farm node asked for 24–25 computes the same fields as the whole run, and after
    // the last key the field holds.
    let part = solutions(&["solve", scene, "--frames", "24-25", "--json"]);
    assert_eq!(part[0]["params"], all[23]["params"]);
    assert_eq!(part[1]["params"], all[24]["params"]);
    let after = solutions(&["solve", scene, "--frames", "60", "--json"]);
    assert_eq!(after[0]["params"], all[47]["params"]);
}

#[test]
fn frames_render_with_their_own_fields_from_the_solve_or_its_saved_solutions() {
    let dir = tempfile::tempdir().unwrap();
    let scene = examples().join("sea-rising.toml");
    let scene = scene.to_str().unwrap();
    let sols = dir.path().join("rise.json");
    let o = mirage(&[
        "solve",
        scene,
        "--frames",
        "1-48",
        "--out",
        sols.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 0);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("met: every frame"), "{text}");
    // The report's evenness, recomputed from the saved fields with the logistic model's
    // bounds (docs/scene-file.md): every step's change over the bounds, the norm over all.
    let printed: f64 = text
        .split("largest step from frame to frame: ")
        .nth(1)
        .and_then(|t| t.split('×').next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no evenness in {text}"));
    let saved: Vec<serde_json::Value> =
        serde_json::from_str(&std::fs::read_to_string(&sols).unwrap()).unwrap();
    let bounds = [
        ("n_bg", 10.0),
        ("n_inv", 10.0),
        ("n_hotspot", 10.0),
        ("h_ciso", 200.0),
        ("a_bg", 9_999.0),
        ("a_inv", 99.98),
        ("a_hotspot", 29.99),
        ("k_s", 3.0e-3 - 1.0e-7),
    ];
    let mut steps: Vec<f64> = saved
        .windows(2)
        .map(|w| {
            let d =
                |k: &str| w[1]["params"][k].as_f64().unwrap() - w[0]["params"][k].as_f64().unwrap();
            bounds
                .iter()
                .map(|(k, r)| (d(k) / r).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .collect();
    steps.sort_by(f64::total_cmp);
    let ratio = steps[steps.len() - 1] / steps[steps.len() / 2];
    assert!(
        (printed - ratio).abs() < 0.006,
        "printed {printed}, from the fields {ratio}"
    );
    assert!(
        ratio <= 3.0,
        "the field's largest step is {ratio}× its median"
    );
    for (name, extra) in [
        ("solved", vec!["--solve"]),
        ("saved", vec!["--params", sols.to_str().unwrap()]),
    ] {
        let out = dir.path().join(format!("{name}.####.png"));
        let mut args = vec![
            "render",
            scene,
            "--frames",
            "47-48",
            "--width",
            "32",
            "--height",
            "18",
            "--spp",
            "1",
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend(&extra);
        let o = mirage(&args);
        assert_eq!(
            code(&o),
            0,
            "{name}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        for f in [47, 48] {
            assert!(
                dir.path().join(format!("{name}.{f:04}.png")).exists(),
                "{name} {f}"
            );
        }
    }
    // The two ways give the same pictures.
    for f in [47, 48] {
        let a = std::fs::read(dir.path().join(format!("solved.{f:04}.png"))).unwrap();
        let b = std::fs::read(dir.path().join(format!("saved.{f:04}.png"))).unwrap();
        assert_eq!(a, b, "frame {f}");
    }
}

#[test]
fn bad_keys_exit_2_naming_the_file_line_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let base = std::fs::read_to_string(examples().join("sea-rising.toml")).unwrap();
    let cases = [
        (
            "order",
            base.replace("frame = 48", "frame = 0"),
            ":35:9: `pairs[0].keys[1].frame`",
            "increasing",
        ),
        (
            "twice",
            base.replace("frame = 48", "frame = 1"),
            ":35:9: `pairs[0].keys[1].frame`",
            "two keys at frame 1",
        ),
        (
            "unknown",
            base.replace("frame = 48", "frame = 48\nheight = 3.0"),
            ":36:",
            "unknown field `height`",
        ),
        (
            "interp",
            base.replace("\"smooth\"", "\"cubic\""),
            "`pairs[0].interpolation`",
            "not one of linear, smooth",
        ),
    ];
    for (name, text, at, says) in cases {
        let path = dir.path().join(format!("{name}.toml"));
        std::fs::write(&path, text).unwrap();
        let o = mirage(&["solve", path.to_str().unwrap(), "--frames", "1-3"]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(code(&o), 2, "{name}: {err}");
        assert!(
            err.contains(&format!("{name}.toml")) && err.contains(at) && err.contains(says),
            "{name}: {err}"
        );
    }
}
