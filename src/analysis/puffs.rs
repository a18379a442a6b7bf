//! Artificial puffs (paper 4.2.3, Fig. 21): without a plume, in a constant
//! wind and an infinite world, the robot searches until `t_first`; then it
//! gets a puff and an artificial source is placed 4.5 m upwind of it; each
//! time it enters the 0.6 m band downwind of that source it gets another
//! 5 s puff. Once with c = 30 and once with c = 75 (by default).

use std::path::Path;

use serde::Serialize;

use super::write_json;
use crate::error::Result;
use crate::eval::{EvalSetup, RunSpec};
use crate::figures::{self, Dots, Map, Series, PALETTE};
use crate::strategies::{run_one, Env, MakeController, Odor, Puffs, Step, World};

#[derive(Clone, Debug)]
pub struct PuffOpts {
    pub levels: Vec<f32>,
    pub spec: RunSpec,
    pub wind: f32,
    pub t_first: f32,
}

#[derive(Clone, Debug, Serialize)]
pub struct PuffRun {
    pub level: f32,
    pub source: Option<[f32; 2]>,
    /// Distance to the artificial source at t = T (m).
    pub final_distance: Option<f64>,
    /// Puff onsets received.
    pub puffs: usize,
    /// Full turns of the heading after the first puff (|net rotation| / 360 deg).
    pub loops: f64,
    #[serde(skip)]
    pub steps: Vec<Step>,
}

#[derive(Clone, Debug, Serialize)]
pub struct PuffReport {
    pub t_first_s: f32,
    pub runs: Vec<PuffRun>,
}

pub fn puffs(setup: &EvalSetup, make: MakeController, o: &PuffOpts) -> PuffReport {
    let runs = o
        .levels
        .iter()
        .map(|&level| {
            let p = Puffs {
                level,
                duration_s: 5.0,
                t_first: o.t_first,
                offset: 4.5,
                half_width: 0.3,
            };
            let env = Env {
                odor: Odor::Puffs(p),
                wind: Some([o.wind, 0.0]),
                world: World::Infinite,
            };
            let mut a = make(0);
            let (_, steps) = run_one(setup, &o.spec, a.as_mut(), &env, true);
            let first = steps.iter().position(|s| s.t >= o.t_first);
            let source = first.map(|k| [steps[k].x - p.offset, steps[k].y]);
            let puffs = steps
                .windows(2)
                .filter(|w| w[1].c > 0.0 && w[0].c == 0.0)
                .count()
                + usize::from(steps.first().is_some_and(|s| s.c > 0.0));
            let final_distance = source.zip(steps.last()).map(|(s, l)| {
                let (dx, dy) = ((l.x - s[0]) as f64, (l.y - s[1]) as f64);
                dx.hypot(dy)
            });
            let turn: f64 = first
                .map(|k| {
                    steps[k..]
                        .windows(2)
                        .map(|w| super::wrap_pi((w[1].psi - w[0].psi) as f64))
                        .sum()
                })
                .unwrap_or(0.0);
            PuffRun {
                level,
                source,
                final_distance,
                puffs,
                loops: (turn.abs() / std::f64::consts::TAU * 100.0).round() / 100.0,
                steps,
            }
        })
        .collect();
    PuffReport {
        t_first_s: o.t_first,
        runs,
    }
}

/// `puffs.json` and `puffs_c<level>.png` (trajectory after the first puff,
/// puff onsets marked) in `dir`.
pub fn write(dir: &Path, r: &PuffReport, title: &str) -> Result<()> {
    write_json(&dir.join("puffs.json"), r)?;
    for run in &r.runs {
        let Some(src) = run.source else { continue };
        let after: Vec<&Step> = run.steps.iter().filter(|s| s.t >= r.t_first_s).collect();
        let pts: Vec<(f64, f64)> = after.iter().map(|s| (s.x as f64, s.y as f64)).collect();
        let onsets: Vec<(f64, f64)> = after
            .windows(2)
            .filter(|w| w[1].c > 0.0 && w[0].c == 0.0)
            .map(|w| (w[1].x as f64, w[1].y as f64))
            .chain(after.first().map(|s| (s.x as f64, s.y as f64)))
            .collect();
        let (mut x0, mut x1, mut y0, mut y1) =
            (src[0] as f64, src[0] as f64, src[1] as f64, src[1] as f64);
        for p in &pts {
            x0 = x0.min(p.0);
            x1 = x1.max(p.0);
            y0 = y0.min(p.1);
            y1 = y1.max(p.1);
        }
        let half = ((x1 - x0).max(y1 - y0) / 2.0 + 3.0).min(60.0);
        let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
        figures::map(
            &Map {
                title: format!(
                    "{title}: puffs c = {}, {} puffs, {:.1} loops",
                    run.level, run.puffs, run.loops
                ),
                extent: [cx - half, cx + half, cy - half, cy + half],
                raster: None,
                paths: vec![Series {
                    label: format!("robot from t = {} s", r.t_first_s),
                    color: PALETTE[0],
                    points: pts,
                }],
                dots: vec![Dots {
                    points: onsets,
                    fill: [255, 200, 0],
                    stroke: [0, 0, 0],
                    size: 5,
                    label: "puff onset".into(),
                }],
                source: [src[0] as f64, src[1] as f64],
                radius: 0.3,
                wind: [1.0, 0.0],
                area: 0.0,
            },
            &dir.join(format!("puffs_c{}.png", run.level)),
        )?;
    }
    Ok(())
}
