//! Figures: every file is a PNG of its intended size, and odd traces (empty, one sample,
//! constant, non-finite values) still give every figure, never a panic or an error.

#![allow(clippy::expect_used, clippy::unwrap_used)]

use kairos_control::{Command, Phase};
use kairos_model::{JVec, JointState, Vec2, jvec};
use kairos_plot::{FIG_CELL_SIZE, FIG2_SIZE, FIG3_SIZE, FIG4_SIZE, FIG5_SIZE, Format, figures};
use kairos_scenario::Scenario;
use kairos_sim::trace::{ArmTrace, Sample, Trace};
use std::path::{Path, PathBuf};

/// The paper arm with the manipulability subtask.
const TEXT: &str = concat!(
    r#"
name = "plot-test"
dt = 0.001
duration = 2.0
[[arms]]
name = "arm"
"#,
    kairos_test_support::paper_arm_toml!(),
    r#"subtask = { kind = "manipulability" }
[[arms.tasks]]
goal = [0.0, 1.5]
t_f = 1.5
"#
);

/// Two arms (the handover cell's, with fixed durations) and two obstacles out of reach.
const CELL_TEXT: &str = r#"
name = "plot-cell"
dt = 0.001
duration = 1.5
margin = 0.05

[[obstacles]]
shape = "circle"
center = [0.0, 2.6]
radius = 0.15

[[obstacles]]
shape = "box"
center = [2.5, 2.0]
half_extents = [0.2, 0.1]
angle = 0.4

[[arms]]
name = "left"
base = [-1.0, 0.0]
q0 = [2.0, -0.8, -0.6]
links = [
  { length = 0.8, mass = 1.0, com = 0.4, inertia = 0.0533, radius = 0.04 },
  { length = 0.6, mass = 0.7, com = 0.3, inertia = 0.0210, radius = 0.04 },
  { length = 0.4, mass = 0.4, com = 0.2, inertia = 0.0053, radius = 0.04 },
]
controller = { kind = "tbg", p = 8.0, beta = 0.5, alpha = 1.0, k1 = [0.25, 0.25], k2 = [1.0, 1.0], k3 = [1.0, 1.0, 1.0] }
subtask = { kind = "manipulability" }

[[arms.tasks]]
goal = [-0.4, 1.1]
t_f = 1.0

[[arms]]
name = "right"
base = [1.0, 0.0]
q0 = [1.1415926535897931, 0.8, 0.6]
links = [
  { length = 0.8, mass = 1.0, com = 0.4, inertia = 0.0533, radius = 0.04 },
  { length = 0.6, mass = 0.7, com = 0.3, inertia = 0.0210, radius = 0.04 },
  { length = 0.4, mass = 0.4, com = 0.2, inertia = 0.0053, radius = 0.04 },
]
controller = { kind = "tbg", p = 8.0, beta = 0.5, alpha = 1.0, k1 = [0.25, 0.25], k2 = [1.0, 1.0], k3 = [1.0, 1.0, 1.0] }
subtask = { kind = "manipulability" }

[[arms.tasks]]
goal = [0.4, 1.1]
t_f = 1.0
"#;

const PNG_SIGNATURE: [u8; 8] = [137, 80, 78, 71, 13, 10, 26, 10];

fn scenario() -> Scenario {
    match Scenario::parse(Path::new("test.toml"), TEXT.to_string()) {
        Ok(s) => s,
        Err(e) => panic!("scenario: {e}"),
    }
}

fn cell_scenario() -> Scenario {
    match Scenario::parse(Path::new("cell.toml"), CELL_TEXT.to_string()) {
        Ok(s) => s,
        Err(e) => panic!("cell scenario: {e}"),
    }
}

/// A fresh directory under the system temp dir.
fn temp_dir(tag: &str) -> PathBuf {
    use std::sync::atomic::{AtomicUsize, Ordering};
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    std::env::temp_dir().join(format!(
        "kairos-plot-{tag}-{}-{nanos}-{}",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ))
}

