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
        mean_sensed_conc: if n_c > 0 { sum_c / n_c as f64 } else { 0.0 },
        max_conc: max_c,
        mean_wind: [wx / nw.max(1) as f64, wy / nw.max(1) as f64],
        mean_wind_speed: sp / nw.max(1) as f64,
        wind_direction_std_deg: dstd,
        source: i.source,
        backend: i.backend.clone(),
    }
}

impl PlumeStats {
    /// Human-readable summary.
    pub fn to_text(&self) -> String {
        format!(
            "preset            {}\nseed              {}\nframes            {} ({} s at 2 Hz)\ngrid              {} x {} cells of {} m ({} m x {} m)\nthreshold         {}\nsensed_fraction   {:.4} (+- {:.4} over frames)\nmean sensed conc  {:.1}\nmax conc          {}\nmean wind         ({:.3}, {:.3}) m/s, speed {:.3} m/s\nwind dir std      {:.1} deg at the source\nsource            ({}, {}) m\nbackend           {}\n",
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
            self.mean_sensed_conc,
            self.max_conc,
            self.mean_wind[0],
            self.mean_wind[1],
            self.mean_wind_speed,
            self.wind_direction_std_deg,
            self.source[0],
            self.source[1],
            self.backend
        )
    }
}
