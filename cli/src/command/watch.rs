//! `cosim watch`: a live terminal view of a running graph, from its
//! telemetry (`cosim/<run>/telemetry`, docs/protocol.md).
//!
//! The view only reads a subscriber whose queue the publisher overwrites
//! when it is full, so it can never slow the graph. On a terminal it draws
//! per joint the tracking error and the commanded and applied torques over
//! the last [`WINDOW`] seconds of simulated time, the step, time, rates,
//! fault mask and safety flags, and takes the keys `p` (pause / resume),
//! `c` (clear every fault) and `q` (quit). When stdout is not a terminal it
//! prints one plain line per second instead. When the run ends, its last
//! frame (state `ended`) stays on the terminal, above `run RUN ended`.

use std::collections::VecDeque;
use std::io::IsTerminal;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use crossterm::event::{self, Event, KeyCode, KeyEventKind, KeyModifiers};
use graph::telemetry::{Telemetry, TelemetrySubscriber};
use ratatui::buffer::Buffer;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Style};
use ratatui::symbols::Marker;
use ratatui::text::Line;
use ratatui::widgets::{Axis, Block, Chart, Dataset, GraphType, Paragraph, Widget};
use supervisor::live::LiveCommand;

use crate::input::{bad, failed};

/// Seconds of simulated time the plots show.
pub const WINDOW: f64 = 10.0;

/// Samples kept at most (10 s of telemetry published at every 1 ms step).
const KEEP: usize = 10_000;

/// Time between two redraws (20 Hz).
const FRAME: Duration = Duration::from_millis(50);

/// Time between two checks that the graph still runs.
const ALIVE_EVERY: Duration = Duration::from_millis(500);

/// `cosim watch` arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Run id (see `cosim ps`).
    run: String,
    /// Seconds to wait for the run's telemetry to appear.
    #[arg(long, default_value_t = 10.0)]
    wait: f64,
}

/// Set by SIGINT, SIGTERM and SIGHUP: leave cleanly.
static STOP: AtomicBool = AtomicBool::new(false);

extern "C" fn on_signal(_: libc::c_int) {
    STOP.store(true, Ordering::Relaxed);
}

fn catch_signals() {
    for s in [libc::SIGINT, libc::SIGTERM, libc::SIGHUP] {
        // SAFETY: the handler only stores to an atomic, which is async-signal-safe.
        unsafe { libc::signal(s, on_signal as *const () as libc::sighandler_t) };
    }
}

/// The terminal keys come from: standard input when it is one, else
/// /dev/tty (as crossterm reads it).
enum Tty {
    Stdin,
    Dev(std::fs::File),
}

impl Tty {
    fn open() -> Option<Tty> {
        // SAFETY: isatty has no memory preconditions.
        if unsafe { libc::isatty(0) } == 1 {
            return Some(Tty::Stdin);
        }
        std::fs::File::open("/dev/tty").ok().map(Tty::Dev)
    }

    fn fd(&self) -> std::os::fd::RawFd {
        match self {
            Tty::Stdin => 0,
            Tty::Dev(f) => std::os::fd::AsRawFd::as_raw_fd(f),
        }
    }

    /// Waits up to `wait` for a key: true when one can be read; `Err` once
    /// the terminal has hung up.
    fn ready(&self, wait: Duration) -> Result<bool, ()> {
        let mut p = libc::pollfd { fd: self.fd(), events: libc::POLLIN, revents: 0 };
        // SAFETY: one valid pollfd for the call's duration.
        let n = unsafe { libc::poll(&mut p, 1, wait.as_millis() as libc::c_int) };
        if n > 0 && p.revents & (libc::POLLHUP | libc::POLLERR | libc::POLLNVAL) != 0 {
            return Err(());
        }
        Ok(n > 0 && p.revents & libc::POLLIN != 0)
    }
}

/// Once a signal asked to stop, the process ends within a second even if
/// the loop is held up inside the terminal library.
fn leave_when_stopped() {
    std::thread::spawn(|| {
        while !STOP.load(Ordering::Relaxed) {
            std::thread::sleep(Duration::from_millis(100));
        }
        std::thread::sleep(Duration::from_secs(1));
        std::process::exit(0);
    });
}

/// Whether any node of run `run` is alive in iceoryx2's registry.
fn alive(run: &str) -> Result<bool, String> {
    Ok(graph::discovery::list_nodes()?.iter().any(|n| n.run == run && n.alive))
}

/// The safety flags in words.
fn safety_text(flags: u32) -> String {
    let names = [(1, "saturated"), (2, "torque off"), (4, "non-finite")];
    let v: Vec<&str> = names.iter().filter(|(b, _)| flags & b != 0).map(|(_, n)| *n).collect();
    if v.is_empty() { "ok".into() } else { v.join(", ") }
}

