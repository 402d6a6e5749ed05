//! Shared helpers of the supervisor's tests: run a scenario text in
//! process and read its trace by column.

use supervisor::run::run_to_memory;
use supervisor::scenario::load;

/// A trace read back.
pub struct Trace {
    /// Column names.
    pub cols: Vec<String>,
    /// Rows.
    pub rows: Vec<Vec<f64>>,
    /// Per-joint metrics (not every test reads them).
    #[allow(dead_code)]
    pub metrics: Vec<supervisor::record::JointMetrics>,
}

impl Trace {
    /// A column by name.
    pub fn col(&self, name: &str) -> Vec<f64> {
        let i = self.cols.iter().position(|c| c == name).unwrap_or_else(|| panic!("no column {name}"));
        self.rows.iter().map(|r| r[i]).collect()
    }
}

/// Runs `text` with `sets` overrides in-process; panics unless the run is ok.
#[allow(dead_code)]
pub fn run_text(source: &str, text: &str, sets: &[String]) -> Trace {
    let loaded = load(source, text, sets).unwrap_or_else(|e| panic!("{e}"));
    let f = run_to_memory(&loaded, "test").unwrap();
    assert_eq!(f.outcome.status, supervisor::engine::Status::Ok, "{source}: {:?}", f.outcome.reason);
    let metrics = f.metrics;
    let text = String::from_utf8(f.trace).unwrap();
    let mut l = text.lines();
    let cols = l.next().unwrap().split(',').map(String::from).collect();
    let rows = l.map(|r| r.split(',').map(|v| v.parse().unwrap()).collect()).collect();
    Trace { cols, rows, metrics }
}

/// A run of any outcome: the finished run (trace bytes taken out) and its trace.
#[allow(dead_code)]
pub fn run_any(source: &str, text: &str, sets: &[String]) -> (supervisor::engine::Finished<Vec<u8>>, Trace) {
    let loaded = load(source, text, sets).unwrap_or_else(|e| panic!("{e}"));
    let mut f = run_to_memory(&loaded, "test").unwrap();
    let text = String::from_utf8(std::mem::take(&mut f.trace)).unwrap();
    let mut l = text.lines();
    let cols = l.next().unwrap().split(',').map(String::from).collect();
    let rows = l.map(|r| r.split(',').map(|v| v.parse().unwrap()).collect()).collect();
    (f, Trace { cols, rows, metrics: Vec::new() })
}
