//! Artificial puffs without a plume, in a constant wind and an infinite
//! world (paper 4.2.2), two tests:
//!
//! * **timed puffs** (Fig. 20): puffs of c = 30 for 5 s at t = 200, 350,
//!   380 and 456 s, the robot otherwise in clean air. Paper (high robot):
//!   at the first puff it "first steers slightly to its left (omega =
//!   0.50)", then makes two loops, the turn rate going "from -0.22 at the
//!   onset of the first loop to 0 when exiting the second loop", and
//!   resumes its search after t = 325 s (the 5 s puff acts for 125 s).
//!   Two variants drive the robot on replaced inputs from the first puff
//!   on (the first 200 s are the normal search in every variant): c_f
//!   held at 0 (the paper: "completely removes the circling behavior ...
//!   but leaves intact the initial steering to the left"; here c_f is the
//!   filter's floor, `robot::CF_FLOOR`, the guard of s1's division, so
//!   s2 = -1 and during a puff s1 = c / c_f is huge) and s2 clamped to 0
//!   ("a negligible effect on the looping behavior"; s2 = 0 is what a
//!   c_f of c_max / 2 gives). Measured after the first puff, until the
//!   second: the largest turn rate in the first 10 s, the smallest turn
//!   rate, the loops (the net heading rotation / 360 deg), the fraction of
//!   steps the robot moves (v > 0.01 m/s), and the effect's duration: the
//!   time from the first puff's onset until the wind angle is back within
//!   15 deg of its search value (its circular mean over the 100 s before
//!   the puff) and stays there for 10 s.
//! * **artificial source** (Fig. 21): at `t_first` the robot gets a puff
//!   and an artificial source is placed 4.5 m upwind of it; each time it
//!   enters the 0.6 m band downwind of that source it gets another 5 s
//!   puff; c = 30 and c = 75. The paper: the robot keeps circling the
//!   source; a run here still circles it at the end when it got a puff in
//!   the last 100 s.
//!
//! Each test runs from one start (the figure) and from a pool of starts
//! (the distribution: medians and quartiles).

use std::path::Path;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::{circular_stats_deg, quantile, wrap_pi, write_json};
use crate::ctrnn::Genome;
use crate::error::{Error, Result};
use crate::eval::{EvalSetup, RunPlan, RunSpec, StartMode};
use crate::figures::{self, Dots, Map, Series, PALETTE};
use crate::strategies::runner::MAX_SCHEDULED_PUFFS;
use crate::strategies::{
    run_one, Controller, CtrnnController, Env, MakeController, Odor, PuffSchedule, Puffs, Replace,
    ReplaceOn, Step, World,
};
use crate::table::{Cell, Num, Table};

/// The paper's puff onsets of Fig. 20 (s), level and duration.
pub const PAPER_ONSETS_S: [f32; 4] = [200.0, 350.0, 380.0, 456.0];
pub const PAPER_LEVEL: f32 = 30.0;
pub const PUFF_S: f32 = 5.0;

#[derive(Clone, Debug)]
pub struct PuffOpts {
    /// Levels of the artificial-source test, one run each.
    pub levels: Vec<f32>,
    /// The start of the figures' runs.
    pub spec: RunSpec,
    /// Starts of the distributions.
    pub pool: Vec<RunSpec>,
    pub wind: f32,
    /// First puff of the artificial-source test (s).
    pub t_first: f32,
    /// The timed puffs' onsets (s) and level.
    pub onsets: Vec<f32>,
    pub onset_level: f32,
    /// The CTRNN, for the variants of the timed test (None: no variants).
    pub genome: Option<Genome>,
}

impl PuffOpts {
    /// The paper's tests (c = 30 and 75 around the artificial source from
    /// t = 200 s, the timed puffs of Fig. 20) from `starts` (the figures'
    /// run: the first; an error for none) in a wind of `wind` m/s.
    pub fn paper(starts: Vec<RunSpec>, wind: f32, genome: Option<Genome>) -> Result<Self> {
        let first = starts.first().copied();
        Ok(PuffOpts {
            levels: vec![30.0, 75.0],
            spec: first.ok_or_else(|| Error::Input("the puffs need a start".into()))?,
            pool: starts,
            wind,
            t_first: 200.0,
            onsets: PAPER_ONSETS_S.to_vec(),
            onset_level: PAPER_LEVEL,
            genome,
        })
    }
}

