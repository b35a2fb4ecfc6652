//! Sequences over the solvability suite: each case becomes a 48-frame shot whose first
//! non-anchor pair is keyed at every frame, its destination rising 2 cm a frame with its
//! source on the truth's path (so every frame is solvable by construction,
//! [`mirage_core::suite::Case::drifted`]), solved by [`mirage_core::sequence::solve_frames`].
//! Prints how many shots had every frame met, the whole-shot and per-frame solve times
//! (medians and p95 over the suite), and how evenly the field moves: per shot whose field
//! moves (median step over a billionth of the bounds), the largest
//! step of the parameters (each scaled by its bound range, the norm over all) over the
//! median step.
//!
//! With `--keys K` the pair keeps only K of its 48 keys, evenly spaced from the first
//! frame to the last, and is read linearly between them: the frames between keys are
//! in-betweens (their sources between the keys' off the truth's path by as much as the path
//! curves between them).
//!
//! `cargo run --release -p mirage-core --example sequence-suite -- [--count N] [--seed S]
//! [--keys K]` (defaults: 100 shots from seed 0, every frame keyed).

use mirage_core::scene::Scene;
use mirage_core::sequence::{solve_frames, unevenness};
use mirage_core::suite::suite;
use std::path::Path;
use std::time::Instant;

fn arg(name: &str, default: u64) -> u64 {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1)?.parse().ok())
        .unwrap_or(default)
}

fn quantile(v: &mut [f64], q: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

fn main() {
    let (count, seed) = (arg("--count", 100) as usize, arg("--seed", 0));
    let keys = (arg("--keys", 48) as usize).clamp(2, 48);
    let keyed = |f: usize| (0..keys).any(|k| k * 47 / (keys - 1) == f);
    let (mut shot_ms, mut frame_ms, mut ratios) = (Vec::new(), Vec::new(), Vec::new());
    let (mut shots, mut all_met) = (0, 0);
    for case in suite(seed, count) {
        let Some((i, moved)) = case.drifted(47, 0.02) else {
            continue;
        };
        let Ok(mut scene) = Scene::parse(&case.to_toml(), "case.toml", Path::new(".")) else {
            continue;
        };
        let track = &mut scene.motion.pairs[i];
        track.keys = moved
            .iter()
            .enumerate()
            .filter(|&(f, _)| keyed(f))
            .map(|(f, p)| (f as i64 + 1, p.packed()))
            .collect();
        shots += 1;
        let t0 = Instant::now();
        let Ok(frames) = solve_frames(&scene, "shot", 1..=48) else {
            continue;
        };
        shot_ms.push(t0.elapsed().as_secs_f64() * 1e3);
        frame_ms.extend(frames.iter().skip(1).map(|f| f.report.solve_ms));
        all_met += usize::from(frames.iter().all(|f| f.report.converged));
        ratios.extend(unevenness(&scene, &frames));
    }
    println!(
        "{shots} shots of 48 frames, {keys} keys each (from {count} suite cases, seed {seed}); every frame met in {all_met}"
    );
    println!(
        "whole shot: median {:.1} ms, p95 {:.1} ms; a warm-started frame: median {:.2} ms, p95 {:.2} ms",
        quantile(&mut shot_ms, 0.5),
        quantile(&mut shot_ms, 0.95),
        quantile(&mut frame_ms, 0.5),
        quantile(&mut frame_ms, 0.95)
    );
    let within = ratios.iter().filter(|&&r| r <= 3.0).count();
    println!(
        "largest step over median step: median {:.2}, p95 {:.2}; within 3× in {within} of {} shots",
        quantile(&mut ratios, 0.5),
        quantile(&mut ratios, 0.95),
        ratios.len()
    );
}
