//! Two hosts over Zenoh (docs/ARCHITECTURE.md, "Two hosts"): the hops of
//! the lockstep that cross from the supervisor's host A to the observer and
//! controller on host B, and the control messages with them.
//!
//! Which hops cross depends on the [`Split`], which of the observer and
//! the controller run on host B. Per step one message goes each way:
//! - both: Measurement(k) out (supervisor → observer), Reply(k) =
//!   Estimate(k) + Command(k) back (the controller read the estimate from
//!   host B's shared memory, where the estimate hop stays);
//! - the observer only: Measurement(k) out, Estimate(k) back (the
//!   supervisor writes it into host A's estimate channel for its controller);
//! - the controller only: Estimate(k) out (the supervisor relays it from
//!   host A's observer), Reply(k) back.
//!
//! What comes back also says how long the step spent on host B, from its
//! input's arrival to the reply, on B's own clock.
//!
//! A remote node first queries the offer, which names the run, host A and
//! the remote roles; CONFIG, START, STOP, HELLO, READY, ERROR and
//! BYE are then ordinary samples, in the order of the single-host handshake;
//! so is the progress report (every 256 steps, for `cosim ps` on host B).
//! Liveness is Zenoh's own:
//! each side declares a liveliness token, and a token disappears when its
//! session ends (process gone) or its link lease expires (link cut).
//!
//! [`PingHost`] and [`PingPeer`] are `cosim bench --two-host`'s plain
//! ping-pong between the same two hosts, on a session of their own.
//!
//! Every session: multicast and gossip scouting off, explicit endpoints
//! only; the supervisor listens only on the endpoint it is given and remote
//! nodes listen on nothing (client mode).

use std::cell::RefCell;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use bus::{Command, Control, Estimate, Measurement, Progress, Role, Status, StepMessage, control, status};
use zenoh::Wait;
use zenoh::handlers::FifoChannelHandler;
use zenoh::liveliness::LivelinessToken;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::qos::CongestionControl;
use zenoh::query::Queryable;
use zenoh::sample::{Sample, SampleKind};
use zenoh::session::{Session, ZenohId};

use crate::transport::{RecvError, StopReason};

mod codec;
pub mod security;
use codec::{decode, decode_control, decode_pair, decode_status, encode, encode_control, encode_pair};
pub use security::{Keys, Security};

/// Zenoh link lease: a cut link is declared after at most this long
/// (keep-alives go out four times per lease).
pub const LEASE: Duration = Duration::from_millis(1000);

/// A step send held this long was held by a peer that stopped reading
/// (one crosses in microseconds); Zenoh gives up on the peer at [`LEASE`].
const HELD: Duration = Duration::from_millis(500);

/// At most this many held sends, linked peers and lost peers are kept for
/// [`Hub::stalls`]: a peer that connects and stalls over and over does not
/// grow host A's memory.
const KEPT: usize = 64;

/// A step send to host B that was held up, and the peers whose link host A
/// closed meanwhile ([`Hub::stalls`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Stall {
    /// The step whose input was held.
    pub step: u64,
    /// How long the send was held.
    pub held: Duration,
    /// Each peer whose link closed while it was held (or within a lease
    /// after): the name in its certificate (or "no certificate"), its
    /// address and Zenoh id.
    pub peers: Vec<String>,
}

/// The peers host A's session is linked to, and those it lost (at most
/// [`KEPT`] of each).
#[derive(Default)]
struct Peers {
    /// Each linked peer's Zenoh id and description.
    linked: Vec<(ZenohId, String)>,
    /// When each peer was lost, and its description.
    lost: Vec<(Instant, String)>,
}

impl Peers {
    fn linked(&mut self, zid: ZenohId, who: String) {
        if self.linked.len() < KEPT && !self.linked.iter().any(|(z, _)| *z == zid) {
            self.linked.push((zid, who));
        }
    }

    fn lost(&mut self, zid: &ZenohId) {
        let who = match self.linked.iter().position(|(z, _)| z == zid) {
            Some(i) => self.linked.swap_remove(i).1,
            None => format!("zenoh id {zid}"),
        };
        if self.lost.len() < KEPT {
            self.lost.push((Instant::now(), who));
        }
    }
}

/// The peers, whatever a panicking callback left.
fn lock(peers: &Mutex<Peers>) -> std::sync::MutexGuard<'_, Peers> {
    peers.lock().unwrap_or_else(|e| e.into_inner())
}

/// The key a remote node queries first: the offer, `run-id\nhost A`.
const OFFER: &str = "cosim/offer";

fn key(run: &str, what: &str) -> String {
    format!("{}/{run}/{what}", bus::names::PREFIX)
}

fn zerr(e: impl std::fmt::Display) -> RecvError {
    RecvError::Link(clean(&e.to_string()))
}

/// A zenoh error's text without the source locations zenoh puts in it
/// (` at /build/…/zenoh-link-tcp-1.10.2/src/unicast.rs:123.`: paths of the
/// machine that built cosim) and with its causes joined by `: `.
pub fn clean(text: &str) -> String {
    let mut out = String::new();
    let mut rest = text;
    while let Some(i) = rest.find(" at ") {
        let after = &rest[i + 4..];
        let end = after.find(char::is_whitespace).unwrap_or(after.len());
        // `…/tcp.rs:61.` or, inside zenoh's own brackets, `…/tcp.rs:61.]`.
        let word = after[..end].trim_end_matches(['.', ']', ')']);
        let location = word
            .rsplit_once(':')
            .is_some_and(|(file, line)| file.ends_with(".rs") && !line.is_empty() && line.bytes().all(|b| b.is_ascii_digit()));
        if location {
            out.push_str(&rest[..i]);
            out.extend(after[word.len()..end].chars().filter(|c| *c != '.'));
            rest = &after[end..];
        } else {
            out.push_str(&rest[..i + 4]);
            rest = after;
        }
    }
    out.push_str(rest);
    out.replace(" - Caused by ", ": ").trim_end().to_string()
}

