//! The arm processes of `kairos run`: the multi-process options, checked, and the processes
//! started. Without the cargo feature `multi-process` the same names exist with nothing
//! behind them ([`BUILT`] is false, [`Options`] has no value): every run is in-process.

#[cfg(feature = "multi-process")]
pub use built::*;
#[cfg(not(feature = "multi-process"))]
pub use left_out::*;

#[cfg(feature = "multi-process")]
mod built {
    use crate::cli::args::RunArgs;
    use crate::cli::{Failure, kairos_exe};
    use kairos_contract::CommandSource;
    use kairos_runtime::arm::Injected;
    use kairos_runtime::{Mode, WorldOptions};
    use kairos_scenario::{Coupling, Scenario};
    use kairos_sim::multi::{ArmProcesses, MultiOptions};
    use kairos_sim::{RunError, Timing};
    use std::time::Duration;

    /// The multi-process options of a run: the world's and the arms', and (`--transport
    /// zenoh`) its network.
    pub struct Options {
        multi: MultiOptions,
        #[cfg(feature = "zenoh")]
        net: Option<kairos_sim::net::NetRun>,
    }

    /// Real time over a network by default \[Hz\]: what a LAN link holds (docs/network.md).
    pub const NETWORK_RATE_HZ: f64 = 250.0;

    /// A real-time rate above which a network run is warned \[Hz\].
    pub const NETWORK_RATE_WARN_HZ: f64 = 500.0;

    /// Whether this build has the multi-process runtime.
    pub const BUILT: bool = true;

    /// The run's mode (lock-step or real time).
    pub fn run_mode(opts: &Options) -> kairos_contract::RunMode {
        opts.multi.world.mode.run_mode()
    }

