//! A small SVG plotter for the report figures: linear or logarithmic axes, points with error
//! bars, lines, a legend. Std only.

use std::fmt::Write as _;

/// One data series.
pub struct Series {
    pub label: String,
    /// (x, y, y error) — error 0 for none.
    pub points: Vec<(f64, f64, f64)>,
    pub color: &'static str,
    /// Draw a line through the points (true) or markers only (false).
    pub line: bool,
    pub markers: bool,
}

pub struct Plot {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub log_x: bool,
    pub log_y: bool,
    pub series: Vec<Series>,
}

/// Series colours, distinct for up to 12 series (the report's figures have one per f: nine
/// for set (a)). Black and gray are left for fits and guide lines.
pub const COLORS: [&str; 12] = [
    "#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf",
    "#bcbd22", "#000080", "#ff1493", "#006400",
];

fn nice_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let span = (hi - lo).max(1e-300);
    let raw = span / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| span / s <= 6.0)
        .unwrap_or(10.0 * mag);
    let mut t = (lo / step).ceil() * step;
    let mut out = Vec::new();
    while t <= hi + 1e-9 * step {
        out.push(if t.abs() < 1e-12 * step { 0.0 } else { t });
        t += step;
    }
    out
}

fn fmt_tick(v: f64) -> String {
    if v != 0.0 && (v.abs() >= 1e4 || v.abs() < 1e-2) {
        format!("{v:.0e}")
    } else {
        let s = format!("{v:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

impl Plot {
    pub fn svg(&self) -> String {
        // The legend stands right of the plot area, not over the data.
        let legend_width = 170.0;
        let (w, h) = (640.0 + legend_width, 440.0);
        let (ml, mr, mt, mb) = (70.0, 20.0 + legend_width, 40.0, 55.0);
        let tx = |v: f64| if self.log_x { v.log10() } else { v };
        let ty = |v: f64| if self.log_y { v.log10() } else { v };
        let ok = |x: f64, y: f64| {
            x.is_finite() && y.is_finite() && (!self.log_x || x > 0.0) && (!self.log_y || y > 0.0)
        };
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for s in &self.series {
            for &(x, y, e) in &s.points {
                if !ok(x, y) {
                    continue;
                }
                x0 = x0.min(tx(x));
                x1 = x1.max(tx(x));
                let (lo, hi) = if self.log_y {
                    (ty(y), ty(y))
                } else {
                    (y - e.max(0.0), y + e.max(0.0))
                };
                y0 = y0.min(lo);
                y1 = y1.max(hi);
            }
        }
        if x0 > x1 {
            (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
        }
        let pad = |a: f64, b: f64| {
            let d = if b > a { 0.06 * (b - a) } else { 0.5 };
            (a - d, b + d)
        };
        let (x0, x1) = pad(x0, x1);
        let (y0, y1) = pad(y0, y1);
        let px = |v: f64| ml + (tx(v) - x0) / (x1 - x0) * (w - ml - mr);
        let py = |v: f64| h - mb - (ty(v) - y0) / (y1 - y0) * (h - mt - mb);
        let mut s = format!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"12\">\n\
             <rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n\
             <rect x=\"{ml}\" y=\"{mt}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"black\"/>\n\
             <text x=\"{}\" y=\"22\" text-anchor=\"middle\" font-size=\"14\">{}</text>\n\
             <text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>\n\
             <text transform=\"translate(16 {}) rotate(-90)\" text-anchor=\"middle\">{}</text>\n",
            w - ml - mr,
            h - mt - mb,
            (w + ml - mr) / 2.0,
            esc(&self.title),
            (w + ml - mr) / 2.0,
            h - 12.0,
            esc(&self.x_label),
            (h + mt - mb) / 2.0,
            esc(&self.y_label)
        );
        let ticks = |lo: f64, hi: f64, log: bool| -> Vec<(f64, String)> {
            if log {
                let (a, b) = (lo.ceil() as i32, hi.floor() as i32);
                (a..=b).map(|e| (10f64.powi(e), format!("1e{e}"))).collect()
            } else {
                nice_ticks(lo, hi)
                    .into_iter()
                    .map(|t| (t, fmt_tick(t)))
                    .collect()
            }
        };
        for (v, label) in ticks(x0, x1, self.log_x) {
            let x = px(v);
            let _ = writeln!(s, "<line x1=\"{x:.1}\" y1=\"{:.1}\" x2=\"{x:.1}\" y2=\"{:.1}\" stroke=\"black\"/><text x=\"{x:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{label}</text>", h - mb, h - mb + 5.0, h - mb + 18.0);
        }
        for (v, label) in ticks(y0, y1, self.log_y) {
            let y = py(v);
            let _ = writeln!(s, "<line x1=\"{:.1}\" y1=\"{y:.1}\" x2=\"{ml}\" y2=\"{y:.1}\" stroke=\"black\"/><text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\">{label}</text>", ml - 5.0, ml - 8.0, y + 4.0);
        }
        for (k, ser) in self.series.iter().enumerate() {
            let pts: Vec<(f64, f64, f64)> = ser
                .points
                .iter()
                .copied()
                .filter(|&(x, y, _)| ok(x, y))
                .collect();
            if ser.line && pts.len() > 1 {
                let path: Vec<String> = pts
                    .iter()
                    .map(|&(x, y, _)| format!("{:.1},{:.1}", px(x), py(y)))
                    .collect();
                let _ = writeln!(
                    s,
                    "<polyline points=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"1.5\"/>",
                    path.join(" "),
                    ser.color
                );
            }
            if ser.markers {
                for &(x, y, e) in &pts {
                    if e > 0.0 {
                        let lo = if self.log_y {
                            (y - e).max(y * 1e-3)
                        } else {
                            y - e
                        };
                        let _ = writeln!(s, "<line x1=\"{0:.1}\" y1=\"{1:.1}\" x2=\"{0:.1}\" y2=\"{2:.1}\" stroke=\"{3}\"/>", px(x), py(lo), py(y + e), ser.color);
                    }
                    let _ = writeln!(
                        s,
                        "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"3\" fill=\"{}\"/>",
                        px(x),
                        py(y),
                        ser.color
                    );
                }
            }
            let ly = mt + 16.0 + 16.0 * k as f64;
            let _ = writeln!(s, "<rect x=\"{:.0}\" y=\"{:.0}\" width=\"12\" height=\"3\" fill=\"{}\"/><text x=\"{:.0}\" y=\"{:.0}\">{}</text>", w - mr + 12.0, ly - 4.0, ser.color, w - mr + 30.0, ly, esc(&ser.label));
        }
        s.push_str("</svg>\n");
        s
    }
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}
