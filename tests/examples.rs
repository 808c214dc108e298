//! The library's examples (`examples/`, listed in src/lib.rs) run and say what they show:
//! `cargo test` builds them beside the tests; each is run here as a user would run it.

#![allow(clippy::expect_used, clippy::unwrap_used)]

use std::path::PathBuf;
use std::process::Command;

/// Runs `target/<profile>/examples/NAME` with `args`: its stdout (it must succeed).
fn example(name: &str, args: &[&str]) -> String {
    let exe = std::env::current_exe().unwrap();
    let dir = exe.parent().and_then(|d| d.parent()).unwrap();
    let path: PathBuf = dir.join("examples").join(name);
    let out = Command::new(&path).args(args).output().unwrap_or_else(|e| {
        panic!(
            "{}: {e} (built by a whole `cargo test`, or `cargo build --examples`)",
            path.display()
        )
    });
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "{name}: {}\n{stdout}{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}

/// The `e-…` figures after `key` on every line that has it.
fn figures_after(text: &str, key: &str) -> Vec<f64> {
    text.lines()
        .filter_map(|l| l.split(key).nth(1))
        .map(|rest| {
            let v = rest.trim_start().split([' ', ',', ';']).next().unwrap();
            v.parse()
                .unwrap_or_else(|_| panic!("not a number after {key}: {rest}"))
        })
        .collect()
}

#[test]
fn schedule_cell_prints_every_task_of_the_four_arms() {
    let out = example("schedule_cell", &[]);
    assert!(out.contains("four-arms: makespan"), "{out}");
    for arm in ["a1", "a2", "a3", "a4"] {
        assert!(out.contains(&format!("  {arm} task 0: start")), "{out}");
    }
}

#[test]
fn custom_observer_sees_the_bell_and_the_exact_arrivals() {
    let out = example("custom_observer", &[]);
    let peaks = figures_after(&out, "peak speed");
    assert_eq!(peaks.len(), 2, "{out}");
    assert!(peaks.iter().all(|&v| v > 0.0 && v < 10.0), "{out}");
    // The exact plant in-process: every arrival far inside the 1 µm default tolerance.
    let errors = figures_after(&out, "arrival errors");
    assert!(
        !errors.is_empty() && errors.iter().all(|&e| e < 1e-6),
        "{out}"
    );
}

#[test]
#[cfg(feature = "rapier")]
fn rapier_plant_arrives_on_both_plants() {
    let out = example("rapier_plant", &[]);
    let errors = figures_after(&out, "arrival error");
    assert_eq!(errors.len(), 2, "{out}");
    // docs/rapier.md: case 3 arrives within 1e-13 m on both (sampled coupling).
    assert!(errors.iter().all(|&e| e < 1e-6), "{out}");
    assert!(out.contains("exact") && out.contains("rapier"), "{out}");
}

#[test]
fn small_sweep_runs_three_variants_and_reads_its_table() {
    let dir = std::env::temp_dir().join(format!("kairos-example-sweep-{}", std::process::id()));
    let out = example("small_sweep", &[dir.to_str().unwrap()]);
    assert!(out.contains("3 of 3 variants done"), "{out}");
    let errors = figures_after(&out, "largest arrival error");
    assert_eq!(errors.len(), 3, "{out}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn read_log_recomputes_the_runs_own_summary() {
    let out = example("read_log", &[]);
    assert!(out.contains("/arm/left/state:"), "{out}");
    assert!(
        out.contains("equal to the run's own summary: true"),
        "{out}"
    );
    // Its own demo log ("PATH: N bytes, …" first) is gone once read: no litter.
    let log = out
        .lines()
        .next()
        .and_then(|l| l.split(": ").next())
        .unwrap();
    assert!(log.ends_with("handover.mcap"), "{out}");
    assert!(!std::path::Path::new(log).exists(), "{log} left behind");
}

#[test]
fn model_terms_prints_both_benched_arms_with_a_symmetric_positive_mass_matrix() {
    // What benches/peers/peers.py builds the peers from: the numbers must be the model's.
    let out = example("model_terms", &[]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let arms = v["arms"].as_array().unwrap();
    let names: Vec<&str> = arms.iter().map(|a| a["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["model bench", "paper case 3"]);
    for a in arms {
        let m: Vec<Vec<f64>> = serde_json::from_value(a["M"].clone()).unwrap();
        assert_eq!(m.len(), 3);
        // Symmetric to round-off (its two triangles are summed in different orders).
        let scale = m.iter().flatten().fold(0.0_f64, |s, x| s.max(x.abs()));
        for i in 0..3 {
            assert!(m[i][i] > 0.0, "{m:?}");
            for j in 0..3 {
                assert!(
                    (m[i][j] - m[j][i]).abs() <= 1e-14 * scale,
                    "M not symmetric: {m:?}"
                );
            }
        }
        let jac: Vec<Vec<f64>> = serde_json::from_value(a["J"].clone()).unwrap();
        assert!(jac.len() == 2 && jac.iter().all(|r| r.len() == 3));
        let g: Vec<f64> = serde_json::from_value(a["g"].clone()).unwrap();
        assert!(g.len() == 3 && g.iter().all(|x| x.is_finite()), "{g:?}");
    }
}

#[test]
fn python_peer_runs_times_the_runs_it_was_asked_for() {
    let out = example("python_peer_runs", &["scenarios/paper/case1.toml", "2"]);
    assert!(out.contains("s per run (2 runs, "), "{out}");
    let per_run: f64 = out.split_whitespace().next().unwrap().parse().unwrap();
    assert!(per_run > 0.0 && per_run.is_finite(), "{out}");
}
