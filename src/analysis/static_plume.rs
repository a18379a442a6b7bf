//! Runs on a static plume (paper 3.2.2, Fig. 10: "runs during which the
//! odor concentration is kept static"; the low robot "moves to and
//! subsequently follows the isoline of concentration level ~20.0", goes
//! around the source and steers toward it). Two plumes:
//!
//! * `snapshot`: one frame of the scenario (concentration and wind field)
//!   held for the whole run;
//! * `artificial`: a smooth Gaussian plume from the scenario's source in the
//!   mean wind, c(x, y) = c_src (s0 / s(x)) exp(-(y - y_s)^2 / (2 s(x)^2))
//!   with s(x) = s0 + k (x - x_s) downwind of the source and a round
//!   Gaussian of width s0 upwind of it (c_src 255, s0 1 m, k 0.12: the
//!   centreline reads about 37 at x = 60 m), in a constant wind.
//!
//! On each plume two runs as in the paper, one starting high in the plume
//! and one low (x = 50 m, 8 m above / below the source's y, facing
//! upwind), and a pool of runs from the plume box (x in [40, 60], y in
//! [25, 55], random headings). Per run, the *following phase* runs from the
//! first reading above 0 to the first entry into the 6 m circle (or the
//! end); its *isoline level* is the median reading over the phase's steps
//! at v > 0.01 m/s, with quartiles, and its *odor fraction* the fraction of
//! the phase's steps with a reading above 0 ("without interruption").

use std::path::Path;
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::{quantile, write_json};
use crate::error::Result;
use crate::eval::{EvalSetup, RunPlan, RunSpec, StartMode};
use crate::figures::{self, Colormap, Dots, Map, Raster, Series, PALETTE};
use crate::plume::Scenario;
use crate::strategies::{run_all, Env, MakeController, Step, World};
use crate::table::{Num, Table};

/// The paper's isoline level (Fig. 10).
pub const PAPER_LEVEL: f64 = 20.0;
/// The snapshot's frame by default (t = 600 s).
pub const SNAPSHOT_FRAME: u32 = 1200;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum PlumeKind {
    /// One frame of the scenario held still.
    Snapshot,
    /// A smooth Gaussian plume in a constant wind.
    Artificial,
}

#[derive(Clone, Debug)]
pub struct StaticOpts {
    pub kinds: Vec<PlumeKind>,
    /// The snapshot's frame.
    pub frame: u32,
    /// Runs of the pool from the plume box.
    pub pool_runs: u32,
    pub key: u32,
}

/// One run on a static plume.
#[derive(Clone, Debug, Serialize)]
pub struct StaticRun {
    pub start: [f32; 3],
    #[serde(rename = "d_T")]
    pub d_t: f64,
    pub ended: bool,
    /// First reading above 0 (s).
    pub first_odor_s: Option<f32>,
    /// First entry into the 6 m circle (s).
    pub first_near_s: Option<f32>,
    pub level_median: Option<f64>,
    pub level_q25: Option<f64>,
    pub level_q75: Option<f64>,
    pub odor_fraction: Option<f64>,
    #[serde(skip)]
    pub steps: Vec<Step>,
}

/// One plume's runs.
#[derive(Clone, Debug, Serialize)]
pub struct PlumeRuns {
    pub kind: PlumeKind,
    /// The two runs: high in the plume, then low.
    pub high_low: Vec<StaticRun>,
    pub pool_runs: usize,
    pub pool_p_within_6m: f64,
    /// Median over the pool's runs of their isoline levels, and quartiles.
    pub pool_level_median: Option<f64>,
    pub pool_level_q25: Option<f64>,
    pub pool_level_q75: Option<f64>,
    pub pool_odor_fraction_median: Option<f64>,
    #[serde(skip)]
    pub frame: Vec<u8>,
}

#[derive(Clone, Debug, Serialize)]
pub struct StaticReport {
    pub snapshot_frame: u32,
    pub plumes: Vec<PlumeRuns>,
}