/// The active faults of a mask (1-based fault numbers).
fn fault_text(mask: u64) -> String {
    if mask == 0 {
        return "none".into();
    }
    let v: Vec<String> = (0..64).filter(|i| mask >> i & 1 == 1).map(|i| format!("#{}", i + 1)).collect();
    v.join(" ")
}

/// The joints (1-based) whose applied torque differs from the command.
fn differing(m: &Telemetry) -> String {
    let n = (m.dof as usize).min(bus::MAX_DOF);
    let v: Vec<String> = (0..n).filter(|&i| m.tau_act[i] != m.tau_cmd[i]).map(|i| format!("joint {}", i + 1)).collect();
    if v.is_empty() { "-".into() } else { v.join(", ") }
}

/// Largest |e| over the joints of a sample.
fn max_abs_e(m: &Telemetry) -> f64 {
    m.e[..(m.dof as usize).min(bus::MAX_DOF)].iter().fold(0.0, |a, e| a.max(e.abs()))
}

/// What the view shows.
struct View {
    run: String,
    samples: VecDeque<Telemetry>,
    paused: Option<bool>,
    message: String,
    /// The active faults as the supervisor describes them (`Status`).
    faults: String,
    /// The fault mask `faults` was asked for.
    faults_of: Option<u64>,
    ended: bool,
}

impl View {
    fn push(&mut self, m: Telemetry) {
        if self.samples.back().is_some_and(|b| m.h.step <= b.h.step) {
            // A new run under the same id, or a repeat: start over.
            self.samples.clear();
        }
        self.samples.push_back(m);
        let t = m.t;
        while self.samples.len() > KEEP || self.samples.front().is_some_and(|f| f.t < t - WINDOW) {
            self.samples.pop_front();
        }
    }

    /// Asks the supervisor for the active faults (at start and when the
    /// mask changes: a live command, rare, served at a step boundary).
    fn status(&mut self) {
        let mask = self.samples.back().map(|m| m.faults);
        if self.faults_of.is_some() && self.faults_of == mask {
            return;
        }
        self.faults_of = mask;
        match graph::live::request(&self.run, &supervisor::live::encode(&LiveCommand::Status), Duration::from_secs(2)) {
            Ok(ack) if ack.accepted != 0 => {
                self.paused = Some(ack.paused != 0);
                let text = ack.text();
                self.faults = text.split_once("; ").map_or(text.clone(), |(_, f)| f.to_string());
            }
            Ok(ack) => self.faults = format!("status refused: {}", ack.text()),
            Err(e) => self.faults = format!("status: {e}"),
        }
    }

    fn command(&mut self, cmd: LiveCommand) {
        let what = format!("{cmd:?}");
        match graph::live::request(&self.run, &supervisor::live::encode(&cmd), Duration::from_secs(2)) {
            Ok(ack) if ack.accepted != 0 => {
                self.paused = Some(ack.paused != 0);
                self.message = ack.text();
            }
            Ok(ack) => self.message = format!("{what} refused: {}", ack.text()),
            Err(e) => self.message = format!("{what}: {e}"),
        }
    }
}

/// Runs `cosim watch`.
pub fn run(a: Args) -> ExitCode {
    graph::transport::quiet_iceoryx();
    // Duration::from_secs_f64 panics on a wait it cannot hold (1e300).
    if !(0.0..=86_400.0).contains(&a.wait) {
        return bad(format!("--wait {}: a number of seconds from 0 to 86400", a.wait));
    }
    let sub = match TelemetrySubscriber::open(&a.run, Duration::from_secs_f64(a.wait)) {
        Ok(s) => s,
        Err(e) => return failed(format!("{}: no telemetry ({e}); is it running (`{} ps`)?", a.run, crate::input::invocation())),
    };
    catch_signals();
    if std::io::stdout().is_terminal() { terminal(&a.run, &sub) } else { plain(&a.run, &sub) }
}

