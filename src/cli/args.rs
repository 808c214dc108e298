//! The command line's arguments (clap derive): every subcommand and flag, and the choices
//! of `--wait`, `--coupling` and `--on-fault` as value enums.

use clap::{Parser, Subcommand, ValueEnum};
use kairos_log::LogCompression;
#[cfg(feature = "multi-process")]
use kairos_runtime::{OnFault, WaitStrategy};
use kairos_scenario::{Coupling, PlantKind};
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "kairos",
    version = env!("KAIROS_VERSION"),
    about = "Schedule and synchronise redundant robot arms that share a workspace"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand)]
pub enum Command {
    /// Schedule a scenario, run it — the world in this process, one `kairos arm` process
    /// per arm over iceoryx2 shared memory — and print a summary. Without a file, runs the
    /// built-in default cell (scenarios/cell/handover.toml).
    Run(RunArgs),
    /// Serve arms of a run: started by `kairos run` (setup on stdin), or on another host
    /// with --connect, joining a world started with `--transport zenoh` (setup over the
    /// network; one thread per --arm).
    #[cfg(feature = "multi-process")]
    Arm(ArmArgs),
    /// Make certificates for mutual TLS across hosts: a lab CA (DIR/ca.pem, its key
    /// DIR/ca-key.pem) and, per --host, DIR/HOST/{ca,cert,key}.pem — what that host's
    /// `--tls DIR/HOST` reads.
    #[cfg(feature = "zenoh")]
    Certs {
        /// The directory to write (it must not hold a CA yet).
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// A host to certify (repeat for each; the world's host too).
        #[arg(long = "host", value_name = "NAME", required = true)]
        hosts: Vec<String>,
    },
    /// Summarise a run log: channels, counts, rates, attachments, metadata, and the physics
    /// (per task arrival error, joint speed after arrival; clearances) recomputed from it.
    Inspect {
        /// The log (.mcap).
        log: PathBuf,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Run-log tools.
    Log {
        #[command(subcommand)]
        what: LogWhat,
    },
    /// Measure the multi-process runtime on this machine (see docs/performance.md).
    #[cfg(feature = "multi-process")]
    Bench {
        #[command(subcommand)]
        what: BenchWhat,
    },
    /// Remove the iceoryx2 leftovers of killed kairos runs (runs still alive are kept).
    #[cfg(feature = "multi-process")]
    Clean {
        /// Also remove runs whose files changed in the last 10 s (none may be starting).
        #[arg(long)]
        now: bool,
    },
    /// Validate scenario and sweep files without running them: every key and value, and a
    /// scenario's schedule (a sweep file: every base and every axis value). Exit 0 when all
    /// are fine (one summary line each), 2 with each error located otherwise.
    Check {
        /// Scenario or sweep files (a sweep file has `base` or `[cells]`).
        #[arg(required = true)]
        files: Vec<PathBuf>,
    },
    /// Print the JSON Schema of scenario or sweep files, or write both (schemas/*.schema.json
    /// are generated this way: `kairos schema --write schemas`).
    Schema {
        /// Which schema to print.
        #[arg(value_enum, conflicts_with = "write")]
        which: Option<SchemaWhich>,
        /// Write scenario.schema.json and sweep.schema.json into this directory.
        #[arg(long, value_name = "DIR")]
        write: Option<PathBuf>,
    },
    /// Schedule a scenario and print the schedule.
    Schedule {
        /// Scenario file (TOML).
        scenario: PathBuf,
        #[command(flatten)]
        method: MethodArgs,
        /// Say, for every task, what binds its start and its duration, and what delays it
        /// (also under `explain` in the JSON).
        #[arg(long)]
        explain: bool,
        /// Write the schedule as JSON.
        #[arg(long, value_name = "PATH")]
        json: Option<PathBuf>,
        /// Write the schedule's Gantt chart (gantt.png or .svg) into this directory, over
        /// the smallest clearance the schedule predicts.
        #[arg(long, value_name = "DIR")]
        plot: Option<PathBuf>,
        /// The chart's file format.
        #[arg(long, value_enum, default_value_t = FormatArg::Png)]
        format: FormatArg,
    },
    /// Run many variants of scenarios (a grid or random draws over any field, repeats) in
    /// parallel in this process, into one deterministic results table (DIR/results.jsonl,
    /// DIR/results.csv); shards for cluster job arrays, and their merge.
    Sweep(SweepArgs),
    /// Write the paper's figures and the Gantt chart of a run: of a scenario (run now, in
    /// this process), or of a run log (.mcap, read back; nothing is re-run).
    Plot {
        /// Scenario file (TOML) or run log (MCAP).
        input: PathBuf,
        /// Output directory.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// The figures' file format.
        #[arg(long, value_enum, default_value_t = FormatArg::Png)]
        format: FormatArg,
    },
    /// Write a Foxglove layout (Layouts → Import from file…) for the logs of a scenario:
    /// the 3D scene, per-arm plots (error, ξ, a, torques against their limits, joint
    /// speeds), every pair's clearance against the margin, the event log.
    FoxgloveLayout {
        /// Scenario file (TOML), or a run log (MCAP): the scenario it carries.
        input: PathBuf,
        /// The layout file to write (JSON).
        #[arg(long, value_name = "FILE")]
        out: PathBuf,
    },
}

/// A figure file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FormatArg {
    /// Bitmap (.png).
    Png,
    /// Vector graphics (.svg).
    Svg,
}

