//! `report.html` for one run directory, or an overlay comparison of
//! several: one self-contained file (the vendored uPlot, its licence and the
//! data inlined, opens offline) with zoomable, pannable figures: axis labels
//! with units, fault intervals shaded, tracking errors also on a log scale,
//! torque axes clipped to the bulk of the signal (the clipped peak stated),
//! a run that blew up plotted up to the blow-up.

use std::fmt::Write;
use std::path::Path;

use supervisor::engine::Status;
use supervisor::run::Summary;

/// A run directory read back.
pub struct RunData {
    /// Directory name.
    pub name: String,
    /// summary.json.
    pub summary: Summary,
    /// Trace columns.
    pub cols: Vec<String>,
    /// Trace columns' values (column-major).
    pub data: Vec<Vec<f64>>,
    /// `network.csv` of a run split over two hosts: per step k, the round
    /// trip and host B's part (µs). Empty for a single-host run.
    pub network: Vec<(f64, f64, f64)>,
}

impl RunData {
    /// Reads `dir`.
    pub fn read(dir: &Path) -> Result<Self, String> {
        let summary = Summary::read(dir)?;
        let trace = dir.join("trace.csv");
        let text = std::fs::read_to_string(&trace).map_err(|e| format!("{}: {e}", trace.display()))?;
        let mut run = Self::parse(dir.file_name().map_or("run".into(), |n| n.to_string_lossy().into_owned()), summary, &text);
        if run.summary.network.is_some() {
            let file = dir.join("network.csv");
            let text = std::fs::read_to_string(&file).map_err(|e| format!("{}: {e}", file.display()))?;
            run.network =
                network_rows(&text).map_err(|line| format!("{} line {line}: expected k,round_trip_ns,remote_ns", file.display()))?;
        }
        Ok(run)
    }

    /// From a summary and trace text.
    pub fn parse(name: String, summary: Summary, text: &str) -> Self {
        let mut lines = text.lines();
        let cols: Vec<String> = lines.next().unwrap_or("").split(',').map(String::from).collect();
        let mut data = vec![Vec::new(); cols.len()];
        for l in lines {
            for (i, v) in l.split(',').enumerate().take(cols.len()) {
                data[i].push(v.parse().unwrap_or(f64::NAN));
            }
        }
        RunData { name, summary, cols, data, network: Vec::new() }
    }

    /// A column by name.
    pub fn col(&self, name: &str) -> Option<&[f64]> {
        self.cols.iter().position(|c| c == name).map(|i| self.data[i].as_slice())
    }

    /// Joint count.
    pub fn dof(&self) -> usize {
        self.summary.dof
    }

    /// The controller's kind.
    pub fn controller(&self) -> String {
        self.summary.controller.clone()
    }

    /// Time intervals where any fault is active.
    pub fn fault_intervals(&self) -> Vec<(f64, f64)> {
        let (Some(t), Some(f)) = (self.col("t"), self.col("fault")) else { return Vec::new() };
        let mut out = Vec::new();
        let mut start = None;
        for k in 0..t.len() {
            match (f[k] != 0.0, start) {
                (true, None) => start = Some(t[k]),
                (false, Some(s)) => {
                    out.push((s, t[k]));
                    start = None;
                }
                _ => {}
            }
        }
        if let (Some(s), Some(&e)) = (start, t.last()) {
            out.push((s, e));
        }
        out
    }
}

/// Distinct line colours (no grey: a grey line would read as a grid line).
pub const PALETTE: [&str; 12] =
    ["#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22", "#393b79", "#637939", "#8c6d31"];

/// The colour of bounds and references drawn beside a signal.
const BOUND: &str = "#555555";

/// A run is taken to have blown up when a tracking error exceeds this
/// multiple of the problem's scale (see [`blow_up`]).
pub const BLOW_UP_FACTOR: f64 = 100.0;

/// A figure's y axis is clipped when the full range is more than this many
/// times the 1st–99th percentile band (padded by 10 %).
pub const CLIP_FACTOR: f64 = 3.0;

/// One table of data: an x column and named y columns of its length.
#[derive(Clone, Debug, Default)]
pub struct Table {
    /// x values (time, or latency buckets).
    pub x: Vec<f64>,
    /// Named y columns.
    pub cols: Vec<(String, Vec<f64>)>,
}

impl Table {
    fn get(&self, name: &str) -> Option<&[f64]> {
        self.cols.iter().find(|c| c.0 == name).map(|c| c.1.as_slice())
    }
}

/// One drawn line of a figure.
#[derive(Clone, Debug)]
pub struct Line {
    /// Index of its [`Table`].
    pub table: usize,
    /// Column of that table.
    pub col: String,
    /// Legend label.
    pub label: String,
    /// CSS colour.
    pub colour: &'static str,
    /// Dashed (bounds, references).
    pub dash: bool,
    /// Drawn negated (the lower of symmetric bounds).
    pub neg: bool,
}

