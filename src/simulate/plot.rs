//! PNG plots of closed-loop runs: one row per run, the whole horizon on the left and the reaching
//! phase (first [`ZOOM`] s) on the right, the plant states x_i solid and the estimates x_hat_i dashed.

use super::trajectory::{Signal, Trajectory};
use crate::atomic;
use anyhow::{anyhow, bail, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use std::sync::OnceLock;

/// Length of the zoomed window [s]: the observer's reaching phase.
pub const ZOOM: f64 = 0.1;
pub const WIDTH: u32 = 1600;
pub const ROW_HEIGHT: u32 = 560;
pub const TITLE_HEIGHT: u32 = 60;
/// Debian's fonts-dejavu-core; `TSFMU_FONT` may name another TrueType file.
pub const DEFAULT_FONT: &str = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";

/// One row of the figure.
pub struct Run<'a> {
    /// Shown in the panel captions, e.g. "published gains (63)-(64)"; may be empty.
    pub label: &'a str,
    pub traj: &'a Trajectory,
}

/// The image size for `rows` runs.
pub fn size(rows: usize) -> (u32, u32) {
    (WIDTH, TITLE_HEIGHT + ROW_HEIGHT * rows as u32)
}

/// plotters' ab_glyph text needs a font registered at runtime, once.
fn ensure_font() -> Result<()> {
    static FONT: OnceLock<Result<(), String>> = OnceLock::new();
    FONT.get_or_init(|| {
        let path = std::env::var("TSFMU_FONT").unwrap_or_else(|_| DEFAULT_FONT.to_string());
        let bytes = std::fs::read(&path).map_err(|e| {
            format!("cannot read the plot font {path}: {e} (install fonts-dejavu-core, or set TSFMU_FONT to a .ttf file)")
        })?;
        let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
        plotters::style::register_font("sans-serif", FontStyle::Normal, bytes)
            .map_err(|_| format!("the plot font {path} is not a usable TrueType font"))
    })
    .clone()
    .map_err(|e| anyhow!(e))
}

fn colour(i: usize) -> RGBColor {
    const C: [RGBColor; 6] = [
        RGBColor(31, 90, 200),
        RGBColor(210, 50, 40),
        RGBColor(40, 150, 60),
        RGBColor(150, 70, 180),
        RGBColor(230, 140, 20),
        RGBColor(20, 160, 170),
    ];
    C[(i - 1) % C.len()]
}

struct Line<'a> {
    label: String,
    index: usize,
    dashed: bool,
    signal: &'a Signal,
}

fn lines(traj: &Trajectory) -> Vec<Line<'_>> {
    let x = traj.states().into_iter().map(|(i, s)| Line { label: format!("x{i}"), index: i, dashed: false, signal: s });
    let xh = traj.estimates().into_iter().map(|(i, s)| Line {
        label: format!("x_hat{i}"),
        index: i,
        dashed: true,
        signal: s,
    });
    x.chain(xh).collect()
}

/// Rows `0..end` of the window `[0, t_end]` (one point past it, so lines reach the edge).
fn window_end(t: &[f64], t_end: f64) -> usize {
    (t.partition_point(|&v| v <= t_end) + 1).min(t.len())
}

