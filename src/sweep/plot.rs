//! The sweep's PNGs, drawn at twice their size and averaged down 2 x 2 (anti-aliased lines and
//! text): `success_map.png`, where the loop converged over two varied quantities (one panel per
//! controller and per value of `plots.panels`), with the design's region-of-attraction estimate
//! and the model's region; `histograms.png`, the metrics of the runs that finished.

mod histograms;
mod map;
mod roa;

pub use roa::roa_ellipse;

use super::export::Prepared;
use super::spec::Spec;
use super::summary::Summary;
use super::table::Layout;
use crate::cosim::plot::{downsample, encode_png, ensure_font};
use anyhow::{anyhow, Result};
use plotters::coord::Shift;
use plotters::prelude::*;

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
            map::success_map(spec, p, layout, summary, &map)?,
        ));
    }
    out.push((
        "histograms.png".to_string(),
        histograms::histograms(p, summary)?,
    ));
    Ok(out)
}
