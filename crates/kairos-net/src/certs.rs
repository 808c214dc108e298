//! Certificates for a lab (`kairos certs --out DIR --host NAME…`): a CA of the lab's own and
//! one certificate per host, signed by it, for mutual TLS. Each host's directory is what
//! that host's `--tls DIR` reads; the CA's key stays in the top directory to sign more.
//!
//! Identity is the CA's signature, not a host name (the certificates carry their host's
//! name and `localhost` as names, but kairos does not check them: a lab's addresses
//! change). Keep the CA key off the hosts; whoever holds it can admit a host to every run.

use crate::error::NetError;
use kairos_files::Partial;
use rcgen::{
    BasicConstraints, CertificateParams, DnType, ExtendedKeyUsagePurpose, IsCa, Issuer, KeyPair,
    KeyUsagePurpose,
};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The CA's certificate, in the top directory and in each host's.
pub const CA_FILE: &str = "ca.pem";
/// A host's certificate, in its directory.
pub const CERT_FILE: &str = "cert.pem";
/// A host's private key, in its directory (mode 0600).
pub const KEY_FILE: &str = "key.pem";
/// The CA's private key, in the top directory only (mode 0600).
pub const CA_KEY_FILE: &str = "ca-key.pem";

/// Days a certificate is valid.
pub const VALID_DAYS: i64 = 365;

/// Whether `name` can name a host's directory and certificate.
fn host_ok(name: &str) -> bool {
    !name.is_empty()
        && name.len() <= 63
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '.' | '_'))
        && !name.starts_with('.')
}

/// Writes a new CA and a certificate per host under `out` (which must not hold a CA yet);
/// returns every file written.
///
/// # Errors
/// [`NetError::Certs`] for a bad or repeated host name, an `out` that already holds a CA,
/// or a file that cannot be written (its path and the OS's reason).
pub fn make(out: &Path, hosts: &[String]) -> Result<Vec<PathBuf>, NetError> {
    if hosts.is_empty() {
        return Err(NetError::Certs("name at least one --host".into()));
    }
    for (i, h) in hosts.iter().enumerate() {
        if !host_ok(h) {
            return Err(NetError::Certs(format!(
                "--host `{h}`: a host name is 1 to 63 letters, digits, `-`, `.` or `_`"
            )));
        }
        if hosts[..i].contains(h) {
            return Err(NetError::Certs(format!("--host `{h}` given twice")));
        }
    }
    if out.join(CA_FILE).exists() || out.join(CA_KEY_FILE).exists() {
        return Err(NetError::Certs(format!(
            "{} already holds a CA: kairos certs never replaces one (every host's certificate would stop working); choose another --out",
            out.display()
        )));
    }
    let fail = |what: &str, e: rcgen::Error| NetError::Certs(format!("{what}: {e}"));
    let now = time_now();
    let ca_key = KeyPair::generate().map_err(|e| fail("CA key", e))?;
    let mut ca = CertificateParams::new(Vec::<String>::new()).map_err(|e| fail("CA", e))?;
    ca.is_ca = IsCa::Ca(BasicConstraints::Unconstrained);
    ca.distinguished_name
        .push(DnType::CommonName, "kairos lab CA");
    ca.key_usages = vec![
        KeyUsagePurpose::KeyCertSign,
        KeyUsagePurpose::CrlSign,
        KeyUsagePurpose::DigitalSignature,
    ];
    ca.not_before = now.0;
    ca.not_after = now.1;
    let ca_cert = ca.self_signed(&ca_key).map_err(|e| fail("CA", e))?;
    let ca_pem = ca_cert.pem();
    let issuer = Issuer::new(ca, ca_key);
    let mut files = Vec::new();
    let mut hosts_out = Vec::new();
    for h in hosts {
        let key = KeyPair::generate().map_err(|e| fail(h, e))?;
        let mut p = CertificateParams::new(vec![h.clone(), "localhost".to_owned()])
            .map_err(|e| fail(h, e))?;
        p.distinguished_name.push(DnType::CommonName, h.as_str());
        p.extended_key_usages = vec![
            ExtendedKeyUsagePurpose::ServerAuth,
            ExtendedKeyUsagePurpose::ClientAuth,
        ];
        p.key_usages = vec![KeyUsagePurpose::DigitalSignature];
        p.use_authority_key_identifier_extension = true;
        p.not_before = now.0;
        p.not_after = now.1;
        let cert = p.signed_by(&key, &issuer).map_err(|e| fail(h, e))?;
        hosts_out.push((h, cert.pem(), key.serialize_pem()));
    }
    // Everything is made before anything is written: a failure leaves no half a lab.
    write(
        &out.join(CA_KEY_FILE),
        issuer.key().serialize_pem().as_bytes(),
        true,
        &mut files,
    )?;
    write(&out.join(CA_FILE), ca_pem.as_bytes(), false, &mut files)?;
    for (h, cert, key) in hosts_out {
        let dir = out.join(h);
        write(&dir.join(CA_FILE), ca_pem.as_bytes(), false, &mut files)?;
        write(&dir.join(CERT_FILE), cert.as_bytes(), false, &mut files)?;
        write(&dir.join(KEY_FILE), key.as_bytes(), true, &mut files)?;
    }
    Ok(files)
}

/// Validity: from a day ago (clocks of a lab differ) for [`VALID_DAYS`].
fn time_now() -> (time::OffsetDateTime, time::OffsetDateTime) {
    let now = time::OffsetDateTime::now_utc();
    (
        now - time::Duration::days(1),
        now + time::Duration::days(VALID_DAYS),
    )
}

/// Writes `bytes` whole to `path` (its directory made), a key readable by its owner only.
fn write(
    path: &Path,
    bytes: &[u8],
    secret: bool,
    files: &mut Vec<PathBuf>,
) -> Result<(), NetError> {
    let io = |what: &str, p: &Path, e: std::io::Error| {
        NetError::Certs(format!("{}: cannot {what}: {e}", p.display()))
    };
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(|e| io("create the directory", dir, e))?;
    }
    let mut p = Partial::create(path).map_err(|e| NetError::Certs(e.to_string()))?;
    if secret {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(p.partial_path(), std::fs::Permissions::from_mode(0o600))
            .map_err(|e| io("restrict", path, e))?;
    }
    p.write_all(bytes).map_err(|e| io("write", path, e))?;
    let done = p.commit().map_err(|e| NetError::Certs(e.to_string()))?;
    files.push(done);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_lab_is_written_whole_keys_private_and_never_over_a_ca() {
        let out = std::env::temp_dir().join(format!("kairos-certs-test-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&out);
        let files = make(&out, &["world".into(), "arm-host".into()]).unwrap();
        assert_eq!(files.len(), 2 + 2 * 3);
        use std::os::unix::fs::PermissionsExt;
        for f in [out.join(CA_KEY_FILE), out.join("world").join(KEY_FILE)] {
            let mode = std::fs::metadata(&f).unwrap().permissions().mode() & 0o777;
            assert_eq!(mode, 0o600, "{}", f.display());
        }
        let ca = std::fs::read_to_string(out.join(CA_FILE)).unwrap();
        assert!(ca.starts_with("-----BEGIN CERTIFICATE-----"));
        assert_eq!(
            ca,
            std::fs::read_to_string(out.join("arm-host").join(CA_FILE)).unwrap()
        );
        let e = make(&out, &["x".into()]).unwrap_err().to_string();
        assert!(e.contains("already holds a CA"), "{e}");
        let e = make(&out.join("sub"), &["a/b".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("--host `a/b`"), "{e}");
        std::fs::remove_dir_all(&out).unwrap();
    }
}