#[derive(Clone, Debug, Serialize)]
pub struct PuffRun {
    pub level: f32,
    pub source: Option<[f32; 2]>,
    /// Distance to the artificial source at t = T (m).
    pub final_distance: Option<f64>,
    /// Puff onsets received.
    pub puffs: usize,
    /// The last puff's onset (s).
    pub last_puff_s: Option<f32>,
    /// Full turns of the heading after the first puff (|net rotation| / 360 deg).
    pub loops: f64,
    #[serde(skip)]
    pub steps: Vec<Step>,
}

/// A run still circles the artificial source at the end when it got a
/// puff in the last `CIRCLING_S` seconds (it passes the band downwind of
/// the source again and again).
pub const CIRCLING_S: f32 = 100.0;

/// The artificial-source test over the pool, per level.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct SourcePool {
    pub level: f32,
    pub runs: usize,
    pub final_distance_median: Option<f64>,
    pub final_distance_q25: Option<f64>,
    pub final_distance_q75: Option<f64>,
    /// Fraction of runs ending within 6 m of the artificial source.
    pub p_within_6m: f64,
    /// Fraction of runs still circling it at the end (a puff in the last
    /// [`CIRCLING_S`] s).
    pub p_circling: f64,
    pub puffs_median: Option<f64>,
}

/// A timed-puff run's numbers after the first puff, until the second.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct TimedNumbers {
    /// Largest turn rate in the first 10 s (rad/s, + = left).
    pub turn_max: Option<f64>,
    /// Smallest turn rate (rad/s).
    pub turn_min: Option<f64>,
    pub loops: Option<f64>,
    /// Fraction of the steps with v > 0.01 m/s.
    pub moving: Option<f64>,
    /// Until the search resumes (s); None: not before the next puff.
    pub effect_s: Option<f64>,
}

/// One variant of the timed test.
#[derive(Clone, Debug, Serialize)]
pub struct TimedVariant {
    /// "normal", "c_f held at 0", "s2 clamped to 0".
    pub variant: String,
    /// The figure's run.
    pub run: TimedNumbers,
    /// Over the pool: median (quartiles) of each number; effect_s over
    /// the runs whose search resumed, `resumed` their fraction.
    pub pool_runs: usize,
    pub turn_max_median: Option<f64>,
    pub turn_min_median: Option<f64>,
    pub loops_median: Option<f64>,
    pub loops_q25: Option<f64>,
    pub loops_q75: Option<f64>,
    pub moving_median: Option<f64>,
    pub effect_s_median: Option<f64>,
    pub resumed: f64,
    #[serde(skip)]
    pub steps: Vec<Step>,
}

#[derive(Clone, Debug, Serialize)]
pub struct PuffReport {
    pub t_first_s: f32,
    pub runs: Vec<PuffRun>,
    pub source_pool: Vec<SourcePool>,
    pub onsets_s: Vec<f32>,
    pub onset_level: f32,
    pub timed: Vec<TimedVariant>,
}

fn source_run(
    setup: &EvalSetup,
    make: MakeController,
    spec: &RunSpec,
    o: &PuffOpts,
    level: f32,
) -> PuffRun {
    let p = Puffs {
        level,
        duration_s: PUFF_S,
        t_first: o.t_first,
        offset: 4.5,
        half_width: 0.3,
    };
    let env = Env {
        odor: Odor::Puffs(p),
        wind: Some([o.wind, 0.0]),
        world: World::Infinite,
        frame: None,
    };
    let mut a = make(0);
    let (_, steps) = run_one(setup, spec, a.as_mut(), &env, true);
    let first = steps.iter().position(|s| s.t >= o.t_first);
    let source = first.map(|k| [steps[k].x - p.offset, steps[k].y]);
    let onsets: Vec<f32> = steps
        .first()
        .filter(|s| s.c > 0.0)
        .map(|s| s.t)
        .into_iter()
        .chain(
            steps
                .windows(2)
                .filter(|w| w[1].c > 0.0 && w[0].c == 0.0)
                .map(|w| w[1].t),
        )
        .collect();
    let puffs = onsets.len();
    let final_distance = source.zip(steps.last()).map(|(s, l)| {
        let (dx, dy) = ((l.x - s[0]) as f64, (l.y - s[1]) as f64);
        dx.hypot(dy)
    });
    let turn: f64 = first
        .map(|k| {
            steps[k..]
                .windows(2)
                .map(|w| wrap_pi((w[1].psi - w[0].psi) as f64))
                .sum()
        })
        .unwrap_or(0.0);
    PuffRun {
        level,
        source,
        final_distance,
        puffs,
        last_puff_s: onsets.last().copied(),
        loops: (turn.abs() / std::f64::consts::TAU * 100.0).round() / 100.0,
        steps,
    }
}

