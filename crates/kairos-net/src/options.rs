//! How a run is carried across hosts: the endpoint, how it is secured, the liveliness
//! lease — checked before any session opens, and turned into zenoh's configuration.

use crate::error::NetError;
use std::net::IpAddr;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// The default endpoint a world listens on (`--listen`).
pub const DEFAULT_LISTEN: &str = "tcp/127.0.0.1:7447";

/// The default liveliness lease \[ms\] (`--lease-ms`): a host silent this long is gone.
pub const DEFAULT_LEASE_MS: u64 = 150;

/// Shortest and longest lease accepted \[ms\]: below 20 ms a loaded 2-core host misses its
/// own keep-alives; above 10 s a lost host is a stalled run.
pub const LEASE_RANGE_MS: (u64, u64) = (20, 10_000);

/// How long an arm waits to reach its world and be given its setup, by default.
pub const DEFAULT_JOIN_TIMEOUT: Duration = Duration::from_secs(10);

/// The protocol of an endpoint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Proto {
    /// Plain TCP.
    Tcp,
    /// TCP with TLS.
    Tls,
}

/// An endpoint, `tcp/HOST:PORT` or `tls/HOST:PORT`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Endpoint {
    /// Its protocol.
    pub proto: Proto,
    /// Host name or address (an IPv6 address without its brackets).
    pub host: String,
    /// Port (0 when listening: any free port, read back once listening).
    pub port: u16,
}

impl Endpoint {
    /// Parses `tcp/HOST:PORT` or `tls/HOST:PORT` (IPv6 as `[ADDR]:PORT`).
    ///
    /// # Errors
    /// [`NetError::Endpoint`] naming what is wrong with `text`.
    pub fn parse(text: &str) -> Result<Self, NetError> {
        let bad = |reason: &str| NetError::Endpoint {
            given: text.to_owned(),
            reason: reason.to_owned(),
        };
        let (proto, rest) = text
            .split_once('/')
            .ok_or_else(|| bad("expected tcp/HOST:PORT or tls/HOST:PORT"))?;
        let proto = match proto {
            "tcp" => Proto::Tcp,
            "tls" => Proto::Tls,
            other => {
                return Err(bad(&format!(
                    "protocol `{other}`: kairos speaks tcp or tls"
                )));
            }
        };
        let (host, port) = rest
            .rsplit_once(':')
            .ok_or_else(|| bad("no port (expected HOST:PORT)"))?;
        let port: u16 = port
            .parse()
            .map_err(|_| bad(&format!("port `{port}` is not a number from 0 to 65535")))?;
        let host = match host.strip_prefix('[') {
            Some(v6) => {
                let v6 = v6
                    .strip_suffix(']')
                    .ok_or_else(|| bad("an IPv6 address needs its closing `]`"))?;
                v6.parse::<std::net::Ipv6Addr>()
                    .map_err(|_| bad(&format!("`{v6}` is not an IPv6 address")))?;
                v6.to_owned()
            }
            None => host.to_owned(),
        };
        let name_ok = !host.is_empty()
            && host.len() <= 253
            && host
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '.' | '-' | ':'));
        if !name_ok {
            return Err(bad(&format!("host `{host}` is not a host name or address")));
        }
        Ok(Self { proto, host, port })
    }

    /// Whether the host is this machine's loopback (`127.0.0.0/8`, `::1`, `localhost`).
    pub fn is_loopback(&self) -> bool {
        self.host == "localhost" || self.host.parse::<IpAddr>().is_ok_and(|a| a.is_loopback())
    }

    /// The endpoint as zenoh spells it.
    pub fn locator(&self) -> String {
        let proto = match self.proto {
            Proto::Tcp => "tcp",
            Proto::Tls => "tls",
        };
        if self.host.contains(':') {
            format!("{proto}/[{}]:{}", self.host, self.port)
        } else {
            format!("{proto}/{}:{}", self.host, self.port)
        }
    }
}

impl std::fmt::Display for Endpoint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.locator())
    }
}

/// The files of mutual TLS: the run's CA, and this host's certificate and key (PEM).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TlsFiles {
    /// The CA every peer's certificate must be signed by.
    pub ca: PathBuf,
    /// This host's certificate.
    pub cert: PathBuf,
    /// Its private key.
    pub key: PathBuf,
}

