//! `cosim bench`: the lockstep step of the four-process graph next to the
//! in-process step of the same scenario and two rings with the same 4
//! processes and 5 hand-offs per cycle (plant→sup→observer→controller→
//! sup→plant): an OS floor over pipes, and plain iceoryx2 publish-subscribe
//! with its default (Unix-socket), semaphore and futex events. Each ring
//! runs on one core under both scheduling policies ([`graph::sched`]) and
//! free. Repetitions are interleaved; medians and min–max come from one run,
//! so the ratios are comparable on a noisy machine.

use std::io::BufWriter;
use std::time::Instant;

use serde::Serialize;

use graph::ring::RingEvent;
use graph::transport::Wake;

use graph::affinity::{self, CpuSet};
use graph::distributed::{Options, Placement, run_distributed};
use graph::sched::{Policy, Scoped};
use supervisor::scenario::Loaded;

/// One measured configuration.
#[derive(Clone, Debug, Serialize)]
pub struct Row {
    /// What was measured.
    pub name: String,
    /// Median µs per step (per ring cycle).
    pub median_us: f64,
    /// Fastest repetition.
    pub min_us: f64,
    /// Slowest repetition.
    pub max_us: f64,
    /// Median µs per hand-off (5 per step), 0 for the in-process engine.
    pub per_handoff_us: f64,
}

/// The report.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// Scenario measured.
    pub scenario: String,
    /// Steps per repetition.
    pub steps: u64,
    /// Repetitions.
    pub reps: usize,
    /// Online CPUs.
    pub cpus: usize,
    /// Rows.
    pub rows: Vec<Row>,
    /// (b) lockstep, block, one core, batch / the faster (c) pipe ring on one core.
    pub ratio_lockstep_to_pipes: f64,
    /// (b) / the faster (d) iceoryx2 ring with its default event on one core.
    pub ratio_lockstep_to_iceoryx2: f64,
    /// (b) / the faster (d) iceoryx2 ring with the graph's futex event on one core.
    pub ratio_lockstep_to_futex_ring: f64,
    /// (b) / the faster (d) blackboard ring with the futex event (the graph's
    /// own transport, without its computation) on one core.
    pub ratio_lockstep_to_board_ring: f64,
    /// The distributed and in-process traces were byte-identical.
    pub traces_equal: bool,
    /// (e) the Python PD node's row / the Rust PD node's row, when both ran.
    pub ratio_python_to_rust_node: Option<f64>,
    /// (g) the drive FMU's calls, with `[drive.fmu]`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub drive_fmu: Option<DriveFmuReport>,
    /// Rows left out, with why (a node program not built or installed).
    pub skipped: Vec<String>,
    /// (f) the two-host rows (`cosim bench --two-host`), one set per
    /// transport: mutual TLS over QUIC, and plain TCP with `--insecure`.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub two_host: Vec<TwoHostReport>,
    /// TLS against plain TCP, when the bench measured both.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tls_to_insecure: Option<TransportRatio>,
}

/// (f) over TLS / (f) over plain TCP, in one run.
#[derive(Clone, Debug, Serialize)]
pub struct TransportRatio {
    /// Split step (host A on one core), TLS / TCP.
    pub split: f64,
    /// Plain Zenoh round trip, TLS / TCP.
    pub round_trip: f64,
}

/// (g): a drive FMU's calls per control step, by cosim and by FMPy.
#[derive(Clone, Debug, Serialize)]
pub struct DriveFmuReport {
    /// Median µs of the FMU's calls for one control step, made by cosim.
    pub cosim_calls_us: f64,
    /// Median µs of the same calls made by FMPy's master loop, if FMPy ran.
    pub fmpy_loop_us: Option<f64>,
    /// Median µs of (a), cosim's whole in-process step with the FMU drive.
    pub in_process_step_us: f64,
    /// FMPy's loop over the FMU alone / cosim's whole step: cosim's steps/s
    /// over FMPy's (the goal is ≥ 20).
    pub ratio_fmpy_loop_to_in_process_step: Option<f64>,
}

/// Where `cosim bench --two-host` runs host B's side.
#[derive(Clone, Debug)]
pub struct TwoHost {
    /// The link host A's graph listens on (the ping session uses its
    /// port + 1, secured the same way).
    pub link: graph::remote::Link,
    /// Start host B's side here (`cosim bench --peer`, own iceoryx2 root);
    /// false: it was started by hand on the other host.
    pub spawn_peer: bool,
    /// Host B's keys when its side is started here (`None`: `--insecure`).
    pub peer_keys: Option<std::path::PathBuf>,
}

/// The flags of a host B process on `link`: `--tls-dir DIR` or `--insecure`.
fn security_args(tls_dir: Option<&std::path::Path>) -> Vec<std::ffi::OsString> {
    match tls_dir {
        Some(d) => vec!["--tls-dir".into(), d.into()],
        None => vec!["--insecure".into()],
    }
}

