//! The common step of [`VecWorld`] on SIMD lanes (`eval::simd`): a group
//! of `V::L` envs with `Outputs` actions whose episodes all go on (none
//! ends or begins in this step; no moth senses) steps as one. The step's
//! long arithmetic (the motor mapping, the kinematics with its sin/cos,
//! the inputs s1..s4 with their atan2s) runs in vectors, as the CPU fast
//! path runs it (`robot::step`'s generic functions, the same IEEE
//! operations in every lane); what is per env stays scalar: the frame
//! lookups (each env reads its own scenario's frame), the random toroid,
//! the Q/O4 counts and the f64 reward. So every value is the scalar
//! `VecWorld::step_env`'s, bit for bit (tested in `tests/it/gym.rs`
//! through the Python-free world, and by pytest against `gpuevo eval`).
//!
//! Each env's scalar step is one long dependency chain that the core
//! cannot overlap with the next env's; the vectors step 16 at once.

// Index loops as in `eval::fast`: closures and iterator adaptors are not
// always inlined into the `#[target_feature]` caller.
#![allow(clippy::needless_range_loop)]

use super::{EnvOut, EnvState, RewardMode, VecWorld, ACT_DIM, OBS_PAPER};
use crate::eval::fast::mix;
use crate::eval::simd::{prefetch_t0, Simd, MAX_L};
use crate::robot::step::{self, StepConsts};
use crate::robot::toroid;

/// Envs per group: the lanes of the widest vectors used (`Pair` of 8).
pub(super) const GROUP: usize = 16;

impl VecWorld {
    /// Whether envs `es` can step as one group ([`VecWorld::step_lanes`]):
    /// a full group, `Outputs` actions, no senses, every episode going on
    /// past this step.
    #[inline(always)]
    pub(super) fn lanes_ok(&self, es: &[EnvState]) -> bool {
        let steps = self.setup.robot.steps;
        es.len() == GROUP
            && self.opts.action == super::ActionMode::Outputs
            && !self.opts.senses
            && es.iter().all(|e| e.live && !e.done && e.k + 1 < steps)
    }

    /// One step of the `GROUP` envs `es` (see the module docs), with
    /// AVX2 when the CPU has it.
    pub(super) fn step_lanes(
        &self,
        es: &mut [EnvState],
        acts: &[f32],
        obs: &mut [f32],
        os: &mut [EnvOut],
    ) {
        #[cfg(target_arch = "x86_64")]
        {
            if std::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU supports AVX2 (checked just above).
                unsafe { self.step_lanes_avx2(es, acts, obs, os) };
                return;
            }
        }
        use crate::eval::simd::{Pair, Portable};
        self.step_lanes_v::<Pair<Portable>>(es, acts, obs, os)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn step_lanes_avx2(
        &self,
        es: &mut [EnvState],
        acts: &[f32],
        obs: &mut [f32],
        os: &mut [EnvOut],
    ) {
        use crate::eval::simd::{Avx2, Pair};
        self.step_lanes_v::<Pair<Avx2>>(es, acts, obs, os)
    }

