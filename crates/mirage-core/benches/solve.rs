//! Solve and trace timings: 1–4 pairs on a superior and an inferior scene, each solver,
//! cold from the scene's start and warm after a 5 cm drag, and the time of one light path.
//!
//! Run: `cargo bench -p mirage-core --bench solve`; `scripts/bench-table.py` prints the
//! medians as docs/performance.md's table.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use mirage_core::field::{Bump, IndexField, Model};
use mirage_core::path::{Integrator, TraceSettings, trace};
use mirage_core::real::Dual;
use mirage_core::scene::Scene;
use mirage_core::solver::{Lm, Method, Problem, SolveOptions, Solver, solve};
use nalgebra::Vector3;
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
        let solved = solve(problem.clone(), &scene.params, &scene.working()).expect("solvable");
        let mut dragged = problem.clone();
        dragged.pairs[0].destination[1] += 0.05;
        let check =
            solve(dragged.clone(), &solved.state.params, &scene.working()).expect("solvable");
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
        let params = solve(problem.clone(), &scene.params, &scene.working())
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
            .map(|(i, &v)| Dual::constant(v).derivative(i))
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

/// A 10 km superior-mirage path, values only: the reduced planar state at several
/// Dormand–Prince tolerances against the full 3D state (a zero-amplitude bump, exactly zero,
/// makes the field 3D to the tracer) and the reduced spherical state over the round Earth,
/// each with its end-point error against its own 1e-14 trace.
fn bench_long_path(c: &mut Criterion) {
    let mut group = c.benchmark_group("path_10km");
    let planar = IndexField::new(Model::Logistic);
    let mut full = planar.clone();
    full.bumps.push(Bump {
        center: Vector3::new(0.0, 500.0, 5000.0),
        radius_m: 1.0,
        amplitude: 0.0,
    });
    let p = [1.0, 3.0, 0.2, 8.0, 200.0, 1.5, 0.3, 6e-4];
    let mut pb = p.to_vec();
    pb.push(0.0);
    let o = Vector3::new(0.0, 2.0, 0.0);
    let d = Vector3::new(0.0, 0.0008, 1.0);
    let settings = |tolerance| TraceSettings {
        s_max_m: 10_000.0,
        integrator: Integrator::DormandPrince {
            tolerance,
            max_step_m: 500.0,
            max_steps: 1_000_000,
        },
        ..TraceSettings::default()
    };
    let end = |field: &IndexField, p: &[f64], tolerance| {
        trace::<f64>(field, p, &o, &d, &settings(tolerance))
            .expect("traces")
            .samples
            .last()
            .expect("a path has samples")
            .x
    };
    // The same field over the round Earth, in its reduced spherical state.
    let mut sphere = planar.clone();
    sphere.earth = mirage_core::earth::Earth::Sphere {
        radius_m: mirage_core::earth::EARTH_RADIUS_M,
    };
    for (label, field, params) in [
        ("planar", &planar, &p[..]),
        ("3d", &full, &pb[..]),
        ("sphere", &sphere, &p[..]),
    ] {
        let reference = end(field, params, 1e-14);
        for tolerance in [1e-8, 1e-6, 1e-5, 3e-5, 1e-4] {
            eprintln!(
                "10 km {label} tol {tolerance:e}: end error {:.2e} m",
                (end(field, params, tolerance) - reference).norm()
            );
            group.bench_function(format!("{label}/tol{tolerance:e}"), |b| {
                b.iter(|| trace::<f64>(field, black_box(params), &o, &d, &settings(tolerance)))
            });
        }
        // With the derivatives in every free parameter, as the solver's Jacobian traces.
        let dual: Vec<Dual> = params
            .iter()
            .enumerate()
            .map(|(i, &v)| Dual::constant(v).derivative(i.min(7)))
            .collect();
        group.bench_function(format!("{label}/dual8tol1e-8"), |b| {
            b.iter(|| trace::<Dual>(field, black_box(&dual), &o, &d, &settings(1e-8)))
        });
    }
    group.finish();
}