impl TlsFiles {
    /// The files of a directory `kairos certs` wrote for one host: `ca.pem`, `cert.pem`,
    /// `key.pem`.
    ///
    /// # Errors
    /// [`NetError::Tls`] naming the first file that is missing or not a regular file.
    pub fn in_dir(dir: &Path) -> Result<Self, NetError> {
        let files = Self {
            ca: dir.join(crate::certs::CA_FILE),
            cert: dir.join(crate::certs::CERT_FILE),
            key: dir.join(crate::certs::KEY_FILE),
        };
        for f in [&files.ca, &files.cert, &files.key] {
            if !f.is_file() {
                return Err(NetError::Tls {
                    path: f.clone(),
                    reason: "missing (kairos certs --out DIR writes ca.pem, cert.pem and key.pem per host)".into(),
                });
            }
        }
        Ok(files)
    }
}

/// How the link is secured.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Security {
    /// Mutual TLS: both ends present a certificate of the run's CA.
    Tls(TlsFiles),
    /// Plain TCP; `asked`: `--insecure` was given (needed off loopback).
    Plain {
        /// `--insecure`.
        asked: bool,
    },
}

/// A run's network settings, one end's.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NetOptions {
    /// Where the world listens (or where an arm connects).
    pub endpoint: Endpoint,
    /// How the link is secured.
    pub security: Security,
    /// The liveliness lease this end announces: its peer declares it gone after this long
    /// without a word from it.
    pub lease: Duration,
}

impl NetOptions {
    /// Settings from the command line's words, checked together.
    ///
    /// # Errors
    /// [`NetError::Endpoint`] for a malformed endpoint, or one whose protocol does not
    /// match the security (`tls/` needs `--tls`, `--tls` needs `tls/`); [`NetError::Insecure`]
    /// for plain TCP off loopback without `--insecure`; [`NetError::Lease`] for a lease out
    /// of [`LEASE_RANGE_MS`]; [`NetError::Tls`] for missing certificate files.
    pub fn new(
        endpoint: &str,
        tls: Option<&Path>,
        insecure: bool,
        lease_ms: u64,
    ) -> Result<Self, NetError> {
        let endpoint = Endpoint::parse(endpoint)?;
        if !(LEASE_RANGE_MS.0..=LEASE_RANGE_MS.1).contains(&lease_ms) {
            return Err(NetError::Lease(lease_ms));
        }
        let security = match (tls, insecure) {
            (Some(_), true) => {
                return Err(NetError::Endpoint {
                    given: endpoint.to_string(),
                    reason: "--tls and --insecure together: choose one".into(),
                });
            }
            (Some(dir), false) => Security::Tls(TlsFiles::in_dir(dir)?),
            (None, asked) => Security::Plain { asked },
        };
        match (&security, endpoint.proto) {
            (Security::Tls(_), Proto::Tcp) => {
                return Err(NetError::Endpoint {
                    given: endpoint.to_string(),
                    reason: "--tls carries the run over TLS: write the endpoint tls/HOST:PORT"
                        .into(),
                });
            }
            (Security::Plain { .. }, Proto::Tls) => {
                return Err(NetError::Endpoint {
                    given: endpoint.to_string(),
                    reason: "a tls/ endpoint needs the run's certificates: --tls DIR (kairos certs --out DIR makes them)".into(),
                });
            }
            (Security::Plain { asked: false }, _) if !endpoint.is_loopback() => {
                return Err(NetError::Insecure(endpoint.to_string()));
            }
            _ => {}
        }
        Ok(Self {
            endpoint,
            security,
            lease: Duration::from_millis(lease_ms),
        })
    }

    /// How the link is secured, in words (for the run's record).
    pub fn describe(&self) -> String {
        match &self.security {
            Security::Tls(f) => format!("mutual TLS (CA {})", f.ca.display()),
            Security::Plain { asked: true } => format!(
                "plain TCP, asked for by --insecure: any process that reaches {} can join the run",
                self.endpoint
            ),
            Security::Plain { asked: false } => {
                "plain TCP on loopback (this machine only)".to_owned()
            }
        }
    }

