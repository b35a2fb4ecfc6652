//! The solvability suite: solves hundreds of scenes that are solvable by construction
//! ([`mirage_core::suite`]) and prints the share met within `tolerance_m`, how many were
//! called infeasible, and solve-time percentiles per pair count, per family and per solver,
//! plus the re-solve after a 5 cm drag ([`Case::dragged`]) warm from the solution found.
//!
//! `cargo run --release -p mirage-core --example solve-suite -- [--count N] [--seed S]
//! [--solver lm|bobyqa|both] [--limits on|off|both] [--family NAME] [--write DIR]
//! [--slowest N] [--repeat N]` (defaults: 500 cases from seed 0, `lm`, the plausibility limits on as in a
//! scene, families drawn from [`Family::ALL`]; `--family standard-sea` draws that family
//! only). With the limits on, a scene counts as met only where the field found is
//! plausible too; either way the table counts the plausible solutions.
//! `--write` also saves every case as a scene file, `DIR/case-SEED.toml`, for `mirage solve`;
//! `--slowest N` lists the N slowest solves with their starts and evaluations;
//! `--repeat N` times each solve N times and keeps the fastest (on a shared machine the
//! other work only ever slows a solve down). The evaluations' line is the same on any
//! machine: the measure to compare changes by where the timings are noisy.

use mirage_core::diagnostics::diagnose;
use mirage_core::solver::{Method, SolveOptions, solve};
use mirage_core::suite::{Case, Family, suite, suite_of};
use std::collections::BTreeMap;
use std::time::Instant;

struct Outcome {
    pairs: usize,
    family: Family,
    met: bool,
    plausible: bool,
    infeasible: bool,
    ms: f64,
    worst_m: f64,
    drag_ms: Option<f64>,
    drag_met: bool,
    starts: usize,
    evaluations: usize,
}

fn run(case: &Case, options: &SolveOptions, limits: bool, repeat: usize) -> Outcome {
    let mut case = case.clone();
    if !limits {
        case.problem.limits = None;
    }
    let case = &case;
    // The solve is deterministic: its repeats give the same answer, and the fastest is the
    // least disturbed by the machine's other work.
    let mut ms = f64::INFINITY;
    let mut sol = None;
    for _ in 0..repeat.max(1) {
        let t0 = Instant::now();
        sol = Some(solve(case.problem.clone(), &case.start, options));
        ms = ms.min(t0.elapsed().as_secs_f64() * 1e3);
    }
    let state = sol
        .expect("at least one solve")
        .map(|s| s.state)
        .expect("suite cases start from valid parameters");
    let params = state.params.clone();
    let (starts, evaluations) = (state.starts, state.evaluations);
    // Met is judged by an independent retrace, not by the solver's own report.
    let worst_m = case
        .problem
        .distances(&params)
        .map(|d| d.into_iter().fold(0.0, f64::max))
        .unwrap_or(f64::INFINITY);
    let plausible = mirage_core::physical::read(
        &case.problem.field,
        &params,
        &case.problem.air,
        case.problem.path_top(),
        &Default::default(),
        limits,
    )
    .plausible;
    let met = worst_m <= options.tolerance_m && (plausible || !limits);
    let infeasible = !met && {
        let d = diagnose(&case.problem, &case.camera, &[], &state, options);
        !d.unreachable.is_empty() || !d.conflicts.is_empty()
    };
    let (mut drag_ms, mut drag_met) = (None, false);
    if met && let Some(dragged) = case.dragged() {
        let t0 = Instant::now();
        let sol = solve(dragged.clone(), &params, options);
        drag_ms = Some(t0.elapsed().as_secs_f64() * 1e3);
        drag_met = sol.is_ok_and(|s| {
            dragged
                .distances(&s.state.params)
                .is_ok_and(|d| d.iter().all(|&d| d <= options.tolerance_m))
        });
    }
    Outcome {
        pairs: case.problem.pairs.len(),
        family: case.family,
        met,
        plausible,
        infeasible,
        ms,
        worst_m,
        drag_ms,
        drag_met,
        starts,
        evaluations,
    }
}

fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    sorted[((q * (sorted.len() - 1) as f64).round() as usize).min(sorted.len() - 1)]
}

fn row(label: &str, outcomes: &[&Outcome]) {
    let mut ms: Vec<f64> = outcomes.iter().map(|o| o.ms).collect();
    ms.sort_by(f64::total_cmp);
    let met = outcomes.iter().filter(|o| o.met).count();
    let plausible = outcomes.iter().filter(|o| o.plausible).count();
    let infeasible = outcomes.iter().filter(|o| o.infeasible).count();
    println!(
        "| {label} | {} | {met} ({:.1} %) | {plausible} | {infeasible} | {:.2} ms | {:.2} ms | {:.2} ms |",
        outcomes.len(),
        100.0 * met as f64 / outcomes.len().max(1) as f64,
        percentile(&ms, 0.5),
        percentile(&ms, 0.95),
        ms.last().copied().unwrap_or(f64::NAN),
    );
}

