//! `success_map.png`: where the loop converged over two varied quantities, one panel per
//! controller and per value of `plots.panels`, with the model's region and the design's
//! region-of-attraction estimate when the axes are x0[1] and x0[2].

use super::{fraction_colour, pe, render_aa, roa_ellipse, unique, Area, Axis, SS};
use crate::sweep::export::Prepared;
use crate::sweep::spec::Spec;
use crate::sweep::summary::{Row, Summary};
use crate::sweep::table::Layout;
use anyhow::{anyhow, Result};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

type Chart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// What every panel shares: the columns of the two axes (and of the panels), the axes, and
/// whether the region and the estimate are drawn.
struct Map<'a> {
    spec: &'a Spec,
    p: &'a Prepared,
    summary: &'a Summary,
    names: &'a [String; 2],
    ix: usize,
    iy: usize,
    ip: Option<usize>,
    ax: Axis,
    ay: Axis,
    roa_axes: bool,
}

pub(super) fn success_map(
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
    let is_x0 = |c: &str| c == "plant.x0[1]" || c == "plant.x0[2]";
    let roa_axes = is_x0(&map[0]) && is_x0(&map[1]) && map[0] != map[1] && !ax.ranked && !ay.ranked;
    let title = spec.title.clone().unwrap_or_else(|| {
        format!(
            "Converged (||x({})|| <= {}) over {} and {}",
            spec.stop, p.settings.tolerance, map[0], map[1]
        )
    });
    let m = Map {
        spec,
        p,
        summary,
        names: map,
        ix,
        iy,
        ip,
        ax,
        ay,
        roa_axes,
    };
    render_aa(w, h, |root| {
        let (top, rest) = root.split_vertically(title_h * SS);
        top.titled(&title, ("sans-serif", 26 * SS as i32))
            .map_err(pe)?;
        let (body, legend) = rest.split_vertically(ph * variants.len() as u32 * SS);
        let cells = body.split_evenly((variants.len(), panel_values.len()));
        for vi in 0..variants.len() {
            for (pi, pv) in panel_values.iter().enumerate() {
                let area = &cells[vi * panel_values.len() + pi];
                m.panel(area, &variants, vi, *pv)?;
            }
        }
        m.legend(&legend)
    })
}

impl Map<'_> {
    fn px(&self, r: &Row) -> f64 {
        self.ax.pos(r.inputs[self.ix])
    }

    fn py(&self, r: &Row) -> f64 {
        self.ay.pos(r.inputs[self.iy])
    }

    /// One panel: controller `variants[vi]`, panel value `pv` (NaN without `plots.panels`).
    fn panel(&self, area: &Area, variants: &[&str], vi: usize, pv: f64) -> Result<()> {
        let s = SS as i32;
        let variant = variants[vi];
        let rows: Vec<&Row> = self
            .summary
            .rows
            .iter()
            .filter(|r| r.variant == variant)
            .filter(|r| match self.ip {
                None => true,
                Some(i) => r.inputs[i] == pv,
            })
            .collect();
        let mut caption = if variants.len() > 1 {
            format!("{variant} gains")
        } else {
            String::new()
        };
        if let (Some(name), false) = (&self.spec.panels, pv.is_nan()) {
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
        let (xr, yr) = (self.ax.range(), self.ay.range());
        let (ax, ay) = (&self.ax, &self.ay);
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
            .x_desc(self.names[0].as_str())
            .y_desc(self.names[1].as_str())
            .x_labels(if ax.ranked { ax.vals.len().min(12) } else { 10 })
            .y_labels(if ay.ranked { ay.vals.len().min(12) } else { 10 })
            .x_label_formatter(&|p| ax.label(*p))
            .y_label_formatter(&|p| ay.label(*p))
            .axis_desc_style(("sans-serif", 17 * s))
            .label_style(("sans-serif", 14 * s))
            .draw()
            .map_err(pe)?;
        self.runs(&mut chart, &rows)?;
        if self.roa_axes {
            self.regions(&mut chart, vi)?;
        }
        Ok(())
    }

    /// Cells of the grid: the fraction of the runs there (over the other quantities) that
    /// converged; scattered samples (random, lhs) as dots.
    fn runs(&self, chart: &mut Chart, rows: &[&Row]) -> Result<()> {
        let xs = unique(rows.iter().map(|r| self.px(r)).collect());
        let ys = unique(rows.iter().map(|r| self.py(r)).collect());
        let gridded = xs.len() * ys.len() <= 4 * rows.len().max(1) && xs.len() > 1 && ys.len() > 1;
        if !gridded {
            chart
                .draw_series(rows.iter().map(|r| {
                    let ok = r.metrics[0] == Some(1.0);
                    Circle::new(
                        (self.px(r), self.py(r)),
                        3 * SS as i32,
                        fraction_colour(if ok { 1.0 } else { 0.0 }).filled(),
                    )
                }))
                .map_err(pe)?;
            return Ok(());
        }
        let mut acc = vec![(0usize, 0usize); xs.len() * ys.len()];
        for r in rows {
            let (Ok(a), Ok(b)) = (
                xs.binary_search_by(|v| v.total_cmp(&self.px(r))),
                ys.binary_search_by(|v| v.total_cmp(&self.py(r))),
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
        Ok(())
    }

    /// The model's region (black) and controller `vi`'s region-of-attraction estimate (blue).
    fn regions(&self, chart: &mut Chart, vi: usize) -> Result<()> {
        let s = SS as i32;
        let map = self.names;
        if let Some(reg) = &self.p.settings.region {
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
        if let Some(e) = self.p.certificates[vi].as_ref().and_then(roa_ellipse) {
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
        Ok(())
    }

    fn legend(&self, legend: &Area) -> Result<()> {
        let s = SS as i32;
        let mut text = vec![
            "colour: the fraction of the runs in a cell that converged (red 0, green 1), over the quantities not shown"
                .to_string(),
        ];
        if self.roa_axes {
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
    }
}