/// A figure of the report.
#[derive(Clone, Debug, Default)]
pub struct Figure {
    /// Title.
    pub title: String,
    /// x-axis label with unit.
    pub x_label: String,
    /// y-axis label with unit.
    pub y_label: String,
    /// Lines.
    pub lines: Vec<Line>,
    /// Plots |y| on a log10 axis.
    pub log_y: bool,
    /// A log2 x axis (the latency histogram).
    pub log2_x: bool,
    /// Bars instead of lines.
    pub bars: bool,
    /// y range of the unzoomed view (None: from the data).
    pub y_range: Option<[f64; 2]>,
    /// x range of the unzoomed view (None: the data's).
    pub x_range: Option<[f64; 2]>,
    /// A note shown under the title (what was clipped).
    pub note: Option<String>,
    /// Shaded x intervals (faults).
    pub shade: Vec<(f64, f64)>,
}

/// The y range of a figure on a linear axis.
#[derive(Clone, Debug, PartialEq)]
pub struct YRange {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
    /// When clipped: the clipped peak (x, y), the value farthest outside.
    pub clipped: Option<(f64, f64)>,
}

/// The y range of points (x, y): their full range, or, when a few outliers
/// (the t = 0 torque spike) make it more than [`CLIP_FACTOR`] times the
/// 1st–99th percentile band padded by 10 % on each side, the range of the
/// points within one band width of that band (+2 %), with the peak farthest
/// outside it. None without finite points.
pub fn robust_range(points: &[(f64, f64)]) -> Option<YRange> {
    let mut v: Vec<f64> = points.iter().map(|p| p.1).filter(|y| y.is_finite()).collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let q = |p: f64| v[((v.len() - 1) as f64 * p).round() as usize];
    let (min, max) = (v[0], v[v.len() - 1]);
    let (q1, q99) = (q(0.01), q(0.99));
    let band = if q99 > q1 { q99 - q1 } else { q99.abs().max(1e-12) };
    let (lo, hi) = (q1 - 0.1 * band, q99 + 0.1 * band);
    if max - min <= CLIP_FACTOR * (hi - lo) {
        return Some(YRange { lo: min, hi: max, clipped: None });
    }
    // Keep whatever lies within one band width of the band (a real transient);
    // cut only what is farther out (the spike, the blow-up).
    let w = hi - lo;
    let lo = v.iter().copied().find(|&y| y >= lo - w).unwrap_or(lo) - 0.02 * w;
    let hi = v.iter().rev().copied().find(|&y| y <= hi + w).unwrap_or(hi) + 0.02 * w;
    let outside = |y: f64| {
        if y > hi {
            y - hi
        } else if y < lo {
            lo - y
        } else {
            0.0
        }
    };
    let peak = points.iter().copied().filter(|p| p.1.is_finite()).max_by(|a, b| outside(a.1).total_cmp(&outside(b.1)));
    Some(YRange { lo, hi, clipped: peak })
}

/// A log10 axis range for |y| of points: from the 0.1 % quantile of the
/// positive magnitudes (so that a single exact zero crossing does not stretch
/// the axis over 15 decades) to the maximum, both rounded out to decades.
pub fn log_range(points: &[(f64, f64)]) -> Option<[f64; 2]> {
    let mut v: Vec<f64> = points.iter().map(|p| p.1.abs()).filter(|y| y.is_finite() && *y > 0.0).collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let lo = v[((v.len() - 1) as f64 * 0.001).round() as usize];
    let hi = v[v.len() - 1];
    let (a, b) = (lo.log10().floor(), hi.log10().ceil());
    Some([10f64.powf(a), 10f64.powf(if b > a { b } else { a + 1.0 })])
}

/// Where a run blew up: the index of the first sample at which a tracking
/// error is not finite or exceeds [`BLOW_UP_FACTOR`] × the problem's scale
/// (the largest of 1 rad, the initial errors and the references' ranges).
/// Figures end before it: a run that left every physical scale is not
/// plotted on an axis of 1e133.
pub fn blow_up(r: &RunData) -> Option<usize> {
    let n = r.dof();
    let errors: Vec<&[f64]> = (1..=n).filter_map(|j| r.col(&format!("e{j}"))).collect();
    let refs: Vec<&[f64]> = (1..=n).filter_map(|j| r.col(&format!("qref{j}"))).collect();
    blow_up_of(&errors, &refs)
}

/// [`blow_up`] of error and reference columns.
pub fn blow_up_of(errors: &[&[f64]], refs: &[&[f64]]) -> Option<usize> {
    let mut scale: f64 = 1.0;
    for e in errors {
        scale = scale.max(e.first().map_or(0.0, |v| v.abs()));
    }
    for q in refs {
        let (lo, hi) = q.iter().fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
        if hi >= lo {
            scale = scale.max(hi - lo);
        }
    }
    let limit = BLOW_UP_FACTOR * scale;
    let len = errors.iter().map(|e| e.len()).min().unwrap_or(0);
    (0..len).find(|&k| errors.iter().any(|e| !(e[k].abs() <= limit)))
}

