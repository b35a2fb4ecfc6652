//! The solvability suite's fixed-seed part: scenes solvable by construction
//! ([`mirage_core::suite`]) solved from the model's defaults, judged by an independent
//! retrace. The 500-scene benchmark is `examples/solve-suite.rs`.

use mirage_core::diagnostics::diagnose;
use mirage_core::solver::{SolveOptions, Termination, solve};
use mirage_core::suite::{Case, Family, suite, suite_of};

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
fn the_same_scene_gives_the_same_answer() {
    let options = SolveOptions::default();
    // A case the caller's start does not solve, so the parallel multi-start decides it.
    for case in suite(FIRST_SEED, 20) {
        let a = solve(case.problem.clone(), &case.start, &options).expect("valid start");
        if a.state.starts < 3 {
            continue;
        }
        let b = solve(case.problem.clone(), &case.start, &options).expect("valid start");
        assert_eq!(a.state.params, b.state.params, "seed {}", case.seed);
        assert_eq!(a.state.starts, b.state.starts);
        return;
    }
    panic!("no case among the first 20 needed the multi-start");
}
