//! Honest exits: every way a run used to fail silently (exit 0 with a wrong or missing
//! result, or a message without the file or the reason) ends with the exit code and the words
//! that say what happened.

use crate::common::{code, examples, mirage};
use std::path::Path;
use std::process::Output;

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn unsolvable() -> String {
    examples().join("unsolvable.toml").display().to_string()
}

#[test]
fn render_solve_on_an_unmet_scene_writes_the_image_prints_the_report_and_exits_3() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("u.png");
    let o = mirage(&[
        "render",
        &unsolvable(),
        "--solve",
        "--width",
        "48",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 3, "{}", stderr(&o));
    assert!(out.is_file(), "the image is written before the exit");
    let e = stderr(&o);
    assert!(e.contains("NOT MET"), "{e}");
    assert!(
        e.contains("residual_m") && e.contains("cannot be met together"),
        "{e}"
    );
}

#[test]
fn trace_solve_on_an_unmet_scene_writes_the_plot_prints_the_report_and_exits_3() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("u.svg");
    let o = mirage(&[
        "trace",
        &unsolvable(),
        "--solve",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 3, "{}", stderr(&o));
    assert!(out.is_file());
    assert!(stderr(&o).contains("NOT MET"), "{}", stderr(&o));
    // A met solve says so on stderr too, and exits 0.
    let o = mirage(&["trace", "--solve", "--out", out.to_str().unwrap()]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(stderr(&o).contains("met: every pair"), "{}", stderr(&o));
}

#[test]
fn render_without_a_solve_says_it_shows_the_start_values() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s.png");
    let scene = examples().join("road-inferior.toml");
    let args = |extra: &[&str]| {
        let mut a = vec![
            "render",
            scene.to_str().unwrap(),
            "--width",
            "32",
            "--out",
            out.to_str().unwrap(),
        ];
        a.extend_from_slice(extra);
        mirage(&a)
    };
    let o = args(&[]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(stderr(&o).contains("start values"), "{}", stderr(&o));
    // Not when the solution is there or asked for.
    let o = args(&["--solve"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(!stderr(&o).contains("start values"), "{}", stderr(&o));
}

#[test]
fn a_met_solve_that_ran_out_of_iterations_reads_as_met() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("loose.toml");
    let text = std::fs::read_to_string(examples().join("sea-superior.toml")).unwrap();
    // Met within 50 m from the first step, but never converged to 10 µm in one iteration.
    let text = text.replace(
        "[solver]",
        "[solver]\ntolerance_m = 50.0\nmax_iterations = 1",
    );
    let text = if text.contains("[solver]") {
        text
    } else {
        format!("{text}\n[solver]\ntolerance_m = 50.0\nmax_iterations = 1\n")
    };
    std::fs::write(&scene, text).unwrap();
    let o = mirage(&["solve", scene.to_str().unwrap()]);
    assert_eq!(code(&o), 0, "{}{}", stdout(&o), stderr(&o));
    let s = stdout(&o);
    assert!(s.contains("met: every pair within 50 m"), "{s}");
    assert!(s.contains("iteration limit"), "{s}");
    assert!(!s.contains("NOT MET"), "{s}");
}

/// A float EXR STMap of `w`×`h` and a PNG plate of `pw`×`ph`, rendered by the binary.
fn stmap_and_plate(dir: &Path, (w, h): (u32, u32), (pw, ph): (u32, u32)) -> (String, String) {
    let map = dir.join(format!("m{w}.exr"));
    let o = mirage(&[
        "render",
        "builtin:flat",
        "--solve",
        "--width",
        &w.to_string(),
        "--height",
        &h.to_string(),
        "--aov",
        "stmap",
        "--out",
        map.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let plate = dir.join(format!("p{pw}.png"));
    let o = mirage(&[
        "render",
        "builtin:flat",
        "--straight",
        "--width",
        &pw.to_string(),
        "--height",
        &ph.to_string(),
        "--out",
        plate.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    (
        dir.join(format!("m{w}.stmap.exr")).display().to_string(),
        plate.display().to_string(),
    )
}

#[test]
fn warp_refuses_a_png_stmap_and_one_of_another_size_unless_told_to_resample() {
    let dir = tempfile::tempdir().unwrap();
    let (map, plate) = stmap_and_plate(dir.path(), (40, 24), (40, 24));
    let (_, big_plate) = stmap_and_plate(dir.path(), (40, 24), (80, 48));
    let out = dir.path().join("w.png");
    let warp = |plate: &str, map: &str, extra: &[&str]| {
        let _ = std::fs::remove_file(&out);
        let mut a = vec![
            "warp",
            plate,
            "--stmap",
            map,
            "--out",
            out.to_str().unwrap(),
        ];
        a.extend_from_slice(extra);
        mirage(&a)
    };
    let o = warp(&plate, &map, &[]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    // A photograph given as the map.
    let o = warp(&plate, &plate, &[]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(stderr(&o).contains("float OpenEXR"), "{}", stderr(&o));
    assert!(!out.exists());
    // A map of another size than the plate.
    let o = warp(&big_plate, &map, &[]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("40×24") && e.contains("80×48") && e.contains("--resample"),
        "{e}"
    );
    assert!(!out.exists());
    let o = warp(&big_plate, &map, &["--resample"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(out.is_file());
}

#[test]
fn a_render_over_the_memory_limit_is_refused_before_it_starts() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("huge.exr");
    let start = std::time::Instant::now();
    let o = mirage(&[
        "render",
        "builtin:road",
        "--width",
        "16384",
        "--height",
        "9216",
        "--memory-limit-gb",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("GiB") && e.contains("--memory-limit-gb"), "{e}");
    assert!(!out.exists());
    // Refused at once: a 151-megapixel frame would take minutes to render.
    assert!(start.elapsed().as_secs() < 60);
    // A small frame passes the same limit.
    let o = mirage(&[
        "render",
        "builtin:road",
        "--width",
        "32",
        "--memory-limit-gb",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
}

const SCENE: &str = r#"[camera]
position = [0.0, 1.7, 0.0]
look_at = [0.0, 1.7, 1000.0]
fov_y_deg = 30.0
width = 64
height = 36
[atmosphere]
model = "logistic"
"#;

const CUBE_OBJ: &str = "v -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\nv -1 -1 1\nv 1 -1 1\nv 1 1 1\nv -1 1 1\n\
f 1 2 3 4\nf 5 8 7 6\nf 1 5 6 2\nf 2 6 7 3\nf 3 7 8 4\nf 4 8 5 1\n";

fn render_scene(dir: &Path, meshes: &str) -> Output {
    let scene = dir.join("s.toml");
    std::fs::write(&scene, format!("{SCENE}{meshes}")).unwrap();
    mirage(&[
        "render",
        scene.to_str().unwrap(),
        "--out",
        dir.join("s.png").to_str().unwrap(),
    ])
}

#[test]
fn a_mesh_placed_in_kilometres_that_fills_the_view_is_warned_about() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("cube.obj"), CUBE_OBJ).unwrap();
    // A 2 m cube 20 m ahead: a view with sky, ground and the cube, no warning.
    let o = render_scene(
        dir.path(),
        "[[meshes]]\npath = \"cube.obj\"\ntranslate = [0.0, 1.0, 20.0]\n",
    );
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(!stderr(&o).contains("one colour"), "{}", stderr(&o));
    // Scaled a thousandfold (a unit mistake): a 2 km cube whose face stands 1 m ahead.
    let o = render_scene(
        dir.path(),
        "[[meshes]]\npath = \"cube.obj\"\nscale = 1000.0\ntranslate = [0.0, 1.0, 1001.0]\n",
    );
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("one colour") && e.contains("metres"), "{e}");
}

#[test]
fn mesh_errors_name_the_resolved_path_the_reason_the_line_and_the_format() {
    let dir = tempfile::tempdir().unwrap();
    let o = render_scene(dir.path(), "[[meshes]]\npath = \"nope.obj\"\n");
    assert_eq!(code(&o), 2);
    let e = stderr(&o);
    let resolved = dir.path().join("nope.obj");
    assert!(e.contains(&resolved.display().to_string()), "{e}");
    assert!(e.contains("No such file"), "the OS reason: {e}");
    // A JSON file named .glb.
    std::fs::write(dir.path().join("bad.glb"), "{\"asset\": {}}").unwrap();
    let o = render_scene(dir.path(), "[[meshes]]\npath = \"bad.glb\"\n");
    assert_eq!(code(&o), 2);
    assert!(
        stderr(&o).contains("not a glTF 2.0 binary"),
        "{}",
        stderr(&o)
    );
    std::fs::write(dir.path().join("bad.gltf"), "glTF\u{2}\0\0\0garbage").unwrap();
    let o = render_scene(dir.path(), "[[meshes]]\npath = \"bad.gltf\"\n");
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains("not a glTF 2.0 JSON"), "{}", stderr(&o));
    // An OBJ with a bad vertex on line 3 and one whose face names a vertex never given.
    std::fs::write(
        dir.path().join("v.obj"),
        "v 0 0 0\nv 1 0 0\nv 1 x 0\nf 1 2 3\n",
    )
    .unwrap();
    let o = render_scene(dir.path(), "[[meshes]]\npath = \"v.obj\"\n");
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains("line 3"), "{}", stderr(&o));
    std::fs::write(
        dir.path().join("f.obj"),
        "v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 4\n",
    )
    .unwrap();
    let o = render_scene(dir.path(), "[[meshes]]\npath = \"f.obj\"\n");
    assert_eq!(code(&o), 2);
    let e = stderr(&o);
    assert!(e.contains("line 4") && e.contains("vertex 4"), "{e}");
}

#[test]
fn help_lists_every_built_in_scene() {
    for args in [&["render", "--help"][..], &["--help"][..]] {
        let o = mirage(args);
        assert_eq!(code(&o), 0);
        let help = stdout(&o);
        for name in mirage_render::demo::names() {
            assert!(help.contains(name), "`{}` omits {name}", args.join(" "));
        }
    }
    let o = mirage(&["render", "builtin:nowhere", "--out", "x.png"]);
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains("sunset"), "{}", stderr(&o));
}