impl From<FormatArg> for kairos_plot::Format {
    fn from(f: FormatArg) -> Self {
        match f {
            FormatArg::Png => kairos_plot::Format::Png,
            FormatArg::Svg => kairos_plot::Format::Svg,
        }
    }
}

#[derive(Subcommand)]
pub enum LogWhat {
    /// Turn the .partial log of a killed run into a valid, indexed MCAP file (every complete
    /// chunk kept). Nothing is written to OUT on error.
    Recover {
        /// The damaged log.
        input: PathBuf,
        /// The file to write.
        output: PathBuf,
        /// Replace a file at OUTPUT (a log is never replaced otherwise).
        #[arg(long)]
        force: bool,
    },
}

#[derive(Subcommand)]
pub enum BenchWhat {
    /// The cost of logging: lock-step ticks/s with and without the log, bytes per
    /// arm-tick, messages/s; real-time misses with and without the log.
    Log {
        /// Arms of the lock-step runs.
        #[arg(long, default_value_t = 4)]
        arms: usize,
        /// Lock-step ticks per run.
        #[arg(long, default_value_t = 20_000)]
        ticks: u64,
        /// Runs of each kind (the best counts).
        #[arg(long, default_value_t = 3)]
        repeats: usize,
        /// Arms of the real-time runs.
        #[arg(long, default_value_t = 8)]
        realtime_arms: usize,
        /// Seconds per real-time run (0: skip).
        #[arg(long, default_value_t = 60.0)]
        realtime_secs: f64,
        /// Where the temporary log goes.
        #[arg(long, value_name = "DIR", default_value = "runs")]
        dir: PathBuf,
        /// The compressions to measure (one row each).
        #[arg(
            long,
            value_enum,
            value_delimiter = ',',
            default_value = "zstd,lz4,none"
        )]
        compression: Vec<CompressionArg>,
    },
    /// Lock-step ticks/s and round trips per wait strategy; real-time misses and latency.
    Ipc(IpcArgs),
}

/// Which file format's schema.
#[derive(Clone, Copy, ValueEnum)]
pub enum SchemaWhich {
    /// Scenario files.
    Scenario,
    /// Sweep files.
    Sweep,
}