    /// [`VecWorld::step_lanes`] on lanes of type `V` (`V::L == GROUP`).
    #[inline(always)]
    pub(super) fn step_lanes_v<V: Simd>(
        &self,
        es: &mut [EnvState],
        acts: &[f32],
        obs: &mut [f32],
        os: &mut [EnvOut],
    ) {
        assert!(V::L == GROUP && es.len() == GROUP && V::L <= MAX_L);
        let rs = &self.rs;
        let kc = StepConsts::<V>::new(rs);
        let c = &self.setup.cost;
        let steps = self.setup.robot.steps;
        let dim = self.obs_dim();
        let mut lane = [[0f32; MAX_L]; 4 + 4 + 2];
        for l in 0..GROUP {
            let e = &es[l];
            let src = self.scen(e).info.source;
            lane[0][l] = e.p.x;
            lane[1][l] = e.p.y;
            lane[2][l] = e.p.hx;
            lane[3][l] = e.p.hy;
            for a in 0..ACT_DIM {
                lane[4 + a][l] = acts[l * ACT_DIM + a];
            }
            lane[8][l] = src[0];
            lane[9][l] = src[1];
        }
        let (x, y, hx, hy) = (
            V::load(&lane[0]),
            V::load(&lane[1]),
            V::load(&lane[2]),
            V::load(&lane[3]),
        );
        let (lo, hi) = (V::splat(-1.0), V::splat(1.0));
        let o = [
            V::load(&lane[4]).clamp(lo, hi),
            V::load(&lane[5]).clamp(lo, hi),
            V::load(&lane[6]).clamp(lo, hi),
            V::load(&lane[7]).clamp(lo, hi),
        ];
        // Q and O4 at the sensing position (`robot::accumulate`)
        let dx = x - V::load(&lane[8]);
        let dy = y - V::load(&lane[9]);
        let q = (dx * dx + dy * dy).le(V::splat(rs.near_r2));
        let o4 = o[3].ge(V::splat(0.0));
        let (one, zero) = (V::isplat(1), V::isplat(0));
        let (mut qs, mut o4s) = ([0u32; MAX_L], [0u32; MAX_L]);
        V::istore(V::iselect(q, one, zero), &mut qs);
        V::istore(V::iselect(o4, one, zero), &mut o4s);
        // the move (`robot::step::act` without its toroid)
        let (v, psi_dot) = step::motors(&kc, &o);
        let [nx, ny, nhx, nhy] = step::kinematics(&kc, [x, y, hx, hy], v, psi_dot);
        let mut p = [[0f32; MAX_L]; 4];
        nx.store(&mut p[0]);
        ny.store(&mut p[1]);
        nhx.store(&mut p[2]);
        nhy.store(&mut p[3]);
        let dense = self.opts.reward == RewardMode::Dense;
        let mut rew = [0f64; MAX_L];
        let mut cfs = [0f32; MAX_L];
        for l in 0..GROUP {
            let e = &mut es[l];
            // the scalar step's order of everything per env
            e.n[(qs[l] * 2 + o4s[l]) as usize] += 1;
            e.passed |= qs[l];
            let mut r = 0.0;
            if dense {
                r += c.w_c as f64 * e.c as f64 / steps as f64;
                if qs[l] != 0 && !e.b1_paid {
                    e.b1_paid = true;
                    r += c.b1 as f64;
                }
                if e.k == 0 {
                    r -= c.w_d as f64 * e.d;
                }
            }
            (e.p.x, e.p.y, e.p.hx, e.p.hy) = (p[0][l], p[1][l], p[2][l], p[3][l]);
            toroid(rs, &mut e.p, e.spec.key, e.spec.stream, e.k);
            e.k += 1;
            let d = self.dist(e);
            if dense {
                r -= c.w_d as f64 * (d - e.d);
            }
            e.d = d;
            rew[l] = r;
            p[0][l] = e.p.x;
            p[1][l] = e.p.y;
            p[2][l] = e.p.hx;
            p[3][l] = e.p.hy;
            cfs[l] = e.cf;
        }
        // the senses of the next step (`VecWorld::sense`, counted): the
        // cells in vectors, each env's frame read at them
        let (x, y) = (V::load(&p[0]), V::load(&p[1]));
        let (rd, up) = self.senses_at::<V>(es, x, y);
        let mut cf = V::load(&cfs);
        let upv = [V::load(&up[0]), V::load(&up[1])];
        let s = step::inputs(
            &kc,
            V::from_u32(V::iload(&rd)),
            &mut cf,
            upv,
            V::load(&p[2]),
            V::load(&p[3]),
        );
        let mut sv = [[0f32; MAX_L]; 4];
        for (i, si) in s.iter().enumerate() {
            si.store(&mut sv[i]);
        }
        cf.store(&mut cfs);
        for l in 0..GROUP {
            let e = &mut es[l];
            e.c = rd[l];
            e.c_sum += rd[l];
            e.cf = cfs[l];
            let ob = &mut obs[l * dim..(l + 1) * dim];
            for i in 0..OBS_PAPER {
                ob[i] = sv[i][l];
            }
            if self.opts.readings {
                let (hx, hy) = (e.p.hx, e.p.hy);
                let (ux, uy) = (up[0][l], up[1][l]);
                let dot = hx * ux + hy * uy;
                let cr = hx * uy - hy * ux;
                ob[4] = rd[l] as f32;
                ob[5] = e.cf;
                ob[6] = cr.atan2(dot);
            }
            os[l] = EnvOut {
                reward: rew[l],
                ..self.report(e)
            };
        }
    }

