//! The solvability suite's fixed-seed part: scenes solvable by construction
//! ([`mirage_core::suite`]) solved from the model's defaults, judged by an independent
//! retrace. The 500-scene benchmark is `examples/solve-suite.rs`.

use mirage_core::diagnostics::diagnose;
use mirage_core::solver::{SolveOptions, Termination, solve};
use mirage_core::suite::{Case, Family, suite, suite_of};
use std::path::Path;

/// Seeds 1000…: not the seeds the benchmark's table starts from.
const FIRST_SEED: u64 = 1000;
const CASES: usize = 50;

#[test]
fn fixed_seed_scenes_are_met_and_never_called_infeasible() {
    let cases = suite(FIRST_SEED, CASES);
    assert_eq!(cases.len(), CASES);
    let missed = misses(&cases);
    // Measured share on these seeds: see docs/solver.md for the 500-scene figure.
    assert!(
        missed.len() <= 2,
        "missed {} of {CASES}: {missed:?}",
        missed.len()
    );
}

#[test]
fn standard_atmosphere_inversions_over_the_sphere_are_designed() {
    let cases = suite_of(Family::StandardSea, FIRST_SEED, 20);
    assert_eq!(cases.len(), 20);
    assert!(
        cases
            .iter()
            .all(|c| c.problem.field.earth != Default::default())
    );
    let missed = misses(&cases);
    // 19 of these 20 met when measured; the miss is a 4-pair case at the 2 s budget.
    assert!(missed.len() <= 1, "missed {missed:?}");
}

/// Solves every case from its start; the cases missed, as `(seed, worst miss m)`, after
/// checking that none of them was called infeasible.
fn misses(cases: &[Case]) -> Vec<(u64, f64)> {
    let options = SolveOptions::default();
    let mut missed = Vec::new();
    for case in cases {
        let sol = solve(case.problem.clone(), &case.start, &options).expect("valid start");
        let worst = case
            .problem
            .distances(&sol.state.params)
            .expect("the solution traces")
            .into_iter()
            .fold(0.0, f64::max);
        assert!(sol.state.params.iter().all(|v| v.is_finite()));
        if worst > options.tolerance_m {
            let d = diagnose(&case.problem, &case.camera, &[], &sol.state, &options);
            assert!(
                d.unreachable.is_empty() && d.conflicts.is_empty(),
                "seed {} is solvable by construction but was called infeasible: {:?}",
                case.seed,
                d.messages
            );
            assert_eq!(
                d.unresolved.len(),
                d.pairs.iter().filter(|p| !p.met).count()
            );
            assert!(
                d.messages.iter().all(|m| m.starts_with("no `")),
                "{:?}",
                d.messages
            );
            missed.push((case.seed, worst));
        } else {
            assert_ne!(sol.termination, Termination::TimeLimit);
        }
    }
    missed
}

#[test]
fn the_same_scene_gives_the_same_answer_on_any_number_of_threads() {
    let options = SolveOptions::default();
    let on = |threads: usize, case: &Case| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("a thread pool");
        pool.install(|| solve(case.problem.clone(), &case.start, &options))
            .expect("valid start")
    };
    // Cases whose batches of generated starts decide them, their runs in parallel: the
    // field, and the work counted to find it, do not depend on the threads they ran on.
    let mut checked = 0;
    for case in suite(FIRST_SEED, 100) {
        let a = on(1, &case);
        if a.state.starts < 2 + mirage_core::solver::BATCH {
            continue;
        }
        for threads in [2, 5] {
            let b = on(threads, &case);
            assert_eq!(a.state.params, b.state.params, "seed {}", case.seed);
            assert_eq!(a.state.distances_m, b.state.distances_m);
            assert_eq!(
                (a.state.starts, a.state.evaluations, a.state.iterations),
                (b.state.starts, b.state.evaluations, b.state.iterations),
                "seed {} on {threads} threads",
                case.seed
            );
        }
        checked += 1;
    }
    assert!(
        checked >= 3,
        "{checked} of 100 cases needed a batch of generated starts"
    );
}