/// (f): the lockstep step split over two hosts against plain Zenoh round
/// trips of the same payloads between the same two hosts.
#[derive(Clone, Debug, Serialize)]
pub struct TwoHostReport {
    /// The graph's endpoint.
    pub endpoint: String,
    /// `"tls"` (mutual TLS over QUIC) or `"insecure"` (plain TCP).
    pub transport: String,
    /// The ping session's endpoint.
    pub ping_endpoint: String,
    /// Bytes of a ping (a Measurement) and of its pong (Estimate + Command).
    pub ping_bytes: (usize, usize),
    /// Median µs per split step, host A on one core (`cosim run`'s default).
    pub split_us: f64,
    /// Median µs per plain Zenoh round trip.
    pub round_trip_us: f64,
    /// split / (2 × round trip): the goal is ≤ 1.5.
    pub ratio_split_to_two_round_trips: f64,
    /// Median µs per split step, host A free (`cosim run --cpus free`).
    pub split_free_us: f64,
    /// split_free / (2 × round trip).
    pub ratio_free_to_two_round_trips: f64,
    /// The split run's trace equals the in-process one.
    pub traces_equal: bool,
}

/// Hops of one lockstep step: (from, to) with 0 = supervisor, 1 = plant,
/// 2 = observer, 3 = controller.
pub const HOPS: [(usize, usize); 5] = [(1, 0), (0, 2), (2, 3), (3, 0), (0, 1)];

fn median(mut v: Vec<f64>) -> (f64, f64, f64) {
    v.sort_by(f64::total_cmp);
    (v[v.len() / 2], v[0], v[v.len() - 1])
}

/// Sets the affinity to `mask` (if any); the one before.
fn set_affinity(mask: Option<&CpuSet>) -> CpuSet {
    let old = affinity::current().unwrap_or_else(|| affinity::of([]));
    if let Some(m) = mask {
        affinity::set(m);
    }
    old
}

fn one_cpu(all: &CpuSet) -> CpuSet {
    affinity::of([affinity::members(all).first().copied().unwrap_or(0)])
}

/// A ring of 4 processes passing 256 bytes along [`HOPS`] for `cycles`
/// cycles over pipes; µs per cycle. Children are forked and `_exit`.
pub fn pipe_ring(cycles: u64) -> f64 {
    let mut fds = [[0i32; 2]; 5];
    for f in &mut fds {
        // SAFETY: pipe writes two fds into the array.
        unsafe { libc::pipe(f.as_mut_ptr()) };
    }
    let hop = |me: usize, fds: &[[i32; 2]; 5], n: u64| {
        let mut buf = [0u8; 256];
        for _ in 0..n {
            for (i, (from, to)) in HOPS.iter().enumerate() {
                // SAFETY: reads and writes on our own pipe fds into a stack buffer.
                unsafe {
                    if *from == me {
                        libc::write(fds[i][1], buf.as_ptr().cast(), buf.len());
                    }
                    if *to == me {
                        let mut got = 0;
                        while got < buf.len() {
                            let r = libc::read(fds[i][0], buf.as_mut_ptr().add(got).cast(), buf.len() - got);
                            if r <= 0 {
                                libc::_exit(1);
                            }
                            got += r as usize;
                        }
                    }
                }
            }
        }
    };
    let mut kids = Vec::new();
    let hook = exit_hook("pipe");
    for me in 1..4 {
        // SAFETY: the child only does pipe I/O and _exit (async-signal-safe).
        let pid = unsafe { libc::fork() };
        if pid == 0 {
            if hook == Some(me) {
                let msg = b"bench ring pipe: exiting early (COSIM_TEST_HOOK)\n";
                // SAFETY: write(2) of a static buffer, then _exit.
                unsafe {
                    libc::write(2, msg.as_ptr().cast(), msg.len());
                    libc::_exit(3);
                }
            }
            hop(me, &fds, cycles + 1);
            // SAFETY: _exit ends the child without running destructors.
            unsafe { libc::_exit(0) };
        }
        kids.push((me, pid));
    }
    let dog = Watchdog::start("pipe".into(), kids);
    hop(0, &fds, 1); // warm-up cycle
    let t0 = Instant::now();
    hop(0, &fds, cycles);
    let us = t0.elapsed().as_secs_f64() * 1e6 / cycles as f64;
    dog.finish();
    for f in fds {
        // SAFETY: closing our own fds.
        unsafe {
            libc::close(f[0]);
            libc::close(f[1]);
        }
    }
    us
}

/// The ring member a test asks to exit before its first cycle in ring
/// `kind` (`COSIM_TEST_HOOK=ring:exit:<member>` for the first ring, or
/// `ring:exit:<member>:<kind>` with kind pipe, socket, semaphore, futex or
/// board; members 1–3; hidden, for tests).
fn exit_hook(kind: &str) -> Option<usize> {
    let hook = std::env::var("COSIM_TEST_HOOK").ok()?;
    let rest = hook.strip_prefix("ring:exit:")?;
    match rest.split_once(':') {
        None => rest.parse().ok(),
        Some((me, k)) if k == kind => me.parse().ok(),
        Some(_) => None,
    }
}

