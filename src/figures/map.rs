//! Maps of the world in metres: an optional raster (a plume frame, a heat
//! map) with its colour bar, dots and paths on top, the dashed near-source
//! circle, the source and a wind arrow.

use std::path::Path;

use plotters::prelude::*;

use plotters::coord::types::RangedCoordf64;

use super::{render, rgb, tick, Area, DrawResult, Series, FAMILY};
use crate::error::Result;

/// How raster values become colours.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Colormap {
    /// Odor: slate grey at 0 through teal to yellow (white and black
    /// markers stay visible on every shade).
    Plume,
    /// A viridis-like ramp for probabilities and means.
    Viridis,
    /// Black at 0 to white at 1 (the paper's class maps, Fig. 7 right).
    Grey,
    /// White at 0 to black at 1 (the paper's distance maps, Fig. 7 left).
    GreyReversed,
}

impl Colormap {
    /// The colour of `t` in [0, 1].
    pub fn at(self, t: f64) -> [u8; 3] {
        let stops: &[[f64; 3]] = match self {
            Colormap::Plume => &[
                [150.0, 158.0, 170.0],
                [90.0, 150.0, 170.0],
                [60.0, 170.0, 120.0],
                [200.0, 200.0, 50.0],
                [250.0, 130.0, 40.0],
            ],
            Colormap::Grey => &[[0.0; 3], [255.0; 3]],
            Colormap::GreyReversed => &[[255.0; 3], [0.0; 3]],
            Colormap::Viridis => &[
                [68.0, 1.0, 84.0],
                [59.0, 82.0, 139.0],
                [33.0, 145.0, 140.0],
                [94.0, 201.0, 98.0],
                [253.0, 231.0, 37.0],
            ],
        };
        let t = if t.is_finite() {
            t.clamp(0.0, 1.0)
        } else {
            0.0
        };
        let f = t * (stops.len() - 1) as f64;
        let i = (f.floor() as usize).min(stops.len() - 2);
        let u = f - i as f64;
        let (a, b) = (stops[i], stops[i + 1]);
        std::array::from_fn(|k| (a[k] + (b[k] - a[k]) * u).round() as u8)
    }
}

/// A raster of `nx` x `ny` cells of side `cell` from (x0, y0), row-major
/// with row 0 at y0; NaN cells are left blank.
#[derive(Clone, Debug)]
pub struct Raster<'a> {
    pub nx: usize,
    pub ny: usize,
    pub x0: f64,
    pub y0: f64,
    pub cell: f64,
    pub values: &'a [f64],
    pub vmin: f64,
    pub vmax: f64,
    /// Colour-bar label (with unit).
    pub label: String,
    pub cmap: Colormap,
}

/// Markers of one kind.
#[derive(Clone, Debug)]
pub struct Dots {
    pub points: Vec<(f64, f64)>,
    pub fill: [u8; 3],
    pub stroke: [u8; 3],
    pub size: u32,
    /// Legend entry; empty: none.
    pub label: String,
}

/// A map figure.
#[derive(Clone, Debug)]
pub struct Map<'a> {
    pub title: String,
    /// x0, x1, y0, y1 (m).
    pub extent: [f64; 4],
    pub raster: Option<Raster<'a>>,
    pub paths: Vec<Series>,
    pub dots: Vec<Dots>,
    /// The source (NaN: none drawn).
    pub source: [f64; 2],
    /// Near-source radius (m), drawn dashed (0: none).
    pub radius: f64,
    /// Mean wind (the direction it blows toward; any length).
    pub wind: [f64; 2],
    /// Side of the plume area, outlined when the extent is larger.
    pub area: f64,
}