/// The numbers of a timed run between onset `t1` and `t2`.
pub fn timed_numbers(steps: &[Step], t1: f32, t2: f32) -> TimedNumbers {
    let span: Vec<&Step> = steps.iter().filter(|s| s.t >= t1 && s.t < t2).collect();
    let early: Vec<f64> = span
        .iter()
        .filter(|s| s.t < t1 + 10.0)
        .map(|s| s.psi_dot as f64)
        .collect();
    let turn_max = early.iter().copied().reduce(f64::max);
    let turn_min = span.iter().map(|s| s.psi_dot as f64).reduce(f64::min);
    let loops = (span.len() > 1).then(|| {
        span.windows(2)
            .map(|w| wrap_pi((w[1].psi - w[0].psi) as f64))
            .sum::<f64>()
            .abs()
            / std::f64::consts::TAU
    });
    let before: Vec<f64> = steps
        .iter()
        .filter(|s| s.t >= t1 - 100.0 && s.t < t1)
        .map(|s| s.wind_angle() as f64)
        .collect();
    let (search_deg, _) = circular_stats_deg(&before);
    let mut effect_s = None;
    if search_deg.is_finite() {
        let ok = |s: &Step| {
            wrap_pi(s.wind_angle() as f64 - search_deg.to_radians())
                .abs()
                .to_degrees()
                <= 15.0
        };
        let hold = 10.0;
        let after: Vec<&&Step> = span.iter().filter(|s| s.t >= t1 + PUFF_S).collect();
        'outer: for (i, s) in after.iter().enumerate() {
            if s.t + hold > t2 {
                break;
            }
            for q in &after[i..] {
                if q.t >= s.t + hold {
                    break;
                }
                if !ok(q) {
                    continue 'outer;
                }
            }
            effect_s = Some((s.t - t1) as f64);
            break;
        }
    }
    TimedNumbers {
        turn_max,
        turn_min,
        loops,
        moving: (!span.is_empty())
            .then(|| span.iter().filter(|s| s.v > 0.01).count() as f64 / span.len() as f64),
        effect_s,
    }
}

/// The timed test's variants: (name, replacement on the driving network
/// from `t1` on).
fn variants(with_genome: bool, t1: f32) -> Vec<(&'static str, Option<Replace>)> {
    let from = |r: Replace| Replace::Window {
        inner: Box::new(r),
        from_s: t1,
        to_s: f32::INFINITY,
    };
    let mut v = vec![("normal", None)];
    if with_genome {
        v.push(("c_f held at 0", Some(from(Replace::CfZero))));
        v.push((
            "s2 clamped to 0",
            Some(from(Replace::Const {
                input: 1,
                value: 0.0,
            })),
        ));
    }
    v
}

fn timed_run(
    setup: &EvalSetup,
    make: MakeController,
    spec: &RunSpec,
    o: &PuffOpts,
    rep: &Option<Replace>,
) -> Vec<Step> {
    let sched = PuffSchedule::new(o.onset_level, PUFF_S, &o.onsets).expect("at most 16 onsets");
    let env = Env {
        odor: Odor::Schedule(sched),
        wind: Some([o.wind, 0.0]),
        world: World::Infinite,
        frame: None,
    };
    let mut c: Box<dyn Controller> = match (rep, &o.genome) {
        (Some(r), Some(g)) => Box::new(
            CtrnnController::new(g, setup.robot_static(), setup.robot.cf_init)
                .replacing(r.clone(), ReplaceOn::Driving),
        ),
        _ => make(0),
    };
    run_one(setup, spec, c.as_mut(), &env, true).1
}

