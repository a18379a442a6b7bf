//! Summary statistics of a scenario: how much of the plume area a robot can
//! sense (the paper's 22.0% / 1.99% figures), concentration and wind.

use serde::Serialize;

use super::Scenario;

#[derive(Clone, Debug, Serialize)]
pub struct PlumeStats {
    pub preset: String,
    pub seed: u64,
    pub frames: u32,
    pub nx: u32,
    pub ny: u32,
    pub cell_m: f32,
    pub area_m: f32,
    pub threshold: u8,
    /// Mean over frames of the fraction of plume-area cells whose reading is
    /// non-zero once the threshold is applied (reading = c if c >= C else 0).
    pub sensed_fraction: f64,
    /// Standard deviation over frames of that fraction.
    pub sensed_fraction_std: f64,
    /// The same sensed area over the whole world, plume area plus border
    /// ((area + 2 border)^2; the border never holds odor): the paper's
    /// "total area including the border".
    pub sensed_fraction_world: f64,
    /// Mean concentration over cells with a non-zero reading.
    pub mean_sensed_conc: f64,
    pub max_conc: u8,
    /// Mean wind over frames and over the wind-grid nodes inside the plume area (m/s).
    pub mean_wind: [f64; 2],
    /// Mean wind speed over the same nodes (m/s).
    pub mean_wind_speed: f64,
    /// Std of the wind direction at the source over frames (degrees).
    pub wind_direction_std_deg: f64,
    pub source: [f32; 2],
    pub backend: String,
    /// Sensed fraction per band along x (`plume stats --by-x`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub by_x: Option<Vec<XBand>>,
    /// Readings near the source (`plume stats --near R`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub near: Option<Near>,
    /// Cross-wind profile of presence and temporal variability downwind of
    /// the source (`plume stats --edge`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub edge: Option<Edge>,
    /// Presence just upwind and just downwind of the source (`plume stats
    /// --edge`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub source_sides: Option<SourceSides>,
}

/// One cross-wind band of the `--edge` profile.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct YBand {
    pub y_lo: f32,
    pub y_hi: f32,
    /// Mean over the band's cells (downwind range) of the fraction of frames
    /// with a non-zero reading (c >= C_thr).
    pub sensed_fraction: f64,
    /// Mean reading over the band's cells and frames (zeros included).
    pub mean_reading: f64,
    /// Mean over the band's cells with a mean reading >= 0.5 of the
    /// temporal coefficient of variation (std / mean over frames) of the
    /// reading; null when no cell qualifies.
    pub cv: Option<f64>,
    /// Mean over the band's cells of the temporal standard deviation of the
    /// reading (zeros included): the paper's "variance" of section 3.2, in
    /// reading units.
    pub std: f64,
}

/// The cross-wind profile (`--edge`): bands of `band_m` in y over the
/// downwind range x in [`x_lo`, area) (from 8 m downwind of the source).
/// The centre band is the one with the highest mean reading; the border
/// bands are those whose mean reading lies between 5% and 25% of the
/// centre's (the plume's flanks, beyond its core).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Edge {
    pub x_lo: f32,
    pub band_m: f32,
    pub bands: Vec<YBand>,
    pub centre_y: f32,
    pub centre_cv: Option<f64>,
    /// Mean CV of the border bands (null when there are none).
    pub border_cv: Option<f64>,
    /// Temporal std of the centre band and mean std of the border bands.
    pub centre_std: f64,
    pub border_std: Option<f64>,
    /// Mean sensed fraction of the border bands.
    pub border_sensed_fraction: Option<f64>,
}

/// Fraction of cell-frames with a non-zero reading (c >= C_thr) in two
/// boxes beside the source: `upwind` x in [sx - 6, sx - 1) and `downwind`
/// x in [sx + 1, sx + 6), both |y - sy| < 3 m (paper 4.2: "the probability
/// of sensing a puff is practically zero up-wind of the source, while
/// considerable just downwind").
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct SourceSides {
    pub upwind: f64,
    pub downwind: f64,
}