fn command(xi: f64, subtask: f64) -> Command {
    Command {
        tau: JVec::zeros(),
        task: Some(0),
        phase: if xi > 0.0 {
            Phase::Moving
        } else {
            Phase::Holding
        },
        xi,
        s: -8.0 * xi.ln(),
        a: 1.0,
        zeta: -xi,
        subtask,
    }
}

/// A smooth synthetic motion from `q0` to a posture near the goal, sampled every `dt`.
fn synthetic_trace(scenario: &Scenario) -> Trace {
    let spec = &scenario.arms[0];
    let q0 = spec.q0;
    let q1 = jvec(&[1.2, 1.4, -0.9]);
    let n = scenario.ticks() as usize;
    let t_f = 1.5;
    let samples = (0..=n)
        .map(|i| {
            let t = i as f64 * scenario.dt;
            let u = (t / t_f).min(1.0);
            // Smooth step with zero end velocities.
            let s = u * u * (3.0 - 2.0 * u);
            let sd = if t < t_f {
                6.0 * u * (1.0 - u) / t_f
            } else {
                0.0
            };
            let q = q0 + (q1 - q0) * s;
            let qd = (q1 - q0) * sd;
            let kin = spec.arm.kinematics(&q);
            let x = kin.end_effector();
            let v = kin.jacobian() * qd;
            let xi = 1.0 - s;
            Sample {
                t,
                state: JointState { q, qd },
                x,
                v,
                command: command(xi, 0.5 + 0.3 * s),
            }
        })
        .collect();
    Trace {
        scenario: scenario.name.clone(),
        dt: scenario.dt,
        arms: vec![ArmTrace {
            name: spec.name.clone(),
            dof: spec.arm.dof(),
            base: spec.arm.base(),
            goals: spec.tasks.iter().map(|t| t.goal).collect(),
            samples,
        }],
    }
}

/// Width and height from a PNG's IHDR chunk.
fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert!(
        bytes.len() > 24,
        "too short for a PNG: {} bytes",
        bytes.len()
    );
    assert_eq!(bytes[..8], PNG_SIGNATURE, "not a PNG");
    assert_eq!(&bytes[12..16], b"IHDR", "first chunk is not IHDR");
    let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
    (be(&bytes[16..20]), be(&bytes[20..24]))
}

/// Checks the five files of a one-arm run named `arm`.
fn check_files(dir: &Path, written: &[PathBuf]) {
    // The sizes the figures are drawn at (the paper's aspect ratios), read off the PNGs.
    let expected = [
        ("fig2_tbg.png", (1200, 800)),
        ("fig3_arm.png", (1000, 800)),
        ("fig4_arm.png", (900, 600)),
        ("fig5_arm.png", (1200, 900)),
    ];
    assert_eq!(written.len(), expected.len(), "{written:?}");
    for ((name, size), path) in expected.iter().zip(written) {
        assert_eq!(path, &dir.join(name));
        let bytes = match std::fs::read(path) {
            Ok(b) => b,
            Err(e) => panic!("{}: {e}", path.display()),
        };
        assert!(!bytes.is_empty(), "{name} is empty");
        assert_eq!(png_size(&bytes), *size, "{name}");
    }
}

#[test]
fn synthetic_run_gives_all_figures() {
    let scenario = scenario();
    let trace = synthetic_trace(&scenario);
    // A directory that does not exist yet, two levels deep.
    let dir = temp_dir("synthetic").join("figures");
    let written = match figures(&scenario, &trace, &dir, Format::Png) {
        Ok(w) => w,
        Err(e) => panic!("figures: {e}"),
    };
    check_files(&dir, &written);
    keep_or_remove(dir.parent().unwrap_or(&dir));
}

#[test]
fn recorded_run_gives_all_figures() {
    let scenario = scenario();
    let (_, trace) = match kairos_sim::Timing::as_written(&scenario)
        .map_err(|e| e.to_string())
        .and_then(|t| kairos_sim::run_recorded(&scenario, &t).map_err(|e| e.to_string()))
    {
        Ok(r) => r,
        Err(e) => panic!("run: {e}"),
    };
    let dir = temp_dir("recorded");
    let written = match figures(&scenario, &trace, &dir, Format::Png) {
        Ok(w) => w,
        Err(e) => panic!("figures: {e}"),
    };
    check_files(&dir, &written);
    keep_or_remove(&dir);
}

