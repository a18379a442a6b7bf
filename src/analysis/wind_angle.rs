//! Plume search (paper 3.2.1, 4.2.1, Fig. 8): the robot in a world without
//! odor (every reading 0) and a constant wind from left to right, `runs`
//! runs from random starts and headings; the wind direction with respect to
//! the heading (the signed angle from the heading to upwind, positive: upwind
//! to the left) is kept for t > `t_min`. Paper: circular mean -51.9 deg
//! with a standard deviation of 5.0 deg (low), -59.0 (+-15.7) deg (high).
//! [`all_evolutions`] runs the test on every evolution's champion.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::{angle_histogram, circular_stats_deg, finite, histogram_csv, write_json};
use crate::config::PresetKind;
use crate::ctrnn::Genome;
use crate::error::Result;
use crate::eval::{EvalSetup, RunPlan, StartMode};
use crate::strategies::{run_all, Controller, CtrnnController, Env, MakeController, Odor, World};
use crate::table::{Num, Table};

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

impl WindAngleOpts {
    /// `runs` runs of key `key`, samples after `t_min` (s), a wind of
    /// `wind` m/s, the histogram in [`BINS`] bins.
    pub fn new(runs: u32, key: u32, t_min: f32, wind: f32) -> Self {
        WindAngleOpts {
            runs,
            key,
            t_min,
            wind,
            bins: BINS,
        }
    }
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
    let plan = RunPlan::single(o.key, o.runs, StartMode::Random, &setup.robot);
    let env = Env {
        odor: Odor::Off,
        wind: Some([o.wind, 0.0]),
        world: World::Toroid,
        frame: None,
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

/// The paper's circular mean and standard deviation of preset `kind` (deg).
pub fn paper(kind: Option<PresetKind>) -> Option<(f64, f64)> {
    kind.map(|k| {
        let p = crate::paper::paper(k);
        (p.wind_angle_deg, p.analyses.wind_angle_sd_deg)
    })
}

/// The test of `make`'s controller, written into `dir` ([`write`]; titled
/// after `label`, the paper's numbers of `kind` marked).
pub fn run(
    setup: &EvalSetup,
    make: MakeController,
    o: &WindAngleOpts,
    dir: &Path,
    label: &str,
    kind: Option<PresetKind>,
) -> Result<WindAngle> {
    let w = wind_angle(setup, make, o);
    let title = format!("{label}: wind angle during plume search");
    write(dir, &w, &title, paper(kind))?;
    Ok(w)
}

/// The test of every evolution's champion, written into `dir`
/// ([`write_all`]; `preset` names the preset in the title).
pub fn run_evolutions(
    setup: &EvalSetup,
    genomes: &[(u32, Genome)],
    o: &WindAngleOpts,
    dir: &Path,
    preset: &str,
    kind: Option<PresetKind>,
) -> Result<AllEvolutions> {
    let all = all_evolutions(setup, genomes, o);
    let title = format!("ctrnn ({preset}): wind angle of every evolution");
    write_all(dir, &all, &title, paper(kind))?;
    Ok(all)
}

impl WindAngle {
    /// The numbers `gpuevo analyze wind-angle` prints.
    pub fn summary(&self) -> serde_json::Value {
        serde_json::json!({
            "mean_deg": self.mean_deg, "std_deg": self.std_deg, "samples": self.samples, "runs": self.runs,
        })
    }
}

/// `wind_angle.png`, `wind_angle.csv`, `wind_angle.json` in `dir`; the
/// paper's (mean, sd) is marked when given.
pub fn write(dir: &Path, r: &WindAngle, title: &str, paper: Option<(f64, f64)>) -> Result<()> {
    let mut marks = Vec::new();
    if let Some(m) = r.mean_deg {
        let sd = r.std_deg.map_or("-".into(), |s| format!("{s:.1}"));
        marks.push((m, format!("circular mean {m:.1} deg (sd {sd})")));
    }
    if let Some((p, sd)) = paper {
        marks.push((p, format!("paper {p:.1} deg (sd {sd:.1})")));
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

/// One evolution's champion in the plume-search test.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct EvolutionAngle {
    pub evolution: u32,
    pub mean_deg: Option<f64>,
    pub std_deg: Option<f64>,
    /// |circular mean| (deg): the side of the wind does not matter to the
    /// strategy (our robots search on either side; the paper's on the right).
    pub abs_mean_deg: Option<f64>,
}

/// The test on every evolution's champion of a run folder (paper 3.2.1:
/// "the other evolved controllers ... also move with fixed, albeit
/// different, angles to the wind").
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct AllEvolutions {
    pub rows: Vec<EvolutionAngle>,
    /// Mean, smallest and largest |circular mean| over the evolutions (deg).
    pub abs_mean_deg_mean: Option<f64>,
    pub abs_mean_deg_min: Option<f64>,
    pub abs_mean_deg_max: Option<f64>,
    /// Mean of the evolutions' circular standard deviations (deg).
    pub std_deg_mean: Option<f64>,
}

/// The test on every `(evolution, champion genome)`.
pub fn all_evolutions(
    setup: &EvalSetup,
    genomes: &[(u32, Genome)],
    o: &WindAngleOpts,
) -> AllEvolutions {
    let (rs, cf) = (setup.robot_static(), setup.robot.cf_init);
    let rows: Vec<EvolutionAngle> = genomes
        .iter()
        .map(|(e, g)| {
            let make = |_: usize| Box::new(CtrnnController::new(g, rs, cf)) as Box<dyn Controller>;
            let w = wind_angle(setup, &make, o);
            EvolutionAngle {
                evolution: *e,
                mean_deg: w.mean_deg,
                std_deg: w.std_deg,
                abs_mean_deg: w.mean_deg.map(f64::abs),
            }
        })
        .collect();
    let abs: Vec<f64> = rows.iter().filter_map(|r| r.abs_mean_deg).collect();
    let sds: Vec<f64> = rows.iter().filter_map(|r| r.std_deg).collect();
    let mean = |v: &[f64]| (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64);
    AllEvolutions {
        abs_mean_deg_mean: mean(&abs),
        abs_mean_deg_min: abs.iter().copied().reduce(f64::min),
        abs_mean_deg_max: abs.iter().copied().reduce(f64::max),
        std_deg_mean: mean(&sds),
        rows,
    }
}

/// `wind_angle_evolutions.csv`, `.json` and `.png` (each evolution's
/// circular mean with +- its standard deviation, beside the paper's) in `dir`.
pub fn write_all(
    dir: &Path,
    r: &AllEvolutions,
    title: &str,
    paper: Option<(f64, f64)>,
) -> Result<()> {
    let mut t = Table::uniform(
        ["evolution", "mean_deg", "std_deg", "abs_mean_deg"],
        Num::Plain,
    );
    for w in &r.rows {
        t.push(vec![
            w.evolution.into(),
            w.mean_deg.into(),
            w.std_deg.into(),
            w.abs_mean_deg.into(),
        ]);
    }
    crate::io::write_atomic(&dir.join("wind_angle_evolutions.csv"), t.csv().as_bytes())?;
    write_json(&dir.join("wind_angle_evolutions.json"), r)?;
    let mut cats: Vec<String> = r
        .rows
        .iter()
        .map(|w| format!("evolution {}", w.evolution))
        .collect();
    let n = cats.len();
    let whisk = |m: Option<f64>, s: Option<f64>| m.zip(s).map(|(m, s)| (m - s, m + s));
    let mut ours: Vec<Option<f64>> = r.rows.iter().map(|w| w.mean_deg).collect();
    let mut ours_w: Vec<Option<(f64, f64)>> = r
        .rows
        .iter()
        .map(|w| whisk(w.mean_deg, w.std_deg))
        .collect();
    let mut groups = Vec::new();
    if let Some((pm, ps)) = paper {
        cats.push("paper (best robot)".into());
        ours.push(None);
        ours_w.push(None);
        let mut v = vec![None; n];
        v.push(Some(pm));
        let mut w = vec![None; n];
        w.push(Some((pm - ps, pm + ps)));
        groups.push(crate::figures::BarGroup {
            label: "circular mean +- sd (ours)".into(),
            values: ours,
            whiskers: Some(ours_w),
        });
        groups.push(crate::figures::BarGroup {
            label: "paper: mean +- sd".into(),
            values: v,
            whiskers: Some(w),
        });
    } else {
        groups.push(crate::figures::BarGroup {
            label: "circular mean +- sd".into(),
            values: ours,
            whiskers: Some(ours_w),
        });
    }
    crate::figures::bars(
        &format!(
            "{title} (|mean| {} deg on average)",
            r.abs_mean_deg_mean
                .map_or("-".into(), |v| format!("{v:.1}"))
        ),
        "champion of each evolution",
        "wind angle while searching (deg; + = upwind on the left)",
        &cats,
        &groups,
        Some((-180.0, 180.0)),
        &dir.join("wind_angle_evolutions.png"),
    )
}