fn main() {
    let mut args = std::env::args().skip(1);
    let (mut count, mut seed, mut methods, mut write) = (500, 0u64, vec![Method::Lm], None);
    let (mut family, mut slowest, mut limits, mut repeat) = (None, 0, vec![true], 1);
    while let Some(a) = args.next() {
        let mut value = || args.next().expect("a value after the flag");
        match a.as_str() {
            "--count" => count = value().parse().expect("--count N"),
            "--seed" => seed = value().parse().expect("--seed S"),
            "--solver" => {
                methods = match value().as_str() {
                    "lm" => vec![Method::Lm],
                    "bobyqa" => vec![Method::Bobyqa],
                    "both" => vec![Method::Lm, Method::Bobyqa],
                    other => panic!("unknown solver {other}"),
                }
            }
            "--limits" => {
                limits = match value().as_str() {
                    "on" => vec![true],
                    "off" => vec![false],
                    "both" => vec![true, false],
                    other => panic!("unknown --limits {other}"),
                }
            }
            "--repeat" => repeat = value().parse().expect("--repeat N"),
            "--slowest" => slowest = value().parse().expect("--slowest N"),
            "--write" => write = Some(std::path::PathBuf::from(value())),
            "--family" => {
                let name = value();
                family = Some(
                    Family::from_name(&name).unwrap_or_else(|| panic!("unknown family {name}")),
                );
            }
            other => panic!("unknown argument {other}"),
        }
    }
    let t0 = Instant::now();
    let cases = match family {
        Some(f) => suite_of(f, seed, count),
        None => suite(seed, count),
    };
    eprintln!(
        "{} cases from seed {seed} in {:.1} s",
        cases.len(),
        t0.elapsed().as_secs_f64()
    );
    if let Some(dir) = &write {
        std::fs::create_dir_all(dir).expect("create the --write folder");
        for c in &cases {
            std::fs::write(dir.join(format!("case-{}.toml", c.seed)), c.to_toml())
                .expect("write a case");
        }
    }
    for (method, limits) in methods
        .iter()
        .flat_map(|&m| limits.iter().map(move |&l| (m, l)))
    {
        let options = SolveOptions {
            method,
            plausible: limits,
            ..SolveOptions::default()
        };
        let outcomes: Vec<Outcome> = cases
            .iter()
            .map(|c| run(c, &options, limits, repeat))
            .collect();
        println!(
            "\nsolver {method:?}, limits {}, {} cases from seed {seed}\n",
            if limits { "on" } else { "off" },
            cases.len()
        );
        println!(
            "| scenes | count | met ≤ 1 mm | plausible | called infeasible | median | p95 | max |"
        );
        println!("|---|---|---|---|---|---|---|---|");
        row("all", &outcomes.iter().collect::<Vec<_>>());
        let mut by_pairs: BTreeMap<usize, Vec<&Outcome>> = BTreeMap::new();
        let mut by_family: BTreeMap<Family, Vec<&Outcome>> = BTreeMap::new();
        for o in &outcomes {
            by_pairs.entry(o.pairs).or_default().push(o);
            by_family.entry(o.family).or_default().push(o);
        }
        for (k, v) in &by_pairs {
            row(&format!("{k} pair{}", if *k == 1 { "" } else { "s" }), v);
        }
        for (f, v) in &by_family {
            row(f.name(), v);
        }
        let mut drag: Vec<f64> = outcomes.iter().filter_map(|o| o.drag_ms).collect();
        drag.sort_by(f64::total_cmp);
        let drag_met = outcomes.iter().filter(|o| o.drag_met).count();
        println!(
            "\nre-solve after a 5 cm drag: {} scenes, {drag_met} met; median {:.2} ms, p95 {:.2} ms, max {:.2} ms",
            drag.len(),
            percentile(&drag, 0.5),
            percentile(&drag, 0.95),
            drag.last().copied().unwrap_or(f64::NAN)
        );
        // The machine-independent measure: the same on any machine and under any load.
        let mut evaluations: Vec<f64> = outcomes.iter().map(|o| o.evaluations as f64).collect();
        evaluations.sort_by(f64::total_cmp);
        println!(
            "evaluations (traces of every pair, by value or with derivatives): median {}, p95 {}, max {}, sum {}",
            percentile(&evaluations, 0.5),
            percentile(&evaluations, 0.95),
            evaluations.last().copied().unwrap_or(f64::NAN),
            evaluations.iter().sum::<f64>()
        );
        let mut order: Vec<usize> = (0..outcomes.len()).collect();
        order.sort_by(|&a, &b| outcomes[b].ms.total_cmp(&outcomes[a].ms));
        for &k in order.iter().take(slowest) {
            let o = &outcomes[k];
            println!(
                "slow: seed {} {} {} pairs {:.1} ms, {} starts, {} evaluations, worst {:.1e} m",
                cases[k].seed,
                o.family.name(),
                o.pairs,
                o.ms,
                o.starts,
                o.evaluations,
                o.worst_m
            );
        }
        let misses: Vec<String> = cases
            .iter()
            .zip(&outcomes)
            .filter(|(_, o)| !o.met)
            .map(|(c, o)| format!("{}:{}:{:.2e}", c.seed, c.family.name(), o.worst_m))
            .collect();
        if !misses.is_empty() {
            println!("missed (seed:family:worst miss m): {}", misses.join(" "));
        }
    }
}