/// One band of the along-x profile.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct XBand {
    pub x_lo: f32,
    pub x_hi: f32,
    /// Mean over frames of the fraction of the band's cells with a non-zero reading.
    pub sensed_fraction: f64,
    /// Mean reading over the band's cells and frames (zeros included).
    pub mean_reading: f64,
}

/// Readings within `radius_m` of the source (cell centres), over all frames.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Near {
    pub radius_m: f32,
    pub cells: usize,
    /// Mean reading over the disk's cells and all frames (zeros included).
    pub mean_reading: f64,
    /// The same over the downwind half of the disk (x >= source x).
    pub mean_reading_downwind: f64,
    /// Mean of the non-zero readings in the disk.
    pub mean_nonzero_reading: f64,
    /// Fraction of the disk's cell-frames with a non-zero reading.
    pub sensed_fraction: f64,
    /// The largest temporal mean reading of a cell in the disk: what a
    /// robot parked on the best spot near the source senses on average.
    pub peak_mean_reading: f64,
    /// Where that cell lies relative to the source (m, x downwind).
    pub peak_offset_m: [f32; 2],
}

/// Sensed fraction and mean reading per `band_m`-wide band along x.
pub fn by_x(s: &Scenario, threshold: u8, band_m: f32) -> Vec<XBand> {
    let i = &s.info;
    let (nx, ny) = (i.nx as usize, i.ny as usize);
    let nb = (i.area / band_m).ceil().max(1.0) as usize;
    let band_of: Vec<usize> = (0..nx)
        .map(|x| ((((x as f32 + 0.5) * i.cell) / band_m) as usize).min(nb - 1))
        .collect();
    let mut cells = vec![0u64; nb];
    for &b in &band_of {
        cells[b] += ny as u64;
    }
    let (mut hit, mut sum) = (vec![0u64; nb], vec![0u64; nb]);
    for k in 0..i.frames {
        let f = s.frame(k);
        for row in f.chunks(nx) {
            for (x, &c) in row.iter().enumerate() {
                let r = reading(c, threshold);
                if r != 0 {
                    hit[band_of[x]] += 1;
                    sum[band_of[x]] += r as u64;
                }
            }
        }
    }
    let n = i.frames.max(1) as f64;
    (0..nb)
        .map(|b| XBand {
            x_lo: b as f32 * band_m,
            x_hi: ((b + 1) as f32 * band_m).min(i.area),
            sensed_fraction: hit[b] as f64 / (cells[b] as f64 * n),
            mean_reading: sum[b] as f64 / (cells[b] as f64 * n),
        })
        .collect()
}

/// Readings within `radius_m` of the source.
pub fn near(s: &Scenario, threshold: u8, radius_m: f32) -> Near {
    let i = &s.info;
    let nx = i.nx as usize;
    let mut disk = Vec::new();
    let mut downwind = Vec::new();
    for y in 0..i.ny as usize {
        for x in 0..nx {
            let cx = (x as f32 + 0.5) * i.cell - i.source[0];
            let cy = (y as f32 + 0.5) * i.cell - i.source[1];
            if cx * cx + cy * cy <= radius_m * radius_m {
                disk.push(y * nx + x);
                if cx >= 0.0 {
                    downwind.push(y * nx + x);
                }
            }
        }
    }
    let (mut sum, mut sum_dw, mut hits) = (0u64, 0u64, 0u64);
    let mut per_cell = vec![0u64; disk.len()];
    for k in 0..i.frames {
        let f = s.frame(k);
        for (j, &c) in disk.iter().enumerate() {
            let r = reading(f[c], threshold) as u64;
            sum += r;
            per_cell[j] += r;
            hits += (r != 0) as u64;
        }
        for &c in &downwind {
            sum_dw += reading(f[c], threshold) as u64;
        }
    }
    let n = i.frames.max(1) as f64;
    let cells = disk.len().max(1) as f64;
    let (mut peak, mut at) = (0u64, None);
    for (j, &v) in per_cell.iter().enumerate() {
        if v > peak {
            (peak, at) = (v, Some(disk[j]));
        }
    }
    let peak_offset_m = at.map_or([0.0; 2], |c| {
        [
            ((c % nx) as f32 + 0.5) * i.cell - i.source[0],
            ((c / nx) as f32 + 0.5) * i.cell - i.source[1],
        ]
    });
    Near {
        peak_mean_reading: peak as f64 / n,
        peak_offset_m,
        radius_m,
        cells: disk.len(),
        mean_reading: sum as f64 / (cells * n),
        mean_reading_downwind: sum_dw as f64 / (downwind.len().max(1) as f64 * n),
        mean_nonzero_reading: if hits > 0 {
            sum as f64 / hits as f64
        } else {
            0.0
        },
        sensed_fraction: hits as f64 / (cells * n),
    }
}

