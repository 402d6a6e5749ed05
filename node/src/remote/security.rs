//! How the two-host link is secured (docs/security.md): mutual TLS over
//! Zenoh's QUIC transport with one certificate authority per graph, made by
//! `cosim keys`; or, asked for by name, plain TCP on a trusted cable.
//!
//! Zenoh's TLS-over-TCP link is not used: in zenoh 1.10 it shares one
//! rustls stream between its reading and writing tasks
//! (eclipse-zenoh/zenoh#2557), and 3 of 6 loopback runs aborted mid-run
//! with "handshake not complete". Its QUIC link (quinn) has no such sharing.

use std::path::{Path, PathBuf};

/// The files `cosim keys` writes for one host, in a directory of its own.
pub const CA: &str = "ca.pem";
/// This host's certificate (server and client), signed by [`CA`].
pub const CERT: &str = "cert.pem";
/// This host's private key, mode 600.
pub const KEY: &str = "key.pem";
/// The graph and the hosts the keys were made for.
pub const IDENTITY: &str = "graph.json";

/// What `--insecure` prints at start.
pub const INSECURE_WARNING: &str = "warning: --insecure: the two-host link is plain TCP, neither authenticated nor encrypted; \
     anyone who reaches it can join the run, read it and send torques (docs/security.md)";

/// How a session on the two-host link is secured.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Security {
    /// Mutual TLS (QUIC): only a host with a certificate of this graph's
    /// CA gets in, and it must name the graph's host the other side dialled.
    Tls(Keys),
    /// Plain TCP, neither authenticated nor encrypted (`--insecure`).
    Insecure,
}

impl Security {
    /// What summary.json records as `"transport"`.
    pub fn transport(&self) -> &'static str {
        match self {
            Security::Tls(_) => "tls",
            Security::Insecure => "insecure",
        }
    }
}

/// One host's keys: a directory written by `cosim keys` (its `DIR/HOST`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Keys {
    /// The directory, absolute.
    pub dir: PathBuf,
    /// The graph the CA was made for.
    pub graph: String,
    /// This host's name in the graph.
    pub host: String,
    /// Every host of the graph (this one included).
    pub hosts: Vec<String>,
}

/// The `graph.json` of a host's keys.
#[derive(serde::Serialize, serde::Deserialize)]
struct Identity {
    graph: String,
    host: String,
    hosts: Vec<String>,
}

/// A certificate's common name: `cosim GRAPH HOST`.
pub fn common_name(graph: &str, host: &str) -> String {
    format!("cosim {graph} {host}")
}

impl Keys {
    /// Reads the keys in `dir`, checking that every file is there and that
    /// the private key is readable by its owner only.
    pub fn load(dir: &Path) -> Result<Keys, String> {
        let dir = std::fs::canonicalize(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        for f in [CA, CERT, KEY, IDENTITY] {
            let p = dir.join(f);
            if !p.is_file() {
                return Err(format!("{} is missing: make the keys with `cosim keys DIR --graph NAME --host HOST …`", p.display()));
            }
        }
        let key = dir.join(KEY);
        let mode =
            std::os::unix::fs::PermissionsExt::mode(&std::fs::metadata(&key).map_err(|e| format!("{}: {e}", key.display()))?.permissions());
        if mode & 0o077 != 0 {
            return Err(format!("{} is readable by others (mode {:o}): chmod 600 it", key.display(), mode & 0o777));
        }
        let text = std::fs::read_to_string(dir.join(IDENTITY)).map_err(|e| format!("{}: {e}", dir.join(IDENTITY).display()))?;
        let id: Identity = serde_json::from_str(&text).map_err(|e| format!("{}: {e}", dir.join(IDENTITY).display()))?;
        Ok(Keys { dir, graph: id.graph, host: id.host, hosts: id.hosts })
    }

    fn file(&self, f: &str) -> String {
        self.dir.join(f).display().to_string()
    }

    /// The Zenoh settings of a session with these keys: mutual TLS, the
    /// other side's name checked against its certificate.
    pub(super) fn zenoh(&self) -> Vec<(&'static str, String)> {
        let s = |v: String| serde_json::to_string(&v).expect("strings serialise");
        vec![
            ("transport/link/tls/root_ca_certificate", s(self.file(CA))),
            ("transport/link/tls/listen_certificate", s(self.file(CERT))),
            ("transport/link/tls/listen_private_key", s(self.file(KEY))),
            ("transport/link/tls/connect_certificate", s(self.file(CERT))),
            ("transport/link/tls/connect_private_key", s(self.file(KEY))),
            ("transport/link/tls/enable_mtls", "true".into()),
            ("transport/link/tls/verify_name_on_connect", "true".into()),
            ("transport/link/tls/close_link_on_expiration", "true".into()),
        ]
    }
}

impl Keys {
    /// Host A's Zenoh access control: nothing for anyone but the graph's
    /// other hosts (by their certificates' common names), and for them
    /// cosim's keys only. Which roles may speak on them is cosim's own check
    /// (`Hub::status`, `Hub::lost`).
    pub(super) fn access_control(&self) -> String {
        let peers: Vec<String> = self.hosts.iter().filter(|h| **h != self.host).map(|h| common_name(&self.graph, h)).collect();
        serde_json::json!({
            "enabled": true,
            "default_permission": "deny",
            "rules": [{
                "id": "cosim",
                "messages": ["put", "delete", "declare_subscriber", "query", "declare_queryable", "reply",
                             "liveliness_token", "declare_liveliness_subscriber", "liveliness_query"],
                "flows": ["ingress", "egress"],
                "permission": "allow",
                "key_exprs": ["cosim/**"],
            }],
            "subjects": [{ "id": "graph", "cert_common_names": peers }],
            "policies": [{ "rules": ["cosim"], "subjects": ["graph"] }],
        })
        .to_string()
    }
}

/// One host `cosim keys` makes keys for: its name and the names and
/// addresses the other hosts dial it by (its certificate's subject names).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct HostSpec {
    /// The host's name in the graph (its directory's name).
    pub name: String,
    /// Addresses or DNS names it is reached by; its name when none is given.
    pub addresses: Vec<String>,
}