/// Checks an endpoint as `cosim run --listen` and `cosim node --connect`
/// take it, before anything starts: `quic/ADDRESS:PORT` (mutual TLS) or
/// `tcp/ADDRESS:PORT` (`--insecure`), ADDRESS an IPv4 address, an IPv6
/// address in brackets or a host name, PORT from 1 to 65535.
pub fn check_endpoint(ep: &str) -> Result<(), String> {
    let example = "expected quic/ADDRESS:PORT, e.g. quic/10.0.0.1:7447 (or tcp/ADDRESS:PORT with --insecure)";
    let Some(addr) = ep.strip_prefix("quic/").or_else(|| ep.strip_prefix("tcp/")) else {
        return Err(format!("{example} (the link speaks QUIC or TCP)"));
    };
    let Some((host, port)) = addr.rsplit_once(':') else { return Err(format!("no port: {example}")) };
    if !port.parse::<u16>().is_ok_and(|p| p > 0) {
        return Err(format!("port {port:?} is not a number from 1 to 65535"));
    }
    if let Some(v6) = host.strip_prefix('[').and_then(|h| h.strip_suffix(']')) {
        return v6.parse::<std::net::Ipv6Addr>().map(drop).map_err(|_| format!("{v6:?} is not an IPv6 address"));
    }
    if host.is_empty() {
        return Err(format!("no address: {example}"));
    }
    if host.bytes().all(|b| b.is_ascii_digit() || b == b'.') {
        return host.parse::<std::net::Ipv4Addr>().map(drop).map_err(|_| format!("{host:?} is not an IPv4 address"));
    }
    let label =
        |l: &str| !l.is_empty() && l.len() <= 63 && !l.starts_with('-') && l.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'-');
    if host.len() > 253 || !host.split('.').all(label) {
        return Err(format!("{host:?} is not an IP address or a host name"));
    }
    Ok(())
}

/// One end of the two-host link: the endpoint and how it is secured.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Link {
    /// `quic/ADDRESS:PORT` (TLS) or `tcp/ADDRESS:PORT` (insecure).
    pub endpoint: String,
    /// The keys, or plain TCP.
    pub security: Security,
}

impl Link {
    /// The link at `endpoint` with the keys in `tls_dir` (`--tls-dir`), or
    /// plain TCP when `insecure` (`--insecure`); `Err` names what to give.
    pub fn new(endpoint: &str, tls_dir: Option<&std::path::Path>, insecure: bool) -> Result<Link, String> {
        Link::keyed(endpoint, tls_dir.map(|d| (d, "--tls-dir")), insecure)
    }

    /// [`Link::new`] with the keys' directory and where it was given
    /// (`--tls-dir`, or a scenario's `placement.tls`), which `Err` names.
    pub fn keyed(endpoint: &str, tls: Option<(&std::path::Path, &str)>, insecure: bool) -> Result<Link, String> {
        check_endpoint(endpoint)?;
        let tcp = endpoint.starts_with("tcp/");
        let security = match (tls, insecure) {
            (Some((_, from)), true) => return Err(format!("{from} and --insecure: give one")),
            (Some((_, from)), false) if tcp => {
                return Err(format!("with {from} the link is quic/ADDRESS:PORT (TLS runs over QUIC)"));
            }
            (Some((d, from)), false) => Security::Tls(Keys::load(d).map_err(|e| format!("{from}: {e}"))?),
            (None, true) if !tcp => return Err("--insecure is plain tcp/ADDRESS:PORT; quic/ needs --tls-dir".into()),
            (None, true) => Security::Insecure,
            (None, false) if tcp => {
                return Err("plain TCP is neither authenticated nor encrypted: give quic/ADDRESS:PORT with \
                            --tls-dir DIR (keys from `cosim keys`), or --insecure on a network you trust"
                    .into());
            }
            (None, false) => return Err("quic/ needs --tls-dir DIR: the keys `cosim keys` made for this host".into()),
        };
        Ok(Link { endpoint: endpoint.into(), security })
    }

    /// The same security on another endpoint (the bench's ping session).
    fn at(&self, endpoint: String) -> Link {
        Link { endpoint, security: self.security.clone() }
    }
}

/// A session config: scouting off, only `link`'s endpoint (listened on
/// or connected to), its keys when it has them; a link not open within
/// `open_within` fails (QUIC hears no "refused": an absent or refusing
/// peer is only a handshake that does not finish).
fn config(link: &Link, listen: bool, open_within: Duration) -> Result<zenoh::Config, RecvError> {
    let mut c = zenoh::Config::default();
    let list = |on: bool| serde_json::to_string(&if on { vec![link.endpoint.clone()] } else { vec![] }).expect("strings serialise");
    let mode = if listen { "peer" } else { "client" };
    let mut settings = vec![
        ("mode", format!("{mode:?}")),
        ("listen/endpoints", list(listen)),
        ("connect/endpoints", list(!listen)),
        ("scouting/multicast/enabled", "false".into()),
        ("scouting/multicast/listen", "false".into()),
        ("scouting/gossip/enabled", "false".into()),
        ("transport/link/tx/lease", LEASE.as_millis().to_string()),
        ("transport/link/tx/keep_alive", "4".into()),
        ("transport/unicast/open_timeout", open_within.as_millis().clamp(100, 10_000).to_string()),
        // A peer that stops reading holds a blocking put for at most a
        // lease (Zenoh's default: 5 s), then its session is closed.
        ("transport/link/tx/queue/congestion_control/block/wait_before_close", LEASE.as_micros().to_string()),
    ];
    if let Security::Tls(keys) = &link.security {
        settings.extend(keys.zenoh());
    }
    for (k, v) in settings {
        c.insert_json5(k, &v).map_err(|e| RecvError::Link(format!("zenoh config {k} = {v}: {}", clean(&e.to_string()))))?;
    }
    Ok(c)
}

/// How long a listening session may take to open its own link.
const LISTENER_OPEN: Duration = Duration::from_secs(10);

/// What else a TLS link that does not open may mean.
fn refused_hint(link: &Link) -> String {
    match &link.security {
        Security::Tls(k) => format!(
            " (over TLS, a supervisor whose certificate is not of graph {:?}'s CA, or that does not name the address dialled, is refused the same way: check --tls-dir {})",
            k.graph,
            k.dir.display()
        ),
        Security::Insecure => String::new(),
    }
}

fn payload(s: &Sample) -> std::borrow::Cow<'_, [u8]> {
    s.payload().to_bytes()
}

/// The last path element of a liveliness token key: the role.
fn token_role(s: &Sample) -> Option<Role> {
    let k = s.key_expr().as_str();
    Role::NODES.into_iter().find(|r| k.rsplit('/').next() == Some(r.as_str()))
}

/// This machine's host name (`uname -n`).
pub fn hostname() -> String {
    let mut buf = [0u8; 256];
    // SAFETY: the buffer is valid for its length; gethostname NUL-terminates within it or fails.
    let ok = unsafe { libc::gethostname(buf.as_mut_ptr().cast(), buf.len()) } == 0;
    let n = buf.iter().position(|b| *b == 0).unwrap_or(0);
    if ok && n > 0 { String::from_utf8_lossy(&buf[..n]).into_owned() } else { "unknown".into() }
}

/// Which of the observer and the controller run on host B (the plant
/// always runs beside the supervisor on host A).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Split {
    /// Both on host B: the estimate hop stays in B's shared memory.
    Both,
    /// The observer on host B, the controller on host A.
    Observer,
    /// The controller on host B, the observer on host A.
    Controller,
}

