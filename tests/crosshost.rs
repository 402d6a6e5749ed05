//! Two hosts (docs/ARCHITECTURE.md, "Two hosts"): the supervisor and plant
//! in one network namespace, the observer and controller (or one of them
//! alone) in another,
//! joined by a veth pair, each with its own iceoryx2 root and its own
//! /dev/shm (a tmpfs in the mount namespace `ip netns exec` gives), so
//! nothing can pass through shared memory. The traces must be the
//! single-host ones byte for byte; a killed remote controller and a cut
//! link must end the run naming the node, the host and the step.
//!
//! Where namespaces cannot be made, the test says so and runs the same
//! checks with both "hosts" on loopback, each with its own iceoryx2 root
//! (and shared-memory prefix); the link is then "cut" by stopping host B's
//! processes (SIGSTOP), which silences their keep-alives the same way.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use cosim_tests::*;

mod pyenv;

/// The two "hosts" of one test.
struct Hosts {
    /// Network namespaces (A, B) and A's veth end, or None on loopback.
    netns: Option<(String, String, String)>,
    endpoint: String,
    /// How each host secures the link: `--tls-dir` its keys (made by
    /// `cosim keys` for this test), or `--insecure`.
    flags_a: String,
    flags_b: String,
    dir: PathBuf,
    /// The nodes on host B (`--place NODE=remote`).
    remote: &'static [&'static str],
}

/// The flag of a plain-TCP host.
const INSECURE: &str = "--insecure";

/// Both nodes on host B, the natural split.
const BOTH: &[&str] = &["observer", "controller"];

/// The file stem of node `role`'s pid and exit code on host B.
fn tag(role: &str) -> &'static str {
    if role == "observer" { "obs" } else { "ctl" }
}

impl Hosts {
    fn new(name: &str) -> Hosts {
        Hosts::with(name, BOTH)
    }

    /// Hosts with only `remote` on host B, over mutual TLS (QUIC).
    fn with(name: &str, remote: &'static [&'static str]) -> Hosts {
        let mut h = Hosts::plain(name, remote);
        let addr = h.endpoint.trim_start_matches("tcp/").rsplit_once(':').unwrap().0.to_string();
        h.endpoint = h.endpoint.replacen("tcp/", "quic/", 1);
        let keys = h.dir.join("keys");
        let o = cosim().arg("keys").arg(&keys).args(["--graph", "xh", "--host", &format!("a={addr}"), "--host", "b"]).output().unwrap();
        assert!(o.status.success(), "cosim keys: {}", text(&o));
        h.flags_a = format!("--tls-dir {}", keys.join("a").display());
        h.flags_b = format!("--tls-dir {}", keys.join("b").display());
        h
    }

    /// Hosts joined by plain TCP (`--insecure`).
    fn plain(name: &str, remote: &'static [&'static str]) -> Hosts {
        let dir = scratch(&format!("xh-{name}"));
        let id = std::process::id() % 100_000;
        let tag = format!("{}{id}", &name[..name.len().min(3)]);
        let (a, b, va, vb) = (format!("cxa{tag}"), format!("cxb{tag}"), format!("va{tag}"), format!("vb{tag}"));
        // One /30 inside namespaces this test makes: nothing leaves them.
        let net = 1 + (id % 250);
        let (ia, ib) = (format!("10.251.{net}.1"), format!("10.251.{net}.2"));
        let ok = |args: &[&str]| Command::new("ip").args(args).stderr(Stdio::null()).status().is_ok_and(|s| s.success());
        let made = ok(&["netns", "add", &a])
            && ok(&["netns", "add", &b])
            && ok(&["link", "add", &va, "type", "veth", "peer", "name", &vb])
            && ok(&["link", "set", &va, "netns", &a])
            && ok(&["link", "set", &vb, "netns", &b])
            && ok(&["-n", &a, "addr", "add", &format!("{ia}/30"), "dev", &va])
            && ok(&["-n", &b, "addr", "add", &format!("{ib}/30"), "dev", &vb])
            && ok(&["-n", &a, "link", "set", &va, "up"])
            && ok(&["-n", &b, "link", "set", &vb, "up"])
            && ok(&["-n", &a, "link", "set", "lo", "up"])
            && ok(&["-n", &b, "link", "set", "lo", "up"]);
        if made {
            let endpoint = format!("tcp/{ia}:7447");
            return Hosts { netns: Some((a, b, va)), endpoint, flags_a: INSECURE.into(), flags_b: INSECURE.into(), dir, remote };
        }
        let _ = ok(&["netns", "del", &a]);
        let _ = ok(&["netns", "del", &b]);
        skip(
            "network namespaces are not permitted here (needs root): both hosts on loopback with separate iceoryx2 roots, the link-down and shaped-link parts not checked",
        );
        // Two ports per test of this process (tests run in parallel; the
        // bench's ping session takes the second).
        static NEXT: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
        let port = 20_000 + (id % 2_000) * 20 + NEXT.fetch_add(2, std::sync::atomic::Ordering::Relaxed) % 20;
        let endpoint = format!("tcp/127.0.0.1:{port}");
        Hosts { netns: None, endpoint, flags_a: INSECURE.into(), flags_b: INSECURE.into(), dir, remote }
    }

    /// `script` run on host `h` ("a" or "b"): in its namespace with a
    /// private /dev/shm, with its own iceoryx2 root, `$COSIM` the binary.
    fn on(&self, h: &str, script: &str) -> Command {
        let root = self.dir.join(format!("iox2-{h}"));
        let mut c = match &self.netns {
            Some((a, b, _)) => {
                let mut c = Command::new("ip");
                c.args(["netns", "exec", if h == "a" { a } else { b }, "sh", "-c"]);
                c.arg(format!("mount -t tmpfs tmpfs /dev/shm && {script}"));
                c
            }
            None => {
                let mut c = Command::new("sh");
                c.arg("-c").arg(script);
                c
            }
        };
        c.env("COSIM_IOX2_ROOT", root).env("COSIM", cosim_bin()).current_dir(&self.dir);
        c
    }

    /// `cosim node ROLE --connect` on host B as `host`, with B's keys.
    fn node_b(&self, role: &str, host: &str, timeout: u32) -> String {
        format!("\"$COSIM\" node {role} --connect {} {} --host {host} --connect-timeout {timeout}", self.endpoint, self.flags_b)
    }

    /// Starts host B's nodes (their pids and exit codes in `dir`).
    fn start_b(&self) -> Child {
        let start: String = self
            .remote
            .iter()
            .map(|r| format!("RUST_LOG={LOG} {} 2> {1}.log & echo $! > {1}.pid; ", self.node_b(r, "B", 60), tag(r)))
            .collect();
        let wait: Vec<String> = self.remote.iter().map(|r| format!("wait $(cat {0}.pid); echo $? > {0}.rc", tag(r))).collect();
        self.on("b", &format!("{start}{}", wait.join("; "))).stdout(Stdio::null()).stderr(Stdio::piped()).spawn().unwrap()
    }

    /// What host B's nodes wrote to stderr, for a failure's message.
    fn logs(&self) -> String {
        let log =
            |r: &&str| format!("{r} on host B: {}", std::fs::read_to_string(self.dir.join(format!("{}.log", tag(r)))).unwrap_or_default());
        self.remote.iter().map(log).collect::<Vec<_>>().join("\n")
    }

    /// Starts `cosim run ARGS --place … --listen` on host A into `out`.
    fn start_a(&self, out: &Path, args: &str) -> Child {
        let place: String = self.remote.iter().map(|r| format!("--place {r}=remote ")).collect();
        let script = format!(
            "RUST_LOG={LOG} exec \"$COSIM\" run {args} {place}--listen {} {} --connect-timeout 60 --out {} --force",
            self.endpoint,
            self.flags_a,
            out.display()
        );
        self.on("a", &script).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap()
    }

    /// `cosim ARGS` run later on host A, beside the running `cosim run` `a`:
    /// in its network and mount namespaces (its /dev/shm) with its iceoryx2 root.
    fn cosim_on_a(&self, a: &Child, args: &[&str]) -> std::process::Output {
        let mut c = match &self.netns {
            Some(_) => {
                let mut c = Command::new("nsenter");
                c.args(["-t", &a.id().to_string(), "-m", "-n", "--"]).arg(cosim_bin());
                c
            }
            None => cosim(),
        };
        c.args(args).env("COSIM_IOX2_ROOT", self.dir.join("iox2-a")).output().unwrap()
    }

    /// `cosim ARGS` run later on host B, beside its nodes started by `b`
    /// ([`Hosts::start_b`]): in their network and mount namespaces with B's root.
    fn cosim_on_b(&self, b: &Child, args: &[&str]) -> std::process::Output {
        let mut c = match &self.netns {
            Some(_) => {
                let mut c = Command::new("nsenter");
                c.args(["-t", &b.id().to_string(), "-m", "-n", "--"]).arg(cosim_bin());
                c
            }
            None => cosim(),
        };
        c.args(args).env("COSIM_IOX2_ROOT", self.dir.join("iox2-b")).output().unwrap()
    }

    fn pid(&self, file: &str) -> i32 {
        let p = self.dir.join(file);
        wait_until(file, Duration::from_secs(120), || std::fs::read_to_string(&p).is_ok_and(|s| s.trim().parse::<i32>().is_ok()));
        std::fs::read_to_string(p).unwrap().trim().parse().unwrap()
    }

    /// Both hosts' run: host A's output (after it exits) and B's shell.
    fn run(&self, out: &Path, args: &str) -> (std::process::Output, Child) {
        let b = self.start_b();
        let a = self.start_a(out, args).wait_with_output().unwrap();
        (a, b)
    }
}

