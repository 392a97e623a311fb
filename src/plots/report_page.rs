//! `report.html`: one self-contained page per run or sweep (no network, no file beside it needed
//! to open it): a summary table, the plots embedded as PNG data URIs (each linking its SVG), and
//! for runs an interactive 3D view (rotate, zoom, pan) of the largest aggregates, each particle
//! coloured by its external fraction ([`colour_scale`]).
//!
//! The 3D view is three.js r169 with its OrbitControls (`assets/three/`, MIT licence), compiled
//! into the binary. Both are ES modules; the page maps `three` and the controls to `data:` URLs
//! with an import map, so the controls' own `import ... from 'three'` resolves to the same copy and
//! the page works from `file://`. Checked in headless Chromium by `tools/browser_test.sh`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use base64::Engine as _;
use base64::engine::general_purpose::STANDARD as BASE64;

use crate::error::{Error, Result};
use crate::files::write_atomically;
use crate::plots::colour_scale::{self, STOPS, external_fraction_colour};

static THREE: &str = include_str!("../../assets/three/three.module.min.js");
static ORBIT_CONTROLS: &str = include_str!("../../assets/three/OrbitControls.js");
static VIEW_SCRIPT: &str = include_str!("report_view.js");

/// One aggregate of the 3D view: centres relative to its centroid, micrometres.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ViewedAggregate {
    pub label: u64,
    pub centres_um: Vec<[f64; 3]>,
    pub radii_um: Vec<f64>,
    /// External surface over the particle's own primary surface, 0 to 1.
    pub external_fraction: Vec<f64>,
    /// Whether the particle faces a closed pore.
    pub closed_pore: Vec<bool>,
    /// `#rrggbb` of each particle's external fraction.
    pub colours: Vec<String>,
}

impl ViewedAggregate {
    /// From centres and radii in metres; `external` and `closed_pore` are the per-particle
    /// surfaces and `primary` the particles' own surfaces, in the same unit.
    pub fn new(label: u64, centres_m: &[[f64; 3]], radii_m: &[f64], external: &[f64], closed_pore: &[f64], primary: &[f64]) -> Self {
        let n = centres_m.len().max(1) as f64;
        let centroid = [0, 1, 2].map(|k| centres_m.iter().map(|c| c[k]).sum::<f64>() / n);
        let external_fraction: Vec<f64> =
            external.iter().zip(primary).map(|(&e, &p)| if p > 0.0 { (e / p).clamp(0.0, 1.0) } else { 0.0 }).collect();
        Self {
            label,
            centres_um: centres_m.iter().map(|c| [0, 1, 2].map(|k| 1e6 * (c[k] - centroid[k]))).collect(),
            radii_um: radii_m.iter().map(|r| 1e6 * r).collect(),
            colours: external_fraction.iter().map(|&f| colour_scale::hex(external_fraction_colour(f))).collect(),
            closed_pore: closed_pore.iter().map(|&c| c > 0.0).collect(),
            external_fraction,
        }
    }
}

/// A table of sweep points, each row linking to its point's own report.
#[derive(Debug, Clone, PartialEq)]
pub struct PointsTable {
    pub header: Vec<String>,
    pub rows: Vec<Vec<String>>,
    /// Column holding the point's folder (relative to the sweep folder).
    pub folder_column: usize,
}

/// What a report shows.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ReportPage {
    pub title: String,
    /// (key, value) rows of the summary table.
    pub summary: Vec<(String, String)>,
    /// Further rows, folded away under "every key of summary.json".
    pub details: Vec<(String, String)>,
    pub points: Option<PointsTable>,
    /// PNG files to embed, with an `.svg` of the same stem beside each (linked, relative to the
    /// report's folder).
    pub plots: Vec<PathBuf>,
    /// Largest first; empty: no 3D view.
    pub aggregates: Vec<ViewedAggregate>,
}