/// A report's tables and figures, before they are written as HTML.
#[derive(Clone, Debug, Default)]
pub struct Doc {
    /// Data tables.
    pub tables: Vec<Table>,
    /// Figures.
    pub figs: Vec<Figure>,
    /// Notes shown above the figures.
    pub notes: Vec<String>,
}

/// A run's time table: `t` and the columns asked for (missing ones left
/// out), cut before `end`.
fn run_table(r: &RunData, cols: &[String], end: usize) -> Table {
    let t = r.col("t").unwrap_or(&[]);
    let end = end.min(t.len());
    let mut out = Table { x: t[..end].to_vec(), cols: Vec::new() };
    for c in cols {
        if out.get(c).is_some() {
            continue;
        }
        if let Some(v) = r.col(c) {
            out.cols.push((c.clone(), v[..end].to_vec()));
        } else if let Some(j) = c.strip_prefix("dqhat_err") {
            // Observer error q̇ − q̂̇, derived.
            if let (Some(a), Some(b)) = (r.col(&format!("qd{j}")), r.col(&format!("qdhat{j}"))) {
                out.cols.push((c.clone(), (0..end).map(|k| a[k] - b[k]).collect()));
            }
        }
    }
    out
}

impl Doc {
    fn points(&self, lines: &[Line]) -> Vec<(f64, f64)> {
        let mut p = Vec::new();
        for l in lines {
            let t = &self.tables[l.table];
            if let Some(y) = t.get(&l.col) {
                p.extend(t.x.iter().zip(y).map(|(&x, &y)| (x, if l.neg { -y } else { y })));
            }
        }
        p
    }

    /// Adds a time figure of `lines` (those whose column exists), its y range
    /// clipped by [`robust_range`] when `clip`, on a log scale when `log`.
    #[allow(clippy::too_many_arguments)]
    fn time_fig(&mut self, title: String, y_label: &str, lines: Vec<Line>, shade: &[(f64, f64)], clip: bool, log: bool, unit: &str) {
        let lines: Vec<Line> = lines.into_iter().filter(|l| self.tables[l.table].get(&l.col).is_some()).collect();
        if lines.is_empty() {
            return;
        }
        let pts = self.points(&lines);
        let mut fig =
            Figure { title, x_label: "t (s)".into(), y_label: y_label.into(), shade: shade.to_vec(), log_y: log, ..Default::default() };
        if log {
            fig.y_range = log_range(&pts);
        } else if clip && let Some(YRange { lo, hi, clipped: Some((x, y)) }) = robust_range(&pts) {
            let who = lines
                .iter()
                .find(|l| {
                    let t = &self.tables[l.table];
                    t.get(&l.col).is_some_and(|c| t.x.iter().zip(c).any(|(&a, &b)| a == x && (if l.neg { -b } else { b }) == y))
                })
                .map_or(String::new(), |l| format!("{} ", l.label));
            fig.y_range = Some([lo, hi]);
            fig.note = Some(format!(
                "y axis clipped to [{}, {}] {unit} (the bulk of the signal); peak {who}= {} {unit} at t = {} s is off the axis. Zoom or scroll out to see it.",
                num(lo),
                num(hi),
                num(y),
                num(x)
            ));
        }
        fig.lines = lines;
        self.figs.push(fig);
    }
}