#[derive(clap::Args)]
pub struct IpcArgs {
    /// Arm counts for lock-step.
    #[arg(long, value_delimiter = ',', default_value = "1,4,8")]
    pub arms: Vec<usize>,
    /// Wait strategies for lock-step.
    #[arg(long, value_delimiter = ',', default_value = "poll,yield,block,hybrid")]
    pub wait: Vec<WaitArg>,
    /// Lock-step ticks per run.
    #[arg(long, default_value_t = 20_000)]
    pub ticks: u64,
    /// Arm counts for real time.
    #[arg(long, value_delimiter = ',', default_value = "4,8")]
    pub realtime_arms: Vec<usize>,
    /// Seconds per real-time run (0: skip).
    #[arg(long, default_value_t = 60.0)]
    pub realtime_secs: f64,
    /// Wait strategies of the real-time runs (each for every real-time arm count).
    #[arg(long, value_delimiter = ',', default_value = "poll,yield,block,hybrid")]
    pub realtime_wait: Vec<WaitArg>,
    /// Real-time rates [Hz], each for every real-time arm count and strategy.
    #[arg(long, value_delimiter = ',', default_value = "1000")]
    pub realtime_rates: Vec<f64>,
    /// The transports to measure, one after the other in this run (iceoryx2, zenoh: every
    /// arm a local process joining over zenoh on loopback).
    #[arg(long, value_enum, value_delimiter = ',', default_value = "iceoryx2")]
    pub transport: Vec<TransportArg>,
    /// zenoh: also measure through a relay delaying each direction by MS (a LAN's link).
    #[arg(long, value_name = "MS")]
    pub delay_ms: Option<f64>,
    /// zenoh relay: jitter, ± MS uniform.
    #[arg(long, value_name = "MS", default_value_t = 0.1)]
    pub jitter_ms: f64,
    /// zenoh relay: a stall of --stall-ms every S seconds (a congested switch; 0: none).
    #[arg(long, value_name = "S", default_value_t = 0.0)]
    pub stall_every_s: f64,
    /// zenoh relay: the stall's length.
    #[arg(long, value_name = "MS", default_value_t = 20.0)]
    pub stall_ms: f64,
    /// zenoh: the liveliness lease every end announces [ms], as `kairos run --lease-ms`
    /// (a host this much slower than its deadlines — a loaded VM — ends the run as lost).
    #[arg(long, value_name = "MS", default_value_t = 150)]
    pub lease_ms: u64,
    /// Write the figures as JSON.
    #[arg(long, value_name = "PATH")]
    pub json: Option<PathBuf>,
}