    /// The wait strategy as the log names it.
    pub fn wait_name(opts: &Options) -> &'static str {
        opts.multi.world.wait.name()
    }

    /// The network of a `--transport zenoh` run, its flags checked (`None` on iceoryx2).
    #[cfg(feature = "zenoh")]
    fn network(
        args: &RunArgs,
        scenario: &Scenario,
    ) -> Result<Option<kairos_sim::net::NetRun>, Failure> {
        use crate::cli::args::TransportArg;
        if args.transport == TransportArg::Iceoryx2 {
            if !args.arms.is_empty() || args.tls.is_some() || args.insecure {
                return Err(Failure::input(
                    "--arm, --tls and --insecure are for --transport zenoh",
                ));
            }
            return Ok(None);
        }
        let options = kairos_net::NetOptions::new(
            &args.listen,
            args.tls.as_deref(),
            args.insecure,
            args.lease_ms,
        )
        .map_err(|e| Failure::input(format!("--listen: {e}")))?;
        let mut remote = vec![false; scenario.arms.len()];
        for spec in &args.arms {
            let (name, where_) = spec.split_once('=').ok_or_else(|| {
                Failure::input(format!("--arm {spec}: expected NAME=remote or NAME=local"))
            })?;
            let i = scenario
                .arms
                .iter()
                .position(|a| a.name == name)
                .ok_or_else(|| {
                    Failure::input(format!(
                        "--arm {spec}: no arm {name} in the scenario (its arms: {})",
                        scenario
                            .arms
                            .iter()
                            .map(|a| a.name.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ))
                })?;
            remote[i] = match where_ {
                "remote" => true,
                "local" => false,
                _ => {
                    return Err(Failure::input(format!(
                        "--arm {spec}: expected NAME=remote or NAME=local"
                    )));
                }
            };
        }
        if !(args.join_timeout_s > 0.0 && args.join_timeout_s <= 86_400.0) {
            return Err(Failure::input(format!(
                "--join-timeout-s {}: must be positive and at most 86400",
                args.join_timeout_s
            )));
        }
        Ok(Some(kairos_sim::net::NetRun {
            options,
            tls: args.tls.clone(),
            remote,
            relay: None,
        }))
    }

    /// The multi-process options of `kairos run`, checked, and why the wait strategy was
    /// chosen when `--wait` was not given.
    pub fn options(
        args: &RunArgs,
        scenario: &Scenario,
    ) -> Result<(Options, Option<String>), Failure> {
        let (wait, wait_reason) = args
            .wait
            .strategy(args.realtime.is_some(), scenario.arms.len());
        let (processes, cores) = (scenario.arms.len() + 1, kairos_runtime::cores());
        if args.realtime.is_some()
            && wait == kairos_runtime::WaitStrategy::Poll
            && processes > cores
        {
            return Err(Failure::input(format!(
                "--wait poll in real time: {} arm process(es) + the world = {processes} spinning processes on {cores} core(s); a spinner keeps its core until the kernel preempts it, so the others miss their deadlines (4 arms on 2 cores missed 167 227 of 240 000 in 60 s). Use --wait block (the default here) or run at most {} arm(s) per host",
                scenario.arms.len(),
                cores.saturating_sub(1)
            )));
        }
        if args.timeout_ms == 0 || args.hang_timeout_ms == 0 {
            return Err(Failure::input(
                "--timeout-ms and --hang-timeout-ms must be positive",
            ));
        }
        #[cfg(feature = "zenoh")]
        let net = network(args, scenario)?;
        #[cfg(feature = "zenoh")]
        let networked = net.is_some();
        #[cfg(not(feature = "zenoh"))]
        let networked = {
            if args.transport != crate::cli::args::TransportArg::Iceoryx2 {
                return Err(Failure::input(
                    "--transport zenoh: this build of kairos has no network transport (built without the cargo feature `zenoh`)",
                ));
            }
            false
        };
        let mode = match args.realtime {
            None => Mode::LockStep {
                timeout: Duration::from_millis(args.timeout_ms),
            },
            Some(rate) => {
                // Over a network the default is a rate a LAN link holds; a faster one is
                // the user's call, said once.
                let rate_hz = match rate {
                    None if networked => NETWORK_RATE_HZ.min(1.0 / scenario.dt),
                    None => 1.0 / scenario.dt,
                    Some(r) => {
                        if networked && r > NETWORK_RATE_WARN_HZ {
                            errln!(
                                "kairos: warning: --realtime {r} over a network: a round trip over zenoh takes 40-600 µs and a LAN stalls now and then; expect deadline misses above {NETWORK_RATE_WARN_HZ} Hz (docs/network.md)"
                            );
                        }
                        r
                    }
                };
                if !(rate_hz > 0.0 && rate_hz.is_finite() && rate_hz <= 100_000.0) {
                    return Err(Failure::input(format!(
                        "--realtime {rate_hz}: the rate must be a positive number of ticks per second, at most 100000"
                    )));
                }
                if scenario.coupling == Coupling::Continuous {
                    return Err(Failure::input(
                        "--realtime: continuous coupling asks the arms four times per tick, which a paced run cannot; use --coupling sampled",
                    ));
                }
                Mode::RealTime {
                    rate_hz,
                    hold_last: args.hold_last,
                    hang_timeout: Duration::from_millis(args.hang_timeout_ms),
                }
            }
        };
        let on_fault = args.on_fault.into();
        let mut inject = Vec::new();
        for spec in &args.inject_hang {
            let (name, tick) = spec.split_once('@').ok_or_else(|| {
                Failure::input(format!("--inject-hang {spec}: expected NAME@TICK"))
            })?;
            let i = scenario
                .arms
                .iter()
                .position(|a| a.name == name)
                .ok_or_else(|| Failure::input(format!("--inject-hang {spec}: no arm {name}")))?;
            let tick = tick
                .parse()
                .map_err(|_| Failure::input(format!("--inject-hang {spec}: bad tick")))?;
            inject.push((i, Injected::HangAt(tick)));
        }
        for spec in &args.inject_stall {
            let bad = || Failure::input(format!("--inject-stall {spec}: expected NAME@TICK+MS"));
            let (name, rest) = spec.split_once('@').ok_or_else(bad)?;
            let (tick, ms) = rest.split_once('+').ok_or_else(bad)?;
            let i = scenario
                .arms
                .iter()
                .position(|a| a.name == name)
                .ok_or_else(|| Failure::input(format!("--inject-stall {spec}: no arm {name}")))?;
            let (Ok(tick), Ok(ms)) = (tick.parse(), ms.parse()) else {
                return Err(bad());
            };
            inject.push((i, Injected::StallAt { tick, ms }));
        }
        let exe = kairos_exe()?;
        let startup_timeout = if networked {
            Duration::from_secs_f64(args.join_timeout_s)
        } else {
            kairos_runtime::STARTUP_TIMEOUT
        };
        let multi = MultiOptions {
            world: WorldOptions {
                wait,
                mode,
                on_fault,
                startup_timeout,
                dt: scenario.dt,
                readmit: kairos_sim::timing::problem(scenario).is_some(),
            },
            exe,
            exe_args: Vec::new(),
            inject,
        };
        let opts = Options {
            multi,
            #[cfg(feature = "zenoh")]
            net,
        };
        Ok((opts, wait_reason))
    }

    /// The arm processes, started, and said on stderr (their pids, the wait strategy).
    pub fn start(
        scenario: &Scenario,
        timing: &Timing,
        opts: &Options,
        wait_reason: Option<&str>,
    ) -> Result<Arms, RunError> {
        #[cfg(feature = "zenoh")]
        if let Some(net) = &opts.net {
            return start_net(scenario, timing, opts, net, wait_reason);
        }
        let arms = ArmProcesses::start(scenario, timing, &opts.multi)?;
        let list: Vec<String> = arms
            .pids()
            .iter()
            .map(|(n, p)| format!("{n} pid {p}"))
            .collect();
        errln!(
            "kairos: run {}, world pid {}, {} arm process(es): {}",
            arms.prefix(),
            std::process::id(),
            list.len(),
            list.join(", ")
        );
        let why = wait_reason.unwrap_or("given by --wait");
        errln!("kairos: wait {}: {why}", opts.multi.world.wait.name());
        Ok(Arms(arms))
    }

    /// `--transport zenoh`: the world listens, says where, and waits for every arm.
    #[cfg(feature = "zenoh")]
    fn start_net(
        scenario: &Scenario,
        timing: &Timing,
        opts: &Options,
        net: &kairos_sim::net::NetRun,
        wait_reason: Option<&str>,
    ) -> Result<Arms, RunError> {
        let remote: Vec<&str> = scenario
            .arms
            .iter()
            .zip(&net.remote)
            .filter(|(_, r)| **r)
            .map(|(a, _)| a.name.as_str())
            .collect();
        let security = net.options.describe();
        let arms = ArmProcesses::start_net(scenario, timing, &opts.multi, net, |endpoint| {
            errln!(
                "kairos: world pid {} listening on {endpoint} over zenoh; {security}",
                std::process::id()
            );
            if !remote.is_empty() {
                let tls = net
                    .tls
                    .as_ref()
                    .map_or_else(String::new, |_| " --tls DIR".to_owned());
                errln!(
                    "kairos: waiting up to {:.0} s for remote arm(s) {}: on their host(s) run kairos arm --connect {endpoint}{tls} --arm NAME",
                    opts.multi.world.startup_timeout.as_secs_f64(),
                    remote.join(", ")
                );
            }
        })?;
        let list: Vec<String> = arms
            .pids()
            .iter()
            .map(|(n, p)| {
                if *p == 0 {
                    format!("{n} remote")
                } else {
                    format!("{n} pid {p}")
                }
            })
            .collect();
        errln!(
            "kairos: run {}, {} arm(s) joined: {}",
            arms.prefix(),
            list.len(),
            list.join(", ")
        );
        let why = wait_reason.unwrap_or("given by --wait");
        errln!("kairos: wait {}: {why}", opts.multi.world.wait.name());
        Ok(Arms(arms))
    }

    /// The started arm processes; dropped, they are stopped and reaped.
    pub struct Arms(ArmProcesses);

    impl Arms {
        /// Their command source.
        pub fn source(&mut self) -> &mut dyn CommandSource {
            self.0.source()
        }
    }
}

