//! Cells of the 10 000-cell soak (`scenarios/sweeps/soak-10000.toml`, docs/soak.md) kept
//! as tests, scheduled and run in-process with the checks the soak makes of every row: no
//! contact, the margin kept, every figure finite, no torque above its limit, every arrival
//! on its goal.
#![allow(clippy::expect_used, clippy::unwrap_used)]

mod common;

use common::{parse, run_timed, scheduled};
use kairos_sim::metrics::Summary;
use kairos_test_support::rng::mix;

/// Loads `crates/kairos-sim/tests/soak/NAME`.
fn cell(name: &str) -> kairos_scenario::Scenario {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/soak")
        .join(name);
    let text = std::fs::read_to_string(&path).unwrap();
    parse(&path, &text).unwrap_or_else(|e| panic!("{e}"))
}

/// The soak's checks of one run.
fn assert_sound(s: &kairos_scenario::Scenario, summary: &Summary) {
    assert!(summary.clearance.iter().all(|c| c.contacts == 0), "contact");
    assert!(
        summary
            .clearance
            .iter()
            .all(|c| c.min >= if c.own { 0.0 } else { s.margin }),
        "margin broken"
    );
    for (spec, arm) in s.arms.iter().zip(&summary.arms) {
        let lim = spec.tau_max.expect("random cells have torque limits");
        for (j, t) in arm.max_torque.iter().enumerate() {
            assert!(
                t.is_finite() && *t <= lim[j],
                "{} joint {}: {t} > {}",
                arm.name,
                j + 1,
                lim[j]
            );
        }
        for t in &arm.tasks {
            // TBG arrivals on the exact plant: round-off and the sampled coupling's drift.
            assert!(
                t.arrival_error < 1e-6,
                "{}: arrival error {}",
                arm.name,
                t.arrival_error
            );
        }
    }
}

#[test]
fn the_slowest_cell_of_the_soak_is_refused_as_a_fold() {
    // Its arm a0's second task passes the posture where the whole arm lies on one line
    // (joint 3 -> -pi: link 3 folded back onto link 2); its arm a1's first task folds too.
    // The 302 s motion the old scheduler gave it rode through its own links.
    let s = cell("cell-280.toml");
    let err = kairos_sim::timing::schedule(&s).unwrap_err().to_string();
    assert!(err.contains("through itself: links 2 and 3"), "{err}");
}

#[test]
fn the_slowest_cell_of_the_soak_is_refused_as_singular_with_links_in_parallel_planes() {
    // Without self-collision the cell is the soak's: arm a0's second task used to be
    // retimed from 3.8 s to 302 s by the certification's re-planning (docs/soak.md: the
    // makespan outliers). Its sampled execution leaves the planned path near the singular
    // posture (0.88 rad at its shortest duration, 4.4x its torque limit): refused, located.
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/soak/cell-280.toml");
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replace("tau_max = [", "self_collision = false\ntau_max = [");
    let s = parse(&path, &text).unwrap_or_else(|e| panic!("{e}"));
    assert!(s.arms.iter().all(|a| !a.arm.self_collision()));
    let err = kairos_sim::timing::schedule(&s).unwrap_err().to_string();
    assert!(
        err.contains("arms[0].tasks[1].goal: the sampled execution"),
        "{err}"
    );
    assert!(err.contains("near a singular posture"), "{err}");
}

#[test]
fn the_soak_checks_hold_on_seeded_random_cells() {
    // What the soak asks of every row, on cells drawn with today's generator (joint limits,
    // self-collision): every cell that schedules runs within its limits, apart, on its goals.
    let mut ran = 0;
    for i in 0..12u64 {
        let text = kairos_test_support::cells::random_cell(mix(280, i), 3, 3, false);
        let s = parse(std::path::Path::new("random.toml"), &text).unwrap_or_else(|e| panic!("{e}"));
        let Ok(Some(_)) = kairos_sim::timing::schedule(&s) else {
            continue;
        };
        let (timing, _) = scheduled(&s);
        let (summary, _) = run_timed(&s, &timing);
        assert!(summary.violations.is_empty(), "{:?}", summary.violations);
        assert_sound(&s, &summary);
        ran += 1;
    }
    assert!(ran >= 4, "{ran} of 12 cells scheduled");
}