#[derive(clap::Args)]
pub struct RunArgs {
    /// Scenario file (TOML); the built-in default cell if omitted.
    pub scenario: Option<PathBuf>,
    #[command(flatten)]
    pub method: MethodArgs,
    /// Write the summary as JSON.
    #[arg(long, value_name = "PATH")]
    pub summary: Option<PathBuf>,
    /// Write one CSV per arm into this directory.
    #[arg(long, value_name = "DIR")]
    pub csv: Option<PathBuf>,
    /// Write the paper's figures and the schedule's Gantt chart into this directory.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
    /// The figures' file format.
    #[arg(long, value_enum, default_value_t = FormatArg::Png)]
    pub plot_format: FormatArg,
    /// Override the scenario's controller–plant coupling.
    #[arg(long, value_enum)]
    pub coupling: Option<CouplingArg>,
    /// Override the scenario's physics plant (its options then take their defaults).
    #[arg(long, value_enum)]
    pub plant: Option<PlantArg>,
    /// Run the file's own timing: every task at its `start` and `t_f`, no scheduling
    /// (tasks without `t_f` are refused) — to see what the scheduler prevents.
    #[arg(long)]
    pub as_written: bool,
    /// Run every controller in this process, without IPC (the reference: lock-step
    /// multi-process runs give bit-identical results).
    #[arg(long)]
    pub in_process: bool,
    /// How processes wait for each other's samples; `auto`: hybrid in lock-step; in real
    /// time yield when every process has a core to spare, else block (docs/performance.md,
    /// "Real time under load"); the run prints which and why.
    #[arg(long, value_enum, default_value_t = RunWait::Auto)]
    pub wait: RunWait,
    /// Pace the run by the wall clock at HZ ticks per second (default 1/dt); commands that
    /// miss their tick are counted and replaced (last command, then the hold law).
    #[arg(long, value_name = "HZ", num_args = 0..=1)]
    pub realtime: Option<Option<f64>>,
    /// Lock-step: an arm that does not answer one request within this many ms is hung.
    // its default is kairos_runtime::LOCK_STEP_TIMEOUT_MS (src/cli/processes.rs tests it)
    #[arg(long, value_name = "MS", default_value_t = 1000)]
    pub timeout_ms: u64,
    /// Real time: an arm silent this many ms is hung.
    #[arg(long, value_name = "MS", default_value_t = 100)]
    pub hang_timeout_ms: u64,
    /// Real time: misses in a row during which the arm's last command is still applied
    /// (then the hold law).
    #[arg(long, value_name = "TICKS", default_value_t = 3)]
    pub hold_last: u32,
    /// What an arm fault does: stop the run, or hold that arm and go on.
    #[arg(long, value_enum, default_value_t = OnFaultArg::Stop)]
    pub on_fault: OnFaultArg,
    /// Online re-timing: at a disturbance (`[[disturbances]]`) re-time the affected tasks
    /// of every arm (`on`), or move only the disturbed arm's own tasks (`off`).
    #[arg(long, value_enum, default_value_t = OnOff::On)]
    pub retime: OnOff,
    /// Write the run's MCAP log here (default: runs/<scenario>-<UTC time>.mcap).
    #[arg(long, value_name = "PATH", conflicts_with = "no_log")]
    pub log: Option<PathBuf>,
    /// Do not write a log.
    #[arg(long)]
    pub no_log: bool,
    /// Replace a finished log at the --log path (a log is never replaced otherwise).
    #[arg(long)]
    pub force: bool,
    /// Flush the log every S seconds of simulated time (a killed run loses at most that).
    #[arg(long, value_name = "S", default_value_t = 0.5)]
    pub log_flush: f64,
    /// Rate of the log's /scene channel [Hz of simulated time].
    #[arg(long, value_name = "HZ", default_value_t = 50.0)]
    pub scene_rate: f64,
    /// Rate of the log's /clearance channel [Hz of simulated time].
    #[arg(long, value_name = "HZ", default_value_t = 50.0)]
    pub clearance_rate: f64,
    /// The log's chunk compression (Foxglove, `kairos inspect` and `kairos log recover` read
    /// all three).
    #[arg(long, value_enum, default_value_t = CompressionArg::Zstd)]
    pub log_compression: CompressionArg,
    /// How the world reaches its arms: iceoryx2 shared memory (one machine), or zenoh (arms
    /// on other hosts: --listen, --arm NAME=remote, --tls; docs/network.md).
    #[arg(long, value_enum, default_value_t = TransportArg::Iceoryx2)]
    pub transport: TransportArg,
    /// zenoh: the endpoint the world listens on (tcp/ADDR:PORT, tls/ADDR:PORT; port 0: any).
    #[arg(long, value_name = "ENDPOINT", default_value = "tcp/127.0.0.1:7447")]
    pub listen: String,
    /// zenoh: arm NAME is started on another host (NAME=remote) and joins with `kairos arm
    /// --connect`; the others are started here (NAME=local, the default).
    #[arg(long = "arm", value_name = "NAME=remote")]
    pub arms: Vec<String>,
    /// zenoh: mutual TLS with the certificates in DIR (ca.pem, cert.pem, key.pem; `kairos
    /// certs` makes them).
    #[arg(long, value_name = "DIR")]
    pub tls: Option<PathBuf>,
    /// zenoh: plain TCP off loopback (anyone who reaches the endpoint can join).
    #[arg(long)]
    pub insecure: bool,
    /// zenoh: the liveliness lease [ms]; a host silent this long is a fault of its arms.
    #[arg(long, value_name = "MS", default_value_t = 150)]
    pub lease_ms: u64,
    /// zenoh: how long the world waits for every arm to join [s].
    #[arg(long, value_name = "S", default_value_t = 120.0)]
    pub join_timeout_s: f64,
    /// Tests: make arm NAME stop answering at tick TICK (NAME@TICK).
    #[arg(long, hide = true, value_name = "NAME@TICK")]
    pub inject_hang: Vec<String>,
    /// Tests: make arm NAME stop answering at tick TICK for MS milliseconds, then go on
    /// (NAME@TICK+MS).
    #[arg(long, hide = true, value_name = "NAME@TICK+MS")]
    pub inject_stall: Vec<String>,
}

impl Default for RunArgs {
    fn default() -> Self {
        Self {
            scenario: None,
            method: MethodArgs::default(),
            summary: None,
            csv: None,
            plot: None,
            plot_format: FormatArg::Png,
            coupling: None,
            plant: None,
            as_written: false,
            in_process: false,
            wait: RunWait::Auto,
            realtime: None,
            timeout_ms: 1000,
            hang_timeout_ms: 100,
            hold_last: 3,
            on_fault: OnFaultArg::Stop,
            retime: OnOff::On,
            inject_hang: Vec::new(),
            inject_stall: Vec::new(),
            transport: TransportArg::Iceoryx2,
            listen: "tcp/127.0.0.1:7447".into(),
            arms: Vec::new(),
            tls: None,
            insecure: false,
            lease_ms: 150,
            join_timeout_s: 120.0,
            log: None,
            no_log: false,
            force: false,
            log_flush: 0.5,
            scene_rate: 50.0,
            clearance_rate: 50.0,
            log_compression: CompressionArg::Zstd,
        }
    }
}

