//! Small, dependency-free SVG line charts (readable offline): axes with
//! ticks and units, a legend, optional shaded intervals, one colour per
//! series name, the same colour for a name in every figure.

use std::fmt::Write;

/// A data series.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend name (also picks the colour).
    pub name: String,
    /// Points.
    pub points: Vec<(f64, f64)>,
    /// Dashed line (e.g. a bound).
    pub dashed: bool,
}

/// A chart.
#[derive(Clone, Debug, Default)]
pub struct Chart {
    /// Title.
    pub title: String,
    /// x-axis label with unit.
    pub x_label: String,
    /// y-axis label with unit.
    pub y_label: String,
    /// Series.
    pub series: Vec<Series>,
    /// Logarithmic y axis.
    pub log_y: bool,
    /// Shaded x intervals (e.g. fault intervals).
    pub shade: Vec<(f64, f64)>,
}

const PALETTE: [&str; 10] = ["#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#7f7f7f", "#bcbd22"];

/// The colour of a series name: controllers keep theirs across figures.
pub fn colour(name: &str) -> &'static str {
    const FIXED: [(&str, usize); 18] = [
        ("fnn_ppcm", 0),
        ("smc", 1),
        ("tsmc", 2),
        ("ftsmc", 3),
        ("ctc", 4),
        ("cafntsm_ftc", 0),
        ("anftsmc", 2),
        ("li_fixed_time", 3),
        ("pt_ntsmc", 0),
        ("nn_ntsmc", 1),
        ("aftsmc_wnn", 0),
        ("smfat", 0),
        ("omfat", 2),
        ("fat", 1),
        ("dintsmc", 5),
        ("pd", 6),
        ("pd_gravity", 7),
        ("ft_smc", 8),
    ];
    let key = name.split([' ', '(']).next().unwrap_or(name);
    if let Some((_, i)) = FIXED.iter().find(|(n, _)| *n == key) {
        return PALETTE[*i];
    }
    let h = name.bytes().fold(7u32, |a, b| a.wrapping_mul(31).wrapping_add(b as u32));
    PALETTE[h as usize % PALETTE.len()]
}

fn nice_ticks(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let span = (hi - lo).max(1e-300);
    let raw = span / n as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0].iter().map(|m| m * mag).find(|s| span / s <= n as f64).unwrap_or(10.0 * mag);
    let mut t = (lo / step).ceil() * step;
    let mut out = Vec::new();
    while t <= hi + 1e-9 * step {
        out.push(if t.abs() < step * 1e-9 { 0.0 } else { t });
        t += step;
    }
    out
}