/// One line per second until the run ends.
fn plain(run: &str, sub: &TelemetrySubscriber) -> ExitCode {
    let mut last: Option<Telemetry> = None;
    let mut max_e = 0.0_f64;
    // A line only for a second that brought telemetry: a finished run's last
    // message is not printed again.
    let mut fresh = false;
    let mut next = Instant::now() + Duration::from_secs(1);
    loop {
        loop {
            match sub.try_recv() {
                Ok(Some(m)) => {
                    max_e = max_e.max(max_abs_e(&m));
                    last = Some(m);
                    fresh = true;
                }
                Ok(None) => break,
                Err(e) => return failed(format!("{run}: {e}")),
            }
        }
        if STOP.load(Ordering::Relaxed) {
            return ExitCode::SUCCESS;
        }
        if Instant::now() >= next {
            next += Duration::from_secs(1);
            if let Some(m) = last.as_ref().filter(|_| fresh) {
                println!(
                    "{run} step {} t {:.3} s rate {:.0} steps/s realtime {:.2} max|e| {:.3e} rad faults 0x{:x} safety {}",
                    m.h.step,
                    m.t,
                    m.rate,
                    m.realtime,
                    max_e,
                    m.faults,
                    safety_text(m.safety)
                );
            }
            max_e = 0.0;
            fresh = false;
            match alive(run) {
                Ok(true) => {}
                Ok(false) => {
                    println!("run {run} ended");
                    return ExitCode::SUCCESS;
                }
                Err(e) => return failed(format!("{run}: {e}")),
            }
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The full-screen view until `q`, Ctrl-C or the end of the run.
fn terminal(run: &str, sub: &TelemetrySubscriber) -> ExitCode {
    let mut view = View {
        run: run.to_string(),
        samples: VecDeque::new(),
        paused: None,
        message: String::new(),
        faults: String::new(),
        faults_of: None,
        ended: false,
    };
    let Some(tty) = Tty::open() else { return failed("no terminal to read keys from (/dev/tty)") };
    leave_when_stopped();
    // ratatui::init restores the terminal on a panic too.
    let mut term = ratatui::init();
    let mut checked = Instant::now();
    let outcome = loop {
        let received = loop {
            match sub.try_recv() {
                Ok(Some(m)) => view.push(m),
                Ok(None) => break Ok(()),
                Err(e) => break Err(format!("{run}: {e}")),
            }
        };
        if let Err(e) = received {
            break Err(e);
        }
        view.status();
        if checked.elapsed() >= ALIVE_EVERY {
            checked = Instant::now();
            let live = match alive(run) {
                Ok(l) => l,
                Err(e) => break Err(format!("{run}: {e}")),
            };
            if !live {
                // What the run sent before it ended.
                while let Ok(Some(m)) = sub.try_recv() {
                    view.push(m);
                }
                view.ended = true;
                break Ok(true);
            }
        }
        if let Err(e) = term.draw(|f| draw(f.area(), f.buffer_mut(), &view)) {
            break Err(format!("drawing: {e}"));
        }
        if STOP.load(Ordering::Relaxed) {
            break Ok(false);
        }
        // Our own wait on the terminal: crossterm's poll spins for ever in
        // its read once the terminal has hung up (a closed SSH session, a
        // killed tmux), where this sees the hang-up and leaves.
        let ready = match tty.ready(FRAME) {
            Ok(r) => r,
            Err(()) => break Ok(false),
        };
        match if ready { event::poll(Duration::ZERO) } else { Ok(false) } {
            Ok(true) => match event::read() {
                Ok(Event::Key(k)) if k.kind == KeyEventKind::Press => match k.code {
                    KeyCode::Char('q') | KeyCode::Esc => break Ok(false),
                    KeyCode::Char('c') if k.modifiers.contains(KeyModifiers::CONTROL) => break Ok(false),
                    KeyCode::Char('p') => {
                        let cmd = if view.paused == Some(true) { LiveCommand::Resume } else { LiveCommand::Pause };
                        view.command(cmd);
                    }
                    KeyCode::Char('c') => view.command(LiveCommand::Clear { target: None, joint: None }),
                    _ => {}
                },
                Ok(_) => {}
                Err(e) => break Err(format!("reading the terminal: {e}")),
            },
            Ok(false) => {}
            Err(e) => break Err(format!("reading the terminal: {e}")),
        }
    };
    // The last frame, drawn for the main screen: it stays when the
    // alternate screen goes (two lines short, so that it and the line
    // below fit without scrolling its head away).
    let last = matches!(outcome, Ok(true)).then(|| term.size().ok()).flatten().map(|size| {
        let mut buf = Buffer::empty(Rect::new(0, 0, size.width, size.height.saturating_sub(2)));
        draw(buf.area, &mut buf, &view);
        buf
    });
    ratatui::restore();
    match outcome {
        Ok(true) => {
            if let Some(buf) = last {
                print!("{}", plain_text(&buf));
            }
            println!("run {run} ended");
            ExitCode::SUCCESS
        }
        Ok(false) => ExitCode::SUCCESS,
        Err(e) => failed(e),
    }
}

/// The rows of `buf` as text (without colours), trailing blanks trimmed.
fn plain_text(buf: &Buffer) -> String {
    let area = buf.area;
    let mut out = String::new();
    for y in area.top()..area.bottom() {
        let row: String = (area.left()..area.right()).map(|x| buf[(x, y)].symbol()).collect();
        out += row.trim_end();
        out.push('\n');
    }
    out
}

fn draw(area: Rect, buf: &mut Buffer, v: &View) {
    let last = v.samples.back();
    let dof = last.map_or(0, |m| (m.dof as usize).min(bus::MAX_DOF));
    let [head, body] = Layout::vertical([Constraint::Length(7), Constraint::Min(0)]).areas(area);
    let state = if v.ended {
        "ended"
    } else {
        match v.paused {
            Some(true) => "paused",
            Some(false) => "running",
            None => "?",
        }
    };
    let lines: Vec<Line> = match last {
        None => vec![
            Line::from(format!("run {}  {state}  waiting for telemetry…", v.run)),
            Line::from(""),
            Line::from(""),
            Line::from(""),
            Line::from("keys: p pause/resume   c clear all faults   q quit"),
        ],
        Some(m) => vec![
            Line::from(format!(
                "run {}  {state}  step {}  t {:.3} s  rate {:.0} steps/s  real-time x{:.2}  (a sample every {} steps)",
                v.run, m.h.step, m.t, m.rate, m.realtime, m.every
            )),
            Line::from(format!(
                "faults: mask 0x{:x}  active {}   τ_act ≠ τ_cmd on: {}   safety: {}",
                m.faults,
                fault_text(m.faults),
                differing(m),
                safety_text(m.safety)
            ))
            .style(if m.faults != 0 || m.safety != 0 { Style::new().fg(Color::Yellow) } else { Style::new() }),
            Line::from(format!("fault list: {}", v.faults)),
            Line::from(format!("max |e| {:.3e} rad   last command: {}", max_abs_e(m), if v.message.is_empty() { "-" } else { &v.message })),
            Line::from("keys: p pause/resume   c clear all faults   q quit"),
        ],
    };
    Paragraph::new(lines).block(Block::bordered().title(" cosim watch ")).render(head, buf);
    if dof == 0 {
        return;
    }
    let rows = Layout::vertical(vec![Constraint::Ratio(1, dof as u32); dof]).split(body);
    for j in 0..dof {
        let [left, right] = Layout::horizontal([Constraint::Percentage(50), Constraint::Percentage(50)]).areas(rows[j]);
        chart(buf, left, v, &format!(" joint {} tracking error e (rad) ", j + 1), &[("e", Color::Cyan, &|m| m.e[j])]);
        chart(
            buf,
            right,
            v,
            &format!(" joint {} torque (N·m): τ_cmd, τ_act ", j + 1),
            &[("τ_cmd", Color::Green, &|m| m.tau_cmd[j]), ("τ_act", Color::Red, &|m| m.tau_act[j])],
        );
    }
}

/// A signal of a sample, its name and colour.
type Series<'a> = (&'a str, Color, &'a dyn Fn(&Telemetry) -> f64);

/// A time plot of `series` over the samples of the last window.
fn chart(buf: &mut Buffer, area: Rect, v: &View, title: &str, series: &[Series]) {
    let Some(last) = v.samples.back() else { return };
    let t1 = last.t.max(WINDOW);
    let t0 = t1 - WINDOW;
    // About two points per column of braille cells is all a plot can show.
    let stride = (v.samples.len() / (4 * area.width.max(1) as usize)).max(1);
    let points: Vec<Vec<(f64, f64)>> =
        series.iter().map(|(_, _, get)| v.samples.iter().step_by(stride).map(|m| (m.t, get(m))).collect()).collect();
    let (lo, hi) = points.iter().flatten().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| (lo.min(p.1), hi.max(p.1)));
    let (lo, hi) = if !(lo.is_finite() && hi.is_finite()) {
        (-1.0, 1.0)
    } else {
        let pad = ((hi - lo) * 0.05).max(1e-9 + 1e-6 * hi.abs().max(lo.abs()));
        (lo - pad, hi + pad)
    };
    let data: Vec<Dataset> = series
        .iter()
        .zip(&points)
        .map(|((name, color, _), p)| {
            Dataset::default().name(*name).marker(Marker::Braille).graph_type(GraphType::Line).style(Style::new().fg(*color)).data(p)
        })
        .collect();
    let c = Chart::new(data)
        .block(Block::bordered().title(title.to_string()))
        .hidden_legend_constraints((Constraint::Ratio(1, 2), Constraint::Ratio(1, 2)))
        .x_axis(Axis::default().bounds([t0, t1]).labels([format!("{t0:.0} s"), format!("{t1:.0} s")]))
        .y_axis(Axis::default().bounds([lo, hi]).labels([format!("{lo:.2e}"), format!("{hi:.2e}")]));
    c.render(area, buf);
}
