//! CPU twin of the `robots_step` kernel (`shaders/robots_step.wgsl` with
//! `shaders/common/robot_types.wgsl`): [`Lanes::robots_step`], of the same
//! name as the kernel's entry point, steps `L` robots one after the other
//! with the phases of `super::step` (L = 1 for the scalar backend,
//! L = `eval::cpu::LANES` (16) in the per-part bench). The kernel's GPU
//! driver is `super::gpu`; the structs both sides share are `super::types`.

use super::step::{self, StepConsts};
use super::types::{FrameView, RobotChunk, RobotState, RobotStatic};
use super::world::{accumulate, sense_reading, sense_upwind, Pose};
use crate::ctrnn::{N_GENES, N_HID};

#[derive(Clone)]
pub struct Lanes<const L: usize> {
    pub x: [f32; L],
    pub y: [f32; L],
    pub hx: [f32; L],
    pub hy: [f32; L],
    pub cf: [f32; L],
    pub c_sum: [u32; L],
    pub passed: [u32; L],
    pub n: [[u32; L]; 4],
    pub h: [[f32; N_HID]; L],
    /// tanh(h + theta) of the current state (derived; recomputed on load).
    pub a: [[f32; N_HID]; L],
    pub entity: [u32; L],
    pub key: [u32; L],
    pub w: Box<[[f32; N_GENES]; L]>,
}

impl<const L: usize> Lanes<L> {
    /// Loads robots `states` (at most L; missing lanes repeat the first) with
    /// their genomes.
    pub fn load(states: &[RobotState], genomes: &[&[f32]]) -> Self {
        assert!(!states.is_empty() && states.len() <= L);
        let last = states.len() - 1;
        let st = |l: usize| &states[l.min(last)];
        let mut w = Box::new([[0f32; N_GENES]; L]);
        for (l, wl) in w.iter_mut().enumerate() {
            wl.copy_from_slice(&genomes[l.min(last)][..N_GENES]);
        }
        let h: [[f32; N_HID]; L] = std::array::from_fn(|l| st(l).h);
        let a = std::array::from_fn(|l| step::activations(&w[l], &h[l]));
        Lanes {
            x: std::array::from_fn(|l| st(l).x),
            y: std::array::from_fn(|l| st(l).y),
            hx: std::array::from_fn(|l| st(l).hx),
            hy: std::array::from_fn(|l| st(l).hy),
            cf: std::array::from_fn(|l| st(l).cf),
            c_sum: std::array::from_fn(|l| st(l).c_sum),
            passed: std::array::from_fn(|l| st(l).passed),
            n: std::array::from_fn(|q| std::array::from_fn(|l| st(l).n[q])),
            h,
            a,
            entity: std::array::from_fn(|l| st(l).entity),
            key: std::array::from_fn(|l| st(l).key),
            w,
        }
    }

    /// Writes lanes back into `states` (only the first `states.len()` lanes).
    pub fn store(&self, states: &mut [RobotState]) {
        for (l, s) in states.iter_mut().enumerate() {
            s.x = self.x[l];
            s.y = self.y[l];
            s.hx = self.hx[l];
            s.hy = self.hy[l];
            s.cf = self.cf[l];
            s.c_sum = self.c_sum[l];
            s.passed = self.passed[l];
            for q in 0..4 {
                s.n[q] = self.n[q][l];
            }
            s.h = self.h[l];
        }
    }

    /// The CPU twin of the `robots_step` kernel: one step, at step index `k`
    /// over `frame`, of every lane (the kernel runs this for k in
    /// `ch.k0..ch.k1`; see the module docs of `robot` for the order).
    #[inline(always)]
    pub fn robots_step(&mut self, rs: &RobotStatic, ch: &RobotChunk, frame: FrameView<'_>, k: u32) {
        let c = StepConsts::<f32>::new(rs);
        for l in 0..L {
            // 1. sense
            let (x, y) = (self.x[l], self.y[l]);
            let r = sense_reading(rs, frame.conc, x, y);
            self.c_sum[l] += r;
            let up = sense_upwind(rs, frame.wind, x, y);
            let s = step::inputs(&c, r as f32, &mut self.cf[l], up, self.hx[l], self.hy[l]);
            // 2. CTRNN
            let o = step::think(&c, &self.w[l], &mut self.h[l], &mut self.a[l], &s);
            // 3. accumulate, 4. act, 5. toroid
            let q = accumulate(rs, ch.source(), x, y, o[3] >= 0.0, &mut self.n, l);
            self.passed[l] |= q;
            let (v, psi_dot) = step::motors(&c, &o);
            let mut p = Pose {
                x,
                y,
                hx: self.hx[l],
                hy: self.hy[l],
            };
            step::act(rs, &c, &mut p, v, psi_dot, self.key[l], self.entity[l], k);
            (self.x[l], self.y[l], self.hx[l], self.hy[l]) = (p.x, p.y, p.hx, p.hy);
        }
    }
}