fn y_range(lines: &[Line], end: usize) -> Result<(f64, f64)> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for l in lines {
        for &v in l.signal.values[..end].iter().filter(|v| v.is_finite()) {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if lo > hi {
        bail!("nothing to plot: no finite values of x / x_hat");
    }
    let pad = if hi > lo { 0.06 * (hi - lo) } else { 0.5 * lo.abs().max(1.0) };
    Ok((lo - pad, hi + pad))
}

fn panel(area: &DrawingArea<BitMapBackend<'_>, Shift>, caption: &str, traj: &Trajectory, t_end: f64) -> Result<()> {
    let ls = lines(traj);
    let end = window_end(&traj.t, t_end);
    let (lo, hi) = y_range(&ls, end)?;
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 24))
        .margin(14)
        .x_label_area_size(56)
        .y_label_area_size(76)
        .build_cartesian_2d(0.0..t_end, lo..hi)
        .map_err(|e| anyhow!("plot: {e}"))?;
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .y_desc("state")
        .axis_desc_style(("sans-serif", 22))
        .label_style(("sans-serif", 18))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|e| anyhow!("plot: {e}"))?;
    for l in &ls {
        let c = colour(l.index);
        let pts = traj.t[..end].iter().copied().zip(l.signal.values[..end].iter().copied());
        let pts: Vec<(f64, f64)> = pts.filter(|(_, v)| v.is_finite()).collect();
        let style = c.stroke_width(if l.dashed { 2 } else { 3 });
        let drawn = if l.dashed {
            chart.draw_series(DashedLineSeries::new(pts, 10, 7, style))
        } else {
            chart.draw_series(LineSeries::new(pts, style))
        };
        let dashed = l.dashed;
        drawn.map_err(|e| anyhow!("plot: {e}"))?.label(l.label.as_str()).legend(move |(x, y)| {
            let s = c.stroke_width(3);
            if dashed {
                EmptyElement::at((x, y)) + PathElement::new(vec![(0, 0), (10, 0)], s) + PathElement::new(vec![(18, 0), (28, 0)], s)
            } else {
                EmptyElement::at((x, y)) + PathElement::new(vec![(0, 0), (28, 0)], s) + PathElement::new(vec![(0, 0), (0, 0)], s)
            }
        });
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font(("sans-serif", 20))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|e| anyhow!("plot: {e}"))?;
    Ok(())
}

/// The PNG bytes of the figure: `title` on top, one row per run (whole horizon | first ZOOM s).
pub fn render_png(title: &str, runs: &[Run]) -> Result<Vec<u8>> {
    if runs.is_empty() {
        bail!("nothing to plot: no runs");
    }
    for r in runs {
        if r.traj.len() < 2 {
            bail!("cannot plot run `{}`: it has {} rows, need at least 2", r.label, r.traj.len());
        }
        if r.traj.states().is_empty() {
            bail!("cannot plot run `{}`: it has no plant outputs x[i]", r.label);
        }
    }
    ensure_font()?;
    let (w, h) = size(runs.len());
    let mut rgb = vec![0u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow!("plot: {e}"))?;
        let (top, body) = root.split_vertically(TITLE_HEIGHT);
        top.titled(title, ("sans-serif", 30)).map_err(|e| anyhow!("plot: {e}"))?;
        for (row, r) in body.split_evenly((runs.len(), 1)).iter().zip(runs) {
            let (left, right) = row.split_horizontally(WIDTH * 3 / 5);
            let t_final = *r.traj.t.last().unwrap();
            let prefix = if r.label.is_empty() { String::new() } else { format!("{}: ", r.label) };
            panel(&left, &format!("{prefix}states x and estimates x_hat"), r.traj, t_final)?;
            let z = ZOOM.min(t_final);
            panel(&right, &format!("{prefix}reaching phase, first {z} s"), r.traj, z)?;
        }
        root.present().map_err(|e| anyhow!("plot: {e}"))?;
    }
    encode_png(&rgb, w, h)
}

fn encode_png(rgb: &[u8], w: u32, h: u32) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, w, h);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut writer = enc.write_header()?;
    writer.write_image_data(rgb)?;
    writer.finish()?;
    Ok(out)
}

/// Writes the figure of one run to `path`, whole or not at all.
pub fn write_png(path: &Path, title: &str, traj: &Trajectory) -> Result<()> {
    atomic::write(path, &render_png(title, &[Run { label: "", traj }])?)
}

/// Writes two runs one above the other (e.g. published vs designed gains, for `tsfmu fig1`).
pub fn write_comparison_png(path: &Path, title: &str, a: Run, b: Run) -> Result<()> {
    atomic::write(path, &render_png(title, &[a, b])?)
}