/// `kairos arm`'s arguments.
#[derive(clap::Args, Debug, Default)]
pub struct ArmArgs {
    /// The arm's name (for `ps`; the setup on stdin says which arm it is).
    #[arg(long)]
    pub name: Option<String>,
    /// Join the world listening at ENDPOINT over zenoh (tcp/HOST:PORT, tls/HOST:PORT).
    #[arg(long, value_name = "ENDPOINT")]
    pub connect: Option<String>,
    /// With --connect: the arm to serve (repeat to serve several from this host).
    #[arg(long = "arm", value_name = "NAME", requires = "connect")]
    pub arms: Vec<String>,
    /// With --connect: mutual TLS with the certificates in DIR (ca.pem, cert.pem, key.pem).
    #[arg(long, value_name = "DIR", requires = "connect")]
    pub tls: Option<PathBuf>,
    /// With --connect: plain TCP off loopback.
    #[arg(long, requires = "connect")]
    pub insecure: bool,
    /// With --connect: the liveliness lease this host announces [ms].
    #[arg(long, value_name = "MS", default_value_t = 150)]
    pub lease_ms: u64,
    /// With --connect: how long to try to reach the world and be given the setup [s].
    #[arg(long, value_name = "S", default_value_t = 10.0)]
    pub join_timeout_s: f64,
}

/// How the world reaches its arms (`--transport`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum TransportArg {
    /// iceoryx2 shared memory: every arm a child process on this machine.
    #[value(alias = "shm")]
    Iceoryx2,
    /// zenoh: arms on this or other hosts, over TCP or TLS.
    Zenoh,
}

/// A log's chunk compression.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum CompressionArg {
    /// zstd level 1: the smallest files.
    Zstd,
    /// lz4: cheaper to write, larger files.
    Lz4,
    /// Uncompressed.
    None,
}

impl From<CompressionArg> for LogCompression {
    fn from(c: CompressionArg) -> Self {
        match c {
            CompressionArg::Zstd => LogCompression::Zstd,
            CompressionArg::Lz4 => LogCompression::Lz4,
            CompressionArg::None => LogCompression::None,
        }
    }
}

/// How processes wait for each other's samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum WaitArg {
    /// Busy-spin.
    Poll,
    /// Spin with `sched_yield`.
    Yield,
    /// Block on the event at once.
    Block,
    /// Yield for 50 µs, then block.
    Hybrid,
}

#[cfg(feature = "multi-process")]
impl From<WaitArg> for WaitStrategy {
    fn from(w: WaitArg) -> Self {
        match w {
            WaitArg::Poll => WaitStrategy::Poll,
            WaitArg::Yield => WaitStrategy::Yield,
            WaitArg::Block => WaitStrategy::Block,
            WaitArg::Hybrid => WaitStrategy::Hybrid,
        }
    }
}

/// `kairos run --wait`: a strategy, or `auto` (chosen per mode, arm count and cores).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum RunWait {
    /// The default for the mode, the arm count and the cores (`kairos_runtime::default_wait`).
    Auto,
    /// Busy-spin.
    Poll,
    /// Spin with `sched_yield`.
    Yield,
    /// Block on the event at once.
    Block,
    /// Yield for 50 µs, then block.
    Hybrid,
}

#[cfg(feature = "multi-process")]
impl RunWait {
    /// The strategy for a run of `arms` arm processes, real-time paced or not, on this
    /// machine's cores; with the reason when it was chosen for the user (`auto`).
    pub fn strategy(self, realtime: bool, arms: usize) -> (WaitStrategy, Option<String>) {
        let given = match self {
            RunWait::Auto => {
                let c = kairos_runtime::default_wait(realtime, arms, kairos_runtime::cores());
                return (c.strategy, Some(c.reason));
            }
            RunWait::Poll => WaitStrategy::Poll,
            RunWait::Yield => WaitStrategy::Yield,
            RunWait::Block => WaitStrategy::Block,
            RunWait::Hybrid => WaitStrategy::Hybrid,
        };
        (given, None)
    }
}