/// The cross-wind profile of [`Edge`] with bands of `band_m`.
pub fn edge(s: &Scenario, threshold: u8, band_m: f32) -> Edge {
    let i = &s.info;
    let (nx, ny) = (i.nx as usize, i.ny as usize);
    let x_lo = (i.source[0] + 8.0).min(i.area);
    let c_lo = ((x_lo / i.cell).floor() as usize).min(nx);
    let frames = i.frames.max(1) as usize;
    // per cell of the downwind range: sum and sum of squares over frames
    let w = nx - c_lo;
    let mut sum = vec![0f64; w * ny];
    let mut sq = vec![0f64; w * ny];
    let mut hits = vec![0u32; w * ny];
    for k in 0..i.frames {
        let f = s.frame(k);
        for y in 0..ny {
            let row = &f[y * nx + c_lo..(y + 1) * nx];
            for (x, &c) in row.iter().enumerate() {
                let r = reading(c, threshold) as f64;
                let n = y * w + x;
                sum[n] += r;
                sq[n] += r * r;
                hits[n] += (r > 0.0) as u32;
            }
        }
    }
    let nb = (i.area / band_m).ceil().max(1.0) as usize;
    let mut bands = Vec::with_capacity(nb);
    for b in 0..nb {
        let (y_lo, y_hi) = (b as f32 * band_m, ((b + 1) as f32 * band_m).min(i.area));
        let rows = (0..ny).filter(|&y| {
            let yc = (y as f32 + 0.5) * i.cell;
            yc >= y_lo && yc < y_hi
        });
        let (mut sf, mut mr, mut cvs, mut n, mut ncv) = (0f64, 0f64, 0f64, 0usize, 0usize);
        let mut sds = 0f64;
        for y in rows {
            for x in 0..w {
                let c = y * w + x;
                let m = sum[c] / frames as f64;
                sf += hits[c] as f64 / frames as f64;
                mr += m;
                n += 1;
                let sd = (sq[c] / frames as f64 - m * m).max(0.0).sqrt();
                sds += sd;
                if m >= 0.5 {
                    cvs += sd / m;
                    ncv += 1;
                }
            }
        }
        let n = n.max(1) as f64;
        bands.push(YBand {
            y_lo,
            y_hi,
            sensed_fraction: sf / n,
            mean_reading: mr / n,
            cv: (ncv > 0).then(|| cvs / ncv as f64),
            std: sds / n,
        });
    }
    let centre = bands
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.mean_reading.total_cmp(&b.1.mean_reading))
        .map(|(k, _)| k)
        .unwrap_or(0);
    let top = bands[centre].mean_reading;
    let border: Vec<&YBand> = bands
        .iter()
        .filter(|b| b.mean_reading >= 0.05 * top && b.mean_reading <= 0.25 * top && b.cv.is_some())
        .collect();
    let mean = |v: Vec<f64>| (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64);
    Edge {
        x_lo,
        band_m,
        centre_y: 0.5 * (bands[centre].y_lo + bands[centre].y_hi),
        centre_cv: bands[centre].cv,
        border_cv: mean(border.iter().filter_map(|b| b.cv).collect()),
        centre_std: bands[centre].std,
        border_std: mean(border.iter().map(|b| b.std).collect()),
        border_sensed_fraction: mean(border.iter().map(|b| b.sensed_fraction).collect()),
        bands,
    }
}

