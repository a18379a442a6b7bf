//! Plume following (paper 3.2.2, 4.2.2, Figs. 9, 19): along ordinary runs,
//! at every step where the robot is in odor (reading > 0) and moves faster
//! than 0.01 m/s, the up-gradient direction psi'_c of the concentration
//! frame at its position (central differences over +-`h` m of the raw
//! frame) relative to the heading: psi_c = psi'_c - psi in (-180, 180] deg.
//! 0 deg = following the gradient. Paper (low): a peak at ~80-110 deg;
//! (high, Fig. 19, "over the entire run"): close to uniform. Both samples
//! are kept: the steps in odor and every step of the run.

use std::path::Path;

use serde::Serialize;

use super::{angle_histogram, circular_stats_deg, finite, wrap_pi, write_json};
use crate::error::Result;
use crate::eval::{EvalSetup, RunPlan, StartMode};
use crate::figures::{HistSample, PALETTE};
use crate::strategies::{run_all, Env, MakeController};
use crate::table::{Num, Table};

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

impl GradientOpts {
    /// `runs` runs from `start` cycling through `scenarios`, the gradient
    /// over +-1 m, the histogram in 36 bins (10 deg).
    pub fn new(runs: u32, key: u32, start: StartMode, scenarios: Vec<u32>) -> Self {
        GradientOpts {
            runs,
            key,
            start,
            h: 1.0,
            bins: 36,
            scenarios,
        }
    }
}

/// One sample of psi_c.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct GradientSample {
    /// Circular mean of psi_c (deg).
    pub mean_deg: Option<f64>,
    pub std_deg: Option<f64>,
    /// Mean resultant length R of psi_c (0: uniform, 1: one direction).
    pub resultant_length: Option<f64>,
    /// Fraction of samples within +-45 deg of up-gradient.
    pub frac_within_45deg: Option<f64>,
    /// Fraction within 90 +- 45 deg of it on either side (isoline following).
    pub frac_perpendicular: Option<f64>,
    /// Centre of the fullest bin of |psi_c| in 10 deg bins over [0, 180]
    /// (paper Fig. 9, low: a peak at ~80-110 deg).
    pub peak_abs_deg: Option<f64>,
    pub samples: usize,
    pub counts: Vec<f64>,
}

/// The paper's two histograms: over the steps in odor (Fig. 9's reading of
/// "at each location of its trajectory", as before) and over the entire
/// run (Fig. 19: every step at v > 0.01 m/s where the raw frame's gradient
/// is not zero, whether or not the robot senses odor there).
#[derive(Clone, Debug, Serialize)]
pub struct Gradient {
    /// The in-odor sample (its keys at the top level).
    #[serde(flatten)]
    pub in_odor: GradientSample,
    pub entire_run: GradientSample,
    pub runs: u32,
    pub bin_deg: f64,
}

fn sample(angles: &[f64], bins: usize) -> GradientSample {
    let (m, sd) = circular_stats_deg(angles);
    let n = angles.len().max(1) as f64;
    let frac = |f: &dyn Fn(f64) -> bool| {
        (!angles.is_empty())
            .then(|| angles.iter().filter(|a| f(a.abs().to_degrees())).count() as f64 / n)
    };
    let mut abs = [0usize; 18];
    for a in angles {
        abs[((a.abs().to_degrees() / 10.0) as usize).min(17)] += 1;
    }
    let peak = (!angles.is_empty()).then(|| {
        let (i, _) = abs
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.cmp(b.1).then(b.0.cmp(&a.0)))
            .expect("18 bins");
        10.0 * i as f64 + 5.0
    });
    GradientSample {
        mean_deg: finite(m),
        std_deg: finite(sd),
        resultant_length: finite(sd).map(|s| (-(s.to_radians().powi(2)) / 2.0).exp()),
        frac_within_45deg: frac(&|d| d <= 45.0),
        frac_perpendicular: frac(&|d| (45.0..=135.0).contains(&d)),
        peak_abs_deg: peak,
        samples: angles.len(),
        counts: angle_histogram(angles, bins),
    }
}

