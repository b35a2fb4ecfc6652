//! Solve and trace timings: 1–4 pairs on a superior and an inferior scene, each solver,
//! cold from the scene's start and warm after a 5 cm drag, and the time of one light path.
//!
//! Run: `cargo bench -p mirage-core --bench solve`; `scripts/bench-table.py` prints the
//! medians as the README's table.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use mirage_core::real::Dual;
use mirage_core::scene::Scene;
use mirage_core::solver::{Method, Problem, SolveOptions, solve};
use std::hint::black_box;
use std::path::Path;

fn scene(name: &str, text: &str) -> Scene {
    Scene::parse(text, name, Path::new(".")).expect("benchmark scenes are valid")
}

fn scenes() -> [(&'static str, Scene); 2] {
    [
        (
            "superior",
            scene(
                "sea-looming.toml",
                include_str!("../../../examples/sea-looming.toml"),
            ),
        ),
        (
            "inferior",
            scene(
                "road-inferior-tight.toml",
                include_str!("../../../examples/road-inferior-tight.toml"),
            ),
        ),
    ]
}

fn subset(scene: &Scene, k: usize) -> Problem {
    scene.problem().with_pairs(&(0..k).collect::<Vec<_>>())
}

fn bench_solve(c: &mut Criterion) {
    let mut group = c.benchmark_group("solve");
    group.sample_size(20);
    for (label, scene) in scenes() {
        for method in [Method::Lm, Method::Bobyqa] {
            let options = SolveOptions {
                method,
                ..scene.solver
            };
            for k in 1..=4 {
                let problem = subset(&scene, k);
                let check = solve(problem.clone(), &scene.params, &options).expect("solvable");
                eprintln!(
                    "{label}/{method:?}/{k}: max residual {:.2e} m after {} evaluations",
                    check.state.max_distance_m(),
                    check.state.evaluations
                );
                group.bench_with_input(
                    BenchmarkId::new(format!("{label}/{method:?}"), k),
                    &problem,
                    |b, problem| {
                        b.iter(|| {
                            solve(black_box(problem.clone()), &scene.params, &options)
                                .expect("solvable")
                        })
                    },
                );
            }
        }
    }
    group.finish();
}

/// The editor's case: a destination dragged 5 cm, re-solved from the current solution.
fn bench_drag(c: &mut Criterion) {
    let mut group = c.benchmark_group("resolve_after_drag");
    for (label, scene) in scenes() {
        let problem = scene.problem();
        let solved = solve(problem.clone(), &scene.params, &scene.solver).expect("solvable");
        let mut dragged = problem.clone();
        dragged.pairs[0].destination[1] += 0.05;
        let check = solve(dragged.clone(), &solved.state.params, &scene.solver).expect("solvable");
        eprintln!(
            "drag {label}: max residual {:.2e} m after {} evaluations",
            check.state.max_distance_m(),
            check.state.evaluations
        );
        group.bench_function(BenchmarkId::new(format!("{label}/Lm"), 4), |b| {
            b.iter(|| {
                solve(
                    black_box(dragged.clone()),
                    &solved.state.params,
                    &scene.solver,
                )
                .expect("solvable")
            })
        });
    }
    group.finish();
}

fn bench_trace(c: &mut Criterion) {
    let mut group = c.benchmark_group("trace_path");
    for (label, scene) in scenes() {
        let problem = scene.problem();
        let params = solve(problem.clone(), &scene.params, &scene.solver)
            .expect("solvable")
            .state
            .params;
        group.bench_function(format!("{label}/f64"), |b| {
            b.iter(|| {
                problem
                    .trace_pair::<f64>(black_box(&params), 0)
                    .expect("traces")
            })
        });
        let pd: Vec<Dual> = params
            .iter()
            .enumerate()
            .map(|(i, &v)| Dual::from_re(v).derivative(i))
            .collect();
        group.bench_function(format!("{label}/dual8"), |b| {
            b.iter(|| {
                problem
                    .trace_pair::<Dual>(black_box(&pd), 0)
                    .expect("traces")
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_solve, bench_drag, bench_trace);
criterion_main!(benches);
