//! Plume following (paper 3.2.2, 4.2.2, Figs. 9, 19): along ordinary runs,
//! at every step where the robot is in odor (reading > 0) and moves faster
//! than 0.01 m/s, the up-gradient direction psi'_c of the concentration
//! frame at its position (central differences over +-`h` m of the raw
//! frame) relative to the heading: psi_c = psi'_c - psi in (-180, 180] deg.
//! 0 deg = following the gradient. Paper (low): a peak at ~80-110 deg.

use std::path::Path;

use serde::Serialize;

use super::{angle_histogram, circular_stats_deg, finite, histogram_csv, wrap_pi, write_json};
use crate::error::Result;
use crate::eval::{EvalSetup, RunPlan, StartMode};
use crate::strategies::{run_all, Env, MakeController};

#[derive(Clone, Debug)]
pub struct GradientOpts {
    pub runs: u32,
    pub key: u32,
    pub start: StartMode,
    /// Half-width of the central difference (m).
    pub h: f32,
    pub bins: usize,
    /// Scenario indices the runs cycle through.
    pub scenarios: Vec<u32>,
}

#[derive(Clone, Debug, Serialize)]
pub struct Gradient {
    /// Circular mean of psi_c (deg).
    pub mean_deg: Option<f64>,
    pub std_deg: Option<f64>,
    /// Fraction of samples within +-45 deg of up-gradient.
    pub frac_within_45deg: Option<f64>,
    /// Fraction within 90 +- 45 deg of it on either side (isoline following).
    pub frac_perpendicular: Option<f64>,
    pub samples: usize,
    pub runs: u32,
    pub bin_deg: f64,
    pub counts: Vec<f64>,
}

pub fn gradient(setup: &EvalSetup, make: MakeController, o: &GradientOpts) -> Gradient {
    let plan = RunPlan::round_robin(o.key, 0, 1, &o.scenarios, o.runs, o.start, &setup.robot);
    let runs = run_all(setup, &plan.runs, make, &Env::standard(), true);
    let mut angles = Vec::new();
    for ((_, steps), spec) in runs.iter().zip(&plan.runs) {
        let scen = &setup.scenarios[spec.scenario as usize];
        for (k, s) in steps.iter().enumerate() {
            if s.c <= 0.0 || s.v <= 0.01 {
                continue;
            }
            let c = |x: f32, y: f32| scen.conc_at(k as u32, x, y) as f64;
            let gx = c(s.x + o.h, s.y) - c(s.x - o.h, s.y);
            let gy = c(s.x, s.y + o.h) - c(s.x, s.y - o.h);
            if gx == 0.0 && gy == 0.0 {
                continue;
            }
            angles.push(wrap_pi(gy.atan2(gx) - s.psi as f64));
        }
    }
    let (m, sd) = circular_stats_deg(&angles);
    let n = angles.len().max(1) as f64;
    let frac = |f: &dyn Fn(f64) -> bool| {
        (!angles.is_empty())
            .then(|| angles.iter().filter(|a| f(a.abs().to_degrees())).count() as f64 / n)
    };
    Gradient {
        mean_deg: finite(m),
        std_deg: finite(sd),
        frac_within_45deg: frac(&|d| d <= 45.0),
        frac_perpendicular: frac(&|d| (45.0..=135.0).contains(&d)),
        samples: angles.len(),
        runs: o.runs,
        bin_deg: 360.0 / o.bins as f64,
        counts: angle_histogram(&angles, o.bins),
    }
}

/// `gradient.png`, `gradient.csv`, `gradient.json` in `dir`.
pub fn write(dir: &Path, r: &Gradient, title: &str) -> Result<()> {
    let marks: Vec<(f64, String)> = r
        .mean_deg
        .map(|m| (m, format!("circular mean {m:.1} deg")))
        .into_iter()
        .collect();
    crate::figures::histogram(
        title,
        "up-gradient direction relative to heading (deg; 0 = following the gradient)",
        "samples (steps in odor, v > 0.01 m/s)",
        -180.0,
        r.bin_deg,
        &r.counts,
        &marks,
        &dir.join("gradient.png"),
    )?;
    crate::io::write_atomic(
        &dir.join("gradient.csv"),
        histogram_csv(&r.counts).as_bytes(),
    )?;
    write_json(&dir.join("gradient.json"), r)
}
