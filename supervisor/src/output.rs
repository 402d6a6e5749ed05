//! The run's files on a full disk: a trace file that only ever holds whole
//! rows, and a summary whose space is reserved when the run starts, with a
//! fallback location when it still does not fit.

use std::fs;
use std::io::{self, Write};
use std::os::unix::fs::OpenOptionsExt;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use serde::{Deserialize, Serialize};

use crate::engine::Status;
use crate::run::{RunError, Summary, os_text, replace_file, write_atomic};

/// Bytes of `summary.json.tmp` written when a run starts, so that its
/// summary fits however full the disk gets (a summary of 12 joints with
/// faults and live commands takes a few KiB).
pub const SUMMARY_RESERVE: usize = 64 * 1024;

/// Trace bytes buffered between writes.
const BUFFER: usize = 1 << 16;

/// What a [`TraceFile`] has put on disk, shared with the run after the
/// writer is gone.
#[derive(Debug, Default)]
struct Kept {
    /// Complete lines in the file (the header and the rows).
    lines: u64,
    /// Why writing stopped: its kind and text.
    error: Option<(io::ErrorKind, String)>,
}

/// A handle on what a trace file kept.
#[derive(Clone, Debug)]
pub struct TraceKept {
    path: PathBuf,
    kept: Arc<Mutex<Kept>>,
}

impl TraceKept {
    /// The trace file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Complete rows in the file, the header not counted.
    pub fn rows(&self) -> u64 {
        self.lock().lines.saturating_sub(1)
    }

    /// Why the trace stopped being written, if it did.
    pub fn error(&self) -> Option<(io::ErrorKind, String)> {
        self.lock().error.clone()
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Kept> {
        self.kept.lock().unwrap_or_else(|e| e.into_inner())
    }
}

/// `trace.csv`, buffered, ending on a complete row whatever happens: when
/// a write fails (a full disk), the file is cut back to its last complete
/// line and every later write fails at once.
pub struct TraceFile {
    file: fs::File,
    buf: Vec<u8>,
    /// Bytes in the file.
    written: u64,
    /// Bytes in the file up to and with its last newline.
    complete: u64,
    /// Newlines in the file.
    lines: u64,
    failed: bool,
    kept: TraceKept,
}

impl TraceFile {
    /// Creates `path` anew (a file or link there is replaced) and the
    /// handle that tells what it kept.
    pub fn create(path: &Path) -> io::Result<(TraceFile, TraceKept)> {
        let kept = TraceKept { path: path.to_path_buf(), kept: Arc::default() };
        let file = replace_file(path)?;
        let t = TraceFile { file, buf: Vec::with_capacity(BUFFER), written: 0, complete: 0, lines: 0, failed: false, kept: kept.clone() };
        Ok((t, kept))
    }

    fn failed_before(&self) -> io::Error {
        let (kind, text) = self.kept.error().unwrap_or((io::ErrorKind::Other, "failed".into()));
        io::Error::new(kind, format!("{}: {text}", self.kept.path.display()))
    }

    /// Writes the buffer out; on failure cuts the file back to its last
    /// complete line.
    fn write_buf(&mut self) -> io::Result<()> {
        if self.failed {
            return Err(self.failed_before());
        }
        let mut done = 0;
        while done < self.buf.len() {
            match self.file.write(&self.buf[done..]) {
                Ok(0) => return Err(self.fail(io::Error::from(io::ErrorKind::WriteZero), done)),
                Ok(n) => done += n,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) => return Err(self.fail(e, done)),
            }
        }
        self.advance(self.buf.len());
        self.buf.clear();
        self.kept.lock().lines = self.lines;
        Ok(())
    }

    /// Accounts for the first `n` bytes of the buffer, now in the file.
    fn advance(&mut self, n: usize) {
        let part = &self.buf[..n];
        if let Some(last) = part.iter().rposition(|&b| b == b'\n') {
            self.complete = self.written + last as u64 + 1;
            self.lines += part.iter().filter(|&&b| b == b'\n').count() as u64;
        }
        self.written += n as u64;
    }

