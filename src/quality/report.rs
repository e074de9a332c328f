//! Quality reports: a terminal table, a JSON object (or an array of named objects) and an
//! SVG spider plot of the ten estimators with several meshes overlaid (as the paper's
//! Figure 11).

use std::fmt::Write;

use super::{Estimator, Quality};
use serde_json::{Map, Value};

/// Width of the bar column of [`table`], in characters.
const BAR_WIDTH: usize = 20;

/// Formats one summary cell of the table for one mesh.
type SummaryCell = fn(&Quality) -> String;

/// A terminal table: one row per estimator (the ten, then the two extra), one value and
/// bar column per mesh, then the mean and min over the ten, triangles, cells and seconds.
pub fn table(meshes: &[(&str, &Quality)]) -> String {
    let mut out = String::new();
    let name_width = 24;
    let _ = write!(out, "{:<name_width$}", "estimator");
    for (name, _) in meshes {
        let _ = write!(
            out,
            " | {:<w$}",
            truncate(name, BAR_WIDTH + 7),
            w = BAR_WIDTH + 7
        );
    }
    out.push('\n');
    let _ = writeln!(
        out,
        "{}",
        "-".repeat(name_width + meshes.len() * (BAR_WIDTH + 10))
    );
    for e in Estimator::ALL {
        if e == Estimator::CellVolumeError {
            let _ = writeln!(
                out,
                "{}",
                "-".repeat(name_width + meshes.len() * (BAR_WIDTH + 10))
            );
        }
        let _ = write!(out, "{:<name_width$}", e.name());
        for (_, q) in meshes {
            let _ = write!(out, " | {}", value_cell(q.get(e)));
        }
        out.push('\n');
    }
    let _ = writeln!(
        out,
        "{}",
        "-".repeat(name_width + meshes.len() * (BAR_WIDTH + 10))
    );
    let rows: [(&str, SummaryCell); 5] = [
        ("mean (of the ten)", |q| value_cell(Some(q.mean))),
        ("min (of the ten)", |q| value_cell(Some(q.min))),
        ("triangles", |q| {
            format!("{:<w$}", q.triangles, w = BAR_WIDTH + 7)
        }),
        ("cells", |q| format!("{:<w$}", q.cells, w = BAR_WIDTH + 7)),
        ("seconds", |q| {
            format!("{:<w$.3}", q.seconds, w = BAR_WIDTH + 7)
        }),
    ];
    for (label, f) in rows {
        let _ = write!(out, "{label:<name_width$}");
        for (_, q) in meshes {
            let _ = write!(out, " | {}", f(q));
        }
        out.push('\n');
    }
    trim_line_ends(&out)
}

/// `text` without the padding at the end of its lines.
fn trim_line_ends(text: &str) -> String {
    text.lines()
        .map(|l| l.trim_end().to_string() + "\n")
        .collect()
}

fn value_cell(value: Option<f64>) -> String {
    match value {
        Some(v) => {
            let filled = (v.clamp(0.0, 1.0) * BAR_WIDTH as f64).round() as usize;
            format!(
                "{v:.3}  {}{}",
                "█".repeat(filled),
                "·".repeat(BAR_WIDTH - filled)
            )
        }
        None => format!("{:<w$}", "n/a", w = BAR_WIDTH + 7),
    }
}

fn truncate(s: &str, n: usize) -> String {
    s.chars().take(n).collect()
}

/// The JSON object of [`json`], keys in their order (serde_json `preserve_order`).
fn json_object(quality: &Quality) -> Map<String, Value> {
    let mut object = Map::new();
    for e in Estimator::ALL {
        object.insert(e.key().to_string(), quality.get(e).into());
    }
    object.insert("mean".into(), quality.mean.into());
    object.insert("min".into(), quality.min.into());
    object.insert("triangles".into(), quality.triangles.into());
    object.insert("cells".into(), quality.cells.into());
    object.insert("seconds".into(), quality.seconds.into());
    object.insert("overlap_voxels".into(), quality.overlap_voxels.into());
    object
}

/// One JSON object: every estimator key with its value (`null` when not computed or not
/// finite), then `mean`, `min`, `triangles`, `cells`, `seconds`, `overlap_voxels`.
pub fn json(quality: &Quality) -> String {
    Value::Object(json_object(quality)).to_string()
}

/// Like [`json`] with a first key `"mesh"` holding `name`.
pub fn json_named(name: &str, quality: &Quality) -> String {
    named_object(name, quality).to_string()
}

fn named_object(name: &str, quality: &Quality) -> Value {
    let mut object = Map::new();
    object.insert("mesh".into(), name.into());
    object.extend(json_object(quality));
    Value::Object(object)
}

/// A JSON array of [`json_named`] objects, one per mesh, in order.
pub fn json_list(meshes: &[(&str, &Quality)]) -> String {
    Value::Array(meshes.iter().map(|(n, q)| named_object(n, q)).collect()).to_string()
}

/// Colours of the overlaid meshes, cycled.
const PALETTE: [&str; 8] = [
    "#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf",
];

