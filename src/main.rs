//! The `kairos` command.

use clap::{Parser, Subcommand};
use kairos::csv::CsvWriter;
use kairos::metrics::Summary;
use kairos::sim::{self, Observer, Recorder};
use kairos::trace::Sample;
use kairos_scenario::{Coupling, Scenario};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "kairos",
    version,
    about = "Schedule and synchronise redundant robot arms that share a workspace"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Schedule a scenario, run every arm (in-process, exact plant) and print a summary.
    /// Without a file, runs the built-in default cell (scenarios/cell/handover.toml).
    Run {
        /// Scenario file (TOML); the built-in default cell if omitted.
        scenario: Option<PathBuf>,
        /// Write the summary as JSON.
        #[arg(long, value_name = "PATH")]
        summary: Option<PathBuf>,
        /// Write one CSV per arm into this directory.
        #[arg(long, value_name = "DIR")]
        csv: Option<PathBuf>,
        /// Write the paper's figures into this directory.
        #[arg(long, value_name = "DIR")]
        plot: Option<PathBuf>,
        /// Override the scenario's controller–plant coupling.
        #[arg(long, value_parser = ["sampled", "continuous"])]
        coupling: Option<String>,
    },
    /// Schedule a scenario and print the schedule.
    Schedule {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// Write the schedule as JSON.
        #[arg(long, value_name = "PATH")]
        json: Option<PathBuf>,
    },
    /// Run a scenario and write the paper's figures (PNG).
    Plot {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// Output directory.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
    },
}

/// A failure and the exit code it maps to: 2 for bad input, 1 for a failed run or output.
struct Failure {
    code: u8,
    message: String,
}

impl Failure {
    fn input(message: impl ToString) -> Self {
        Self {
            code: 2,
            message: message.to_string(),
        }
    }
    fn run(message: impl ToString) -> Self {
        Self {
            code: 1,
            message: message.to_string(),
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run {
            scenario,
            summary,
            csv,
            plot,
            coupling,
        } => run(
            scenario.as_deref(),
            summary.as_deref(),
            csv.as_deref(),
            plot.as_deref(),
            coupling.as_deref(),
        ),
        Command::Schedule { scenario, json } => schedule_only(&scenario, json.as_deref()),
        Command::Plot { scenario, out } => run(Some(&scenario), None, None, Some(&out), None),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("kairos: {}", f.message);
            ExitCode::from(f.code)
        }
    }
}

struct Both<'a>(Option<&'a mut CsvWriter>, Option<&'a mut Recorder>);

impl Observer for Both<'_> {
    fn observe(&mut self, arm: usize, sample: &Sample) {
        if let Some(c) = self.0.as_deref_mut() {
            c.observe(arm, sample);
        }
        if let Some(r) = self.1.as_deref_mut() {
            r.observe(arm, sample);
        }
    }
}

/// The built-in default cell: a synchronised handover between two arms.
const DEFAULT_CELL: &str = include_str!("../scenarios/cell/handover.toml");
const DEFAULT_LABEL: &str = "<built-in default cell: scenarios/cell/handover.toml>";

fn load(path: Option<&Path>) -> Result<(Scenario, PathBuf), Failure> {
    match path {
        Some(p) => Ok((Scenario::load(p).map_err(Failure::input)?, p.to_owned())),
        None => {
            let label = PathBuf::from(DEFAULT_LABEL);
            let s = Scenario::parse(&label, DEFAULT_CELL.to_owned()).map_err(Failure::input)?;
            Ok((s, label))
        }
    }
}

fn schedule_only(path: &Path, json: Option<&Path>) -> Result<(), Failure> {
    let (mut scenario, _) = load(Some(path))?;
    let Some(schedule) = kairos::plan::schedule(&mut scenario).map_err(Failure::input)? else {
        return Err(Failure::input(format!(
            "{}: an arm uses the apf controller, which cannot be retimed: nothing to schedule",
            path.display()
        )));
    };
    print_schedule(&scenario, &schedule);
    if let Some(p) = json {
        let report = kairos::report::ScheduleReport::new(&scenario, &schedule);
        let text = serde_json::to_string_pretty(&report)
            .map_err(|e| Failure::run(format!("schedule: {e}")))?;
        write_file(p, &(text + "\n"))
            .map_err(|e| Failure::run(format!("{}: cannot write schedule: {e}", p.display())))?;
        println!("schedule: {}", p.display());
    }
    Ok(())
}

/// Writes an output file, creating its directory if needed.
fn write_file(path: &Path, text: &str) -> std::io::Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    std::fs::write(path, text)
}