/// The chart of a map (metres on both axes).
type Chart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Draws `m` to `path`: the axes, then in this order the raster, the
/// area's outline, the paths, the dots, the near-source circle and the
/// source, the wind arrow, the legend, and the raster's colour bar.
pub fn map(m: &Map, path: &Path) -> Result<()> {
    let [x0, x1, y0, y1] = m.extent;
    let bar_w = if m.raster.is_some() { 130 } else { 0 };
    let side = 760u32;
    render(side + bar_w, side + 20, path, |root| {
        root.fill(&WHITE)?;
        let (left, right) = root.split_horizontally(side);
        let mut chart = ChartBuilder::on(&left)
            .caption(m.title.as_str(), (FAMILY, 22))
            .margin(14)
            .x_label_area_size(48)
            .y_label_area_size(58)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("x (m)")
            .y_desc("y (m)")
            .label_style((FAMILY, 15))
            .axis_desc_style((FAMILY, 17))
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .draw()?;
        if let Some(r) = &m.raster {
            draw_raster(&mut chart, r)?;
        }
        if m.area > 0.0 && (x0 < 0.0 || x1 > m.area || y0 < 0.0 || y1 > m.area) {
            let a = m.area;
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(0.0, 0.0), (a, 0.0), (a, a), (0.0, a), (0.0, 0.0)],
                RGBColor(90, 90, 90).stroke_width(1),
            )))?;
        }
        draw_paths(&mut chart, &m.paths)?;
        draw_dots(&mut chart, &m.dots)?;
        draw_source(&mut chart, m.source, m.radius)?;
        draw_wind(&mut chart, m.wind, m.extent)?;
        chart
            .configure_series_labels()
            .label_font((FAMILY, 14))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::LowerLeft)
            .draw()?;
        if let Some(r) = &m.raster {
            colour_bar(&right, r)?;
        }
        Ok(())
    })
}

/// The raster's cells (NaN cells left blank).
fn draw_raster<'a, 'b: 'a>(chart: &mut Chart<'a, 'b>, r: &Raster) -> DrawResult {
    let span = (r.vmax - r.vmin).max(1e-12);
    chart.draw_series((0..r.ny).flat_map(|j| {
        (0..r.nx).filter_map(move |i| {
            let v = r.values[j * r.nx + i];
            if !v.is_finite() {
                return None;
            }
            let (a, b) = (r.x0 + i as f64 * r.cell, r.y0 + j as f64 * r.cell);
            let c = rgb(r.cmap.at((v - r.vmin) / span));
            Some(Rectangle::new(
                [(a, b), (a + r.cell, b + r.cell)],
                c.filled(),
            ))
        })
    }))?;
    Ok(())
}

/// The paths, each broken where the random toroid moved the robot.
fn draw_paths<'a, 'b: 'a>(chart: &mut Chart<'a, 'b>, paths: &[Series]) -> DrawResult {
    for s in paths {
        let c = rgb(s.color);
        let mut seg: Vec<(f64, f64)> = Vec::new();
        let mut segs = Vec::new();
        for &p in &s.points {
            if let Some(&q) = seg.last() {
                let (dx, dy): (f64, f64) = (p.0 - q.0, p.1 - q.1);
                if dx.hypot(dy) > 5.0 {
                    segs.push(std::mem::take(&mut seg));
                }
            }
            seg.push(p);
        }
        segs.push(seg);
        for (k, sg) in segs.into_iter().enumerate() {
            let d = chart.draw_series(LineSeries::new(sg, c.stroke_width(2)))?;
            if k == 0 && !s.label.is_empty() {
                d.label(s.label.clone()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(3))
                });
            }
        }
    }
    Ok(())
}

/// The dots, each kind with its legend entry.
fn draw_dots<'a, 'b: 'a>(chart: &mut Chart<'a, 'b>, dots: &[Dots]) -> DrawResult {
    for d in dots {
        let (f, s, size) = (rgb(d.fill), rgb(d.stroke), d.size);
        let drawn = chart.draw_series(d.points.iter().map(|&p| {
            EmptyElement::at(p)
                + Circle::new((0, 0), size, f.filled())
                + Circle::new((0, 0), size, s.stroke_width(1))
        }))?;
        if !d.label.is_empty() {
            drawn.label(d.label.clone()).legend(move |(x, y)| {
                EmptyElement::at((x + 8, y))
                    + Circle::new((0, 0), 5, f.filled())
                    + Circle::new((0, 0), 5, s.stroke_width(1))
            });
        }
    }
    Ok(())
}

