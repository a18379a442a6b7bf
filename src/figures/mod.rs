//! Figures: line plots, histograms, stacked time series and maps over the
//! plume, drawn with plotters on an RGB bitmap and encoded to PNG here (so
//! the same inputs give the same PNG bytes). The labels use DejaVu Sans,
//! embedded in the binary (`assets/fonts/`, its licence beside it) and
//! registered with plotters' `ab_glyph` backend: no system font is needed.
//!
//! * [`line_plot`] — series over a common x/y range with a legend.
//! * [`histogram`] — bars with marked values (e.g. a circular mean).
//! * [`stacked`] — panels sharing the time axis (paper Fig. 26).
//! * [`bars`] — grouped bars over named categories, with whiskers;
//!   [`overlaid_histograms`] — several samples' histograms on one axis.
//! * [`map`] — the 80 m x 80 m world: a raster (plume frame or heat map)
//!   with a colour bar, dots and paths, the 6 m circle, the source and a
//!   wind arrow (paper Figs. 6, 12, 17).

mod bars;
mod map;

use std::path::Path;
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::{Error, Result};

pub use bars::{bars, overlaid_histograms, BarGroup, HistSample};
pub use map::{map, Colormap, Dots, Map, Raster};

/// DejaVu Sans (Bitstream Vera licence, `assets/fonts/LICENSE`).
pub const FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
/// The family every figure uses.
pub const FAMILY: &str = "sans-serif";

/// Registers the embedded font with plotters (once per process).
pub fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        if plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).is_err() {
            panic!("the embedded DejaVu Sans does not parse");
        }
    });
}

pub(crate) type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;
pub(crate) type DrawResult = std::result::Result<(), Box<dyn std::error::Error>>;

/// Draws a `w` x `h` figure with `f` and writes it to `path` as PNG.
pub(crate) fn render(
    w: u32,
    h: u32,
    path: &Path,
    f: impl FnOnce(&Area) -> DrawResult,
) -> Result<()> {
    register_font();
    let mut buf = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        f(&root).map_err(|e| Error::Input(format!("drawing {}: {e}", path.display())))?;
        root.present()
            .map_err(|e| Error::Input(format!("drawing {}: {e}", path.display())))?;
    }
    crate::io::write_atomic(path, &encode_png(&buf, w, h)?)
}

/// RGB8 pixels to PNG bytes.
pub fn encode_png(px: &[u8], w: u32, h: u32) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut wr = enc
            .write_header()
            .map_err(|e| Error::Input(format!("PNG: {e}")))?;
        wr.write_image_data(px)
            .map_err(|e| Error::Input(format!("PNG: {e}")))?;
    }
    Ok(out)
}

/// Tick labels without trailing ".0".
pub(crate) fn tick(v: &f64) -> String {
    if (v - v.round()).abs() < 1e-9 {
        // + 0.0 turns -0 (a tick at -1e-17) into 0
        format!("{:.0}", v.round() + 0.0)
    } else {
        let t = format!("{:.3}", v);
        t.trim_end_matches('0').to_string()
    }
}

pub(crate) fn rgb(c: [u8; 3]) -> RGBColor {
    RGBColor(c[0], c[1], c[2])
}

/// Distinct line colours (Tableau 10).
pub const PALETTE: [[u8; 3]; 10] = [
    [31, 119, 180],
    [255, 127, 14],
    [44, 160, 44],
    [214, 39, 40],
    [148, 103, 189],
    [140, 86, 75],
    [227, 119, 194],
    [127, 127, 127],
    [188, 189, 34],
    [23, 190, 207],
];

/// Empirical CDF as a step line.
pub fn cdf(v: &[f64]) -> Vec<(f64, f64)> {
    let mut s: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    s.sort_by(|a, b| a.total_cmp(b));
    let n = s.len().max(1) as f64;
    let mut out = vec![(0.0, 0.0)];
    for (i, x) in s.iter().enumerate() {
        out.push((*x, i as f64 / n));
        out.push((*x, (i + 1) as f64 / n));
    }
    out
}

/// One line of a plot; an empty label keeps it out of the legend.
#[derive(Clone, Debug)]
pub struct Series {
    pub label: String,
    pub color: [u8; 3],
    pub points: Vec<(f64, f64)>,
}

/// The finite range of `points`, padded; never empty.
fn range(points: impl Iterator<Item = (f64, f64)>, pad_y: bool) -> (f64, f64, f64, f64) {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for (x, y) in points {
        if x.is_finite() && y.is_finite() {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
    }
    if x0 > x1 {
        (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
    }
    if x1 <= x0 {
        x1 = x0 + 1.0;
    }
    if y1 <= y0 {
        y0 -= 0.5;
        y1 += 0.5;
    }
    if pad_y {
        let p = (y1 - y0) * 0.05;
        y0 -= p;
        y1 += p;
    }
    (x0, x1, y0, y1)
}

/// Series over a common x/y range, with axes, grid, labels and a legend.
pub fn line_plot(
    title: &str,
    xlabel: &str,
    ylabel: &str,
    series: &[Series],
    path: &Path,
) -> Result<()> {
    let (x0, x1, y0, y1) = range(series.iter().flat_map(|s| s.points.iter().copied()), true);
    render(960, 600, path, |root| {
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(root)
            .caption(title, (FAMILY, 24))
            .margin(16)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        chart
            .configure_mesh()
            .x_desc(xlabel)
            .y_desc(ylabel)
            .label_style((FAMILY, 15))
            .axis_desc_style((FAMILY, 17))
            .light_line_style(RGBColor(235, 235, 235))
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .draw()?;
        let mut any_label = false;
        for s in series {
            let c = rgb(s.color);
            let pts: Vec<(f64, f64)> = s
                .points
                .iter()
                .copied()
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .collect();
            let drawn = chart.draw_series(LineSeries::new(pts, c.stroke_width(2)))?;
            if !s.label.is_empty() {
                any_label = true;
                drawn.label(s.label.clone()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 24, y)], c.stroke_width(3))
                });
            }
        }
        if any_label {
            chart
                .configure_series_labels()
                .label_font((FAMILY, 15))
                .background_style(WHITE.mix(0.9))
                .border_style(BLACK)
                .position(SeriesLabelPosition::UpperRight)
                .draw()?;
        }
        Ok(())
    })
}