#[test]
fn least_change_moves_a_dragged_field_less_than_a_free_solve() {
    // Each case solved, then re-solved after its 5 cm drag from that solution, with the
    // least-change rows and without: the regularized re-solve stays nearer the field the
    // drag started from (in the solver's variables), and both meet the dragged pairs.
    let options = SolveOptions::default();
    let (mut with, mut without, mut compared) = (0.0, 0.0, 0);
    for case in suite(FIRST_SEED, 40) {
        let Some(dragged) = case.dragged() else {
            continue;
        };
        let solved = solve(case.problem.clone(), &case.start, &options).expect("valid start");
        if !solved.state.meets(options.tolerance_m) {
            continue;
        }
        let from = &solved.state.params;
        let change = |regularization: f64| {
            let problem = mirage_core::solver::Problem {
                regularization,
                ..dragged.clone()
            };
            let s = solve(problem.clone(), from, &options).expect("valid start");
            let met = problem
                .distances(&s.state.params)
                .expect("traces")
                .iter()
                .all(|&d| d <= options.tolerance_m);
            let (a, b) = (
                problem.to_internal(from),
                problem.to_internal(&s.state.params),
            );
            let moved: f64 = a.iter().zip(&b).map(|(x, y)| (x - y).powi(2)).sum();
            (met, moved.sqrt())
        };
        let (met_r, moved_r) = change(mirage_core::solver::REGULARIZATION);
        let (met_f, moved_f) = change(0.0);
        if !(met_r && met_f) {
            continue;
        }
        with += moved_r;
        without += moved_f;
        compared += 1;
    }
    assert!(compared >= 20, "only {compared} cases compared");
    // The figure docs/solver.md ("Least change") quotes: run with `--nocapture`.
    eprintln!("least change: {with:.2} with the rows, {without:.2} without, {compared} drags");
    assert!(
        with < 0.3 * without,
        "regularized re-solves moved {with:.3} in all, free ones {without:.3}, over {compared} cases"
    );
}

/// The iconic mirages ([`mirage_core::directives`]), two of every kind from seed 100 (not
/// the seeds of docs/solver.md's table), each met within a quarter pixel of its camera in
/// plausible air by a default solve from the model's defaults, judged by a retrace.
#[test]
fn every_kind_of_directive_is_met_within_a_quarter_pixel() {
    use mirage_core::directives::suite as directives;
    use mirage_core::solver::TOLERANCE_PX;
    let all = directives(100, 2);
    assert_eq!(all.len(), 2 * mirage_core::directives::Kind::ALL.len());
    let mut missed = Vec::new();
    for d in &all {
        // As an artist has it: the directive's scene file, solved as `mirage solve` does.
        let text = d.to_toml();
        let scene = mirage_core::scene::Scene::parse(&text, "directive.toml", Path::new("."))
            .unwrap_or_else(|e| panic!("{} seed {}: {e}\n{text}", d.kind.name(), d.seed));
        assert_eq!(scene.solved_pairs().len(), d.problem.pairs.len());
        let solved = mirage_core::report::solve_scene(&scene, "directive", &scene.solver).unwrap();
        // Judged again on the file's own problem, by the pairs' light paths.
        let problem = scene.problem();
        let dist = problem.distances(&solved.params).unwrap();
        let worst_px = (dist.iter().zip(&problem.pairs))
            .map(|(m, p)| d.camera.focal_px() * m / (p.source() - problem.camera).norm())
            .fold(0.0, f64::max);
        let met = worst_px <= TOLERANCE_PX && problem.violation(&solved.params) <= 0.0;
        if !met {
            missed.push((d.kind.name(), d.seed, worst_px));
        }
        assert_eq!(
            solved.report.converged, met,
            "the report against the retrace"
        );
    }
    assert!(missed.is_empty(), "{missed:?}");
}
