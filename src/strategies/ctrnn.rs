//! The evolved CTRNN as a [`Controller`]: the same arithmetic as the batch
//! backends (`robot::step`: inputs, CTRNN, motor mapping), one robot at a
//! time, and the sensor-replacement tests of paper 4.2.3 ([`Replace`]): one
//! or more inputs replaced either on a shadow copy of the network whose o4
//! alone is scored while the normal network drives the robot (the paper's
//! test: the behaviour stays identical), or on the driving network itself.

use std::sync::Arc;

use serde::Serialize;

use super::controller::{Act, Controller, Internals, Obs, PlainCtrnn};
use crate::ctrnn::{Genome, N_GENES, N_HID, N_IN, N_OUT};
use crate::robot::step::{self, StepConsts};
use crate::robot::RobotStatic;

/// One network's weights and state.
#[derive(Clone)]
struct Network {
    w: Box<[f32; N_GENES]>,
    h: [f32; N_HID],
    a: [f32; N_HID],
}

impl Network {
    fn new(genome: &Genome) -> Network {
        let mut w = Box::new([0f32; N_GENES]);
        w.copy_from_slice(genome.genes());
        let h = [0f32; N_HID];
        let a = step::activations(&w, &h);
        Network { w, h, a }
    }

    fn think(&mut self, k: &StepConsts<f32>, s: &[f32; N_IN]) -> [f32; N_OUT] {
        step::think(k, &self.w, &mut self.h, &mut self.a, s)
    }
}

/// What replaces CTRNN inputs (indices: 0 = s1).
#[derive(Clone, Debug, PartialEq)]
pub enum Replace {
    /// `input` is `value` at every step.
    Const { input: usize, value: f32 },
    /// `input` is `value` wherever it is below `below` (paper 3.2.3: s1 set
    /// to -1.0 if it is lower than 1.5).
    Below {
        input: usize,
        below: f32,
        value: f32,
    },
    /// Step k sees `values[k]` (the last value after the end): another
    /// run's input at the same step.
    Series { input: usize, values: Arc<Vec<f32>> },
    /// From `after_s` on, `inputs` take their own values `lag_s` earlier
    /// (paper 4.2.3: s3 and s4 after t = 700 s replaced by their values
    /// 500 s before).
    Delayed {
        inputs: Vec<usize>,
        after_s: f32,
        lag_s: f32,
    },
    /// s1 and s2 as they would be with c_f held at 0 (paper 4.2.2: "setting
    /// the sensory input c_f to zero"): c_f is the filter's floor
    /// (`robot::CF_FLOOR`, the guard of s1's division), so s2 = -1 and
    /// s1 = (c - c_f) / c_f is -1 without odor and very large with it.
    CfZero,
    /// `inner` only while `from_s <= t < to_s` (paper 3.3: "replacing the
    /// sensory inputs only in a given time interval").
    Window {
        inner: Box<Replace>,
        from_s: f32,
        to_s: f32,
    },
}

impl Replace {
    /// Whether the replacement reads the normal inputs of earlier steps.
    fn needs_history(&self) -> bool {
        match self {
            Replace::Delayed { .. } => true,
            Replace::Window { inner, .. } => inner.needs_history(),
            _ => false,
        }
    }
}

/// Which network sees the replaced inputs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum ReplaceOn {
    /// The paper's test: the robot runs on the normal network, a copy runs
    /// on the replaced inputs and only the copy's o4 is scored, so every
    /// trajectory (and P) stays as it was and only I/H can change.
    Shadow,
    /// The network that sees the replaced inputs also drives the robot (its
    /// trajectory, and so P, change too).
    Driving,
}

/// The evolved CTRNN (same arithmetic as the batch backends).
pub struct CtrnnController {
    k: StepConsts<f32>,
    cf: f32,
    net: Network,
    replace: Option<(Replace, ReplaceOn)>,
    shadow: Option<Network>,
    /// Steps taken so far.
    steps: usize,
    /// The normal inputs of every step so far (kept for `Replace::Delayed`).
    history: Vec<[f32; N_IN]>,
    last: Option<Internals>,
}

impl CtrnnController {
    pub fn new(genome: &Genome, rs: RobotStatic, cf_init: f32) -> Self {
        CtrnnController {
            k: StepConsts::new(&rs),
            cf: cf_init,
            net: Network::new(genome),
            replace: None,
            shadow: None,
            steps: 0,
            history: Vec::new(),
            last: None,
        }
    }

    /// The same controller with inputs replaced on network `on`.
    pub fn replacing(mut self, r: Replace, on: ReplaceOn) -> Self {
        if on == ReplaceOn::Shadow {
            self.shadow = Some(self.net.clone());
        }
        self.replace = Some((r, on));
        self
    }

