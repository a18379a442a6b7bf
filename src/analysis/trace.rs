//! One recorded run (paper Figs. 6, 12, 17, 25, 26): `trace.csv` (every
//! step), `trajectory.png` (positions over the plume frame at the end,
//! white where o4 >= 0 and black where o4 < 0, the dashed 6 m circle, the
//! source and the wind), `activations.png` (outputs with psi_dot, hidden
//! neurons, inputs, concentration over time, stacked as Fig. 26) and
//! `trace.json` (the run's start, cost components, the times it first
//! smelled odor and first came within 6 m, and how it was chosen);
//! [`run`] adds the run's animation (`animate`).

use std::path::Path;

use serde::Serialize;

use super::animate::{self, AnimInfo, AnimOpts};
use super::typical::Successes;
use super::write_json;
use crate::cost::RunResult;
use crate::ctrnn::N_HID;
use crate::error::Result;
use crate::eval::{EvalSetup, RunSpec};
use crate::figures::{self, Colormap, Dots, Map, Panel, Raster, Series, PALETTE};
use crate::strategies::{Step, StrategyKind};
use crate::table::{Cell, Num, Table};

pub const CSV_HEADER: &str =
    "t,x,y,psi,c,c_f,s1,s2,s3,s4,h1,h2,h3,h4,h5,h6,h7,h8,h9,h10,o1,o2,o3,o4,v,psi_dot,d";

/// The CSV text of a trace (angles in rad, psi_dot in rad/s, distances in
/// m; hidden and output columns empty for controllers without them).
pub fn csv(steps: &[Step]) -> String {
    let mut t = Table::uniform(CSV_HEADER.split(','), Num::Plain);
    // n cells of `v`, empty ones for a controller without them
    let opt = |row: &mut Vec<Cell>, v: Option<&[f32]>, n: usize| {
        row.extend((0..n).map(|i| v.map(|v| v[i]).into()));
    };
    for st in steps {
        let mut row: Vec<Cell> = [st.t, st.x, st.y, st.psi, st.c, st.c_f]
            .map(Cell::from)
            .to_vec();
        opt(&mut row, st.s.as_ref().map(|v| &v[..]), 4);
        opt(&mut row, st.h.as_ref().map(|v| &v[..]), N_HID);
        opt(&mut row, st.o.as_ref().map(|v| &v[..]), 4);
        row.extend([st.v, st.psi_dot, st.d].map(Cell::from));
        t.push(row);
    }
    t.csv()
}

/// The columns of [`csv`] (names of [`CSV_HEADER`], in order), one value
/// per step; NaN where the CSV leaves a cell empty.
pub fn columns(steps: &[Step]) -> Vec<(&'static str, Vec<f32>)> {
    let names: Vec<&'static str> = CSV_HEADER.split(',').collect();
    let mut cols: Vec<Vec<f32>> = vec![Vec::with_capacity(steps.len()); names.len()];
    for st in steps {
        let mut row = vec![st.t, st.x, st.y, st.psi, st.c, st.c_f];
        let opt = |row: &mut Vec<f32>, v: Option<&[f32]>, n: usize| match v {
            Some(v) => row.extend_from_slice(&v[..n]),
            None => row.extend(std::iter::repeat_n(f32::NAN, n)),
        };
        opt(&mut row, st.s.as_ref().map(|v| &v[..]), 4);
        opt(&mut row, st.h.as_ref().map(|v| &v[..]), N_HID);
        opt(&mut row, st.o.as_ref().map(|v| &v[..]), 4);
        row.extend([st.v, st.psi_dot, st.d]);
        for (c, v) in cols.iter_mut().zip(row) {
            c.push(v);
        }
    }
    names.into_iter().zip(cols).collect()
}

/// The run `gpuevo trace` records: from `start` (x, y, psi; it must lie in
/// the world [-border, area + border]) with the toroid draws of
/// `key_from_seed(seed)`, else from the start drawn by `start_seed`
/// (default 1) in the `mode` box, on scenario `scenario_index` of the setup.
pub fn spec(
    setup: &EvalSetup,
    scenario_index: u32,
    start: Option<[f32; 3]>,
    start_seed: Option<u64>,
    mode: crate::eval::StartMode,
    seed: u64,
) -> Result<RunSpec> {
    let n = setup.scenarios.len() as u32;
    if scenario_index >= n {
        return Err(crate::Error::Input(format!(
            "--scenario-index {scenario_index} but the set has {n} scenario(s)"
        )));
    }
    Ok(match start {
        Some([x, y, psi]) => {
            check_start(&setup.scenarios[0].info.params, x, y)?;
            RunSpec {
                key: crate::rng::key_from_seed(seed),
                genome: 0,
                scenario: scenario_index,
                x0: x,
                y0: y,
                psi0: psi,
                stream: 0,
            }
        }
        None => {
            let key = crate::rng::key_from_seed(start_seed.unwrap_or(1));
            crate::eval::RunPlan::round_robin(key, 0..1, &[scenario_index], 1, mode, &setup.robot)
                .runs[0]
        }
    })
}

