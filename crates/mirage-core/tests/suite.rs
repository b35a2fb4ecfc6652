//! The solvability suite's fixed-seed part: scenes solvable by construction
//! ([`mirage_core::suite`]) solved from the model's defaults, judged by an independent
//! retrace. The 500-scene benchmark is `examples/solve-suite.rs`.

use mirage_core::diagnostics::diagnose;
use mirage_core::solver::{SolveOptions, Termination, solve};
use mirage_core::suite::suite;

/// Seeds 1000…: not the seeds the benchmark's table starts from.
const FIRST_SEED: u64 = 1000;
const CASES: usize = 50;

#[test]
fn fixed_seed_scenes_are_met_and_never_called_infeasible() {
    let options = SolveOptions::default();
    let cases = suite(FIRST_SEED, CASES);
    assert_eq!(cases.len(), CASES);
    let mut missed = Vec::new();
    for case in &cases {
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
    // Measured share on these seeds: see README's solver table for the 500-scene figure.
    assert!(
        missed.len() <= 2,
        "missed {} of {CASES}: {missed:?}",
        missed.len()
    );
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