    /// The readings (`robot::sense_reading`) and upwind vectors
    /// (`robot::sense_upwind`) of envs `es` at (x, y) on frame
    /// min(k, frames - 1) of each one's scenario: the arithmetic of the
    /// scalar lookups in vectors, one scalar load per env and value.
    #[inline(always)]
    fn senses_at<V: Simd>(&self, es: &[EnvState], x: V, y: V) -> ([u32; MAX_L], [[f32; MAX_L]; 2]) {
        let rs = &self.rs;
        let zero = V::splat(0.0);
        // `robot::conc_lookup`
        let inside = V::and(
            V::and(V::ge(x, zero), V::ge(y, zero)),
            V::and(x.lt(V::splat(rs.area)), y.lt(V::splat(rs.area))),
        );
        let cell = V::splat(rs.cell);
        let cx = V::imin(V::to_u32(x / cell), V::isplat(rs.nx - 1));
        let cy = V::imin(V::to_u32(y / cell), V::isplat(rs.ny - 1));
        let (mut at, mut ins) = ([0u32; MAX_L], [0u32; MAX_L]);
        V::istore(V::iadd(V::imul(cy, V::isplat(rs.nx)), cx), &mut at);
        V::istore(V::iselect(inside, V::isplat(1), V::isplat(0)), &mut ins);
        // `plume::wind_sample`
        let wdx = V::splat(rs.wdx);
        let gx = ((x - V::splat(rs.wx0)) / wdx).clamp(zero, V::splat((rs.wnx - 1) as f32));
        let gy = ((y - V::splat(rs.wy0)) / wdx).clamp(zero, V::splat((rs.wny - 1) as f32));
        let i0 = V::imin(V::to_u32(gx.floor()), V::isplat(rs.wnx - 2));
        let j0 = V::imin(V::to_u32(gy.floor()), V::isplat(rs.wny - 2));
        let fx = gx - V::from_u32(i0);
        let fy = gy - V::from_u32(j0);
        let mut node = [0u32; MAX_L];
        V::istore(V::iadd(V::imul(j0, V::isplat(rs.wnx)), i0), &mut node);
        let mut rd = [0u32; MAX_L];
        let mut w = [[0f32; MAX_L]; 8];
        let wnx = rs.wnx as usize;
        // every line asked for first: the loads of the group then overlap
        for l in 0..GROUP {
            let scen = self.scen(&es[l]);
            let fk = es[l].k.min(scen.info.frames - 1);
            if ins[l] != 0 {
                prefetch_t0(scen.frame(fk), at[l]);
            }
            let g = scen.wind_frame(fk);
            prefetch_t0(g, node[l]);
            prefetch_t0(g, node[l] + rs.wnx);
        }
        for l in 0..GROUP {
            let scen = self.scen(&es[l]);
            let fk = es[l].k.min(scen.info.frames - 1);
            if ins[l] != 0 {
                let raw = scen.frame(fk)[at[l] as usize] as u32;
                rd[l] = if raw >= rs.thr { raw } else { 0 };
            }
            let g = scen.wind_frame(fk);
            let n = node[l] as usize;
            for (q, m) in [n, n + 1, n + wnx, n + wnx + 1].into_iter().enumerate() {
                w[2 * q][l] = g[m][0];
                w[2 * q + 1][l] = g[m][1];
            }
        }
        let mut up = [[0f32; MAX_L]; 2];
        for c in 0..2 {
            let a = mix(V::load(&w[c]), V::load(&w[2 + c]), fx);
            let b = mix(V::load(&w[4 + c]), V::load(&w[6 + c]), fx);
            mix(a, b, fy).neg().store(&mut up[c]);
        }
        (rd, up)
    }
}