/// Liveness of a ring's forked members: a thread reaps them with
/// `waitpid(WNOHANG)` every 20 ms while the ring runs. A member that exits
/// with an error or dies of a signal ends the bench: the other members are
/// killed and the process exits 1 naming the member (its own error is on
/// stderr above), instead of the ring waiting for it forever.
struct Watchdog {
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
    thread: std::thread::JoinHandle<Vec<(usize, i32)>>,
}

impl Watchdog {
    fn start(ring: String, kids: Vec<(usize, i32)>) -> Watchdog {
        let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
        let flag = stop.clone();
        let thread = std::thread::spawn(move || {
            let mut live = kids;
            while !flag.load(std::sync::atomic::Ordering::Acquire) {
                let mut failed = None;
                live.retain(|&(me, pid)| {
                    let mut st = 0;
                    // SAFETY: waitpid on our own child into a local.
                    if unsafe { libc::waitpid(pid, &mut st, libc::WNOHANG) } != pid {
                        return true;
                    }
                    if !(libc::WIFEXITED(st) && libc::WEXITSTATUS(st) == 0) {
                        let how = if libc::WIFEXITED(st) {
                            format!("exit code {}", libc::WEXITSTATUS(st))
                        } else {
                            format!("signal {}", libc::WTERMSIG(st))
                        };
                        failed = Some(format!("member {me} (pid {pid}) ended with {how} before the ring finished"));
                    }
                    false
                });
                if let Some(why) = failed {
                    kill_all(&live);
                    eprintln!("cosim bench: ring {ring}: {why}");
                    std::process::exit(1);
                }
                std::thread::sleep(std::time::Duration::from_millis(20));
            }
            live
        });
        Watchdog { stop, thread }
    }

    /// The ring is done: waits for the members still running.
    fn finish(self) {
        self.stop.store(true, std::sync::atomic::Ordering::Release);
        for (_, pid) in self.thread.join().unwrap_or_default() {
            // SAFETY: waitpid on our own child.
            unsafe { libc::waitpid(pid, std::ptr::null_mut(), 0) };
        }
    }

    /// Member 0 (this process) failed: ends the members and the bench.
    fn abort(self, why: &str) -> ! {
        self.stop.store(true, std::sync::atomic::Ordering::Release);
        kill_all(&self.thread.join().unwrap_or_default());
        eprintln!("cosim bench: ring: {why}");
        std::process::exit(1);
    }
}

fn kill_all(kids: &[(usize, i32)]) {
    for &(_, pid) in kids {
        // SAFETY: kill and reap our own child.
        unsafe {
            libc::kill(pid, libc::SIGKILL);
            libc::waitpid(pid, std::ptr::null_mut(), 0);
        }
    }
}

/// The same ring over plain iceoryx2 publish-subscribe with the wake-up
/// `event`; µs per cycle.
pub fn iceoryx2_ring(event: RingEvent, cycles: u64, tag: &str) -> f64 {
    let mut kids = Vec::new();
    let kind = format!("{event:?}").to_lowercase();
    let hook = exit_hook(&kind);
    for me in 1..4 {
        // SAFETY: the child creates its own iceoryx2 objects and _exits.
        let pid = unsafe { libc::fork() };
        if pid == 0 {
            let code = if hook == Some(me) {
                eprintln!("bench ring {kind} {tag}: member {me}: exiting early (COSIM_TEST_HOOK)");
                3
            } else {
                match graph::ring::ring_member(event, tag, me, &HOPS, cycles) {
                    Ok(_) => 0,
                    Err(e) => {
                        eprintln!("bench ring {kind} {tag}: member {me}: {e}");
                        1
                    }
                }
            };
            // SAFETY: _exit ends the child.
            unsafe { libc::_exit(code) };
        }
        kids.push((me, pid));
    }
    let dog = Watchdog::start(format!("{kind} {tag}"), kids);
    let us = match graph::ring::ring_member(event, tag, 0, &HOPS, cycles) {
        Ok(us) => us,
        Err(e) => dog.abort(&format!("member 0: {e}")),
    };
    dog.finish();
    us
}

/// Where and how a ring or a graph runs.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Place {
    /// Every process on one core, under `SCHED_OTHER`.
    One,
    /// Every process on one core, under `SCHED_BATCH`.
    OneBatch,
    /// Free placement, under `SCHED_BATCH`.
    Free,
}

impl Place {
    const RINGS: [Place; 3] = [Place::One, Place::OneBatch, Place::Free];

    fn label(self) -> &'static str {
        match self {
            Place::One => "one core, normal",
            Place::OneBatch => "one core, batch",
            Place::Free => "free, batch",
        }
    }

    fn policy(self) -> Policy {
        if self == Place::One { Policy::Normal } else { Policy::Batch }
    }
}

