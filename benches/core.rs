//! Core costs: one model evaluation (3 and 7 links), one controller evaluation, one plant
//! tick (controller + RK4), and a whole paper case (5 000 ticks) on each plant: exact
//! (sampled and continuous) and rapier (sampled, 1 and 4 solver substeps, contacts off —
//! one arm, nothing to touch).
//!
//! `cargo bench --bench core`

#![allow(clippy::expect_used, clippy::unwrap_used)]

use criterion::{Criterion, criterion_group, criterion_main};
use kairos_model::{Arm, JVec, JointState, OpSpace, jvec};
use kairos_plant::{ExactPlant, Held, Plant};
use kairos_scenario::Scenario;
use std::hint::black_box;
use std::path::Path;

fn arm(n: usize) -> Arm {
    kairos_test_support::paper::bench_arm(n)
}

fn model(c: &mut Criterion) {
    for n in [3, 7] {
        let a = arm(n);
        let q = jvec(&[0.3, -0.7, 0.4, 0.2, -0.5, 0.6, 0.1][..n]);
        let qd = jvec(&[0.5, -0.2, 0.1, 0.3, -0.4, 0.2, 0.6][..n]);
        c.bench_function(&format!("model/{n}-link M,h,g,J,Jdot qdot,M_x"), |b| {
            b.iter(|| {
                let d = a.dynamics(black_box(&q), black_box(&qd));
                let f = d.factor().expect("SPD");
                black_box(OpSpace::new(&d, &f))
            })
        });
    }
}

fn paper(name: &str) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios/paper")
        .join(name);
    Scenario::load(&path).expect("paper scenario")
}

fn controller(c: &mut Criterion) {
    let s = paper("case3.toml");
    let ctrl = s.arms[0].arm_controller().expect("controller");
    let state = JointState {
        q: s.arms[0].q0 + jvec(&[0.2, 0.3, -0.1]),
        qd: jvec(&[0.3, -0.2, 0.4]),
    };
    c.bench_function("control/tbg command (3 links, manipulability)", |b| {
        b.iter(|| black_box(ctrl.command(black_box(2.0), black_box(&state))))
    });
}

fn tick(c: &mut Criterion) {
    let s = paper("case3.toml");
    let ctrl = s.arms[0].arm_controller().expect("controller");
    let start = JointState::at_rest(s.arms[0].q0);
    c.bench_function("plant/sampled tick (controller + RK4, 3 links)", |b| {
        let mut plant = ExactPlant::new(vec![s.arms[0].arm.clone()], vec![start], s.dt);
        let mut tau = [JVec::zeros()];
        b.iter(|| {
            if plant.tick() >= 4000 {
                plant = ExactPlant::new(vec![s.arms[0].arm.clone()], vec![start], s.dt);
            }
            let cmd = ctrl.command(plant.time(), plant.state(0)).expect("command");
            tau[0] = cmd.tau;
            plant.step(&mut Held(&tau)).expect("step");
        })
    });
}

fn whole_case(c: &mut Criterion) {
    let mut group = c.benchmark_group("paper");
    group.sample_size(20);
    for coupling in [
        kairos_scenario::Coupling::Sampled,
        kairos_scenario::Coupling::Continuous,
    ] {
        let mut s = paper("case3.toml");
        s.duration = 5.0;
        s.coupling = coupling;
        group.bench_function(format!("case 3, 5000 ticks, {}", coupling.name()), |b| {
            let timing = kairos_sim::Timing::as_written(&s).expect("timed");
            b.iter(|| black_box(kairos_sim::Run::new(&s, &timing).execute().expect("run")))
        });
    }
    for substeps in [1, 4] {
        let mut s = paper("case3.toml");
        s.duration = 5.0;
        s.coupling = kairos_scenario::Coupling::Sampled;
        // Run's default plant is the scenario's, built inside `execute` as for the exact
        // plant above, so both figures include building the plant.
        s.plant = kairos_plant::PlantSpec {
            kind: kairos_plant::PlantKind::Rapier,
            substeps,
            contacts: false,
        };
        group.bench_function(
            format!("case 3, 5000 ticks, sampled, rapier {substeps} substeps"),
            |b| {
                let timing = kairos_sim::Timing::as_written(&s).expect("timed");
                b.iter(|| black_box(kairos_sim::Run::new(&s, &timing).execute().expect("run")))
            },
        );
    }
    group.finish();
}

criterion_group!(benches, model, controller, tick, whole_case);
criterion_main!(benches);