/// Presence upwind and downwind of the source ([`SourceSides`]).
pub fn source_sides(s: &Scenario, threshold: u8) -> SourceSides {
    let i = &s.info;
    let nx = i.nx as usize;
    let (sx, sy) = (i.source[0], i.source[1]);
    let box_cells = |x0: f32, x1: f32| -> Vec<usize> {
        let mut v = Vec::new();
        for y in 0..i.ny as usize {
            let yc = (y as f32 + 0.5) * i.cell;
            if (yc - sy).abs() >= 3.0 {
                continue;
            }
            for x in 0..nx {
                let xc = (x as f32 + 0.5) * i.cell;
                if xc >= x0 && xc < x1 {
                    v.push(y * nx + x);
                }
            }
        }
        v
    };
    let up = box_cells(sx - 6.0, sx - 1.0);
    let down = box_cells(sx + 1.0, sx + 6.0);
    let frac = |cells: &[usize]| -> f64 {
        let mut hit = 0u64;
        for k in 0..i.frames {
            let f = s.frame(k);
            hit += cells
                .iter()
                .filter(|&&c| reading(f[c], threshold) > 0)
                .count() as u64;
        }
        hit as f64 / (cells.len().max(1) as f64 * i.frames.max(1) as f64)
    };
    SourceSides {
        upwind: frac(&up),
        downwind: frac(&down),
    }
}

/// A reading with the threshold applied: c if c >= threshold, else 0.
#[inline]
pub fn reading(c: u8, threshold: u8) -> u8 {
    if c >= threshold {
        c
    } else {
        0
    }
}

/// Fraction of cells of one frame with a non-zero reading.
pub fn sensed_fraction_frame(frame: &[u8], threshold: u8) -> f64 {
    let n = frame
        .iter()
        .filter(|&&c| reading(c, threshold) != 0)
        .count();
    n as f64 / frame.len() as f64
}

pub fn compute(s: &Scenario, threshold: u8) -> PlumeStats {
    let i = &s.info;
    let mut fr = Vec::with_capacity(i.frames as usize);
    let (mut sum_c, mut n_c, mut max_c) = (0f64, 0u64, 0u8);
    for k in 0..i.frames {
        let f = s.frame(k);
        fr.push(sensed_fraction_frame(f, threshold));
        for &c in f {
            let r = reading(c, threshold);
            if r != 0 {
                sum_c += r as f64;
                n_c += 1;
            }
            max_c = max_c.max(c);
        }
    }
    let n = fr.len() as f64;
    let mean = fr.iter().sum::<f64>() / n;
    let var = fr.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n;

    let (mut wx, mut wy, mut sp, mut nw) = (0f64, 0f64, 0f64, 0u64);
    let mut dirs = Vec::with_capacity(i.frames as usize);
    for k in 0..i.frames {
        let g = s.wind_frame(k);
        for jy in 0..i.wny {
            let y = i.wy0 + jy as f32 * i.wdx;
            for jx in 0..i.wnx {
                let x = i.wx0 + jx as f32 * i.wdx;
                if x >= 0.0 && x <= i.area && y >= 0.0 && y <= i.area {
                    let w = g[(jy * i.wnx + jx) as usize];
                    wx += w[0] as f64;
                    wy += w[1] as f64;
                    sp += ((w[0] as f64).powi(2) + (w[1] as f64).powi(2)).sqrt();
                    nw += 1;
                }
            }
        }
        let w = s.wind_at(k, i.source[0], i.source[1]);
        dirs.push((w[1] as f64).atan2(w[0] as f64).to_degrees());
    }
    let dm = dirs.iter().sum::<f64>() / n;
    let dstd = (dirs.iter().map(|d| (d - dm).powi(2)).sum::<f64>() / n).sqrt();
    PlumeStats {
        preset: i.preset.clone(),
        seed: i.seed,
        frames: i.frames,
        nx: i.nx,
        ny: i.ny,
        cell_m: i.cell,
        area_m: i.area,
        threshold,
        sensed_fraction: mean,
        sensed_fraction_std: var.sqrt(),
        sensed_fraction_world: mean * (i.area as f64).powi(2)
            / ((i.area + 2.0 * i.border) as f64).powi(2),
        mean_sensed_conc: if n_c > 0 { sum_c / n_c as f64 } else { 0.0 },
        max_conc: max_c,
        mean_wind: [wx / nw.max(1) as f64, wy / nw.max(1) as f64],
        mean_wind_speed: sp / nw.max(1) as f64,
        wind_direction_std_deg: dstd,
        source: i.source,
        backend: i.backend.clone(),
        by_x: None,
        near: None,
        edge: None,
        source_sides: None,
    }
}