    /// zenoh's configuration for this end: peer mode, no scouting, the default (queued)
    /// transport, the lease, the certificates; `listen` or connect to the endpoint.
    pub(crate) fn zenoh_config(
        &self,
        listen: bool,
        connect_timeout: Duration,
    ) -> Result<zenoh::Config, NetError> {
        let mut c = zenoh::Config::default();
        let locator = serde_json::to_string(&self.endpoint.locator()).unwrap_or_default();
        let lease_ms = self.lease.as_millis().to_string();
        let mut set = |key: &str, value: String| {
            c.insert_json5(key, &value).map_err(|e| NetError::Config {
                key: key.to_owned(),
                reason: e.to_string(),
            })
        };
        set("mode", "\"peer\"".into())?;
        set("scouting/multicast/enabled", "false".into())?;
        set("scouting/gossip/enabled", "false".into())?;
        // Not the low-latency transport (42-55 µs round trips against 143-155 µs here): it
        // writes to the socket on the caller's thread under the link's lock, so a world
        // publishing to an arm whose link went down blocked in `put` for minutes, the
        // lease unable to close the link (found by the veth test). The default transport
        // queues (express: no batching delay) and its lease closes a dead link.
        set("transport/unicast/lowlatency", "false".into())?;
        set("transport/unicast/qos/enabled", "true".into())?;
        set("transport/link/tx/lease", lease_ms)?;
        set("transport/link/tx/keep_alive", "4".into())?;
        set("timestamping/enabled", "false".into())?;
        if listen {
            set("listen/endpoints", format!("[{locator}]"))?;
            set("listen/exit_on_failure", "true".into())?;
            set("connect/endpoints", "[]".into())?;
        } else {
            set("listen/endpoints", "[]".into())?;
            set("connect/endpoints", format!("[{locator}]"))?;
            set("connect/exit_on_failure", "true".into())?;
            set(
                "connect/timeout_ms",
                connect_timeout.as_millis().max(1).to_string(),
            )?;
        }
        if let Security::Tls(f) = &self.security {
            let path =
                |p: &Path| serde_json::to_string(&p.display().to_string()).unwrap_or_default();
            set("transport/link/tls/root_ca_certificate", path(&f.ca))?;
            set("transport/link/tls/enable_mtls", "true".into())?;
            // identity is the run's CA, not a host name: a lab's hosts come and go
            set("transport/link/tls/verify_name_on_connect", "false".into())?;
            if listen {
                set("transport/link/tls/listen_certificate", path(&f.cert))?;
                set("transport/link/tls/listen_private_key", path(&f.key))?;
            } else {
                set("transport/link/tls/connect_certificate", path(&f.cert))?;
                set("transport/link/tls/connect_private_key", path(&f.key))?;
            }
        }
        Ok(c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn endpoints_parse_or_say_what_is_wrong() {
        let e = Endpoint::parse("tcp/127.0.0.1:7447").unwrap();
        assert_eq!(
            (e.proto, e.host.as_str(), e.port),
            (Proto::Tcp, "127.0.0.1", 7447)
        );
        assert!(e.is_loopback());
        let e = Endpoint::parse("tls/[::1]:0").unwrap();
        assert_eq!(e.locator(), "tls/[::1]:0");
        assert!(e.is_loopback());
        assert!(!Endpoint::parse("tcp/10.0.0.2:7447").unwrap().is_loopback());
        for (bad, says) in [
            ("127.0.0.1:7447", "expected tcp/HOST:PORT"),
            ("udp/1.2.3.4:5", "protocol `udp`"),
            ("tcp/host", "no port"),
            ("tcp/host:99999", "port `99999`"),
            ("tcp/:7447", "host ``"),
            ("tcp/[::1:7447", "closing"),
            ("tcp/a b:1", "host `a b`"),
        ] {
            let e = Endpoint::parse(bad).unwrap_err().to_string();
            assert!(e.contains(says), "{bad}: {e}");
        }
    }

    #[test]
    fn plain_tcp_off_loopback_needs_insecure() {
        let e = NetOptions::new("tcp/10.0.0.2:7447", None, false, 150).unwrap_err();
        assert!(e.to_string().contains("--insecure"), "{e}");
        let o = NetOptions::new("tcp/10.0.0.2:7447", None, true, 150).unwrap();
        assert!(o.describe().contains("--insecure"));
        assert!(NetOptions::new("tcp/127.0.0.1:7447", None, false, 150).is_ok());
        let e = NetOptions::new("tls/127.0.0.1:7447", None, false, 150).unwrap_err();
        assert!(e.to_string().contains("--tls DIR"), "{e}");
        let e = NetOptions::new("tcp/127.0.0.1:7447", None, false, 5).unwrap_err();
        assert!(e.to_string().contains("lease"), "{e}");
    }
}
