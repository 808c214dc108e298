//! Progress on a terminal for long work (scheduling, runs): nothing for the first
//! [`DELAY`], and nothing at all when stderr is not a terminal — tests, pipes and CI logs
//! see exactly the output they always did.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use kairos_sim::observer::{Observer, TickView};
use kairos_sim::trace::Sample;
use std::io::IsTerminal;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Work shorter than this shows nothing.
pub const DELAY: Duration = Duration::from_secs(2);

fn attended() -> bool {
    std::io::stderr().is_terminal()
}

/// A spinner with the elapsed time for work of unknown length, drawn after [`DELAY`];
/// cleared when dropped.
#[derive(Debug)]
pub struct Spinner {
    bar: ProgressBar,
    done: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Spinner {
    /// Starts timing `what` (`scheduling 64 arm(s), 1 280 task(s)`).
    pub fn start(what: String) -> Self {
        let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::hidden());
        if let Ok(style) = ProgressStyle::with_template("{spinner} {msg} [{elapsed_precise}]") {
            bar.set_style(style);
        }
        bar.set_message(what);
        let done = Arc::new(AtomicBool::new(false));
        let thread = attended().then(|| {
            let (bar, done) = (bar.clone(), Arc::clone(&done));
            std::thread::spawn(move || {
                let t0 = Instant::now();
                while t0.elapsed() < DELAY {
                    if done.load(Ordering::Relaxed) {
                        return;
                    }
                    std::thread::sleep(Duration::from_millis(50));
                }
                if !done.load(Ordering::Relaxed) {
                    bar.set_draw_target(ProgressDrawTarget::stderr());
                    bar.enable_steady_tick(Duration::from_millis(120));
                }
            })
        });
        Self { bar, done, thread }
    }
}

impl Drop for Spinner {
    fn drop(&mut self) {
        self.done.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
        self.bar.finish_and_clear();
    }
}

/// A run's ticks as a bar with rate and ETA, drawn after [`DELAY`] on a terminal.
#[derive(Debug)]
pub struct Ticks {
    bar: ProgressBar,
    t0: Instant,
    shown: bool,
}

impl Ticks {
    /// A bar of `total` ticks, if stderr is a terminal (else `None`: no observer at all).
    pub fn new(total: u64) -> Option<Self> {
        if !attended() {
            return None;
        }
        let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::hidden());
        if let Ok(style) = ProgressStyle::with_template(
            "{spinner} run [{elapsed_precise}] {wide_bar} {pos}/{len} ticks {per_sec} ETA {eta}",
        ) {
            bar.set_style(style);
        }
        Some(Self {
            bar,
            t0: Instant::now(),
            shown: false,
        })
    }
}

impl Observer for Ticks {
    fn observe(&mut self, _arm: usize, _sample: &Sample) {}

    fn end_tick(&mut self, tick: &TickView<'_>) {
        if !self.shown && self.t0.elapsed() >= DELAY {
            self.bar.set_draw_target(ProgressDrawTarget::stderr());
            self.shown = true;
        }
        self.bar.set_position(tick.tick);
    }
}

impl Drop for Ticks {
    fn drop(&mut self) {
        self.bar.finish_and_clear();
    }
}
