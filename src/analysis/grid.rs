//! Generalisation maps (paper Figs. 7, 18): runs from the centre of every
//! `cell` x `cell` m cell of the plume area (`runs_per_cell` runs each,
//! random headings), on the random toroid or with the plume alone in an
//! infinite world. Three maps: P(d_T <= 6 m) per start cell, the final
//! distance d_T (the paper's left panels: white 0 to black at the largest
//! d_T; paper low: 13.8 m on the toroid, 484 m in the infinite world; high
//! 52 m) and each start's class (the paper's right panels): ends at the
//! source (white), passes within 6 m but does not end there (grey), never
//! passes (black); paper low toroid: all but 2 of the 6400 starts end at
//! the source.

use std::path::Path;

use serde::Serialize;

use super::write_json;
use crate::error::{Error, Result};
use crate::eval::{EvalSetup, RunSpec};
use crate::figures::{self, Colormap, Map, Raster};
use crate::rng::{self, purpose};
use crate::strategies::{run_all, Env, MakeController, World};
use crate::table::{Num, Table};

/// The paper's map: a start in every 1 m x 1 m cell of the area.
pub const PAPER_CELL_M: f32 = 1.0;
pub const PAPER_RUNS_PER_CELL: u32 = 1;

#[derive(Clone, Debug)]
pub struct GridOpts {
    pub cell: f32,
    pub runs_per_cell: u32,
    pub key: u32,
    pub world: World,
    /// Constant wind instead of the scenario's (tests).
    pub wind: Option<[f32; 2]>,
    pub scenario: u32,
}

impl GridOpts {
    /// `runs_per_cell` runs from every `cell` m cell on scenario 0 in its
    /// own wind.
    pub fn new(cell: f32, runs_per_cell: u32, key: u32, world: World) -> Self {
        GridOpts {
            cell,
            runs_per_cell,
            key,
            world,
            wind: None,
            scenario: 0,
        }
    }
}

#[derive(Clone, Debug, Serialize)]
pub struct GridCell {
    pub x: f32,
    pub y: f32,
    pub p_within_6m: f64,
    /// Fraction of the cell's runs that came within 6 m at some time
    /// (ended runs included).
    pub p_passed: f64,
    #[serde(rename = "d_T_mean")]
    pub d_t_mean: f64,
    #[serde(rename = "d_T_max")]
    pub d_t_max: f64,
}

impl GridCell {
    /// The cell's class value: 1 ends at the source, 0.5 passes within
    /// 6 m without ending there, 0 never passes (the mean over its runs).
    pub fn class(&self) -> f64 {
        0.5 * (self.p_within_6m + self.p_passed)
    }
}

#[derive(Clone, Debug, Serialize)]
pub struct Grid {
    pub world: World,
    pub cell_m: f32,
    pub runs_per_cell: u32,
    pub n: usize,
    /// Mean of P(d_T <= 6 m) over the cells.
    pub p_mean: f64,
    /// Runs that end within 6 m, that pass within 6 m without ending there,
    /// that never pass.
    pub ends: usize,
    pub passes_only: usize,
    pub never: usize,
    /// The largest final distance of any run (m).
    #[serde(rename = "d_T_max")]
    pub d_t_max: f64,
    pub cells: Vec<GridCell>,
}

pub fn grid(setup: &EvalSetup, make: MakeController, o: &GridOpts) -> Result<Grid> {
    let area = setup.scenarios[0].info.area;
    let n = (area / o.cell).round() as usize;
    if n == 0 || (n as f32 * o.cell - area).abs() > 1e-3 {
        return Err(Error::Input(format!(
            "--cell {} does not divide the {area} m area",
            o.cell
        )));
    }
    let mut specs = Vec::with_capacity(n * n * o.runs_per_cell as usize);
    for j in 0..n {
        for i in 0..n {
            for _ in 0..o.runs_per_cell {
                let idx = specs.len() as u32;
                let u = rng::uniform(o.key, idx, 0, purpose::START_PSI) as f64;
                specs.push(RunSpec {
                    key: o.key,
                    genome: 0,
                    scenario: o.scenario,
                    x0: (i as f32 + 0.5) * o.cell,
                    y0: (j as f32 + 0.5) * o.cell,
                    psi0: (-std::f64::consts::PI + std::f64::consts::TAU * u) as f32,
                    stream: idx,
                });
            }
        }
    }
    let env = Env {
        world: o.world,
        wind: o.wind,
        ..Env::standard()
    };
    let res = run_all(setup, &specs, make, &env, false);
    let r = o.runs_per_cell as usize;
    let cells: Vec<GridCell> = res
        .chunks(r)
        .zip(specs.chunks(r))
        .map(|(rs, sp)| GridCell {
            x: sp[0].x0,
            y: sp[0].y0,
            p_within_6m: rs.iter().filter(|x| x.0.ended).count() as f64 / r as f64,
            p_passed: rs.iter().filter(|x| x.0.passed).count() as f64 / r as f64,
            d_t_mean: rs.iter().map(|x| x.0.d_t).sum::<f64>() / r as f64,
            d_t_max: rs.iter().map(|x| x.0.d_t).fold(0.0, f64::max),
        })
        .collect();
    let p_mean = cells.iter().map(|c| c.p_within_6m).sum::<f64>() / cells.len() as f64;
    let ends = res.iter().filter(|x| x.0.ended).count();
    let passed = res.iter().filter(|x| x.0.passed).count();
    Ok(Grid {
        world: o.world,
        cell_m: o.cell,
        runs_per_cell: o.runs_per_cell,
        n,
        p_mean,
        ends,
        passes_only: passed - ends,
        never: res.len() - passed,
        d_t_max: res.iter().map(|x| x.0.d_t).fold(0.0, f64::max),
        cells,
    })
}

