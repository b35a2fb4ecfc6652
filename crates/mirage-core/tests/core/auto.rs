//! `model = "auto"` and the standard atmosphere's second inversion: the simplest field
//! that meets a wish, what a field lacks when none does, and what the file may say.

use mirage_core::report::solve_scene;
use mirage_core::scene::{Scene, SceneError};
use std::collections::BTreeMap;
use std::path::Path;

/// The lighthouse Fata Morgana of `examples/sea-lighthouse.toml` under `model`, each image
/// asked at `samples` points.
fn lighthouse(model: &str, samples: usize) -> String {
    let text = include_str!("../../../../examples/sea-lighthouse.toml");
    text.replace("model = \"logistic\"", model)
        .replace("\nsource = ", &format!("\nsamples = {samples}\nsource = "))
}

fn parse(text: &str) -> Result<Scene, SceneError> {
    Scene::parse(text, "wish.toml", Path::new("."))
}

fn worst_px(report: &mirage_core::report::SolutionReport) -> f64 {
    let px = report.diagnosis.pairs.iter().map(|p| p.residual_px);
    px.fold(0.0, f64::max)
}

#[test]
fn auto_takes_the_first_model_that_meets_the_wish_and_names_it() {
    // A lift of half a metre at 1 km: the logistic field meets it, and auto stops there.
    let lift = "[camera]\nposition = [0.0, 2.0, 0.0]\nlook_at = [0.0, 2.0, 1000.0]\n\
                fov_y_deg = 2.0\nwidth = 1280\nheight = 720\n\
                [atmosphere]\nmodel = \"auto\"\n\
                [[pairs]]\nsource = [0.0, 2.0, 1000.0]\ndestination = [0.0, 2.5, 1000.0]\n";
    let solved = solve_scene(&parse(lift).unwrap(), "lift", &parse(lift).unwrap().solver).unwrap();
    let tried: Vec<&str> = solved
        .report
        .auto
        .iter()
        .map(|m| m.model.as_str())
        .collect();
    assert_eq!(tried, ["logistic"]);
    assert!(solved.report.converged && solved.report.auto[0].chosen);
    assert_eq!(solved.report.model, "logistic");

    // The lighthouse asked at its ends and middles: one layer of either model does not make
    // both images, the standard atmosphere with two inversions does, within real air.
    let scene = parse(&lighthouse("model = \"auto\"", 3)).unwrap();
    let solved = solve_scene(&scene, "lighthouse", &scene.solver).unwrap();
    let r = &solved.report;
    let tried: Vec<(&str, bool)> = r
        .auto
        .iter()
        .map(|m| (m.model.as_str(), m.converged))
        .collect();
    assert_eq!(
        tried,
        [
            ("logistic", false),
            ("standard", false),
            ("standard, 2 inversions", true)
        ],
        "{:?}",
        r.auto
    );
    assert!(r.converged && r.physical.plausible, "{:?}", r.physical);
    assert!(worst_px(r) <= 0.25, "{}", worst_px(r));
    assert!(r.params.contains_key("dt_inv2_k"));
    assert_eq!(
        r.segments.iter().map(|s| s.orientation).collect::<Vec<_>>(),
        [1, -1]
    );
    // The solution applied to the scene is that model, its pairs met on their own paths.
    let mut chosen = scene.clone();
    solved.apply(&mut chosen);
    assert_eq!(chosen.field.model.label(), "standard, 2 inversions");
    let problem = chosen.problem();
    let distances = problem.distances(&chosen.params).unwrap();
    let (h, fov) = (
        chosen.camera.height as f64,
        chosen.camera.fov_y_deg.to_radians(),
    );
    for (d, pair) in distances.iter().zip(&problem.pairs) {
        let range = (pair.destination() - problem.camera).norm();
        assert!(d / range * h / fov <= 0.26, "{d} m at {range} m");
    }
}