/// A horizontal ray from 2 m through the standard atmosphere over the sphere, to 1000 km
/// of arc (it leaves the air near 150 km up and runs straight on in long steps), and with
/// it the end direction's error against a 1e-13 trace.
fn bench_ray_to_space(c: &mut Criterion) {
    let mut group = c.benchmark_group("ray_to_space");
    let mut field = IndexField::new(Model::Standard(Default::default()));
    field.earth = mirage_core::earth::Earth::Sphere {
        radius_m: mirage_core::earth::EARTH_RADIUS_M,
    };
    let p = field.default_params();
    let o = Vector3::new(0.0, 2.0, 0.0);
    let d = Vector3::new(0.0, 0.0, 1.0);
    let settings = |tolerance| TraceSettings {
        s_max_m: 1_000_000.0,
        integrator: Integrator::DormandPrince {
            tolerance,
            max_step_m: 100_000.0,
            max_steps: 1_000_000,
        },
        ground: true,
        bounds: mirage_core::path::Bounds {
            min: [-3e6; 3],
            max: [3e6; 3],
        },
    };
    let end = |tolerance| {
        let path = trace::<f64>(&field, &p, &o, &d, &settings(tolerance)).expect("traces");
        let last = *path.samples.last().expect("a path has samples");
        (last.tangent(), path.samples.len())
    };
    let (reference, _) = end(1e-13);
    for tolerance in [1e-8, 1e-6] {
        let (t, steps) = end(tolerance);
        eprintln!(
            "to space tol {tolerance:e}: bend {:.3}′, direction error {:.2e} rad, {steps} samples",
            reference.angle(&d).to_degrees() * 60.0,
            t.angle(&reference)
        );
        group.bench_function(format!("tol{tolerance:e}"), |b| {
            b.iter(|| trace::<f64>(&field, black_box(&p), &o, &d, &settings(tolerance)))
        });
    }
    group.finish();
}

/// The same superior-mirage scene solved over the flat and the round Earth.
fn bench_solve_earth(c: &mut Criterion) {
    let mut group = c.benchmark_group("solve_earth");
    group.sample_size(20);
    let (_, flat) = scenes().into_iter().next().expect("two scenes");
    let mut round = flat.clone();
    round.field.earth = mirage_core::earth::Earth::Sphere {
        radius_m: mirage_core::earth::EARTH_RADIUS_M,
    };
    for (label, scene) in [("flat", &flat), ("sphere", &round)] {
        let problem = scene.problem();
        let check = solve(problem.clone(), &scene.params, &scene.working()).expect("solvable");
        eprintln!(
            "{label}: max residual {:.2e} m after {} evaluations, {} iterations, {} starts",
            check.state.max_distance_m(),
            check.state.evaluations,
            check.state.iterations,
            check.state.starts
        );
        group.bench_function(label, |b| {
            b.iter(|| solve(black_box(problem.clone()), &scene.params, &scene.working()))
        });
        // The same work over both Earths: one Levenberg–Marquardt run of ten iterations from
        // the scene's start (the whole solves above differ in their starts and screening).
        let ten = SolveOptions {
            starts: 1,
            max_iterations: 10,
            converge_m: 0.0,
            ..scene.solver
        };
        let ten_iterations = || {
            let mut lm = Lm::new(black_box(problem.clone()), &scene.params, &ten).expect("runs");
            while lm.step().is_none() {}
            lm.state().clone()
        };
        let run = ten_iterations();
        eprintln!(
            "{label}, ten iterations: {} iterations, {} evaluations",
            run.iterations, run.evaluations
        );
        group.bench_function(format!("{label}/ten_iterations"), |b| {
            b.iter(ten_iterations)
        });
    }
    group.finish();
}

criterion_group!(
    benches,
    bench_solve,
    bench_drag,
    bench_trace,
    bench_long_path,
    bench_ray_to_space,
    bench_solve_earth
);
criterion_main!(benches);