/// The target ring of the author's plots.
const TARGET: f64 = 0.8;

/// Plot geometry: centre and radius of the value-1 ring, canvas size.
const CX: f64 = 400.0;
const CY: f64 = 310.0;
const RADIUS: f64 = 210.0;
const WIDTH: f64 = 1040.0;
const HEIGHT: f64 = 620.0;

/// Point of value `v` on axis `i` of the ten.
fn axis_point(i: usize, v: f64) -> (f64, f64) {
    let angle = -std::f64::consts::FRAC_PI_2 + i as f64 * std::f64::consts::TAU / 10.0;
    (CX + RADIUS * v * angle.cos(), CY + RADIUS * v * angle.sin())
}

fn ring(v: f64) -> String {
    (0..10)
        .map(|i| {
            let (x, y) = axis_point(i, v);
            format!("{x:.1},{y:.1}")
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// An SVG spider plot of the ten estimators (clockwise from the top, in
/// [`Estimator::TEN`] order) with every mesh overlaid: grid rings every 0.2, the 0.8
/// target ring dashed, axis labels, and a legend with each mesh's mean and min. Missing
/// values are drawn at 0 and the mesh is marked incomplete in the legend.
pub fn spider_svg(meshes: &[(&str, &Quality)]) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{WIDTH}" height="{HEIGHT}" viewBox="0 0 {WIDTH} {HEIGHT}" font-family="DejaVu Sans, Arial, sans-serif">"#
    );
    let _ = writeln!(out, r#"<rect width="100%" height="100%" fill="white"/>"#);
    for k in 1..=5 {
        let v = k as f64 * 0.2;
        let _ = writeln!(
            out,
            r##"<polygon points="{}" fill="none" stroke="#cccccc" stroke-width="1"/>"##,
            ring(v)
        );
    }
    let _ = writeln!(
        out,
        r##"<polygon points="{}" fill="none" stroke="#555555" stroke-width="1.5" stroke-dasharray="6,4"/>"##,
        ring(TARGET)
    );
    for (i, e) in Estimator::TEN.iter().enumerate() {
        let (x, y) = axis_point(i, 1.0);
        let _ = writeln!(
            out,
            r##"<line x1="{CX}" y1="{CY}" x2="{x:.1}" y2="{y:.1}" stroke="#bbbbbb" stroke-width="1"/>"##
        );
        let (lx, ly) = axis_point(i, 1.09);
        let anchor = if (lx - CX).abs() < 5.0 {
            "middle"
        } else if lx > CX {
            "start"
        } else {
            "end"
        };
        let dy = if ly > CY + 5.0 {
            10.0
        } else if ly < CY - 5.0 {
            -2.0
        } else {
            4.0
        };
        let _ = writeln!(
            out,
            r##"<text x="{lx:.1}" y="{:.1}" font-size="14" text-anchor="{anchor}" fill="#222222">{}</text>"##,
            ly + dy,
            xml_escape(e.name())
        );
    }
    for (m, (_, q)) in meshes.iter().enumerate() {
        let colour = PALETTE[m % PALETTE.len()];
        let points: Vec<(f64, f64)> = Estimator::TEN
            .iter()
            .enumerate()
            .map(|(i, e)| axis_point(i, q.get(*e).unwrap_or(0.0).clamp(0.0, 1.0)))
            .collect();
        let list = points
            .iter()
            .map(|(x, y)| format!("{x:.1},{y:.1}"))
            .collect::<Vec<_>>()
            .join(" ");
        let _ = writeln!(
            out,
            r#"<polygon points="{list}" fill="{colour}" fill-opacity="0.12" stroke="{colour}" stroke-width="2.5" stroke-linejoin="round"/>"#
        );
        for (x, y) in &points {
            let _ = writeln!(
                out,
                r#"<circle cx="{x:.1}" cy="{y:.1}" r="3.5" fill="{colour}"/>"#
            );
        }
    }
    for k in 1..=5 {
        let v = k as f64 * 0.2;
        let _ = writeln!(
            out,
            r##"<text x="{:.1}" y="{:.1}" font-size="10" fill="#666666" stroke="white" stroke-width="3" paint-order="stroke">{v:.1}</text>"##,
            CX + 4.0,
            CY - RADIUS * v + 11.0
        );
    }
    legend(&mut out, meshes);
    out.push_str("</svg>\n");
    out
}

/// The legend: one colour swatch, name, mean and min per mesh, plus the target ring.
fn legend(out: &mut String, meshes: &[(&str, &Quality)]) {
    let x = 740.0;
    let mut y = 60.0;
    let _ = writeln!(
        out,
        r##"<text x="{x}" y="{y}" font-size="16" font-weight="bold" fill="#222222">Mesh quality</text>"##
    );
    y += 30.0;
    for (m, (name, q)) in meshes.iter().enumerate() {
        let colour = PALETTE[m % PALETTE.len()];
        let _ = writeln!(
            out,
            r#"<rect x="{x}" y="{:.1}" width="16" height="16" fill="{colour}" fill-opacity="0.5" stroke="{colour}" stroke-width="2"/>"#,
            y - 13.0
        );
        let _ = writeln!(
            out,
            r##"<text x="{:.1}" y="{y:.1}" font-size="14" fill="#222222">{}</text>"##,
            x + 24.0,
            xml_escape(name)
        );
        let note = if q.complete() { "" } else { " (incomplete)" };
        let _ = writeln!(
            out,
            r##"<text x="{:.1}" y="{:.1}" font-size="12" fill="#555555">mean {:.3} · min {:.3}{note}</text>"##,
            x + 24.0,
            y + 17.0,
            q.mean,
            q.min
        );
        y += 44.0;
    }
    let _ = writeln!(
        out,
        r##"<line x1="{x}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="#555555" stroke-width="1.5" stroke-dasharray="6,4"/>"##,
        y - 5.0,
        x + 16.0,
        y - 5.0
    );
    let _ = writeln!(
        out,
        r##"<text x="{:.1}" y="{y:.1}" font-size="12" fill="#555555">target {TARGET}</text>"##,
        x + 24.0
    );
}

/// Escapes the XML special characters of `s`.
fn xml_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(values: [f64; 12]) -> Quality {
        let mut values_opt = [None; 12];
        for (o, v) in values_opt.iter_mut().zip(values) {
            *o = Some(v);
        }
        let ten: Vec<f64> = values[..10].to_vec();
        Quality {
            values: values_opt,
            per_cell: Vec::new(),
            mean: ten.iter().sum::<f64>() / 10.0,
            min: ten.iter().copied().fold(f64::INFINITY, f64::min),
            triangles: 1234,
            cells: 56,
            seconds: 0.5,
            overlap_voxels: 0,
        }
    }

    fn parsed(text: &str) -> Value {
        serde_json::from_str(text).unwrap()
    }

    #[test]
    fn json_has_every_key_and_nulls_for_missing_values() {
        let mut q = sample([0.5; 12]);
        q.values[3] = None;
        q.seconds = f64::NAN;
        let j = parsed(&json(&q));
        let object = j.as_object().unwrap();
        let keys: Vec<&str> = object.keys().map(String::as_str).collect();
        let mut expected: Vec<&str> = Estimator::ALL.iter().map(|e| e.key()).collect();
        expected.extend([
            "mean",
            "min",
            "triangles",
            "cells",
            "seconds",
            "overlap_voxels",
        ]);
        assert_eq!(keys, expected, "every key, in order");
        assert_eq!(j["image_accuracy"], Value::Null);
        assert_eq!(j["seconds"], Value::Null, "non-finite is null");
        assert_eq!(j["cell_convexity"], 0.5);
        assert_eq!(j["triangles"], 1234);
    }

    #[test]
    fn named_objects_and_lists() {
        let a = sample([0.5; 12]);
        let b = sample([0.25; 12]);
        let one = parsed(&json_named("a \"x\".ply", &a));
        assert_eq!(one["mesh"], "a \"x\".ply");
        assert_eq!(one.as_object().unwrap().keys().next().unwrap(), "mesh");
        let mut rest = one.as_object().unwrap().clone();
        rest.remove("mesh");
        assert_eq!(Value::Object(rest), parsed(&json(&a)));
        let list = parsed(&json_list(&[("a", &a), ("b", &b)]));
        let items = list.as_array().unwrap();
        assert_eq!(items.len(), 2);
        assert_eq!(
            (&items[0]["mesh"], &items[1]["mesh"]),
            (&"a".into(), &"b".into())
        );
        assert_eq!(items[1]["cell_convexity"], 0.25);
        assert_eq!(json_list(&[]), "[]");
    }

    #[test]
    fn table_lists_every_estimator_for_every_mesh() {
        let a = sample([1.0; 12]);
        let b = sample([0.25; 12]);
        let t = table(&[("draco", &a), ("idra", &b)]);
        for e in Estimator::ALL {
            assert_eq!(t.lines().filter(|l| l.starts_with(e.name())).count(), 1);
        }
        assert!(t.contains("1.000  ████████████████████"));
        assert!(t.contains("0.250  █████···············"));
    }

    #[test]
    fn spider_has_one_polygon_per_mesh_and_escapes_names() {
        let a = sample([0.9; 12]);
        let b = sample([0.6; 12]);
        let svg = spider_svg(&[("a <&> b", &a), ("c", &b)]);
        assert!(svg.contains("a &lt;&amp;&gt; b"));
        // 5 grid rings + target ring + 2 meshes.
        assert_eq!(svg.matches("<polygon").count(), 8);
        assert_eq!(svg.matches("<circle").count(), 20);
        for e in Estimator::TEN {
            assert!(svg.contains(e.name()));
        }
        // The top vertex of the 0.9 polygon sits at 0.9 of the radius above the centre.
        assert!(svg.contains(&format!("{:.1},{:.1}", CX, CY - 0.9 * RADIUS)));
    }
}
