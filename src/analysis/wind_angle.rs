//! Plume search (paper 3.2.1, 4.2.1, Fig. 8): the robot in a world without
//! odor (every reading 0) and a constant wind from left to right, `runs`
//! runs from random starts and headings; the wind direction with respect to
//! the heading (the signed angle from the heading to upwind, positive: upwind
//! to the left) is kept for t > `t_min`. Paper: circular mean -51.9 deg
//! (low), -59.0 deg (high).

use std::path::Path;

use serde::Serialize;

use super::{angle_histogram, circular_stats_deg, finite, histogram_csv, write_json};
use crate::error::Result;
use crate::eval::{EvalSetup, RunPlan, StartMode};
use crate::strategies::{run_all, Env, MakeController, Odor, World};

/// The paper's runs (10) and its time after which samples count (200 s).
pub const PAPER_RUNS: u32 = 10;
pub const PAPER_T_MIN_S: f32 = 200.0;
/// Bins of the histogram over [-180, 180) deg (5 deg each).
pub const BINS: usize = 72;

#[derive(Clone, Debug)]
pub struct WindAngleOpts {
    pub runs: u32,
    pub key: u32,
    /// Samples are kept for t > t_min (s).
    pub t_min: f32,
    /// Constant wind speed toward +x (m/s).
    pub wind: f32,
    pub bins: usize,
}

#[derive(Clone, Debug, Serialize)]
pub struct WindAngle {
    /// Circular mean (deg).
    pub mean_deg: Option<f64>,
    /// Circular standard deviation (deg).
    pub std_deg: Option<f64>,
    pub samples: usize,
    pub runs: u32,
    pub t_min_s: f32,
    pub wind_m_s: f32,
    /// Histogram over [-180, 180) deg.
    pub bin_deg: f64,
    pub counts: Vec<f64>,
    #[serde(skip)]
    pub angles: Vec<f64>,
}

pub fn wind_angle(setup: &EvalSetup, make: MakeController, o: &WindAngleOpts) -> WindAngle {
    let plan = RunPlan::round_robin(o.key, 0, 1, &[0], o.runs, StartMode::Random, &setup.robot);
    let env = Env {
        odor: Odor::Off,
        wind: Some([o.wind, 0.0]),
        world: World::Toroid,
    };
    let runs = run_all(setup, &plan.runs, make, &env, true);
    let angles: Vec<f64> = runs
        .iter()
        .flat_map(|(_, steps)| steps.iter().filter(|s| s.t > o.t_min))
        .map(|s| s.wind_angle() as f64)
        .collect();
    let (m, sd) = circular_stats_deg(&angles);
    WindAngle {
        mean_deg: finite(m),
        std_deg: finite(sd),
        samples: angles.len(),
        runs: o.runs,
        t_min_s: o.t_min,
        wind_m_s: o.wind,
        bin_deg: 360.0 / o.bins as f64,
        counts: angle_histogram(&angles, o.bins),
        angles,
    }
}

/// `wind_angle.png`, `wind_angle.csv`, `wind_angle.json` in `dir`;
/// `paper_deg` is marked when given.
pub fn write(dir: &Path, r: &WindAngle, title: &str, paper_deg: Option<f64>) -> Result<()> {
    let mut marks = Vec::new();
    if let Some(m) = r.mean_deg {
        marks.push((m, format!("circular mean {m:.1} deg")));
    }
    if let Some(p) = paper_deg {
        marks.push((p, format!("paper {p:.1} deg")));
    }
    crate::figures::histogram(
        title,
        "wind direction relative to heading (deg; + = upwind on the left)",
        &format!("samples (steps at t > {} s)", r.t_min_s),
        -180.0,
        r.bin_deg,
        &r.counts,
        &marks,
        &dir.join("wind_angle.png"),
    )?;
    crate::io::write_atomic(
        &dir.join("wind_angle.csv"),
        histogram_csv(&r.counts).as_bytes(),
    )?;
    write_json(&dir.join("wind_angle.json"), r)
}
