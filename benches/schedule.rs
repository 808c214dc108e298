//! Scheduling costs: a whole schedule for 2, 4, 8 and 16 arms × 3 tasks (the greedy), the
//! optimiser's time to proof on cells of 2, 3 and 4 arms × 3 tasks whose arms must take
//! turns, one path precomputation, one timed-pair clearance check, and the clearance
//! queries themselves.
//!
//! `cargo bench --bench schedule`
#![allow(clippy::expect_used, clippy::unwrap_used)]

use criterion::{Criterion, criterion_group, criterion_main};
use kairos_scenario::Scenario;
use kairos_test_support::cells::random_cell;
use std::hint::black_box;
use std::path::Path;

/// The first feasible random cell with `arms` arms × 3 tasks, from `seed` on.
fn feasible_cell(arms: usize, mut seed: u64) -> (Scenario, kairos_schedule::Problem) {
    loop {
        let text = random_cell(seed, arms, 3, true);
        let s = Scenario::parse(Path::new("bench.toml"), text).expect("valid cell");
        let p = kairos_sim::timing::problem(&s).expect("tbg");
        if kairos_schedule::schedule(&p).is_ok() {
            return (s, p);
        }
        seed += 1;
    }
}

fn schedules(c: &mut Criterion) {
    let mut g = c.benchmark_group("schedule");
    g.sample_size(10);
    for arms in [2, 4, 8, 16] {
        let (_, p) = feasible_cell(arms, 1000);
        g.bench_function(format!("{arms} arms x 3 tasks"), |b| {
            b.iter(|| black_box(kairos_schedule::schedule(&p).expect("feasible")))
        });
    }
    g.finish();
}

/// The first cell of `arms` arms × 3 tasks, bases 1.1–1.5 m apart, from `seed` on, where
/// collisions cost the greedy time (its makespan above the collision-free bound).
fn conflicted_cell(arms: usize, mut seed: u64) -> kairos_schedule::Problem {
    let params = kairos_test_support::cells::CellParams {
        arms: [arms, arms],
        tasks: [3, 3],
        obstacles: [0, 0],
        spacing: [1.1, 1.5],
        ..Default::default()
    };
    loop {
        let text = kairos_test_support::cells::cell(seed, &params);
        seed += 1;
        let Ok(s) = Scenario::parse(Path::new("bench.toml"), text) else {
            continue;
        };
        let p = kairos_sim::timing::problem(&s).expect("tbg");
        if let Ok(g) = kairos_schedule::schedule(&p)
            && g.figures.makespan > g.figures.lower_bound + 1e-9
        {
            return p;
        }
    }
}

fn optimizer(c: &mut Criterion) {
    let mut g = c.benchmark_group("optimize");
    g.sample_size(10);
    let method = kairos_schedule::Method::Optimal(kairos_schedule::OptimizeOptions {
        time_limit: 60.0,
        stop: None,
    });
    for arms in [2, 3, 4] {
        let p = conflicted_cell(arms, 0);
        let r = kairos_schedule::schedule_with(&p, &method)
            .expect("feasible")
            .optimize
            .expect("report");
        eprintln!(
            "optimize/{arms} arms x 3 tasks: greedy {:.3} s, optimal {:.3} s, bound {:.3} s, gap {:.4}, {} nodes, {} zones",
            r.greedy_makespan, r.makespan, r.lower_bound, r.gap, r.nodes, r.zones
        );
        g.bench_function(
            format!("{arms} arms x 3 tasks (greedy + search to the end)"),
            |b| {
                b.iter(|| black_box(kairos_schedule::schedule_with(&p, &method).expect("feasible")))
            },
        );
    }
    g.finish();
}

fn parts(c: &mut Criterion) {
    let (s, p) = feasible_cell(4, 2000);
    let arm = &p.arms[0];
    c.bench_function(
        "schedule/path precomputation (one task, 2000 samples)",
        |b| {
            b.iter(|| {
                black_box(
                    kairos_schedule::Path::compute(
                        &arm.arm,
                        &arm.controller,
                        &arm.subtask,
                        &arm.q0,
                        arm.tasks[0].goal,
                    )
                    .expect("path"),
                )
            })
        },
    );
    let sch = kairos_schedule::schedule(&p).expect("feasible");
    let (a, b) = (&sch.timelines[0], &sch.timelines[1]);
    c.bench_function(
        "schedule/timed pair clearance check (whole schedule)",
        |bch| {
            bch.iter(|| {
                black_box(kairos_schedule::check::pair(
                    &s.arms[0].arm,
                    a,
                    &s.arms[1].arm,
                    b,
                    s.margin,
                    0.0,
                    false,
                ))
            })
        },
    );
}

fn queries(c: &mut Criterion) {
    use kairos_model::Vec2;
    use parry2d_f64::math::{Pose, Vector};
    use parry2d_f64::shape::Capsule;
    let (a0, a1, b0, b1) = (
        Vec2::new(0.0, 0.0),
        Vec2::new(1.0, 0.3),
        Vec2::new(0.4, 0.6),
        Vec2::new(1.2, 1.4),
    );
    c.bench_function(
        "query/capsule-capsule: segment-segment closest points - radii",
        |b| {
            b.iter(|| {
                black_box(kairos_geometry::capsule_capsule(
                    black_box(a0),
                    a1,
                    0.05,
                    b0,
                    b1,
                    0.05,
                ))
            })
        },
    );
    let ca = Capsule::new(Vector::new(a0.x, a0.y), Vector::new(a1.x, a1.y), 0.05);
    let cb = Capsule::new(Vector::new(b0.x, b0.y), Vector::new(b1.x, b1.y), 0.05);
    c.bench_function("query/capsule-capsule: parry distance (GJK)", |b| {
        b.iter(|| {
            black_box(parry2d_f64::query::distance(
                &Pose::IDENTITY,
                black_box(&ca),
                &Pose::IDENTITY,
                &cb,
            ))
        })
    });
    let circle = kairos_geometry::Obstacle::Circle {
        center: Vec2::new(0.5, 1.0),
        radius: 0.2,
    };
    let bx = kairos_geometry::Obstacle::Box {
        center: Vec2::new(0.5, 1.0),
        half_extents: Vec2::new(0.3, 0.1),
        angle: 0.4,
    };
    c.bench_function("query/capsule-circle", |b| {
        b.iter(|| black_box(circle.capsule(black_box(a0), a1, 0.05)))
    });
    c.bench_function("query/capsule-box", |b| {
        b.iter(|| black_box(bx.capsule(black_box(a0), a1, 0.05)))
    });
}

criterion_group!(benches, schedules, optimizer, parts, queries);
criterion_main!(benches);
