//! The sweep's PNGs, drawn at twice their size and averaged down 2 x 2 (anti-aliased lines and
//! text): `success_map.png`, where the loop converged over two varied quantities (one panel per
//! controller and per value of `plots.panels`), with the design's region-of-attraction estimate
//! and the model's region; `histograms.png`, the metrics of the runs that finished.

use super::export::Prepared;
use super::metrics::COLUMNS;
use super::spec::Spec;
use super::summary::{Row, Summary};
use super::table::Layout;
use crate::cosim::plot::{downsample, encode_png, ensure_font};
use anyhow::{anyhow, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use serde_json::Value;

/// Supersampling factor.
const SS: u32 = 2;

type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

fn pe<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow!("plot: {e:?}")
}

/// Draws at SS times (w, h) and returns the PNG of the averaged-down image.
fn render_aa(w: u32, h: u32, draw: impl FnOnce(&Area) -> Result<()>) -> Result<Vec<u8>> {
    ensure_font()?;
    let (bw, bh) = (w * SS, h * SS);
    let mut big = vec![0u8; (bw * bh * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut big, (bw, bh)).into_drawing_area();
        root.fill(&WHITE).map_err(pe)?;
        draw(&root)?;
        root.present().map_err(pe)?;
    }
    encode_png(&downsample(&big, w, h, SS), w, h)
}

/// Red (none converged) to green (all converged).
fn fraction_colour(f: f64) -> RGBColor {
    let f = f.clamp(0.0, 1.0);
    let (r0, g0, b0) = (205.0, 45.0, 40.0);
    let (r1, g1, b1) = (40.0, 160.0, 75.0);
    RGBColor(
        (r0 + f * (r1 - r0)) as u8,
        (g0 + f * (g1 - g0)) as u8,
        (b0 + f * (b1 - b0)) as u8,
    )
}

fn unique(mut v: Vec<f64>) -> Vec<f64> {
    v.retain(|x| x.is_finite());
    v.sort_by(f64::total_cmp);
    v.dedup();
    v
}

/// A map axis: the values themselves when they are evenly spaced or many (a grid from `range`, a
/// sampled quantity), else their ranks (a list such as [0.5, 1e308]: plotted evenly, labelled by
/// value), so that any finite values give a readable map.
struct Axis {
    vals: Vec<f64>,
    ranked: bool,
}

impl Axis {
    fn new(vals: Vec<f64>) -> Axis {
        let n = vals.len();
        let span = vals[n - 1] - vals[0];
        let even = n < 3
            || vals.windows(2).all(|w| {
                let d = w[1] - w[0];
                (d - span / (n - 1) as f64).abs() <= 1e-9 * span.abs()
            });
        let sane = span.is_finite() && span.abs() < 1e12;
        let ranked = !sane || (!even && n <= 200);
        Axis { vals, ranked }
    }

    fn pos(&self, v: f64) -> f64 {
        if self.ranked {
            self.vals
                .binary_search_by(|x| x.total_cmp(&v))
                .map_or(f64::NAN, |i| i as f64)
        } else {
            v
        }
    }

    fn range(&self) -> (f64, f64) {
        let n = self.vals.len();
        if self.ranked {
            return (-0.5, n as f64 - 0.5);
        }
        let (a, b) = (self.vals[0], self.vals[n - 1]);
        let d = if n > 1 {
            (b - a) / (n - 1) as f64 / 2.0
        } else {
            0.5
        };
        (a - d, b + d)
    }