fn fmt(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v.abs() >= 1e4 || v.abs() < 1e-3 {
        format!("{v:.1e}")
    } else {
        let s = format!("{v:.4}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

impl Chart {
    /// Renders the chart (`w`×`h` pixels).
    pub fn svg(&self, w: f64, h: f64) -> String {
        let (l, r, t, b) = (78.0, 150.0, 34.0, 48.0);
        let (pw, ph) = (w - l - r, h - t - b);
        let ty = |y: f64| if self.log_y { y.abs().max(1e-300).log10() } else { y };
        let pts = self.series.iter().flat_map(|s| s.points.iter()).filter(|p| p.0.is_finite() && ty(p.1).is_finite());
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for &(x, y) in pts {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(ty(y));
            y1 = y1.max(ty(y));
        }
        if x0 > x1 {
            (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
        }
        if x1 == x0 {
            x1 = x0 + 1.0;
        }
        if y1 == y0 {
            y1 = y0 + 1.0;
            y0 -= 1.0;
        }
        let pad = 0.05 * (y1 - y0);
        let (y0, y1) = (y0 - pad, y1 + pad);
        let px = |x: f64| l + (x - x0) / (x1 - x0) * pw;
        let py = |y: f64| t + ph - (ty(y) - y0) / (y1 - y0) * ph;
        let mut s = String::new();
        let _ = write!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="12">"#
        );
        let _ = write!(s, r#"<rect width="{w}" height="{h}" fill="white"/>"#);
        let _ = write!(s, r#"<text x="{}" y="20" text-anchor="middle" font-size="14">{}</text>"#, l + pw / 2.0, esc(&self.title));
        for &(a, bb) in &self.shade {
            let (xa, xb) = (px(a.max(x0)), px(bb.min(x1)));
            if xb > xa {
                let _ = write!(s, r##"<rect x="{xa:.1}" y="{t}" width="{:.1}" height="{ph}" fill="#f4c7c3" opacity="0.5"/>"##, xb - xa);
            }
        }
        let _ = write!(s, r##"<rect x="{l}" y="{t}" width="{pw}" height="{ph}" fill="none" stroke="#444"/>"##);
        for v in nice_ticks(x0, x1, 8) {
            let x = px(v);
            let _ = write!(
                s,
                r##"<line x1="{x:.1}" y1="{}" x2="{x:.1}" y2="{}" stroke="#444"/><text x="{x:.1}" y="{}" text-anchor="middle">{}</text>"##,
                t + ph,
                t + ph + 5.0,
                t + ph + 18.0,
                fmt(v)
            );
            let _ = write!(s, r##"<line x1="{x:.1}" y1="{t}" x2="{x:.1}" y2="{}" stroke="#eee"/>"##, t + ph);
        }
        let yt = if self.log_y {
            let (a, b) = (y0.ceil() as i64, y1.floor() as i64);
            let stride = ((b - a) / 6).max(1);
            (a..=b).step_by(stride as usize).map(|d| d as f64).collect()
        } else {
            nice_ticks(y0, y1, 6)
        };
        for v in yt {
            let y = t + ph - (v - y0) / (y1 - y0) * ph;
            let label = if self.log_y { fmt(10f64.powf(v)) } else { fmt(v) };
            let _ = write!(
                s,
                r##"<line x1="{}" y1="{y:.1}" x2="{l}" y2="{y:.1}" stroke="#444"/><text x="{}" y="{:.1}" text-anchor="end">{}</text>"##,
                l - 5.0,
                l - 8.0,
                y + 4.0,
                label
            );
            let _ = write!(s, r##"<line x1="{l}" y1="{y:.1}" x2="{}" y2="{y:.1}" stroke="#eee"/>"##, l + pw);
        }
        let _ = write!(s, r#"<text x="{}" y="{}" text-anchor="middle">{}</text>"#, l + pw / 2.0, h - 10.0, esc(&self.x_label));
        let _ =
            write!(s, r#"<text transform="translate(16,{}) rotate(-90)" text-anchor="middle">{}</text>"#, t + ph / 2.0, esc(&self.y_label));
        for (i, se) in self.series.iter().enumerate() {
            let c = colour(&se.name);
            let mut d = String::new();
            let mut pen = false;
            // At most ~2000 points per series: keep every n-th.
            let every = (se.points.len() / 2000).max(1);
            for (j, &(x, y)) in se.points.iter().enumerate() {
                if j % every != 0 && j + 1 != se.points.len() {
                    continue;
                }
                if !(x.is_finite() && ty(y).is_finite()) {
                    pen = false;
                    continue;
                }
                let _ = write!(d, "{}{:.1},{:.1} ", if pen { "L" } else { "M" }, px(x), py(y).clamp(t - 1.0, t + ph + 1.0));
                pen = true;
            }
            let dash = if se.dashed { r#" stroke-dasharray="5,3""# } else { "" };
            let _ = write!(s, r#"<path d="{d}" fill="none" stroke="{c}" stroke-width="1.4"{dash}/>"#);
            if se.points.len() <= 40 {
                for &(x, y) in &se.points {
                    if x.is_finite() && ty(y).is_finite() {
                        let _ = write!(s, r#"<circle cx="{:.1}" cy="{:.1}" r="2.5" fill="{c}"/>"#, px(x), py(y));
                    }
                }
            }
            let ly = t + 14.0 + 16.0 * i as f64;
            let _ = write!(
                s,
                r#"<line x1="{}" y1="{ly}" x2="{}" y2="{ly}" stroke="{c}" stroke-width="2"{dash}/><text x="{}" y="{}">{}</text>"#,
                l + pw + 10.0,
                l + pw + 30.0,
                l + pw + 35.0,
                ly + 4.0,
                esc(&se.name)
            );
        }
        s.push_str("</svg>");
        s
    }
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}