impl Split {
    /// The split that puts exactly `remote` on host B (`None`: nothing
    /// remote, or a role that cannot be).
    pub fn of(remote: &[Role]) -> Option<Split> {
        let has = |r| remote.contains(&r);
        if remote.iter().any(|r| !matches!(r, Role::Observer | Role::Controller)) {
            return None;
        }
        match (has(Role::Observer), has(Role::Controller)) {
            (true, true) => Some(Split::Both),
            (true, false) => Some(Split::Observer),
            (false, true) => Some(Split::Controller),
            (false, false) => None,
        }
    }

    /// True when `role` runs on host B.
    pub fn remote(self, role: Role) -> bool {
        match role {
            Role::Observer => self != Split::Controller,
            Role::Controller => self != Split::Observer,
            Role::Plant | Role::Supervisor => false,
        }
    }

    /// The roles on host B.
    pub fn roles(self) -> Vec<Role> {
        Role::NODES.into_iter().filter(|r| self.remote(*r)).collect()
    }

    /// The remote node that relays progress and writes host B's hosts file
    /// (for `cosim ps` there): the observer when it is remote.
    pub fn relay(self) -> Role {
        if self.remote(Role::Observer) { Role::Observer } else { Role::Controller }
    }

    /// The remote node whose step ends host B's part: the one that replies.
    pub fn replier(self) -> Role {
        if self == Split::Observer { Role::Observer } else { Role::Controller }
    }

    /// The host of each role: `a` for host A's, `b` for host B's.
    pub fn hosts(self, a: &str, b: &str) -> [(Role, String); 4] {
        [Role::Supervisor, Role::Plant, Role::Observer, Role::Controller].map(|r| (r, if self.remote(r) { b } else { a }.to_string()))
    }

    fn words(self) -> String {
        self.roles().iter().map(|r| r.as_str()).collect::<Vec<_>>().join(" ")
    }

    fn parse(words: &str) -> Option<Split> {
        let roles: Option<Vec<Role>> = words.split_whitespace().map(|w| Role::NODES.into_iter().find(|r| r.as_str() == w)).collect();
        Split::of(&roles?)
    }
}

