//! Every analysis of one champion with the defaults, as `gpuevo reproduce`
//! runs them (each into its own folder under `dir`, with the PNG, CSV and
//! JSON of the analysis command), and the numbers the paper check reads
//! ([`Numbers`]). The single-run tests run on the typical successful run and
//! on the pool of successes of [`super::typical`], with the analysis seed's
//! starts on the test scenario. Each stage calls the analysis's `run`, the
//! function `gpuevo analyze` calls too.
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
use super::typical::Runs;
use super::{
    animate, correlations, gradient, grid, interval_replace, o4_hist, puffs, quantile, replace,
    static_plume, trace, typical, wind_angle,
};
use crate::config::PresetKind;
use crate::ctrnn::Genome;
use crate::error::{Error, Result};
use crate::eval::{EvalSetup, RunSpec, StartMode};
use crate::strategies::{
    Controller, CtrnnController, MakeController, ReplaceOn, StrategyKind, World,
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

impl From<&puffs::TimedVariant> for TimedNumbers {
    fn from(v: &puffs::TimedVariant) -> Self {
        TimedNumbers {
            variant: v.variant.clone(),
            run: v.run.clone(),
            turn_max_median: v.turn_max_median,
            turn_min_median: v.turn_min_median,
            loops_median: v.loops_median,
            moving_median: v.moving_median,
            effect_s_median: v.effect_s_median,
            resumed: v.resumed,
        }
    }
}

impl From<&static_plume::PlumeRuns> for StaticNumbers {
    fn from(p: &static_plume::PlumeRuns) -> Self {
        StaticNumbers {
            plume: p.kind,
            high_level: p.high_low.first().and_then(|r| r.level_median),
            low_level: p.high_low.get(1).and_then(|r| r.level_median),
            pool_level_median: p.pool_level_median,
            pool_level_q25: p.pool_level_q25,
            pool_level_q75: p.pool_level_q75,
            pool_odor_fraction_median: p.pool_odor_fraction_median,
            pool_p_within_6m: p.pool_p_within_6m,
        }
    }
}

/// A run's first odor and first entry into the near-source circle (s).
type Times = (Option<f32>, Option<f32>);

fn sub(dir: &Path, name: &str) -> Result<PathBuf> {
    let d = dir.join(name);
    std::fs::create_dir_all(&d).map_err(|e| Error::io(&d, e))?;
    Ok(d)
}

/// What every stage reads.
struct Ctx<'a> {
    setup: &'a EvalSetup,
    genome: &'a Genome,
    make: MakeController<'a>,
    dir: &'a Path,
    o: &'a SuiteOpts<'a>,
}

/// The rule's choice, the typical run's start (where no run succeeds, the
/// nearest run's) and the typical run and the pool, recorded.
struct Chosen {
    t: typical::Successes,
    spec: RunSpec,
    runs: Runs,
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
    let c = Ctx {
        setup,
        genome,
        make: &make,
        dir,
        o,
    };
    stage("the typical run and the pool of successes");
    let chosen = choose(&c)?;
    let typical = trace_stage(&c, &chosen)?;
    stage("wind angle (the champion and every evolution)");
    let (w, all) = wind_angle_stage(&c)?;
    stage("gradient");
    let g = gradient_stage(&c)?;
    stage("generalisation maps (toroid, infinite world)");
    let [grid_toroid, grid_infinite] = grid_stage(&c)?;
    stage("sensor replacements on a shadow network (typical run, pool)");
    let [replace_typical, replace_pool] = replace_stage(&c, &chosen)?;
    stage("interval replacements");
    let iv = interval_stage(&c, &chosen)?;
    stage("artificial puffs");
    let pf = puffs_stage(&c)?;
    stage("correlations, static plumes, o4 histograms");
    let low = o.kind == Some(PresetKind::Low);
    let corr = correlations::run(&sub(dir, "correlations")?, &chosen.runs, low, o.label)?;
    let st = static_stage(&c)?;
    let radius = setup.robot.near_radius;
    let h = o4_hist::run(&sub(dir, "o4-histogram")?, &chosen.runs, radius, o.label)?;
    Ok(Numbers {
        typical,
        wind_angle_mean_deg: w.mean_deg,
        wind_angle_std_deg: w.std_deg,
        wind_angle_evolutions: all,
        gradient_in_odor: (&g.in_odor).into(),
        gradient_entire_run: (&g.entire_run).into(),
        grid_toroid,
        grid_infinite,
        replace_typical,
        replace_pool,
        interval_typical: iv.typical.shortest_effective_s,
        interval_pool: iv.pool.shortest_effective_s,
        interval_pool_cells: iv.pool.cells,
        puffs_timed: pf.timed.iter().map(TimedNumbers::from).collect(),
        puffs_source: pf.source_pool,
        correlations: corr.pairs,
        static_plume: st.plumes.iter().map(StaticNumbers::from).collect(),
        o4_typical: (&h.typical).into(),
        o4_pool: (&h.pool).into(),
    })
}