    /// `e` stopped the write after `done` bytes of the buffer: the file
    /// keeps its complete lines only.
    fn fail(&mut self, e: io::Error, done: usize) -> io::Error {
        self.advance(done);
        self.failed = true;
        self.buf.clear();
        let text = os_text(&e);
        let cut = self.file.set_len(self.complete);
        let mut kept = self.kept.lock();
        kept.lines = self.lines;
        kept.error = Some((e.kind(), text.clone()));
        if let Err(c) = cut {
            // Cannot happen on a local file system (shrinking needs no space).
            kept.error = Some((e.kind(), format!("{text}, and cutting it back to its last complete row failed: {}", os_text(&c))));
        }
        io::Error::new(e.kind(), format!("{}: {text}", self.kept.path.display()))
    }
}

impl Write for TraceFile {
    fn write(&mut self, b: &[u8]) -> io::Result<usize> {
        if self.failed {
            return Err(self.failed_before());
        }
        if !self.buf.is_empty() && self.buf.len() + b.len() > self.buf.capacity() {
            self.write_buf()?;
        }
        // A row is far shorter than the buffer (record::ROW): no growth.
        self.buf.extend_from_slice(b);
        Ok(b.len())
    }

    fn flush(&mut self) -> io::Result<()> {
        self.write_buf()?;
        self.file.flush()
    }
}

impl Drop for TraceFile {
    fn drop(&mut self) {
        if !self.failed && !self.buf.is_empty() {
            let _ = self.write_buf();
        }
    }
}

/// What of a run's output could not be written, and what was kept
/// (`summary.json`'s `output`; absent when everything was written).
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct OutputReport {
    /// Why the trace ends early: its path, the error, the step and what it
    /// keeps.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trace_error: Option<String>,
    /// Complete rows the trace keeps (the header not counted).
    pub trace_rows: u64,
    /// The step of the trace's last row.
    pub trace_last_step: Option<u64>,
    /// Why `summary.json` could not be written into the run directory.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub summary_error: Option<String>,
    /// Where this summary was written instead.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub summary_written_to: Option<PathBuf>,
}

/// Whether `kind` means that the file system is full (or the quota spent).
pub fn disk_full(kind: io::ErrorKind) -> bool {
    matches!(kind, io::ErrorKind::StorageFull | io::ErrorKind::QuotaExceeded)
}

/// Writes the summary of a run whose trace is `kept` (`every`: the
/// trace's `[recording] every`; `period`: the control period, ns; `last`:
/// the run's last step, [`crate::engine::step_count`]): a
/// trace that could not be completely written ends the run `aborted`,
/// naming the path, the step and the rows kept; the summary goes into the
/// run directory or, when it does not fit, to [`fallback_dir`]. Where it
/// was written.
pub fn write_summary(
    slot: SummarySlot,
    summary: &mut Summary,
    kept: &TraceKept,
    every: u32,
    period: i64,
    last: u64,
) -> Result<PathBuf, RunError> {
    note_trace(summary, kept, every, period, last);
    let (rows, last) = kept_rows(kept, every);
    slot.write(summary, |out| {
        out.trace_rows = rows;
        out.trace_last_step = last;
    })
}

/// The complete rows of `kept` and the step of the last one.
fn kept_rows(kept: &TraceKept, every: u32) -> (u64, Option<u64>) {
    let rows = kept.rows();
    (rows, rows.checked_sub(1).map(|r| r * every.max(1) as u64))
}

fn note_trace(summary: &mut Summary, kept: &TraceKept, every: u32, period: i64, last_step: u64) {
    let Some((kind, text)) = kept.error() else { return };
    let (rows, last) = kept_rows(kept, every);
    // The step whose row failed, or, when the last flush did, the last step.
    let at = summary.steps.min(last_step);
    let keeps = match last {
        Some(l) => format!("the trace keeps steps 0..={l} ({rows} rows)"),
        None => "the trace keeps no row".into(),
    };
    let what = format!("{}: {text} at step {at} (t = {} s); {keeps}", kept.path().display(), bus::secs_shown(at as i64 * period));
    let before = match (&summary.status, &summary.reason) {
        (Status::Ok, _) => None,
        (_, Some(r)) if r.starts_with(crate::engine::TRACE_FAILED) => None,
        (_, r) => r.clone(),
    };
    let lead = if disk_full(kind) { "disk full" } else { "the trace could not be written" };
    summary.status = Status::Aborted;
    summary.reason = Some(match before {
        Some(b) => format!("{lead}: {what} (the run had stopped: {b})"),
        None => format!("{lead}: {what}"),
    });
    summary.warnings.clear();
    let out = summary.output.get_or_insert_with(OutputReport::default);
    out.trace_error = Some(what);
    out.trace_rows = rows;
    out.trace_last_step = last;
}