#[cfg(not(feature = "multi-process"))]
mod left_out {
    use crate::cli::Failure;
    use crate::cli::args::RunArgs;
    use kairos_contract::CommandSource;
    use kairos_scenario::Scenario;
    use kairos_sim::{RunError, Timing};

    /// Whether this build has the multi-process runtime.
    pub const BUILT: bool = false;

    /// No multi-process options exist in this build.
    pub enum Options {}

    /// No arm processes exist in this build.
    pub enum Arms {}

    /// The run's mode: there is none.
    pub fn run_mode(opts: &Options) -> kairos_contract::RunMode {
        match *opts {}
    }

    /// The wait strategy as the log names it: there is none.
    pub fn wait_name(opts: &Options) -> &'static str {
        match *opts {}
    }

    impl Arms {
        pub fn source(&mut self) -> &mut dyn CommandSource {
            match *self {}
        }
    }

    /// Never called ([`BUILT`] is false): refuses.
    pub fn options(_: &RunArgs, _: &Scenario) -> Result<(Options, Option<String>), Failure> {
        Err(Failure::input(
            "this build of kairos has no multi-process runtime (built without the cargo feature `multi-process`)",
        ))
    }

    /// Never called: there are no options to start from.
    pub fn start(
        _: &Scenario,
        _: &Timing,
        opts: &Options,
        _: Option<&str>,
    ) -> Result<Arms, RunError> {
        match *opts {}
    }
}

#[cfg(all(test, feature = "multi-process"))]
mod tests {
    use crate::cli::args::{Cli, Command};
    use clap::Parser;

    #[test]
    fn the_command_line_defaults_are_the_runtimes() {
        let Ok(Cli {
            command: Command::Run(args),
            ..
        }) = Cli::try_parse_from(["kairos", "run"])
        else {
            panic!("`kairos run` parses");
        };
        assert_eq!(args.timeout_ms, kairos_runtime::LOCK_STEP_TIMEOUT_MS);
    }
}