/// The map of `make`'s controller, written into `dir` ([`write`]).
pub fn run(
    setup: &EvalSetup,
    make: MakeController,
    o: &GridOpts,
    dir: &Path,
    title: &str,
) -> Result<Grid> {
    let g = grid(setup, make, o)?;
    write(dir, &g, setup, title)?;
    Ok(g)
}

/// What a map's world is called in titles.
pub fn world_name(world: World) -> &'static str {
    match world {
        World::Toroid => "random toroid",
        World::Infinite => "infinite world",
    }
}

impl Grid {
    /// The numbers `gpuevo analyze grid` prints.
    pub fn summary(&self) -> serde_json::Value {
        serde_json::json!({
            "p_mean": self.p_mean, "world": self.world, "cells": self.cells.len(), "runs_per_cell": self.runs_per_cell,
            "ends": self.ends, "passes_only": self.passes_only, "never": self.never, "d_T_max": self.d_t_max,
        })
    }
}

/// `grid.png` (P per start cell), `grid_d_T.png` (mean d_T per cell, white
/// 0 to black at the largest), `grid_class.png` (ends / passes / never),
/// `grid.csv`, `grid.json` in `dir`; `title` names the controller and world.
pub fn write(dir: &Path, g: &Grid, setup: &EvalSetup, title: &str) -> Result<()> {
    let mut t = Table::uniform(
        [
            "x",
            "y",
            "p_within_6m",
            "p_passed",
            "class",
            "d_T_mean",
            "d_T_max",
        ],
        Num::Plain,
    );
    for c in &g.cells {
        t.push(vec![
            c.x.into(),
            c.y.into(),
            c.p_within_6m.into(),
            c.p_passed.into(),
            c.class().into(),
            c.d_t_mean.into(),
            c.d_t_max.into(),
        ]);
    }
    crate::io::write_atomic(&dir.join("grid.csv"), t.csv().as_bytes())?;
    write_json(&dir.join("grid.json"), g)?;
    let info = &setup.scenarios[0].info;
    let runs = g.ends + g.passes_only + g.never;
    let panel = |file: &str, what: String, values: Vec<f64>, vmax: f64, label: String, cmap| {
        figures::map(
            &Map {
                title: format!("{title}: {what}"),
                extent: [0.0, info.area as f64, 0.0, info.area as f64],
                raster: Some(Raster {
                    nx: g.n,
                    ny: g.n,
                    x0: 0.0,
                    y0: 0.0,
                    cell: g.cell_m as f64,
                    values: &values,
                    vmin: 0.0,
                    vmax,
                    label,
                    cmap,
                }),
                paths: vec![],
                dots: vec![],
                source: [info.source[0] as f64, info.source[1] as f64],
                radius: setup.robot.near_radius as f64,
                wind: [1.0, 0.0],
                area: info.area as f64,
            },
            &dir.join(file),
        )
    };
    panel(
        "grid.png",
        format!("P(d_T <= 6 m) per start (mean {:.3})", g.p_mean),
        g.cells.iter().map(|c| c.p_within_6m).collect(),
        1.0,
        "P(d_T <= 6 m) from this start cell".into(),
        Colormap::Viridis,
    )?;
    panel(
        "grid_d_T.png",
        format!("final distance (max {:.1} m)", g.d_t_max),
        g.cells.iter().map(|c| c.d_t_mean).collect(),
        g.d_t_max.max(1e-9),
        "mean d_T from this start cell (m)".into(),
        Colormap::GreyReversed,
    )?;
    panel(
        "grid_class.png",
        format!("{} of {runs} starts end at the source", g.ends),
        g.cells.iter().map(GridCell::class).collect(),
        1.0,
        format!(
            "white: ends at the source ({}), grey: passes within 6 m ({}), black: never ({})",
            g.ends, g.passes_only, g.never
        ),
        Colormap::Grey,
    )
}
