//! The few Linux calls the runtime makes beyond the standard library, each a thin wrapper
//! over one `libc` call: the parent-death signal (an arm learns at once that its world is
//! gone), the timer slack (how late a sleep may end) and the real-time scheduling class.
//! Every one is best effort: where the kernel refuses, the caller keeps its portable
//! fallback and reports what it got.
#![allow(unsafe_code)]

use std::io;

/// A libc call's 0-or-−1 result, with `errno` as the error.
fn status(r: libc::c_int) -> io::Result<()> {
    if r == 0 {
        Ok(())
    } else {
        Err(io::Error::last_os_error())
    }
}

/// Asks the kernel to send `signal` to this process when its parent thread exits
/// (`PR_SET_PDEATHSIG`). Survives nothing: a new parent (after reparenting) clears it.
pub(crate) fn parent_death_signal(signal: i32) -> io::Result<()> {
    // SAFETY: prctl(PR_SET_PDEATHSIG, sig) reads two integers and touches no memory of ours.
    let r = unsafe { libc::prctl(libc::PR_SET_PDEATHSIG, signal as libc::c_ulong, 0, 0, 0) };
    status(r)
}

/// Sets this thread's timer slack to `ns` nanoseconds (`PR_SET_TIMERSLACK`; the default is
/// 50 µs, by which every sleep may end late so the kernel can batch wake-ups).
pub(crate) fn timer_slack(ns: u64) -> io::Result<()> {
    // SAFETY: prctl(PR_SET_TIMERSLACK, ns) reads one integer and touches no memory of ours.
    let r = unsafe { libc::prctl(libc::PR_SET_TIMERSLACK, ns as libc::c_ulong, 0, 0, 0) };
    status(r)
}

/// Back to the kernel's default timer slack (`PR_SET_TIMERSLACK` 0).
pub(crate) fn default_timer_slack() {
    let _ = timer_slack(0);
}

/// Moves this thread back into the normal class (`SCHED_OTHER`).
pub(crate) fn normal() -> io::Result<()> {
    let param = libc::sched_param { sched_priority: 0 };
    // SAFETY: as in `fifo`.
    let r = unsafe { libc::sched_setscheduler(0, libc::SCHED_OTHER, &param) };
    status(r)
}

/// Moves this thread into `SCHED_FIFO` at `priority` (1–99; needs `CAP_SYS_NICE` or an
/// `RLIMIT_RTPRIO` of at least `priority`).
pub(crate) fn fifo(priority: i32) -> io::Result<()> {
    let param = libc::sched_param {
        sched_priority: priority,
    };
    // SAFETY: `param` is a valid, initialised sched_param that outlives the call, which
    // only reads it.
    let r = unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) };
    status(r)
}