/// The artificial plume's frame on the scenario's grid.
pub fn artificial_frame(s: &Scenario) -> Vec<u8> {
    let i = &s.info;
    let (c_src, s0, k) = (255.0f64, 1.0f64, 0.12f64);
    let [xs, ys] = [i.source[0] as f64, i.source[1] as f64];
    let mut f = vec![0u8; (i.nx * i.ny) as usize];
    for cy in 0..i.ny {
        for cx in 0..i.nx {
            let x = (cx as f64 + 0.5) * i.cell as f64;
            let y = (cy as f64 + 0.5) * i.cell as f64;
            let c = if x >= xs {
                let sx = s0 + k * (x - xs);
                c_src * (s0 / sx) * (-(y - ys).powi(2) / (2.0 * sx * sx)).exp()
            } else {
                c_src * (-((x - xs).powi(2) + (y - ys).powi(2)) / (2.0 * s0 * s0)).exp()
            };
            f[(cy * i.nx + cx) as usize] = c.round().clamp(0.0, 255.0) as u8;
        }
    }
    f
}

/// A one-frame scenario: `frame` and a constant `wind` everywhere.
fn one_frame(s: &Scenario, frame: Vec<u8>, wind: [f32; 2]) -> Scenario {
    let mut info = s.info.clone();
    info.frames = 1;
    Scenario {
        info,
        wind: vec![wind; s.nodes()],
        conc: frame,
    }
}

/// The following phase's numbers of a recorded run.
fn run_numbers(
    spec: &RunSpec,
    r: &crate::cost::RunResult,
    steps: Vec<Step>,
    radius: f32,
) -> StaticRun {
    let first = steps.iter().position(|s| s.c > 0.0);
    let near = steps.iter().position(|s| s.d <= radius);
    let phase: &[Step] = match first {
        Some(a) => {
            let b = near.filter(|&b| b > a).unwrap_or(steps.len());
            &steps[a..b]
        }
        None => &[],
    };
    let levels: Vec<f64> = phase
        .iter()
        .filter(|s| s.v > 0.01)
        .map(|s| s.c as f64)
        .collect();
    StaticRun {
        start: [spec.x0, spec.y0, spec.psi0],
        d_t: r.d_t,
        ended: r.ended,
        first_odor_s: first.map(|k| steps[k].t),
        first_near_s: near.map(|k| steps[k].t),
        level_median: quantile(&levels, 0.5),
        level_q25: quantile(&levels, 0.25),
        level_q75: quantile(&levels, 0.75),
        odor_fraction: (!phase.is_empty())
            .then(|| phase.iter().filter(|s| s.c > 0.0).count() as f64 / phase.len() as f64),
        steps,
    }
}

/// The high and low starts of the paper's two runs (facing upwind).
pub fn high_low_starts(setup: &EvalSetup) -> [[f32; 3]; 2] {
    let ys = setup.scenarios[0].info.source[1];
    let pi = std::f32::consts::PI;
    [[50.0, ys + 8.0, pi], [50.0, ys - 8.0, pi]]
}

