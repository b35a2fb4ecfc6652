//! Seeded mutations of the example scenes through `mirage solve` and `mirage trace`: whatever
//! the input, the binary ends with exit code 0, 2 or 3 — never a panic (101), a signal or a
//! hang. Numbers are swapped for extremes (±1e308, 0, −1, NaN, ∞, 1e−300, huge integers),
//! lines deleted or duplicated.

use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const EXTREMES: [&str; 10] = [
    "1e308",
    "-1e308",
    "0",
    "-1",
    "nan",
    "inf",
    "1e-300",
    "123456789012",
    "0.5",
    "-0.0",
];

/// Byte ranges of the numbers in `text`.
fn numbers(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts = b[i].is_ascii_digit()
            && (i == 0 || !b[i - 1].is_ascii_alphanumeric() && b[i - 1] != b'_');
        if starts {
            let s = if i > 0 && b[i - 1] == b'-' { i - 1 } else { i };
            let mut e = i;
            while e < b.len() && (b[e].is_ascii_digit() || b"._eE-+".contains(&b[e])) {
                e += 1;
            }
            out.push((s, e));
            i = e;
        } else {
            i += 1;
        }
    }
    out
}

fn mutate(text: &str, rng: &mut Pcg64) -> String {
    let mut t = text.to_string();
    for _ in 0..rng.random_range(1..=3) {
        match rng.random_range(0..10) {
            0 => {
                let lines: Vec<&str> = t.lines().collect();
                let k = rng.random_range(0..lines.len());
                t = lines
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| *i != k)
                    .map(|(_, l)| *l)
                    .collect::<Vec<_>>()
                    .join("\n");
            }
            1 => {
                let lines: Vec<&str> = t.lines().collect();
                let k = rng.random_range(0..lines.len());
                let mut v: Vec<&str> = lines.clone();
                v.insert(k, lines[k]);
                t = v.join("\n");
            }
            _ => {
                let nums = numbers(&t);
                if nums.is_empty() {
                    continue;
                }
                let (s, e) = nums[rng.random_range(0..nums.len())];
                let with = EXTREMES[rng.random_range(0..EXTREMES.len())];
                t.replace_range(s..e, with);
            }
        }
    }
    t
}

/// Runs `mirage` with `args`; `None` when it had to be killed after `limit`.
fn run(args: &[&str], limit: Duration) -> Option<i32> {
    let mut child = Command::new(env!("CARGO_BIN_EXE_mirage"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return Some(status.code().unwrap_or(-1));
        }
        if t0.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            return None;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

#[test]
fn mutated_examples_end_with_exit_0_2_or_3() {
    let examples = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let dir = tempfile::tempdir().unwrap();
    // The profile example reads its CSV relative to the scene.
    std::fs::copy(
        examples.join("plume-sounding.csv"),
        dir.path().join("plume-sounding.csv"),
    )
    .unwrap();
    let mut names: Vec<String> = std::fs::read_dir(&examples)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".toml"))
        .collect();
    names.sort();
    let mut rng = Pcg64::seed_from_u64(9);
    let mut bad = Vec::new();
    let mut codes = std::collections::BTreeMap::new();
    for round in 0..240 {
        let name = &names[round % names.len()];
        let text = std::fs::read_to_string(examples.join(name)).unwrap();
        let mutated = mutate(&text, &mut rng);
        let path = dir.path().join(format!("m{round}.toml"));
        std::fs::write(&path, &mutated).unwrap();
        let p = path.to_str().unwrap();
        let out = dir.path().join(format!("m{round}.json"));
        for args in [
            vec!["solve", p, "--json", "--time-limit-ms", "100"],
            vec!["trace", p, "--out", out.to_str().unwrap()],
        ] {
            let code = run(&args, Duration::from_secs(20));
            *codes.entry(code).or_insert(0) += 1;
            if !matches!(code, Some(0 | 2 | 3)) {
                bad.push(format!(
                    "{args:?} on {name} mutated as:\n{mutated}\n→ {code:?}"
                ));
            }
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n\n"));
    // The mutations reach both the validation (2) and the solver (0 or 3).
    assert!(codes.get(&Some(2)).is_some_and(|&n| n > 20), "{codes:?}");
    assert!(
        codes.get(&Some(0)).copied().unwrap_or(0) + codes.get(&Some(3)).copied().unwrap_or(0) > 20,
        "{codes:?}"
    );
    eprintln!("exit codes: {codes:?}");
}
