//! The identification output inside and outside the near-source circle
//! (paper 3.3 Fig. 15, low, a run with I/H 0.76; 4.2.3 Fig. 24, high):
//! histograms of o4 at the steps within 6 m of the source and at the steps
//! farther away, on the typical successful run and pooled over the pool of
//! successes. The paper: "o4 is low close to the source and high far from
//! the source".

use std::path::Path;

use serde::Serialize;

use super::typical::Runs;
use super::write_json;
use crate::error::Result;
use crate::eval::{EvalSetup, RunSpec};
use crate::figures::{self, HistSample};
use crate::strategies::{MakeController, Step};
use crate::table::{Num, Table};

/// Bins over [-1, 1].
pub const BINS: usize = 40;

/// o4 inside or outside the circle, over one sample.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Side {
    pub steps: usize,
    pub mean: Option<f64>,
    /// Fraction of the steps with o4 >= 0.
    pub frac_nonnegative: Option<f64>,
    pub counts: Vec<f64>,
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct O4Sample {
    pub runs: usize,
    pub inside: Side,
    pub outside: Side,
    /// Mean I/H of the runs.
    pub mi_norm_mean: f64,
    /// mean o4 outside minus mean o4 inside (> 0: o4 is lower at the
    /// source, the paper's sign).
    pub mean_gap: Option<f64>,
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct O4Hist {
    pub radius_m: f32,
    pub bin_width: f64,
    pub typical: O4Sample,
    pub pool: O4Sample,
}

fn side(v: &[f64]) -> Side {
    let mut counts = vec![0.0; BINS];
    for &x in v {
        let i = (((x + 1.0) / 2.0 * BINS as f64).floor() as isize).clamp(0, BINS as isize - 1);
        counts[i as usize] += 1.0;
    }
    let n = v.len();
    Side {
        steps: n,
        mean: (n > 0).then(|| v.iter().sum::<f64>() / n as f64),
        frac_nonnegative: (n > 0)
            .then(|| v.iter().filter(|&&x| x >= 0.0).count() as f64 / n as f64),
        counts,
    }
}

/// The sample of finished recorded runs.
pub fn sample(runs: &[(crate::cost::RunResult, Vec<Step>)], radius: f32) -> O4Sample {
    let (mut inside, mut outside) = (Vec::new(), Vec::new());
    for (_, steps) in runs {
        for s in steps {
            let Some(o) = s.o4_scored else { continue };
            if s.d <= radius {
                inside.push(o as f64);
            } else {
                outside.push(o as f64);
            }
        }
    }
    let (i, o) = (side(&inside), side(&outside));
    let gap = o.mean.zip(i.mean).map(|(a, b)| a - b);
    O4Sample {
        runs: runs.len(),
        mi_norm_mean: runs.iter().map(|r| r.0.mi_norm).sum::<f64>() / runs.len().max(1) as f64,
        inside: i,
        outside: o,
        mean_gap: gap,
    }
}

/// The histograms of recorded runs, written into `dir` ([`write`];
/// `radius`: the near-source circle).
pub fn run(dir: &Path, runs: &Runs, radius: f32, title: &str) -> Result<O4Hist> {
    let h = from_runs(runs, radius);
    write(dir, &h, title)?;
    Ok(h)
}

impl O4Sample {
    fn summary(&self) -> serde_json::Value {
        serde_json::json!({
            "runs": self.runs, "mi_norm_mean": self.mi_norm_mean, "mean_gap": self.mean_gap,
            "inside_mean": self.inside.mean, "outside_mean": self.outside.mean,
            "inside_frac_nonnegative": self.inside.frac_nonnegative,
            "outside_frac_nonnegative": self.outside.frac_nonnegative,
        })
    }
}

impl O4Hist {
    /// The numbers `gpuevo analyze o4-histogram` prints.
    pub fn summary(&self) -> serde_json::Value {
        serde_json::json!({"typical": self.typical.summary(), "pool": self.pool.summary()})
    }
}

pub fn o4_hist(
    setup: &EvalSetup,
    make: MakeController,
    typical: &[RunSpec],
    pool: &[RunSpec],
) -> O4Hist {
    let runs = Runs::record(setup, make, typical, pool);
    from_runs(&runs, setup.robot.near_radius)
}

/// Both samples of recorded runs (`radius`: the near-source circle).
pub fn from_runs(runs: &Runs, radius: f32) -> O4Hist {
    O4Hist {
        radius_m: radius,
        bin_width: 2.0 / BINS as f64,
        typical: sample(&runs.typical, radius),
        pool: sample(&runs.pool, radius),
    }
}

/// `o4_histogram.csv`, `.json` and `o4_histogram.png` (typical run) and
/// `o4_histogram_pool.png` in `dir`.
pub fn write(dir: &Path, h: &O4Hist, title: &str) -> Result<()> {
    let mut t = Table::uniform(["sample", "side", "bin_lo", "bin_hi", "count"], Num::Plain);
    for (name, s) in [("typical", &h.typical), ("pool", &h.pool)] {
        for (sname, sd) in [("inside", &s.inside), ("outside", &s.outside)] {
            for (i, &c) in sd.counts.iter().enumerate() {
                let lo = -1.0 + h.bin_width * i as f64;
                t.push(vec![
                    name.into(),
                    sname.into(),
                    lo.into(),
                    (lo + h.bin_width).into(),
                    c.into(),
                ]);
            }
        }
    }
    crate::io::write_atomic(&dir.join("o4_histogram.csv"), t.csv().as_bytes())?;
    write_json(&dir.join("o4_histogram.json"), h)?;
    for (s, file, what) in [
        (&h.typical, "o4_histogram.png", "typical run".to_string()),
        (
            &h.pool,
            "o4_histogram_pool.png",
            format!("pool of {} successful runs", h.pool.runs),
        ),
    ] {
        let f = |x: Option<f64>| x.map_or("-".into(), |v| format!("{v:.2}"));
        figures::overlaid_histograms(
            &format!("{title}: {what}, I/H {:.2}", s.mi_norm_mean),
            "identification output o4",
            -1.0,
            h.bin_width,
            &[
                HistSample {
                    label: format!(
                        "within {} m ({} steps, mean {})",
                        h.radius_m,
                        s.inside.steps,
                        f(s.inside.mean)
                    ),
                    color: [40, 40, 40],
                    counts: s.inside.counts.clone(),
                },
                HistSample {
                    label: format!(
                        "farther ({} steps, mean {})",
                        s.outside.steps,
                        f(s.outside.mean)
                    ),
                    color: [120, 170, 230],
                    counts: s.outside.counts.clone(),
                },
            ],
            &[],
            &dir.join(file),
        )?;
    }
    Ok(())
}