/// The controller–plant coupling.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum CouplingArg {
    /// Command computed once per tick and held.
    Sampled,
    /// Controller re-evaluated at every integrator stage.
    Continuous,
}

impl From<CouplingArg> for Coupling {
    fn from(c: CouplingArg) -> Self {
        match c {
            CouplingArg::Sampled => Coupling::Sampled,
            CouplingArg::Continuous => Coupling::Continuous,
        }
    }
}

/// A switch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum OnOff {
    /// On.
    On,
    /// Off.
    Off,
}

/// What an arm fault does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum OnFaultArg {
    /// End the run at that tick.
    Stop,
    /// Hold the faulted arm, let the others finish.
    Hold,
}

#[cfg(feature = "multi-process")]
impl From<OnFaultArg> for OnFault {
    fn from(f: OnFaultArg) -> Self {
        match f {
            OnFaultArg::Stop => OnFault::Stop,
            OnFaultArg::Hold => OnFault::Hold,
        }
    }
}

/// The physics plant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PlantArg {
    /// The controller's own model (RK4).
    Exact,
    /// rapier2d multibodies with contacts.
    Rapier,
}

impl From<PlantArg> for PlantKind {
    fn from(p: PlantArg) -> Self {
        match p {
            PlantArg::Exact => PlantKind::Exact,
            PlantArg::Rapier => PlantKind::Rapier,
        }
    }
}

#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct SweepArgs {
    #[command(subcommand)]
    pub what: Option<SweepWhat>,
    /// The sweep file (TOML).
    #[arg(required = true)]
    pub sweep: Option<PathBuf>,
    /// Output directory (default: sweeps/NAME); a shard writes to DIR/shard-I.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Worker threads (default: the machine's cores).
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Run only variants i with i mod N = I (default: from a Slurm array job, or from
    /// JOB_COMPLETION_INDEX with --shard-count).
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// The number of shards of a Kubernetes Indexed Job (with JOB_COMPLETION_INDEX).
    #[arg(long, value_name = "N")]
    pub shard_count: Option<u64>,
    /// Keep the rows DIR holds already and run the rest.
    #[arg(long)]
    pub resume: bool,
    /// Write each variant's MCAP run log to DIR/logs/variant-<index>.mcap.
    #[arg(long)]
    pub logs: bool,
    /// Also write the report's figures (PNG and SVG) into OUTDIR.
    #[arg(long, value_name = "OUTDIR")]
    pub plot: Option<PathBuf>,
    /// Also write the report as JSON to PATH.
    #[arg(long, value_name = "PATH")]
    pub json: Option<PathBuf>,
}

#[derive(Subcommand)]
pub enum SweepWhat {
    /// Combine shard outputs into exactly the bytes of a one-machine run.
    Merge {
        /// The shards' directories.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Where the merged sweep goes.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
    },
    /// Print the scenario of one variant (row INDEX) as the sweep ran it, from the inputs
    /// its directory keeps: `kairos run` of it reproduces the row's figures.
    Show {
        /// The sweep's output directory.
        dir: PathBuf,
        /// The row's index (the `index` column of results.csv).
        index: u64,
    },
    /// Print a finished sweep's report: rows by status, and per metric min / median / p95
    /// / max, overall and by each axis value (also printed at the end of every sweep).
    Report {
        /// The sweep's output directory (a whole sweep, a shard, or a merge).
        dir: PathBuf,
        /// Write the figures (PNG and SVG) into OUTDIR: each metric against each axis,
        /// and a histogram per metric.
        #[arg(long, value_name = "OUTDIR")]
        plot: Option<PathBuf>,
        /// Write the report as JSON to PATH.
        #[arg(long, value_name = "PATH")]
        json: Option<PathBuf>,
    },
}

/// How the scheduler times the tasks (overrides the scenario's `[schedule]`).
#[derive(Debug, Clone, Default, clap::Args)]
pub struct MethodArgs {
    /// Improve the greedy's schedule by branch and bound and prove a lower bound
    /// (`[schedule] method = "optimal"`); Ctrl-C stops it with the best schedule so far.
    #[arg(long)]
    pub optimize: bool,
    /// The optimiser's wall-clock budget (default 10 s, or the scenario's).
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true)]
    pub time_limit: Option<f64>,
}
