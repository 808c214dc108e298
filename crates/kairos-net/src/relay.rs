//! A delaying TCP relay: what a loaded LAN does to a link, on one machine whose kernel has
//! no `netem`. Every byte is forwarded in order, each chunk held for a delay with jitter,
//! and now and then the whole link stalls (a congested switch). Used by `kairos bench ipc
//! --transport zenoh --delay-ms …` and the network tests; a tool of measurement, not of runs.

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, Sender, channel};
use std::time::{Duration, Instant};

/// How the relay delays the link, per direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Delay {
    /// Mean one-way delay.
    pub delay: Duration,
    /// Uniform jitter, ± this much (never below zero, never reordering).
    pub jitter: Duration,
    /// Every this long, a stall of `stall` (zero: none).
    pub stall_every: Duration,
    /// Length of a stall.
    pub stall: Duration,
}

/// A running relay from a port of its own to `upstream`; stops when dropped.
#[derive(Debug)]
pub struct Relay {
    addr: SocketAddr,
    stop: Arc<AtomicBool>,
}

impl Relay {
    /// Listens on `127.0.0.1:0` and relays every connection to `upstream` with `delay`.
    ///
    /// # Errors
    /// The OS's error when it cannot listen.
    pub fn start(upstream: SocketAddr, delay: Delay) -> std::io::Result<Self> {
        Self::bind(SocketAddr::from(([127, 0, 0, 1], 0)), upstream, delay)
    }

    /// Listens on `listen` (port 0: one the OS chooses) and relays every connection to
    /// `upstream` with `delay`: on a host's LAN address, the relay sits on the link.
    ///
    /// # Errors
    /// The OS's error when it cannot listen there.
    pub fn bind(listen: SocketAddr, upstream: SocketAddr, delay: Delay) -> std::io::Result<Self> {
        let listener = TcpListener::bind(listen)?;
        let addr = listener.local_addr()?;
        listener.set_nonblocking(true)?;
        let stop = Arc::new(AtomicBool::new(false));
        let flag = Arc::clone(&stop);
        let started = Instant::now();
        std::thread::spawn(move || {
            let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
            while !flag.load(Ordering::Relaxed) {
                match listener.accept() {
                    Ok((down, _)) => {
                        let Ok(up) = TcpStream::connect(upstream) else {
                            continue;
                        };
                        for (from, to) in [(&down, &up), (&up, &down)] {
                            seed = seed.wrapping_add(0x9e37_79b9_7f4a_7c15);
                            let (Ok(from), Ok(to)) = (from.try_clone(), to.try_clone()) else {
                                continue;
                            };
                            pipe(from, to, delay, started, seed, Arc::clone(&flag));
                        }
                    }
                    Err(_) => std::thread::sleep(Duration::from_millis(5)),
                }
            }
        });
        Ok(Self { addr, stop })
    }

    /// Where to connect instead of upstream.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }
}

impl Drop for Relay {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
    }
}

/// One direction: a reader stamping chunks with their due time, a writer sending each then.
fn pipe(
    mut from: TcpStream,
    mut to: TcpStream,
    d: Delay,
    started: Instant,
    mut seed: u64,
    stop: Arc<AtomicBool>,
) {
    let _ = from.set_nodelay(true);
    let _ = to.set_nodelay(true);
    let (tx, rx): (Sender<(Instant, Vec<u8>)>, Receiver<_>) = channel();
    std::thread::spawn(move || {
        let mut buf = vec![0_u8; 64 * 1024];
        let mut last = Instant::now();
        while let Ok(n) = from.read(&mut buf) {
            if n == 0 || stop.load(Ordering::Relaxed) {
                break;
            }
            let now = Instant::now();
            // SplitMix64: a uniform number in [-1, 1)
            seed = seed.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = seed;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            let u = ((z ^ (z >> 31)) >> 11) as f64 / (1_u64 << 52) as f64 - 1.0;
            let one_way = d.delay.as_secs_f64() + u * d.jitter.as_secs_f64();
            let mut due = now + Duration::from_secs_f64(one_way.max(0.0));
            if !d.stall_every.is_zero() {
                // inside a stall window: held to its end
                let t = now.duration_since(started).as_secs_f64();
                let period = d.stall_every.as_secs_f64();
                let phase = t % period;
                let stall = d.stall.as_secs_f64();
                if t >= period && phase < stall {
                    due += Duration::from_secs_f64(stall - phase);
                }
            }
            // TCP never reorders
            due = due.max(last);
            last = due;
            if tx.send((due, buf[..n].to_vec())).is_err() {
                break;
            }
        }
    });
    std::thread::spawn(move || {
        for (due, bytes) in rx {
            let now = Instant::now();
            if due > now {
                std::thread::sleep(due - now);
            }
            if to.write_all(&bytes).is_err() {
                break;
            }
        }
        let _ = to.shutdown(std::net::Shutdown::Both);
    });
}