/// The graph configurations of (b); the first is `cosim run`'s default.
const GRAPHS: [(Wake, Place); 5] = [
    (Wake::Block, Place::OneBatch),
    (Wake::Block, Place::One),
    (Wake::SpinThenBlock(200), Place::OneBatch),
    (Wake::Block, Place::Free),
    (Wake::SpinThenBlock(200), Place::Free),
];

/// The telemetry rates of (b)'s default graph measured besides "off" (row 1).
const TELEMETRY: [(&str, graph::telemetry::Rate); 2] =
    [("100 Hz (the default)", graph::telemetry::Rate::Hz(graph::telemetry::DEFAULT_HZ)), ("every step", graph::telemetry::Rate::Every)];

/// The ring transports of (c) and (d).
const RINGS: [(&str, Option<RingEvent>); 5] = [
    ("(c) pipe ring", None),
    ("(d) iceoryx2 ring, default event", Some(RingEvent::Socket)),
    ("(d) iceoryx2 ring, semaphore event", Some(RingEvent::Semaphore)),
    ("(d) iceoryx2 ring, futex event", Some(RingEvent::Futex)),
    ("(d) iceoryx2 blackboard ring, futex event", Some(RingEvent::Board)),
];

fn ring_row(ring: usize, place: usize) -> usize {
    1 + GRAPHS.len() + ring * Place::RINGS.len() + place
}

/// Where the bench is, for a progress display: before each measurement.
#[derive(Clone, Copy, Debug)]
pub struct At<'a> {
    /// Measurements done so far.
    pub done: usize,
    /// Measurements in all (rows × repetitions).
    pub total: usize,
    /// The row about to be measured.
    pub row: &'a str,
    /// Its repetition, 1-based.
    pub rep: usize,
}