/// One static plume's runs.
pub fn plume_runs(
    setup: &EvalSetup,
    make: MakeController,
    kind: PlumeKind,
    frame: u32,
    pool_runs: u32,
    key: u32,
) -> PlumeRuns {
    let base = &setup.scenarios[0];
    let (stat, env, pixels) = match kind {
        PlumeKind::Snapshot => {
            let k = frame.min(base.info.frames - 1);
            (
                setup.clone(),
                Env {
                    frame: Some(k),
                    ..Env::standard()
                },
                base.frame(k).to_vec(),
            )
        }
        PlumeKind::Artificial => {
            let f = artificial_frame(base);
            let mut s = setup.clone();
            s.scenarios = Arc::new(vec![one_frame(
                base,
                f.clone(),
                [base.info.params.wind_mean, 0.0],
            )]);
            (
                s,
                Env {
                    frame: Some(0),
                    wind: Some([base.info.params.wind_mean, 0.0]),
                    world: World::Toroid,
                    ..Env::standard()
                },
                f,
            )
        }
    };
    let radius = setup.robot.near_radius;
    let hl: Vec<RunSpec> = high_low_starts(setup)
        .iter()
        .enumerate()
        .map(|(i, &[x0, y0, psi0])| RunSpec {
            key,
            genome: 0,
            scenario: 0,
            x0,
            y0,
            psi0,
            stream: i as u32,
        })
        .collect();
    let mut pool = RunPlan::single(key, pool_runs, StartMode::Plume, &setup.robot);
    for r in &mut pool.runs {
        r.scenario = 0;
    }
    let hl_runs: Vec<StaticRun> = run_all(&stat, &hl, make, &env, true)
        .into_iter()
        .zip(&hl)
        .map(|((r, st), sp)| run_numbers(sp, &r, st, radius))
        .collect();
    let pool_runs_v: Vec<StaticRun> = run_all(&stat, &pool.runs, make, &env, true)
        .into_iter()
        .zip(&pool.runs)
        .map(|((r, st), sp)| {
            let mut n = run_numbers(sp, &r, st, radius);
            n.steps = Vec::new();
            n
        })
        .collect();
    let levels: Vec<f64> = pool_runs_v.iter().filter_map(|r| r.level_median).collect();
    let fracs: Vec<f64> = pool_runs_v.iter().filter_map(|r| r.odor_fraction).collect();
    let n = pool_runs_v.len();
    PlumeRuns {
        kind,
        high_low: hl_runs,
        pool_runs: n,
        pool_p_within_6m: pool_runs_v.iter().filter(|r| r.ended).count() as f64 / n.max(1) as f64,
        pool_level_median: quantile(&levels, 0.5),
        pool_level_q25: quantile(&levels, 0.25),
        pool_level_q75: quantile(&levels, 0.75),
        pool_odor_fraction_median: quantile(&fracs, 0.5),
        frame: pixels,
    }
}

pub fn static_plume(setup: &EvalSetup, make: MakeController, o: &StaticOpts) -> StaticReport {
    StaticReport {
        snapshot_frame: o.frame,
        plumes: o
            .kinds
            .iter()
            .map(|&k| plume_runs(setup, make, k, o.frame, o.pool_runs, o.key))
            .collect(),
    }
}

/// The static plumes of `make`'s controller, written into `dir` ([`write`]).
pub fn run(
    setup: &EvalSetup,
    make: MakeController,
    o: &StaticOpts,
    dir: &Path,
    title: &str,
) -> Result<StaticReport> {
    let r = static_plume(setup, make, o);
    write(dir, &r, setup, title)?;
    Ok(r)
}

/// Cells of `frame` where the concentration crosses `level` between a cell
/// and its right or upper neighbour: the isoline, as points (m).
fn isoline(frame: &[u8], nx: usize, ny: usize, cell: f64, level: f64) -> Vec<(f64, f64)> {
    let mut pts = Vec::new();
    let v = |i: usize, j: usize| frame[j * nx + i] as f64;
    for j in 0..ny {
        for i in 0..nx {
            let a = v(i, j);
            let cross = |b: f64| (a < level) != (b < level);
            if (i + 1 < nx && cross(v(i + 1, j))) || (j + 1 < ny && cross(v(i, j + 1))) {
                pts.push(((i as f64 + 0.5) * cell, (j as f64 + 0.5) * cell));
            }
        }
    }
    pts
}