    /// `s` with the replacement applied at step `k`, time `t`, step length
    /// `dt`, reading `c`.
    fn replaced(
        &self,
        r: &Replace,
        s: [f32; N_IN],
        c: f32,
        k: usize,
        t: f32,
        dt: f32,
    ) -> [f32; N_IN] {
        let mut out = s;
        match r {
            Replace::CfZero => {
                let f = self.k.cf_floor;
                out[0] = (c - f) / f;
                out[1] = 2.0 * f / self.k.c_max - 1.0;
            }
            Replace::Window {
                inner,
                from_s,
                to_s,
            } => {
                if t >= *from_s && t < *to_s {
                    out = self.replaced(inner, s, c, k, t, dt);
                }
            }
            Replace::Const { input, value } => out[*input] = *value,
            Replace::Below {
                input,
                below,
                value,
            } => {
                if out[*input] < *below {
                    out[*input] = *value
                }
            }
            Replace::Series { input, values } => out[*input] = values[k.min(values.len() - 1)],
            Replace::Delayed {
                inputs,
                after_s,
                lag_s,
            } => {
                let lag = (lag_s / dt).round() as usize;
                if t >= *after_s && k >= lag {
                    for &i in inputs {
                        out[i] = self.history[k - lag][i];
                    }
                }
            }
        }
        out
    }
}

/// What [`replay_shadows`] needs of one recorded step of a plain CTRNN's
/// run (`From<&runner::Step>`): the network's inputs, the reading, the time
/// and the outputs.
#[derive(Clone, Copy, Debug)]
pub struct Recorded {
    pub s: [f32; N_IN],
    pub c: f32,
    pub t: f32,
    pub o: [f32; N_OUT],
}

/// Shadow copies of the plain network replayed on a recorded run of it
/// (`steps`: the record of a `CtrnnController` without replacement, as
/// `run_one` writes it; `rs`, `cf_init` of that run): copy j sees the
/// inputs replaced by `jobs[j].0`, like the shadow of
/// `replacing(jobs[j].0, ReplaceOn::Shadow)`, and its scored o4 at steps
/// `0..jobs[j].1` (clipped to the record) is returned. Bit for bit what
/// that controller scores in the same run (tested), at a fraction of the
/// cost: the robot drives on the plain network, so its path, readings and
/// inputs are the record's and the world is not run again; a copy is the
/// plain network itself until the first step whose replaced inputs differ
/// (in any bit) from the plain ones, where it is forked off.
pub fn replay_shadows(
    genome: &Genome,
    rs: RobotStatic,
    cf_init: f32,
    steps: &[Recorded],
    jobs: &[(Replace, usize)],
) -> Vec<Vec<f32>> {
    let mut c = CtrnnController::new(genome, rs, cf_init);
    let dt = rs.dt;
    // the plain inputs of every step (what `Replace::Delayed` reads)
    c.history = steps.iter().map(|s| s.s).collect();
    let k = c.k;
    let end = jobs.iter().map(|j| j.1.min(steps.len())).max().unwrap_or(0);
    let mut out: Vec<Vec<f32>> = jobs
        .iter()
        .map(|j| Vec::with_capacity(j.1.min(steps.len())))
        .collect();
    let mut forks: Vec<Option<Network>> = vec![None; jobs.len()];
    let bits = |v: &[f32; N_IN]| v.map(f32::to_bits);
    for (i, st) in steps.iter().enumerate().take(end) {
        let s = c.history[i];
        for (j, (r, to)) in jobs.iter().enumerate() {
            if i >= *to {
                continue;
            }
            let s2 = c.replaced(r, s, st.c, i, st.t, dt);
            if forks[j].is_none() && bits(&s2) != bits(&s) {
                forks[j] = Some(c.net.clone());
            }
            let o4 = match forks[j].as_mut() {
                Some(n) => n.think(&k, &s2)[3],
                None => st.o[3],
            };
            out[j].push(o4);
        }
        let o = c.net.think(&k, &s);
        debug_assert_eq!(
            o.map(f32::to_bits),
            st.o.map(f32::to_bits),
            "the record of another network"
        );
    }
    out
}

impl Controller for CtrnnController {
    fn step(&mut self, o: &Obs, dt: f32) -> Act {
        let k = self.k;
        let s = step::inputs(&k, o.c, &mut self.cf, o.up, o.hx, o.hy);
        let step_k = self.steps;
        self.steps += 1;
        if self
            .replace
            .as_ref()
            .is_some_and(|(r, _)| r.needs_history())
        {
            self.history.push(s);
        }
        let (seen, out, o4) = match &self.replace {
            None => {
                let out = self.net.think(&k, &s);
                (s, out, out[3])
            }
            Some((r, ReplaceOn::Driving)) => {
                let s2 = self.replaced(r, s, o.c, step_k, o.t, dt);
                let out = self.net.think(&k, &s2);
                (s2, out, out[3])
            }
            Some((r, ReplaceOn::Shadow)) => {
                let s2 = self.replaced(r, s, o.c, step_k, o.t, dt);
                let out = self.net.think(&k, &s);
                let shadow = self.shadow.as_mut().expect("a shadow network");
                (s, out, shadow.think(&k, &s2)[3])
            }
        };
        self.last = Some(Internals {
            s: seen,
            h: self.net.a,
            o: out,
            o4_scored: o4,
        });
        let (v, psi_dot) = step::motors(&k, &out);
        Act {
            v,
            psi_dot,
            o4: o4 >= 0.0,
        }
    }

    fn internals(&self) -> Option<Internals> {
        self.last
    }

    fn plain_ctrnn(&self) -> Option<PlainCtrnn<'_>> {
        let fresh = self.steps == 0 && self.net.h == [0f32; N_HID];
        (fresh && self.replace.is_none()).then(|| PlainCtrnn {
            genes: &self.net.w[..],
            cf_init: self.cf,
            k: self.k,
        })
    }
}