fn print_schedule(s: &Scenario, sch: &kairos_schedule::Schedule) {
    println!("schedule of {}: margin {} m", s.name, s.margin);
    println!(
        "  {:<12} {:>4} {:>16} {:>8} {:>8} {:>8} {:>10} {:>12}",
        "arm", "task", "goal [m]", "start", "t_f", "arrival", "min t_f", "clearance"
    );
    for (arm, times) in s.arms.iter().zip(&sch.tasks) {
        for (k, (t, spec)) in times.iter().zip(&arm.tasks).enumerate() {
            println!(
                "  {:<12} {:>4} {:>16} {:>8.3} {:>8.3} {:>8.3} {:>10.3} {:>12.4}",
                arm.name,
                k + 1,
                format!("({:.3}, {:.3})", spec.goal.x, spec.goal.y),
                t.start,
                t.t_f,
                t.arrival,
                t.min_t_f,
                t.predicted_clearance
            );
        }
    }
    println!(
        "  makespan {:.3} s; lower bound (no collisions) {:.3} s ({:.2}x); sequential {:.3} s ({:.2}x); predicted min clearance {:.4} m",
        sch.makespan,
        sch.lower_bound,
        sch.makespan / sch.lower_bound.max(f64::MIN_POSITIVE),
        sch.sequential_makespan,
        sch.makespan / sch.sequential_makespan.max(f64::MIN_POSITIVE),
        sch.predicted_min_clearance
    );
}

fn run(
    path: Option<&Path>,
    summary_path: Option<&Path>,
    csv_dir: Option<&Path>,
    plot_dir: Option<&Path>,
    coupling: Option<&str>,
) -> Result<(), Failure> {
    let (mut scenario, path) = load(path)?;
    let path = path.as_path();
    match coupling {
        Some("continuous") => scenario.coupling = Coupling::Continuous,
        Some(_) => scenario.coupling = Coupling::Sampled,
        None => {}
    }
    // Scheduled for the coupling it will run with: the scheduler certifies that execution.
    let schedule = kairos::plan::schedule(&mut scenario).map_err(Failure::input)?;
    if let Some(sch) = &schedule {
        print_schedule(&scenario, sch);
    }
    let mut csv = match csv_dir {
        Some(dir) => {
            let arms: Vec<_> = scenario
                .arms
                .iter()
                .map(|a| (a.name.clone(), a.arm.dof()))
                .collect();
            Some(CsvWriter::create(dir, &arms).map_err(|e| {
                Failure::run(format!("{}: cannot write CSV files: {e}", dir.display()))
            })?)
        }
        None => None,
    };
    let mut recorder = plot_dir.map(|_| Recorder::new(&scenario));
    let mut summary = sim::run(&scenario, &mut Both(csv.as_mut(), recorder.as_mut()))
        .map_err(|e| Failure::run(format!("{}: run failed: {e}", path.display())))?;
    summary.schedule = schedule.as_ref().map(Into::into);
    print_summary(&summary);
    if let Some(p) = summary_path {
        let json = serde_json::to_string_pretty(&summary)
            .map_err(|e| Failure::run(format!("summary: {e}")))?;
        write_file(p, &(json + "\n"))
            .map_err(|e| Failure::run(format!("{}: cannot write summary: {e}", p.display())))?;
        println!("summary: {}", p.display());
    }
    if let (Some(c), Some(dir)) = (csv, csv_dir) {
        let files = c
            .finish()
            .map_err(|e| Failure::run(format!("{}: cannot write CSV files: {e}", dir.display())))?;
        println!("csv: {} file(s) in {}", files.len(), dir.display());
    }
    if let (Some(rec), Some(dir)) = (recorder, plot_dir) {
        let files = kairos::plot::figures(&scenario, &rec.0, dir)
            .map_err(|e| Failure::run(format!("{}: cannot write figures: {e}", dir.display())))?;
        for f in files {
            println!("figure: {}", f.display());
        }
    }
    Ok(())
}

fn print_summary(s: &Summary) {
    println!(
        "{}: {} ticks of {} s ({} coupling)",
        s.scenario, s.ticks, s.dt, s.coupling
    );
    for arm in &s.arms {
        println!("arm {}", arm.name);
        println!(
            "  {:>4} {:>16} {:>8} {:>8} {:>8} {:>12} {:>10} {:>11} {:>12} {:>10} {:>10}",
            "task",
            "goal [m]",
            "start",
            "t_f",
            "arrival",
            "error [m]",
            "<1mm at",
            "peak [m/s]",
            "|qd| after",
            "Q start",
            "Q end"
        );
        for (k, t) in arm.tasks.iter().enumerate() {
            let within = t
                .time_within_1mm
                .map_or_else(|| "never".to_owned(), |v| format!("{v:.3}"));
            println!(
                "  {:>4} {:>16} {:>8.3} {:>8.3} {:>8.3} {:>12.3e} {:>10} {:>5.3}@{:<5.3} {:>12.3e} {:>10.4} {:>10.4}",
                k + 1,
                format!("({:.3}, {:.3})", t.goal[0], t.goal[1]),
                t.start,
                t.t_f,
                t.arrival,
                t.arrival_error,
                within,
                t.peak_speed,
                t.peak_speed_time,
                t.max_joint_speed_after,
                t.subtask_start,
                t.subtask_end
            );
        }
        let q: Vec<String> = arm.final_q.iter().map(|v| format!("{v:.6}")).collect();
        println!("  final q = [{}] rad", q.join(", "));
    }
    if !s.clearance.is_empty() {
        println!("clearance (measured every tick)");
        for c in &s.clearance {
            println!(
                "  {:<28} min {:>9.4} m at {:>7.3} s, {} tick(s) in contact",
                c.pair, c.min, c.time, c.contacts
            );
        }
    }
}