/// True once every one of `publishers` has a matching subscriber, polled
/// for at most `within`.
fn matched(publishers: &[&Publisher<'static>], within: Duration) -> bool {
    let start = Instant::now();
    loop {
        if publishers.iter().all(|p| p.matching_status().wait().is_ok_and(|m| m.matching())) {
            return true;
        }
        if start.elapsed() >= within {
            return false;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
}

/// The supervisor's side on host A.
pub struct Hub {
    _session: Session,
    link: Link,
    split: Split,
    /// To a remote observer.
    measurement: Option<Publisher<'static>>,
    /// To a remote controller whose observer is here.
    estimate: Option<Publisher<'static>>,
    control: Publisher<'static>,
    progress: Publisher<'static>,
    status: Subscriber<FifoChannelHandler<Sample>>,
    /// From a remote controller: the estimate it used and its command.
    reply: Option<Subscriber<FifoChannelHandler<Sample>>>,
    /// From a remote observer whose controller is here.
    observed: Option<Subscriber<FifoChannelHandler<Sample>>>,
    alive: Subscriber<FifoChannelHandler<Sample>>,
    _token: LivelinessToken,
    _offer: Queryable<()>,
    /// The host each remote role named in its HELLO.
    hosts: RefCell<[String; 4]>,
    /// Roles whose token was seen.
    joined: RefCell<[bool; 4]>,
    /// Step sends that were held: (step, start, how long).
    held: RefCell<Vec<(u64, Instant, Duration)>>,
    /// The peers of host A's session: who is linked, who was lost when.
    peers: Arc<Mutex<Peers>>,
}

impl Hub {
    /// Listens on `endpoint` for the nodes `split` puts on host B, of run
    /// `run_id`; the offer names the run, `host` (this host) and the split.
    pub fn open(link: &Link, run_id: &str, host: &str, split: Split) -> Result<Self, RecvError> {
        let endpoint = &link.endpoint;
        let mut c = config(link, true, LISTENER_OPEN)?;
        if let Security::Tls(keys) = &link.security {
            let acl = keys.access_control();
            c.insert_json5("access_control", &acl)
                .map_err(|e| RecvError::Link(format!("zenoh access_control {acl}: {}", clean(&e.to_string()))))?;
        }
        let session = zenoh::open(c).wait().map_err(|e| zerr(format!("cannot listen on {endpoint}: {e}")))?;
        let offer_bytes = format!("{run_id}\n{host}\n{}", split.words()).into_bytes();
        let offer = session
            .declare_queryable(OFFER)
            .callback(move |q| {
                let _ = q.reply(OFFER, offer_bytes.clone()).wait();
            })
            .wait()
            .map_err(zerr)?;
        let publisher = |what: &str| {
            session.declare_publisher(key(run_id, what)).congestion_control(CongestionControl::Block).express(true).wait().map_err(zerr)
        };
        let subscriber = |what: &str| session.declare_subscriber(key(run_id, what)).wait().map_err(zerr);
        let observer_here = !split.remote(Role::Observer);
        let controller_here = !split.remote(Role::Controller);
        let hub = Hub {
            measurement: if observer_here { None } else { Some(publisher("measurement")?) },
            estimate: if observer_here { Some(publisher("estimate")?) } else { None },
            control: publisher("control")?,
            // Never holds up the step loop: a report that cannot go is dropped.
            progress: session
                .declare_publisher(key(run_id, "progress"))
                .congestion_control(CongestionControl::Drop)
                .wait()
                .map_err(zerr)?,
            status: subscriber("status")?,
            reply: if controller_here { None } else { Some(subscriber("reply")?) },
            observed: if controller_here { Some(subscriber("observed")?) } else { None },
            alive: session.liveliness().declare_subscriber(key(run_id, "alive/*")).history(true).wait().map_err(zerr)?,
            _token: session.liveliness().declare_token(key(run_id, "alive/supervisor")).wait().map_err(zerr)?,
            _offer: offer,
            link: link.clone(),
            split,
            hosts: RefCell::new(Default::default()),
            joined: RefCell::new([false; 4]),
            held: RefCell::new(Vec::new()),
            peers: Arc::new(Mutex::new(Peers::default())),
            _session: session,
        };
        // Zenoh closes a stalled peer's whole transport (no link event),
        // so a link's opening says who the peer is and the transport's
        // closing says when it was lost.
        let info = hub._session.info();
        let peers = hub.peers.clone();
        info.link_events_listener()
            .callback(move |event| {
                if event.kind() == SampleKind::Put {
                    let link = event.link();
                    let name = link.auth_identifier().map_or("no certificate".into(), |n| format!("{:?}", clean(n)));
                    lock(&peers).linked(*link.zid(), format!("{name} at {} (zenoh id {})", clean(&link.dst().to_string()), link.zid()));
                }
            })
            .background()
            .wait()
            .map_err(zerr)?;
        let peers = hub.peers.clone();
        info.transport_events_listener()
            .callback(move |event| {
                if event.kind() == SampleKind::Delete {
                    lock(&peers).lost(event.transport().zid());
                }
            })
            .background()
            .wait()
            .map_err(zerr)?;
        Ok(hub)
    }

    /// The step sends a peer held up, each with the peers whose link closed
    /// from its start to a lease after its end: a peer that stops reading
    /// holds a blocking send until Zenoh closes its link.
    pub fn stalls(&self) -> Vec<Stall> {
        let peers = lock(&self.peers);
        let during = |from: Instant, to: Instant| peers.lost.iter().filter(move |(t, _)| *t >= from && *t <= to).map(|(_, p)| p.clone());
        let held = self.held.borrow();
        held.iter().map(|&(step, start, held)| Stall { step, held, peers: during(start, start + held + LEASE).collect() }).collect()
    }

    /// Puts step `k`'s input on `out`, keeping it among the held sends
    /// when a peer held it up.
    fn put_step(&self, out: &Publisher<'static>, k: u64, bytes: Vec<u8>) -> Result<(), RecvError> {
        let start = Instant::now();
        out.put(bytes).wait().map_err(zerr)?;
        let took = start.elapsed();
        let mut held = self.held.borrow_mut();
        if took >= HELD && held.len() < KEPT {
            held.push((k, start, took));
        }
        Ok(())
    }

    /// Waits up to `within` until host B's subscriptions to the step input
    /// and the control messages have reached this session: a sample put
    /// before then would not be delivered, and START must not be lost.
    pub fn wait_matched(&self, within: Duration) -> Result<(), RecvError> {
        let input = self.measurement.as_ref().or(self.estimate.as_ref()).expect("a hub sends one step input");
        if matched(&[input, &self.control], within) {
            return Ok(());
        }
        Err(RecvError::Link(format!("host B's subscriptions did not reach host A within {within:?}")))
    }

    /// The endpoint listened on.
    pub fn endpoint(&self) -> &str {
        &self.link.endpoint
    }

    /// How the link is secured: `"tls"` or `"insecure"` (summary.json).
    pub fn transport(&self) -> &'static str {
        self.link.security.transport()
    }

    /// Which nodes run on host B.
    pub fn split(&self) -> Split {
        self.split
    }

    /// The remote roles.
    pub fn roles(&self) -> Vec<Role> {
        self.split.roles()
    }

    /// The host `role` named (or "the remote host" before its HELLO).
    pub fn host(&self, role: Role) -> String {
        let h = self.host_name(role);
        if h.is_empty() { "the remote host".into() } else { format!("host {h}") }
    }

    /// The host name `role` gave in its HELLO (empty before it).
    pub fn host_name(&self, role: Role) -> String {
        self.hosts.borrow()[role.index() as usize].clone()
    }

    /// Sends a control message to the remote nodes.
    pub fn control(&self, c: &Control) -> Result<(), RecvError> {
        tracing::debug!(kind = c.kind, "control to host B");
        self.control.put(encode_control(c)).wait().map_err(zerr)
    }

    /// Sends a progress report, for `cosim ps` on the remote host.
    pub fn progress(&self, p: &Progress) {
        let _ = self.progress.put(encode(p)).wait();
    }

    /// The next status from a remote node, if any.
    pub fn status(&self) -> Result<Option<Status>, RecvError> {
        let Some(s) = self.status.try_recv().map_err(zerr)? else { return Ok(None) };
        let st = decode_status(&payload(&s))?;
        // Host B speaks only for the roles the placement put there.
        if !Role::from_index(st.role).is_some_and(|r| self.split.remote(r)) {
            let who = Role::from_index(st.role).map_or(format!("role {}", st.role), |r| format!("the {r}, which runs on host A"));
            return Err(RecvError::Link(format!("refused a status message from host B for {who}")));
        }
        if st.kind == status::HELLO
            && let Some(role) = Role::from_index(st.role)
        {
            self.hosts.borrow_mut()[role.index() as usize] = st.text();
        }
        Ok(Some(st))
    }

    /// A remote node whose session ended since it joined: the role and how.
    pub fn lost(&self) -> Option<(Role, String)> {
        while let Ok(Some(s)) = self.alive.try_recv() {
            let Some(role) = token_role(&s).filter(|r| self.split.remote(*r)) else { continue };
            let i = role.index() as usize;
            match s.kind() {
                SampleKind::Put => self.joined.borrow_mut()[i] = true,
                SampleKind::Delete if self.joined.borrow()[i] => {
                    let how = format!(
                        "on {} is gone: its Zenoh session ended (the process died, or no keep-alive within the {LEASE:?} lease: link down)",
                        self.host(role)
                    );
                    return Some((role, how));
                }
                SampleKind::Delete => {}
            }
        }
        None
    }

    /// Sends Measurement(k) to the remote observer, stamped now; returns the stamp.
    pub fn send_measurement(&self, mut m: Measurement) -> Result<u64, RecvError> {
        let out = self.measurement.as_ref().ok_or_else(|| RecvError::Link("the observer runs on this host".into()))?;
        let stamp = bus::monotonic_ns();
        m.h.stamp = stamp;
        self.put_step(out, m.h.step, encode(&m))?;
        starting(m.h.step, "Measurement sent to host B");
        Ok(stamp)
    }

    /// Sends Estimate(k), made by this host's observer, to the remote
    /// controller; returns the time it went.
    pub fn send_estimate(&self, e: &Estimate) -> Result<u64, RecvError> {
        let out = self.estimate.as_ref().ok_or_else(|| RecvError::Link("the observer runs on the remote host".into()))?;
        let stamp = bus::monotonic_ns();
        self.put_step(out, e.h.step, encode(e))?;
        starting(e.h.step, "Estimate sent to host B");
        Ok(stamp)
    }

    /// Waits for Reply(k) from the remote controller (as [`StepWait`] says):
    /// the estimate the command was computed from, the command, and the
    /// time host B held the step (ns, from the estimate to the command on
    /// its clock).
    pub fn recv_reply(&self, w: StepWait, alive: impl FnMut() -> Result<(), RecvError>) -> Result<(Estimate, Command, u64), RecvError> {
        let sub = self.reply.as_ref().ok_or_else(|| RecvError::Link("the controller runs on this host".into()))?;
        let (e, c) = w.wait(sub, alive, |b| {
            let (e, c): (Estimate, Command) = decode_pair(b, "reply")?;
            Ok(((e, c), [e.h, c.h]))
        })?;
        starting(c.h.step, "Reply received from host B");
        Ok((e, c, c.h.stamp.saturating_sub(e.h.stamp)))
    }

    /// Waits for Estimate(k) from the remote observer (as [`StepWait`]
    /// says): the estimate and the time host B held the step (ns, from the
    /// measurement's arrival to the estimate on its clock).
    pub fn recv_estimate(&self, w: StepWait, alive: impl FnMut() -> Result<(), RecvError>) -> Result<(Estimate, u64), RecvError> {
        let sub = self.observed.as_ref().ok_or_else(|| RecvError::Link("the controller runs on the remote host".into()))?;
        w.wait(sub, alive, |b| {
            let (e, held): (Estimate, u64) = decode_pair(b, "estimate")?;
            Ok(((e, held), [e.h, e.h]))
        })
    }
}

/// A wait of the supervisor for step `k` of run `run` from host B: at most
/// `deadline`, asking `alive()` after each empty `slice` (as
/// [`crate::transport::Waiter::recv`]).
#[derive(Clone, Copy, Debug)]
pub struct StepWait {
    /// The run's hash.
    pub run: u64,
    /// The step.
    pub k: u64,
    /// The step deadline.
    pub deadline: Duration,
    /// The wait between liveness checks.
    pub slice: Duration,
}

impl StepWait {
    /// Waits on `sub` for a message that `parse` turns into a value and the
    /// headers it carries, all of step `k` of run `run`.
    fn wait<T>(
        self,
        sub: &Subscriber<FifoChannelHandler<Sample>>,
        mut alive: impl FnMut() -> Result<(), RecvError>,
        parse: impl Fn(&[u8]) -> Result<(T, [bus::Header; 2]), RecvError>,
    ) -> Result<T, RecvError> {
        let mut start: Option<Instant> = None;
        loop {
            let left = start.map_or(self.deadline, |s| self.deadline.saturating_sub(s.elapsed()));
            if left.is_zero() {
                return Err(RecvError::Timeout(self.deadline));
            }
            if let Some(s) = sub.recv_timeout(left.min(self.slice)).map_err(zerr)? {
                let (v, headers) = parse(&payload(&s))?;
                for h in headers {
                    if h.run != self.run {
                        return Err(RecvError::Run(h.run));
                    }
                    if h.step != self.k {
                        return Err(RecvError::Step { expected: self.k, got: h.step });
                    }
                }
                return Ok(v);
            }
            start.get_or_insert_with(Instant::now);
            alive()?;
        }
    }
}

/// Where a remote node connects and what it calls its host.
#[derive(Clone, Debug)]
pub struct Connect {
    /// The supervisor's endpoint, e.g. `quic/10.0.0.1:7447`, and this
    /// host's keys.
    pub link: Link,
    /// This host's name in the supervisor's messages.
    pub host: String,
    /// How long to try to reach the supervisor.
    pub timeout: Duration,
}

/// A remote node's side on host B.
pub struct Uplink {
    _session: Session,
    host: String,
    supervisor_host: String,
    split: Split,
    /// The relaying node's only, until [`Uplink::relay_progress`] takes it.
    progress: Option<Subscriber<FifoChannelHandler<Sample>>>,
    status: Publisher<'static>,
    /// The node that answers the supervisor: the controller's reply, or the
    /// estimate of an observer whose controller is on host A.
    reply: Publisher<'static>,
    control: Subscriber<FifoChannelHandler<Sample>>,
    /// The step input that crosses: Measurement(k) for the observer,
    /// Estimate(k) for a controller whose observer is on host A; `None`
    /// for a controller beside its observer. A subscription nobody reads
    /// fills its bounded channel and then blocks the session's receive
    /// path (STOP, liveliness), so there is none.
    input: Option<Subscriber<FifoChannelHandler<Sample>>>,
    /// When the last step input arrived (this host's clock).
    arrived: std::cell::Cell<u64>,
    supervisor: Subscriber<FifoChannelHandler<Sample>>,
    _token: LivelinessToken,
}

impl Uplink {
    /// Connects to the supervisor at `to.link.endpoint` as `role` (retrying for
    /// `to.timeout`); returns the link and the run id. Fails when the graph
    /// offered runs `role` on its own host.
    pub fn connect(to: &Connect, role: Role) -> Result<(Uplink, String), RecvError> {
        let start = Instant::now();
        let session = loop {
            match zenoh::open(config(&to.link, false, to.timeout.saturating_sub(start.elapsed()))?).wait() {
                Ok(s) => break s,
                Err(e) if start.elapsed() >= to.timeout => {
                    return Err(zerr(format!(
                        "no supervisor at {} within {:?}: {e}{}",
                        to.link.endpoint,
                        to.timeout,
                        refused_hint(&to.link)
                    )));
                }
                Err(_) => std::thread::sleep(Duration::from_millis(100)),
            }
        };
        let offer = loop {
            let replies = session.get(OFFER).timeout(Duration::from_millis(500)).wait().map_err(zerr)?;
            if let Ok(Ok(s)) = replies.recv().map(|r| r.into_result()) {
                break payload(&s).into_owned();
            }
            if start.elapsed() >= to.timeout {
                return Err(zerr(format!("{} offers no graph within {:?}", to.link.endpoint, to.timeout)));
            }
            std::thread::sleep(Duration::from_millis(100));
        };
        let offer = String::from_utf8(offer).map_err(|_| RecvError::Link("the offer's run id is not UTF-8".into()))?;
        // Printed below and in errors: the other host wrote it.
        let offer = bus::printable(&offer);
        let mut lines = offer.lines();
        let (run_id, supervisor_host) = (lines.next().unwrap_or_default().to_string(), lines.next().unwrap_or("A").to_string());
        let split = Split::parse(lines.next().unwrap_or_default())
            .ok_or_else(|| RecvError::Link(format!("the offer of {} names no remote nodes", to.link.endpoint)))?;
        if !split.remote(role) {
            return Err(RecvError::Link(format!(
                "run {run_id} at {} runs its {role} on host {supervisor_host} ([placement] {role} = \"local\"): it remotes only the {}",
                to.link.endpoint,
                split.words().replace(' ', " and ")
            )));
        }
        // A node of this role in the run already (a second set of nodes, a
        // late joiner): refused before it says anything to the run.
        let holder = session
            .liveliness()
            .get(key(&run_id, &format!("alive/{}", role.as_str())))
            .timeout(Duration::from_millis(500))
            .wait()
            .map_err(zerr)?;
        if std::iter::from_fn(|| holder.recv().ok()).any(|r| r.result().is_ok()) {
            return Err(RecvError::Link(format!(
                "run {run_id} at {} has its {role} node already: a graph has one node per role",
                to.link.endpoint
            )));
        }
        let publisher = |what: &str| {
            session.declare_publisher(key(&run_id, what)).congestion_control(CongestionControl::Block).express(true).wait().map_err(zerr)
        };
        let subscriber = |what: &str| session.declare_subscriber(key(&run_id, what)).wait().map_err(zerr);
        let input = match role {
            Role::Observer => Some(subscriber("measurement")?),
            Role::Controller if split == Split::Controller => Some(subscriber("estimate")?),
            _ => None,
        };
        let link = Uplink {
            status: publisher("status")?,
            reply: publisher(if role == Role::Observer { "observed" } else { "reply" })?,
            control: subscriber("control")?,
            input,
            arrived: std::cell::Cell::new(0),
            progress: if role == split.relay() { Some(subscriber("progress")?) } else { None },
            supervisor_host,
            split,
            supervisor: session.liveliness().declare_subscriber(key(&run_id, "alive/supervisor")).history(true).wait().map_err(zerr)?,
            _token: session.liveliness().declare_token(key(&run_id, &format!("alive/{}", role.as_str()))).wait().map_err(zerr)?,
            host: to.host.clone(),
            _session: session,
        };
        // HELLO and the first reply must not be put before the supervisor's
        // subscriptions are known here (Zenoh would not deliver them).
        let answers = role == split.replier();
        let publishers: &[&Publisher] = if answers { &[&link.status, &link.reply] } else { &[&link.status] };
        if !matched(publishers, to.timeout.saturating_sub(start.elapsed())) {
            return Err(zerr(format!(
                "the supervisor's subscriptions at {} did not reach this host within {:?}",
                to.link.endpoint, to.timeout
            )));
        }
        Ok((link, run_id))
    }

    /// Which nodes run on this host (as the supervisor's offer said).
    pub fn split(&self) -> Split {
        self.split
    }

    /// This host's name.
    pub fn host(&self) -> &str {
        &self.host
    }

    /// The supervisor's host as its offer named it.
    pub fn supervisor_host(&self) -> &str {
        &self.supervisor_host
    }

    /// The relaying node's ([`Split::relay`]): relays the supervisor's progress reports into this
    /// host's iceoryx2 `progress` service of run `run_id` (on a thread of
    /// its own, until the session ends), so that `cosim ps` here shows them.
    pub fn relay_progress(&mut self, run_id: &str) {
        let Some(sub) = self.progress.take() else { return };
        let run_id = run_id.to_string();
        std::thread::spawn(move || {
            let out = match crate::discovery::ProgressRelay::open(&run_id) {
                Ok(o) => o,
                Err(e) => {
                    tracing::warn!("no progress for cosim ps on this host: {e}");
                    // Still read: a subscription nobody reads stalls the session.
                    while sub.recv().is_ok() {}
                    return;
                }
            };
            while let Ok(s) = sub.recv() {
                match decode(&payload(&s)) {
                    Ok(p) => out.send(p),
                    Err(e) => tracing::warn!("progress for cosim ps: {e}"),
                }
            }
        });
    }

    /// Sends a status to the supervisor (HELLO carries this host's name).
    pub fn say(&self, mut st: Status) -> Result<(), RecvError> {
        if st.kind == status::HELLO {
            let named = Status::new(st.h.run, st.h.step, st.kind, st.role, &self.host);
            (st.text, st.len) = (named.text, named.len);
        }
        self.status.put(encode(&st)).wait().map_err(zerr)
    }

    /// The next control message, if any.
    pub fn control(&self) -> Result<Option<Control>, RecvError> {
        let c = self.control.try_recv().map_err(zerr)?.map(|s| decode_control(&payload(&s))).transpose()?;
        if let Some(c) = &c {
            tracing::debug!(kind = c.kind, "control from the supervisor");
        }
        Ok(c)
    }

    /// Waits up to `wait` for a control message.
    pub fn wait_control(&self, wait: Duration) -> Result<Option<Control>, RecvError> {
        let c = self.control.recv_timeout(wait).map_err(zerr)?.map(|s| decode_control(&payload(&s))).transpose()?;
        if let Some(c) = &c {
            tracing::debug!(kind = c.kind, "control from the supervisor");
        }
        Ok(c)
    }

    /// True once the supervisor's session has ended (or its link lease expired).
    pub fn supervisor_gone(&self) -> bool {
        while let Ok(Some(s)) = self.supervisor.try_recv() {
            if s.kind() == SampleKind::Delete {
                return true;
            }
        }
        false
    }

    /// Ok while the supervisor lives and has not said stop.
    pub fn alive(&self) -> Result<(), RecvError> {
        if self.supervisor_gone() {
            return Err(RecvError::Stopped(StopReason::SupervisorGone));
        }
        while let Some(c) = self.control()? {
            if c.kind == control::STOP {
                return Err(RecvError::Stopped(StopReason::Requested));
            }
        }
        Ok(())
    }

    /// Waits for step `k` of run `run` of the input that crosses to this
    /// node, `T` (`alive()` after each empty `slice`).
    fn recv_input<T: codec::Wire + StepMessage>(&self, run: u64, k: u64, slice: Duration) -> Result<T, RecvError> {
        let sub = self.input.as_ref().ok_or_else(|| RecvError::Link("this node's input does not cross the network".into()))?;
        let mut slices = 0u32;
        loop {
            if let Some(s) = sub.recv_timeout(slice).map_err(zerr)? {
                self.arrived.set(bus::monotonic_ns());
                let m: T = decode(&payload(&s))?;
                starting(m.header().step, "step input received from the supervisor");
                if m.header().run != run {
                    return Err(RecvError::Run(m.header().run));
                }
                if m.header().step != k {
                    return Err(RecvError::Step { expected: k, got: m.header().step });
                }
                return Ok(m);
            }
            slices += 1;
            if k == 0 && slices.is_multiple_of(20) {
                tracing::debug!(slices, "still waiting for step 0's input from the supervisor");
            }
            self.alive()?;
        }
    }

    /// The observer's: waits for Measurement(k) of run `run`.
    pub fn recv_measurement(&self, run: u64, k: u64, slice: Duration) -> Result<Measurement, RecvError> {
        self.recv_input(run, k, slice)
    }

    /// The controller's, when its observer is on host A: waits for
    /// Estimate(k) of run `run`, stamped with its arrival here.
    pub fn recv_estimate(&self, run: u64, k: u64, slice: Duration) -> Result<Estimate, RecvError> {
        let mut e: Estimate = self.recv_input(run, k, slice)?;
        e.h.stamp = self.arrived.get();
        Ok(e)
    }

    /// The observer's, when its controller is on host A: sends Estimate(k)
    /// and how long it was held here since its measurement arrived.
    pub fn send_estimate(&self, mut e: Estimate) -> Result<(), RecvError> {
        e.h.stamp = bus::monotonic_ns();
        let held = e.h.stamp.saturating_sub(self.arrived.get());
        self.reply.put(encode_pair(&e, &held)).wait().map_err(zerr)
    }

    /// The controller's: sends Reply(k), the estimate the command was
    /// computed from (stamped when it was there for the controller on this
    /// host) and the command, stamped now.
    pub fn send_reply(&self, e: &Estimate, mut c: Command) -> Result<(), RecvError> {
        c.h.stamp = bus::monotonic_ns();
        starting(c.h.step, "Reply to be sent to the supervisor");
        self.reply.put(encode_pair(e, &c)).wait().map_err(zerr)?;
        starting(c.h.step, "Reply sent to the supervisor");
        Ok(())
    }
}

/// A debug line for the first steps across the link (`RUST_LOG=graph=debug`):
/// what a start-up that stalls got as far as.
fn starting(step: u64, what: &str) {
    if step < 2 {
        tracing::debug!(step, "{what}");
    }
}

/// Keys of `cosim bench --two-host`'s own session (beside the graph's).
const BENCH: &str = "cosim/bench";

/// Bytes of one plain ping (a Measurement) and of its answer (an Estimate
/// and a Command): the payloads of one split step's two crossings.
pub const PING_BYTES: (usize, usize) =
    (codec::HEADER + size_of::<Measurement>(), codec::HEADER + size_of::<Estimate>() + size_of::<Command>());

/// The link of the bench's ping session: `link` with its port + 1 (the
/// graph's own session listens on `link`'s endpoint), secured the same way.
pub fn ping_link(link: &Link) -> Result<Link, RecvError> {
    let endpoint = &link.endpoint;
    let bad = || RecvError::Link(format!("{endpoint}: expected quic/ADDRESS:PORT or tcp/ADDRESS:PORT"));
    let (addr, port) = endpoint.rsplit_once(':').ok_or_else(bad)?;
    let port: u16 = port.parse().map_err(|_| bad())?;
    Ok(link.at(format!("{addr}:{}", port.checked_add(1).ok_or_else(bad)?)))
}

/// Host A's side of `cosim bench --two-host`: plain Zenoh ping-pong with
/// the peer, and the peer's cue to start a pair of remote nodes.
pub struct PingHost {
    _session: Session,
    ping: Publisher<'static>,
    next: Publisher<'static>,
    pong: Subscriber<FifoChannelHandler<Sample>>,
    _token: LivelinessToken,
}

impl PingHost {
    /// Listens on `link` and waits up to `timeout` for the peer.
    pub fn open(link: &Link, timeout: Duration) -> Result<Self, RecvError> {
        let endpoint = &link.endpoint;
        let session =
            zenoh::open(config(link, true, LISTENER_OPEN)?).wait().map_err(|e| zerr(format!("cannot listen on {endpoint}: {e}")))?;
        let publisher = |what: &str| {
            session.declare_publisher(format!("{BENCH}/{what}")).congestion_control(CongestionControl::Block).express(true).wait()
        };
        let peer = session.liveliness().declare_subscriber(format!("{BENCH}/alive/peer")).history(true).wait().map_err(zerr)?;
        let host = PingHost {
            ping: publisher("ping").map_err(zerr)?,
            next: publisher("next").map_err(zerr)?,
            pong: session.declare_subscriber(format!("{BENCH}/pong")).wait().map_err(zerr)?,
            _token: session.liveliness().declare_token(format!("{BENCH}/alive/host")).wait().map_err(zerr)?,
            _session: session,
        };
        match peer.recv_timeout(timeout).map_err(zerr)? {
            Some(s) if s.kind() == SampleKind::Put => Ok(host),
            _ => Err(zerr(format!("no bench peer (cosim bench --peer) connected to {endpoint} within {timeout:?}"))),
        }
    }

    /// Tells the peer to start an observer and a controller for the next run.
    pub fn cue_nodes(&self) -> Result<(), RecvError> {
        self.next.put(&b"nodes"[..]).wait().map_err(zerr)
    }

    /// `cycles` round trips after 100 warm-up ones; µs per round trip.
    pub fn round_trips(&self, cycles: u64) -> Result<f64, RecvError> {
        let buf = [0u8; PING_BYTES.0];
        let mut t0 = Instant::now();
        for i in 0..cycles + 100 {
            if i == 100 {
                t0 = Instant::now();
            }
            self.ping.put(&buf[..]).wait().map_err(zerr)?;
            match self.pong.recv_timeout(Duration::from_secs(5)).map_err(zerr)? {
                Some(s) if s.payload().len() == PING_BYTES.1 => {}
                Some(s) => return Err(zerr(format!("a pong of {} bytes, expected {}", s.payload().len(), PING_BYTES.1))),
                None => return Err(zerr("no pong within 5 s")),
            }
        }
        Ok(t0.elapsed().as_secs_f64() * 1e6 / cycles as f64)
    }
}

/// Host B's side of `cosim bench --two-host`: answers every ping with a
/// pong of the reply's size (on its own thread) while connected.
pub struct PingPeer {
    _session: Session,
    next: Subscriber<FifoChannelHandler<Sample>>,
    host: Subscriber<FifoChannelHandler<Sample>>,
    gone: std::cell::Cell<bool>,
    _token: LivelinessToken,
    _echo: std::thread::JoinHandle<()>,
}

impl PingPeer {
    /// Connects to the bench at `link` (retrying for `timeout`).
    pub fn connect(link: &Link, timeout: Duration) -> Result<Self, RecvError> {
        let (start, endpoint) = (Instant::now(), &link.endpoint);
        let session = loop {
            match zenoh::open(config(link, false, timeout.saturating_sub(start.elapsed()))?).wait() {
                Ok(s) => break s,
                Err(e) if start.elapsed() >= timeout => {
                    return Err(zerr(format!("no bench at {endpoint} within {timeout:?}: {e}{}", refused_hint(link))));
                }
                Err(_) => std::thread::sleep(Duration::from_millis(100)),
            }
        };
        let ping = session.declare_subscriber(format!("{BENCH}/ping")).wait().map_err(zerr)?;
        let pong = session
            .declare_publisher(format!("{BENCH}/pong"))
            .congestion_control(CongestionControl::Block)
            .express(true)
            .wait()
            .map_err(zerr)?;
        let echo = std::thread::spawn(move || {
            let buf = [0u8; PING_BYTES.1];
            while let Ok(s) = ping.recv() {
                if s.payload().len() != PING_BYTES.0 || pong.put(&buf[..]).wait().is_err() {
                    break;
                }
            }
        });
        Ok(PingPeer {
            next: session.declare_subscriber(format!("{BENCH}/next")).wait().map_err(zerr)?,
            host: session.liveliness().declare_subscriber(format!("{BENCH}/alive/host")).history(true).wait().map_err(zerr)?,
            _token: session.liveliness().declare_token(format!("{BENCH}/alive/peer")).wait().map_err(zerr)?,
            gone: std::cell::Cell::new(false),
            _echo: echo,
            _session: session,
        })
    }

    /// Waits up to `wait` for the cue to start a pair of nodes: true when cued.
    pub fn cued(&self, wait: Duration) -> bool {
        self.next.recv_timeout(wait).is_ok_and(|s| s.is_some())
    }

    /// True once the bench's session has ended.
    pub fn host_gone(&self) -> bool {
        while let Ok(Some(s)) = self.host.try_recv() {
            if s.kind() == SampleKind::Delete {
                self.gone.set(true);
            }
        }
        self.gone.get()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn endpoints_are_checked_and_zenoh_errors_lose_their_source_locations() {
        for ok in ["tcp/10.0.0.1:7447", "tcp/[::1]:7447", "tcp/host-b.lan:7447", "tcp/localhost:1", "quic/10.0.0.1:7447"] {
            assert_eq!(check_endpoint(ok), Ok(()), "{ok}");
        }
        for bad in [
            "tcp/999.1.1.1:7447",
            "garbage",
            "tcp/10.0.0.1",
            "tcp/10.0.0.1:99999",
            "tcp/10.0.0.1:0",
            "udp/10.0.0.1:7447",
            "tcp/:7447",
            "tcp/[zz]:1",
            "tcp/a b:1",
        ] {
            assert!(check_endpoint(bad).is_err(), "{bad}");
        }
        // Plain TCP only when asked for by name; TLS only over QUIC, with keys.
        let need = |ep: &str, tls: Option<&std::path::Path>, insecure: bool| Link::new(ep, tls, insecure).unwrap_err();
        assert!(need("tcp/10.0.0.1:7447", None, false).contains("neither authenticated nor encrypted"));
        assert!(need("quic/10.0.0.1:7447", None, false).contains("needs --tls-dir"));
        assert!(need("quic/10.0.0.1:7447", None, true).contains("--insecure is plain tcp/"));
        assert!(need("tcp/10.0.0.1:7447", Some("/nonexistent".as_ref()), false).contains("quic/ADDRESS:PORT"));
        assert!(need("quic/10.0.0.1:7447", Some("/nonexistent".as_ref()), true).contains("give one"));
        assert!(need("quic/10.0.0.1:7447", Some("/nonexistent".as_ref()), false).starts_with("--tls-dir: /nonexistent"));
        assert_eq!(Link::new("tcp/10.0.0.1:7447", None, true).unwrap().security, Security::Insecure);
        let z = "Can not create a new TCP listener bound to tcp/192.0.2.1:7447 at /home/ci/.cargo/registry/src/index.crates.io-1949cf8c6b5b557f/zenoh-link-tcp-1.10.2/src/unicast.rs:389. - Caused by Cannot assign requested address (os error 99) at /x/zenoh-1.10.2/src/net/runtime/orchestrator.rs:12.";
        assert_eq!(
            clean(z),
            "Can not create a new TCP listener bound to tcp/192.0.2.1:7447: Cannot assign requested address (os error 99)"
        );
        assert_eq!(clean("look at me: fine"), "look at me: fine");
        let bracketed = "bound to tcp/192.0.2.1:7447: [192.0.2.1:7447: Cannot assign requested address (os error 99) at /r/zenoh-link-commons-1.10.2/src/tcp.rs:61.]";
        assert_eq!(clean(bracketed), "bound to tcp/192.0.2.1:7447: [192.0.2.1:7447: Cannot assign requested address (os error 99)]");
    }

    /// Keys for hosts a, b and c of one CA, with host A's graph.json naming
    /// only a and b (c: a certificate of the CA for a host not in the graph).
    fn graph_keys(name: &str) -> (std::path::PathBuf, Link) {
        let dir = std::env::temp_dir().join(format!("cosim-hub-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let hosts = ["a=127.0.0.1", "b", "c"].map(|h| security::HostSpec::parse(h).unwrap());
        security::make_keys(&dir, "g", &hosts, 1).unwrap();
        std::fs::write(dir.join("a/graph.json"), r#"{"graph": "g", "host": "a", "hosts": ["a", "b"]}"#).unwrap();
        let port = 21_000 + std::process::id() % 20_000 + if name == "acl" { 0 } else { 2 };
        let link = Link::new(&format!("quic/127.0.0.1:{port}"), Some(&dir.join("a")), false).unwrap();
        (dir, link)
    }

    /// A raw Zenoh client of `link`'s endpoint with host `h`'s keys.
    fn client(dir: &std::path::Path, link: &Link, h: &str) -> Session {
        let as_h = Link::new(&link.endpoint, Some(&dir.join(h)), false).unwrap();
        zenoh::open(config(&as_h, false, Duration::from_secs(5)).unwrap()).wait().unwrap()
    }

    fn offer(s: &Session) -> Option<String> {
        let replies = s.get(OFFER).timeout(Duration::from_secs(2)).wait().unwrap();
        replies.recv().ok().and_then(|r| r.into_result().ok()).map(|s| String::from_utf8_lossy(&payload(&s)).into_owned())
    }

    #[test]
    fn host_a_answers_only_the_graphs_hosts_by_certificate_name() {
        let (dir, link) = graph_keys("acl");
        let _hub = Hub::open(&link, "r1", "A", Split::Both).unwrap();
        // b is in the graph: it reads the offer.
        assert_eq!(offer(&client(&dir, &link, "b")).as_deref(), Some("r1\nA\nobserver controller"));
        // c's certificate is of the same CA, so its link opens, but the
        // graph does not name it: nothing of cosim's reaches it.
        assert_eq!(offer(&client(&dir, &link, "c")), None);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn host_b_speaks_only_for_the_roles_placed_there() {
        let (dir, link) = graph_keys("role");
        let hub = Hub::open(&link, "r2", "A", Split::Controller).unwrap();
        let b = client(&dir, &link, "b");
        let status = b.declare_publisher(key("r2", "status")).wait().unwrap();
        assert!(matched(&[&status], Duration::from_secs(10)), "host A's status subscription did not reach b");
        let says = |role: Role| {
            status.put(encode(&Status::new(1, 0, status::HELLO, role.index(), "B"))).wait().unwrap();
            let t = Instant::now();
            loop {
                match hub.status() {
                    Ok(None) if t.elapsed() < Duration::from_secs(10) => std::thread::sleep(Duration::from_millis(5)),
                    r => return r,
                }
            }
        };
        assert!(says(Role::Controller).unwrap().is_some(), "the remote controller's status");
        for r in [Role::Observer, Role::Plant, Role::Supervisor] {
            let e = says(r).unwrap_err().to_string();
            assert!(e.contains(&format!("refused a status message from host B for the {r}, which runs on host A")), "{e}");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
