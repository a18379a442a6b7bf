//! Sensor replacement for a time interval only (paper 3.3: "replacing the
//! sensory inputs only in a given time interval showed that any
//! replacement longer than 2.5 s leads to high o4 activation values";
//! 4.2.3: "already a sensory replacement lasting 1 s has an effect"), on a
//! shadow network: the robot drives on the normal network and a copy sees
//! the replaced inputs from `t0` to `t0 + D` only, so the behaviour is the
//! run's own and only the copy's o4 can change.
//!
//! **Onsets.** Along the normal run, the steps inside 6 m of the source
//! where o4 is in the run's *source state* (the sign of o4 that is more
//! frequent inside 6 m than outside: the paper's robots show o4 < 0 at the
//! source, ours may use either sign, the mutual information does not care);
//! for the wind test also t0 >= 500 s (the replacement takes s3 and s4 from
//! 500 s earlier). Up to `onsets_per_run` onsets, at least `spacing_s`
//! apart, spread evenly over those steps.
//!
//! **Effect.** A replacement of duration D at t0 *flips* o4 when, at some
//! step in [t0, t0 + D + `after_s`), the copy's o4 has left the source
//! state while the normal network's is in it. Per test and D: the fraction
//! of onsets that flip and the mean peak change of o4 away from the source
//! state (copy minus normal, signed). The *shortest effective duration* is
//! the smallest D from which on every tested duration flips at least half
//! of the onsets.

use std::path::Path;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::replace::PaperTest;
use super::write_json;
use crate::ctrnn::Genome;
use crate::error::{Error, Result};
use crate::eval::{EvalSetup, RunSpec};
use crate::figures::{self, Series, PALETTE};
use crate::strategies::ctrnn::{replay_shadows, Recorded};
use crate::strategies::{run_one, CtrnnController, Env, Replace, Step};
use crate::table::{Num, Table};

/// The durations tried by default (s).
pub const DURATIONS_S: [f32; 10] = [0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 10.0, 20.0];
/// The wind test's lag (paper 4.2.3: values 500 s earlier).
pub const WIND_LAG_S: f32 = 500.0;

#[derive(Clone, Debug)]
pub struct IntervalOpts {
    pub tests: Vec<PaperTest>,
    pub durations_s: Vec<f32>,
    pub onsets_per_run: usize,
    pub spacing_s: f32,
    /// o4 is watched until this long after the interval ends (s).
    pub after_s: f32,
}

impl Default for IntervalOpts {
    fn default() -> Self {
        IntervalOpts {
            tests: PaperTest::ALL.to_vec(),
            durations_s: DURATIONS_S.to_vec(),
            onsets_per_run: 5,
            spacing_s: 10.0,
            after_s: 5.0,
        }
    }
}

impl IntervalOpts {
    /// An error unless every duration is a positive number of seconds.
    pub fn check(&self) -> Result<()> {
        if self
            .durations_s
            .iter()
            .any(|d| !(d.is_finite() && *d > 0.0))
        {
            return Err(Error::Input(
                "--durations: every duration must be a positive number of seconds".into(),
            ));
        }
        Ok(())
    }
}

/// One test and duration over a sample of runs.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Cell {
    pub test: String,
    pub duration_s: f32,
    /// Onsets tried (over all runs of the sample).
    pub onsets: usize,
    pub flipped_fraction: Option<f64>,
    /// Mean over onsets of the largest change of o4 away from the source state.
    pub mean_peak_change: Option<f64>,
}

/// One sample (the typical run, or the pool of successes).
#[derive(Clone, Debug, Serialize)]
pub struct Sample {
    pub runs: usize,
    /// Runs that had at least one onset.
    pub runs_with_onsets: usize,
    pub cells: Vec<Cell>,
    /// Per test: the shortest effective duration (s), `None` if even the
    /// longest one flips fewer than half of the onsets.
    pub shortest_effective_s: Vec<(String, Option<f32>)>,
}

#[derive(Clone, Debug, Serialize)]
pub struct IntervalReport {
    pub tests: Vec<String>,
    pub durations_s: Vec<f32>,
    pub onsets_per_run: usize,
    pub spacing_s: f32,
    pub after_s: f32,
    pub typical: Sample,
    pub pool: Sample,
}

/// The replacement of `test` on [from, to).
fn window(test: PaperTest, from: f32, to: f32) -> Replace {
    let inner = match test {
        PaperTest::WindDelayed => Replace::Delayed {
            inputs: vec![2, 3],
            after_s: 0.0,
            lag_s: WIND_LAG_S,
        },
        t => t.replace(),
    };
    Replace::Window {
        inner: Box::new(inner),
        from_s: from,
        to_s: to,
    }
}