/// Runs the bench on `loaded` with `steps` steps per repetition (and the
/// (f) rows across `two_host`), calling `at` before each measurement.
pub fn bench(loaded: &Loaded, steps: u64, reps: usize, two_host: &[TwoHost], at: &dyn Fn(At<'_>)) -> Result<Report, crate::StudyError> {
    let s = loaded.scenario.clone();
    let all = set_affinity(None);
    let one = one_cpu(&all);
    let cpus = affinity::members(&all).len();
    let mut scn = loaded.clone();
    scn.scenario.run.duration = supervisor::units::Secs(steps as f64 * s.timing.period.0);
    scn.scenario.metrics.window_start = 0.0;
    scn.scenario.metrics.window_end = None;
    let mut names = vec!["(a) in-process".to_string()];
    for (wake, place) in GRAPHS {
        let w = match wake {
            Wake::Block => "block".to_string(),
            Wake::SpinThenBlock(n) => format!("spin:{n}"),
        };
        names.push(format!("(b) lockstep {w}, {}", place.label()));
    }
    for (ring, _) in RINGS {
        for place in Place::RINGS {
            names.push(format!("{ring}, {}", place.label()));
        }
    }
    // Last, so that the rows above keep their places: (b)'s default with
    // the live telemetry at `cosim run`'s default rate and at every step
    // (docs/protocol.md); row 1 is the same graph with it off.
    let telemetry_row = names.len();
    for (label, _) in TELEMETRY {
        names.push(format!("(b) lockstep block, one core, batch, telemetry {label}"));
    }
    // (e) the graph's default with a user's PD as an external controller
    // node (docs/protocol.md), in Rust and in Python, when they are there.
    let (nodes, skipped) = external_pd_nodes(&scn);
    let node_row = names.len();
    names.extend(nodes.iter().map(|(n, _)| n.clone()));
    // (g) with [drive.fmu]: the drive FMU's calls per control step made
    // by cosim, and by FMPy's master loop when FMPy is there.
    let fmu_row = names.len();
    let python = std::env::var("COSIM_PYTHON").unwrap_or_else(|_| "python3".into());
    let mut skipped = skipped;
    let fmpy = match crate::drive_fmu_bench::segments(&scn) {
        None => false,
        Some(per) => {
            names.push(format!("(g) drive FMU: its calls for one control step ({per} segments), cosim"));
            let with_fmpy = std::process::Command::new(&python).args(["-c", "import fmpy"]).output().is_ok_and(|o| o.status.success());
            if with_fmpy {
                names.push(format!("(g) drive FMU: the same calls, FMPy's master loop ({python})"));
            } else {
                skipped.push(format!("(g) FMPy's master loop: {python} cannot import fmpy (pip install fmpy, or set COSIM_PYTHON)"));
            }
            with_fmpy
        }
    };
    let fmu_rows = names.len() - fmu_row;
    let split_row = names.len();
    let (ping_tx, ping_rx) = graph::remote::PING_BYTES;
    for t in two_host {
        let over = t.link.security.transport();
        names.push(format!("(f) two hosts, {over}: lockstep block, A on one core, batch"));
        names.push(format!("(f) two hosts, {over}: plain Zenoh ping-pong, {ping_tx} + {ping_rx} B"));
        names.push(format!("(f) two hosts, {over}: lockstep block, A free, batch"));
    }
    let mut samples: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
    let tmp = std::env::temp_dir().join(format!("cosim-bench-{}", std::process::id()));
    let mut traces_equal = true;
    let mut splits = two_host.iter().map(|t| Split::start(t, &scn, &tmp)).collect::<Result<Vec<_>, _>>()?;
    // One measurement gives the three (f) rows of a transport.
    let measurements = names.len() - 2 * two_host.len();
    let mut done = 0;
    let mut tick = |row: usize, rep: usize| {
        at(At { done, total: measurements * reps, row: &names[row], rep: rep + 1 });
        done += 1;
    };
    for rep in 0..reps {
        // (a)
        tick(0, rep);
        let t = supervisor::engine::run_in_process(&scn, 1, BufWriter::new(std::io::sink()), true, None)?.loop_wall_s;
        samples[0].push(t * 1e6 / steps as f64);
        // (b)
        for (i, (wake, place)) in GRAPHS.into_iter().enumerate() {
            tick(1 + i, rep);
            let dir = tmp.join(format!("b{i}-{rep}"));
            std::fs::create_dir_all(&dir)?;
            let id = format!("bench-{}-{i}-{rep}", std::process::id());
            let placement = if place == Place::Free { Placement::Free } else { Placement::OneCore };
            let opts = Options { wake, placement, sched: place.policy(), telemetry: graph::telemetry::Rate::Off, ..Options::default() };
            let saved = set_affinity(None);
            let sum = run_distributed(&scn, &id, &dir, &opts)?;
            set_affinity(Some(&saved));
            if sum.status != supervisor::engine::Status::Ok {
                return Err(crate::StudyError::Failed(format!("bench run {id}: {:?}", sum.reason)));
            }
            samples[1 + i].push(sum.loop_wall_s * 1e6 / steps as f64);
            if rep == 0 && i == 0 {
                let ref_dir = tmp.join("in-process");
                std::fs::create_dir_all(&ref_dir)?;
                supervisor::run::run_in_process(&scn, &id, &ref_dir)?;
                traces_equal = std::fs::read(dir.join("trace.csv"))? == std::fs::read(ref_dir.join("trace.csv"))?;
            }
        }
        // (b) with telemetry
        for (k, (_, telemetry)) in TELEMETRY.into_iter().enumerate() {
            tick(telemetry_row + k, rep);
            let dir = tmp.join(format!("bt{k}-{rep}"));
            std::fs::create_dir_all(&dir)?;
            let id = format!("bench-{}-tel{k}-{rep}", std::process::id());
            let opts = Options { telemetry, ..Options::default() };
            let saved = set_affinity(None);
            let sum = run_distributed(&scn, &id, &dir, &opts)?;
            set_affinity(Some(&saved));
            if sum.status != supervisor::engine::Status::Ok {
                return Err(crate::StudyError::Failed(format!("bench run {id}: {:?}", sum.reason)));
            }
            samples[telemetry_row + k].push(sum.loop_wall_s * 1e6 / steps as f64);
        }
        // (e)
        for (i, (_, l)) in nodes.iter().enumerate() {
            tick(node_row + i, rep);
            let dir = tmp.join(format!("e{i}-{rep}"));
            std::fs::create_dir_all(&dir)?;
            let id = format!("bench-{}-node{i}-{rep}", std::process::id());
            let opts = Options { telemetry: graph::telemetry::Rate::Off, ..Options::default() };
            let saved = set_affinity(None);
            let sum = run_distributed(l, &id, &dir, &opts)?;
            set_affinity(Some(&saved));
            if sum.status != supervisor::engine::Status::Ok {
                return Err(crate::StudyError::Failed(format!("bench run {id}: {:?}", sum.reason)));
            }
            samples[node_row + i].push(sum.loop_wall_s * 1e6 / steps as f64);
        }
        // (g)
        if fmu_rows > 0 {
            tick(fmu_row, rep);
            samples[fmu_row].push(crate::drive_fmu_bench::cosim_us(&scn, steps)?);
        }
        if fmpy {
            tick(fmu_row + 1, rep);
            samples[fmu_row + 1].push(crate::drive_fmu_bench::fmpy_us(&python, &scn, steps).map_err(crate::StudyError::Failed)?);
        }
        // (f)
        for (i, sp) in splits.iter_mut().enumerate() {
            let row = split_row + 3 * i;
            tick(row, rep);
            let (step_us, rt_us, free_us) = sp.rep(steps, rep, &tmp)?;
            samples[row].push(step_us);
            samples[row + 1].push(rt_us);
            samples[row + 2].push(free_us);
        }
        // (c), (d)
        for (k, place) in Place::RINGS.into_iter().enumerate() {
            set_affinity(Some(if place == Place::Free { &all } else { &one }));
            let _policy = Scoped::new(place.policy());
            for (j, (_, event)) in RINGS.into_iter().enumerate() {
                tick(ring_row(j, k), rep);
                let us = match event {
                    None => pipe_ring(steps),
                    Some(e) => iceoryx2_ring(e, steps, &format!("{}-{rep}-{k}-{j}", std::process::id())),
                };
                samples[ring_row(j, k)].push(us);
            }
        }
        set_affinity(Some(&all));
    }
    let split_ends: Vec<_> = splits.into_iter().map(Split::finish).collect();
    let _ = std::fs::remove_dir_all(&tmp);
    let mut rows: Vec<Row> = names
        .iter()
        .zip(samples)
        .enumerate()
        .map(|(i, (n, v))| {
            let (m, lo, hi) = median(v);
            let graph = i > 0 && !(fmu_row..fmu_row + fmu_rows).contains(&i);
            Row { name: n.to_string(), median_us: m, min_us: lo, max_us: hi, per_handoff_us: if graph { m / 5.0 } else { 0.0 } }
        })
        .collect();
    let mut two_host = Vec::new();
    for (i, (endpoint, ping_endpoint, transport, split_traces_equal)) in split_ends.into_iter().enumerate() {
        let split_row = split_row + 3 * i;
        rows[split_row + 1].per_handoff_us = rows[split_row + 1].median_us / 2.0;
        let (split_us, round_trip_us, split_free_us) =
            (rows[split_row].median_us, rows[split_row + 1].median_us, rows[split_row + 2].median_us);
        two_host.push(TwoHostReport {
            endpoint,
            transport: transport.into(),
            ping_endpoint,
            ping_bytes: (ping_tx, ping_rx),
            split_us,
            round_trip_us,
            ratio_split_to_two_round_trips: split_us / (2.0 * round_trip_us),
            split_free_us,
            ratio_free_to_two_round_trips: split_free_us / (2.0 * round_trip_us),
            traces_equal: split_traces_equal,
        });
    }
    let tls_to_insecure = match two_host.as_slice() {
        [t, p] if t.transport == "tls" && p.transport == "insecure" => {
            Some(TransportRatio { split: t.split_us / p.split_us, round_trip: t.round_trip_us / p.round_trip_us })
        }
        _ => None,
    };
    // A ring's floor on one core is the faster of its two policies.
    let pinned = |ring: usize| rows[ring_row(ring, 0)].median_us.min(rows[ring_row(ring, 1)].median_us);
    Ok(Report {
        scenario: s.run.name.clone(),
        steps,
        reps,
        cpus,
        ratio_lockstep_to_pipes: rows[1].median_us / pinned(0),
        ratio_lockstep_to_iceoryx2: rows[1].median_us / pinned(1),
        ratio_lockstep_to_futex_ring: rows[1].median_us / pinned(3),
        ratio_lockstep_to_board_ring: rows[1].median_us / pinned(4),
        ratio_python_to_rust_node: (nodes.len() == 2).then(|| rows[node_row + 1].median_us / rows[node_row].median_us),
        drive_fmu: (fmu_rows > 0).then(|| DriveFmuReport {
            cosim_calls_us: rows[fmu_row].median_us,
            fmpy_loop_us: fmpy.then(|| rows[fmu_row + 1].median_us),
            in_process_step_us: rows[0].median_us,
            ratio_fmpy_loop_to_in_process_step: fmpy.then(|| rows[fmu_row + 1].median_us / rows[0].median_us),
        }),
        rows,
        traces_equal,
        skipped,
        two_host,
        tls_to_insecure,
    })
}

/// (f): host A's side of the two-host rows, open across the repetitions.
struct Split {
    link: graph::remote::Link,
    ping_endpoint: String,
    ping: graph::remote::PingHost,
    peer: Option<std::process::Child>,
    scn: Loaded,
    traces_equal: bool,
}

fn transport(e: graph::transport::RecvError) -> crate::StudyError {
    crate::StudyError::Failed(format!("two-host bench: {e}"))
}

impl Split {
    /// Starts host B's side here if asked (with its own iceoryx2 root under
    /// `tmp`) and waits for it on the ping session.
    fn start(t: &TwoHost, scn: &Loaded, tmp: &std::path::Path) -> Result<Split, crate::StudyError> {
        let ping_link = graph::remote::ping_link(&t.link).map_err(transport)?;
        let peer = if t.spawn_peer {
            let root = tmp.join(format!("iox2-peer-{}", t.link.security.transport()));
            std::fs::create_dir_all(&root)?;
            // An iceoryx2 root must be the caller's alone.
            std::fs::set_permissions(&root, std::os::unix::fs::PermissionsExt::from_mode(0o700))?;
            let child = std::process::Command::new(std::env::current_exe()?)
                .args(["bench", "--peer", &t.link.endpoint, "--host", "B"])
                .args(security_args(t.peer_keys.as_deref()))
                .env(graph::root::ENV, &root)
                .stdout(std::process::Stdio::null())
                .spawn()?;
            Some(child)
        } else {
            None
        };
        let ping = graph::remote::PingHost::open(&ping_link, std::time::Duration::from_secs(60)).map_err(transport)?;
        let mut scn = scn.clone();
        scn.scenario.placement = supervisor::scenario::PlacementSpec {
            observer: supervisor::scenario::Host::Remote,
            controller: supervisor::scenario::Host::Remote,
            tls: None,
        };
        Ok(Split { link: t.link.clone(), ping_endpoint: ping_link.endpoint, ping, peer, scn, traces_equal: true })
    }

    /// One repetition: µs per split step (host A on one core), per plain
    /// round trip and per split step (host A free).
    fn rep(&mut self, steps: u64, rep: usize, tmp: &std::path::Path) -> Result<(f64, f64, f64), crate::StudyError> {
        let one = self.split(steps, rep, tmp, Placement::OneCore)?;
        let rt = self.ping.round_trips(steps).map_err(transport)?;
        let free = self.split(steps, rep, tmp, Placement::Free)?;
        Ok((one, rt, free))
    }

    /// One split run with host A's processes placed by `placement`: µs per step.
    fn split(&mut self, steps: u64, rep: usize, tmp: &std::path::Path, placement: Placement) -> Result<f64, crate::StudyError> {
        let which = if placement == Placement::Free { "free" } else { "one" };
        let over = self.link.security.transport();
        let dir = tmp.join(format!("f-{over}-{which}-{rep}"));
        std::fs::create_dir_all(&dir)?;
        let id = format!("bench-{}-split-{over}-{which}-{rep}", std::process::id());
        self.ping.cue_nodes().map_err(transport)?;
        let opts = Options {
            listen: Some(self.link.clone()),
            connect_timeout: std::time::Duration::from_secs(30),
            telemetry: graph::telemetry::Rate::Off,
            placement,
            ..Options::default()
        };
        let saved = set_affinity(None);
        let sum = run_distributed(&self.scn, &id, &dir, &opts)?;
        set_affinity(Some(&saved));
        if sum.status != supervisor::engine::Status::Ok {
            return Err(crate::StudyError::Failed(format!("bench run {id}: {:?}", sum.reason)));
        }
        if rep == 0 && placement == Placement::OneCore {
            self.traces_equal = std::fs::read(dir.join("trace.csv"))? == std::fs::read(tmp.join("in-process").join("trace.csv"))?;
        }
        Ok(sum.loop_wall_s * 1e6 / steps as f64)
    }

    /// Ends the ping session (the peer leaves by itself); the endpoints,
    /// the transport and whether the split trace was the in-process one.
    fn finish(self) -> (String, String, &'static str, bool) {
        drop(self.ping);
        if let Some(mut child) = self.peer {
            let start = Instant::now();
            while !matches!(child.try_wait(), Ok(Some(_))) {
                if start.elapsed() > std::time::Duration::from_secs(10) {
                    tracing::warn!("the bench peer did not leave within 10 s: killed");
                    let _ = child.kill();
                    let _ = child.wait();
                    break;
                }
                std::thread::sleep(std::time::Duration::from_millis(20));
            }
        }
        let transport = self.link.security.transport();
        (self.link.endpoint, self.ping_endpoint, transport, self.traces_equal)
    }
}

/// Host B's side of `cosim bench --two-host` (`cosim bench --peer`):
/// answers the bench's pings and, at each cue, starts an observer and a
/// controller (`cosim node ROLE --connect endpoint --host host`) and
/// waits for them; returns once the bench on host A has ended.
pub fn peer(link: &graph::remote::Link, host: &str, timeout: std::time::Duration) -> Result<(), crate::StudyError> {
    let ping = graph::remote::PingPeer::connect(&graph::remote::ping_link(link).map_err(transport)?, timeout).map_err(transport)?;
    let (endpoint, keys) = (
        &link.endpoint,
        match &link.security {
            graph::remote::Security::Tls(k) => Some(k.dir.clone()),
            graph::remote::Security::Insecure => None,
        },
    );
    let exe = std::env::current_exe()?;
    let spawn = |role: &str| {
        std::process::Command::new(&exe)
            .args(["node", role, "--connect", endpoint, "--host", host, "--connect-timeout", "30"])
            .args(security_args(keys.as_deref()))
            .stdout(std::process::Stdio::null())
            .spawn()
    };
    while !ping.host_gone() {
        if !ping.cued(std::time::Duration::from_millis(50)) {
            continue;
        }
        let mut kids = [("observer", spawn("observer")?), ("controller", spawn("controller")?)];
        let mut done = [None, None];
        while done.iter().any(Option::is_none) {
            if ping.host_gone() {
                for (_, k) in &mut kids {
                    let _ = k.kill();
                    let _ = k.wait();
                }
                return Ok(());
            }
            for (d, (_, k)) in done.iter_mut().zip(&mut kids) {
                if d.is_none() {
                    *d = k.try_wait()?;
                }
            }
            std::thread::sleep(std::time::Duration::from_millis(10));
        }
        for (st, (role, _)) in done.iter().zip(&kids) {
            if let Some(st) = st.filter(|s| !s.success()) {
                return Err(crate::StudyError::Failed(format!("the {role} node on host {host} ended with {st}")));
            }
        }
    }
    Ok(())
}

/// The row names and scenarios of (e): `scn` with the PD gains 200/30 as
/// the examples' Rust node (custom-pd next to this executable) and Python
/// node (examples/python/pd.py under `$COSIM_PYTHON`, default python3,
/// with the package installed); a missing one is skipped with the reason.
fn external_pd_nodes(scn: &Loaded) -> (Vec<(String, Loaded)>, Vec<String>) {
    let (mut nodes, mut skipped) = (Vec::new(), Vec::new());
    let with = |cmd: &[&str]| {
        let mut l = scn.clone();
        l.scenario.controller = controller::spec::ControllerSpec::External(controller::spec::ExternalSpec {
            command: cmd.iter().map(|a| a.to_string()).collect(),
        });
        l
    };
    let rust = std::env::current_exe().map(|e| e.with_file_name("custom-pd")).ok().filter(|p| p.is_file());
    match rust {
        Some(p) => nodes.push((
            "(e) lockstep block, one core, batch, Rust PD node".to_string(),
            with(&[&p.to_string_lossy(), "--kp", "200", "--kd", "30"]),
        )),
        None => skipped.push("Rust PD node: custom-pd is not built (cargo build --release -p custom-controller)".into()),
    }
    let python = std::env::var("COSIM_PYTHON").unwrap_or_else(|_| "python3".into());
    let script = [
        std::path::PathBuf::from("examples/python/pd.py"),
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/python/pd.py"),
    ]
    .into_iter()
    .find(|p| p.is_file());
    let installed = std::process::Command::new(&python).args(["-c", "import cosim"]).output().is_ok_and(|o| o.status.success());
    match script {
        _ if !installed => {
            skipped.push(format!("Python PD node: {python} cannot import cosim (pip install ./python, or set COSIM_PYTHON)"))
        }
        None => skipped.push("Python PD node: examples/python/pd.py not found (run from the repository)".into()),
        Some(sc) => nodes.push((
            "(e) lockstep block, one core, batch, Python PD node".to_string(),
            with(&[&python, &sc.to_string_lossy(), "--kp", "200", "--kd", "30"]),
        )),
    }
    (nodes, skipped)
}

/// Prints a report as a table.
pub fn print(r: &Report) {
    println!("cosim bench: {} — {} steps × {} interleaved repetitions, {} CPUs, 5 hand-offs per step", r.scenario, r.steps, r.reps, r.cpus);
    println!("{:<68} {:>10} {:>16} {:>12}", "", "median µs", "min–max µs", "µs/hand-off");
    for row in &r.rows {
        let h = if row.per_handoff_us > 0.0 { format!("{:.2}", row.per_handoff_us) } else { "-".into() };
        println!("{:<68} {:>10.2} {:>16} {:>12}", row.name, row.median_us, format!("{:.2}–{:.2}", row.min_us, row.max_us), h);
    }
    println!("ratios of (b) lockstep block, one core, batch (the default) to the faster pinned ring of each kind:");
    println!("  / (c) pipe ring (the OS floor): {:.2}", r.ratio_lockstep_to_pipes);
    println!("  / (d) iceoryx2 ring, default event: {:.2}", r.ratio_lockstep_to_iceoryx2);
    println!("  / (d) iceoryx2 ring, futex event: {:.2}", r.ratio_lockstep_to_futex_ring);
    println!("  / (d) iceoryx2 blackboard ring, futex event (the graph's transport): {:.2}", r.ratio_lockstep_to_board_ring);
    println!("distributed trace == in-process trace: {}", r.traces_equal);
    if let Some(x) = r.ratio_python_to_rust_node {
        println!("(e) Python PD node / Rust PD node: {x:.2}");
    }
    for t in &r.two_host {
        println!(
            "(f) two hosts at {} ({}; pings at {}): split step {:.2} µs / (2 × round trip {:.2} µs) = {:.2} (host A free: {:.2}); trace == in-process: {}",
            t.endpoint,
            t.transport,
            t.ping_endpoint,
            t.split_us,
            t.round_trip_us,
            t.ratio_split_to_two_round_trips,
            t.ratio_free_to_two_round_trips,
            t.traces_equal
        );
    }
    if let Some(x) = &r.tls_to_insecure {
        println!("(f) TLS / plain TCP: split step {:.2}, round trip {:.2}", x.split, x.round_trip);
    }
    if let Some(g) = &r.drive_fmu {
        println!(
            "(g) drive FMU: its calls per control step {:.2} µs in cosim's whole in-process step of {:.2} µs",
            g.cosim_calls_us, g.in_process_step_us
        );
        if let (Some(f), Some(x)) = (g.fmpy_loop_us, g.ratio_fmpy_loop_to_in_process_step) {
            println!(
                "(g) FMPy's master loop over the FMU alone {f:.2} µs / cosim's whole step: {x:.1} (cosim's steps/s over FMPy's; the goal is ≥ 20)"
            );
        }
    }
    for why in &r.skipped {
        println!("skipped: {why}");
    }
}
