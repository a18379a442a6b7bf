//! Grouped bars over named categories (with optional whiskers) and
//! histograms of several samples overlaid on one axis (normalised to
//! fractions, so samples of different sizes compare).

use std::path::Path;

use plotters::prelude::*;

use super::{render, rgb, tick, FAMILY, PALETTE};
use crate::error::Result;

/// One group of bars: a value per category (`None`: no bar), optional
/// whiskers (low, high) per category.
#[derive(Clone, Debug)]
pub struct BarGroup {
    pub label: String,
    pub values: Vec<Option<f64>>,
    pub whiskers: Option<Vec<Option<(f64, f64)>>>,
}

/// Grouped bars: one slot per category, the groups side by side in it.
pub fn bars(
    title: &str,
    xlabel: &str,
    ylabel: &str,
    categories: &[String],
    groups: &[BarGroup],
    y: Option<(f64, f64)>,
    path: &Path,
) -> Result<()> {
    let n = categories.len().max(1);
    let (y0, y1) = y.unwrap_or_else(|| {
        let vals = groups.iter().flat_map(|g| g.values.iter().flatten());
        let (lo, hi) = vals.fold((0.0f64, 0.0f64), |(a, b), &v| (a.min(v), b.max(v)));
        let pad = ((hi - lo) * 0.08).max(1e-9);
        (lo - pad, hi + pad)
    });
    let cats = categories.to_vec();
    render(960, 600, path, |root| {
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(root)
            .caption(title, (FAMILY, 24))
            .margin(16)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d(-0.5..(n as f64 - 0.5), y0..y1)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(n + 1)
            .x_label_formatter(&|v: &f64| {
                let i = v.round();
                if (v - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < cats.len() {
                    cats[i as usize].clone()
                } else {
                    String::new()
                }
            })
            .x_desc(xlabel)
            .y_desc(ylabel)
            .label_style((FAMILY, 15))
            .axis_desc_style((FAMILY, 17))
            .light_line_style(RGBColor(235, 235, 235))
            .y_label_formatter(&tick)
            .draw()?;
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(-0.5, 0.0), (n as f64 - 0.5, 0.0)],
            BLACK.stroke_width(1),
        )))?;
        let k = groups.len().max(1) as f64;
        let slot = 0.8 / k;
        for (gi, g) in groups.iter().enumerate() {
            let c = rgb(PALETTE[gi % PALETTE.len()]);
            let x = |i: usize| i as f64 - 0.4 + slot * gi as f64;
            let drawn = chart.draw_series(g.values.iter().enumerate().filter_map(|(i, v)| {
                v.map(|v| {
                    Rectangle::new(
                        [(x(i) + 0.1 * slot, 0.0), (x(i) + 0.9 * slot, v)],
                        c.mix(0.85).filled(),
                    )
                })
            }))?;
            drawn.label(g.label.clone()).legend(move |(x, y)| {
                Rectangle::new([(x, y - 6), (x + 18, y + 6)], c.mix(0.85).filled())
            });
            if let Some(w) = &g.whiskers {
                chart.draw_series(w.iter().enumerate().filter_map(|(i, v)| {
                    v.map(|(lo, hi)| {
                        let m = x(i) + 0.5 * slot;
                        PathElement::new(vec![(m, lo), (m, hi)], BLACK.stroke_width(2))
                    })
                }))?;
            }
        }
        chart
            .configure_series_labels()
            .label_font((FAMILY, 15))
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()?;
        Ok(())
    })
}

/// One sample of an overlaid histogram: counts in the common bins.
#[derive(Clone, Debug)]
pub struct HistSample {
    pub label: String,
    pub color: [u8; 3],
    pub counts: Vec<f64>,
}

/// Histograms of several samples in bins of `width` from `lo`, each
/// normalised to fractions of its own total, drawn translucent over each
/// other, with vertical marks (value, label).
#[allow(clippy::too_many_arguments)]
pub fn overlaid_histograms(
    title: &str,
    xlabel: &str,
    lo: f64,
    width: f64,
    samples: &[HistSample],
    marks: &[(f64, String)],
    path: &Path,
) -> Result<()> {
    let bins = samples.iter().map(|s| s.counts.len()).max().unwrap_or(1);
    let hi = lo + width * bins as f64;
    let fracs: Vec<Vec<f64>> = samples
        .iter()
        .map(|s| {
            let t: f64 = s.counts.iter().sum();
            s.counts.iter().map(|c| c / t.max(1e-300)).collect()
        })
        .collect();
    let top = fracs
        .iter()
        .flatten()
        .copied()
        .fold(0.0, f64::max)
        .max(1e-9)
        * 1.1;
    render(900, 560, path, |root| {
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(root)
            .caption(title, (FAMILY, 24))
            .margin(16)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d(lo..hi, 0.0..top)?;
        chart
            .configure_mesh()
            .x_desc(xlabel)
            .y_desc("fraction of the sample's steps")
            .label_style((FAMILY, 15))
            .axis_desc_style((FAMILY, 17))
            .light_line_style(RGBColor(235, 235, 235))
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .draw()?;
        for (s, f) in samples.iter().zip(&fracs) {
            let c = rgb(s.color);
            let drawn = chart.draw_series(f.iter().enumerate().map(|(i, &v)| {
                let a = lo + width * i as f64;
                Rectangle::new([(a, 0.0), (a + width, v)], c.mix(0.45).filled())
            }))?;
            drawn.label(s.label.clone()).legend(move |(x, y)| {
                Rectangle::new([(x, y - 6), (x + 18, y + 6)], c.mix(0.6).filled())
            });
            // the outline as a step line, so overlapping bars stay readable
            let mut pts = vec![(lo, 0.0)];
            for (i, &v) in f.iter().enumerate() {
                let a = lo + width * i as f64;
                pts.push((a, v));
                pts.push((a + width, v));
            }
            pts.push((hi, 0.0));
            chart.draw_series(LineSeries::new(pts, c.stroke_width(2)))?;
        }
        for (i, (v, label)) in marks.iter().enumerate() {
            let c = rgb(PALETTE[(i + 3) % PALETTE.len()]);
            chart
                .draw_series(LineSeries::new(
                    vec![(*v, 0.0), (*v, top)],
                    c.stroke_width(2),
                ))?
                .label(label.clone())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 24, y)], c.stroke_width(3))
                });
        }
        chart
            .configure_series_labels()
            .label_font((FAMILY, 15))
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperLeft)
            .draw()?;
        Ok(())
    })
}
