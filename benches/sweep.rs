//! Sweep costs: a paper-case sweep (case 1, 16 variants) in runs per second at 1 and 2
//! threads, against the bare in-process run of the same scenario (parse, schedule, run), and
//! one variant through the sweep's row (edit, parse, run, metrics) without the output: the
//! sweep's overhead per variant is the 1-thread sweep's time per variant over the bare run.
//! First, where one variant's time goes (`sweep/phase`): parsing the scenario, scheduling
//! it (paths, retiming, certification) with every path simulated and with the paths shared
//! as a sweep shares them (`kairos_schedule::share_paths`), and the run.
//!
//! `cargo bench --bench sweep`

#![allow(clippy::expect_used, clippy::unwrap_used)]

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use kairos_scenario::Scenario;
use kairos_sweep::{Options, Sweep, execute};
use kairos_test_support::scenario_path;
use std::hint::black_box;
use std::sync::atomic::{AtomicU64, AtomicUsize};

const VARIANTS: u64 = 16;

fn bare_run(text: &str, path: &std::path::Path) -> kairos_sim::Summary {
    let s = Scenario::parse(path, text.to_owned()).expect("valid");
    let resolved = kairos_sim::resolve(&s).expect("feasible");
    kairos_sim::Run::new(&s, &resolved.timing)
        .execute()
        .expect("run")
        .summary
}

fn sweep(c: &mut Criterion) {
    let case1 = scenario_path("paper/case1.toml");
    let text = std::fs::read_to_string(&case1).expect("case1");
    let dir = std::env::temp_dir().join(format!("kairos-bench-sweep-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let file = dir.join("paper.toml");
    std::fs::write(
        &file,
        format!(
            "name = \"bench\"\nbase = {:?}\nrepeats = {VARIANTS}\n",
            case1.display().to_string()
        ),
    )
    .expect("sweep file");
    let sw = Sweep::load(&file).expect("sweep");
    let stop = AtomicUsize::new(0);

    let mut group = c.benchmark_group("sweep");
    group.sample_size(10);
    group.throughput(Throughput::Elements(1));
    group.bench_function("bare in-process run, paper case 1", |b| {
        b.iter(|| black_box(bare_run(&text, &case1)))
    });
    group.bench_function("one variant's row (no output), paper case 1", |b| {
        let v = sw.variant(0);
        b.iter(|| black_box(kairos_sweep::row::run(&sw, &v, &stop, None)))
    });
    group.throughput(Throughput::Elements(VARIANTS));
    let n = AtomicU64::new(0);
    for threads in [1, 2] {
        group.bench_function(
            format!("{VARIANTS} variants, paper case 1, {threads} thread(s)"),
            |b| {
                b.iter(|| {
                    // every run writes a fresh output (an existing one is refused without --resume)
                    let out = dir.join(format!(
                        "out-{}",
                        n.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
                    ));
                    let opts = Options {
                        threads,
                        shard: None,
                        resume: false,
                        logs: false,
                    };
                    let done = execute(&sw, &out, opts, &stop, &|_| {}).expect("sweep");
                    assert_eq!(done.done, VARIANTS);
                    std::fs::remove_dir_all(&out).ok();
                    black_box(done)
                })
            },
        );
    }
    group.finish();
    std::fs::remove_dir_all(&dir).ok();
}

/// One variant's phases, each alone. Runs before [`sweep`], whose `execute` turns the
/// shared paths on for the rest of the process: the cold schedule is measured first.
fn phases(c: &mut Criterion) {
    let case1 = scenario_path("paper/case1.toml");
    let text = std::fs::read_to_string(&case1).expect("case1");
    let s = Scenario::parse(&case1, text.clone()).expect("valid");
    let resolved = kairos_sim::resolve(&s).expect("feasible");
    let mut group = c.benchmark_group("sweep/phase");
    group.sample_size(10);
    group.bench_function("parse, paper case 1", |b| {
        b.iter(|| black_box(Scenario::parse(&case1, black_box(text.clone())).expect("valid")))
    });
    group.bench_function("schedule, paper case 1, every path simulated", |b| {
        b.iter(|| black_box(kairos_sim::resolve(black_box(&s)).expect("feasible")))
    });
    kairos_schedule::share_paths();
    group.bench_function("schedule, paper case 1, paths shared", |b| {
        b.iter(|| black_box(kairos_sim::resolve(black_box(&s)).expect("feasible")))
    });
    group.bench_function(
        "run, paper case 1 (RunSpec: loop, monitors, summary)",
        |b| {
            b.iter(|| {
                black_box(
                    kairos_sim::RunSpec::new(&s, &resolved)
                        .execute(kairos_sim::Parts::default())
                        .expect("run"),
                )
            })
        },
    );
    group.finish();
}

criterion_group!(benches, phases, sweep);
criterion_main!(benches);