/// The figures of one run.
pub fn run_doc(r: &RunData) -> Doc {
    let n = r.dof();
    let mut doc = Doc::default();
    let end = blow_up(r);
    let t = r.col("t").unwrap_or(&[]);
    if let Some(k) = end {
        let e = (1..=n).filter_map(|j| r.col(&format!("e{j}")).map(|c| c[k].abs())).fold(0.0, f64::max);
        doc.notes.push(format!(
            "The tracking error reached {} rad at t = {} s (beyond {BLOW_UP_FACTOR} × the problem's scale): every figure ends at t = {} s, the last sample before.",
            num(e),
            num(t[k]),
            num(if k > 0 { t[k - 1] } else { t[0] })
        ));
    }
    let aux: Vec<String> = r
        .cols
        .iter()
        .skip_while(|c| !c.starts_with("s1"))
        .skip(n)
        .take_while(|c| *c != "fault")
        .filter(|c| !c.starts_with('P'))
        .cloned()
        .collect();
    let mut cols = Vec::new();
    for j in 1..=n {
        for c in ["q", "qref", "e", "P", "tau_cmd", "dqhat_err"] {
            cols.push(format!("{c}{j}"));
        }
    }
    cols.extend(aux.iter().cloned());
    doc.tables.push(run_table(r, &cols, end.map_or(usize::MAX, |k| k.max(1))));
    let shade = r.fault_intervals();
    let line = |col: String, label: String, colour: &'static str, dash: bool, neg: bool| Line { table: 0, col, label, colour, dash, neg };
    let c = |j: usize| PALETTE[(j - 1) % PALETTE.len()];
    let joints = |f: &dyn Fn(usize) -> Vec<Line>| (1..=n).flat_map(f).collect::<Vec<_>>();
    doc.time_fig(
        "Joint positions q (solid) and references q_d (dashed)".into(),
        "angle (rad)",
        joints(&|j| {
            vec![
                line(format!("q{j}"), format!("q{j}"), c(j), false, false),
                line(format!("qref{j}"), format!("qref{j}"), c(j), true, false),
            ]
        }),
        &shade,
        false,
        false,
        "rad",
    );
    doc.time_fig(
        "Tracking error magnitude |e| on a log scale: transient and steady state".into(),
        "|error| (rad)",
        joints(&|j| vec![line(format!("e{j}"), format!("|e{j}|"), c(j), false, false)]),
        &shade,
        false,
        true,
        "rad",
    );
    for j in 1..=n {
        let mut lines = vec![line(format!("e{j}"), format!("e{j}"), c(j), false, false)];
        let bounded = doc.tables[0].get(&format!("P{j}")).is_some();
        if bounded {
            lines.push(line(format!("P{j}"), format!("+P{j} (in force)"), BOUND, true, false));
            lines.push(line(format!("P{j}"), format!("−P{j} (in force)"), BOUND, true, true));
        }
        let title = if bounded { format!("Joint {j} error with the prescribed bounds ±P") } else { format!("Joint {j} tracking error") };
        doc.time_fig(title, "error (rad)", lines, &shade, false, false, "rad");
        if bounded {
            // The transient, where the bounds matter (docs/papers/000.md Figs. 5–7 assess 0–2 s).
            if let Some(f) = doc.figs.last() {
                let mut z = f.clone();
                z.title = format!("Joint {j} error and bounds, transient 0–2 s");
                z.x_range = Some([t.first().copied().unwrap_or(0.0), 2.0]);
                doc.figs.push(z);
            }
        }
    }
    doc.time_fig(
        "Commanded torques".into(),
        "torque (N·m)",
        joints(&|j| vec![line(format!("tau_cmd{j}"), format!("tau_cmd{j}"), c(j), false, false)]),
        &shade,
        true,
        false,
        "N·m",
    );
    if r.summary.observer != "pass_through" {
        doc.time_fig(
            "Observer velocity error q̇ − q̂̇".into(),
            "velocity error (rad/s)",
            joints(&|j| vec![line(format!("dqhat_err{j}"), format!("joint {j}"), c(j), false, false)]),
            &shade,
            true,
            false,
            "rad/s",
        );
    }
    if !aux.is_empty() {
        let lines = aux.iter().enumerate().map(|(i, a)| line(a.clone(), a.clone(), PALETTE[i % PALETTE.len()], false, false)).collect();
        doc.time_fig("Adaptive estimates and diagnostics".into(), "value (law units)", lines, &shade, true, false, "");
    }
    doc
}

/// A number for a note: 4 significant digits, times at the step's resolution.
fn num(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    if v.abs() >= 1e5 || v.abs() < 1e-3 {
        format!("{v:.3e}")
    } else {
        let s = format!("{:.*}", (3 - v.abs().log10().floor() as i32).max(0) as usize, v);
        if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s }
    }
}

/// A number for the data: 7 significant digits, null when not finite.
fn data_num(out: &mut String, v: f64) {
    if !v.is_finite() {
        out.push_str("null");
    } else if v == 0.0 {
        out.push('0');
    } else {
        let r: f64 = format!("{v:.6e}").parse().unwrap_or(v);
        if (1e-4..1e7).contains(&r.abs()) {
            let _ = write!(out, "{r}");
        } else {
            let _ = write!(out, "{r:e}");
        }
    }
}

fn json_str(s: &str) -> String {
    serde_json::to_string(s).unwrap_or_default()
}

/// The figures' data as JSON (`</` escaped: it sits in a script element).
pub fn doc_json(doc: &Doc) -> String {
    let mut s = String::from("{\"tables\":[");
    for (i, t) in doc.tables.iter().enumerate() {
        s.push_str(if i > 0 { ",{\"x\":[" } else { "{\"x\":[" });
        for (k, &v) in t.x.iter().enumerate() {
            if k > 0 {
                s.push(',');
            }
            data_num(&mut s, v);
        }
        s.push_str("],\"cols\":{");
        for (c, (name, v)) in t.cols.iter().enumerate() {
            let _ = write!(s, "{}{}:[", if c > 0 { "," } else { "" }, json_str(name));
            for (k, &y) in v.iter().enumerate() {
                if k > 0 {
                    s.push(',');
                }
                data_num(&mut s, y);
            }
            s.push(']');
        }
        s.push_str("}}");
    }
    s.push_str("],\"figs\":[");
    for (i, f) in doc.figs.iter().enumerate() {
        let lines: Vec<serde_json::Value> = f
            .lines
            .iter()
            .map(
                |l| serde_json::json!({"table": l.table, "col": l.col, "label": l.label, "colour": l.colour, "dash": l.dash, "neg": l.neg}),
            )
            .collect();
        let fin = |r: Option<[f64; 2]>| r.filter(|r| r[0].is_finite() && r[1].is_finite() && r[1] > r[0]);
        let v = serde_json::json!({
            "x_label": f.x_label, "y_label": f.y_label, "lines": lines, "log_y": f.log_y, "log2_x": f.log2_x,
            "bars": f.bars, "y_range": fin(f.y_range), "x_range": fin(f.x_range), "shade": f.shade,
        });
        let _ = write!(s, "{}{v}", if i > 0 { "," } else { "" });
    }
    s.push_str("]}");
    s.replace("</", "<\\/")
}