/// Whether o4 >= 0 is the run's source state: o4 >= 0 is more frequent
/// inside the near-source radius than outside.
pub fn source_state_is_nonnegative(steps: &[Step], radius: f32) -> bool {
    let frac = |inside: bool| {
        let v: Vec<bool> = steps
            .iter()
            .filter(|s| (s.d <= radius) == inside)
            .map(|s| s.o4)
            .collect();
        v.iter().filter(|&&b| b).count() as f64 / v.len().max(1) as f64
    };
    frac(true) > frac(false)
}

/// The onset steps of `test` along a normal run (see the module docs).
fn onsets(steps: &[Step], test: PaperTest, radius: f32, pos: bool, o: &IntervalOpts) -> Vec<usize> {
    let min_t = if test == PaperTest::WindDelayed {
        WIND_LAG_S
    } else {
        0.0
    };
    let mut eligible = Vec::new();
    for (k, s) in steps.iter().enumerate() {
        if s.d <= radius && s.o4 == pos && s.t >= min_t {
            let far = eligible
                .last()
                .is_none_or(|&j: &usize| s.t - steps[j].t >= o.spacing_s);
            if far {
                eligible.push(k);
            }
        }
    }
    let (m, n) = (eligible.len(), o.onsets_per_run);
    if m <= n {
        return eligible;
    }
    if n == 1 {
        return vec![eligible[m / 2]];
    }
    (0..n)
        .map(|i| eligible[(i * (m - 1) + (n - 1) / 2) / (n - 1)])
        .collect()
}

/// (test index, duration index, (flipped, peak change)) of one onset.
type Effect = (usize, usize, (bool, f64));

/// One onset's result from the copy's scored o4 (`copy`, steps from 0) on
/// the normal run `steps`: flipped, peak change away from the source state.
fn effect(steps: &[Step], copy: &[f32], t0: f32, d: f32, pos: bool, after: f32) -> (bool, f64) {
    let mut flipped = false;
    let mut peak = f64::NEG_INFINITY;
    for (s, &c) in steps.iter().zip(copy) {
        if !(s.t >= t0 && s.t < t0 + d + after) {
            continue;
        }
        let normal = s.o.expect("a CTRNN")[3] as f64;
        let copy = c as f64;
        let away = if pos { normal - copy } else { copy - normal };
        peak = peak.max(away);
        if (normal >= 0.0) == pos && (copy >= 0.0) != pos {
            flipped = true;
        }
    }
    (flipped, if peak.is_finite() { peak } else { 0.0 })
}

/// The interval tests on `specs` (a sample of runs). Each replacement is a
/// shadow copy of the network, so the robot's run is the normal one: the
/// copies of a run are replayed on its record (`replay_shadows`, the same
/// bits as running each onset and duration again with a shadow controller).
pub fn sample(setup: &EvalSetup, genome: &Genome, specs: &[RunSpec], o: &IntervalOpts) -> Sample {
    let (rs, cf) = (setup.robot_static(), setup.robot.cf_init);
    let radius = setup.robot.near_radius;
    let dt = setup.robot.dt;
    let normal: Vec<Vec<Step>> = specs
        .par_iter()
        .map(|spec| {
            let mut c = CtrnnController::new(genome, rs, cf);
            run_one(setup, spec, &mut c, &Env::standard(), true).1
        })
        .collect();
    // per run: (test index, onset time, source state)
    let mut tasks: Vec<Vec<(usize, f32, bool)>> = vec![Vec::new(); normal.len()];
    let mut with_onsets = 0;
    for (r, steps) in normal.iter().enumerate() {
        let pos = source_state_is_nonnegative(steps, radius);
        for (ti, &test) in o.tests.iter().enumerate() {
            for k in onsets(steps, test, radius, pos, o) {
                tasks[r].push((ti, steps[k].t, pos));
            }
        }
        with_onsets += !tasks[r].is_empty() as usize;
    }
    // (run, test index, duration index, result) of every onset and duration
    let res: Vec<Vec<Effect>> = normal
        .par_iter()
        .zip(&tasks)
        .map(|(steps, ts)| {
            let mut jobs = Vec::new();
            let mut keys = Vec::new();
            for &(ti, t0, pos) in ts {
                for (di, &d) in o.durations_s.iter().enumerate() {
                    // (steps up to the end of the watch)
                    let end = ((t0 + d + o.after_s) / dt).ceil() as usize + 1;
                    jobs.push((window(o.tests[ti], t0, t0 + d), end));
                    keys.push((ti, di, t0, d, pos));
                }
            }
            let rec: Vec<Recorded> = steps.iter().map(Recorded::from).collect();
            let copies = replay_shadows(genome, rs, cf, &rec, &jobs);
            keys.iter()
                .zip(&copies)
                .map(|(&(ti, di, t0, d, pos), copy)| {
                    (ti, di, effect(steps, copy, t0, d, pos, o.after_s))
                })
                .collect()
        })
        .collect();
    let res: Vec<Effect> = res.into_iter().flatten().collect();
    let mut cells = Vec::new();
    let mut shortest = Vec::new();
    for (ti, test) in o.tests.iter().enumerate() {
        let mut fr = Vec::new();
        for (di, &d) in o.durations_s.iter().enumerate() {
            let mine: Vec<&(bool, f64)> = res
                .iter()
                .filter(|j| j.0 == ti && j.1 == di)
                .map(|j| &j.2)
                .collect();
            let n = mine.len();
            let f = (n > 0).then(|| mine.iter().filter(|r| r.0).count() as f64 / n as f64);
            let p = (n > 0).then(|| mine.iter().map(|r| r.1).sum::<f64>() / n as f64);
            fr.push((d, f));
            cells.push(Cell {
                test: test.name().into(),
                duration_s: d,
                onsets: n,
                flipped_fraction: f,
                mean_peak_change: p,
            });
        }
        shortest.push((test.name().to_string(), shortest_effective(&fr)));
    }
    Sample {
        runs: specs.len(),
        runs_with_onsets: with_onsets,
        cells,
        shortest_effective_s: shortest,
    }
}