impl Drop for Hosts {
    fn drop(&mut self) {
        if let Some((a, b, _)) = &self.netns {
            for n in [a, b] {
                let _ = Command::new("ip").args(["netns", "del", n]).status();
            }
        }
    }
}

/// Both hosts' log filter: the link's start-up lines (`node::remote`'s
/// debug lines of the first steps), so that a start-up that stalls says
/// how far it got.
const LOG: &str = "warn,zenoh=error,node::remote=debug,node::shell=debug,graph::nodes=debug";

/// Waits up to `timeout` for `child` to exit; its exit status.
fn exits_within(child: &mut Child, timeout: Duration) -> Option<std::process::ExitStatus> {
    let start = Instant::now();
    while start.elapsed() < timeout {
        if let Ok(Some(st)) = child.try_wait() {
            return Some(st);
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let _ = child.kill();
    None
}

fn text(o: &std::process::Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

/// The trace of the two-host run of `scenario` equals its single-host one.
fn same_trace(h: &Hosts, scenario: Option<&Path>) {
    let file = scenario.map_or(String::new(), |p| p.display().to_string());
    let reference = h.dir.join("single");
    let o = cosim().arg("run").args(scenario).args(["--in-process", "--out"]).arg(&reference).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let out = h.dir.join("two");
    let (a, mut b) = h.run(&out, &file);
    assert!(a.status.success(), "host A: {}\n{}", text(&a), h.logs());
    assert!(exits_within(&mut b, Duration::from_secs(120)).is_some_and(|s| s.success()), "host B's nodes did not end: {}", h.logs());
    for r in h.remote {
        assert_eq!(std::fs::read_to_string(h.dir.join(format!("{}.rc", tag(r)))).unwrap().trim(), "0", "{r}");
    }
    assert!(trace(&out) == trace(&reference), "the two-host trace differs from the single-host one");
    let s = summary(&out);
    assert_eq!(s["status"], "ok");
    let net = &s["network"];
    let steps = s["steps"].as_u64().unwrap();
    assert_eq!(net["steps"].as_u64(), Some(steps), "one round trip per step: {net}");
    assert_eq!(net["host"], "host B");
    assert!(net.get("stalls").is_none(), "no peer held a step: {net}");
    // What secured the link is recorded, and plain TCP says so at start.
    let insecure = h.flags_a == INSECURE;
    assert_eq!(net["transport"], if insecure { "insecure" } else { "tls" }, "{net}");
    let warned = text(&a).contains("warning: --insecure: the two-host link is plain TCP, neither authenticated nor encrypted");
    assert_eq!(warned, insecure, "host A: {}", text(&a));
    // The side file: one row per step; its round trips bound the percentiles.
    let csv = std::fs::read_to_string(out.join("network.csv")).unwrap();
    let mut rt: Vec<u64> = csv.lines().skip(1).map(|l| l.split(',').nth(1).unwrap().parse().unwrap()).collect();
    assert_eq!(rt.len() as u64, steps);
    rt.sort_unstable();
    let p50 = rt[(rt.len() - 1) / 2] as f64 * 1e-3;
    assert!((net["round_trip"]["p50_us"].as_f64().unwrap() - p50).abs() <= 1e-3 * p50.max(1.0) + 1.0, "{net}");
    assert!(rt[0] > 0, "a round trip over the network takes time");
    // Host B's part (its node's work) is within each round trip.
    assert!(csv.lines().skip(1).all(|l| {
        let f: Vec<u64> = l.split(',').map(|v| v.parse().unwrap()).collect();
        f[2] < f[1]
    }));
    // The report shows the percentiles: its round-trip median is network.csv's.
    let o = cosim().arg("report").arg(&out).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    let row = html.split("<tr><td>round trip (host A's clock)</td><td>").nth(1).expect("a network table in report.html");
    let shown: f64 = row.split('<').next().unwrap().parse().unwrap();
    assert!((shown - p50).abs() <= 1e-3 * p50 + 0.05, "report p50 {shown} µs, network.csv {p50} µs");
    assert!(html.contains("Network time per step (to host B)"), "no network figure");
}

#[test]
fn the_default_scenario_split_over_two_hosts_writes_the_single_host_trace() {
    same_trace(&Hosts::new("def"), None);
}

#[test]
fn with_only_the_controller_on_host_b_over_plain_tcp_the_trace_is_the_single_host_one() {
    let h = Hosts::plain("oct", &["controller"]);
    same_trace(&h, None);
}

#[test]
fn with_only_the_observer_on_host_b_a_fault_scenario_writes_the_single_host_trace() {
    let h = Hosts::with("oob", &["observer"]);
    same_trace(&h, Some(&configs().join("003-cafntsm-ftc/s2-ctc.toml")));
}

#[test]
fn a_spec003_fault_scenario_split_over_two_hosts_writes_the_single_host_trace() {
    // Scenario 2: actuator faults on joints 1, 2 and 3 from t = 10 s and 15 s.
    same_trace(&Hosts::new("flt"), Some(&configs().join("003-cafntsm-ftc/s2-ctc.toml")));
}

/// Host A's keys may come from the scenario file instead of --tls-dir:
/// `[placement] tls`, relative to the file, beside the nodes' placement.
/// The run is secured by them (network.transport "tls") and writes the
/// single-host trace.
#[test]
fn host_a_takes_its_keys_from_the_scenarios_placement() {
    let mut h = Hosts::new("ptl");
    h.flags_a = String::new();
    let reference = h.dir.join("single");
    let o = cosim().args(["run", "--in-process", "--out"]).arg(&reference).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let base = std::fs::read_to_string(reference.join("config.toml")).unwrap();
    assert!(!base.contains("[placement]"), "{base}");
    std::fs::create_dir(h.dir.join("scenario")).unwrap();
    let scenario = h.dir.join("scenario/two.toml");
    let placement = "[placement]\nobserver = \"remote\"\ncontroller = \"remote\"\ntls = \"../keys/a\"\n";
    std::fs::write(&scenario, format!("{base}\n{placement}")).unwrap();
    let out = h.dir.join("two");
    let (a, mut b) = h.run(&out, &scenario.display().to_string());
    assert!(a.status.success(), "host A: {}\n{}", text(&a), h.logs());
    assert!(exits_within(&mut b, Duration::from_secs(120)).is_some_and(|s| s.success()), "host B's nodes did not end: {}", h.logs());
    assert!(trace(&out) == trace(&reference), "the two-host trace differs from the single-host one");
    assert_eq!(summary(&out)["network"]["transport"], "tls");
    let recorded = std::fs::read_to_string(out.join("config.toml")).unwrap();
    let keys = h.dir.join("keys/a").canonicalize().unwrap();
    assert!(recorded.contains(&format!("tls = \"{}\"", keys.display())), "config.toml records the keys' directory: {recorded}");
}

/// What the hostile peer (tests/python/hostile_peer.py) achieved when run
/// on host B as `MODE ENDPOINT [CA CERT KEY]`.
fn hostile(h: &Hosts, args: &[&str]) -> serde_json::Value {
    let (py, script) = (pyenv::python(), pyenv::script("hostile_peer.py"));
    let o = h.on("b", &format!("exec {} {} {}", py.display(), script.display(), args.join(" "))).output().unwrap();
    assert!(o.status.success(), "the hostile peer failed to run: {}", text(&o));
    serde_json::from_slice(&o.stdout).unwrap_or_else(|e| panic!("{e}: {}", text(&o)))
}

/// Waits until host A's run into `out` listens: its link opens before it
/// writes config.toml.
fn listening(out: &Path) {
    wait_until("host A to listen (its config.toml)", Duration::from_secs(120), || out.join("config.toml").is_file());
}

/// Keys of another CA for the same graph name, and of another graph, for
/// host addresses as `h`'s own: what a node of another run would hold.
fn foreign_keys(h: &Hosts) -> [PathBuf; 2] {
    let addr = h.endpoint.trim_start_matches("quic/").rsplit_once(':').unwrap().0.to_string();
    ["other-ca", "other-graph"].map(|name| {
        let dir = h.dir.join(name);
        let graph = if name == "other-ca" { "xh" } else { "xh2" };
        let o = cosim().arg("keys").arg(&dir).args(["--graph", graph, "--host", &format!("a={addr}"), "--host", "b"]).output().unwrap();
        assert!(o.status.success(), "cosim keys: {}", text(&o));
        dir.join("b")
    })
}

/// Over TLS, nobody without a certificate of the run's own CA gets a
/// session with host A, so no message of theirs can reach the run: plain
/// TCP, TLS without a certificate, a certificate of another CA made for the
/// same graph name and one of another graph. Tried with the hostile Python
/// peer and with `cosim node`, while host A waits for its nodes; then host
/// B's own nodes join and the trace is the single-host one.
#[test]
fn peers_without_a_certificate_of_the_runs_ca_are_refused_and_the_run_goes_on() {
    let h = Hosts::new("rfs");
    let [other_ca, other_graph] = foreign_keys(&h);
    let reference = h.dir.join("single");
    let o = cosim().args(["run", "--in-process", "--out"]).arg(&reference).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let out = h.dir.join("two");
    let a = h.start_a(&out, "");
    listening(&out);
    let (ep, ca) = (h.endpoint.as_str(), h.dir.join("keys/ca.pem"));
    let tcp = ep.replacen("quic/", "tcp/", 1);
    let file = |d: &Path, f: &str| d.join(f).display().to_string();
    let ca = ca.display().to_string();
    let tries: [(&str, Vec<String>); 4] = [
        ("plain TCP", vec!["tcp".into(), tcp]),
        ("TLS without a certificate", vec!["no-cert".into(), ep.into(), ca.clone()]),
        (
            "a certificate of another CA",
            vec!["cert".into(), ep.into(), ca.clone(), file(&other_ca, "cert.pem"), file(&other_ca, "key.pem")],
        ),
        (
            "a certificate of another graph",
            vec!["cert".into(), ep.into(), ca, file(&other_graph, "cert.pem"), file(&other_graph, "key.pem")],
        ),
    ];
    for (what, args) in &tries {
        let r = hostile(&h, &args.iter().map(String::as_str).collect::<Vec<_>>());
        assert_eq!(r["opened"], false, "the hostile peer with {what} got a session: {r}");
        assert!(r["offer"].is_null() && r["forged"] == false, "{what}: {r}");
    }
    for (what, keys) in [("another CA", &other_ca), ("another graph", &other_graph)] {
        let script = format!("exec \"$COSIM\" node controller --connect {ep} --tls-dir {} --host X --connect-timeout 3", keys.display());
        let o = h.on("b", &script).output().unwrap();
        let said = text(&o);
        assert!(!o.status.success(), "a node with keys of {what} joined: {said}");
        assert!(said.contains(&format!("no supervisor at {ep} within 3s")) && said.contains("is not of graph"), "{what}: {said}");
    }
    let mut b = h.start_b();
    let a = a.wait_with_output().unwrap();
    assert!(a.status.success(), "host A: {}\n{}", text(&a), h.logs());
    assert!(exits_within(&mut b, Duration::from_secs(120)).is_some_and(|s| s.success()), "host B's nodes did not end: {}", h.logs());
    assert!(trace(&out) == trace(&reference), "the two-host trace differs from the single-host one");
    let s = summary(&out);
    assert_eq!((s["status"].as_str(), s["network"]["host"].as_str()), (Some("ok"), Some("host B")), "{s}");
    assert!(!text(&a).contains("forged"), "{}", text(&a));
}

/// A peer with host B's own certificate that subscribes to the step input
/// and never reads holds host A's blocking put for at most the link lease
/// (1 s; Zenoh's default is 5 s), then loses its session: the run goes on to
/// the single-host trace, its longest round trip shows the bound, and the
/// held step and the peer (its certificate's name and address) are named in
/// summary.json and on stderr.
#[test]
fn a_subscriber_that_never_reads_holds_the_loop_for_at_most_the_lease() {
    let h = Hosts::new("stl");
    let reference = h.dir.join("single");
    let o = cosim().args(["run", "--in-process", "--out"]).arg(&reference).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let out = h.dir.join("two");
    let a = h.start_a(&out, "");
    listening(&out);
    let keys = h.dir.join("keys");
    let file = |f: &str| keys.join(f).display().to_string();
    let (py, script) = (pyenv::python(), pyenv::script("hostile_peer.py"));
    let args = ["stall".to_string(), h.endpoint.clone(), file("ca.pem"), file("b/cert.pem"), file("b/key.pem")].join(" ");
    let mut stall = h
        .on("b", &format!("exec {} {} {args}", py.display(), script.display()))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut line = String::new();
    std::io::BufRead::read_line(&mut std::io::BufReader::new(stall.stdout.as_mut().unwrap()), &mut line).unwrap();
    assert!(line.contains("\"subscribed\""), "the stalling peer did not subscribe: {line}");
    let mut b = h.start_b();
    let a = a.wait_with_output().unwrap();
    drop(stall.stdin.take());
    assert!(a.status.success(), "host A: {}\n{}", text(&a), h.logs());
    assert!(exits_within(&mut b, Duration::from_secs(120)).is_some_and(|s| s.success()), "host B's nodes did not end: {}", h.logs());
    assert!(exits_within(&mut stall, Duration::from_secs(120)).is_some(), "the stalling peer did not end");
    assert!(trace(&out) == trace(&reference), "the two-host trace differs from the single-host one");
    let csv = std::fs::read_to_string(out.join("network.csv")).unwrap();
    let longest: u64 = csv.lines().skip(1).map(|l| l.split(',').nth(1).unwrap().parse::<u64>().unwrap()).max().unwrap();
    assert!(longest < 3_000_000_000, "a step's round trip of {} ms: the stall was not cut at the 1 s lease", longest / 1_000_000);
    // The held step and the peer are named: in summary.json and on stderr.
    let s = summary(&out);
    let stalls = s["network"]["stalls"].as_array().unwrap_or_else(|| panic!("no network.stalls: {}", s["network"]));
    assert_eq!(stalls.len(), 1, "{stalls:?}");
    let (step, held) = (stalls[0]["step"].as_u64().unwrap(), stalls[0]["held_ms"].as_f64().unwrap());
    assert!((500.0..3000.0).contains(&held), "held {held} ms");
    let row = csv.lines().find(|l| l.starts_with(&format!("{step},"))).unwrap();
    let rt: f64 = row.split(',').nth(1).unwrap().parse::<f64>().unwrap() * 1e-6;
    assert!(rt >= held, "step {step}'s round trip {rt} ms is shorter than the {held} ms its input was held");
    let peers: Vec<&str> = stalls[0]["peers"].as_array().unwrap().iter().map(|p| p.as_str().unwrap()).collect();
    assert!(peers.len() == 1 && peers[0].starts_with("\"cosim xh b\" at quic/"), "{peers:?}");
    if h.netns.is_some() {
        let addr_a = h.endpoint.trim_start_matches("quic/").rsplit_once(':').unwrap().0.to_string();
        let addr_b = addr_a.rsplit_once('.').map(|(net, _)| format!("quic/{net}.2:")).unwrap();
        assert!(peers[0].contains(&addr_b), "{peers:?} is not at host B's address {addr_b}");
    }
    let said = text(&a);
    assert!(said.contains(&format!("step {step}: its input to host B was held")) && said.contains(peers[0]), "host A: {said}");
}

/// The hostile peer is not harmless by construction: with host B's own
/// certificate, or over `--insecure` TCP, it opens a session, reads the
/// offer and its forged status reaches host A, which stops the start-up.
#[test]
fn the_hostile_peer_gets_in_with_the_graphs_own_certificate_or_over_plain_tcp() {
    for h in [Hosts::with("hcb", &["controller"]), Hosts::plain("hct", &["controller"])] {
        let out = h.dir.join("run");
        let a = h.start_a(&out, "--name xh-hostile");
        listening(&out);
        let ep = h.endpoint.as_str();
        let keys = h.dir.join("keys");
        let file = |f: &str| keys.join(f).display().to_string();
        let args = if h.flags_a == INSECURE {
            vec!["tcp".to_string(), ep.into()]
        } else {
            vec!["cert".into(), ep.into(), file("ca.pem"), file("b/cert.pem"), file("b/key.pem")]
        };
        let r = hostile(&h, &args.iter().map(String::as_str).collect::<Vec<_>>());
        assert_eq!((r["opened"].as_bool(), r["forged"].as_bool()), (Some(true), Some(true)), "{r}");
        assert!(r["offer"].as_str().is_some_and(|o| o.starts_with("xh-hostile\n")), "{r}");
        let a = a.wait_with_output().unwrap();
        let said = text(&a);
        assert!(!a.status.success() && said.contains("refused a status message"), "host A: {said}");
        assert!(!said.contains('\x1b'), "the forged escapes reached the terminal: {said:?}");
    }
}

/// Host B's node ends within its connect timeout when no supervisor runs
/// it: when nothing answers at all (QUIC hears no "refused", and Zenoh's
/// own open timeout is 10 s: the node's 1 s must bound the wait), and when
/// a supervisor offers a run but never configures it (a Zenoh peer in
/// Python that answers the offer and nothing else).
#[test]
fn a_remote_node_ends_within_its_connect_timeout_when_no_supervisor_runs_it() {
    let h = Hosts::new("nos");
    let t = Instant::now();
    let o = h.on("b", &format!("exec {}", h.node_b("controller", "B", 1))).output().unwrap();
    let said = text(&o);
    assert!(!o.status.success() && said.contains(&format!("no supervisor at {} within 1s", h.endpoint)), "{said}");
    assert!(t.elapsed() < Duration::from_secs(9), "ended after {:?}: Zenoh's 10 s open timeout, not the node's 1 s", t.elapsed());

    let h = Hosts::plain("sil", &["controller"]);
    let (py, script) = (pyenv::python(), pyenv::script("silent_supervisor.py"));
    let mut a = h
        .on("a", &format!("exec {} {} {} xh-silent controller", py.display(), script.display(), h.endpoint))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut line = String::new();
    std::io::BufRead::read_line(&mut std::io::BufReader::new(a.stdout.as_mut().unwrap()), &mut line).unwrap();
    assert_eq!(line.trim(), "ready", "the silent supervisor did not start");
    let mut b =
        h.on("b", &format!("exec {}", h.node_b("controller", "B", 3))).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
    assert!(exits_within(&mut b, Duration::from_secs(120)).is_some(), "the node still waits for its configuration");
    let o = b.wait_with_output().unwrap();
    let said = text(&o);
    assert!(
        !o.status.success() && said.contains("no configuration from the supervisor within 3s (--connect-timeout) of joining"),
        "{said}"
    );
    drop(a.stdin.take());
    assert!(exits_within(&mut a, Duration::from_secs(120)).is_some(), "the silent supervisor did not end");
}

/// A long two-host run named `name` that has begun stepping: host A, host
/// B, the run directory.
fn long_run(h: &Hosts, name: &str) -> (Child, Child, PathBuf) {
    let out = h.dir.join("run");
    let b = h.start_b();
    let scenario = configs().join("examples/puma560-ctc.toml");
    let mut a = h.start_a(&out, &format!("{} --set run.duration=600 --name {name}", scenario.display()));
    let mut ended = None;
    wait_until("the two-host graph to step", Duration::from_secs(120), || {
        ended = a.try_wait().unwrap();
        ended.is_some() || out.join("trace.csv").metadata().is_ok_and(|m| m.len() > 200_000)
    });
    if let Some(st) = ended {
        let o = a.wait_with_output().unwrap();
        let reason = std::fs::read_to_string(out.join("summary.json")).unwrap_or_default();
        panic!("host A's run ended ({st}) before it had stepped: {}\nsummary: {reason}\n{}", text(&o), h.logs());
    }
    (a, b, out)
}

fn aborted(a: Child, out: &Path) -> String {
    let o = a.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let s = summary(out);
    assert_eq!(s["status"], "aborted");
    let reason = s["reason"].as_str().unwrap().to_string();
    // Every completed step is in the trace: one row per step up to the abort.
    let rows = trace(out).split(|b| *b == b'\n').filter(|l| !l.is_empty()).count() as u64 - 1;
    assert_eq!(rows, s["steps"].as_u64().unwrap(), "{reason}");
    reason
}

#[test]
fn a_killed_remote_controller_ends_the_run_naming_node_host_and_step() {
    let h = Hosts::new("kil");
    let (a, mut b, out) = long_run(&h, &format!("xhkil-{}", std::process::id()));
    let ctl = h.pid("ctl.pid");
    let t = Instant::now();
    // SAFETY: kill has no memory preconditions; the pid is host B's controller.
    assert_eq!(unsafe { libc::kill(ctl, libc::SIGKILL) }, 0);
    let reason = aborted(a, &out);
    assert!(t.elapsed() < Duration::from_secs(5), "detected after {:?} (the step deadline is 5 s)", t.elapsed());
    assert!(reason.contains("controller") && reason.contains("host B") && reason.contains("at step"), "{reason}");
    // The observer on host B ends by itself.
    assert!(exits_within(&mut b, Duration::from_secs(120)).is_some(), "host B's observer did not exit");
}

/// The resident memory of process `pid` (kB).
fn rss_kb(pid: u32) -> u64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap();
    let line = status.lines().find(|l| l.starts_with("VmRSS:")).expect("VmRSS");
    line.split_whitespace().nth(1).unwrap().parse().unwrap()
}

/// network.csv is written as the run goes, in constant memory: its rows are
/// on disk while the run steps, the supervisor does not grow with the steps
/// (it kept 24 bytes a step until the end), and a SIGKILLed supervisor
/// leaves every row written so far.
#[test]
fn network_csv_is_streamed_in_constant_memory_and_outlives_a_killed_supervisor() {
    let h = Hosts::new("net");
    let (mut a, mut b, out) = long_run(&h, &format!("xhnet-{}", std::process::id()));
    let csv = out.join("network.csv");
    let rows = || std::fs::read(&csv).map_or(0, |t| t.iter().filter(|&&c| c == b'\n').count() as u64);
    wait_until("10,000 rows of network.csv on disk", Duration::from_secs(300), || rows() > 10_000);
    // Two windows of 20,000 steps: memory kept per step (the old 24 bytes)
    // grows in both; a one-off allocation (a buffer, a page) only in one.
    let mut at = vec![(rows(), rss_kb(a.id()))];
    for _ in 0..2 {
        let from = at.last().unwrap().0;
        wait_until("20,000 more rows", Duration::from_secs(600), || rows() > from + 20_000);
        at.push((rows(), rss_kb(a.id())));
    }
    let per_step: Vec<f64> = at.windows(2).map(|w| (w[1].1 as f64 - w[0].1 as f64) * 1024.0 / (w[1].0 - w[0].0) as f64).collect();
    eprintln!("supervisor (rows, RSS kB): {at:?}: {per_step:.2?} bytes a step");
    let least = per_step.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(least < 6.0, "the supervisor grew {per_step:.2?} bytes a step in two windows: {at:?}");
    let rows1 = at[2].0;
    // SAFETY: kill has no memory preconditions; `a` is host A's `cosim run`.
    assert_eq!(unsafe { libc::kill(a.id() as i32, libc::SIGKILL) }, 0);
    let _ = a.wait();
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("k,round_trip_ns,remote_ns"));
    // Every complete row, in step order from 0 (the last may be cut short).
    let complete: Vec<&str> = lines.filter(|l| l.split(',').count() == 3).collect();
    assert!(complete.len() as u64 >= rows1 - 2, "{} rows after the kill, {rows1} before", complete.len());
    for (k, row) in complete.iter().take(complete.len() - 1).enumerate() {
        let f: Vec<u64> = row.split(',').map(|x| x.parse().unwrap()).collect();
        assert_eq!(f[0], k as u64, "{row}");
        assert!(f[2] <= f[1], "host B's part exceeds the round trip: {row}");
    }
    // Host B's nodes see the supervisor gone and leave.
    assert!(exits_within(&mut b, Duration::from_secs(120)).is_some(), "host B's nodes did not exit");
}

/// A second observer for a running two-host graph (a second set of nodes,
/// or one that joins late) is refused at once, before it says anything to
/// the run, and the run goes on; before, it joined and waited for ever.
#[test]
fn a_second_remote_node_for_a_role_is_refused_and_the_run_goes_on() {
    let h = Hosts::new("two");
    let (a, mut b, out) = long_run(&h, &format!("xhtwo-{}", std::process::id()));
    let script = format!("exec {}", h.node_b("observer", "C", 60));
    let mut late = h.on("b", &script).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
    assert!(exits_within(&mut late, Duration::from_secs(120)).is_some(), "the second observer is still waiting");
    let o = late.wait_with_output().unwrap();
    assert!(!o.status.success() && text(&o).contains("has its observer node already: a graph has one node per role"), "{}", text(&o));
    // The run steps on with its own nodes and ends on SIGINT as usual.
    let len = std::fs::metadata(out.join("trace.csv")).unwrap().len();
    wait_until("the run to step on", Duration::from_secs(120), || std::fs::metadata(out.join("trace.csv")).is_ok_and(|m| m.len() > len));
    // SAFETY: kill has no memory preconditions; `a` is host A's `cosim run`.
    unsafe { libc::kill(a.id() as i32, libc::SIGINT) };
    let o = a.wait_with_output().unwrap();
    let s = summary(&out);
    assert!(s["status"] == "aborted" && s["reason"].as_str().is_some_and(|r| r.contains("interrupted")), "{s}: {}", text(&o));
    assert!(exits_within(&mut b, Duration::from_secs(120)).is_some(), "host B's nodes did not exit");
}

/// A long run with only `role` on host B: `cosim ps` there says where each
/// node runs, the other node cannot join from host B, and killing `role`
/// ends the run naming it, host B and the step.
fn alone_on_host_b(role: &'static str, remote: &'static [&'static str]) {
    let h = Hosts::with(&format!("al{}", tag(role)), remote);
    let run_id = format!("xhal{}-{}", tag(role), std::process::id());
    let (a, mut b, out) = long_run(&h, &run_id);
    let here = hostname();
    let on_b = ps_row(&h.cosim_on_b(&b, &["ps", "--json"]), &run_id);
    let hosts = ["supervisor", "plant", "observer", "controller"]
        .map(|r| serde_json::json!({"role": r, "host": if r == role { "B" } else { here.as_str() }, "here": r == role}));
    assert_eq!(on_b["hosts"].as_array().unwrap(), &hosts.to_vec(), "{on_b}");
    let other = if role == "observer" { "controller" } else { "observer" };
    let mut args = vec!["node", other, "--connect", &h.endpoint, "--host", "B", "--connect-timeout", "20"];
    args.extend(h.flags_b.split(' '));
    let o = h.cosim_on_b(&b, &args);
    let said = text(&o);
    assert!(!o.status.success() && said.contains(&format!("runs its {other} on host")) && said.contains("[placement]"), "{said}");
    let pid = h.pid(&format!("{}.pid", tag(role)));
    let t = Instant::now();
    // SAFETY: kill has no memory preconditions; the pid is host B's node.
    assert_eq!(unsafe { libc::kill(pid, libc::SIGKILL) }, 0);
    let reason = aborted(a, &out);
    assert!(t.elapsed() < Duration::from_secs(5), "detected after {:?} (the step deadline is 5 s)", t.elapsed());
    assert!(reason.contains(role) && reason.contains("host B") && reason.contains("at step"), "{reason}");
    assert!(exits_within(&mut b, Duration::from_secs(120)).is_some(), "host B's shell did not end");
}

#[test]
fn a_killed_controller_alone_on_host_b_ends_the_run_naming_it() {
    alone_on_host_b("controller", &["controller"]);
}

#[test]
fn a_killed_observer_alone_on_host_b_ends_the_run_naming_it() {
    alone_on_host_b("observer", &["observer"]);
}

#[test]
fn a_cut_link_ends_the_run_and_the_remote_nodes_exit_by_themselves() {
    let h = Hosts::new("cut");
    let (a, mut b, out) = long_run(&h, &format!("xhcut-{}", std::process::id()));
    let t = Instant::now();
    match &h.netns {
        Some((ns_a, _, va)) => {
            let st = Command::new("ip").args(["-n", ns_a, "link", "set", va, "down"]).status().unwrap();
            assert!(st.success());
        }
        None => {
            for pid in [h.pid("obs.pid"), h.pid("ctl.pid")] {
                // SAFETY: kill has no memory preconditions; host B's nodes.
                unsafe { libc::kill(pid, libc::SIGSTOP) };
            }
        }
    }
    let reason = aborted(a, &out);
    assert!(t.elapsed() < Duration::from_secs(5), "detected after {:?} (the step deadline is 5 s)", t.elapsed());
    assert!(reason.contains("host B") && reason.contains("at step") && reason.contains("link down"), "{reason}");
    if h.netns.is_some() {
        // Host B's nodes see the supervisor's lease expire and leave.
        assert!(exits_within(&mut b, Duration::from_secs(120)).is_some(), "host B's nodes did not exit");
        for rc in ["obs.rc", "ctl.rc"] {
            assert!(std::fs::read_to_string(h.dir.join(rc)).is_ok(), "{rc}: host B's node did not exit");
        }
    } else {
        for pid in [h.pid("obs.pid"), h.pid("ctl.pid")] {
            // SAFETY: as above.
            unsafe { libc::kill(pid, libc::SIGCONT) };
        }
        assert!(exits_within(&mut b, Duration::from_secs(120)).is_some(), "host B's nodes did not exit");
    }
}

fn step_of(ack: &str) -> u64 {
    let i = ack.find("step ").expect("a step in the acknowledgement") + 5;
    ack[i..].split(|c: char| !c.is_ascii_digit()).next().unwrap().parse().unwrap()
}

#[test]
fn a_live_fault_from_host_a_takes_effect_at_the_acknowledged_step() {
    let h = Hosts::new("liv");
    let run_id = format!("xhliv-{}", std::process::id());
    let (a, mut b, out) = long_run(&h, &run_id);
    let fault = |args: &[&str]| {
        let o = h.cosim_on_a(&a, &[&["fault", &run_id][..], args].concat());
        assert!(o.status.success(), "cosim fault {args:?} on host A: {}", text(&o));
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let paused = step_of(&fault(&["--pause"]));
    let ack = fault(&["--joint", "2", "--loss", "0.4"]);
    assert_eq!(step_of(&ack), paused, "the fault must take effect at the paused step: {ack}");
    fault(&["--resume"]);
    // Let it run on past the fault, then stop it from host A.
    let rows = |out: &Path| trace(out).iter().filter(|b| **b == b'\n').count() as u64;
    wait_until("steps after the resume", Duration::from_secs(120), || rows(&out) > paused + 500);
    // SAFETY: kill has no memory preconditions; host A's `cosim run`.
    unsafe { libc::kill(a.id() as i32, libc::SIGINT) };
    let o = a.wait_with_output().unwrap();
    let s = summary(&out);
    assert_eq!(s["faults"].as_array().map(Vec::len), Some(1), "{}", text(&o));
    assert_eq!(s["faults"][0]["source"], "live");
    // Joint 2's applied torque is 0.6 × commanded from the paused step on, and only then.
    let after = assert_joint2_loss_from(&out, paused);
    assert!(after > 500, "the run went on after the fault ({after} steps)");
    // Host B's nodes leave by themselves once host A's supervisor is gone.
    assert!(exits_within(&mut b, Duration::from_secs(120)).is_some(), "host B's nodes did not exit");
}

#[test]
fn host_a_says_what_it_waits_for_and_gives_up_after_the_connect_timeout() {
    let h = Hosts::new("wai");
    let out = h.dir.join("run");
    let script = format!(
        "exec \"$COSIM\" run --place observer=remote --place controller=remote --listen {} {} --connect-timeout 1 --out {}",
        h.endpoint,
        h.flags_a,
        out.display()
    );
    let t = Instant::now();
    let o = h.on("a", &script).output().unwrap();
    let said = text(&o);
    assert!(t.elapsed() < Duration::from_secs(10), "gave up after {:?}", t.elapsed());
    assert!(!o.status.success(), "{said}");
    assert!(said.contains(&format!("waiting up to 1 s at {} for the observer and controller", h.endpoint)), "{said}");
    assert!(said.contains("observer (remote, expected at") && said.contains("not connected within"), "{said}");
}

/// This machine's host name, as host A's supervisor names itself (the
/// namespaces share it).
fn hostname() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname").unwrap().trim().to_string()
}

/// `cosim ps --json`'s row of run `id`.
fn ps_row(o: &std::process::Output, id: &str) -> serde_json::Value {
    assert!(o.status.success(), "{}", text(o));
    let rows: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    rows.as_array().unwrap().iter().find(|r| r["run"] == id).cloned().unwrap_or_else(|| panic!("{id} not listed: {rows}"))
}

#[test]
fn cosim_ps_on_host_b_shows_the_graph_and_where_each_node_runs() {
    let h = Hosts::new("psb");
    let run_id = format!("xhps-{}", std::process::id());
    let (a, mut b, out) = long_run(&h, &run_id);
    let (here, there) = (hostname(), "B");
    let expected = |local: [&str; 2]| {
        [("supervisor", here.as_str()), ("plant", here.as_str()), ("observer", there), ("controller", there)]
            .map(|(role, host)| serde_json::json!({"role": role, "host": host, "here": local.contains(&role)}))
            .to_vec()
    };
    let on_a = ps_row(&h.cosim_on_a(&a, &["ps", "--json"]), &run_id);
    let on_b = ps_row(&h.cosim_on_b(&b, &["ps", "--json"]), &run_id);
    // Host B's own registry holds its two nodes; the file of hosts says where the rest run.
    let roles = |r: &serde_json::Value| {
        let mut v: Vec<(String, String)> = r["nodes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|n| (n["role"].as_str().unwrap().to_string(), n["host"].as_str().unwrap_or("?").to_string()))
            .collect();
        v.sort();
        v
    };
    assert_eq!(roles(&on_b), [("controller".to_string(), "B".to_string()), ("observer".into(), "B".into())], "{on_b}");
    assert_eq!(roles(&on_a), [("plant".to_string(), here.clone()), ("supervisor".into(), here.clone())], "{on_a}");
    assert_eq!(on_b["hosts"].as_array().unwrap(), &expected(["observer", "controller"]), "{on_b}");
    assert_eq!(on_a["hosts"].as_array().unwrap(), &expected(["supervisor", "plant"]), "{on_a}");
    // Host B shows the supervisor's progress: the same scenario and run
    // length, a step no earlier than host A showed before and within the run.
    assert_eq!(on_b["scenario"], on_a["scenario"]);
    assert!(on_b["scenario"].as_str().is_some_and(|s| !s.is_empty()), "{on_b}");
    assert_eq!(on_b["steps"], on_a["steps"]);
    let step = on_b["step"].as_u64().unwrap_or_else(|| panic!("no progress on host B: {on_b}"));
    assert!(step >= on_a["step"].as_u64().unwrap(), "host B at step {step}, host A showed {}", on_a["step"]);
    let table = h.cosim_on_b(&b, &["ps"]);
    assert!(
        text(&table).contains(&format!("supervisor on {here}, plant on {here}, observer on B (here), controller on B (here)")),
        "{}",
        text(&table)
    );
    // SAFETY: kill has no memory preconditions; host A's `cosim run`.
    unsafe { libc::kill(a.id() as i32, libc::SIGINT) };
    a.wait_with_output().unwrap();
    assert!(step <= summary(&out)["steps"].as_u64().unwrap(), "host B showed step {step}, beyond the run");
    assert!(exits_within(&mut b, Duration::from_secs(120)).is_some(), "host B's nodes did not exit");
}

#[test]
fn realtime_deadline_misses_caused_by_the_network_are_counted_apart() {
    let h = Hosts::new("rtn");
    let Some((ns_a, _, va)) = &h.netns else {
        skip("no network namespaces (needs root), so no shaped link: the network-miss count is not checked");
        return;
    };
    // Host A → B shaped to 2 Mbit/s (tc tbf; this kernel has no netem):
    // a Measurement waits for its tokens, so that most steps' network part
    // alone exceeds the 1 ms period, and some do not.
    let tbf = ["qdisc", "add", "dev", va, "root", "tbf", "rate", "2mbit", "burst", "1600", "latency", "100ms"];
    let st = Command::new("ip").args(["netns", "exec", ns_a, "tc"]).args(tbf).status();
    if !st.is_ok_and(|s| s.success()) {
        skip("tc cannot shape the veth here: the network-miss count is not checked");
        return;
    }
    let out = h.dir.join("rt");
    let (a, mut b) = h.run(&out, "--realtime --set run.duration=3");
    assert!(a.status.success(), "host A: {}", text(&a));
    assert!(exits_within(&mut b, Duration::from_secs(120)).is_some(), "host B's nodes did not end");
    let s = summary(&out);
    let rt = &s["realtime"];
    let period_ns = (rt["period_s"].as_f64().unwrap() * 1e9).round() as u64;
    // Recount from network.csv: a step whose network part exceeds the
    // period cannot meet its deadline, so each such row is a network miss.
    let csv = std::fs::read_to_string(out.join("network.csv")).unwrap();
    let over = csv
        .lines()
        .skip(1)
        .filter(|l| {
            let f: Vec<u64> = l.split(',').map(|v| v.parse().unwrap()).collect();
            f[1].saturating_sub(f[2]) > period_ns
        })
        .count() as u64;
    let (all, net, other) =
        (rt["deadline_misses"].as_u64().unwrap(), rt["misses_network"].as_u64().unwrap(), rt["misses_other"].as_u64().unwrap());
    assert!(over > 10, "the delay pushed only {over} steps' network part over the period: {rt}");
    assert_eq!(net, over, "{rt}");
    assert_eq!(net + other, all, "{rt}");
}

#[test]
fn cosim_bench_two_host_rows_set_the_split_step_against_plain_zenoh_round_trips() {
    let h = Hosts::new("bch");
    let ep = &h.endpoint;
    let (fa, fb) = (&h.flags_a, &h.flags_b);
    let mut b = h
        .on("b", &format!("exec \"$COSIM\" bench --peer {ep} {fb} --host B"))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let o = h.on("a", &format!("exec \"$COSIM\" bench --steps 300 --reps 2 --json --two-host {ep} {fa} --remote-peer")).output().unwrap();
    assert!(o.status.success(), "host A's bench: {}", text(&o));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(r["two_host"].as_array().map(Vec::len), Some(1), "{}", r["two_host"]);
    let t = &r["two_host"][0];
    let row = |prefix: &str| {
        r["rows"]
            .as_array()
            .unwrap()
            .iter()
            .find(|row| row["name"].as_str().unwrap().starts_with(prefix))
            .cloned()
            .unwrap_or_else(|| panic!("no row {prefix}"))
    };
    let (split, ping, free) = (
        row("(f) two hosts, tls: lockstep block, A on one core"),
        row("(f) two hosts, tls: plain Zenoh"),
        row("(f) two hosts, tls: lockstep block, A free"),
    );
    let (split_us, rt_us) = (split["median_us"].as_f64().unwrap(), ping["median_us"].as_f64().unwrap());
    assert!(split_us > 0.0 && rt_us > 0.0, "{t}");
    assert_eq!(t["split_us"].as_f64(), Some(split_us));
    assert_eq!(t["round_trip_us"].as_f64(), Some(rt_us));
    assert!((t["ratio_split_to_two_round_trips"].as_f64().unwrap() - split_us / (2.0 * rt_us)).abs() < 1e-9, "{t}");
    let free_us = free["median_us"].as_f64().unwrap();
    assert_eq!(t["split_free_us"].as_f64(), Some(free_us));
    assert!((t["ratio_free_to_two_round_trips"].as_f64().unwrap() - free_us / (2.0 * rt_us)).abs() < 1e-9, "{t}");
    // The ping carries a step's two crossings: a Measurement out, an Estimate
    // and a Command back, each behind the 12-byte frame header (docs/ARCHITECTURE.md).
    let sizes = (12 + size_of::<bus::Measurement>(), 12 + size_of::<bus::Estimate>() + size_of::<bus::Command>());
    assert_eq!((t["ping_bytes"][0].as_u64(), t["ping_bytes"][1].as_u64()), (Some(sizes.0 as u64), Some(sizes.1 as u64)));
    assert_eq!(t["traces_equal"], true, "the split bench run's trace differs from the in-process one");
    assert_eq!(t["endpoint"].as_str(), Some(ep.as_str()));
    assert_eq!(t["transport"], "tls");
    // Host B's side leaves by itself once the bench has ended.
    assert!(exits_within(&mut b, Duration::from_secs(120)).is_some_and(|s| s.success()), "the bench peer did not end");
    assert!(r["tls_to_insecure"].is_null(), "one transport, no ratio");
}

/// `cosim bench --two-host --insecure`, host B's side started beside it
/// (on host A's loopback, keys made for the bench): the TLS rows and plain
/// TCP rows of one run, and their ratio.
#[test]
fn cosim_bench_two_host_sets_tls_beside_plain_tcp() {
    let h = Hosts::plain("btt", BOTH);
    let o = h.on("a", "exec \"$COSIM\" bench --steps 200 --reps 1 --json --two-host quic/127.0.0.1:7447 --insecure").output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let t = r["two_host"].as_array().unwrap();
    let over: Vec<&str> = t.iter().map(|t| t["transport"].as_str().unwrap()).collect();
    assert_eq!(over, ["tls", "insecure"], "{t:?}");
    assert_eq!((t[0]["endpoint"].as_str(), t[1]["endpoint"].as_str()), (Some("quic/127.0.0.1:7447"), Some("tcp/127.0.0.1:7449")));
    assert!(t.iter().all(|t| t["traces_equal"] == true), "{t:?}");
    let x = &r["tls_to_insecure"];
    let ratio = |k: &str| t[0][k].as_f64().unwrap() / t[1][k].as_f64().unwrap();
    assert!((x["split"].as_f64().unwrap() - ratio("split_us")).abs() < 1e-9, "{x}");
    assert!((x["round_trip"].as_f64().unwrap() - ratio("round_trip_us")).abs() < 1e-9, "{x}");
}

/// Host B started on host A's machine in the same iceoryx2 root (no
/// `COSIM_IOX2_ROOT` of its own): its node refuses to join, saying what to
/// do instead of iceoryx2's `ExceedsMaxSupportedPublishers`, and host A's
/// run does not start, with the same words.
#[test]
fn a_second_host_in_the_same_iceoryx2_root_is_refused_saying_what_to_do() {
    let dir = scratch("xh-same-root");
    let root = dir.join("iox2");
    let ep = format!("tcp/127.0.0.1:{}", 24_000 + std::process::id() % 4_000);
    let id = format!("xh-same-{}", std::process::id());
    let a = cosim()
        .env("COSIM_IOX2_ROOT", &root)
        .args([
            "run",
            "--place",
            "observer=remote",
            "--place",
            "controller=remote",
            "--listen",
            &ep,
            "--insecure",
            "--connect-timeout",
            "60",
        ])
        .args(["--force", "--name", &id, "--out"])
        .arg(dir.join("run"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Host B's node retries until host A listens.
    let b = cosim()
        .env("COSIM_IOX2_ROOT", &root)
        .args(["node", "observer", "--connect", &ep, "--insecure", "--host", "B", "--connect-timeout", "60"])
        .output()
        .unwrap();
    let a = a.wait_with_output().unwrap();
    let (said_a, said_b) = (text(&a), text(&b));
    let what = format!("run {id} already has its graph in this iceoryx2 root ({}", root.display());
    let todo = "start this host's nodes with COSIM_IOX2_ROOT set to another absolute directory";
    assert!(!b.status.success(), "host B's node joined: {said_b}");
    assert!(said_b.contains(&what) && said_b.contains(todo), "{said_b}");
    assert!(!said_b.contains("ExceedsMaxSupportedPublishers"), "{said_b}");
    assert!(!a.status.success(), "host A's run started: {said_a}");
    assert!(said_a.contains("observer node failed") && said_a.contains(&what) && said_a.contains(todo), "{said_a}");
}