/// Text for HTML element content and attribute values.
fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for ch in text.chars() {
        match ch {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// A value of `summary.json` as rows: nested objects as dotted keys, arrays of plain values
/// joined, arrays of objects as their JSON.
pub fn flatten_json(value: &serde_json::Value) -> Vec<(String, String)> {
    fn walk(prefix: &str, value: &serde_json::Value, rows: &mut Vec<(String, String)>) {
        match value {
            serde_json::Value::Object(map) => {
                for (k, v) in map {
                    let key = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
                    walk(&key, v, rows);
                }
            }
            serde_json::Value::Array(items) if items.iter().all(|v| !v.is_object() && !v.is_array()) => {
                let cells: Vec<String> = items.iter().map(plain).collect();
                rows.push((prefix.to_string(), cells.join(", ")));
            }
            other => rows.push((prefix.to_string(), plain(other))),
        }
    }
    fn plain(v: &serde_json::Value) -> String {
        match v {
            serde_json::Value::String(s) => s.clone(),
            serde_json::Value::Null => String::new(),
            other => other.to_string(),
        }
    }
    let mut rows = Vec::new();
    walk("", value, &mut rows);
    rows
}

/// A `data:` URL of a JavaScript module.
fn module_url(source: &str) -> String {
    format!("data:text/javascript;base64,{}", BASE64.encode(source))
}

const STYLE: &str = "body{font-family:sans-serif;margin:1.5em auto;max-width:1100px;color:#222}\
table{border-collapse:collapse;margin:0.5em 0;max-width:100%}td,th{border:1px solid #ccc;padding:2px 8px;text-align:left;font-size:0.9em;overflow-wrap:anywhere}\
th{background:#f0f0f0}figure{display:inline-block;margin:0.5em;vertical-align:top}figure img{max-width:520px;border:1px solid #ddd}\
#aggregate-view{border:1px solid #ccc;display:block}.scale{display:flex;align-items:center;gap:8px;margin:0.4em 0}\
.scale .bar{width:260px;height:14px;border:1px solid #888}";

impl ReportPage {
    /// The page's HTML.
    pub fn html(&self) -> Result<String> {
        let mut h = String::with_capacity(2 * THREE.len());
        let title = escape(&self.title);
        let _ = write!(h, "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{title}</title>\n<style>{STYLE}</style>\n");
        if !self.aggregates.is_empty() {
            let map = serde_json::json!({ "imports": {
                "three": module_url(THREE),
                "three/addons/controls/OrbitControls.js": module_url(ORBIT_CONTROLS),
            }});
            let _ = writeln!(h, "<script type=\"importmap\">{map}</script>");
        }
        let _ = write!(h, "</head>\n<body>\n<h1>{title}</h1>\n");
        let table = |h: &mut String, id: &str, rows: &[(String, String)]| {
            let _ = writeln!(h, "<table id=\"{id}\">");
            for (k, v) in rows {
                let _ = writeln!(h, "<tr><th>{}</th><td>{}</td></tr>", escape(k), escape(v));
            }
            h.push_str("</table>\n");
        };
        if !self.summary.is_empty() {
            h.push_str("<h2>Summary</h2>\n");
            table(&mut h, "summary", &self.summary);
        }
        if !self.details.is_empty() {
            h.push_str("<details><summary>every key of summary.json</summary>\n");
            table(&mut h, "summary-json", &self.details);
            h.push_str("</details>\n");
        }
        if let Some(points) = &self.points {
            h.push_str("<h2>Points</h2>\n<table id=\"points\">\n<tr>");
            for c in &points.header {
                let _ = write!(h, "<th>{}</th>", escape(c));
            }
            h.push_str("<th>report</th></tr>\n");
            for row in &points.rows {
                h.push_str("<tr>");
                for c in row {
                    let _ = write!(h, "<td>{}</td>", escape(c));
                }
                let folder = row.get(points.folder_column).map(String::as_str).unwrap_or("");
                let _ = writeln!(h, "<td><a href=\"{}/report.html\">{}/report.html</a></td></tr>", escape(folder), escape(folder));
            }
            h.push_str("</table>\n");
        }
        if !self.aggregates.is_empty() {
            self.view_section(&mut h)?;
        }
        if !self.plots.is_empty() {
            h.push_str("<h2>Plots</h2>\n");
            for png in &self.plots {
                let bytes = std::fs::read(png).map_err(|e| Error::io(png, e))?;
                let name = png.file_name().and_then(|n| n.to_str()).unwrap_or("plot.png");
                let stem = name.trim_end_matches(".png");
                let folder = png.parent().and_then(Path::file_name).and_then(|n| n.to_str()).unwrap_or("plots");
                let _ = writeln!(
                    h,
                    "<figure><img alt=\"{s}\" src=\"data:image/png;base64,{}\"><figcaption>{s} (<a href=\"{f}/{s}.svg\">SVG</a>)</figcaption></figure>",
                    BASE64.encode(&bytes),
                    s = escape(stem),
                    f = escape(folder),
                );
            }
        }
        h.push_str("</body>\n</html>\n");
        Ok(h)
    }

    fn view_section(&self, h: &mut String) -> Result<()> {
        h.push_str("<h2>Largest aggregates in 3D</h2>\n<p>Drag to rotate, wheel to zoom, right-drag to pan. \
            Each particle is coloured by its external fraction (its Go-chess external surface over its own surface); \
            particles facing a closed pore carry a blue mesh.</p>\n<div id=\"view-choice\">");
        for (k, a) in self.aggregates.iter().enumerate() {
            let _ = write!(h, "<button type=\"button\" data-aggregate=\"{k}\">aggregate {} ({} particles)</button> ", a.label, a.radii_um.len());
        }
        h.push_str("</div>\n<canvas id=\"aggregate-view\" width=\"800\" height=\"560\"></canvas>\n<div class=\"scale\">external fraction 0");
        let gradient: Vec<String> = STOPS.iter().map(|(f, c)| format!("{} {}%", colour_scale::hex(*c), 100.0 * f)).collect();
        let _ = writeln!(h, "<span class=\"bar\" style=\"background:linear-gradient(to right,{})\"></span>1</div>", gradient.join(","));
        h.push_str("<p id=\"view-caption\"></p>\n");
        let data = serde_json::json!({ "aggregates": self.aggregates, "scale": STOPS });
        // `</` cannot close the script element in JSON text: `<\/` is the same JSON string.
        let json = serde_json::to_string(&data).map_err(|e| Error::Runtime(format!("report: {e}")))?.replace("</", "<\\/");
        let _ = writeln!(h, "<script type=\"application/json\" id=\"aggregate-data\">{json}</script>");
        let _ = write!(h, "<script type=\"module\">\n{VIEW_SCRIPT}</script>\n");
        Ok(())
    }

    /// Writes the page to `path`, atomically.
    pub fn write(&self, path: &Path) -> Result<()> {
        write_atomically(path, self.html()?.as_bytes())
    }
}
