//! Plant costs: one tick of the rapier plant for 1, 4 and 16 three-link arms (contacts on
//! and off, 1 and 4 substeps) against the exact plant's tick on the same arms, and the
//! rapier plant's own overhead (torques in, state out, contacts) against rapier's `step`.
//!
//! The arms stand on a line 2.5 m apart (reach 3 m: neighbours' workspaces overlap) and
//! swing passively under gravity from `q = (−1.2, 0.5, 0.3)`, so with contacts on the
//! neighbours do touch now and then.
//!
//! `cargo bench -p kairos-plant --bench plant`

#![allow(clippy::expect_used, clippy::unwrap_used)]

#[path = "../tests/common/mod.rs"]
mod common;

use common::arm_at;
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use kairos_model::{Arm, JVec, JointState, Vec2, jvec};
use kairos_plant::{ExactPlant, Held, Plant, RapierOptions, RapierPlant};
use std::hint::black_box;
use std::time::{Duration, Instant};

const DT: f64 = 1e-3;

fn cell(arms: usize) -> (Vec<Arm>, Vec<JointState>) {
    let models = (0..arms)
        .map(|i| arm_at(Vec2::new(2.5 * i as f64, 0.0), Vec2::new(0.0, -9.81)))
        .collect();
    let states = vec![JointState::at_rest(jvec(&[-1.2, 0.5, 0.3])); arms];
    (models, states)
}

fn rapier(arms: usize, substeps: usize, contacts: bool) -> RapierPlant {
    let (models, states) = cell(arms);
    let options = RapierOptions {
        substeps,
        contacts,
        obstacles: Vec::new(),
    };
    RapierPlant::new(&models, states, DT, options).unwrap()
}

fn tick(c: &mut Criterion) {
    let mut group = c.benchmark_group("tick");
    for arms in [1, 4, 16] {
        let tau = vec![JVec::zeros(); arms];
        let (models, states) = cell(arms);
        let mut exact = ExactPlant::new(models, states, DT);
        group.bench_function(BenchmarkId::new("exact", arms), |b| {
            b.iter(|| exact.step(&mut Held(black_box(&tau))).unwrap())
        });
        for substeps in [1, 4] {
            for contacts in [false, true] {
                let mut plant = rapier(arms, substeps, contacts);
                let name = format!(
                    "rapier substeps {substeps} contacts {}",
                    if contacts { "on" } else { "off" }
                );
                group.bench_function(BenchmarkId::new(name, arms), |b| {
                    b.iter(|| plant.step(&mut Held(black_box(&tau))).unwrap())
                });
            }
        }
    }
    group.finish();
}

/// Times the plant's own work (`prepare` + `finish`) and rapier's `step` of the same
/// ticks separately, so that their ratio is the overhead.
fn overhead(c: &mut Criterion) {
    let mut group = c.benchmark_group("overhead");
    for arms in [1, 4, 16] {
        let tau = vec![JVec::zeros(); arms];
        let mut own = rapier(arms, 4, true);
        group.bench_function(BenchmarkId::new("plant's own work", arms), |b| {
            b.iter_custom(|iters| {
                let mut spent = Duration::ZERO;
                for _ in 0..iters {
                    let start = Instant::now();
                    own.prepare(&mut Held(black_box(&tau))).unwrap();
                    spent += start.elapsed();
                    own.step_world();
                    let start = Instant::now();
                    own.finish().unwrap();
                    spent += start.elapsed();
                }
                spent
            })
        });
        let mut world = rapier(arms, 4, true);
        group.bench_function(BenchmarkId::new("rapier step", arms), |b| {
            b.iter_custom(|iters| {
                let mut spent = Duration::ZERO;
                for _ in 0..iters {
                    world.prepare(&mut Held(black_box(&tau))).unwrap();
                    let start = Instant::now();
                    world.step_world();
                    spent += start.elapsed();
                    world.finish().unwrap();
                }
                spent
            })
        });
    }
    group.finish();
}

criterion_group!(benches, tick, overhead);
criterion_main!(benches);