/// `--start`'s check: (x, y) must lie in the world [-border, area + border].
pub fn check_start(p: &crate::config::PlumeParams, x: f32, y: f32) -> Result<()> {
    let (lo, hi) = (-p.border, p.area + p.border);
    if !(lo..=hi).contains(&x) || !(lo..=hi).contains(&y) {
        return Err(crate::Error::Input(format!(
            "--start: ({x}, {y}) lies outside the world [{lo}, {hi}] m x [{lo}, {hi}] m"
        )));
    }
    Ok(())
}

#[derive(Serialize)]
struct Summary<'a> {
    strategy: StrategyKind,
    preset: &'a str,
    scenario_seed: u64,
    start: [f32; 3],
    steps: usize,
    result: RunResult,
    /// First reading above 0 and first entry into the near-source circle (s).
    first_odor_s: Option<f32>,
    first_near_s: Option<f32>,
    /// How the run was chosen, when by the typical-run rule.
    #[serde(skip_serializing_if = "Option::is_none")]
    typical: Option<Typical<'a>>,
}

#[derive(Serialize)]
struct Typical<'a> {
    rule: &'static str,
    #[serde(flatten)]
    successes: &'a Successes,
}

/// The first time a reading is above 0, and the first time the robot is
/// within `radius` of the source (s).
pub fn first_times(steps: &[Step], radius: f32) -> (Option<f32>, Option<f32>) {
    (
        steps.iter().find(|s| s.c > 0.0).map(|s| s.t),
        steps.iter().find(|s| s.d <= radius).map(|s| s.t),
    )
}

/// A recorded run and what names it.
pub struct Traced<'a> {
    pub spec: RunSpec,
    pub kind: StrategyKind,
    pub result: RunResult,
    pub steps: &'a [Step],
    /// Names the controller in titles.
    pub label: &'a str,
    /// The rule's choice the run is (recorded in trace.json).
    pub typical: Option<&'a Successes>,
}

/// Where the run's animation goes and how it is drawn.
pub struct Gif<'a> {
    pub path: &'a Path,
    pub opts: AnimOpts,
}

/// The trace's files ([`write`]) and, with `gif`, the run's animation
/// (`animate::animate`; the file's folder is created when missing).
pub fn run(
    dir: &Path,
    setup: &EvalSetup,
    t: &Traced,
    gif: Option<&Gif>,
) -> Result<Option<AnimInfo>> {
    write(dir, setup, t)?;
    let Some(g) = gif else { return Ok(None) };
    if let Some(d) = g.path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(d).map_err(|e| crate::Error::io(d, e))?;
    }
    let scen = &setup.scenarios[t.spec.scenario as usize];
    let radius = setup.robot.near_radius;
    animate::animate(scen, t.steps, radius, t.label, &g.opts, g.path).map(Some)
}

/// Writes the trace's files into `dir`: `trace.csv`, `trace.json`,
/// `trajectory.png`, `activations.png`.
pub fn write(dir: &Path, setup: &EvalSetup, t: &Traced) -> Result<()> {
    crate::io::write_atomic(&dir.join("trace.csv"), csv(t.steps).as_bytes())?;
    write_summary(dir, setup, t)?;
    trajectory_png(dir, setup, t)?;
    activations_png(dir, setup, t)
}

/// `trace.json`.
fn write_summary(dir: &Path, setup: &EvalSetup, t: &Traced) -> Result<()> {
    let (first_odor_s, first_near_s) = first_times(t.steps, setup.robot.near_radius);
    let info = &setup.scenarios[t.spec.scenario as usize].info;
    write_json(
        &dir.join("trace.json"),
        &Summary {
            strategy: t.kind,
            preset: &info.preset,
            scenario_seed: info.seed,
            start: [t.spec.x0, t.spec.y0, t.spec.psi0],
            steps: t.steps.len(),
            result: t.result,
            first_odor_s,
            first_near_s,
            typical: t.typical.map(|s| Typical {
                rule: super::typical::RULE,
                successes: s,
            }),
        },
    )
}