/// Runs `figures` on a modified trace: it must not panic, and when it succeeds every
/// file it names must be a PNG.
fn survives(tag: &str, edit: impl FnOnce(&mut Trace)) {
    let scenario = scenario();
    let mut trace = synthetic_trace(&scenario);
    edit(&mut trace);
    let dir = temp_dir(tag);
    // A degenerate trace still gives every figure, whole, at its size: what cannot be drawn
    // (non-finite points, an empty series) is left out of the plot, never an error.
    match figures(&scenario, &trace, &dir, Format::Png) {
        Ok(written) => check_files(&dir, &written),
        Err(e) => panic!("{tag}: figures: {e}"),
    }
    keep_or_remove(&dir);
}

/// Removes a test's output unless `KAIROS_KEEP_FIGURES` is set (to look at the figures).
fn keep_or_remove(dir: &Path) {
    if std::env::var_os("KAIROS_KEEP_FIGURES").is_some() {
        eprintln!("figures kept in {}", dir.display());
    } else {
        let _ = std::fs::remove_dir_all(dir);
    }
}

#[test]
fn empty_trace_does_not_panic() {
    survives("empty", |t| t.arms[0].samples.clear());
}

#[test]
fn single_sample_does_not_panic() {
    survives("single", |t| t.arms[0].samples.truncate(1));
}

#[test]
fn constant_series_do_not_panic() {
    survives("constant", |t| {
        let first = t.arms[0].samples[0];
        for s in &mut t.arms[0].samples {
            let time = s.t;
            *s = first;
            s.t = time;
        }
    });
}

#[test]
fn non_finite_values_are_skipped() {
    survives("nonfinite", |t| {
        for (i, s) in t.arms[0].samples.iter_mut().enumerate() {
            match i % 7 {
                0 => s.x.x = f64::NAN,
                1 => s.v = Vec2::new(f64::INFINITY, f64::NEG_INFINITY),
                2 => s.state.qd[0] = f64::NAN,
                3 => s.command.subtask = f64::NAN,
                4 => s.state.q[1] = f64::INFINITY,
                5 => s.t = f64::NAN,
                _ => {}
            }
        }
        t.dt = f64::NAN;
        t.arms[0].goals.push(Vec2::new(f64::NAN, 1.0));
    });
}

#[test]
fn all_non_finite_does_not_panic() {
    survives("allnan", |t| {
        for s in &mut t.arms[0].samples {
            s.t = f64::NAN;
            s.x = Vec2::new(f64::NAN, f64::NAN);
            s.v = Vec2::new(f64::NAN, f64::NAN);
            s.state.q = JVec::from_element(f64::NAN);
            s.state.qd = JVec::from_element(f64::NAN);
            s.command.subtask = f64::NAN;
        }
    });
}

