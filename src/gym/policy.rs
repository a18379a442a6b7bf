//! Reference policies for the gym world, batched (one per env) and
//! stateful: [`CtrnnPolicy`] maps observations s1..s4 to the outputs
//! o1..o4 with the robot step's own arithmetic (`robot::step::think`), so
//! a genome driven through the world computes what `gpuevo eval`
//! computes; [`ControllerPolicy`] runs the moth or an FSM
//! (`strategies`) on the world's senses (`world::SENSES`) and answers
//! with `Motion` actions.

use crate::ctrnn::{Genome, N_GENES, N_HID, N_IN, N_OUT};
use crate::error::{Error, Result};
use crate::robot::step::{self, StepConsts};
use crate::strategies::fsm::{FsmHigh, FsmLow};
use crate::strategies::moth::Moth;
use crate::strategies::{Controller, Obs, Strategy};

use super::world::{ACT_DIM, SENSES};

/// A CTRNN per env: one genome for all envs or one each.
pub struct CtrnnPolicy {
    w: Vec<[f32; N_GENES]>,
    dt_tau: Vec<[f32; N_HID]>,
    h: Vec<[f32; N_HID]>,
    a: Vec<[f32; N_HID]>,
    n: usize,
}

impl CtrnnPolicy {
    /// `genomes`: one (shared) or `num_envs`; `dt`: the robot's step (s).
    pub fn new(genomes: &[Genome], num_envs: usize, dt: f32) -> Result<CtrnnPolicy> {
        if num_envs == 0 {
            return Err(Error::Input("num_envs must be at least 1".into()));
        }
        if genomes.len() != 1 && genomes.len() != num_envs {
            return Err(Error::Input(format!(
                "give one genome or one per env ({num_envs}), not {}",
                genomes.len()
            )));
        }
        // (dt / tau is all that `think` takes from the step's constants)
        let k = StepConsts::<f32> {
            dt,
            ..StepConsts::new(&bytemuck::Zeroable::zeroed())
        };
        let w: Vec<[f32; N_GENES]> = genomes
            .iter()
            .map(|g| g.genes().try_into().expect("a genome has N_GENES genes"))
            .collect();
        let dt_tau = w.iter().map(|w| step::dt_tau(&k, w)).collect();
        let mut p = CtrnnPolicy {
            w,
            dt_tau,
            h: vec![[0.0; N_HID]; num_envs],
            a: vec![[0.0; N_HID]; num_envs],
            n: num_envs,
        };
        p.reset(None)?;
        Ok(p)
    }

    pub fn num_envs(&self) -> usize {
        self.n
    }

    fn genome_of(&self, i: usize) -> usize {
        if self.w.len() == 1 {
            0
        } else {
            i
        }
    }

    /// The network state of the envs of `mask` (all when `None`) back to
    /// a run's start (h = 0).
    pub fn reset(&mut self, mask: Option<&[bool]>) -> Result<()> {
        check_mask(mask, self.n)?;
        for i in 0..self.n {
            if mask.is_none_or(|m| m[i]) {
                self.h[i] = [0.0; N_HID];
                self.a[i] = step::activations(&self.w[self.genome_of(i)], &self.h[i]);
            }
        }
        Ok(())
    }

    /// Outputs o1..o4 of every env (`out`: `num_envs * 4`) from
    /// observations whose rows have `dim` >= 4 columns, s1..s4 first.
    pub fn act(&mut self, obs: &[f32], dim: usize, out: &mut [f32]) -> Result<()> {
        let n = self.n;
        if dim < N_IN || obs.len() != n * dim || out.len() != n * N_OUT {
            return Err(Error::Input(format!(
                "observations must have shape ({n}, >= {N_IN}), got {} values of {dim} columns",
                obs.len()
            )));
        }
        for i in 0..n {
            let s: [f32; N_IN] = obs[i * dim..i * dim + N_IN].try_into().expect("N_IN");
            let g = self.genome_of(i);
            let o = step::think_with(
                &self.dt_tau[g],
                &self.w[g],
                &mut self.h[i],
                &mut self.a[i],
                &s,
            );
            out[i * N_OUT..(i + 1) * N_OUT].copy_from_slice(&o);
        }
        Ok(())
    }
}

fn check_mask(mask: Option<&[bool]>, n: usize) -> Result<()> {
    match mask {
        Some(m) if m.len() != n => Err(Error::Input(format!(
            "mask must have {n} entries (one per env), got {}",
            m.len()
        ))),
        _ => Ok(()),
    }
}

/// The moth or an FSM per env, on the world's senses, answering with
/// `Motion` actions (v, psi_dot, o4 as +-1, turn-first as 0 or 1).
pub struct ControllerPolicy {
    strategy: Strategy,
    ctrls: Vec<Box<dyn Controller>>,
    dt: f32,
}

fn make(s: &Strategy) -> Result<Box<dyn Controller>> {
    Ok(match s {
        Strategy::Moth(p) => Box::new(Moth::new(*p)),
        Strategy::FsmLow(p) => Box::new(FsmLow::new(*p)),
        Strategy::FsmHigh(p) => Box::new(FsmHigh::new(*p)),
        Strategy::Ctrnn(_) => {
            return Err(Error::Input(
                "a CTRNN runs as a CtrnnPolicy, not a controller policy".into(),
            ))
        }
    })
}

impl ControllerPolicy {
    pub fn new(strategy: Strategy, num_envs: usize, dt: f32) -> Result<ControllerPolicy> {
        if num_envs == 0 {
            return Err(Error::Input("num_envs must be at least 1".into()));
        }
        let ctrls = (0..num_envs)
            .map(|_| make(&strategy))
            .collect::<Result<_>>()?;
        Ok(ControllerPolicy {
            strategy,
            ctrls,
            dt,
        })
    }

    pub fn num_envs(&self) -> usize {
        self.ctrls.len()
    }

    pub fn strategy(&self) -> &Strategy {
        &self.strategy
    }

    /// Fresh controllers for the envs of `mask` (all when `None`).
    pub fn reset(&mut self, mask: Option<&[bool]>) -> Result<()> {
        check_mask(mask, self.ctrls.len())?;
        for i in 0..self.ctrls.len() {
            if mask.is_none_or(|m| m[i]) {
                self.ctrls[i] = make(&self.strategy)?;
            }
        }
        Ok(())
    }

    /// Motion actions (`out`: `num_envs * 4`) from the senses (`num_envs * SENSES`).
    pub fn act(&mut self, senses: &[f32], out: &mut [f32]) -> Result<()> {
        let n = self.ctrls.len();
        if senses.len() != n * SENSES || out.len() != n * ACT_DIM {
            return Err(Error::Input(format!(
                "senses must have shape ({n}, {SENSES}), got {} values (make the env with senses=True)",
                senses.len()
            )));
        }
        for (i, c) in self.ctrls.iter_mut().enumerate() {
            let s = &senses[i * SENSES..(i + 1) * SENSES];
            let o = Obs {
                t: s[0],
                c: s[1],
                c_left: s[2],
                c_right: s[3],
                up: [s[4], s[5]],
                hx: s[6],
                hy: s[7],
            };
            let a = c.step(&o, self.dt);
            out[i * ACT_DIM..(i + 1) * ACT_DIM].copy_from_slice(&[
                a.v,
                a.psi_dot,
                if a.o4 { 1.0 } else { -1.0 },
                if c.turns_first() { 1.0 } else { 0.0 },
            ]);
        }
        Ok(())
    }
}