pub fn puffs(setup: &EvalSetup, make: MakeController, o: &PuffOpts) -> PuffReport {
    let end = setup.robot.steps as f32 * setup.robot.dt;
    let runs = o
        .levels
        .iter()
        .map(|&level| source_run(setup, make, &o.spec, o, level))
        .collect();
    let source_pool = o
        .levels
        .iter()
        .map(|&level| {
            let rs: Vec<PuffRun> = o
                .pool
                .par_iter()
                .map(|sp| {
                    let mut r = source_run(setup, make, sp, o, level);
                    r.steps = Vec::new();
                    r
                })
                .collect();
            let d: Vec<f64> = rs.iter().filter_map(|r| r.final_distance).collect();
            let p: Vec<f64> = rs.iter().map(|r| r.puffs as f64).collect();
            SourcePool {
                level,
                runs: rs.len(),
                final_distance_median: quantile(&d, 0.5),
                final_distance_q25: quantile(&d, 0.25),
                final_distance_q75: quantile(&d, 0.75),
                p_within_6m: d.iter().filter(|&&x| x <= 6.0).count() as f64
                    / rs.len().max(1) as f64,
                p_circling: rs
                    .iter()
                    .filter(|r| r.last_puff_s.is_some_and(|t| t >= end - CIRCLING_S))
                    .count() as f64
                    / rs.len().max(1) as f64,
                puffs_median: quantile(&p, 0.5),
            }
        })
        .collect();
    let mut sorted = o.onsets.clone();
    sorted.sort_by(|a, b| a.total_cmp(b));
    let t1 = sorted.first().copied().unwrap_or(0.0);
    let t2 = sorted
        .get(1)
        .copied()
        .unwrap_or(setup.robot.steps as f32 * setup.robot.dt);
    let timed = if sorted.is_empty() {
        Vec::new()
    } else {
        variants(o.genome.is_some(), t1)
            .into_iter()
            .map(|(name, rep)| {
                let steps = timed_run(setup, make, &o.spec, o, &rep);
                let run = timed_numbers(&steps, t1, t2);
                let pool: Vec<TimedNumbers> = o
                    .pool
                    .par_iter()
                    .map(|sp| timed_numbers(&timed_run(setup, make, sp, o, &rep), t1, t2))
                    .collect();
                let col = |f: &dyn Fn(&TimedNumbers) -> Option<f64>| -> Vec<f64> {
                    pool.iter().filter_map(f).collect()
                };
                let loops = col(&|n| n.loops);
                let n = pool.len();
                TimedVariant {
                    variant: name.into(),
                    run,
                    pool_runs: n,
                    turn_max_median: quantile(&col(&|n| n.turn_max), 0.5),
                    turn_min_median: quantile(&col(&|n| n.turn_min), 0.5),
                    loops_median: quantile(&loops, 0.5),
                    loops_q25: quantile(&loops, 0.25),
                    loops_q75: quantile(&loops, 0.75),
                    moving_median: quantile(&col(&|n| n.moving), 0.5),
                    effect_s_median: quantile(&col(&|n| n.effect_s), 0.5),
                    resumed: pool.iter().filter(|n| n.effect_s.is_some()).count() as f64
                        / n.max(1) as f64,
                    steps,
                }
            })
            .collect()
    };
    PuffReport {
        t_first_s: o.t_first,
        runs,
        source_pool,
        onsets_s: sorted,
        onset_level: o.onset_level,
        timed,
    }
}

/// `n` random starts of key `key` on scenario 0: the figures' run is the
/// first, the distributions' pool all of them.
pub fn starts(setup: &EvalSetup, key: u32, n: u32) -> Vec<RunSpec> {
    RunPlan::single(key, n, StartMode::Random, &setup.robot).runs
}

/// An error unless the timed test's onsets fit a puff schedule.
pub fn check_onsets(onsets: &[f32]) -> Result<()> {
    if onsets.len() > MAX_SCHEDULED_PUFFS {
        return Err(Error::Input(format!(
            "--onsets: {} onsets, at most {MAX_SCHEDULED_PUFFS}",
            onsets.len()
        )));
    }
    Ok(())
}

/// Both tests of `make`'s controller, written into `dir` ([`write`]).
pub fn run(
    setup: &EvalSetup,
    make: MakeController,
    o: &PuffOpts,
    dir: &Path,
    title: &str,
) -> Result<PuffReport> {
    check_onsets(&o.onsets)?;
    let r = puffs(setup, make, o);
    write(dir, &r, title)?;
    Ok(r)
}