/// A histogram of `counts` in bins of `width` from `lo`, with vertical
/// marks at `marks` (value, legend label).
#[allow(clippy::too_many_arguments)]
pub fn histogram(
    title: &str,
    xlabel: &str,
    ylabel: &str,
    lo: f64,
    width: f64,
    counts: &[f64],
    marks: &[(f64, String)],
    path: &Path,
) -> Result<()> {
    let hi = lo + width * counts.len() as f64;
    let top = counts.iter().copied().fold(0.0, f64::max).max(1e-9) * 1.1;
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
            .y_desc(ylabel)
            .label_style((FAMILY, 15))
            .axis_desc_style((FAMILY, 17))
            .light_line_style(RGBColor(235, 235, 235))
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .draw()?;
        let fill = rgb(PALETTE[0]);
        chart.draw_series(counts.iter().enumerate().map(|(i, &c)| {
            let a = lo + width * i as f64;
            Rectangle::new([(a, 0.0), (a + width, c)], fill.mix(0.8).filled())
        }))?;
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
        if !marks.is_empty() {
            chart
                .configure_series_labels()
                .label_font((FAMILY, 15))
                .background_style(WHITE.mix(0.9))
                .border_style(BLACK)
                .position(SeriesLabelPosition::UpperLeft)
                .draw()?;
        }
        Ok(())
    })
}

/// One panel of a stacked figure.
#[derive(Clone, Debug)]
pub struct Panel {
    pub ylabel: String,
    pub series: Vec<Series>,
    /// Fixed y range (e.g. [-1, 1] for activations); None: from the data.
    pub y: Option<(f64, f64)>,
}

/// Panels stacked vertically over one x axis (labelled on the last).
pub fn stacked(title: &str, xlabel: &str, panels: &[Panel], path: &Path) -> Result<()> {
    let (x0, x1, _, _) = range(
        panels
            .iter()
            .flat_map(|p| p.series.iter().flat_map(|s| s.points.iter().copied())),
        false,
    );
    let ph = 260u32;
    let h = 60 + ph * panels.len() as u32;
    render(1100, h, path, |root| {
        root.fill(&WHITE)?;
        let root = root.titled(title, (FAMILY, 24))?;
        let areas = root.split_evenly((panels.len(), 1));
        for (k, (p, area)) in panels.iter().zip(areas.iter()).enumerate() {
            let (_, _, d0, d1) =
                range(p.series.iter().flat_map(|s| s.points.iter().copied()), true);
            let (y0, y1) = p.y.unwrap_or((d0, d1));
            let last = k + 1 == panels.len();
            let mut chart = ChartBuilder::on(area)
                .margin_left(16)
                .margin_right(150)
                .margin_top(8)
                .x_label_area_size(if last { 50 } else { 24 })
                .y_label_area_size(70)
                .build_cartesian_2d(x0..x1, y0..y1)?;
            let mut mesh = chart.configure_mesh();
            mesh.y_desc(p.ylabel.as_str())
                .label_style((FAMILY, 14))
                .axis_desc_style((FAMILY, 16))
                .light_line_style(RGBColor(235, 235, 235))
                .x_label_formatter(&tick)
                .y_label_formatter(&tick);
            if last {
                mesh.x_desc(xlabel);
            }
            mesh.draw()?;
            for s in &p.series {
                let c = rgb(s.color);
                let drawn = chart.draw_series(LineSeries::new(
                    s.points.iter().copied().filter(|q| q.1.is_finite()),
                    c.stroke_width(1),
                ))?;
                if !s.label.is_empty() {
                    drawn.label(s.label.clone()).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(3))
                    });
                }
            }
            // legend in the right margin, in pixels of the panel
            let (w, _) = area.dim_in_pixel();
            let mut y = 14;
            for s in p.series.iter().filter(|s| !s.label.is_empty()) {
                let x = w as i32 - 140;
                area.draw(&PathElement::new(
                    vec![(x, y), (x + 22, y)],
                    rgb(s.color).stroke_width(3),
                ))?;
                area.draw(&Text::new(s.label.clone(), (x + 28, y - 7), (FAMILY, 13)))?;
                y += 17;
            }
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_labels_have_no_negative_zero_or_trailing_zeros() {
        assert_eq!(tick(&-1e-17), "0");
        assert_eq!(tick(&-0.0), "0");
        assert_eq!(tick(&-0.2), "-0.2");
        assert_eq!(tick(&2.5), "2.5");
        assert_eq!(tick(&100.0), "100");
    }

    #[test]
    fn figures_are_deterministic_pngs() {
        let dir = std::env::temp_dir().join(format!("gpuevo-fig-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let s = vec![Series {
            label: "a".into(),
            color: PALETTE[0],
            points: (0..50)
                .map(|i| (i as f64, (i as f64 * 0.2).sin()))
                .collect(),
        }];
        let (a, b) = (dir.join("a.png"), dir.join("b.png"));
        line_plot("t", "x (s)", "y", &s, &a).unwrap();
        line_plot("t", "x (s)", "y", &s, &b).unwrap();
        let (ba, bb) = (std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
        assert_eq!(&ba[..8], b"\x89PNG\r\n\x1a\n");
        assert_eq!(ba, bb);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
