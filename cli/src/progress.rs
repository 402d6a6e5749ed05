//! Progress bars on a terminal only: steps (or cases), rate and ETA on
//! stderr when it is a tty; nothing otherwise.

use std::io::IsTerminal;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressState, ProgressStyle};

/// A rate to three significant figures or so (`576605`, `41.3`, `0.52`).
fn rate(r: f64) -> String {
    match r {
        r if r >= 100.0 => format!("{r:.0}"),
        r if r >= 10.0 => format!("{r:.1}"),
        r => format!("{r:.2}"),
    }
}

/// A progress bar that is hidden unless stderr is a terminal.
pub struct Progress {
    bar: ProgressBar,
}

impl Progress {
    /// A bar named `what` over `total` `unit`s.
    pub fn new(what: &str, total: u64, unit: &str) -> Self {
        let bar = if std::io::stderr().is_terminal() {
            ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr())
        } else {
            ProgressBar::hidden()
        };
        let template = format!("{what} {{bar:30}} {{pos}}/{{len}} {unit} {{rate}} ETA {{eta}} {{msg}}");
        if let Ok(style) = ProgressStyle::with_template(&template) {
            bar.set_style(style.with_key("rate", |s: &ProgressState, w: &mut dyn std::fmt::Write| {
                let _ = write!(w, "{}/s", rate(s.per_sec()));
            }));
        }
        Progress { bar }
    }

    /// Sets the total to `total` and the position to `pos`.
    pub fn set(&self, pos: u64, total: u64) {
        self.bar.set_length(total);
        self.bar.set_position(pos);
    }

    /// Advances by `n`.
    pub fn inc(&self, n: u64) {
        self.bar.inc(n);
    }

    /// Prints `line` to stderr above the bar (plainly when there is none).
    pub fn println(&self, line: &str) {
        if self.bar.is_hidden() {
            eprintln!("{line}");
        } else {
            self.bar.println(line);
        }
    }

    /// Shows `msg` after the counts (what is being measured).
    pub fn message(&self, msg: &str) {
        self.bar.set_message(msg.to_string());
    }

    /// Removes the bar.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

/// A thread drawing a [`Progress`] from a position it polls four times a
/// second (steps of a run in progress), so that whatever does the work
/// only publishes a counter. No thread unless stderr is a terminal.
pub struct Watch {
    thread: Option<std::thread::JoinHandle<()>>,
    done: std::sync::Arc<std::sync::atomic::AtomicBool>,
}

impl Watch {
    /// Starts a bar named `what` over `unit`s, fed by `poll` (position and
    /// total, `None` while unknown).
    pub fn start(what: &'static str, unit: &'static str, poll: impl Fn() -> Option<(u64, u64)> + Send + 'static) -> Self {
        let done = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
        let stop = done.clone();
        let thread = std::io::stderr().is_terminal().then(|| {
            std::thread::spawn(move || {
                let bar = Progress::new(what, 0, unit);
                while !stop.load(std::sync::atomic::Ordering::Relaxed) {
                    if let Some((pos, total)) = poll() {
                        bar.set(pos, total);
                    }
                    std::thread::park_timeout(std::time::Duration::from_millis(250));
                }
                bar.finish();
            })
        });
        Watch { thread, done }
    }

    /// Removes the bar and ends the thread.
    pub fn finish(self) {
        self.done.store(true, std::sync::atomic::Ordering::Relaxed);
        if let Some(t) = self.thread {
            t.thread().unpark();
            let _ = t.join();
        }
    }
}