/// `trajectory.png`: the path over the plume frame at the end.
fn trajectory_png(dir: &Path, setup: &EvalSetup, t: &Traced) -> Result<()> {
    let (steps, result) = (t.steps, &t.result);
    let scen = &setup.scenarios[t.spec.scenario as usize];
    let info = &scen.info;
    let last = steps.len().saturating_sub(1) as u32;
    let frame = scen.frame(last);
    let values: Vec<f64> = frame.iter().map(|&v| v as f64).collect();
    let vmax = values.iter().copied().fold(1.0, f64::max);
    let (a, b) = (info.area as f64, info.border as f64);
    let outside = steps
        .iter()
        .any(|s| s.x < 0.0 || s.y < 0.0 || s.x as f64 > a || s.y as f64 > a);
    let extent = if outside {
        [-b, a + b, -b, a + b]
    } else {
        [0.0, a, 0.0, a]
    };
    let pts = |on: bool| -> Vec<(f64, f64)> {
        steps
            .iter()
            .filter(|s| s.o4 == on)
            .map(|s| (s.x as f64, s.y as f64))
            .collect()
    };
    let start = steps.first().map(|s| (s.x as f64, s.y as f64));
    let dots = |points, rgb: [u8; 3], label: &str| Dots {
        points,
        fill: rgb,
        stroke: rgb,
        size: 2,
        label: label.into(),
    };
    figures::map(
        &Map {
            title: format!(
                "{}: d_T = {:.1} m, I/H = {:.2} (t = 0-{:.0} s)",
                t.label,
                result.d_t,
                result.mi_norm,
                steps.last().map_or(0.0, |s| s.t)
            ),
            extent,
            raster: Some(Raster {
                nx: info.nx as usize,
                ny: info.ny as usize,
                x0: 0.0,
                y0: 0.0,
                cell: info.cell as f64,
                values: &values,
                vmin: 0.0,
                vmax,
                label: format!("concentration at t = {:.0} s", last as f32 * info.dt),
                cmap: Colormap::Plume,
            }),
            paths: vec![],
            dots: vec![
                dots(pts(true), [255, 255, 255], "o4 >= 0"),
                dots(pts(false), [0, 0, 0], "o4 < 0"),
                Dots {
                    points: start.into_iter().collect(),
                    fill: [40, 90, 230],
                    stroke: [255, 255, 255],
                    size: 6,
                    label: "start".into(),
                },
            ],
            source: [info.source[0] as f64, info.source[1] as f64],
            radius: setup.robot.near_radius as f64,
            wind: [info.params.wind_mean as f64, 0.0],
            area: a,
        },
        &dir.join("trajectory.png"),
    )
}

/// A series of `f` over the run's time, in palette colour `i`.
fn series(steps: &[Step], label: String, i: usize, f: &dyn Fn(&Step) -> f64) -> Series {
    Series {
        label,
        color: PALETTE[i % PALETTE.len()],
        points: steps.iter().map(|s| (s.t as f64, f(s))).collect(),
    }
}

/// A network's panels: outputs with psi_dot, hidden neurons, inputs.
fn network_panels(steps: &[Step], psi_dot_max: f64) -> Vec<Panel> {
    let line = |label, i, f: &dyn Fn(&Step) -> f64| series(steps, label, i, f);
    let mut outs: Vec<Series> = (0..4)
        .map(|i| {
            line(format!("o{}", i + 1), i, &|s| {
                s.o.map_or(f64::NAN, |o| o[i] as f64)
            })
        })
        .collect();
    outs.push(line("psi_dot / max".into(), 4, &|s| {
        s.psi_dot as f64 / psi_dot_max
    }));
    vec![
        Panel {
            ylabel: "outputs".into(),
            series: outs,
            y: Some((-1.05, 1.05)),
        },
        Panel {
            ylabel: "hidden activations".into(),
            series: (0..N_HID)
                .map(|j| {
                    line(format!("h{}", j + 1), j, &|s| {
                        s.h.map_or(f64::NAN, |h| h[j] as f64)
                    })
                })
                .collect(),
            y: Some((-1.05, 1.05)),
        },
        Panel {
            ylabel: "inputs (s1 clipped to [-1, 3])".into(),
            series: (0..4)
                .map(|i| {
                    line(format!("s{}", i + 1), i, &|s| {
                        s.s.map_or(f64::NAN, |v| (v[i] as f64).clamp(-1.0, 3.0))
                    })
                })
                .collect(),
            y: Some((-1.05, 3.05)),
        },
    ]
}

/// A controller without a network: turn rate with o4, speed.
fn plain_panels(steps: &[Step]) -> Vec<Panel> {
    let line = |label: &str, i, f: &dyn Fn(&Step) -> f64| series(steps, label.into(), i, f);
    vec![
        Panel {
            ylabel: "turn rate (rad/s), o4".into(),
            series: vec![
                line("psi_dot", 4, &|s| s.psi_dot as f64),
                line("o4 >= 0", 3, &|s| s.o4 as u8 as f64),
            ],
            y: None,
        },
        Panel {
            ylabel: "speed (m/s)".into(),
            series: vec![line("v", 2, &|s| s.v as f64)],
            y: None,
        },
    ]
}

/// `activations.png`, stacked as Fig. 26, with odor and distance last.
fn activations_png(dir: &Path, setup: &EvalSetup, t: &Traced) -> Result<()> {
    let steps = t.steps;
    let mut panels = if steps.first().is_some_and(|s| s.o.is_some()) {
        network_panels(steps, setup.robot.psi_dot_max as f64)
    } else {
        plain_panels(steps)
    };
    let line = |label: &str, i, f: &dyn Fn(&Step) -> f64| series(steps, label.into(), i, f);
    panels.push(Panel {
        ylabel: "odor, distance".into(),
        series: vec![
            line("c", 0, &|s| s.c as f64),
            line("c_f", 1, &|s| s.c_f as f64),
            line("d (m)", 7, &|s| s.d as f64),
        ],
        y: None,
    });
    figures::stacked(
        &format!("{}: activity over time", t.label),
        "time t (s)",
        &panels,
        &dir.join("activations.png"),
    )
}
