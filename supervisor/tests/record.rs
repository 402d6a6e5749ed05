//! The trace writer: the background writer thread writes the same bytes as
//! the inline writer, loses no row when its queue is full, and reports a
//! failing file.

use std::io::Write;
use std::time::Duration;

use bus::{Actuation, Command, Estimate, Header, Sensors};
use supervisor::record::{Trace, TraceWriter};
use supervisor::run::run_to_memory;
use supervisor::scenario::load;

#[path = "../../tests/skip.rs"]
mod skip;

fn trace_with(path: &str, sets: &[&str]) -> Vec<u8> {
    let text = std::fs::read_to_string(path).unwrap();
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let loaded = load(path, &text, &sets).unwrap_or_else(|e| panic!("{e}"));
    let f = run_to_memory(&loaded, "writer").unwrap();
    assert_eq!(f.outcome.status, supervisor::engine::Status::Ok, "{path}: {:?}", f.outcome.reason);
    f.trace
}

#[test]
fn background_and_inline_writers_write_the_same_trace() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../configs/");
    for (f, extra) in [
        ("000-fnn-ppcm/fnn-ppcm.toml", "run.duration=3"),
        ("003-cafntsm-ftc/s2-cafntsm-ftc.toml", "run.duration=12"),
        ("examples/puma560-ctc.toml", "recording.every=7"),
    ] {
        let path = format!("{root}{f}");
        let bg = trace_with(&path, &[extra, "recording.writer=background"]);
        let inline = trace_with(&path, &[extra, "recording.writer=inline"]);
        assert!(bg.len() > 1000, "{f}: trace of {} bytes", bg.len());
        assert!(bg == inline, "{f}: the background trace differs from the inline one");
    }
}

fn step(k: u64) -> (Sensors, Estimate, Command, Actuation) {
    let h = Header::new(1, k, k as i64 * 1_000_000);
    let mut s = Sensors { h, dof: 2, ..Default::default() };
    s.q[0] = k as f64 * 1e-3;
    let e = Estimate { h, dof: 2, ..Default::default() };
    let c = Command { h, dof: 2, ..Default::default() };
    let a = Actuation { h, dof: 2, apply_at: h.t, ..Default::default() };
    (s, e, c, a)
}

/// A writer that stalls now and then, like a slow disk.
struct Slow(Vec<u8>);

impl Write for Slow {
    fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
        if self.0.len().is_multiple_of(97) {
            std::thread::sleep(Duration::from_micros(300));
        }
        self.0.extend_from_slice(b);
        Ok(b.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

#[test]
fn a_full_queue_makes_the_step_wait_and_loses_no_row() {
    let rows = 20_000u64;
    let mut t = Trace::new(Slow(Vec::new()), 2, &[], false, 1, TraceWriter::Background).unwrap();
    for k in 0..rows {
        let (s, e, c, a) = step(k);
        t.row(&s, &e, &c, &a, 0, 0).unwrap();
    }
    let (w, r) = t.finish();
    r.unwrap();
    let out = String::from_utf8(w.0).unwrap();
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len() as u64, rows + 1);
    for (k, l) in lines[1..].iter().enumerate() {
        let q1: f64 = l.split(',').nth(1).unwrap().parse().unwrap();
        assert_eq!(q1, k as f64 * 1e-3, "row {k}");
    }
}

#[test]
fn a_failing_trace_file_is_reported() {
    let full = match std::fs::OpenOptions::new().write(true).open("/dev/full") {
        Ok(f) => f,
        Err(e) => return skip::skip(&format!("cannot open /dev/full: {e}")),
    };
    // The header fits the BufWriter's buffer; a row or the final flush fails.
    let mut t = Trace::new(std::io::BufWriter::new(full), 2, &[], false, 1, TraceWriter::Background).unwrap();
    let mut failed = false;
    for k in 0..50_000 {
        let (s, e, c, a) = step(k);
        if t.row(&s, &e, &c, &a, 0, 0).is_err() {
            failed = true;
            break;
        }
    }
    failed |= t.finish().1.is_err();
    assert!(failed, "writing to /dev/full reported no error");
}