/// The smallest duration from which on every duration flips at least half
/// of its onsets (`fr` sorted by duration).
pub fn shortest_effective(fr: &[(f32, Option<f64>)]) -> Option<f32> {
    let mut best = None;
    for &(d, f) in fr.iter().rev() {
        match f {
            Some(f) if f >= 0.5 => best = Some(d),
            _ => break,
        }
    }
    best
}

/// Both samples.
pub fn interval(
    setup: &EvalSetup,
    genome: &Genome,
    typical: &[RunSpec],
    pool: &[RunSpec],
    o: &IntervalOpts,
) -> IntervalReport {
    let mut o = o.clone();
    o.durations_s.sort_by(|a, b| a.total_cmp(b));
    IntervalReport {
        tests: o.tests.iter().map(|t| t.name().to_string()).collect(),
        durations_s: o.durations_s.clone(),
        onsets_per_run: o.onsets_per_run,
        spacing_s: o.spacing_s,
        after_s: o.after_s,
        typical: sample(setup, genome, typical, &o),
        pool: sample(setup, genome, pool, &o),
    }
}

/// Both samples on `genome`, written into `dir` ([`write`]; titled after
/// `label`).
pub fn run(
    setup: &EvalSetup,
    genome: &Genome,
    typical: &[RunSpec],
    pool: &[RunSpec],
    o: &IntervalOpts,
    dir: &Path,
    label: &str,
) -> Result<IntervalReport> {
    o.check()?;
    let r = interval(setup, genome, typical, pool, o);
    let title = format!("{label}: inputs replaced for D s on a shadow network");
    write(dir, &r, &title)?;
    Ok(r)
}

impl IntervalReport {
    /// The numbers `gpuevo analyze interval-replace` prints.
    pub fn summary(&self) -> serde_json::Value {
        serde_json::json!({
            "typical": self.typical.shortest_effective_s, "pool": self.pool.shortest_effective_s,
            "pool_runs_with_onsets": self.pool.runs_with_onsets,
        })
    }
}

/// `interval_replace.csv`, `.json` and `.png` (fraction of onsets whose o4
/// flips against the duration of the replacement) in `dir`.
pub fn write(dir: &Path, r: &IntervalReport, title: &str) -> Result<()> {
    let mut t = Table::uniform(
        [
            "sample",
            "test",
            "duration_s",
            "onsets",
            "flipped_fraction",
            "mean_peak_change",
        ],
        Num::Plain,
    );
    for (name, s) in [("typical", &r.typical), ("pool", &r.pool)] {
        for c in &s.cells {
            t.push(vec![
                name.into(),
                c.test.to_string().into(),
                c.duration_s.into(),
                c.onsets.into(),
                c.flipped_fraction.into(),
                c.mean_peak_change.into(),
            ]);
        }
    }
    crate::io::write_atomic(&dir.join("interval_replace.csv"), t.csv().as_bytes())?;
    write_json(&dir.join("interval_replace.json"), r)?;
    let mut series = Vec::new();
    for (si, (name, s)) in [("typical run", &r.typical), ("pool", &r.pool)]
        .into_iter()
        .enumerate()
    {
        for (ti, t) in r.tests.iter().enumerate() {
            let pts: Vec<(f64, f64)> = s
                .cells
                .iter()
                .filter(|c| &c.test == t)
                .filter_map(|c| c.flipped_fraction.map(|f| (c.duration_s as f64, f)))
                .collect();
            if pts.is_empty() {
                continue;
            }
            let runs = if si == 0 {
                String::new()
            } else {
                format!(", {} runs", s.runs_with_onsets)
            };
            series.push(Series {
                label: format!("{name}{runs}: {t}"),
                color: PALETTE[(ti + 3 * si) % PALETTE.len()],
                points: pts,
            });
        }
    }
    figures::line_plot(
        title,
        "duration of the replacement on the shadow network D (s)",
        "fraction of onsets where o4 leaves the source state",
        &series,
        &dir.join("interval_replace.png"),
    )
}