/// `static_plume.csv`, `.json` and `static_<kind>.png` (the plume, its
/// isoline at the paper's level 20 and at the runs' median level, the two
/// runs) in `dir`.
pub fn write(dir: &Path, r: &StaticReport, setup: &EvalSetup, title: &str) -> Result<()> {
    let mut t = Table::uniform(
        [
            "plume",
            "run",
            "x0",
            "y0",
            "psi0",
            "d_T",
            "ended",
            "first_odor_s",
            "first_near_s",
            "level_median",
            "level_q25",
            "level_q75",
            "odor_fraction",
        ],
        Num::Plain,
    );
    for p in &r.plumes {
        let kind = serde_json::to_value(p.kind).expect("serialises");
        for (run, s) in ["high", "low"].iter().zip(&p.high_low) {
            t.push(vec![
                kind.as_str().unwrap_or("").into(),
                (*run).into(),
                s.start[0].into(),
                s.start[1].into(),
                s.start[2].into(),
                s.d_t.into(),
                s.ended.into(),
                s.first_odor_s.into(),
                s.first_near_s.into(),
                s.level_median.into(),
                s.level_q25.into(),
                s.level_q75.into(),
                s.odor_fraction.into(),
            ]);
        }
    }
    crate::io::write_atomic(&dir.join("static_plume.csv"), t.csv().as_bytes())?;
    write_json(&dir.join("static_plume.json"), r)?;
    let info = &setup.scenarios[0].info;
    let (nx, ny, cell) = (info.nx as usize, info.ny as usize, info.cell as f64);
    for p in &r.plumes {
        let kind = serde_json::to_value(p.kind).expect("serialises");
        let kind = kind.as_str().unwrap_or("plume");
        let values: Vec<f64> = p.frame.iter().map(|&v| v as f64).collect();
        // the colour ramp up to the 98% quantile of the odor cells, so the
        // plume's body (the isolines the robot follows) is not washed out
        // by the peak at the source
        let odor: Vec<f64> = values.iter().copied().filter(|&v| v > 0.0).collect();
        let vmax = quantile(&odor, 0.98).unwrap_or(1.0).max(1.0);
        let mut dots = vec![Dots {
            points: isoline(&p.frame, nx, ny, cell, PAPER_LEVEL),
            fill: [255, 255, 255],
            stroke: [255, 255, 255],
            size: 1,
            label: format!("isoline c = {PAPER_LEVEL} (paper's level)"),
        }];
        if let Some(l) = p.pool_level_median {
            if (l - PAPER_LEVEL).abs() >= 1.0 {
                dots.push(Dots {
                    points: isoline(&p.frame, nx, ny, cell, l.round().max(1.0)),
                    fill: [230, 60, 200],
                    stroke: [230, 60, 200],
                    size: 1,
                    label: format!("isoline c = {:.0} (pool's median level)", l.round()),
                });
            }
        }
        let paths: Vec<Series> = ["high", "low"]
            .iter()
            .zip(&p.high_low)
            .enumerate()
            .map(|(i, (name, s))| Series {
                label: format!(
                    "start {name}: level {}, d_T {:.1} m",
                    s.level_median
                        .map_or("-".into(), |v| format!("{}", v.round())),
                    s.d_t
                ),
                color: [PALETTE[0], PALETTE[1]][i],
                points: s.steps.iter().map(|s| (s.x as f64, s.y as f64)).collect(),
            })
            .collect();
        let a = info.area as f64;
        figures::map(
            &Map {
                title: format!(
                    "{title}: static {kind} plume (pool: median level {}, P {:.2})",
                    p.pool_level_median
                        .map_or("-".into(), |v| format!("{}", v.round())),
                    p.pool_p_within_6m
                ),
                extent: [0.0, a, 0.0, a],
                raster: Some(Raster {
                    nx,
                    ny,
                    x0: 0.0,
                    y0: 0.0,
                    cell,
                    values: &values,
                    vmin: 0.0,
                    vmax,
                    label: format!("concentration (held still; {vmax:.0} and above: top colour)"),
                    cmap: Colormap::Plume,
                }),
                paths,
                dots,
                source: [info.source[0] as f64, info.source[1] as f64],
                radius: setup.robot.near_radius as f64,
                wind: [info.params.wind_mean as f64, 0.0],
                area: a,
            },
            &dir.join(format!("static_{kind}.png")),
        )?;
    }
    Ok(())
}