pub fn gradient(setup: &EvalSetup, make: MakeController, o: &GradientOpts) -> Gradient {
    let plan = RunPlan::round_robin(o.key, 0..1, &o.scenarios, o.runs, o.start, &setup.robot);
    let runs = run_all(setup, &plan.runs, make, &Env::standard(), true);
    let (mut odor, mut all) = (Vec::new(), Vec::new());
    for ((_, steps), spec) in runs.iter().zip(&plan.runs) {
        let scen = &setup.scenarios[spec.scenario as usize];
        for (k, s) in steps.iter().enumerate() {
            if s.v <= 0.01 {
                continue;
            }
            let c = |x: f32, y: f32| scen.conc_at(k as u32, x, y) as f64;
            let gx = c(s.x + o.h, s.y) - c(s.x - o.h, s.y);
            let gy = c(s.x, s.y + o.h) - c(s.x, s.y - o.h);
            if gx == 0.0 && gy == 0.0 {
                continue;
            }
            let a = wrap_pi(gy.atan2(gx) - s.psi as f64);
            all.push(a);
            if s.c > 0.0 {
                odor.push(a);
            }
        }
    }
    Gradient {
        in_odor: sample(&odor, o.bins),
        entire_run: sample(&all, o.bins),
        runs: o.runs,
        bin_deg: 360.0 / o.bins as f64,
    }
}

/// The test of `make`'s controller, written into `dir` ([`write`]; titled
/// after `label`).
pub fn run(
    setup: &EvalSetup,
    make: MakeController,
    o: &GradientOpts,
    dir: &Path,
    label: &str,
) -> Result<Gradient> {
    let g = gradient(setup, make, o);
    write(
        dir,
        &g,
        &format!("{label}: heading relative to the gradient"),
    )?;
    Ok(g)
}

impl GradientSample {
    fn summary(&self) -> serde_json::Value {
        serde_json::json!({
            "mean_deg": self.mean_deg, "frac_within_45deg": self.frac_within_45deg,
            "frac_perpendicular": self.frac_perpendicular, "resultant_length": self.resultant_length,
            "peak_abs_deg": self.peak_abs_deg, "samples": self.samples,
        })
    }
}

impl Gradient {
    /// The numbers `gpuevo analyze gradient` prints.
    pub fn summary(&self) -> serde_json::Value {
        serde_json::json!({
            "in_odor": self.in_odor.summary(), "entire_run": self.entire_run.summary(),
        })
    }
}

/// `gradient.png` (both samples as fractions), `gradient.csv` (counts of
/// both), `gradient.json` in `dir`.
pub fn write(dir: &Path, r: &Gradient, title: &str) -> Result<()> {
    let mut marks = Vec::new();
    if let Some(m) = r.in_odor.mean_deg {
        marks.push((m, format!("circular mean in odor {m:.1} deg")));
    }
    if let Some(m) = r.entire_run.mean_deg {
        marks.push((m, format!("circular mean, entire run {m:.1} deg")));
    }
    crate::figures::overlaid_histograms(
        title,
        "up-gradient direction relative to heading (deg; 0 = following the gradient)",
        -180.0,
        r.bin_deg,
        &[
            HistSample {
                label: format!("steps in odor ({})", r.in_odor.samples),
                color: PALETTE[0],
                counts: r.in_odor.counts.clone(),
            },
            HistSample {
                label: format!("entire run ({} steps, v > 0.01 m/s)", r.entire_run.samples),
                color: PALETTE[1],
                counts: r.entire_run.counts.clone(),
            },
        ],
        &marks,
        &dir.join("gradient.png"),
    )?;
    let mut t = Table::uniform(
        ["bin_lo_deg", "bin_hi_deg", "count", "count_entire_run"],
        Num::Plain,
    );
    for (i, (&a, &b)) in r
        .in_odor
        .counts
        .iter()
        .zip(&r.entire_run.counts)
        .enumerate()
    {
        let lo = -180.0 + r.bin_deg * i as f64;
        t.push(vec![lo.into(), (lo + r.bin_deg).into(), a.into(), b.into()]);
    }
    crate::io::write_atomic(&dir.join("gradient.csv"), t.csv().as_bytes())?;
    write_json(&dir.join("gradient.json"), r)
}