impl HostSpec {
    /// Parses `NAME` or `NAME=ADDRESS[,ADDRESS…]`.
    pub fn parse(s: &str) -> Result<HostSpec, String> {
        let (name, addrs) = match s.split_once('=') {
            Some((n, a)) => (n, a.split(',').map(str::trim).filter(|a| !a.is_empty()).map(String::from).collect()),
            None => (s, vec![]),
        };
        let ok = !name.is_empty() && name.len() <= 63 && name.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'_');
        if !ok {
            return Err(format!("host name {name:?}: letters, digits, '-' and '_', at most 63"));
        }
        let addresses = if addrs.is_empty() { vec![name.to_string()] } else { addrs };
        Ok(HostSpec { name: name.into(), addresses })
    }
}

/// Why `cosim keys` could not make the keys.
#[derive(Debug, thiserror::Error)]
pub enum KeysError {
    /// The directory holds keys already.
    #[error("{0} holds keys already ({CA}): choose another directory, or remove it first")]
    Exists(PathBuf),
    /// Two hosts of one name, or none.
    #[error("{0}")]
    Hosts(String),
    /// rcgen refused a name or could not sign.
    #[error("making the certificates: {0}")]
    Certificate(#[from] rcgen::Error),
    /// A file could not be written.
    #[error("{0}: {1}")]
    Write(PathBuf, std::io::Error),
}

/// Makes a CA for `graph` in `dir` (`ca.pem`, and `ca.key`, mode 600) and,
/// for each host, `dir/HOST/` with the CA, its certificate (valid for
/// `days` days, for both ends of a link) and its key: the directory to
/// give `--tls-dir` on that host.
pub fn make_keys(dir: &Path, graph: &str, hosts: &[HostSpec], days: u32) -> Result<(), KeysError> {
    use rcgen::{
        BasicConstraints, CertificateParams, DnType, ExtendedKeyUsagePurpose as Eku, IsCa, Issuer, KeyPair, KeyUsagePurpose as Ku,
    };
    if dir.join(CA).exists() {
        return Err(KeysError::Exists(dir.to_path_buf()));
    }
    if hosts.len() < 2 {
        return Err(KeysError::Hosts("give every host of the graph (--host A --host B): a link has two ends".into()));
    }
    for (i, h) in hosts.iter().enumerate() {
        if hosts[..i].iter().any(|o| o.name == h.name) {
            return Err(KeysError::Hosts(format!("host {} is given twice", h.name)));
        }
    }
    let now = time::OffsetDateTime::now_utc();
    let (from, until) = (now - time::Duration::hours(1), now + time::Duration::days(i64::from(days)));
    let mut ca = CertificateParams::new(Vec::<String>::new())?;
    ca.is_ca = IsCa::Ca(BasicConstraints::Constrained(0));
    ca.distinguished_name.push(DnType::CommonName, format!("cosim {graph} CA"));
    ca.key_usages = vec![Ku::KeyCertSign, Ku::CrlSign, Ku::DigitalSignature];
    (ca.not_before, ca.not_after) = (from, until);
    let ca_key = KeyPair::generate()?;
    let ca_cert = ca.self_signed(&ca_key)?;
    let write = |p: PathBuf, text: &str, mode: u32| -> Result<(), KeysError> {
        use std::io::Write;
        use std::os::unix::fs::OpenOptionsExt;
        let mut f =
            std::fs::OpenOptions::new().write(true).create_new(true).mode(mode).open(&p).map_err(|e| KeysError::Write(p.clone(), e))?;
        f.write_all(text.as_bytes()).map_err(|e| KeysError::Write(p, e))
    };
    let mkdir = |p: &Path| {
        use std::os::unix::fs::DirBuilderExt;
        std::fs::DirBuilder::new().recursive(true).mode(0o700).create(p).map_err(|e| KeysError::Write(p.to_path_buf(), e))
    };
    mkdir(dir)?;
    write(dir.join(CA), &ca_cert.pem(), 0o644)?;
    write(dir.join("ca.key"), &ca_key.serialize_pem(), 0o600)?;
    let issuer = Issuer::new(ca, ca_key);
    let names: Vec<String> = hosts.iter().map(|h| h.name.clone()).collect();
    for h in hosts {
        let mut p = CertificateParams::new(h.addresses.clone())?;
        p.distinguished_name.push(DnType::CommonName, common_name(graph, &h.name));
        p.use_authority_key_identifier_extension = true;
        p.key_usages = vec![Ku::DigitalSignature];
        p.extended_key_usages = vec![Eku::ServerAuth, Eku::ClientAuth];
        (p.not_before, p.not_after) = (from, until);
        let key = KeyPair::generate()?;
        let cert = p.signed_by(&key, &issuer)?;
        let hd = dir.join(&h.name);
        mkdir(&hd)?;
        write(hd.join(CA), &ca_cert.pem(), 0o644)?;
        write(hd.join(CERT), &cert.pem(), 0o644)?;
        write(hd.join(KEY), &key.serialize_pem(), 0o600)?;
        let id = Identity { graph: graph.into(), host: h.name.clone(), hosts: names.clone() };
        write(hd.join(IDENTITY), &serde_json::to_string_pretty(&id).expect("serialises"), 0o644)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("cosim-keys-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn keys_are_made_once_per_graph_and_load_only_when_their_key_is_private() {
        let dir = scratch("make");
        let hosts = [HostSpec::parse("a=10.0.0.1,a.lab").unwrap(), HostSpec::parse("b").unwrap()];
        assert_eq!(hosts[0].addresses, ["10.0.0.1", "a.lab"]);
        assert_eq!(hosts[1].addresses, ["b"]);
        make_keys(&dir, "lab", &hosts, 30).unwrap();
        let k = Keys::load(&dir.join("b")).unwrap();
        assert_eq!((k.graph.as_str(), k.host.as_str(), k.hosts.clone()), ("lab", "b", vec!["a".to_string(), "b".to_string()]));
        // Both hosts trust one CA: the same file, and it is the top one.
        let ca = std::fs::read(dir.join(CA)).unwrap();
        assert!(ca.starts_with(b"-----BEGIN CERTIFICATE-----"));
        for h in ["a", "b"] {
            assert_eq!(std::fs::read(dir.join(h).join(CA)).unwrap(), ca);
            let mode = std::os::unix::fs::PermissionsExt::mode(&std::fs::metadata(dir.join(h).join(KEY)).unwrap().permissions());
            assert_eq!(mode & 0o777, 0o600, "{h}");
        }
        // A second CA in the same place would split the graph: refused.
        assert!(matches!(make_keys(&dir, "lab", &hosts, 30), Err(KeysError::Exists(_))));
        std::fs::set_permissions(dir.join("b").join(KEY), std::os::unix::fs::PermissionsExt::from_mode(0o644)).unwrap();
        let e = Keys::load(&dir.join("b")).unwrap_err();
        assert!(e.contains("readable by others (mode 644)"), "{e}");
        std::fs::remove_file(dir.join("a").join(CERT)).unwrap();
        assert!(Keys::load(&dir.join("a")).unwrap_err().contains("cert.pem is missing"));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_graph_needs_two_distinct_hosts_with_plain_names() {
        let dir = scratch("hosts");
        let a = HostSpec::parse("a").unwrap();
        assert!(matches!(make_keys(&dir, "g", std::slice::from_ref(&a), 1), Err(KeysError::Hosts(_))));
        assert!(matches!(make_keys(&dir, "g", &[a.clone(), a], 1), Err(KeysError::Hosts(e)) if e.contains("given twice")));
        for bad in ["", "a b", "a/b", "é", "=10.0.0.1"] {
            assert!(HostSpec::parse(bad).is_err(), "{bad}");
        }
        assert!(!dir.exists(), "nothing is written for refused hosts");
    }
}
