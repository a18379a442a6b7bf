//! Run plans: which genome runs on which scenario from which start, with
//! which stream of toroid draws. Starts are drawn with the counter-based RNG
//! from the plan's key, and every run's stream is set by the builder, so a
//! plan is a pure function of (key, sizes, start mode) on every backend, and
//! an evaluator may batch or split its runs freely.

use std::ops::Range;

use serde::{Deserialize, Serialize};

use crate::config::RobotParams;
use crate::rng::{self, purpose};

/// Where runs start.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum StartMode {
    /// Paper 2.4: x in [56, 80], y in [0, 80], heading in [-pi, pi].
    Random,
    /// Paper 3.2 (moth comparison): inside the plume, x in [40, 60], y in [25, 55].
    Plume,
}

impl std::fmt::Display for StartMode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(match self {
            StartMode::Random => "random",
            StartMode::Plume => "plume",
        })
    }
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RunSpec {
    /// RNG key of this run's start and toroid draws.
    pub key: u32,
    pub genome: u32,
    pub scenario: u32,
    pub x0: f32,
    pub y0: f32,
    pub psi0: f32,
    /// Entity of this run's toroid draws `(key, stream, step, TOROID_*)`.
    /// Plans with their own draws per run number them by position; common
    /// random numbers give run slot r of every genome stream r.
    pub stream: u32,
}

/// Streams numbered by position in a batch ([`RunPlan::with_streams_from`])
/// wrap at this count: the batches of `evolve` were once evaluated in chunks
/// of 8192 runs that numbered their runs from 0, and the numbering is kept
/// so those runs' results stay what they were.
pub const STREAM_WRAP: usize = 8192;

/// Run `i`'s start under `key`: uniform in the mode's box, heading in [-pi, pi].
fn draw_start(key: u32, i: u32, b: [f32; 4]) -> (f32, f32, f32) {
    let u = |p| rng::uniform(key, i, 0, p) as f64;
    (
        (b[0] as f64 + (b[1] - b[0]) as f64 * u(purpose::START_X)) as f32,
        (b[2] as f64 + (b[3] - b[2]) as f64 * u(purpose::START_Y)) as f32,
        (-std::f64::consts::PI + std::f64::consts::TAU * u(purpose::START_PSI)) as f32,
    )
}

/// Run `i`'s start `(x0, y0, psi0)` under `key` in the box of `mode`: the
/// start that run i of [`RunPlan::build`] (and so of `gpuevo eval`'s
/// plan for one scenario) gets (the gym environments, `gym`, draw every
/// episode's start here).
pub fn start_of(key: u32, i: u32, mode: StartMode, robot: &RobotParams) -> (f32, f32, f32) {
    draw_start(key, i, start_box(mode, robot))
}

