//! The bounds a file's values must keep, checked where they enter (at load): counts that
//! become allocations or loops (ticks, arms, tasks, bytes), and magnitudes beyond which a
//! number describes no arm. Each bound is far above every shipped scenario and sweep; the
//! docs/hardening.md's "Hardening: input bounds" table gives the same figures and reasons.

/// Largest scenario or sweep file read \[bytes\] (4 MiB). The largest shipped scenario is
/// 3 KB; the largest the other bounds allow (64 arms of 8 links and 100 tasks, about
/// 100 bytes a task) is under 1 MiB.
pub const MAX_FILE_BYTES: u64 = 4 << 20;

/// Most substeps per tick a file may ask for (a bound on the work per tick, not physics).
pub const MAX_SUBSTEPS: i64 = 1000;

/// Smallest accepted clearance margin \[m\] (the clearance certificate steps by a tenth of
/// it, so a smaller margin is a longer certification, not a safer cell).
pub const MIN_MARGIN: f64 = 1e-4;

/// Largest `a_max · dt · max(k3, 1/k2)` accepted: keeps the sampled (zero-order-hold)
/// hold loop well inside its stability region (≈ 2 for joint damping alone, ≈ 1 for the
/// task-space PD).
pub const MAX_SAMPLED_RATE: f64 = 0.5;

/// Most ticks in one run, `duration / dt` (one million: 1 000 s at 1 ms, 40 times the
/// finest shipped run, 24 000 ticks in the `coupling-dt` sweep). The run loop, the
/// scheduler's certification and the `--plot` recorder iterate or store per tick.
pub const MAX_TICKS: u64 = 1_000_000;

/// Most arm-ticks in one run, ticks × arms (five million: four arms for the whole
/// [`MAX_TICKS`], 64 arms for 78 s at 1 ms). The scheduler's certification holds each
/// arm's executed state and torque per tick (192 bytes an arm-tick, so 1 GB at the bound)
/// and `--plot`'s recorder a sample (about 300 bytes, 1.5 GB); the largest shipped cell
/// needs 25 000 (four arms for 6.2 s at 1 ms), the longest test run 2.4 million (four arms
/// for 600 s).
pub const MAX_ARM_TICKS: u64 = 5_000_000;

/// Most arms in a scenario (the sweep generator's bound; the benchmarks schedule 16).
pub const MAX_ARMS: usize = 64;

/// Most tasks of one arm (the sweep generator's bound; each task's path is precomputed).
pub const MAX_TASKS: usize = 100;

/// Most obstacles in a scenario (the sweep generator's bound; each is checked every tick
/// against every arm).
pub const MAX_OBSTACLES: usize = 100;

/// Fewest and most links of an arm (from `kairos-model`, whose fixed-size arrays hold
/// [`MAX_JOINTS`] joints).
pub use kairos_model::{MAX_JOINTS, MIN_JOINTS};

/// Smallest manipulability of a start posture, relative to the square of the arm's reach
/// (`w(q0) ≥ 1e-6 · reach²`): below it the posture is taken for a kinematic singularity,
/// where the end effector cannot move in every direction.
pub const MIN_RELATIVE_MANIPULABILITY: f64 = 1e-6;

/// Smallest control period \[s\] (1 µs; the real-time runtime paces at most 100 kHz). At a
/// smaller `dt` every run of a second would be over [`MAX_TICKS`].
pub const MIN_DT: f64 = 1e-6;

/// Largest joint angle in magnitude \[rad\] (postures, joint targets and limits): about 16
/// turns. A planar arm's joint wound further means nothing, and `f64` spaces angles
/// there by 1.4e-14 rad, below the exact plant's arrival error (1e-14 m on the paper
/// case); at the 9.2e18 rad a hostile file gave, the spacing is 2 048 rad.
pub const MAX_ANGLE: f64 = 100.0;

/// Largest coordinate or length in magnitude \[m\] (bases, goals, obstacles, links, radii,
/// margins): 1 km. Positions there are spaced by 1.1e-13 m, far below any arrival
/// tolerance.
pub const MAX_LENGTH: f64 = 1000.0;

/// Largest gravity in magnitude [m/s²] (100 g).
pub const MAX_GRAVITY: f64 = 1000.0;

/// Largest mass \[kg\], inertia [kg m²], torque limit [N m] or controller gain in
/// magnitude (1e9). Products of a few such values stay far from `f64` overflow in the
/// dynamics (`M q̈` with `m L² q̇²` terms).
pub const MAX_MAGNITUDE: f64 = 1e9;

/// Whole-run bound on ticks for a run of `arms` arms: [`MAX_TICKS`], or less where
/// [`MAX_ARM_TICKS`] binds first.
#[must_use]
pub fn max_ticks(arms: usize) -> u64 {
    MAX_TICKS.min(MAX_ARM_TICKS / arms.max(1) as u64)
}

/// The tick bound of [`max_ticks`] in words, for refusals: "the limit of 1000000 ticks
/// per run" or "the limit of 625000 ticks for 8 arms (5000000 arm-ticks per run)".
#[must_use]
pub fn ticks_limit_words(arms: usize) -> String {
    let n = max_ticks(arms);
    if n == MAX_TICKS {
        format!("the limit of {MAX_TICKS} ticks per run")
    } else {
        format!("the limit of {n} ticks for {arms} arms ({MAX_ARM_TICKS} arm-ticks per run)")
    }
}

/// Longest wall-clock budget the optimiser may be given \[s\] (`[schedule] time_limit`,
/// `--time-limit`): an hour.
pub const MAX_TIME_LIMIT: f64 = 3600.0;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tick_bound_is_the_arm_tick_bound_shared_over_the_arms() {
        assert_eq!(max_ticks(1), MAX_TICKS);
        assert_eq!(max_ticks(2), MAX_TICKS);
        assert_eq!(max_ticks(5), MAX_TICKS);
        assert_eq!(max_ticks(8), 625_000);
        assert_eq!(max_ticks(MAX_ARMS), 78_125);
        assert!(ticks_limit_words(1).contains("1000000 ticks per run"));
        assert!(ticks_limit_words(8).contains("625000 ticks for 8 arms"));
    }
}
