//! Quality reports: a terminal table, a JSON object and an SVG spider plot of the ten
//! estimators with several meshes overlaid (as the paper's Figure 11).

use std::fmt::Write;

use super::{Estimator, Quality};

/// Width of the bar column of [`table`], in characters.
const BAR_WIDTH: usize = 20;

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
    let rows: [(&str, fn(&Quality) -> String); 5] = [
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
    out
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

/// One JSON object: every estimator key with its value (`null` when not computed), then
/// `mean`, `min`, `triangles`, `cells`, `seconds`, `overlap_voxels`.
pub fn json(quality: &Quality) -> String {
    let mut out = String::from("{");
    for e in Estimator::ALL {
        let _ = write!(out, "\"{}\": {}, ", e.key(), number(quality.get(e)));
    }
    let _ = write!(
        out,
        "\"mean\": {}, \"min\": {}, \"triangles\": {}, \"cells\": {}, \"seconds\": {}, \"overlap_voxels\": {}}}",
        number(Some(quality.mean)),
        number(Some(quality.min)),
        quality.triangles,
        quality.cells,
        number(Some(quality.seconds)),
        quality.overlap_voxels
    );
    out
}

/// A JSON number, or `null` for a missing or non-finite value.
fn number(value: Option<f64>) -> String {
    match value {
        Some(v) if v.is_finite() => format!("{v}"),
        _ => "null".to_string(),
    }
}

/// A JSON string literal with the required escapes.
pub fn json_string(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            c if (c as u32) < 0x20 => {
                let _ = write!(out, "\\u{:04x}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// SVG spider plot placeholder (filled below).
pub fn spider_svg(meshes: &[(&str, &Quality)]) -> String {
    let _ = meshes;
    String::new()
}
