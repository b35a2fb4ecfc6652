//! The same scene gives the same answer: a hard solve (every start tried, the search ends
//! on its work budget) repeated, under load and on one thread.

use crate::common::{code, examples, mirage};
use std::process::{Child, Command};

/// The solve's JSON without its timing, the one figure that may differ between runs.
fn answer(stdout: &[u8]) -> serde_json::Value {
    let mut v: serde_json::Value = serde_json::from_slice(stdout).expect("JSON");
    v.as_object_mut().expect("an object").remove("solve_ms");
    v
}

/// A process per core spinning until killed.
fn spinners() -> Vec<Child> {
    let cores = std::thread::available_parallelism().map_or(2, |n| n.get());
    (0..cores)
        .map(|_| {
            Command::new("sh")
                .args(["-c", "while :; do :; done"])
                .spawn()
                .expect("sh runs")
        })
        .collect()
}

#[test]
fn ten_runs_of_a_hard_scene_give_identical_json_under_load_and_on_one_thread() {
    // The default budget: 256 starts, about 2 s of a quiet core's time, more than
    // twice that under load.
    let scene = examples().join("sea-lighthouse.toml");
    let scene = scene.to_str().unwrap();
    let args = ["solve", scene, "--json"];
    let mut answers = Vec::new();
    for run in 0..10 {
        let o = match run {
            // Every core busy with another process.
            3 | 6 => {
                let mut busy = spinners();
                let o = mirage(&args);
                for b in &mut busy {
                    let _ = b.kill();
                    let _ = b.wait();
                }
                o
            }
            // One thread.
            8 => Command::new(env!("CARGO_BIN_EXE_mirage"))
                .args(args)
                .env("RAYON_NUM_THREADS", "1")
                .output()
                .unwrap(),
            _ => mirage(&args),
        };
        assert_eq!(code(&o), 3, "{}", String::from_utf8_lossy(&o.stderr));
        answers.push(answer(&o.stdout));
    }
    let first = &answers[0];
    // The hard scene uses its whole work budget: the clock ended nothing.
    assert_eq!(first["stopped_by"], "work");
    assert_eq!(first["starts"], 256);
    assert!(first["evaluations"].as_u64().unwrap() > 100);
    for (run, a) in answers.iter().enumerate() {
        assert_eq!(a, first, "run {run} differs from the first");
    }
}

#[test]
fn the_safety_net_says_when_it_ended_the_work() {
    let o = mirage(&[
        "solve",
        examples().join("sea-lighthouse.toml").to_str().unwrap(),
        "--time-limit-ms",
        "50",
    ]);
    assert_eq!(code(&o), 3);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("safety net"), "{text}");
    let o = mirage(&[
        "solve",
        examples().join("sea-lighthouse.toml").to_str().unwrap(),
        "--time-limit-ms",
        "300",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["stopped_by"], "time");
    assert_eq!(v["termination"], "time_limit");
}