/// Where a summary that does not fit into its run directory goes:
/// `$XDG_RUNTIME_DIR`, else the temporary directory.
pub fn fallback_dir() -> PathBuf {
    std::env::var_os("XDG_RUNTIME_DIR").map(PathBuf::from).filter(|d| d.is_absolute() && d.is_dir()).unwrap_or_else(std::env::temp_dir)
}

/// The space of a run's `summary.json`, reserved when the run starts
/// (`summary.json.tmp`, [`SUMMARY_RESERVE`] bytes, removed if the run
/// never writes its summary).
pub struct SummarySlot {
    dir: PathBuf,
    /// The reserved file, while it is.
    reserved: Option<PathBuf>,
}

impl SummarySlot {
    /// Reserves the space of `dir/summary.json`; a disk too full for it
    /// leaves nothing and is logged (the summary then falls back).
    pub fn reserve(dir: &Path) -> SummarySlot {
        let tmp = dir.join("summary.json.tmp");
        let reserved = match reserve(&tmp) {
            Ok(()) => Some(tmp),
            Err(e) => {
                let _ = fs::remove_file(&tmp);
                tracing::warn!(
                    "cannot reserve {SUMMARY_RESERVE} bytes for the summary ({}: {}); if it does not fit it goes to {}",
                    tmp.display(),
                    os_text(&e),
                    fallback_dir().display()
                );
                None
            }
        };
        SummarySlot { dir: dir.to_path_buf(), reserved }
    }

    /// Writes `summary` as `summary.json` into the run directory (into the
    /// reserved space), or, when it does not fit, into [`fallback_dir`]
    /// with `output` saying why (and what `kept` fills in); where it was
    /// written.
    fn write(mut self, summary: &mut Summary, kept: impl FnOnce(&mut OutputReport)) -> Result<PathBuf, RunError> {
        let path = self.dir.join("summary.json");
        let tmp = self.dir.join("summary.json.tmp");
        let placed = self.reserved.take().is_some();
        let e = match write_into(&tmp, placed, &path, &json(summary)?) {
            Ok(()) => return Ok(path),
            Err(e) => e,
        };
        // Never a partial summary.json.tmp left behind.
        let _ = fs::remove_file(&tmp);
        let dest = fallback_dir().join(format!("cosim-{}-summary.json", summary.run_id));
        tracing::warn!("{}: {}; writing the summary to {}", path.display(), os_text(&e), dest.display());
        let out = summary.output.get_or_insert_with(OutputReport::default);
        kept(out);
        out.summary_error = Some(format!("{}: {}", path.display(), os_text(&e)));
        out.summary_written_to = Some(dest.clone());
        write_atomic(&dest, &json(summary)?).map_err(RunError::file(&dest))?;
        Ok(dest)
    }
}

impl Drop for SummarySlot {
    fn drop(&mut self) {
        if let Some(tmp) = self.reserved.take() {
            let _ = fs::remove_file(tmp);
        }
    }
}

fn json(summary: &Summary) -> Result<Vec<u8>, RunError> {
    serde_json::to_vec_pretty(summary).map_err(|e| RunError::File { path: "summary.json".into(), source: io::Error::other(e) })
}

/// Writes the reservation: a note, then spaces.
fn reserve(tmp: &Path) -> io::Result<()> {
    let mut f = replace_file(tmp)?;
    let mut block = [b' '; 4096];
    let note = b"cosim: the space of summary.json, reserved while the run goes on";
    block[..note.len()].copy_from_slice(note);
    for _ in 0..SUMMARY_RESERVE / block.len() {
        f.write_all(&block)?;
        block[..note.len()].fill(b' ');
    }
    Ok(())
}

/// Writes `text` to `tmp` (over the reserved bytes when `reserved`, never
/// through a link) and renames it to `path`.
fn write_into(tmp: &Path, reserved: bool, path: &Path, text: &[u8]) -> io::Result<()> {
    let reopen = || fs::OpenOptions::new().write(true).custom_flags(libc::O_NOFOLLOW).open(tmp);
    let mut f = if reserved { reopen().or_else(|_| replace_file(tmp))? } else { replace_file(tmp)? };
    f.write_all(text)?;
    f.set_len(text.len() as u64)?;
    drop(f);
    fs::rename(tmp, path)
}