/// The figures' HTML: one container per figure, filled by the page script.
fn figures_html(doc: &Doc) -> String {
    let mut h = String::new();
    for n in &doc.notes {
        let _ = write!(h, "<p class=\"warn\">{}</p>", esc(n));
    }
    h += "<p class=\"help\">Zoom: drag across a figure (time), or scroll the wheel over it (time; with Alt: the y axis). Pan: Shift+drag, or drag with the middle button. Double-click: the whole run again. <label><input type=\"checkbox\" id=\"cosim-link\" checked> zoom every time figure together</label></p>";
    for (i, f) in doc.figs.iter().enumerate() {
        let _ = write!(h, "<div class=\"fig\" id=\"fig{i}\"><div class=\"fig-title\">{}</div>", esc(&f.title));
        if let Some(n) = &f.note {
            let _ = write!(h, "<div class=\"fig-note\">{}</div>", esc(n));
        }
        h += "<div class=\"plot\"></div></div>";
    }
    h
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

/// A run's status with its reason, and its warnings (summary.json
/// `status`, `reason`, `warnings`), whatever the status's name; `named`
/// prefixes the run's name (a comparison).
fn outcome_html(r: &RunData, named: bool) -> String {
    let s = &r.summary;
    let status = s.status.as_str();
    let class = if s.status == Status::Ok { "status" } else { "status warn" };
    let who = if named { format!("{}: ", esc(&r.name)) } else { String::new() };
    let mut h = format!("<p class=\"{class}\" data-status=\"{}\">{who}status <b>{}</b>", esc(status), esc(status));
    if let Some(why) = &s.reason {
        let _ = write!(h, ": <span class=\"reason\">{}</span>", esc(why));
    }
    h += "</p>";
    if s.safety.events > 0 {
        let policy = serde_json::to_value(s.safety.policy).ok().and_then(|v| v.as_str().map(String::from)).unwrap_or_default();
        let _ = write!(
            h,
            "<p class=\"warn\">{who}{} steps with a safety event (a torque clipped or switched off, a non-finite command, a state limit: the trace's <code>safety</code> column), the first at step {}, policy {policy}.</p>",
            s.safety.events,
            s.safety.first_step.map_or("?".into(), |k| k.to_string())
        );
    }
    if !s.warnings.is_empty() {
        let _ = write!(
            h,
            "<div class=\"warnings warn\">{who}{} warning{}:<ul>",
            s.warnings.len(),
            if s.warnings.len() == 1 { "" } else { "s" }
        );
        for w in &s.warnings {
            let _ = write!(h, "<li>{}</li>", esc(w));
        }
        h += "</ul></div>";
    }
    h
}

fn metrics_table(runs: &[&RunData]) -> String {
    let mut h = String::from(
        "<table><tr><th>run</th><th>controller</th><th>status</th><th>joint</th><th>RMSE (rad)</th><th>max |e| (rad)</th><th>settling (s)</th><th>RMS τ cmd (N·m)</th><th>max |τ| cmd (N·m)</th><th>chattering cmd (N·m/s)</th><th>max |τ| applied (N·m)</th></tr>",
    );
    for r in runs {
        for (j, m) in r.summary.metrics.iter().enumerate() {
            let f = |k: &str| m.get(k).filter(|v| !v.is_nan()).map_or("–".into(), |v| format!("{v:.4e}"));
            let _ = write!(
                h,
                "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
                esc(&r.name),
                esc(&r.controller()),
                esc(r.summary.status.as_str()),
                j + 1,
                f("rmse"),
                f("max_abs_error"),
                m.settling_time.label(),
                f("rms_torque_cmd"),
                f("max_abs_torque_cmd"),
                f("chattering_cmd"),
                f("max_abs_torque_act")
            );
        }
    }
    h + "</table>"
}

const STYLE: &str = "body{font-family:sans-serif;margin:1em 1.5em}table{border-collapse:collapse;font-size:13px}td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}h2{margin-top:1.5em}.fig{margin:1em 0 1.5em;width:100%}.fig-title{font-size:15px;font-weight:bold;text-align:center}.fig-note{font-size:13px;color:#a00;text-align:center}.warn{color:#a00;font-weight:bold}.help{font-size:13px;color:#444}.u-legend{text-align:left}.u-legend .u-series>*{white-space:normal}";

/// The vendored plotting library (analysis/vendor/uplot, MIT).
const UPLOT_JS: &str = include_str!("../vendor/uplot/uPlot.iife.min.js");
const UPLOT_CSS: &str = include_str!("../vendor/uplot/uPlot.min.css");
const UPLOT_LICENSE: &str = include_str!("../vendor/uplot/LICENSE");
/// The page script that draws [`Doc`]'s figures with uPlot.
const REPORT_JS: &str = include_str!("report.js");

/// A whole HTML page with `body` and, when given, the figures of `doc`.
pub fn page(title: &str, body: &str, doc: Option<&Doc>) -> String {
    let title = esc(title);
    let mut h = format!("<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>{title}</title><style>{STYLE}</style>");
    if doc.is_some() {
        let _ = write!(h, "<style>{UPLOT_CSS}</style>");
    }
    let _ = write!(h, "</head><body><h1>{title}</h1>{body}");
    if let Some(doc) = doc {
        h += &figures_html(doc);
        let licence = UPLOT_LICENSE.replace("*/", "* /");
        let _ = write!(
            h,
            "<script type=\"application/json\" id=\"cosim-data\">{}</script><script>/* uPlot, vendored from analysis/vendor/uplot:\n{licence}*/\n{UPLOT_JS}</script><script>{REPORT_JS}</script>",
            doc_json(doc)
        );
    }
    h + "</body></html>"
}

/// The rows of `network.csv` (`k,round_trip_ns,remote_ns`) as (k, round
/// trip µs, host B's part µs); the 1-based line of a malformed row.
fn network_rows(text: &str) -> Result<Vec<(f64, f64, f64)>, usize> {
    text.lines()
        .enumerate()
        .skip(1)
        .map(|(i, l)| {
            let f: Vec<u64> = l.split(',').map(str::parse).collect::<Result<_, _>>().map_err(|_| i + 1)?;
            match f[..] {
                [k, rt, remote] => Ok((k as f64, rt as f64 * 1e-3, remote as f64 * 1e-3)),
                _ => Err(i + 1),
            }
        })
        .collect()
}

/// A split run's network timing: the percentiles of `summary.json`.
fn network_table(r: &RunData) -> String {
    let Some(n) = &r.summary.network else { return String::new() };
    let mut h = format!(
        "<h2>Network</h2><p>{} steps across the network to {} (endpoint {}); per step in <code>{}</code>.</p>\
         <table><tr><th>µs</th><th>p50</th><th>p90</th><th>p99</th><th>max</th></tr>",
        n.steps,
        esc(&n.host),
        esc(&n.endpoint),
        esc(&n.file)
    );
    for (what, p) in [("round trip (host A's clock)", &n.round_trip), ("host B's part (its clock)", &n.remote), ("network", &n.network)] {
        let _ = write!(
            h,
            "<tr><td>{what}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            num(p.p50_us),
            num(p.p90_us),
            num(p.p99_us),
            num(p.max_us)
        );
    }
    h + "</table>"
}

/// A split run's round trip and network part per step, from `network.csv`.
fn network_fig(doc: &mut Doc, r: &RunData) {
    if let (Some(n), false) = (&r.summary.network, r.network.is_empty()) {
        // t = kT, with T from the run's simulated time (steps 0..n−1).
        let period = r.summary.sim_time_s / (r.summary.steps.max(2) - 1) as f64;
        let x = r.network.iter().map(|v| v.0 * period).collect();
        let rt = r.network.iter().map(|v| v.1).collect();
        let net = r.network.iter().map(|v| v.1 - v.2).collect();
        doc.tables.push(Table { x, cols: vec![("round trip".into(), rt), ("network".into(), net)] });
        let line =
            |col: &str, colour| Line { table: doc.tables.len() - 1, col: col.into(), label: col.into(), colour, dash: false, neg: false };
        doc.figs.push(Figure {
            title: format!("Network time per step (to {})", n.host),
            x_label: "t (s)".into(),
            y_label: "µs".into(),
            lines: vec![line("round trip", PALETTE[0]), line("network", PALETTE[1])],
            log_y: true,
            ..Default::default()
        });
    }
}

/// The end-to-end latency histogram of a real-time run: log2 buckets on a
/// log2 axis, counts on a log axis.
fn latency_fig(doc: &mut Doc, rt: &supervisor::realtime::RealtimeReport) {
    let (x, y): (Vec<f64>, Vec<f64>) =
        rt.end_to_end_histogram_us.iter().map(|&(us, n)| (us as f64, if n > 0 { n as f64 } else { f64::NAN })).unzip();
    if x.is_empty() {
        return;
    }
    doc.tables.push(Table { x, cols: vec![("steps".into(), y)] });
    doc.figs.push(Figure {
        title: format!("Real-time end-to-end latency (release → actuation), {} deadline misses", rt.deadline_misses),
        x_label: "latency bucket upper bound (µs, log2 buckets)".into(),
        y_label: "steps".into(),
        lines: vec![Line {
            table: doc.tables.len() - 1,
            col: "steps".into(),
            label: "steps per bucket".into(),
            colour: PALETTE[0],
            dash: false,
            neg: false,
        }],
        log_y: true,
        log2_x: true,
        bars: true,
        ..Default::default()
    });
}

/// The report of one run.
pub fn single(r: &RunData) -> String {
    let s = &r.summary;
    let mut body = format!(
        "<p>scenario <b>{}</b>, controller <b>{}</b>, observer <b>{}</b>, engine {}, {} steps, {:.3} s wall.</p>",
        esc(&s.scenario),
        esc(&r.controller()),
        esc(&s.observer),
        match s.engine {
            supervisor::run::Engine::InProcess => "in-process",
            supervisor::run::Engine::Distributed => "distributed",
        },
        s.steps,
        s.wall_time_s
    );
    body += &outcome_html(r, false);
    body += &metrics_table(&[r]);
    if !s.faults.is_empty() {
        body += "<h2>Faults</h2><ul>";
        for e in &s.faults {
            let source = match e.source {
                supervisor::run::FaultSource::Scenario => "scenario",
                supervisor::run::FaultSource::Live => "live",
            };
            let _ = write!(
                body,
                "<li>{} ({source}) from {} s{}</li>",
                esc(&e.what),
                e.start,
                e.end.map_or(String::new(), |v| format!(" to {v} s"))
            );
        }
        body += "</ul>";
    }
    body += &network_table(r);
    body += "<h2>Figures</h2>";
    let mut doc = Doc::default();
    if let Some(rt) = &s.realtime {
        latency_fig(&mut doc, rt);
    }
    let run = run_doc(r);
    let base = doc.tables.len();
    doc.notes = run.notes;
    doc.tables.extend(run.tables);
    doc.figs.extend(run.figs.into_iter().map(|mut f| {
        f.lines.iter_mut().for_each(|l| l.table += base);
        f
    }));
    network_fig(&mut doc, r);
    page(&format!("cosim run {}", r.name), &body, Some(&doc))
}

/// Writes `dir/report.html` at the end of `cosim run`, after the trace and
/// the summary, which it only reads: atomically (a temporary file renamed),
/// so a failure leaves no partial page, and a failure is a warning, never a
/// failed run. Nothing when the run could not write its own files
/// (`summary.output`: a full disk), whose error says what was kept.
pub fn write_after_run(dir: &Path, summary: &Summary) {
    if summary.output.is_some() {
        return;
    }
    let path = dir.join("report.html");
    let written = RunData::read(dir)
        .and_then(|r| supervisor::run::write_atomic(&path, single(&r).as_bytes()).map_err(|e| format!("{}: {e}", path.display())));
    if let Err(e) = written {
        tracing::warn!("report.html not written ({e}); the run's files are complete: `cosim report {}` retries", dir.display());
    }
}

/// The legend label of each run of a comparison: the run's name, with its
/// controller when the name does not already say it.
fn labels(runs: &[&RunData]) -> Vec<String> {
    runs.iter()
        .map(|r| {
            let c = r.controller();
            if r.name == c || r.name.contains(&c) { r.name.clone() } else { format!("{c} ({})", r.name) }
        })
        .collect()
}

/// The overlay comparison of several runs: one colour per run, the same in
/// every figure.
pub fn comparison(title: &str, runs: &[&RunData], intro: &str) -> String {
    let n = runs.iter().map(|r| r.dof()).max().unwrap_or(0);
    let names = labels(runs);
    let shade = runs.first().map_or(Vec::new(), |r| r.fault_intervals());
    let mut doc = Doc::default();
    let mut cols = Vec::new();
    for j in 1..=n {
        cols.push(format!("e{j}"));
        cols.push(format!("tau_cmd{j}"));
    }
    for (i, r) in runs.iter().enumerate() {
        let end = blow_up(r);
        if let Some(k) = end {
            let t = r.col("t").unwrap_or(&[]);
            doc.notes.push(format!(
                "{}: the tracking error left {BLOW_UP_FACTOR} × the problem's scale at t = {} s; its lines end there.",
                names[i],
                num(t[k])
            ));
        }
        doc.tables.push(run_table(r, &cols, end.map_or(usize::MAX, |k| k.max(1))));
    }
    let lines = |col: &str, abs: bool| -> Vec<Line> {
        (0..runs.len())
            .map(|i| Line {
                table: i,
                col: col.to_string(),
                label: if abs { format!("|e| {}", names[i]) } else { names[i].clone() },
                colour: PALETTE[i % PALETTE.len()],
                dash: i >= PALETTE.len(),
                neg: false,
            })
            .collect()
    };
    for j in 1..=n {
        // Clipped (the peak stated) when one run's errors dwarf the others' (a blow-up).
        doc.time_fig(format!("Joint {j} tracking error"), "error (rad)", lines(&format!("e{j}"), false), &shade, true, false, "rad");
        doc.time_fig(
            format!("Joint {j} tracking error magnitude |e{j}|, log scale"),
            "|error| (rad)",
            lines(&format!("e{j}"), true),
            &shade,
            false,
            true,
            "rad",
        );
    }
    for j in 1..=n {
        doc.time_fig(
            format!("Joint {j} commanded torque"),
            "torque (N·m)",
            lines(&format!("tau_cmd{j}"), false),
            &shade,
            true,
            false,
            "N·m",
        );
    }
    let outcomes: String =
        runs.iter().filter(|r| r.summary.status != Status::Ok || !r.summary.warnings.is_empty()).map(|r| outcome_html(r, true)).collect();
    let body = format!("{intro}{outcomes}<h2>Metrics</h2>{}<h2>Figures</h2>", metrics_table(runs));
    page(title, &body, Some(&doc))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sine(n: usize) -> Vec<(f64, f64)> {
        (0..n).map(|k| (k as f64 * 1e-3, (k as f64 * 1e-3 * 2.0 * std::f64::consts::PI).sin())).collect()
    }

    #[test]
    fn a_start_spike_is_clipped_and_named() {
        // A unit sine over 10 periods with a 500 N·m spike in its first 5 samples:
        // the band is the sine's ±1 (its 1st/99th percentiles are ±cos(0.02π) ≈ ±0.998)
        // padded by 10 % of 2, about ±1.2, width 2.4; the sine lies within it, the spike far
        // outside: the range is ±1 + 2 % of 2.4 = ±1.048, the peak the spike.
        let mut p = sine(10_000);
        for (k, x) in p.iter_mut().enumerate().take(5) {
            x.1 = if k == 2 { 500.0 } else { 400.0 };
        }
        let r = robust_range(&p).unwrap();
        assert!((r.lo + 1.048).abs() < 0.002 && (r.hi - 1.048).abs() < 0.002, "{r:?}");
        assert_eq!(r.clipped, Some((0.002, 500.0)));
    }

    #[test]
    fn a_signal_without_outliers_keeps_its_full_range() {
        let p = sine(10_000);
        let r = robust_range(&p).unwrap();
        assert_eq!(r.clipped, None);
        assert!((r.lo + 1.0).abs() < 1e-6 && (r.hi - 1.0).abs() < 1e-6, "{r:?}");
        assert_eq!(robust_range(&[(0.0, f64::NAN)]), None);
    }

    #[test]
    fn the_log_range_spans_the_transient_and_the_steady_state() {
        // 0.3·e^(−5t) + 1e-3 over 10 s: from 1e-3 (steady state) to 0.301 (t = 0), in decades.
        let p: Vec<(f64, f64)> = (0..=10_000).map(|k| k as f64 * 1e-3).map(|t| (t, -(0.3 * (-5.0 * t).exp() + 1e-3))).collect();
        assert_eq!(log_range(&p), Some([1e-3, 1.0]));
        assert_eq!(log_range(&[(0.0, 0.0)]), None);
    }

    #[test]
    fn a_blow_up_is_found_where_the_error_leaves_the_problems_scale() {
        // Reference 1.5·sin(2t) over 3 s (a full period): range 3 rad, so the limit is 300 rad;
        // e = 1e-3·e^(20(t−1)) after t = 1 s crosses it at t = 1 + ln(3e5)/20 ≈ 1.6306 s.
        let dt = 1e-3;
        let t: Vec<f64> = (0..3000).map(|k| k as f64 * dt).collect();
        let e: Vec<f64> = t.iter().map(|&t| if t < 1.0 { 0.5 * (-t).exp() } else { 1e-3 * (20.0 * (t - 1.0)).exp() }).collect();
        let q: Vec<f64> = t.iter().map(|&t| 1.5 * (2.0 * t).sin()).collect();
        let expected = ((1.0 + 3e5f64.ln() / 20.0) / dt).ceil() as usize;
        let k = blow_up_of(&[&e], &[&q]).unwrap();
        assert!(k.abs_diff(expected) <= 1, "{k} vs {expected}");
        assert_eq!(blow_up_of(&[&e[..1000]], &[&q[..1000]]), None);
        assert_eq!(blow_up_of(&[&[0.1, f64::NAN]], &[]), Some(1));
    }

    #[test]
    fn data_numbers_are_json_with_seven_digits() {
        let mut s = String::new();
        for v in [0.0, 1.0 / 3.0, 1e-133, 88.463_000_000_000_01, -2.5e9, f64::INFINITY] {
            data_num(&mut s, v);
            s.push(',');
        }
        assert_eq!(s, "0,0.3333333,1e-133,88.463,-2.5e9,null,");
        let v: serde_json::Value = serde_json::from_str(&format!("[{}]", &s[..s.len() - 1])).unwrap();
        assert_eq!(v[3], 88.463);
    }
}
