//! Every analysis of one champion with the defaults, as `gpuevo reproduce`
//! runs them (each into its own folder under `dir`, with the PNG, CSV and
//! JSON of the analysis command), and the numbers the paper check reads
//! ([`Numbers`]). The single-run tests run on the typical successful run and
//! on the pool of successes of [`super::typical`], with the analysis seed's
//! starts on the test scenario.
//!
//! | folder | what |
//! |---|---|
//! | `trace/` | the typical run: trace.csv/json, trajectory.png, activations.png, trajectory.gif |
//! | `wind-angle/` | plume search of the champion and of every evolution |
//! | `gradient/` | heading vs gradient, in odor and over the entire run |
//! | `grid/`, `grid-infinite/` | generalisation maps: P, d_T, classes |
//! | `replace/typical/`, `replace/pool/` | the paper's three replacements on a shadow network |
//! | `interval-replace/` | the same for intervals |
//! | `puffs/` | timed puffs (Fig. 20) and the artificial source (Fig. 21) |
//! | `correlations/`, `static-plume/`, `o4-histogram/` | |

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::replace::{PaperTest, ReplaceOpts, With};
use super::{
    animate, correlations, gradient, grid, interval_replace, o4_hist, puffs, quantile, replace,
    static_plume, trace, typical, wind_angle,
};
use crate::config::PresetKind;
use crate::ctrnn::Genome;
use crate::error::{Error, Result};
use crate::eval::{EvalSetup, RunPlan, StartMode};
use crate::strategies::{
    run_all, Controller, CtrnnController, Env, MakeController, ReplaceOn, World,
};

/// Runs of the static-plume pool and starts of the puffs' distributions.
pub const STATIC_RUNS: u32 = 50;
pub const PUFF_STARTS: u32 = 50;

/// What the suite needs besides the setup and the champion.
pub struct SuiteOpts<'a> {
    pub kind: Option<PresetKind>,
    /// For titles: "ctrnn (low, champion)".
    pub label: &'a str,
    pub key: u32,
    /// The preset's mean wind (m/s).
    pub wind: f32,
    /// Every evolution's champion (for the wind angle of all evolutions).
    pub evolutions: Vec<(u32, Genome)>,
}

/// The 10%, 50% and 90% quantiles of a sample.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Default)]
pub struct Spread {
    pub q10: Option<f64>,
    pub median: Option<f64>,
    pub q90: Option<f64>,
    pub n: usize,
}