/// The typical run and the pool of successes (`typical`), recorded.
fn choose(c: &Ctx) -> Result<Chosen> {
    let t = typical::successes(
        c.setup,
        c.make,
        c.o.key,
        typical::CANDIDATES,
        0,
        typical::POOL,
    );
    // a controller without a success: its nearest run stands in (flagged
    // in trace.json and the numbers), the pool is empty
    let spec = match (t.typical_spec, t.nearest_spec) {
        (Some(s), _) | (None, Some(s)) => s,
        (None, None) => return Err(Error::Input("no candidate runs".into())),
    };
    let runs = Runs::record(c.setup, c.make, &[spec], &t.pool_specs);
    Ok(Chosen { t, spec, runs })
}

/// `trace/`: the typical run's trace and animation; its numbers and the
/// pool's.
fn trace_stage(c: &Ctx, ch: &Chosen) -> Result<TypicalNumbers> {
    let radius = c.setup.robot.near_radius;
    let tdir = sub(c.dir, "trace")?;
    let (tres, tsteps) = &ch.runs.typical[0];
    trace::run(
        &tdir,
        c.setup,
        &trace::Traced {
            spec: ch.spec,
            kind: StrategyKind::Ctrnn,
            result: *tres,
            steps: tsteps,
            label: c.o.label,
            typical: Some(&ch.t),
        },
        Some(&trace::Gif {
            path: &tdir.join("trajectory.gif"),
            opts: animate::AnimOpts::default(),
        }),
    )?;
    let (first_odor, first_near) = trace::first_times(tsteps, radius);
    let pool = &ch.runs.pool;
    let times: Vec<Times> = pool
        .iter()
        .map(|(_, st)| trace::first_times(st, radius))
        .collect();
    let col = |f: &dyn Fn(&Times) -> Option<f32>| -> Vec<f64> {
        times.iter().filter_map(f).map(|x| x as f64).collect()
    };
    let t = &ch.t;
    Ok(TypicalNumbers {
        rule: typical::RULE.to_string(),
        candidates: t.candidates,
        successes: t.successes,
        index: t.typical.or(t.nearest),
        fallback: t.typical.is_none(),
        d_t: Some(tres.d_t),
        mi_norm: Some(tres.mi_norm),
        first_odor_s: first_odor,
        first_near_s: first_near,
        pool_runs: pool.len(),
        pool_first_odor_s: Spread::of(&col(&|x| x.0)),
        pool_first_near_s: Spread::of(&col(&|x| x.1)),
        pool_mi_norm: Spread::of(&pool.iter().map(|r| r.0.mi_norm).collect::<Vec<_>>()),
    })
}

/// `wind-angle/`: the champion's plume search and every evolution's.
fn wind_angle_stage(c: &Ctx) -> Result<(wind_angle::WindAngle, wind_angle::AllEvolutions)> {
    let (runs, t_min) = (wind_angle::PAPER_RUNS, wind_angle::PAPER_T_MIN_S);
    let o = &wind_angle::WindAngleOpts::new(runs, c.o.key, t_min, c.o.wind);
    let (wdir, kind) = (sub(c.dir, "wind-angle")?, c.o.kind);
    let w = wind_angle::run(c.setup, c.make, o, &wdir, c.o.label, kind)?;
    let preset = kind.map_or("", |k| k.name());
    let evolutions = &c.o.evolutions;
    let all = wind_angle::run_evolutions(c.setup, evolutions, o, &wdir, preset, kind)?;
    Ok((w, all))
}