/// The near-source circle of `radius`, dashed, and the source (a NaN
/// source: neither).
fn draw_source<'a, 'b: 'a>(chart: &mut Chart<'a, 'b>, source: [f64; 2], radius: f64) -> DrawResult {
    let red = RGBColor(200, 20, 20);
    let has_source = source[0].is_finite() && source[1].is_finite();
    let n = 48;
    let ring: Vec<PathElement<(f64, f64)>> = (0..n)
        .step_by(2)
        .map(|i| {
            let a = |k: usize| std::f64::consts::TAU * k as f64 / n as f64;
            let p = |k| {
                (
                    source[0] + radius * a(k).cos(),
                    source[1] + radius * a(k).sin(),
                )
            };
            PathElement::new(vec![p(i), p(i + 1)], red.stroke_width(2))
        })
        .collect();
    if has_source && radius > 0.0 {
        chart
            .draw_series(ring)?
            .label(format!("{} m around the source", radius))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], red.stroke_width(2)));
    }
    if has_source {
        chart
            .draw_series(std::iter::once(
                EmptyElement::at((source[0], source[1]))
                    + Cross::new((0, 0), 7, red.stroke_width(3)),
            ))?
            .label("source")
            .legend(move |(x, y)| Cross::new((x + 8, y), 5, red.stroke_width(2)));
    }
    Ok(())
}

/// The wind arrow in the top-left corner of `extent`, 12% of the width
/// long, labelled with a white halo (readable on dark rasters too); none
/// for a zero wind.
fn draw_wind<'a, 'b: 'a>(
    chart: &mut Chart<'a, 'b>,
    wind: [f64; 2],
    extent: [f64; 4],
) -> DrawResult {
    let [x0, x1, y0, y1] = extent;
    let (wx, wy) = (wind[0], wind[1]);
    let wl = wx.hypot(wy);
    if wl <= 0.0 {
        return Ok(());
    }
    let len = 0.12 * (x1 - x0);
    let (ux, uy) = (wx / wl, wy / wl);
    let a = (x0 + 0.05 * (x1 - x0), y1 - 0.06 * (y1 - y0));
    let b = (a.0 + len * ux, a.1 + len * uy);
    let head = 0.3 * len;
    let side = |s: f64| {
        let (c, sn) = ((150f64).to_radians().cos(), s * (150f64).to_radians().sin());
        (
            b.0 + head * (ux * c - uy * sn),
            b.1 + head * (ux * sn + uy * c),
        )
    };
    let (halo, k) = (WHITE.stroke_width(7), BLACK.stroke_width(3));
    chart.draw_series(vec![
        PathElement::new(vec![a, b], halo),
        PathElement::new(vec![side(1.0), b, side(-1.0)], halo),
        PathElement::new(vec![a, b], k),
        PathElement::new(vec![side(1.0), b, side(-1.0)], k),
    ])?;
    let at = (a.0, a.1 - 0.02 * (y1 - y0));
    let (dx, dy) = (0.0015 * (x1 - x0), 0.0015 * (y1 - y0));
    chart.draw_series(
        [(-dx, 0.0), (dx, 0.0), (0.0, -dy), (0.0, dy)]
            .into_iter()
            .map(|(ox, oy)| {
                Text::new(
                    "wind",
                    (at.0 + ox, at.1 + oy),
                    (FAMILY, 16).into_font().color(&WHITE),
                )
            }),
    )?;
    chart.draw_series(std::iter::once(Text::new(
        "wind",
        at,
        (FAMILY, 16).into_font().color(&BLACK),
    )))?;
    Ok(())
}

/// The raster's colour bar, on `area` right of the map.
fn colour_bar(area: &Area, r: &Raster) -> DrawResult {
    let mut bar = ChartBuilder::on(area)
        .margin_top(50)
        .margin_bottom(62)
        .margin_right(58)
        .margin_left(6)
        .y_label_area_size(0)
        .right_y_label_area_size(52)
        .build_cartesian_2d(0.0..1.0, r.vmin..r.vmax)?;
    bar.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc(r.label.as_str())
        .label_style((FAMILY, 14))
        .axis_desc_style((FAMILY, 15))
        .y_label_formatter(&tick)
        .draw()?;
    let steps = 120;
    let span = r.vmax - r.vmin;
    bar.draw_series((0..steps).map(|i| {
        let a = r.vmin + span * i as f64 / steps as f64;
        let b = r.vmin + span * (i + 1) as f64 / steps as f64;
        let c = rgb(r.cmap.at((i as f64 + 0.5) / steps as f64));
        Rectangle::new([(0.0, a), (1.0, b)], c.filled())
    }))?;
    Ok(())
}