    fn label(&self, p: f64) -> String {
        if self.ranked {
            let i = p.round();
            if (p - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < self.vals.len() {
                return super::slave::fmt_f64(self.vals[i as usize]);
            }
            return String::new();
        }
        let t = format!("{p:.3}");
        let t = t.trim_end_matches('0').trim_end_matches('.');
        if t == "-0" {
            "0".into()
        } else {
            t.to_string()
        }
    }
}

/// The ellipse `{x0 : V(x0, e = x0) <= level}` for x_hat(0) = 0 (e_v = T x0):
/// `x0' (H^-1 + T' blkdiag(P11, P21) T) x0 <= level` (docs/certificate.md, section 5 (b)),
/// for two-state models; None when the certificate lacks a field or is not positive definite.
pub fn roa_ellipse(cert: &Value) -> Option<Vec<(f64, f64)>> {
    let mat = |v: &Value| -> Option<Vec<Vec<f64>>> {
        v.as_array()?
            .iter()
            .map(|r| r.as_array()?.iter().map(Value::as_f64).collect())
            .collect()
    };
    let level = cert.pointer("/validity/level")?.as_f64()?;
    let h = mat(cert.pointer("/controller/H")?)?;
    let t = mat(cert.get("T")?)?;
    let p11 = mat(cert.pointer("/observer/P11")?).unwrap_or_default();
    let p21 = mat(cert.pointer("/observer/P21")?)?;
    if h.len() != 2 || t.len() != 2 || level.is_nan() || level <= 0.0 {
        return None;
    }
    let n1 = p11.len();
    let pv = |i: usize, j: usize| -> f64 {
        if i < n1 && j < n1 {
            p11[i][j]
        } else if i >= n1 && j >= n1 {
            p21[i - n1][j - n1]
        } else {
            0.0
        }
    };
    let det = h[0][0] * h[1][1] - h[0][1] * h[1][0];
    if det.is_nan() || det <= 0.0 {
        return None;
    }
    let hinv = [
        [h[1][1] / det, -h[0][1] / det],
        [-h[1][0] / det, h[0][0] / det],
    ];
    let mut m = hinv;
    for (a, row) in m.iter_mut().enumerate() {
        for (b, v) in row.iter_mut().enumerate() {
            for i in 0..2 {
                for j in 0..2 {
                    *v += t[i][a] * pv(i, j) * t[j][b];
                }
            }
        }
    }
    // x = sqrt(level) L^-T w, M = L L' (Cholesky), |w| = 1.
    let l11 = m[0][0].sqrt();
    let l21 = 0.5 * (m[0][1] + m[1][0]) / l11;
    let l22 = (m[1][1] - l21 * l21).sqrt();
    if !(l11 > 0.0 && l22 > 0.0) {
        return None;
    }
    let r = level.sqrt();
    Some(
        (0..=360)
            .map(|k| {
                let a = k as f64 * std::f64::consts::PI / 180.0;
                let x2 = r * a.sin() / l22;
                let x1 = (r * a.cos() - l21 * x2) / l11;
                (x1, x2)
            })
            .collect(),
    )
}

pub fn render(
    spec: &Spec,
    p: &Prepared,
    layout: &Layout,
    summary: &Summary,
) -> Result<Vec<(String, Vec<u8>)>> {
    let mut out = Vec::new();
    let map = spec.map.clone().or_else(|| {
        (layout.inputs.len() >= 2).then(|| [layout.inputs[0].clone(), layout.inputs[1].clone()])
    });
    if let Some(map) = map {
        out.push((
            "success_map.png".to_string(),
            success_map(spec, p, layout, summary, &map)?,
        ));
    }
    out.push(("histograms.png".to_string(), histograms(p, summary)?));
    Ok(out)
}

fn success_map(
    spec: &Spec,
    p: &Prepared,
    layout: &Layout,
    summary: &Summary,
    map: &[String; 2],
) -> Result<Vec<u8>> {
    let col = |c: &str| layout.inputs.iter().position(|x| x == c).unwrap();
    let (ix, iy) = (col(&map[0]), col(&map[1]));
    let ip = spec.panels.as_deref().map(col);
    let panel_values = ip.map_or(vec![f64::NAN], |i| {
        unique(summary.rows.iter().map(|r| r.inputs[i]).collect())
    });
    let variants: Vec<&str> = p.controllers.iter().map(|c| c.0.as_str()).collect();
    let (pw, ph) = (560u32, 560u32);
    let (title_h, legend_h) = (70u32, 60u32);
    let (w, h) = (
        (pw * panel_values.len() as u32).max(1000),
        title_h + legend_h + ph * variants.len() as u32,
    );
    let xs_all = unique(summary.rows.iter().map(|r| r.inputs[ix]).collect());
    let ys_all = unique(summary.rows.iter().map(|r| r.inputs[iy]).collect());
    if xs_all.is_empty() || ys_all.is_empty() {
        return Err(anyhow!("plot: no finite values of {} / {}", map[0], map[1]));
    }
    let (ax, ay) = (Axis::new(xs_all), Axis::new(ys_all));
    let (xr, yr) = (ax.range(), ay.range());
    let is_x0 = |c: &str| c == "plant.x0[1]" || c == "plant.x0[2]";
    let roa_axes = is_x0(&map[0]) && is_x0(&map[1]) && map[0] != map[1] && !ax.ranked && !ay.ranked;
    let region = p.settings.region.clone();
    let title = spec.title.clone().unwrap_or_else(|| {
        format!(
            "Converged (||x({})|| <= {}) over {} and {}",
            spec.stop, p.settings.tolerance, map[0], map[1]
        )
    });
    render_aa(w, h, |root| {
        let s = SS as i32;
        let (top, rest) = root.split_vertically(title_h * SS);
        top.titled(&title, ("sans-serif", 26 * s)).map_err(pe)?;
        let (body, legend) = rest.split_vertically(ph * variants.len() as u32 * SS);
        let cells = body.split_evenly((variants.len(), panel_values.len()));
        for (vi, variant) in variants.iter().enumerate() {
            for (pi, pv) in panel_values.iter().enumerate() {
                let area = &cells[vi * panel_values.len() + pi];
                let rows: Vec<&Row> = summary
                    .rows
                    .iter()
                    .filter(|r| r.variant == *variant)
                    .filter(|r| match ip {
                        None => true,
                        Some(i) => r.inputs[i] == *pv,
                    })
                    .collect();
                let mut caption = if variants.len() > 1 {
                    format!("{variant} gains")
                } else {
                    String::new()
                };
                if let (Some(name), false) = (&spec.panels, pv.is_nan()) {
                    if !caption.is_empty() {
                        caption.push_str(", ");
                    }
                    caption.push_str(&format!("{name} = {pv}"));
                }
                let conv = rows.iter().filter(|r| r.metrics[0] == Some(1.0)).count();
                caption.push_str(&format!(
                    " ({:.0} % converged)",
                    100.0 * conv as f64 / rows.len().max(1) as f64
                ));
                let mut chart = ChartBuilder::on(area)
                    .caption(caption.trim(), ("sans-serif", 19 * s))
                    .margin(10 * s)
                    .x_label_area_size(44 * s)
                    .y_label_area_size(56 * s)
                    .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
                    .map_err(pe)?;
                chart
                    .configure_mesh()
                    .disable_mesh()
                    .x_desc(map[0].as_str())
                    .y_desc(map[1].as_str())
                    .x_labels(if ax.ranked { ax.vals.len().min(12) } else { 10 })
                    .y_labels(if ay.ranked { ay.vals.len().min(12) } else { 10 })
                    .x_label_formatter(&|p| ax.label(*p))
                    .y_label_formatter(&|p| ay.label(*p))
                    .axis_desc_style(("sans-serif", 17 * s))
                    .label_style(("sans-serif", 14 * s))
                    .draw()
                    .map_err(pe)?;
                // Cells of the grid: the fraction of the runs there (over the other quantities)
                // that converged; scattered samples (random, lhs) as dots.
                let px = |r: &Row| ax.pos(r.inputs[ix]);
                let py = |r: &Row| ay.pos(r.inputs[iy]);
                let xs = unique(rows.iter().map(|r| px(r)).collect());
                let ys = unique(rows.iter().map(|r| py(r)).collect());
                let gridded =
                    xs.len() * ys.len() <= 4 * rows.len().max(1) && xs.len() > 1 && ys.len() > 1;
                if gridded {
                    let mut acc = vec![(0usize, 0usize); xs.len() * ys.len()];
                    for r in &rows {
                        let (Ok(a), Ok(b)) = (
                            xs.binary_search_by(|v| v.total_cmp(&px(r))),
                            ys.binary_search_by(|v| v.total_cmp(&py(r))),
                        ) else {
                            continue;
                        };
                        let c = &mut acc[a * ys.len() + b];
                        c.1 += 1;
                        if r.metrics[0] == Some(1.0) {
                            c.0 += 1;
                        }
                    }
                    let half = |v: &[f64], k: usize| {
                        let lo = if k > 0 {
                            (v[k] - v[k - 1]) / 2.0
                        } else {
                            (v[1] - v[0]) / 2.0
                        };
                        let hi = if k + 1 < v.len() {
                            (v[k + 1] - v[k]) / 2.0
                        } else {
                            lo
                        };
                        (v[k] - lo, v[k] + hi)
                    };
                    chart
                        .draw_series((0..xs.len()).flat_map(|a| {
                            let acc = &acc;
                            let (xs, ys) = (&xs, &ys);
                            (0..ys.len()).filter_map(move |b| {
                                let (c, n) = acc[a * ys.len() + b];
                                (n > 0).then(|| {
                                    let (xa, xb) = half(xs, a);
                                    let (ya, yb) = half(ys, b);
                                    Rectangle::new(
                                        [(xa, ya), (xb, yb)],
                                        fraction_colour(c as f64 / n as f64).filled(),
                                    )
                                })
                            })
                        }))
                        .map_err(pe)?;
                } else {
                    chart
                        .draw_series(rows.iter().map(|r| {
                            let ok = r.metrics[0] == Some(1.0);
                            Circle::new(
                                (px(r), py(r)),
                                3 * s,
                                fraction_colour(if ok { 1.0 } else { 0.0 }).filled(),
                            )
                        }))
                        .map_err(pe)?;
                }
                if roa_axes {
                    if let Some(reg) = &region {
                        let (a, b) = if map[0] == "plant.x0[1]" {
                            (0, 1)
                        } else {
                            (1, 0)
                        };
                        let r = [reg[a], reg[b]];
                        chart
                            .draw_series(std::iter::once(PathElement::new(
                                vec![
                                    (r[0][0], r[1][0]),
                                    (r[0][1], r[1][0]),
                                    (r[0][1], r[1][1]),
                                    (r[0][0], r[1][1]),
                                    (r[0][0], r[1][0]),
                                ],
                                BLACK.stroke_width(s as u32),
                            )))
                            .map_err(pe)?;
                    }
                    if let Some(e) = p.certificates[vi].as_ref().and_then(roa_ellipse) {
                        let swap = map[0] == "plant.x0[2]";
                        chart
                            .draw_series(std::iter::once(PathElement::new(
                                e.iter()
                                    .map(|&(a, b)| if swap { (b, a) } else { (a, b) })
                                    .collect::<Vec<_>>(),
                                RGBColor(20, 40, 160).stroke_width(3 * s as u32),
                            )))
                            .map_err(pe)?;
                    }
                }
            }
        }
        let mut text = vec![
            "colour: the fraction of the runs in a cell that converged (red 0, green 1), over the quantities not shown"
                .to_string(),
        ];
        if roa_axes {
            text.push(
                "black: the model's region; blue: the design's region-of-attraction estimate for x_hat(0) = 0 (docs/certificate.md, 5 (b))"
                    .to_string(),
            );
        }
        for (i, t) in text.into_iter().enumerate() {
            legend
                .draw(&Text::new(
                    t,
                    (12 * s, (8 + 24 * i as i32) * s),
                    ("sans-serif", 15 * s).into_font(),
                ))
                .map_err(pe)?;
        }
        Ok(())
    })
}

fn histograms(p: &Prepared, summary: &Summary) -> Result<Vec<u8>> {
    // (column index in COLUMNS, caption, log10 axis)
    let panels: [(usize, &str, bool); 5] = [
        (2, "settling time [s]", false),
        (5, "sliding surface reached at [s]", false),
        (3, "max |u|", false),
        (4, "max ||x - x_hat||", false),
        (1, "log10 ||x(stop)||", true),
    ];
    let variants: Vec<&str> = p.controllers.iter().map(|c| c.0.as_str()).collect();
    let colours = [
        RGBColor(31, 90, 200),
        RGBColor(210, 50, 40),
        RGBColor(40, 150, 60),
        RGBColor(150, 70, 180),
    ];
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
        for (cell, (j, caption, log)) in cells.iter().zip(panels) {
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
                continue;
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
                let col = colours[vi % colours.len()];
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
        }
        // The sixth cell: counts by status and converged, as text.
        let mut lines = vec![format!("runs: {}", summary.rows.len())];
        let mut by: std::collections::BTreeMap<&str, usize> = Default::default();
        for r in &summary.rows {
            *by.entry(r.status.as_str()).or_default() += 1;
        }
        for (k, n) in by {
            lines.push(format!("status {k}: {n}"));
        }
        for v in &variants {
            let rs: Vec<&Row> = summary.rows.iter().filter(|r| r.variant == *v).collect();
            let c = rs.iter().filter(|r| r.metrics[0] == Some(1.0)).count();
            lines.push(format!("{v}: {c} of {} converged", rs.len()));
        }
        let _ = COLUMNS;
        for (i, l) in lines.iter().enumerate() {
            cells[5]
                .draw(&Text::new(
                    l.clone(),
                    (30 * s, (40 + 30 * i as i32) * s),
                    ("sans-serif", 18 * s).into_font(),
                ))
                .map_err(pe)?;
        }
        Ok(())
    })
}