impl Spread {
    pub fn of(v: &[f64]) -> Spread {
        Spread {
            q10: quantile(v, 0.1),
            median: quantile(v, 0.5),
            q90: quantile(v, 0.9),
            n: v.iter().filter(|x| x.is_finite()).count(),
        }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct TypicalNumbers {
    pub rule: String,
    pub candidates: u32,
    pub successes: usize,
    /// The typical run's index; where no run succeeds, the nearest run's,
    /// and `fallback` is true.
    pub index: Option<u32>,
    pub fallback: bool,
    #[serde(rename = "d_T")]
    pub d_t: Option<f64>,
    pub mi_norm: Option<f64>,
    pub first_odor_s: Option<f32>,
    pub first_near_s: Option<f32>,
    pub pool_runs: usize,
    /// Over the pool: first odor, first entry into 6 m (s), I/H per run.
    pub pool_first_odor_s: Spread,
    pub pool_first_near_s: Spread,
    pub pool_mi_norm: Spread,
}

#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub struct GridNumbers {
    pub p_mean: f64,
    pub ends: usize,
    pub passes_only: usize,
    pub never: usize,
    #[serde(rename = "d_T_max")]
    pub d_t_max: f64,
}

impl From<&grid::Grid> for GridNumbers {
    fn from(g: &grid::Grid) -> Self {
        GridNumbers {
            p_mean: g.p_mean,
            ends: g.ends,
            passes_only: g.passes_only,
            never: g.never,
            d_t_max: g.d_t_max,
        }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct GradientNumbers {
    pub mean_deg: Option<f64>,
    pub resultant_length: Option<f64>,
    pub frac_perpendicular: Option<f64>,
    pub peak_abs_deg: Option<f64>,
    pub samples: usize,
}

impl From<&gradient::GradientSample> for GradientNumbers {
    fn from(g: &gradient::GradientSample) -> Self {
        GradientNumbers {
            mean_deg: g.mean_deg,
            resultant_length: g.resultant_length,
            frac_perpendicular: g.frac_perpendicular,
            peak_abs_deg: g.peak_abs_deg,
            samples: g.samples,
        }
    }
}

/// I/H with each of the paper's replacements (`input` "none": as evolved).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ReplaceNumbers {
    pub runs: u32,
    pub rows: Vec<replace::Row>,
}

impl ReplaceNumbers {
    /// I/H of the row of `test` (`None`: the network as evolved).
    pub fn mi(&self, test: Option<PaperTest>) -> Option<f64> {
        let label = test.map_or("none", |t| t.label());
        self.rows
            .iter()
            .find(|r| r.input == label)
            .map(|r| r.mi_norm_mean)
    }
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct TimedNumbers {
    pub variant: String,
    pub run: puffs::TimedNumbers,
    pub turn_max_median: Option<f64>,
    pub turn_min_median: Option<f64>,
    pub loops_median: Option<f64>,
    pub moving_median: Option<f64>,
    pub effect_s_median: Option<f64>,
    pub resumed: f64,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct StaticNumbers {
    pub plume: static_plume::PlumeKind,
    pub high_level: Option<f64>,
    pub low_level: Option<f64>,
    pub pool_level_median: Option<f64>,
    pub pool_level_q25: Option<f64>,
    pub pool_level_q75: Option<f64>,
    pub pool_odor_fraction_median: Option<f64>,
    pub pool_p_within_6m: f64,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct O4Numbers {
    pub runs: usize,
    pub inside_mean: Option<f64>,
    pub outside_mean: Option<f64>,
    pub mean_gap: Option<f64>,
}

impl From<&o4_hist::O4Sample> for O4Numbers {
    fn from(s: &o4_hist::O4Sample) -> Self {
        O4Numbers {
            runs: s.runs,
            inside_mean: s.inside.mean,
            outside_mean: s.outside.mean,
            mean_gap: s.mean_gap,
        }
    }
}

/// The analyses' numbers of one champion.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Numbers {
    pub typical: TypicalNumbers,
    pub wind_angle_mean_deg: Option<f64>,
    pub wind_angle_std_deg: Option<f64>,
    pub wind_angle_evolutions: wind_angle::AllEvolutions,
    pub gradient_in_odor: GradientNumbers,
    pub gradient_entire_run: GradientNumbers,
    pub grid_toroid: GridNumbers,
    pub grid_infinite: GridNumbers,
    pub replace_typical: ReplaceNumbers,
    pub replace_pool: ReplaceNumbers,
    /// Per test: the shortest effective replacement (s), on the typical
    /// run and over the pool.
    pub interval_typical: Vec<(String, Option<f32>)>,
    pub interval_pool: Vec<(String, Option<f32>)>,
    /// The pool's flipped fraction per test and duration.
    pub interval_pool_cells: Vec<interval_replace::Cell>,
    pub puffs_timed: Vec<TimedNumbers>,
    pub puffs_source: Vec<puffs::SourcePool>,
    pub correlations: Vec<correlations::Pair>,
    pub static_plume: Vec<StaticNumbers>,
    pub o4_typical: O4Numbers,
    pub o4_pool: O4Numbers,
}

impl Numbers {
    pub fn interval_pool_s(&self, test: PaperTest) -> Option<f32> {
        self.interval_pool
            .iter()
            .find(|(t, _)| t == test.name())
            .and_then(|(_, v)| *v)
    }

    /// The pool's flipped fraction of `test` at duration `d` (s).
    pub fn interval_pool_flipped(&self, test: PaperTest, d: f32) -> Option<f64> {
        self.interval_pool_cells
            .iter()
            .find(|c| c.test == test.name() && c.duration_s == d)
            .and_then(|c| c.flipped_fraction)
    }

    pub fn timed(&self, variant: &str) -> Option<&TimedNumbers> {
        self.puffs_timed.iter().find(|t| t.variant == variant)
    }
}

/// A run's first odor and first entry into the near-source circle (s).
type Times = (Option<f32>, Option<f32>);

fn sub(dir: &Path, name: &str) -> Result<PathBuf> {
    let d = dir.join(name);
    std::fs::create_dir_all(&d).map_err(|e| Error::io(&d, e))?;
    Ok(d)
}

/// Runs every analysis of `genome` into `dir`; `stage` hears of each.
pub fn run(
    setup: &EvalSetup,
    genome: &Genome,
    dir: &Path,
    o: &SuiteOpts,
    stage: &mut dyn FnMut(&str),
) -> Result<Numbers> {
    let (rs, cf) = (setup.robot_static(), setup.robot.cf_init);
    let make = |_: usize| Box::new(CtrnnController::new(genome, rs, cf)) as Box<dyn Controller>;
    let make: MakeController = &make;
    let label = o.label;
    let radius = setup.robot.near_radius;

    stage("the typical run and the pool of successes");
    let t = typical::successes(setup, make, o.key, typical::CANDIDATES, 0, typical::POOL);
    // a controller without a success: its nearest run stands in (flagged
    // in trace.json and the numbers), the pool is empty
    let tspec = match (t.typical_spec, t.nearest_spec) {
        (Some(s), _) | (None, Some(s)) => s,
        (None, None) => return Err(Error::Input("no candidate runs".into())),
    };
    let env = Env::standard();
    let trun = run_all(setup, &[tspec], make, &env, true);
    let prun = run_all(setup, &t.pool_specs, make, &env, true);
    let tdir = sub(dir, "trace")?;
    let (tres, tsteps) = &trun[0];
    trace::write(
        &tdir,
        setup,
        &tspec,
        crate::strategies::StrategyKind::Ctrnn,
        tres,
        tsteps,
        label,
        Some(&t),
    )?;
    animate::animate(
        &setup.scenarios[tspec.scenario as usize],
        tsteps,
        radius,
        label,
        &animate::AnimOpts::default(),
        &tdir.join("trajectory.gif"),
    )?;
    let (first_odor, first_near) = trace::first_times(tsteps, radius);
    let times: Vec<Times> = prun
        .iter()
        .map(|(_, st)| trace::first_times(st, radius))
        .collect();
    let col = |f: &dyn Fn(&Times) -> Option<f32>| -> Vec<f64> {
        times.iter().filter_map(f).map(|x| x as f64).collect()
    };
    let typical_numbers = TypicalNumbers {
        rule: typical::RULE.to_string(),
        candidates: t.candidates,
        successes: t.successes,
        index: t.typical.or(t.nearest),
        fallback: t.typical.is_none(),
        d_t: Some(tres.d_t),
        mi_norm: Some(tres.mi_norm),
        first_odor_s: first_odor,
        first_near_s: first_near,
        pool_runs: prun.len(),
        pool_first_odor_s: Spread::of(&col(&|x| x.0)),
        pool_first_near_s: Spread::of(&col(&|x| x.1)),
        pool_mi_norm: Spread::of(&prun.iter().map(|r| r.0.mi_norm).collect::<Vec<_>>()),
    };

    stage("wind angle (the champion and every evolution)");
    let wopts = wind_angle::WindAngleOpts {
        runs: wind_angle::PAPER_RUNS,
        key: o.key,
        t_min: wind_angle::PAPER_T_MIN_S,
        wind: o.wind,
        bins: wind_angle::BINS,
    };
    let paper = o.kind.map(|k| {
        let p = crate::paper::paper(k);
        (p.wind_angle_deg, p.analyses.wind_angle_sd_deg)
    });
    let wdir = sub(dir, "wind-angle")?;
    let w = wind_angle::wind_angle(setup, make, &wopts);
    wind_angle::write(
        &wdir,
        &w,
        &format!("{label}: wind angle during plume search"),
        paper,
    )?;
    let all = wind_angle::all_evolutions(setup, &o.evolutions, &wopts);
    let preset = o.kind.map_or("", |k| k.name());
    wind_angle::write_all(
        &wdir,
        &all,
        &format!("ctrnn ({preset}): wind angle of every evolution"),
        paper,
    )?;

    stage("gradient");
    let g = gradient::gradient(
        setup,
        make,
        &gradient::GradientOpts {
            runs: 30,
            key: o.key,
            start: StartMode::Random,
            h: 1.0,
            bins: 36,
            scenarios: vec![0],
        },
    );
    gradient::write(
        &sub(dir, "gradient")?,
        &g,
        &format!("{label}: heading relative to the gradient"),
    )?;

    stage("generalisation maps (toroid, infinite world)");
    let mut grids = Vec::new();
    for (world, name, what) in [
        (World::Toroid, "grid", "random toroid"),
        (World::Infinite, "grid-infinite", "infinite world"),
    ] {
        let gr = grid::grid(
            setup,
            make,
            &grid::GridOpts {
                cell: grid::PAPER_CELL_M,
                runs_per_cell: grid::PAPER_RUNS_PER_CELL,
                key: o.key,
                world,
                wind: None,
                scenario: 0,
            },
        )?;
        grid::write(&sub(dir, name)?, &gr, setup, &format!("{label}, {what}"))?;
        grids.push(GridNumbers::from(&gr));
    }

    stage("sensor replacements on a shadow network (typical run, pool)");
    let rdir = sub(dir, "replace")?;
    let mut reps = Vec::new();
    for (name, specs) in [("typical", vec![tspec]), ("pool", t.pool_specs.clone())] {
        let rep = replace::replace(
            setup,
            genome,
            &ReplaceOpts {
                runs: specs.len() as u32,
                key: o.key,
                start: StartMode::Random,
                scenarios: vec![0],
                inputs: vec![],
                with: With::Papers,
                on: ReplaceOn::Shadow,
                specs: Some(specs),
            },
        );
        replace::write(
            &sub(&rdir, name)?,
            &rep,
            &format!("{label}: the paper's replacements on a shadow network ({name})"),
        )?;
        reps.push(ReplaceNumbers {
            runs: rep.runs,
            rows: rep.rows,
        });
    }

    stage("interval replacements");
    let iv = interval_replace::interval(
        setup,
        genome,
        &[tspec],
        &t.pool_specs,
        &interval_replace::IntervalOpts::default(),
    );
    interval_replace::write(
        &sub(dir, "interval-replace")?,
        &iv,
        &format!("{label}: inputs replaced for D s on a shadow network"),
    )?;

    stage("artificial puffs");
    let pplan = RunPlan::single(o.key, PUFF_STARTS, StartMode::Random, &setup.robot);
    let pf = puffs::puffs(
        setup,
        make,
        &puffs::PuffOpts {
            levels: vec![30.0, 75.0],
            spec: pplan.runs[0],
            pool: pplan.runs.clone(),
            wind: o.wind,
            t_first: 200.0,
            onsets: puffs::PAPER_ONSETS_S.to_vec(),
            onset_level: puffs::PAPER_LEVEL,
            genome: Some(genome.clone()),
        },
    );
    puffs::write(&sub(dir, "puffs")?, &pf, label)?;

    stage("correlations, static plumes, o4 histograms");
    let c = correlations::from_runs(&trun, &prun, o.kind == Some(PresetKind::Low));
    correlations::write(
        &sub(dir, "correlations")?,
        &c,
        &format!("{label}: inputs against outputs"),
    )?;
    let st = static_plume::static_plume(
        setup,
        make,
        &static_plume::StaticOpts {
            kinds: vec![
                static_plume::PlumeKind::Snapshot,
                static_plume::PlumeKind::Artificial,
            ],
            frame: static_plume::SNAPSHOT_FRAME,
            pool_runs: STATIC_RUNS,
            key: o.key,
        },
    );
    static_plume::write(&sub(dir, "static-plume")?, &st, setup, label)?;
    let h = o4_hist::O4Hist {
        radius_m: radius,
        bin_width: 2.0 / o4_hist::BINS as f64,
        typical: o4_hist::sample(&trun, radius),
        pool: o4_hist::sample(&prun, radius),
    };
    o4_hist::write(&sub(dir, "o4-histogram")?, &h, label)?;

    let [rt, rp]: [ReplaceNumbers; 2] = reps.try_into().expect("two samples");
    Ok(Numbers {
        typical: typical_numbers,
        wind_angle_mean_deg: w.mean_deg,
        wind_angle_std_deg: w.std_deg,
        wind_angle_evolutions: all,
        gradient_in_odor: (&g.in_odor).into(),
        gradient_entire_run: (&g.entire_run).into(),
        grid_toroid: grids[0],
        grid_infinite: grids[1],
        replace_typical: rt,
        replace_pool: rp,
        interval_typical: iv.typical.shortest_effective_s.clone(),
        interval_pool: iv.pool.shortest_effective_s.clone(),
        interval_pool_cells: iv.pool.cells.clone(),
        puffs_timed: pf
            .timed
            .iter()
            .map(|v| TimedNumbers {
                variant: v.variant.clone(),
                run: v.run.clone(),
                turn_max_median: v.turn_max_median,
                turn_min_median: v.turn_min_median,
                loops_median: v.loops_median,
                moving_median: v.moving_median,
                effect_s_median: v.effect_s_median,
                resumed: v.resumed,
            })
            .collect(),
        puffs_source: pf.source_pool.clone(),
        correlations: c.pairs,
        static_plume: st
            .plumes
            .iter()
            .map(|p| StaticNumbers {
                plume: p.kind,
                high_level: p.high_low.first().and_then(|r| r.level_median),
                low_level: p.high_low.get(1).and_then(|r| r.level_median),
                pool_level_median: p.pool_level_median,
                pool_level_q25: p.pool_level_q25,
                pool_level_q75: p.pool_level_q75,
                pool_odor_fraction_median: p.pool_odor_fraction_median,
                pool_p_within_6m: p.pool_p_within_6m,
            })
            .collect(),
        o4_typical: (&h.typical).into(),
        o4_pool: (&h.pool).into(),
    })
}