#[test]
fn no_arms_gives_only_fig2() {
    let scenario = scenario();
    let mut trace = synthetic_trace(&scenario);
    trace.arms.clear();
    let dir = temp_dir("noarms");
    let written = match figures(&scenario, &trace, &dir, Format::Png) {
        Ok(w) => w,
        Err(e) => panic!("figures: {e}"),
    };
    assert_eq!(written, vec![dir.join("fig2_tbg.png")]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn unknown_arm_is_an_error() {
    let scenario = scenario();
    let mut trace = synthetic_trace(&scenario);
    let extra = trace.arms[0].clone();
    trace.arms.push(ArmTrace {
        name: "ghost".to_string(),
        ..extra
    });
    let dir = temp_dir("ghost");
    let result = figures(&scenario, &trace, &dir, Format::Png);
    let _ = std::fs::remove_dir_all(&dir);
    match result {
        Err(e) => assert!(e.to_string().contains("ghost"), "{e}"),
        Ok(w) => panic!("expected an error, wrote {w:?}"),
    }
}

#[test]
fn unwritable_output_is_an_error() {
    let scenario = scenario();
    let trace = synthetic_trace(&scenario);
    let dir = temp_dir("blocked");
    // A file where the directory should be.
    if let Err(e) = std::fs::write(&dir, b"not a directory") {
        panic!("{}: {e}", dir.display());
    }
    let result = figures(&scenario, &trace, &dir, Format::Png);
    let _ = std::fs::remove_file(&dir);
    assert!(result.is_err(), "{result:?}");
}

/// Reads a figure and checks it is a PNG of `size`.
fn check_png(path: &Path, size: (u32, u32)) {
    let bytes = match std::fs::read(path) {
        Ok(b) => b,
        Err(e) => panic!("{}: {e}", path.display()),
    };
    assert_eq!(png_size(&bytes), size, "{}", path.display());
}

/// Checks the files of a run of [`CELL_TEXT`]: `fig_cell.png` first, then the rest.
fn check_cell_files(dir: &Path, written: &[PathBuf]) {
    let mut expected = vec![
        ("fig_cell.png".to_string(), FIG_CELL_SIZE),
        ("fig2_tbg.png".to_string(), FIG2_SIZE),
    ];
    for arm in ["left", "right"] {
        expected.push((format!("fig3_{arm}.png"), FIG3_SIZE));
        expected.push((format!("fig4_{arm}.png"), FIG4_SIZE));
        expected.push((format!("fig5_{arm}.png"), FIG5_SIZE));
    }
    assert_eq!(written.len(), expected.len(), "{written:?}");
    for ((name, size), path) in expected.iter().zip(written) {
        assert_eq!(path, &dir.join(name));
        check_png(path, *size);
    }
}

#[test]
fn cell_with_obstacles_gives_the_cell_figure_first() {
    let scenario = cell_scenario();
    assert_eq!(scenario.arms.len(), 2);
    assert_eq!(scenario.obstacles.len(), 2);
    let (_, trace) = match kairos_sim::Timing::as_written(&scenario)
        .map_err(|e| e.to_string())
        .and_then(|t| kairos_sim::run_recorded(&scenario, &t).map_err(|e| e.to_string()))
    {
        Ok(r) => r,
        Err(e) => panic!("run: {e}"),
    };
    let dir = temp_dir("cell");
    let written = match figures(&scenario, &trace, &dir, Format::Png) {
        Ok(w) => w,
        Err(e) => panic!("figures: {e}"),
    };
    assert_eq!(written.first(), Some(&dir.join("fig_cell.png")));
    check_cell_files(&dir, &written);
    keep_or_remove(&dir);
}

#[test]
fn one_arm_without_obstacles_gives_no_cell_figure() {
    let scenario = scenario();
    assert_eq!(scenario.arms.len(), 1);
    assert!(scenario.obstacles.is_empty());
    let (_, trace) = match kairos_sim::Timing::as_written(&scenario)
        .map_err(|e| e.to_string())
        .and_then(|t| kairos_sim::run_recorded(&scenario, &t).map_err(|e| e.to_string()))
    {
        Ok(r) => r,
        Err(e) => panic!("run: {e}"),
    };
    let dir = temp_dir("nocell");
    let written = match figures(&scenario, &trace, &dir, Format::Png) {
        Ok(w) => w,
        Err(e) => panic!("figures: {e}"),
    };
    assert!(!dir.join("fig_cell.png").exists());
    assert!(
        written.iter().all(|p| !p.ends_with("fig_cell.png")),
        "{written:?}"
    );
    check_files(&dir, &written);
    keep_or_remove(&dir);
}

/// A recorded cell run, edited: `figures` must not panic and must still draw the cell.
fn cell_survives(tag: &str, edit: impl FnOnce(&mut Trace)) {
    let scenario = cell_scenario();
    let (_, mut trace) = match kairos_sim::Timing::as_written(&scenario)
        .map_err(|e| e.to_string())
        .and_then(|t| kairos_sim::run_recorded(&scenario, &t).map_err(|e| e.to_string()))
    {
        Ok(r) => r,
        Err(e) => panic!("run: {e}"),
    };
    edit(&mut trace);
    let dir = temp_dir(tag);
    let written = match figures(&scenario, &trace, &dir, Format::Png) {
        Ok(w) => w,
        Err(e) => panic!("figures: {e}"),
    };
    assert_eq!(written.first(), Some(&dir.join("fig_cell.png")));
    for path in &written {
        let bytes = std::fs::read(path).unwrap();
        assert_eq!(bytes[..8], PNG_SIGNATURE, "{}", path.display());
    }
    check_png(&dir.join("fig_cell.png"), FIG_CELL_SIZE);
    keep_or_remove(&dir);
}

#[test]
fn cell_without_samples_does_not_panic() {
    cell_survives("cell-empty", |t| {
        for arm in &mut t.arms {
            arm.samples.clear();
        }
    });
}

#[test]
fn cell_with_one_sample_and_gaps_does_not_panic() {
    cell_survives("cell-odd", |t| {
        t.arms[0].samples.truncate(1);
        for (i, s) in t.arms[1].samples.iter_mut().enumerate() {
            match i % 3 {
                0 => s.t = f64::NAN,
                1 => s.state.q[0] = f64::NAN,
                _ => s.x.y = f64::INFINITY,
            }
        }
    });
}

#[test]
fn cell_without_traced_arms_draws_the_scenario() {
    cell_survives("cell-noarms", |t| t.arms.clear());
}

/// An odd chart: no rows, then a row with non-finite and zero-length bars, a sync group and
/// a dependency naming missing tasks, no clearance — drawn without a panic, as a PNG of
/// the chart's size, and as an SVG.
#[test]
fn odd_gantt_charts_do_not_panic() {
    use kairos_plot::{Gantt, GanttAfter, GanttRow, GanttSync, GanttTask, gantt, gantt_size};
    let empty = Gantt {
        scenario: "empty".into(),
        rows: Vec::new(),
        syncs: Vec::new(),
        afters: Vec::new(),
        makespan: 0.0,
        lower_bound: None,
        proven_bound: None,
        sequential: None,
        margin: 0.05,
        end: 0.0,
        clearance: None,
        self_clearance: None,
    };
    let task = |start: f64, arrival: f64| GanttTask {
        timing: kairos_model::TaskTiming {
            start,
            t_f: arrival - start,
            arrival,
        },
        min_t_f: Some(0.5),
        hold: 0.2,
        note: None,
    };
    let odd = Gantt {
        scenario: "odd".into(),
        rows: vec![GanttRow {
            arm: "a".into(),
            tasks: vec![
                task(f64::NAN, 1.0),
                task(1.0, 1.0),
                task(1.0, f64::INFINITY),
            ],
        }],
        syncs: vec![GanttSync {
            label: "s".into(),
            arrival: 1.0,
            members: vec![(0, 7), (3, 0)],
        }],
        afters: vec![GanttAfter {
            from: (0, 9),
            to: (2, 0),
        }],
        makespan: f64::NAN,
        lower_bound: Some(f64::INFINITY),
        proven_bound: None,
        sequential: Some(1.0),
        margin: 0.05,
        end: f64::NAN,
        clearance: Some(kairos_plot::ClearanceCurve {
            label: "gaps".into(),
            points: vec![(0.0, f64::NAN), (1.0, 0.1), (f64::NAN, 0.2)],
        }),
        // a second curve with gaps of its own
        self_clearance: Some(kairos_plot::ClearanceCurve {
            label: "within an arm".into(),
            points: vec![(0.0, 0.02), (f64::NAN, 0.01), (1.0, f64::INFINITY)],
        }),
    };
    for chart in [&empty, &odd] {
        let dir = temp_dir(&format!("gantt-{}", chart.scenario));
        let png = gantt(&dir, chart, Format::Png).expect("png");
        check_png(&png, gantt_size(chart.rows.len()));
        let svg = gantt(&dir, chart, Format::Svg).expect("svg");
        assert!(std::fs::read(&svg).unwrap().starts_with(b"<svg"));
        keep_or_remove(&dir);
    }
}
