//! PNG plots of closed-loop runs: one row per run, the whole horizon on the left and the reaching
//! phase (first [`ZOOM`] s) on the right, the plant states x_i solid and the estimates x_hat_i dashed.

use super::trajectory::{Signal, Trajectory};
use crate::package::atomic;
use anyhow::{anyhow, bail, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;
use std::sync::OnceLock;

/// Length of the zoomed window [s]: the observer's reaching phase.
pub const ZOOM: f64 = 0.1;
pub const WIDTH: u32 = 1600;
pub const ROW_HEIGHT: u32 = 560;
pub const TITLE_HEIGHT: u32 = 60;
/// Supersampling: the figure is drawn at SS times its size and averaged down SS x SS, so lines
/// and text are anti-aliased (plotters' bitmap backend draws aliased lines).
pub const SS: u32 = 2;

/// A length in pixels of the final image, in the pixels of the drawing.
fn px(v: i32) -> i32 {
    v * SS as i32
}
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
pub(crate) fn ensure_font() -> Result<()> {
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
    let x = traj.states().into_iter().map(|(i, s)| Line {
        label: format!("x{i}"),
        index: i,
        dashed: false,
        signal: s,
    });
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
    let pad = if hi > lo {
        0.06 * (hi - lo)
    } else {
        0.5 * lo.abs().max(1.0)
    };
    Ok((lo - pad, hi + pad))
}

/// Per bucket of consecutive rows, keeps the rows of the minimum and the maximum (in time order):
/// a chattering signal keeps its envelope, and a 10^4-point line draws as a clean stroke.
fn decimate(t: &[f64], v: &[f64], buckets: usize) -> Vec<(f64, f64)> {
    let finite = |i: &usize| v[*i].is_finite();
    if t.len() <= 2 * buckets {
        return (0..t.len()).filter(finite).map(|i| (t[i], v[i])).collect();
    }
    let chunk = t.len().div_ceil(buckets);
    let mut out = Vec::with_capacity(2 * buckets + 2);
    for start in (0..t.len()).step_by(chunk) {
        let idx: Vec<usize> = (start..(start + chunk).min(t.len()))
            .filter(finite)
            .collect();
        let (Some(&lo), Some(&hi)) = (
            idx.iter().min_by(|a, b| v[**a].total_cmp(&v[**b])),
            idx.iter().max_by(|a, b| v[**a].total_cmp(&v[**b])),
        ) else {
            continue;
        };
        let (i, j) = (lo.min(hi), lo.max(hi));
        out.push((t[i], v[i]));
        if j != i {
            out.push((t[j], v[j]));
        }
    }
    // The ends exactly, so that the line starts at t = 0 and reaches the window's edge.
    let last = t.len() - 1;
    if finite(&0) && out.first() != Some(&(t[0], v[0])) {
        out.insert(0, (t[0], v[0]));
    }
    if finite(&last) && out.last() != Some(&(t[last], v[last])) {
        out.push((t[last], v[last]));
    }
    out
}

/// The legend goes where it covers the fewest plotted points; `bw`, `bh` are its size as
/// fractions of the plotting area.
fn legend_position(
    lines: &[Vec<(f64, f64)>],
    xs: (f64, f64),
    ys: (f64, f64),
    bw: f64,
    bh: f64,
) -> (SeriesLabelPosition, usize) {
    use SeriesLabelPosition as P;
    let span = |size: f64, at: u8| match at {
        0 => (0.0, size),
        1 => (0.5 - size / 2.0, 0.5 + size / 2.0),
        _ => (1.0 - size, 1.0),
    };
    // (position, horizontal slot, vertical slot), in order of preference; 0 = left / bottom.
    let candidates = [
        (P::UpperRight, 2, 2),
        (P::LowerRight, 2, 0),
        (P::UpperLeft, 0, 2),
        (P::LowerLeft, 0, 0),
        (P::MiddleRight, 2, 1),
        (P::UpperMiddle, 1, 2),
        (P::LowerMiddle, 1, 0),
    ];
    let mut best = (usize::MAX, P::UpperRight);
    for (pos, hx, vy) in candidates {
        let (u0, u1) = span(bw, hx);
        let (w0, w1) = span(bh, vy);
        let hits = lines
            .iter()
            .flatten()
            .filter(|(t, v)| {
                let u = (t - xs.0) / (xs.1 - xs.0);
                let w = (v - ys.0) / (ys.1 - ys.0);
                u >= u0 && u <= u1 && w >= w0 && w <= w1
            })
            .count();
        if hits < best.0 {
            best = (hits, pos);
        }
    }
    (best.1, best.0)
}

fn panel(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    caption: &str,
    traj: &Trajectory,
    t_end: f64,
    with_legend: bool,
) -> Result<()> {
    let ls = lines(traj);
    let end = window_end(&traj.t, t_end);
    let (lo, mut hi) = y_range(&ls, end)?;
    // The plotting area: the panel less the label areas, margins and caption below.
    let (aw, ah) = area.dim_in_pixel();
    let (pw, ph) = (
        (aw as usize).saturating_sub(px(120) as usize).max(50),
        (ah as f64 - px(130) as f64).max(50.0),
    );
    let pts: Vec<Vec<(f64, f64)>> = ls
        .iter()
        .map(|l| decimate(&traj.t[..end], &l.signal.values[..end], pw))
        .collect();
    let chars = ls.iter().map(|l| l.label.len()).max().unwrap_or(0) as f64;
    let (bw, bh) = (
        px((chars * 12.0 + 70.0) as i32) as f64 / pw as f64,
        px((ls.len() as f64 * 26.0 + 24.0) as i32) as f64 / ph,
    );
    let (mut legend, hits) = legend_position(&pts, (0.0, t_end), (lo, hi), bw, bh);
    // The zoom panel has no legend (the left panel's names the same lines): its data fill it.
    if with_legend && hits > 0 && bh < 0.5 {
        // No free corner: make room above the data instead of covering it.
        hi = lo + (hi - lo) / (1.0 - bh);
        legend = SeriesLabelPosition::UpperRight;
    }
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", px(24)))
        .margin(px(14))
        .margin_right(px(30))
        .x_label_area_size(px(56))
        .y_label_area_size(px(76))
        .build_cartesian_2d(0.0..t_end, lo..hi)
        .map_err(|e| anyhow!("plot: {e}"))?;
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .y_desc("state")
        .axis_desc_style(("sans-serif", px(22)))
        .label_style(("sans-serif", px(18)))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|e| anyhow!("plot: {e}"))?;
    for (l, pts) in ls.iter().zip(&pts) {
        let c = colour(l.index);
        let style = c.stroke_width(px(if l.dashed { 2 } else { 3 }) as u32);
        let drawn = if l.dashed {
            chart.draw_series(DashedLineSeries::new(
                pts.iter().copied(),
                px(10) as u32,
                px(7) as u32,
                style,
            ))
        } else {
            chart.draw_series(LineSeries::new(pts.iter().copied(), style))
        };
        let dashed = l.dashed;
        drawn
            .map_err(|e| anyhow!("plot: {e}"))?
            .label(l.label.as_str())
            .legend(move |(x, y)| {
                let s = c.stroke_width(px(3) as u32);
                let (a, b) = if dashed {
                    ((0, 0), (px(10), 0))
                } else {
                    ((0, 0), (px(28), 0))
                };
                let (c2, d2) = if dashed {
                    ((px(18), 0), (px(28), 0))
                } else {
                    ((0, 0), (0, 0))
                };
                EmptyElement::at((x, y))
                    + PathElement::new(vec![a, b], s)
                    + PathElement::new(vec![c2, d2], s)
            });
    }
    if !with_legend {
        return Ok(());
    }
    chart
        .configure_series_labels()
        .position(legend)
        .legend_area_size(px(34))
        .margin(px(6))
        .label_font(("sans-serif", px(20)))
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
            bail!(
                "cannot plot run `{}`: it has {} rows, need at least 2",
                r.label,
                r.traj.len()
            );
        }
        if r.traj.states().is_empty() {
            bail!(
                "cannot plot run `{}`: it has no plant outputs x[i]",
                r.label
            );
        }
    }
    ensure_font()?;
    let (w, h) = size(runs.len());
    let mut rgb = vec![0u8; (w * h * 3 * SS * SS) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w * SS, h * SS)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow!("plot: {e}"))?;
        let (top, body) = root.split_vertically(TITLE_HEIGHT * SS);
        // Centred in its band: `titled` anchors the text's top at the edge and clips the ascent.
        let style = ("sans-serif", px(30))
            .into_text_style(&top)
            .pos(Pos::new(HPos::Center, VPos::Center));
        top.draw_text(
            title,
            &style,
            ((w * SS / 2) as i32, (TITLE_HEIGHT * SS / 2) as i32),
        )
        .map_err(|e| anyhow!("plot: {e}"))?;
        for (row, r) in body.split_evenly((runs.len(), 1)).iter().zip(runs) {
            let (left, right) = row.split_horizontally(WIDTH * SS * 3 / 5);
            let t_final = *r.traj.t.last().unwrap();
            let prefix = if r.label.is_empty() {
                String::new()
            } else {
                format!("{}: ", r.label)
            };
            panel(
                &left,
                &format!("{prefix}states x and estimates x_hat"),
                r.traj,
                t_final,
                true,
            )?;
            let z = ZOOM.min(t_final);
            panel(
                &right,
                &format!("{prefix}reaching phase, first {z} s"),
                r.traj,
                z,
                false,
            )?;
        }
        root.present().map_err(|e| anyhow!("plot: {e}"))?;
    }
    encode_png(&downsample(&rgb, w, h, SS), w, h)
}

/// The `w` x `h` RGB image whose pixels are the means of the `ss` x `ss` blocks of `big`.
pub(crate) fn downsample(big: &[u8], w: u32, h: u32, ss: u32) -> Vec<u8> {
    let bw = w * ss;
    let mut small = vec![0u8; (w * h * 3) as usize];
    for y in 0..h {
        for x in 0..w {
            for c in 0..3 {
                let mut sum = 0u32;
                for dy in 0..ss {
                    for dx in 0..ss {
                        sum += big[(((y * ss + dy) * bw + x * ss + dx) * 3 + c) as usize] as u32;
                    }
                }
                small[((y * w + x) * 3 + c) as usize] = ((sum + ss * ss / 2) / (ss * ss)) as u8;
            }
        }
    }
    small
}

pub(crate) fn encode_png(rgb: &[u8], w: u32, h: u32) -> Result<Vec<u8>> {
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
