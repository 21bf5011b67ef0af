//! `histograms.png`: five metrics of the runs that finished, one histogram per panel with one
//! colour per controller, and the counts by status in the sixth panel.

use super::{pe, render_aa, Area, SS};
use crate::sweep::export::Prepared;
use crate::sweep::summary::{Row, Summary};
use anyhow::Result;
use plotters::prelude::*;

/// (column index in `metrics::COLUMNS`, caption, log10 axis)
const PANELS: [(usize, &str, bool); 5] = [
    (2, "settling time [s]", false),
    (5, "sliding surface reached at [s]", false),
    (3, "max |u|", false),
    (4, "max ||x - x_hat||", false),
    (1, "log10 ||x(stop)||", true),
];

const COLOURS: [RGBColor; 4] = [
    RGBColor(31, 90, 200),
    RGBColor(210, 50, 40),
    RGBColor(40, 150, 60),
    RGBColor(150, 70, 180),
];

pub(super) fn histograms(p: &Prepared, summary: &Summary) -> Result<Vec<u8>> {
    let variants: Vec<&str> = p.controllers.iter().map(|c| c.0.as_str()).collect();
    let (w, h) = (1500u32, 820u32);
    render_aa(w, h, |root| {
        let s = SS as i32;
        let (top, body) = root.split_vertically(60 * SS);
        let ok = summary.rows.iter().filter(|r| r.status == "ok").count();
        top.titled(
            &format!(
                "Metrics of the {ok} runs that finished (of {}; {} converged)",
                summary.rows.len(),
                summary.converged
            ),
            ("sans-serif", 24 * s),
        )
        .map_err(pe)?;
        let cells = body.split_evenly((2, 3));
        for (cell, panel) in cells.iter().zip(PANELS) {
            histogram(cell, summary, &variants, panel)?;
        }
        status_counts(&cells[5], summary, &variants)
    })
}

/// One metric's histogram, 40 bins over the values' range, one series per controller.
fn histogram(
    cell: &Area,
    summary: &Summary,
    variants: &[&str],
    (j, caption, log): (usize, &str, bool),
) -> Result<()> {
    let s = SS as i32;
    let val = |r: &Row| -> Option<f64> {
        let v = r.metrics[j]?;
        let v = if log { v.max(1e-300).log10() } else { v };
        v.is_finite().then_some(v)
    };
    let all: Vec<f64> = summary.rows.iter().filter_map(val).collect();
    let (lo, hi) = all
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let missing = summary
        .rows
        .iter()
        .filter(|r| r.status == "ok" && val(r).is_none())
        .count();
    let caption = if missing > 0 {
        format!("{caption} ({missing} runs: none)")
    } else {
        caption.to_string()
    };
    if all.is_empty() {
        cell.titled(&caption, ("sans-serif", 18 * s)).map_err(pe)?;
        return Ok(());
    }
    let (lo, hi) = if hi > lo {
        (lo, hi)
    } else {
        (lo - 0.5, hi + 0.5)
    };
    let bins = 40usize;
    let width = (hi - lo) / bins as f64;
    let counts: Vec<Vec<usize>> = variants
        .iter()
        .map(|v| {
            let mut c = vec![0usize; bins];
            for r in summary.rows.iter().filter(|r| r.variant == *v) {
                if let Some(x) = val(r) {
                    c[(((x - lo) / width) as usize).min(bins - 1)] += 1;
                }
            }
            c
        })
        .collect();
    let top = counts.iter().flatten().copied().max().unwrap_or(1).max(1) as f64 * 1.08;
    let mut chart = ChartBuilder::on(cell)
        .caption(&caption, ("sans-serif", 18 * s))
        .margin(10 * s)
        .x_label_area_size(36 * s)
        .y_label_area_size(56 * s)
        .build_cartesian_2d(lo..hi, 0.0..top)
        .map_err(pe)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .y_desc("runs")
        .axis_desc_style(("sans-serif", 15 * s))
        .label_style(("sans-serif", 13 * s))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(pe)?;
    for (vi, c) in counts.iter().enumerate() {
        let col = COLOURS[vi % COLOURS.len()];
        let series = chart
            .draw_series(c.iter().enumerate().filter(|(_, n)| **n > 0).map(|(b, n)| {
                let x = lo + b as f64 * width;
                Rectangle::new([(x, 0.0), (x + width, *n as f64)], col.mix(0.5).filled())
            }))
            .map_err(pe)?;
        if variants.len() > 1 {
            series.label(variants[vi]).legend(move |(x, y)| {
                Rectangle::new(
                    [(x, y - 6 * s), (x + 20 * s, y + 6 * s)],
                    col.mix(0.5).filled(),
                )
            });
        }
    }
    if variants.len() > 1 {
        chart
            .configure_series_labels()
            .legend_area_size(30 * s as u32)
            .label_font(("sans-serif", 14 * s))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(pe)?;
    }
    Ok(())
}

/// The sixth cell: counts by status and converged, as text.
fn status_counts(cell: &Area, summary: &Summary, variants: &[&str]) -> Result<()> {
    let s = SS as i32;
    let mut lines = vec![format!("runs: {}", summary.rows.len())];
    let mut by: std::collections::BTreeMap<&str, usize> = Default::default();
    for r in &summary.rows {
        *by.entry(r.status.as_str()).or_default() += 1;
    }
    for (k, n) in by {
        lines.push(format!("status {k}: {n}"));
    }
    for v in variants {
        let rs: Vec<&Row> = summary.rows.iter().filter(|r| r.variant == *v).collect();
        let c = rs.iter().filter(|r| r.metrics[0] == Some(1.0)).count();
        lines.push(format!("{v}: {c} of {} converged", rs.len()));
    }
    for (i, l) in lines.iter().enumerate() {
        cell.draw(&Text::new(
            l.clone(),
            (30 * s, (40 + 30 * i as i32) * s),
            ("sans-serif", 18 * s).into_font(),
        ))
        .map_err(pe)?;
    }
    Ok(())
}
