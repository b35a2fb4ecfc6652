//! Any bytes as a saved solution's JSON: reading it must give parameters or an error, and
//! parameters applied to the default scene must either be refused or trace every pair without
//! a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use mirage_core::scene::{Scene, params_from_json};
use std::path::Path;

const SCENE: &str = include_str!("../../examples/sea-superior.toml");

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(values) = params_from_json(text, "fuzz.json") else {
        return;
    };
    let Ok(mut scene) = Scene::parse(SCENE, "sea-superior.toml", Path::new(".")) else {
        panic!("the example parses");
    };
    if scene.set_params(&values, "fuzz.json").is_err() {
        return;
    }
    let problem = scene.problem();
    for i in 0..problem.pairs.len() {
        let _ = problem.trace_pair::<f64>(&scene.params, i);
    }
});