/// `gradient/`: 30 random starts on the test scenario.
fn gradient_stage(c: &Ctx) -> Result<gradient::Gradient> {
    let o = gradient::GradientOpts::new(30, c.o.key, StartMode::Random, vec![0]);
    gradient::run(c.setup, c.make, &o, &sub(c.dir, "gradient")?, c.o.label)
}

/// `grid/` and `grid-infinite/`: the paper's maps.
fn grid_stage(c: &Ctx) -> Result<[GridNumbers; 2]> {
    let one = |world: World, name: &str| -> Result<GridNumbers> {
        let (cell, runs) = (grid::PAPER_CELL_M, grid::PAPER_RUNS_PER_CELL);
        let o = grid::GridOpts::new(cell, runs, c.o.key, world);
        let title = format!("{}, {}", c.o.label, grid::world_name(world));
        let g = grid::run(c.setup, c.make, &o, &sub(c.dir, name)?, &title)?;
        Ok(GridNumbers::from(&g))
    };
    Ok([
        one(World::Toroid, "grid")?,
        one(World::Infinite, "grid-infinite")?,
    ])
}

/// `replace/typical/` and `replace/pool/`: the paper's three
/// replacements on a shadow network.
fn replace_stage(c: &Ctx, ch: &Chosen) -> Result<[ReplaceNumbers; 2]> {
    let rdir = sub(c.dir, "replace")?;
    let one = |name: &str, specs: Vec<RunSpec>| -> Result<ReplaceNumbers> {
        let o = ReplaceOpts {
            runs: specs.len() as u32,
            key: c.o.key,
            start: StartMode::Random,
            scenarios: vec![0],
            inputs: vec![],
            with: With::Papers,
            on: ReplaceOn::Shadow,
            specs: Some(specs),
        };
        let title = format!(
            "{}: the paper's replacements on a shadow network ({name})",
            c.o.label
        );
        let rep = replace::run(c.setup, c.genome, &o, &sub(&rdir, name)?, &title)?;
        Ok(ReplaceNumbers {
            runs: rep.runs,
            rows: rep.rows,
        })
    };
    Ok([
        one("typical", vec![ch.spec])?,
        one("pool", ch.t.pool_specs.clone())?,
    ])
}

/// `interval-replace/`: the replacements for intervals.
fn interval_stage(c: &Ctx, ch: &Chosen) -> Result<interval_replace::IntervalReport> {
    interval_replace::run(
        c.setup,
        c.genome,
        &[ch.spec],
        &ch.t.pool_specs,
        &interval_replace::IntervalOpts::default(),
        &sub(c.dir, "interval-replace")?,
        c.o.label,
    )
}

/// `puffs/`: the timed puffs and the artificial source.
fn puffs_stage(c: &Ctx) -> Result<puffs::PuffReport> {
    let starts = puffs::starts(c.setup, c.o.key, PUFF_STARTS);
    let o = puffs::PuffOpts::paper(starts, c.o.wind, Some(c.genome.clone()))?;
    puffs::run(c.setup, c.make, &o, &sub(c.dir, "puffs")?, c.o.label)
}

/// `static-plume/`: the snapshot and the artificial plume.
fn static_stage(c: &Ctx) -> Result<static_plume::StaticReport> {
    let o = static_plume::StaticOpts {
        kinds: vec![
            static_plume::PlumeKind::Snapshot,
            static_plume::PlumeKind::Artificial,
        ],
        frame: static_plume::SNAPSHOT_FRAME,
        pool_runs: STATIC_RUNS,
        key: c.o.key,
    };
    static_plume::run(c.setup, c.make, &o, &sub(c.dir, "static-plume")?, c.o.label)
}