fn start_box(mode: StartMode, robot: &RobotParams) -> [f32; 4] {
    match mode {
        StartMode::Random => robot.random_box,
        StartMode::Plume => robot.plume_box,
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct RunPlan {
    pub runs: Vec<RunSpec>,
}

impl RunPlan {
    /// `per_scenario` runs of each of `n_genomes` genomes on each of the
    /// scenarios `scenarios`, genome-major. Run i draws its start from
    /// `(key, i, 0, START_*)` and its toroid from stream i.
    pub fn build(
        key: u32,
        n_genomes: u32,
        scenarios: &[u32],
        per_scenario: u32,
        mode: StartMode,
        robot: &RobotParams,
    ) -> RunPlan {
        let b = start_box(mode, robot);
        let mut runs =
            Vec::with_capacity((n_genomes as usize) * scenarios.len() * per_scenario as usize);
        for g in 0..n_genomes {
            for &s in scenarios {
                for _ in 0..per_scenario {
                    let i = runs.len() as u32;
                    let (x0, y0, psi0) = draw_start(key, i, b);
                    runs.push(RunSpec {
                        key,
                        genome: g,
                        scenario: s,
                        x0,
                        y0,
                        psi0,
                        stream: i,
                    });
                }
            }
        }
        RunPlan { runs }
    }

    /// `runs` runs of each genome of `genomes`, run r of a genome on
    /// scenario `scenarios[r % len]` (the paper's 2 runs per training scenario
    /// for R = 6), genome-major. Run i of the plan draws its start from
    /// `(key, i, 0, START_*)` and its toroid from stream i (whatever the
    /// first genome's index).
    pub fn round_robin(
        key: u32,
        genomes: Range<u32>,
        scenarios: &[u32],
        runs: u32,
        mode: StartMode,
        robot: &RobotParams,
    ) -> RunPlan {
        let b = start_box(mode, robot);
        let n_genomes = genomes.len();
        let mut out = Vec::with_capacity(n_genomes * runs as usize);
        for (g, genome) in genomes.enumerate() {
            for r in 0..runs {
                let i = g as u32 * runs + r;
                let (x0, y0, psi0) = draw_start(key, i, b);
                out.push(RunSpec {
                    key,
                    genome,
                    scenario: scenarios[r as usize % scenarios.len()],
                    x0,
                    y0,
                    psi0,
                    stream: i,
                });
            }
        }
        RunPlan { runs: out }
    }

    /// `runs` runs of one controller (genome 0) on one scenario (0): the
    /// [`RunPlan::round_robin`] of the analyses, the comparison and the
    /// tests of one controller.
    pub fn single(key: u32, runs: u32, mode: StartMode, robot: &RobotParams) -> RunPlan {
        RunPlan::round_robin(key, 0..1, &[0], runs, mode, robot)
    }

    /// Common random numbers: like [`RunPlan::round_robin`], but run slot r
    /// of every genome has the same start `(key, r, 0, START_*)`, the same
    /// scenario and the same toroid stream r, so genomes are compared on
    /// identical conditions (identical genomes get identical results).
    pub fn common(
        key: u32,
        genomes: Range<u32>,
        scenarios: &[u32],
        runs: u32,
        mode: StartMode,
        robot: &RobotParams,
    ) -> RunPlan {
        let b = start_box(mode, robot);
        let slots: Vec<(f32, f32, f32)> = (0..runs).map(|r| draw_start(key, r, b)).collect();
        let mut out = Vec::with_capacity(genomes.len() * runs as usize);
        for genome in genomes {
            for (r, &(x0, y0, psi0)) in slots.iter().enumerate() {
                out.push(RunSpec {
                    key,
                    genome,
                    scenario: scenarios[r % scenarios.len()],
                    x0,
                    y0,
                    psi0,
                    stream: r as u32,
                });
            }
        }
        RunPlan { runs: out }
    }

    /// The plan of `gpuevo eval` (and of the Python package's
    /// `Evaluator.evaluate`): `runs` runs per genome spread evenly over
    /// `n_scenarios` scenarios, scenario-major: genome 0 gets the first
    /// `runs` runs of [`RunPlan::build`] with `ceil(runs / n_scenarios)`
    /// per scenario. With `crn` every genome gets genome 0's runs (same
    /// starts, scenarios and toroid streams); without, genome g gets its
    /// own runs of that `build` plan over all genomes (its first `runs`),
    /// so genome 0 has the same runs either way.
    #[allow(clippy::too_many_arguments)]
    pub fn eval(
        key: u32,
        n_genomes: u32,
        n_scenarios: u32,
        runs: u32,
        mode: StartMode,
        robot: &RobotParams,
        crn: bool,
    ) -> RunPlan {
        let ids: Vec<u32> = (0..n_scenarios).collect();
        let per = runs.div_ceil(n_scenarios.max(1));
        let take = runs as usize;
        if crn {
            let mut one = RunPlan::build(key, 1, &ids, per, mode, robot);
            one.runs.truncate(take);
            let mut out = Vec::with_capacity(n_genomes as usize * take);
            for g in 0..n_genomes {
                out.extend(one.runs.iter().map(|r| RunSpec { genome: g, ..*r }));
            }
            RunPlan { runs: out }
        } else {
            let all = RunPlan::build(key, n_genomes, &ids, per, mode, robot);
            let each = per as usize * ids.len();
            let runs = all
                .runs
                .chunks(each.max(1))
                .flat_map(|c| c[..take.min(c.len())].iter().copied())
                .collect();
            RunPlan { runs }
        }
    }

    /// Appends another plan's runs (their keys and streams travel with them).
    pub fn extend(&mut self, other: RunPlan) {
        self.runs.extend(other.runs);
    }

    /// The plan as a part of a batch whose runs draw from streams numbered
    /// by position: run i gets stream (first + i) mod [`STREAM_WRAP`].
    pub fn with_streams_from(mut self, first: usize) -> RunPlan {
        for (i, r) in self.runs.iter_mut().enumerate() {
            r.stream = ((first + i) % STREAM_WRAP) as u32;
        }
        self
    }

    /// Run indices sorted by scenario, and the `(scenario, start, count)`
    /// ranges of that order: both backends step one scenario's robots together.
    pub fn by_scenario(&self) -> (Vec<usize>, Vec<(u32, usize, usize)>) {
        let mut order: Vec<usize> = (0..self.runs.len()).collect();
        order.sort_by_key(|&i| self.runs[i].scenario);
        let mut ranges = Vec::new();
        let mut s0 = 0;
        while s0 < order.len() {
            let sc = self.runs[order[s0]].scenario;
            let mut e = s0;
            while e < order.len() && self.runs[order[e]].scenario == sc {
                e += 1;
            }
            ranges.push((sc, s0, e - s0));
            s0 = e;
        }
        (order, ranges)
    }

    pub fn len(&self) -> usize {
        self.runs.len()
    }

    pub fn is_empty(&self) -> bool {
        self.runs.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn starts_lie_in_their_boxes_and_are_deterministic() {
        let r = RobotParams::default();
        let p = RunPlan::build(5, 30, &[0, 1, 2], 2, StartMode::Random, &r);
        assert_eq!(p.len(), 180);
        assert_eq!(
            p,
            RunPlan::build(5, 30, &[0, 1, 2], 2, StartMode::Random, &r)
        );
        assert_ne!(
            p,
            RunPlan::build(6, 30, &[0, 1, 2], 2, StartMode::Random, &r)
        );
        for s in &p.runs {
            assert!((56.0..=80.0).contains(&s.x0) && (0.0..=80.0).contains(&s.y0));
            assert!((-std::f32::consts::PI..=std::f32::consts::PI).contains(&s.psi0));
        }
        assert_eq!((p.runs[0].genome, p.runs[0].scenario), (0, 0));
        assert_eq!((p.runs[7].genome, p.runs[7].scenario), (1, 0));
        let c = RunPlan::common(5, 10..14, &[0, 1, 2], 6, StartMode::Random, &r);
        for (i, s) in c.runs.iter().enumerate() {
            let t = &c.runs[i % 6];
            assert_eq!(s.genome, 10 + i as u32 / 6);
            assert_eq!(
                (s.x0, s.y0, s.psi0, s.scenario, s.stream),
                (t.x0, t.y0, t.psi0, t.scenario, i as u32 % 6)
            );
        }
        assert!(p.runs.iter().enumerate().all(|(i, s)| s.stream == i as u32));
        let w =
            RunPlan::round_robin(5, 0..3, &[0], 4, StartMode::Random, &r).with_streams_from(8190);
        let streams: Vec<u32> = w.runs.iter().map(|s| s.stream).collect();
        assert_eq!(streams, [8190, 8191, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9]);
        // eval's plan: genome 0 is build's first `runs`; CRN copies it
        let mut one = RunPlan::build(5, 1, &[0, 1, 2], 2, StartMode::Random, &r);
        one.runs.truncate(5);
        let e = RunPlan::eval(5, 3, 3, 5, StartMode::Random, &r, true);
        assert_eq!(e.len(), 15);
        for (i, s) in e.runs.iter().enumerate() {
            assert_eq!(
                *s,
                RunSpec {
                    genome: i as u32 / 5,
                    ..one.runs[i % 5]
                }
            );
        }
        let f = RunPlan::eval(5, 3, 3, 5, StartMode::Random, &r, false);
        assert_eq!(f.len(), 15);
        assert_eq!(f.runs[..5], one.runs[..]);
        assert!(f.runs[5..10].iter().all(|s| s.genome == 1));
        assert_ne!(f.runs[5].x0, f.runs[0].x0);
        let q = RunPlan::build(5, 4, &[3], 250, StartMode::Plume, &r);
        for s in &q.runs {
            assert!((40.0..=60.0).contains(&s.x0) && (25.0..=55.0).contains(&s.y0));
            assert_eq!(s.scenario, 3);
        }
    }
}
