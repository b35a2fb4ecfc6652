//! The directives suite: the iconic mirages an artist asks for ([`mirage_core::directives`]),
//! each drawn from a known plausible field, solved by a default solve from the model's
//! defaults and judged by an independent retrace in the camera's pixels (0.25 px, a
//! scene's default) with the field plausible.
//!
//! `cargo run --release -p mirage-core --example directives-suite -- [--count N] [--seed S]
//! [--kind NAME] [--write DIR] [--repeat N]` (defaults: 20 directives of every kind from
//! seed 0). Prints, per kind, the share met, solve-time percentiles and evaluations (the
//! figure that does not depend on the machine), and each unmet directive's worst miss.
//! `--write` saves each directive as the scene file an artist would write,
//! `DIR/KIND-SEED.toml`, for `mirage solve`.

use mirage_core::directives::{Directive, Kind, directive, suite};
use mirage_core::solver::{SolveOptions, TOLERANCE_PX, solve};
use std::time::Instant;

struct Outcome {
    kind: Kind,
    seed: u64,
    met: bool,
    worst_px: f64,
    ms: f64,
    evaluations: usize,
    starts: usize,
}

fn run(d: &Directive, repeat: usize) -> Outcome {
    let options = SolveOptions {
        tolerance_m: f64::INFINITY,
        tolerance_px: Some(TOLERANCE_PX),
        ..SolveOptions::default()
    }
    .working(&d.camera, &d.problem.pairs);
    let mut ms = f64::INFINITY;
    let mut sol = None;
    for _ in 0..repeat.max(1) {
        let t0 = Instant::now();
        sol = Some(solve(d.problem.clone(), &d.start, &options));
        ms = ms.min(t0.elapsed().as_secs_f64() * 1e3);
    }
    let state = sol
        .expect("one solve")
        .expect("directives start from valid parameters")
        .state;
    let focal = d.camera.focal_px();
    let worst_px = d
        .problem
        .distances(&state.params)
        .map(|dist| {
            (dist.iter().zip(&d.problem.pairs))
                .map(|(m, p)| focal * m / (p.source() - d.problem.camera).norm())
                .fold(0.0, f64::max)
        })
        .unwrap_or(f64::INFINITY);
    let plausible = d.problem.violation(&state.params) <= 0.0;
    Outcome {
        kind: d.kind,
        seed: d.seed,
        met: worst_px <= TOLERANCE_PX && plausible,
        worst_px,
        ms,
        evaluations: state.evaluations,
        starts: state.starts,
    }
}

fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    sorted[((q * (sorted.len() - 1) as f64).round() as usize).min(sorted.len() - 1)]
}

fn row(label: &str, outcomes: &[&Outcome]) {
    let sorted = |f: &dyn Fn(&Outcome) -> f64| {
        let mut v: Vec<f64> = outcomes.iter().map(|o| f(o)).collect();
        v.sort_by(f64::total_cmp);
        v
    };
    let ms = sorted(&|o| o.ms);
    let ev = sorted(&|o| o.evaluations as f64);
    let met = outcomes.iter().filter(|o| o.met).count();
    println!(
        "| {label} | {} | {met} ({:.0} %) | {:.2} ms | {:.2} ms | {:.2} ms | {:.0} | {:.0} |",
        outcomes.len(),
        100.0 * met as f64 / outcomes.len().max(1) as f64,
        percentile(&ms, 0.5),
        percentile(&ms, 0.95),
        ms.last().copied().unwrap_or(f64::NAN),
        percentile(&ev, 0.5),
        percentile(&ev, 0.95),
    );
}

fn main() {
    let mut args = std::env::args().skip(1);
    let (mut count, mut seed, mut kind, mut write, mut repeat) = (20, 0u64, None, None, 1);
    while let Some(a) = args.next() {
        let mut value = || args.next().expect("a value after the flag");
        match a.as_str() {
            "--count" => count = value().parse().expect("--count N"),
            "--seed" => seed = value().parse().expect("--seed S"),
            "--repeat" => repeat = value().parse().expect("--repeat N"),
            "--write" => write = Some(std::path::PathBuf::from(value())),
            "--kind" => {
                let name = value();
                kind =
                    Some(Kind::from_name(&name).unwrap_or_else(|| panic!("unknown kind {name}")));
            }
            other => panic!("unknown argument {other}"),
        }
    }
    let t0 = Instant::now();
    let directives: Vec<Directive> = match kind {
        Some(k) => (seed..seed + 4 * count as u64)
            .filter_map(|s| directive(s, k))
            .take(count)
            .collect(),
        None => suite(seed, count),
    };
    eprintln!(
        "{} directives from seed {seed} in {:.1} s",
        directives.len(),
        t0.elapsed().as_secs_f64()
    );
    if let Some(dir) = &write {
        std::fs::create_dir_all(dir).expect("create the --write folder");
        for d in &directives {
            let name = format!("{}-{}.toml", d.kind.name(), d.seed);
            std::fs::write(dir.join(name), d.to_toml()).expect("write a directive");
        }
    }
    let outcomes: Vec<Outcome> = directives.iter().map(|d| run(d, repeat)).collect();
    println!(
        "\n| directive | count | met ≤ 0.25 px | median | p95 | max | evaluations median | p95 |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    row("all", &outcomes.iter().collect::<Vec<_>>());
    for k in Kind::ALL {
        let of: Vec<&Outcome> = outcomes.iter().filter(|o| o.kind == k).collect();
        if !of.is_empty() {
            row(k.name(), &of);
        }
    }
    for o in outcomes.iter().filter(|o| !o.met) {
        println!(
            "unmet: {} seed {}: worst {:.3} px after {} starts, {} evaluations",
            o.kind.name(),
            o.seed,
            o.worst_px,
            o.starts,
            o.evaluations
        );
    }
}