impl PlumeStats {
    /// Human-readable summary.
    pub fn to_text(&self) -> String {
        let mut out = format!(
            "preset            {}\nseed              {}\nframes            {} ({} s at 2 Hz)\ngrid              {} x {} cells of {} m ({} m x {} m)\nthreshold         {}\nsensed_fraction   {:.4} (+- {:.4} over frames) of the plume area, {:.4} of the world with its border\nmean sensed conc  {:.1}\nmax conc          {}\nmean wind         ({:.3}, {:.3}) m/s, speed {:.3} m/s\nwind dir std      {:.1} deg at the source\nsource            ({}, {}) m\nbackend           {}\n",
            self.preset,
            self.seed,
            self.frames,
            self.frames as f32 / 2.0,
            self.nx,
            self.ny,
            self.cell_m,
            self.area_m,
            self.area_m,
            self.threshold,
            self.sensed_fraction,
            self.sensed_fraction_std,
            self.sensed_fraction_world,
            self.mean_sensed_conc,
            self.max_conc,
            self.mean_wind[0],
            self.mean_wind[1],
            self.mean_wind_speed,
            self.wind_direction_std_deg,
            self.source[0],
            self.source[1],
            self.backend
        );
        if let Some(b) = &self.by_x {
            out.push_str("by x (m)          sensed fraction, mean reading\n");
            for band in b {
                out.push_str(&format!(
                    "  {:>4.0}-{:<4.0}        {:.4}  {:7.2}\n",
                    band.x_lo, band.x_hi, band.sensed_fraction, band.mean_reading
                ));
            }
        }
        if let Some(e) = &self.edge {
            let f = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.3}"));
            out.push_str(&format!(
                "edge (x >= {:.0} m) y band (m), sensed fraction, mean reading, temporal CV, temporal std\n",
                e.x_lo
            ));
            for b in &e.bands {
                out.push_str(&format!(
                    "  {:>4.0}-{:<4.0}        {:.4}  {:7.2}  {}  {:7.2}\n",
                    b.y_lo,
                    b.y_hi,
                    b.sensed_fraction,
                    b.mean_reading,
                    f(b.cv),
                    b.std
                ));
            }
            out.push_str(&format!(
                "edge CV           centre (y {:.0} m) {}, border {} (border sensed fraction {})\n",
                e.centre_y,
                f(e.centre_cv),
                f(e.border_cv),
                f(e.border_sensed_fraction)
            ));
            out.push_str(&format!(
                "edge std          centre {:.2}, border {}\n",
                e.centre_std,
                f(e.border_std)
            ));
        }
        if let Some(d) = &self.source_sides {
            out.push_str(&format!(
                "beside the source sensed fraction upwind {:.4}, downwind {:.4}\n",
                d.upwind, d.downwind
            ));
        }
        if let Some(n) = &self.near {
            out.push_str(&format!(
                "near source       within {} m ({} cells): mean reading {:.2} (downwind half {:.2}), mean non-zero reading {:.2}, sensed {:.4}; best spot's mean reading {:.2} at ({:+.2}, {:+.2}) m from the source\n",
                n.radius_m, n.cells, n.mean_reading, n.mean_reading_downwind, n.mean_nonzero_reading, n.sensed_fraction,
                n.peak_mean_reading, n.peak_offset_m[0], n.peak_offset_m[1]
            ));
        }
        out
    }
}

