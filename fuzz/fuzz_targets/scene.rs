//! Any bytes as a scene file: parsing must give a scene or an error, never a panic; a scene
//! that parses must solve (briefly), be diagnosed, trace and render a tiny frame without a
//! panic, a hang or a NaN in its parameters.
#![no_main]

use libfuzzer_sys::fuzz_target;
use mirage_core::diagnostics::diagnose;
use mirage_core::scene::Scene;
use mirage_core::solver::solve;
use mirage_render::render::{Aovs, Renderer};
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    // Relative paths (profile CSVs, meshes) resolve against the examples.
    let examples = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples");
    let Ok(mut scene) = Scene::parse(text, "fuzz.toml", &examples) else {
        return;
    };
    scene.solver.time_limit_ms = scene.solver.time_limit_ms.min(50.0);
    scene.solver.starts = scene.solver.starts.min(4);
    let problem = scene.problem();
    if let Ok(solution) = solve(problem.clone(), &scene.params, &scene.solver) {
        assert!(solution.state.params.iter().all(|p| p.is_finite()));
        let names: Vec<Option<String>> = scene.pairs.iter().map(|p| p.name.clone()).collect();
        diagnose(
            &problem,
            &scene.camera,
            &names,
            &solution.state,
            &scene.solver,
        );
    }
    for i in 0..problem.pairs.len() {
        let _ = problem.trace_pair::<f64>(&scene.params, i);
    }
    if let Ok(world) = mirage_render::scene_world::world(&scene) {
        let mut camera = scene.camera;
        (camera.width, camera.height) = (8, 6);
        Renderer::of_scene(&world, &scene, camera, false).render(Aovs::default(), &|_| {});
    }
});