#[test]
fn a_wish_more_even_than_the_field_is_told_so_and_the_fewer_samples_it_names_are_met() {
    let model = "model = \"standard\"\ninversions = 2";
    let scene = parse(&lighthouse(model, 5)).unwrap();
    let solved = solve_scene(&scene, "lighthouse", &scene.solver).unwrap();
    assert!(!solved.report.converged);
    let finding = solved
        .report
        .diagnosis
        .messages
        .iter()
        .find(|m| m.contains("`samples = 3`"))
        .unwrap_or_else(|| panic!("{:?}", solved.report.diagnosis.messages));
    assert!(finding.contains("`standard, 2 inversions`"), "{finding}");
    // What it says holds: the same wish at three samples a segment is met by that model.
    let thinned = parse(&lighthouse(model, 3)).unwrap();
    let met = solve_scene(&thinned, "lighthouse", &thinned.solver).unwrap();
    assert!(met.report.converged, "{}", worst_px(&met.report));
}

#[test]
fn a_named_model_that_misses_points_to_auto() {
    let scene = parse(&lighthouse("model = \"logistic\"", 3)).unwrap();
    let solved = solve_scene(&scene, "lighthouse", &scene.solver).unwrap();
    assert!(!solved.report.converged);
    assert!(
        solved
            .report
            .diagnosis
            .messages
            .iter()
            .any(|m| m.contains("`model = \"auto\"`")),
        "{:?}",
        solved.report.diagnosis.messages
    );
}

#[test]
fn auto_reads_its_params_as_the_model_they_belong_to_and_refuses_one_models_choices() {
    let head = "[camera]\nposition = [0.0, 2.0, 0.0]\nlook_at = [0.0, 2.0, 1000.0]\n\
                fov_y_deg = 2.0\nwidth = 64\nheight = 32\n[atmosphere]\nmodel = \"auto\"\n";
    // Parameters of the second inversion: the standard atmosphere with two.
    let two = parse(&format!("{head}[atmosphere.params]\ndt_inv2_k = 4.0\n")).unwrap();
    assert_eq!(two.field.model.label(), "standard, 2 inversions");
    let k = two
        .param_names()
        .iter()
        .position(|n| n == "dt_inv2_k")
        .unwrap();
    assert_eq!(two.params[k], 4.0);
    // A logistic start stays logistic, and the models auto tries follow it.
    let logistic = parse(&format!("{head}[atmosphere.params]\nk_s = 1e-4\n")).unwrap();
    assert_eq!(logistic.field.model.label(), "logistic");
    assert_eq!(logistic.auto.len(), 3);
    // A saved solution of another model switches to it by its names.
    let mut switched = logistic.clone();
    let saved: BTreeMap<String, f64> =
        [("dt_inv_k".to_string(), 3.0), ("h_inv_m".into(), 40.0)].into();
    switched.set_params(&saved, "solution.json").unwrap();
    assert_eq!(switched.field.model.label(), "standard");
    // Errors name the line and the key.
    let e = parse(&format!("{head}[atmosphere.params]\nnope = 1.0\n")).unwrap_err();
    assert_eq!(
        (e.line, e.field.as_str()),
        (10, "atmosphere.params.nope"),
        "{e}"
    );
    assert!(e.message.contains("not a parameter of any model"), "{e}");
    let e = parse(&format!(
        "{head}[atmosphere.params]\nk_s = 1e-4\ndt_inv_k = 2.0\n"
    ))
    .unwrap_err();
    assert!(e.message.contains("no one model"), "{e}");
    let e = parse(&format!("{head}[solver]\nfree = [\"k_s\"]\n")).unwrap_err();
    assert_eq!((e.line, e.field.as_str()), (10, "solver.free"), "{e}");
    let e = parse(&format!("{head}inversions = 2\n")).unwrap_err();
    assert_eq!(e.field, "atmosphere.inversions", "{e}");
    // The standard model takes one or two inversions.
    let std = head.replace("\"auto\"", "\"standard\"");
    assert!(parse(&format!("{std}inversions = 3\n")).is_err());
    assert_eq!(
        parse(&format!("{std}inversions = 2\n"))
            .unwrap()
            .params
            .len(),
        11
    );
}