/// "200, 350, 380, 456".
fn onsets_text(o: &[f32]) -> String {
    o.iter()
        .map(|t| t.to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

/// The square extent around `pts` and `extra`, padded (more below, for the
/// legend), at most 120 m wide.
fn around(pts: &[(f64, f64)], extra: (f64, f64)) -> [f64; 4] {
    let (mut x0, mut x1, mut y0, mut y1) = (extra.0, extra.0, extra.1, extra.1);
    for p in pts {
        x0 = x0.min(p.0);
        x1 = x1.max(p.0);
        y0 = y0.min(p.1);
        y1 = y1.max(p.1);
    }
    // a third more room below the path, where the legend sits
    let half = (((x1 - x0).max((y1 - y0) * 1.35)) / 2.0 + 3.0).min(60.0);
    let (cx, cy) = ((x0 + x1) / 2.0, y1 + 3.0 - half);
    [cx - half, cx + half, cy - half, cy + half]
}

/// `puffs.json`, `puffs.csv`, `puffs_c<level>.png` (the artificial source:
/// trajectory after the first puff, puff onsets marked) and
/// `puffs_timed.png` (Fig. 20: the variants' trajectories from 20 s before
/// the first timed puff to 100 s after the last, onsets marked) in `dir`.
pub fn write(dir: &Path, r: &PuffReport, title: &str) -> Result<()> {
    write_json(&dir.join("puffs.json"), r)?;
    crate::io::write_atomic(&dir.join("puffs.csv"), csv(r).as_bytes())?;
    for run in &r.runs {
        if let Some(src) = run.source {
            source_png(dir, r, run, src, title)?;
        }
    }
    if let (Some(first), Some(last)) = (r.onsets_s.first(), r.onsets_s.last()) {
        let (t0, t1) = (first - 20.0, last + 100.0);
        timed_png(dir, r, t0, t1, title)?;
        timed_turn_png(dir, r, t0, t1, title)?;
    }
    Ok(())
}

/// `puffs.csv`: each variant's run and pool medians, each level's.
fn csv(r: &PuffReport) -> String {
    let mut t = Table::uniform(
        [
            "test",
            "variant_or_level",
            "sample",
            "turn_max",
            "turn_min",
            "loops",
            "moving",
            "effect_s",
            "final_distance",
            "puffs",
            "p_within_6m",
            "p_circling",
        ],
        Num::Plain,
    );
    let none = || Cell::None;
    for v in &r.timed {
        let n = &v.run;
        let rows = [
            (
                "run",
                [n.turn_max, n.turn_min, n.loops, n.moving, n.effect_s],
            ),
            (
                "pool_median",
                [
                    v.turn_max_median,
                    v.turn_min_median,
                    v.loops_median,
                    v.moving_median,
                    v.effect_s_median,
                ],
            ),
        ];
        for (sample, values) in rows {
            let mut row: Vec<Cell> =
                vec!["timed".into(), v.variant.to_string().into(), sample.into()];
            row.extend(values.map(Cell::from));
            row.extend([none(), none(), none(), none()]);
            t.push(row);
        }
    }
    for (run, pool) in r.runs.iter().zip(&r.source_pool) {
        t.push(vec![
            "source".into(),
            run.level.into(),
            "run".into(),
            none(),
            none(),
            run.loops.into(),
            none(),
            none(),
            run.final_distance.into(),
            run.puffs.into(),
            none(),
            none(),
        ]);
        t.push(vec![
            "source".into(),
            pool.level.into(),
            "pool_median".into(),
            none(),
            none(),
            none(),
            none(),
            none(),
            pool.final_distance_median.into(),
            pool.puffs_median.into(),
            pool.p_within_6m.into(),
            pool.p_circling.into(),
        ]);
    }
    t.csv()
}

/// Puff onsets as yellow dots.
fn onset_dots(points: Vec<(f64, f64)>) -> Dots {
    Dots {
        points,
        fill: [255, 200, 0],
        stroke: [0, 0, 0],
        size: 5,
        label: "puff onset".into(),
    }
}

/// `puffs_c<level>.png`: the artificial-source run after the first puff.
fn source_png(dir: &Path, r: &PuffReport, run: &PuffRun, src: [f32; 2], title: &str) -> Result<()> {
    let after: Vec<&Step> = run.steps.iter().filter(|s| s.t >= r.t_first_s).collect();
    let pts: Vec<(f64, f64)> = after.iter().map(|s| (s.x as f64, s.y as f64)).collect();
    let onsets: Vec<(f64, f64)> = after
        .windows(2)
        .filter(|w| w[1].c > 0.0 && w[0].c == 0.0)
        .map(|w| (w[1].x as f64, w[1].y as f64))
        .chain(after.first().map(|s| (s.x as f64, s.y as f64)))
        .collect();
    figures::map(
        &Map {
            title: format!(
                "{title}: artificial source, puffs c = {}, {} puffs, {:.1} loops",
                run.level, run.puffs, run.loops
            ),
            extent: around(&pts, (src[0] as f64, src[1] as f64)),
            raster: None,
            paths: vec![Series {
                label: format!("robot from t = {} s", r.t_first_s),
                color: PALETTE[0],
                points: pts,
            }],
            dots: vec![onset_dots(onsets)],
            source: [src[0] as f64, src[1] as f64],
            radius: 0.3,
            wind: [1.0, 0.0],
            area: 0.0,
        },
        &dir.join(format!("puffs_c{}.png", run.level)),
    )
}

/// The timed test's title: "TITLE: puffs c = 30, 5 s, at 200, 350 s".
fn timed_title(r: &PuffReport, title: &str) -> String {
    format!(
        "{title}: puffs c = {}, {PUFF_S} s, at {} s",
        r.onset_level,
        onsets_text(&r.onsets_s)
    )
}

/// `puffs_timed.png`: every variant's path from `t0` to `t1` (s).
fn timed_png(dir: &Path, r: &PuffReport, t0: f32, t1: f32, title: &str) -> Result<()> {
    let mut all = Vec::new();
    let mut paths = Vec::new();
    for (i, v) in r.timed.iter().enumerate() {
        let pts: Vec<(f64, f64)> = v
            .steps
            .iter()
            .filter(|s| s.t >= t0 && s.t <= t1)
            .map(|s| (s.x as f64, s.y as f64))
            .collect();
        all.extend(pts.iter().copied());
        let n = &v.run;
        paths.push(Series {
            label: format!(
                "{}: {:.1} loops, moving {:.0}%, turn {} to {} rad/s",
                v.variant,
                n.loops.unwrap_or(f64::NAN),
                100.0 * n.moving.unwrap_or(f64::NAN),
                n.turn_max.map_or("-".into(), |x| format!("{x:.2}")),
                n.turn_min.map_or("-".into(), |x| format!("{x:.2}"))
            ),
            color: PALETTE[i % PALETTE.len()],
            points: pts,
        });
    }
    let onsets: Vec<(f64, f64)> = r
        .timed
        .iter()
        .flat_map(|v| {
            r.onsets_s.iter().filter_map(|&a| {
                v.steps
                    .iter()
                    .find(|s| s.t >= a)
                    .map(|s| (s.x as f64, s.y as f64))
            })
        })
        .collect();
    let c = all.first().copied().unwrap_or((0.0, 0.0));
    figures::map(
        &Map {
            title: timed_title(r, title),
            extent: around(&all, c),
            raster: None,
            paths,
            dots: vec![onset_dots(onsets)],
            source: [f64::NAN, f64::NAN],
            radius: 0.0,
            wind: [1.0, 0.0],
            area: 0.0,
        },
        &dir.join("puffs_timed.png"),
    )
}

/// `puffs_timed_turn.png`: every variant's turn rate, wind angle and speed
/// from `t0` to `t1` (s).
fn timed_turn_png(dir: &Path, r: &PuffReport, t0: f32, t1: f32, title: &str) -> Result<()> {
    let panel = |ylabel: &str, f: &dyn Fn(&Step) -> f64| figures::Panel {
        ylabel: ylabel.into(),
        series: r
            .timed
            .iter()
            .enumerate()
            .map(|(i, v)| Series {
                label: v.variant.clone(),
                color: PALETTE[i % PALETTE.len()],
                points: v
                    .steps
                    .iter()
                    .filter(|s| s.t >= t0 && s.t <= t1)
                    .map(|s| (s.t as f64, f(s)))
                    .collect(),
            })
            .collect(),
        y: None,
    };
    figures::stacked(
        &timed_title(r, title),
        "time t (s)",
        &[
            panel("turn rate psi_dot (rad/s, + = left)", &|s| s.psi_dot as f64),
            panel("wind angle (deg, + = upwind on the left)", &|s| {
                (s.wind_angle() as f64).to_degrees()
            }),
            panel("speed v (m/s)", &|s| s.v as f64),
        ],
        &dir.join("puffs_timed_turn.png"),
    )
}
