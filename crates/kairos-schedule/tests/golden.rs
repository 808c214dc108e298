//! Bit-exact outputs of the scheduler on the crossing cell, recorded before the scheduler
//! was split into its step files: a refactoring must not move a single bit. Run with
//! `KAIROS_BLESS=1` to rewrite the files after an intended change.
#![allow(clippy::expect_used, clippy::unwrap_used)]

mod common;

use common::{crossing, describe_path, fingerprint, first_path, handover};
use kairos_geometry::Obstacle;
use kairos_model::Vec2;
use kairos_schedule::TaskRef;
use kairos_schedule::{Schedule, schedule};
use std::fmt::Write as _;

fn bits(out: &mut String, name: &str, v: f64) {
    writeln!(out, "{name} = {:016x} ({v})", v.to_bits()).unwrap();
}

fn describe(s: &Schedule) -> String {
    let mut out = String::new();
    for (a, tasks) in s.tasks.iter().enumerate() {
        for (k, t) in tasks.iter().enumerate() {
            bits(&mut out, &format!("arm {a} task {k} start"), t.timing.start);
            bits(&mut out, &format!("arm {a} task {k} t_f"), t.timing.t_f);
            bits(
                &mut out,
                &format!("arm {a} task {k} arrival"),
                t.timing.arrival,
            );
            bits(&mut out, &format!("arm {a} task {k} min_t_f"), t.min_t_f);
            bits(
                &mut out,
                &format!("arm {a} task {k} predicted_clearance"),
                t.predicted_clearance,
            );
        }
    }
    bits(&mut out, "makespan", s.figures.makespan);
    bits(&mut out, "lower_bound", s.figures.lower_bound);
    bits(
        &mut out,
        "sequential_makespan",
        s.figures.sequential_makespan,
    );
    bits(
        &mut out,
        "predicted_min_clearance",
        s.figures.predicted_min_clearance,
    );
    // The timelines carry the certified (executed) paths: their postures fingerprint the
    // sampled execution the scheduler simulated.
    for (a, tl) in s.timelines.iter().enumerate() {
        let end = s.figures.makespan + 0.5;
        let postures = (0..=400).flat_map(|i| {
            let q = tl.posture(end * i as f64 / 400.0);
            q.iter().copied().collect::<Vec<_>>()
        });
        writeln!(out, "arm {a} timeline {:016x}", fingerprint(postures)).unwrap();
        for m in tl.motions() {
            writeln!(
                out,
                "arm {a} motion at {:016x}: {}",
                m.start.to_bits(),
                describe_path(&m.path)
            )
            .unwrap();
        }
    }
    out
}

fn compare(name: &str, got: &str) {
    let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(name);
    if std::env::var_os("KAIROS_BLESS").is_some() {
        std::fs::write(&file, got).unwrap();
        return;
    }
    let want = std::fs::read_to_string(&file).unwrap_or_else(|e| panic!("{file:?}: {e}"));
    assert_eq!(got, want, "{name}: the scheduler's output changed");
}

#[test]
fn crossing_sampled_schedule_is_bit_identical() {
    let s = schedule(&crossing(false)).expect("feasible");
    compare("crossing-sampled.txt", &describe(&s));
}

#[test]
fn crossing_continuous_schedule_is_bit_identical() {
    let s = schedule(&crossing(true)).expect("feasible");
    compare("crossing-continuous.txt", &describe(&s));
}

#[test]
fn path_precomputation_is_bit_identical() {
    let p = crossing(false);
    let mut out = String::new();
    for arm in &p.arms {
        let path = first_path(arm);
        writeln!(out, "{}: {}", arm.name, describe_path(&path)).unwrap();
    }
    compare("paths.txt", &out);
}

#[test]
fn handover_schedule_is_bit_identical() {
    let s = schedule(&handover(false)).expect("feasible");
    compare("handover-sampled.txt", &describe(&s));
}

/// The handover with an `after` constraint, a start time and an obstacle under the meeting
/// point: every rule of the list scheduling at once.
#[test]
fn constrained_handover_schedule_is_bit_identical() {
    let mut p = handover(false);
    p.arms[1].tasks[1].after = vec![TaskRef { arm: 0, task: 1 }];
    p.arms[0].tasks[0].start = Some(0.3);
    p.obstacles.push(Obstacle::Circle {
        center: Vec2::new(0.0, 0.45),
        radius: 0.1,
    });
    let s = schedule(&p).expect("feasible");
    compare("handover-constrained.txt", &describe(&s));
}
