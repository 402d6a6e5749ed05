//! `report.html` for one run directory, or an overlay comparison of
//! several: SVG figures inline (opens offline), axis labels with units, one
//! colour per controller, fault intervals shaded on every figure.

use std::fmt::Write;
use std::path::Path;

use supervisor::run::Summary;

use crate::svg::{Chart, Series};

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
}

impl RunData {
    /// Reads `dir`.
    pub fn read(dir: &Path) -> Result<Self, String> {
        let summary = Summary::read(dir)?;
        let trace = dir.join("trace.csv");
        let text = std::fs::read_to_string(&trace).map_err(|e| format!("{}: {e}", trace.display()))?;
        Ok(Self::parse(dir.file_name().map_or("run".into(), |n| n.to_string_lossy().into_owned()), summary, &text))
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
        RunData { name, summary, cols, data }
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

    fn series(&self, col: &str, name: &str, dashed: bool) -> Option<Series> {
        let t = self.col("t")?;
        let y = self.col(col)?;
        Some(Series { name: name.to_string(), points: t.iter().copied().zip(y.iter().copied()).collect(), dashed })
    }
}

fn chart(title: String, y: &str, series: Vec<Series>, shade: Vec<(f64, f64)>) -> String {
    Chart { title, x_label: "t (s)".into(), y_label: y.into(), series, log_y: false, shade }.svg(760.0, 360.0)
}

/// The figures of one run.
pub fn run_figures(r: &RunData) -> Vec<String> {
    let n = r.dof();
    let shade = r.fault_intervals();
    let mut figs = Vec::new();
    let joints = |f: &dyn Fn(usize) -> Vec<Series>| (1..=n).flat_map(f).collect::<Vec<_>>();
    figs.push(chart(
        "Joint positions q (solid) and references q_d (dashed)".into(),
        "angle (rad)",
        joints(&|j| {
            [r.series(&format!("q{j}"), &format!("q{j}"), false), r.series(&format!("qref{j}"), &format!("qref{j}"), true)]
                .into_iter()
                .flatten()
                .collect()
        }),
        shade.clone(),
    ));
    for j in 1..=n {
        let mut s: Vec<Series> = r.series(&format!("e{j}"), &format!("e{j}"), false).into_iter().collect();
        if let Some(p) = r.col(&format!("P{j}")) {
            let t = r.col("t").unwrap();
            s.push(Series { name: format!("+P{j} (in force)"), points: t.iter().copied().zip(p.iter().copied()).collect(), dashed: true });
            s.push(Series {
                name: format!("−P{j} (in force)"),
                points: t.iter().copied().zip(p.iter().map(|v| -v)).collect(),
                dashed: true,
            });
        }
        let bounded = s.len() > 1;
        let title = if bounded { format!("Joint {j} error with the prescribed bounds ±P") } else { format!("Joint {j} tracking error") };
        if bounded {
            // The transient, where the bounds matter (docs/papers/000.md Figs. 5–7 assess 0–2 s).
            let zoom: Vec<Series> =
                s.iter().map(|x| Series { points: x.points.iter().copied().filter(|p| p.0 <= 2.0).collect(), ..x.clone() }).collect();
            figs.push(chart(format!("Joint {j} error and bounds, transient 0–2 s"), "error (rad)", zoom, shade.clone()));
        }
        figs.push(chart(title, "error (rad)", s, shade.clone()));
    }
    figs.push(chart(
        "Commanded torques".into(),
        "torque (N·m)",
        joints(&|j| r.series(&format!("tau_cmd{j}"), &format!("tau_cmd{j}"), false).into_iter().collect()),
        shade.clone(),
    ));
    if r.summary.observer != "pass_through" {
        let t = r.col("t").unwrap_or(&[]);
        let s = joints(&|j| {
            let (Some(a), Some(b)) = (r.col(&format!("qd{j}")), r.col(&format!("qdhat{j}"))) else { return Vec::new() };
            vec![Series { name: format!("joint {j}"), points: (0..t.len()).map(|k| (t[k], a[k] - b[k])).collect(), dashed: false }]
        });
        figs.push(chart("Observer velocity error q̇ − q̂̇".into(), "velocity error (rad/s)", s, shade.clone()));
    }
    let aux: Vec<String> = r.cols.iter().skip_while(|c| !c.starts_with("s1")).skip(n).take_while(|c| *c != "fault").cloned().collect();
    if !aux.is_empty() {
        let s = aux.iter().filter(|c| !c.starts_with('P')).filter_map(|c| r.series(c, c, false)).collect();
        figs.push(chart("Adaptive estimates and diagnostics".into(), "value (law units)", s, shade));
    }
    figs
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
                r.name,
                r.controller(),
                r.summary.status.as_str(),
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

const STYLE: &str = "body{font-family:sans-serif;max-width:1100px;margin:1em auto;padding:0 1em}table{border-collapse:collapse;font-size:13px}td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}h2{margin-top:1.5em}.fig{margin:0.5em 0}";

/// A whole HTML page.
pub fn page(title: &str, body: &str) -> String {
    format!(
        "<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>{title}</title><style>{STYLE}</style></head><body><h1>{title}</h1>{body}</body></html>"
    )
}

/// The report of one run.
pub fn single(r: &RunData) -> String {
    let s = &r.summary;
    let mut body = format!(
        "<p>scenario <b>{}</b>, controller <b>{}</b>, observer <b>{}</b>, engine {}, status <b>{}</b>{}, {} steps, {:.3} s wall.</p>",
        s.scenario,
        r.controller(),
        s.observer,
        match s.engine {
            supervisor::run::Engine::InProcess => "in-process",
            supervisor::run::Engine::Distributed => "distributed",
        },
        s.status.as_str(),
        s.reason.as_ref().map_or(String::new(), |w| format!(" ({w})")),
        s.steps,
        s.wall_time_s
    );
    body += &metrics_table(&[r]);
    if !s.faults.is_empty() {
        body += "<h2>Faults</h2><ul>";
        for e in &s.faults {
            let source = match e.source {
                supervisor::run::FaultSource::Scenario => "scenario",
                supervisor::run::FaultSource::Live => "live",
            };
            let _ =
                write!(body, "<li>{} ({source}) from {} s{}</li>", e.what, e.start, e.end.map_or(String::new(), |v| format!(" to {v} s")));
        }
        body += "</ul>";
    }
    body += "<h2>Figures</h2>";
    if let Some(rt) = &s.realtime {
        let pts: Vec<(f64, f64)> = rt.end_to_end_histogram_us.iter().map(|&(us, n)| (us as f64, n as f64)).collect();
        let chart = Chart {
            title: format!("Real-time end-to-end latency (release → actuation), {} deadline misses", rt.deadline_misses),
            x_label: "latency bucket upper bound (µs, log2 buckets)".into(),
            y_label: "steps".into(),
            series: vec![Series { name: "steps per bucket".into(), points: pts, dashed: false }],
            log_y: false,
            shade: Vec::new(),
        };
        let _ = write!(body, "<div class=\"fig\">{}</div>", chart.svg(760.0, 360.0));
    }
    for f in run_figures(r) {
        let _ = write!(body, "<div class=\"fig\">{f}</div>");
    }
    page(&format!("cosim run {}", r.name), &body)
}

/// The overlay comparison of several runs.
pub fn comparison(title: &str, runs: &[&RunData], intro: &str) -> String {
    let n = runs.iter().map(|r| r.dof()).max().unwrap_or(0);
    let label = |r: &RunData| {
        if runs.iter().filter(|x| x.controller() == r.controller()).count() > 1 {
            format!("{} ({})", r.controller(), r.name)
        } else {
            r.controller()
        }
    };
    let shade = runs.first().map_or(Vec::new(), |r| r.fault_intervals());
    let mut body = format!("{intro}<h2>Metrics</h2>{}<h2>Figures</h2>", metrics_table(runs));
    for j in 1..=n {
        let s = runs.iter().filter_map(|r| r.series(&format!("e{j}"), &label(r), false)).collect();
        let _ = write!(body, "<div class=\"fig\">{}</div>", chart(format!("Joint {j} tracking error"), "error (rad)", s, shade.clone()));
    }
    for j in 1..=n {
        let s = runs.iter().filter_map(|r| r.series(&format!("tau_cmd{j}"), &label(r), false)).collect();
        let _ = write!(body, "<div class=\"fig\">{}</div>", chart(format!("Joint {j} commanded torque"), "torque (N·m)", s, shade.clone()));
    }
    page(title, &body)
}
