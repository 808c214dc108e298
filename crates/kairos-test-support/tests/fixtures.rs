//! The fixtures are what the repository's files say: the random cells are the committed
//! golden inputs, the paper arm is `scenarios/paper/case1.toml`'s.
#![allow(clippy::expect_used, clippy::unwrap_used)]

use kairos_test_support::cells::random_cell;
use kairos_test_support::{paper, root, scenario_path};

#[test]
fn the_generator_still_writes_the_golden_inputs() {
    for seed in 0..20u64 {
        let path = root().join(format!("tests/golden/inputs/random-{seed}.toml"));
        let committed = std::fs::read_to_string(&path).unwrap();
        let arms = 2 + (seed % 5) as usize;
        assert!(
            random_cell(seed, arms, 3, false) == committed,
            "seed {seed}: the generator no longer writes {}",
            path.display()
        );
    }
}

#[test]
fn the_paper_arm_text_is_case1s() {
    let case1 = std::fs::read_to_string(scenario_path("paper/case1.toml")).unwrap();
    for line in paper::ARM_TOML.lines() {
        // case1 comments its q0; the fixture's line is the same up to there.
        assert!(
            case1.lines().any(|l| l.starts_with(line)),
            "case1.toml has no line starting {line:?}"
        );
    }
}
