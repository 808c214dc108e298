//! The small subcommands: `arm`, `inspect`, `log recover`, `clean`.

use super::Failure;
#[cfg(feature = "multi-process")]
use signal_hook::consts::{SIGINT, SIGTERM};
use std::path::Path;
#[cfg(feature = "multi-process")]
use std::{sync::Arc, sync::atomic::AtomicBool, time::Duration};

/// `kairos arm`: serve one arm for the world that started this process, or (`--connect`)
/// the named arms of a world across the network.
#[cfg(feature = "multi-process")]
pub fn arm(args: &super::args::ArmArgs) -> Result<(), Failure> {
    // Ctrl-C (and `timeout`, systemd, `kill -TERM -PGID`) reach the whole process group;
    // the world stops the arms itself, after its own clean stop. SIGKILL still kills.
    let ignored = Arc::new(AtomicBool::new(false));
    for sig in [SIGINT, SIGTERM] {
        signal_hook::flag::register(sig, Arc::clone(&ignored))
            .map_err(|e| Failure::run(format!("arm: cannot install the signal handler: {e}")))?;
    }
    if let Some(endpoint) = &args.connect {
        return remote_arms(endpoint, args);
    }
    kairos_sim::multi::serve_arm(std::io::stdin().lock())
        .map_err(|e| Failure::run(format!("arm: {e}")))
}

/// `kairos arm --connect`: every `--arm` served on a thread of its own; the first failure
/// is the exit (a world that cannot be reached or refuses an arm: exit 2).
#[cfg(feature = "multi-process")]
fn remote_arms(endpoint: &str, args: &super::args::ArmArgs) -> Result<(), Failure> {
    #[cfg(not(feature = "zenoh"))]
    {
        let _ = (endpoint, args);
        Err(Failure::input(
            "arm --connect: this build of kairos has no network transport (built without the cargo feature `zenoh`)",
        ))
    }
    #[cfg(feature = "zenoh")]
    {
        use kairos_sim::multi::ArmError;
        if args.arms.is_empty() {
            return Err(Failure::input(
                "arm --connect: name the arm(s) to serve with --arm NAME",
            ));
        }
        if !(args.join_timeout_s > 0.0 && args.join_timeout_s <= 3600.0) {
            return Err(Failure::input(format!(
                "arm --join-timeout-s {}: must be positive and at most 3600",
                args.join_timeout_s
            )));
        }
        let options = kairos_net::NetOptions::new(
            endpoint,
            args.tls.as_deref(),
            args.insecure,
            args.lease_ms,
        )
        .map_err(|e| Failure::input(format!("arm --connect: {e}")))?;
        let timeout = Duration::from_secs_f64(args.join_timeout_s);
        let results: Vec<(String, Result<(), ArmError>)> = std::thread::scope(|scope| {
            let handles: Vec<_> = args
                .arms
                .iter()
                .map(|name| {
                    let options = &options;
                    (
                        name.clone(),
                        scope.spawn(move || {
                            kairos_sim::net::serve_remote_arm(options, name, timeout)
                        }),
                    )
                })
                .collect();
            handles
                .into_iter()
                .map(|(name, h)| {
                    let r = h.join().unwrap_or_else(|_| {
                        Err(ArmError::Setup(format!("arm {name}: its thread panicked")))
                    });
                    (name, r)
                })
                .collect()
        });
        let mut failure = None;
        for (name, r) in results {
            match r {
                Ok(()) => {}
                Err(e) => {
                    let input = matches!(e, ArmError::Net(_));
                    if failure.is_some() {
                        // the first is the exit's message; the others are said here
                        errln!("kairos: arm {name}: {e}");
                    } else {
                        let message = format!("arm {name}: {e}");
                        failure = Some(if input {
                            Failure::input(message)
                        } else {
                            Failure::run(message)
                        });
                    }
                }
            }
        }
        failure.map_or(Ok(()), Err)
    }
}

/// `kairos certs`: a lab CA and a certificate per host.
#[cfg(feature = "zenoh")]
pub fn certs(out: &Path, hosts: &[String]) -> Result<(), Failure> {
    let files = kairos_net::certs::make(out, hosts).map_err(Failure::input)?;
    for f in &files {
        outln!("{}", f.display());
    }
    outln!(
        "kairos: a CA and {} host certificate(s) in {}; copy {}/HOST to each host and give it --tls; keep {} off the hosts",
        hosts.len(),
        out.display(),
        out.display(),
        out.join(kairos_net::certs::CA_KEY_FILE).display()
    );
    Ok(())
}

pub fn recover(input: &Path, output: &Path, force: bool) -> Result<(), Failure> {
    let target = super::paths::check(
        kairos_files::Plan::new()
            .record("OUTPUT", output, force)
            .own_temporary("OUTPUT"),
    )?
    .target("OUTPUT")
    .unwrap_or(output)
    .to_owned();
    let r = kairos_log::recover(input, &target).map_err(|e| {
        if e.is_input_error() {
            Failure::input(e)
        } else {
            Failure::run(e)
        }
    })?;
    outln!(
        "{} -> {}: {} message(s), {} attachment(s), {} metadata record(s){}",
        input.display(),
        output.display(),
        r.messages,
        r.attachments,
        r.metadata,
        if r.lossy { "; lossy:" } else { "" }
    );
    for d in &r.dropped {
        outln!("  dropped {d}");
    }
    if r.dropped_records > 0 {
        outln!(
            "  dropped {} unreadable record(s) outside chunks",
            r.dropped_records
        );
    }
    if r.dropped_bytes > 0 {
        outln!(
            "  dropped an unfinished tail of {} byte(s) (the writer never finished the file)",
            r.dropped_bytes
        );
    } else if !r.finished {
        outln!("  the input has no data-end record: its writer never finished it");
    }
    Ok(())
}

#[cfg(feature = "multi-process")]
pub fn clean(now: bool) -> Result<(), Failure> {
    let min_age = if now {
        Duration::ZERO
    } else {
        Duration::from_secs(10)
    };
    let r = kairos_runtime::clean::clean(min_age);
    outln!(
        "removed {} file(s) of {} dead run(s); {} run(s) alive, {} too recent to judge",
        r.removed_files,
        r.removed_runs.len(),
        r.live_runs.len(),
        r.young_runs.len()
    );
    if r.errors.is_empty() {
        Ok(())
    } else {
        Err(Failure::run(format!(
            "could not remove: {}",
            r.errors.join("; ")
        )))
    }
}

pub fn inspect(path: &Path, json: bool) -> Result<(), Failure> {
    let ins = kairos_sim::runlog::inspect(path).map_err(Failure::input)?;
    if json {
        let text = serde_json::to_string_pretty(&ins)
            .map_err(|e| Failure::run(format!("inspect: {e}")))?;
        outln!("{text}");
        return Ok(());
    }
    out!("{}", kairos_sim::text::inspection(path, &ins));
    Ok(())
}