/// Mean reading (zeros included) over the cells whose centres lie in the
/// box `[x0, x1] x [y0, y1]` (m) and all frames: e.g. the plume-start box
/// where the paper's moth test begins.
pub fn box_mean_reading(s: &Scenario, threshold: u8, b: [f32; 4]) -> f64 {
    let i = &s.info;
    let nx = i.nx as usize;
    let cells: Vec<usize> = (0..i.ny as usize)
        .flat_map(|y| (0..nx).map(move |x| (x, y)))
        .filter(|&(x, y)| {
            let (cx, cy) = ((x as f32 + 0.5) * i.cell, (y as f32 + 0.5) * i.cell);
            cx >= b[0] && cx <= b[1] && cy >= b[2] && cy <= b[3]
        })
        .map(|(x, y)| y * nx + x)
        .collect();
    let mut sum = 0u64;
    for k in 0..i.frames {
        let f = s.frame(k);
        sum += cells
            .iter()
            .map(|&c| reading(f[c], threshold) as u64)
            .sum::<u64>();
    }
    sum as f64 / (cells.len().max(1) as f64 * i.frames.max(1) as f64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Preset;
    use crate::plume::PlumeModel;

    /// A scenario whose frames are set by hand: a block of 100 near the
    /// source (12, 40) and a column of 10 at x in [40, 40.5).
    #[test]
    fn by_x_and_near_on_a_handmade_frame() {
        let mut p = Preset::builtin(crate::config::PresetKind::Low).unwrap();
        p.plume.frames = 2;
        let m = PlumeModel::new(&p, 1);
        let mut s = crate::plume::cpu::generate(&m, |_| {});
        s.conc.iter_mut().for_each(|c| *c = 0);
        let nx = s.info.nx as usize;
        for k in 0..2 {
            let f = &mut s.conc[k * nx * nx..(k + 1) * nx * nx];
            for y in 0..nx {
                f[y * nx + 80] = 10; // x = 40.25
            }
            if k == 0 {
                f[80 * nx + 24] = 100; // (12.25, 40.25): inside 1 m, downwind
            }
        }
        let b = by_x(&s, 0, 8.0);
        assert_eq!(b.len(), 10);
        assert_eq!((b[5].x_lo, b[5].x_hi), (40.0, 48.0));
        // one column of 16 in band 5, every frame
        assert!((b[5].sensed_fraction - 1.0 / 16.0).abs() < 1e-12);
        assert!((b[5].mean_reading - 10.0 / 16.0).abs() < 1e-12);
        // band 1 (8-16 m): one cell in one of two frames
        assert!((b[1].sensed_fraction - 0.5 / (16.0 * 160.0)).abs() < 1e-12);
        assert_eq!(b[0].sensed_fraction, 0.0);
        // above the threshold only the 100 counts
        assert_eq!(by_x(&s, 20, 8.0)[5].sensed_fraction, 0.0);
        let n = near(&s, 0, 1.0);
        assert!(n.cells > 0);
        assert!((n.mean_reading - 100.0 / (2.0 * n.cells as f64)).abs() < 1e-9);
        assert_eq!(n.mean_nonzero_reading, 100.0);
        assert!(n.mean_reading_downwind > n.mean_reading);
        // the one cell that read 100 in one of two frames
        assert_eq!(n.peak_mean_reading, 50.0);
        assert!(n.peak_offset_m[0] >= 0.0 && n.peak_offset_m[0].hypot(n.peak_offset_m[1]) <= 1.0);
        // columns x = 40.25 (10 in every frame) and 40.75 (0)
        assert!((box_mean_reading(&s, 0, [40.0, 41.0, 0.0, 80.0]) - 5.0).abs() < 1e-12);
        assert_eq!(box_mean_reading(&s, 20, [40.0, 41.0, 0.0, 80.0]), 0.0);
    }
}
