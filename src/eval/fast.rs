//! The CPU backend's fast path: a group of robots of one scenario (`V::L`
//! lanes: 16 with the evaluator's `Pair` of 8-lane vectors) stepped as one
//! in explicit vectors ([`Simd`]: AVX2 intrinsics where the CPU has them,
//! plain loops elsewhere). The step's arithmetic is `robot::step`, the
//! same generic functions the twin `robot::Lanes::robots_step` runs on
//! `f32`, so every result is bit-identical to the twin, to the scalar
//! backend and (on the software adapter) to the WGSL kernel (tested).
//!
//! What is its own here: the gathers of the concentration frame and the
//! wind grid (the only per-lane work), the accumulators as lane masks, the
//! prefetch plans (what a group will read of the next tile, asked for
//! while the group before it steps: [`PrefetchPlan`]), and the check that
//! sends the rare lanes that left the world to the scalar toroid
//! (`robot::toroid`). Every value of the
//! step is one vector (`[V; N_HID]` of them stay in registers) and branches
//! are selects, which LLVM does not reliably make of the twin's loops over
//! lanes.

// Index loops instead of iterator adaptors, `array::from_fn`, `map` or
// `copy_from_slice`: those are not always inlined, and a call out of the
// `#[target_feature]` caller turns every vector operation behind it into a
// call too (a `z.map(tanh_approx)` made the whole step 4x slower).
#![allow(clippy::needless_range_loop, clippy::manual_memcpy)]

use super::frames::{TiledFrames, PAD, TILE, WIND_ENTRY};
use super::simd::{Simd, MAX_L};
use crate::ctrnn::{N_GENES, N_HID, N_IN, N_OUT};
use crate::robot::step::{self, StepConsts};
use crate::robot::{toroid, Pose, RobotState, RobotStatic};

/// `V::L` robots in vectors, their genomes transposed to `[gene][lane]`.
#[derive(Clone)]
pub struct FastLanes<V: Simd> {
    x: V,
    y: V,
    hx: V,
    hy: V,
    cf: V,
    /// The speed of the last step (where the lane is heading, for
    /// `prefetch_tile`; 0 after a load: the first tile predicts no move),
    /// and its turn rate.
    v: V,
    psi_dot: V,
    h: [V; N_HID],
    /// tanh(h + theta) of the current state (recomputed on load).
    a: [V; N_HID],
    c_sum: V::I,
    passed: V::I,
    n: [V::I; 4],
    entity: [u32; MAX_L],
    key: [u32; MAX_L],
    w: Box<[V; N_GENES]>,
    /// dt / tau of each hidden neuron (`robot::step::dt_tau`), once per load.
    dt_tau: [V; N_HID],
}

/// Per-batch constants as vectors.
pub struct Consts<V: Simd> {
    zero: V,
    area: V,
    cell: V,
    /// 1 / cell where that is exact (cell a power of two: then x / cell =
    /// x * (1 / cell) for every x), else `None`; the same for wdx.
    cell_inv: Option<V>,
    wdx_inv: Option<V>,
    nx1: V::I,
    ny1: V::I,
    nx: V::I,
    thr: V::I,
    wx0: V,
    wy0: V,
    wdx: V,
    wgx_hi: V,
    wgy_hi: V,
    wnx2: V::I,
    wny2: V::I,
    wnx: V::I,
    /// Strides of the tiled frames (`eval::frames`): a cell's values, a wind
    /// node's entries, a row of wind nodes.
    tile: V::I,
    wentry: V::I,
    wrow: usize,
    near_r2: V,
    lo: V,
    hi: V,
    /// The constants of the step's arithmetic (`robot::step`).
    step: StepConsts<V>,
}

impl<V: Simd> Consts<V> {
    /// The constants of the step's arithmetic (`robot::step`).
    #[inline(always)]
    pub fn step(&self) -> &StepConsts<V> {
        &self.step
    }

    /// Lanes that left the world (beyond the border: the toroid's cases).
    #[inline(always)]
    pub fn outside(&self, x: V, y: V) -> V::M {
        V::or(
            V::or(x.gt(self.hi), x.lt(self.lo)),
            V::or(y.gt(self.hi), y.lt(self.lo)),
        )
    }

    /// Lanes within the near radius of `src` (the cost accumulators' Q).
    #[inline(always)]
    pub fn near(&self, src: [f32; 2], x: V, y: V) -> V::M {
        let dx = x - V::splat(src[0]);
        let dy = y - V::splat(src[1]);
        (dx * dx + dy * dy).le(self.near_r2)
    }

    /// The constants of `rs` (needs a wind grid of at least 2 x 2 nodes).
    #[inline(always)]
    pub fn new(rs: &RobotStatic) -> Self {
        assert!(
            rs.wnx >= 2 && rs.wny >= 2,
            "the wind grid needs 2 x 2 nodes"
        );
        let c = V::splat;
        let i = V::isplat;
        Consts {
            zero: c(0.0),
            area: c(rs.area),
            cell: c(rs.cell),
            cell_inv: pow2_recip(rs.cell).map(c),
            wdx_inv: pow2_recip(rs.wdx).map(c),
            nx1: i(rs.nx - 1),
            ny1: i(rs.ny - 1),
            nx: i(rs.nx),
            thr: i(rs.thr),
            wx0: c(rs.wx0),
            wy0: c(rs.wy0),
            wdx: c(rs.wdx),
            wgx_hi: c((rs.wnx - 1) as f32),
            wgy_hi: c((rs.wny - 1) as f32),
            wnx2: i(rs.wnx - 2),
            wny2: i(rs.wny - 2),
            wnx: i(rs.wnx),
            tile: i(TILE as u32),
            wentry: i((TILE * WIND_ENTRY) as u32),
            wrow: rs.wnx as usize * TILE * WIND_ENTRY,
            near_r2: c(rs.near_r2),
            lo: c(-rs.border),
            hi: c(rs.area + rs.border),
            step: StepConsts::new(rs),
        }
    }
}

/// `1 / d` when `d` is a positive normal power of two (so `x / d == x *
/// (1 / d)` exactly: both are the rounded value of the same real number),
/// else `None`.
pub fn pow2_recip(d: f32) -> Option<f32> {
    let b = d.to_bits();
    let exp = (b >> 23) & 0xff;
    // positive, normal, zero mantissa, and a normal reciprocal
    (b >> 31 == 0 && b & 0x7f_ffff == 0 && (2..=252).contains(&exp)).then(|| 1.0 / d)
}

/// The cache lines a lane group will read of one tile (`FastLanes::
/// prefetch_plan`), as indices into the tiled frames: for every lane, its
/// concentration cell where it is and where its last speed and turn rate
/// take it after each quarter of the tile (a robot moves up to v_max dt
/// TILE = 1.6 m, three cells, in a tile: the cells it enters lie on other
/// lines than the one it starts on), and the wind entries at the first
/// position and the last (each node's tile is two lines: steps 0-3, then
/// 4-7).
/// [`step_groups`] issues a plan over the steps of the group before, a
/// few lines per step: a group's ~150 misses issued at once would fill the
/// core's miss buffers and stall it until memory answers. Addresses only:
/// no result depends on what is fetched.
pub struct PrefetchPlan {
    /// `[slot][lane]`: slots below `CONC` index `conc`, the others `wind`.
    idx: [u32; PrefetchPlan::LEN],
}

impl PrefetchPlan {
    const CONC: usize = 5;
    const SLOTS: usize = 11;
    /// Entries (slots x lanes at most).
    pub const LEN: usize = Self::SLOTS * MAX_L;

    /// Issues entries `from..to` (of [`Self::LEN`], lane-major within a
    /// slot; entries of lanes the group does not have repeat its lane 0,
    /// so they are asked again, harmlessly).
    #[inline(always)]
    pub fn issue(&self, tf: &TiledFrames, from: usize, to: usize) {
        let split = Self::CONC * MAX_L;
        let to = to.min(Self::LEN);
        for &i in &self.idx[from.min(split)..to.min(split)] {
            super::simd::prefetch_t0(&tf.conc, i);
        }
        for &i in &self.idx[from.max(split).min(to)..to] {
            super::simd::prefetch_t0(&tf.wind, i);
        }
    }
}

/// `x / d`, as a multiplication by `inv` = 1 / d where that is exact.
#[inline(always)]
fn over<V: Simd>(x: V, d: V, inv: Option<V>) -> V {
    match inv {
        Some(r) => x * r,
        None => x / d,
    }
}

/// WGSL's `mix(a, b, t) = a * (1 - t) + b * t` (as `plume::mix`).
#[inline(always)]
pub(crate) fn mix<V: Simd>(a: V, b: V, t: V) -> V {
    a * (V::splat(1.0) - t) + b * t
}

#[inline(always)]
fn f32s<F: Fn(usize) -> f32>(f: F) -> [f32; MAX_L] {
    std::array::from_fn(f)
}

#[inline(always)]
fn u32s<F: Fn(usize) -> u32>(f: F) -> [u32; MAX_L] {
    std::array::from_fn(f)
}

impl<V: Simd> FastLanes<V> {
    /// Loads robots `states` (1 to `V::L`; missing lanes repeat the first, as
    /// the twin does) with their genomes, for steps of `rs`.
    #[inline(always)]
    pub fn load(rs: &RobotStatic, states: &[RobotState], genomes: &[&[f32]]) -> Self {
        assert!(!states.is_empty() && states.len() <= V::L && genomes.len() == states.len());
        let last = states.len() - 1;
        let st = |l: usize| &states[l.min(last)];
        let g = |l: usize| genomes[l.min(last)];
        let mut w: Box<[V; N_GENES]> = Box::new([V::splat(0.0); N_GENES]);
        for i in 0..N_GENES {
            w[i] = V::load(&f32s(|l| g(l)[i]));
        }
        let mut h = [V::splat(0.0); N_HID];
        for j in 0..N_HID {
            h[j] = V::load(&f32s(|l| st(l).h[j]));
        }
        let a = step::activations(&w, &h);
        let dt_tau = step::dt_tau(&StepConsts::new(rs), &w);
        let mut n = [V::isplat(0); 4];
        for q in 0..4 {
            n[q] = V::iload(&u32s(|l| st(l).n[q]));
        }
        FastLanes {
            x: V::load(&f32s(|l| st(l).x)),
            y: V::load(&f32s(|l| st(l).y)),
            hx: V::load(&f32s(|l| st(l).hx)),
            hy: V::load(&f32s(|l| st(l).hy)),
            cf: V::load(&f32s(|l| st(l).cf)),
            v: V::splat(0.0),
            psi_dot: V::splat(0.0),
            h,
            a,
            c_sum: V::iload(&u32s(|l| st(l).c_sum)),
            passed: V::iload(&u32s(|l| st(l).passed)),
            n,
            entity: u32s(|l| st(l).entity),
            key: u32s(|l| st(l).key),
            w,
            dt_tau,
        }
    }

    /// Writes the lanes back into `states` (only the first `states.len()`).
    #[inline(always)]
    pub fn store(&self, states: &mut [RobotState]) {
        let f = |v: V| {
            let mut a = [0f32; MAX_L];
            v.store(&mut a);
            a
        };
        let u = |v: V::I| {
            let mut a = [0u32; MAX_L];
            V::istore(v, &mut a);
            a
        };
        let (x, y, hx, hy, cf) = (f(self.x), f(self.y), f(self.hx), f(self.hy), f(self.cf));
        let (c_sum, passed) = (u(self.c_sum), u(self.passed));
        let n = self.n.map(u);
        let h = self.h.map(f);
        for (l, s) in states.iter_mut().enumerate() {
            s.x = x[l];
            s.y = y[l];
            s.hx = hx[l];
            s.hy = hy[l];
            s.cf = cf[l];
            s.c_sum = c_sum[l];
            s.passed = passed[l];
            for q in 0..4 {
                s.n[q] = n[q][l];
            }
            for j in 0..N_HID {
                s.h[j] = h[j][l];
            }
        }
    }

    /// One step at step index `k` over the frames `tf` (tiled, see
    /// `eval::frames`) with the source at `src`: `robot::Lanes::robots_step`
    /// for `V::L` lanes, in five phases (each public, so
    /// `benches/step_parts.rs` can time them one by one). What the step
    /// will read of the next tile is asked for by `step_groups`
    /// ([`PrefetchPlan`]).
    #[inline(always)]
    pub fn step(
        &mut self,
        rs: &RobotStatic,
        c: &Consts<V>,
        src: [f32; 2],
        tf: &TiledFrames,
        k: u32,
    ) {
        let cr = self.reading(c, tf, k);
        let up = self.upwind(c, tf, k);
        let s = self.inputs(c, cr, up);
        let o = self.think(&s);
        self.act(rs, c, src, &o, k);
    }

    /// Phase 1a: the chemical reading of frame `k` (0 outside the area or
    /// below C_thr), added to c_sum.
    #[inline(always)]
    pub fn reading(&mut self, c: &Consts<V>, tf: &TiledFrames, k: u32) -> V {
        let rd = reading_at(c, tf, k, self.x, self.y);
        self.c_sum = V::iadd(self.c_sum, rd);
        V::from_u32(rd)
    }

    /// Phase 1b: the wind sensor, -u bilinear in the wind grid of frame `k`
    /// (`step_groups` checks that `tf` holds frame k's nodes).
    #[inline(always)]
    pub fn upwind(&self, c: &Consts<V>, tf: &TiledFrames, k: u32) -> [V; 2] {
        upwind_at(c, tf, k, self.x, self.y)
    }

    /// Phase 1c: c_f from reading `cr`, then the CTRNN inputs s1..s4
    /// (`robot::step::inputs`).
    #[inline(always)]
    pub fn inputs(&mut self, c: &Consts<V>, cr: V, up: [V; 2]) -> [V; N_IN] {
        step::inputs(&c.step, cr, &mut self.cf, up, self.hx, self.hy)
    }

    /// Phases 3-5: the cost accumulators at the sensing position, the move
    /// from outputs `o`, and the random toroid for lanes that left the world.
    #[inline(always)]
    pub fn act(&mut self, rs: &RobotStatic, c: &Consts<V>, src: [f32; 2], o: &[V; N_OUT], k: u32) {
        let (x, y, hx, hy) = (self.x, self.y, self.hx, self.hy);
        let q = c.near(src, x, y);
        let o4 = o[3].ge(c.zero);
        let (nq, no4) = (V::not(q), V::not(o4));
        self.n[0] = V::iinc(self.n[0], V::and(nq, no4));
        self.n[1] = V::iinc(self.n[1], V::and(nq, o4));
        self.n[2] = V::iinc(self.n[2], V::and(q, no4));
        self.n[3] = V::iinc(self.n[3], V::and(q, o4));
        self.passed = V::ior1(self.passed, q);
        let (v, psi_dot) = step::motors(&c.step, o);
        (self.v, self.psi_dot) = (v, psi_dot);
        let [nx, ny, nhx, nhy] = step::kinematics(&c.step, [x, y, hx, hy], v, psi_dot);
        (self.x, self.y, self.hx, self.hy) = (nx, ny, nhx, nhy);
        let out = c.outside(nx, ny);
        if V::any(out) {
            self.toroid(rs, k);
        }
    }

    /// The scalar toroid on every lane (a no-op for lanes inside the world).
    #[cold]
    #[inline(never)]
    fn toroid(&mut self, rs: &RobotStatic, k: u32) {
        let (mut x, mut y, mut hx, mut hy) =
            ([0f32; MAX_L], [0f32; MAX_L], [0f32; MAX_L], [0f32; MAX_L]);
        self.x.store(&mut x);
        self.y.store(&mut y);
        self.hx.store(&mut hx);
        self.hy.store(&mut hy);
        for l in 0..V::L {
            let mut p = Pose {
                x: x[l],
                y: y[l],
                hx: hx[l],
                hy: hy[l],
            };
            toroid(rs, &mut p, self.key[l], self.entity[l], k);
            (x[l], y[l]) = (p.x, p.y);
        }
        self.x = V::load(&x);
        self.y = V::load(&y);
    }

    /// Asks the cache for what the lanes will read of the tile that starts
    /// at frame `k`, all at once ([`PrefetchPlan`]).
    #[inline(always)]
    pub fn prefetch_tile(&self, c: &Consts<V>, tf: &TiledFrames, k: u32) {
        let p = self.prefetch_plan(c, tf, k);
        p.issue(tf, 0, PrefetchPlan::LEN);
    }

    /// The lines the lanes will read of the tile that starts at frame `k`
    /// along their paths ([`PrefetchPlan`]).
    #[inline(always)]
    pub fn prefetch_plan(&self, c: &Consts<V>, tf: &TiledFrames, k: u32) -> PrefetchPlan {
        let mut plan = PrefetchPlan {
            idx: [0; PrefetchPlan::LEN],
        };
        let mut put = |slot: usize, v: V::I| {
            let mut a = [0u32; MAX_L];
            V::istore(v, &mut a);
            // (lanes past V::L, where V has fewer than MAX_L, ask for lane 0's)
            for l in 0..MAX_L {
                plan.idx[slot * MAX_L + l] = a[if l < V::L { l } else { 0 }];
            }
        };
        // positions every quarter of the tile along the arc of the last
        // step's speed and turn rate (a small-angle turn per quarter:
        // addresses only, so its error does not matter)
        let q = V::splat(TILE as f32 / 4.0) * c.step.dt;
        let (step, turn) = (self.v * q, self.psi_dot * q);
        let (mut hx, mut hy) = (self.hx, self.hy);
        let mut pos = [(self.x, self.y); 5];
        for p in 1..5 {
            // (the heading half way through the quarter)
            let (mx, my) = (
                hx - hy * turn * V::splat(0.5),
                hy + hx * turn * V::splat(0.5),
            );
            pos[p] = (pos[p - 1].0 + mx * step, pos[p - 1].1 + my * step);
            (hx, hy) = (hx - hy * turn, hy + hx * turn);
        }
        let cbase = V::isplat(tf.conc_base(k));
        for p in 0..5 {
            let (x, y) = pos[p];
            let cx = V::imin(V::to_u32(over(x, c.cell, c.cell_inv).max(c.zero)), c.nx1);
            let cy = V::imin(V::to_u32(over(y, c.cell, c.cell_inv).max(c.zero)), c.ny1);
            let at = V::imul(V::iadd(V::imul(cy, c.nx), cx), c.tile);
            put(p, V::iadd(at, cbase));
        }
        let wbase = V::isplat(tf.wind_base(k));
        let hline = V::isplat((TILE * WIND_ENTRY / 2) as u32);
        for (p, (x, y)) in [pos[0], pos[4]].into_iter().enumerate() {
            let gx = over(x - c.wx0, c.wdx, c.wdx_inv).clamp(c.zero, c.wgx_hi);
            let gy = over(y - c.wy0, c.wdx, c.wdx_inv).clamp(c.zero, c.wgy_hi);
            let i0 = V::imin(V::to_u32(V::floor(gx)), c.wnx2);
            let j0 = V::imin(V::to_u32(V::floor(gy)), c.wny2);
            let at = V::imul(V::iadd(V::imul(j0, c.wnx), i0), c.wentry);
            let w = V::iadd(at, wbase);
            let w1 = V::iadd(w, V::isplat(c.wrow as u32));
            // (the first half of a node's tile holds steps 0-3, the second
            // 4-7; the second position needs only the second)
            if p == 0 {
                put(5, w);
                put(6, w1);
            }
            put(7 + 2 * p, V::iadd(w, hline));
            put(8 + 2 * p, V::iadd(w1, hline));
        }
        plan
    }

    /// Phase 2: the CTRNN step (`robot::step::think`), one vector per neuron.
    #[inline(always)]
    pub fn think(&mut self, s: &[V; N_IN]) -> [V; N_OUT] {
        step::think_with(&self.dt_tau, &self.w, &mut self.h, &mut self.a, s)
    }
}

/// The chemical reading of frame `k` at (`x`, `y`) in every lane: the
/// cell's value where it is at least C_thr, 0 below it and outside the
/// area (`robot::sense_reading` on vectors). `tf` must hold frame k
/// ([`check_tiled`]).
#[inline(always)]
pub fn reading_at<V: Simd>(c: &Consts<V>, tf: &TiledFrames, k: u32, x: V, y: V) -> V::I {
    let inside = V::and(
        V::and(V::ge(x, c.zero), V::ge(y, c.zero)),
        V::and(x.lt(c.area), y.lt(c.area)),
    );
    let cx = V::imin(V::to_u32(over(x, c.cell, c.cell_inv)), c.nx1);
    let cy = V::imin(V::to_u32(over(y, c.cell, c.cell_inv)), c.ny1);
    let at = V::imul(V::iadd(V::imul(cy, c.nx), cx), c.tile);
    let idx = V::iadd(at, V::isplat(tf.conc_base(k)));
    // SAFETY: cx < nx and cy < ny, so the index is inside frame k's tile,
    // and the tiles are followed by PAD bytes (`check_tiled` asserts the
    // sizes)
    let raw = V::iselect(
        inside,
        unsafe { V::gather_u8_word(&tf.conc, idx) },
        V::isplat(0),
    );
    V::iselect(V::ige(raw, c.thr), raw, V::isplat(0))
}

/// The wind sensor at (`x`, `y`) in every lane: -u bilinear in the wind
/// grid of frame `k` (`robot::sense_upwind` on vectors; `tf` must hold
/// frame k, [`check_tiled`]).
#[inline(always)]
pub fn upwind_at<V: Simd>(c: &Consts<V>, tf: &TiledFrames, k: u32, x: V, y: V) -> [V; 2] {
    let gx = over(x - c.wx0, c.wdx, c.wdx_inv).clamp(c.zero, c.wgx_hi);
    let gy = over(y - c.wy0, c.wdx, c.wdx_inv).clamp(c.zero, c.wgy_hi);
    let i0 = V::imin(V::to_u32(V::floor(gx)), c.wnx2);
    let j0 = V::imin(V::to_u32(V::floor(gy)), c.wny2);
    let fx = gx - V::from_u32(i0);
    let fy = gy - V::from_u32(j0);
    let at = V::imul(V::iadd(V::imul(j0, c.wnx), i0), c.wentry);
    let off = V::iadd(at, V::isplat(tf.wind_base(k)));
    // SAFETY: i0 <= wnx - 2 and j0 <= wny - 2, so both entries (the
    // nodes (i0, j0) and (i0, j0 + 1), each with its +x neighbour) lie
    // inside frame k's tile (`check_tiled` asserts the sizes).
    let (r0, r1) = unsafe { V::load_quads(&tf.wind, off, c.wrow) };
    let mut up = [c.zero; 2];
    for (comp, u) in up.iter_mut().enumerate() {
        // entries: (u, v) of node (i0, j) then of (i0 + 1, j)
        let a = mix(r0[comp], r0[comp + 2], fx);
        let b = mix(r1[comp], r1[comp + 2], fx);
        *u = mix(a, b, fy).neg();
    }
    up
}

/// Asserts what [`reading_at`] and [`upwind_at`] rely on: `tf` holds
/// frames `..k1` of the geometry of `rs` (tiles followed by PAD bytes).
#[inline(always)]
pub fn check_tiled(rs: &RobotStatic, tf: &TiledFrames, k1: u32) {
    assert!(
        rs.wnx >= 2
            && rs.wny >= 2
            && tf.wnx == rs.wnx as usize
            && tf.nodes == (rs.wnx * rs.wny) as usize
            && k1 as usize <= tf.frames
            && tf.conc.len() >= tf.frames.div_ceil(TILE) * tf.cells * TILE + PAD
            && tf.cells == (rs.nx * rs.ny) as usize
            && tf.wind.len() >= tf.frames.div_ceil(TILE) * tf.nodes * TILE * WIND_ENTRY,
        "tiled frames of another geometry or too few frames"
    );
}

/// How many groups ahead [`step_groups`] asks for lines.
const AHEAD: usize = 2;

/// Advances `groups` (robots of one scenario, its frames tiled in `tf`,
/// the source at `src`) by steps `k0..k1` in lockstep, step by step, so each
/// frame is read by every group while it is in cache. The frames are tiled
/// (`eval::frames`): within a tile a robot's reads stay on the same few
/// lines, and at the last step of each tile every robot asks for the next
/// tile's lines around its position (a scenario is ~80 MB: its frames come
/// from memory, and a read that misses stalls its group's whole step).
#[inline(always)]
pub fn step_groups<V: Simd>(
    rs: &RobotStatic,
    src: [f32; 2],
    tf: &TiledFrames,
    groups: &mut [FastLanes<V>],
    k0: u32,
    k1: u32,
) {
    let c = Consts::<V>::new(rs);
    check_tiled(rs, tf, k1);
    // tile by tile: each group steps through a whole tile (its weights and
    // the tile's lines around it stay in L1) while the next group's lines
    // are fetched
    let n = groups.len();
    let mut k = k0;
    while k < k1 {
        let end = ((k as usize / TILE + 1) * TILE).min(k1 as usize) as u32;
        if k == k0 {
            for g in groups.iter().take(AHEAD) {
                g.prefetch_tile(&c, tf, k);
            }
        }
        for i in 0..n {
            // the lines of the group AHEAD groups on (of the next tile past
            // the last group), a share at each step of this group's
            let j = i + AHEAD;
            let next = if j < n {
                Some(groups[j].prefetch_plan(&c, tf, k))
            } else if end < k1 && j - n < n {
                Some(groups[j - n].prefetch_plan(&c, tf, end))
            } else {
                None
            };
            let g = &mut groups[i];
            let steps = (end - k) as usize;
            let per = PrefetchPlan::LEN.div_ceil(steps);
            for (t, kk) in (k..end).enumerate() {
                g.step(rs, &c, src, tf, kk);
                if let Some(p) = &next {
                    p.issue(tf, t * per, (t + 1) * per);
                }
            }
        }
        k = end;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{Preset, PresetKind};
    use crate::ctrnn::random_genomes;
    use crate::eval::simd::{Pair, Portable};
    use crate::eval::{EvalSetup, RunPlan, StartMode};
    use crate::plume::{self, PlumeModel};
    use std::collections::HashSet;

    type V = Pair<Portable>;

    /// The prefetch plan of a group covers most of the cache lines the
    /// group then reads in the tile (1024 random robots of a low-turbulence
    /// scenario over 20 tiles after 200 warm-up steps; measured: 96% of the
    /// concentration lines, 96% of the wind lines; along a straight line
    /// instead of the arc, 90% of the concentration lines; with three
    /// positions on it instead of five, 83%).
    #[test]
    fn prefetch_plans_cover_the_lines_read() {
        let mut p = Preset::builtin(PresetKind::Low).unwrap();
        p.plume.frames = 400;
        p.robot.steps = 400;
        let scen = plume::cpu::generate(&PlumeModel::new(&p, p.train_seeds[0]), |_| {});
        let setup = EvalSetup::new(&p, vec![scen.clone()]).unwrap();
        let n = 64 * V::L;
        let genomes = random_genomes(n, 3);
        let plan = RunPlan::build(5, n as u32, &[0], 1, StartMode::Random, &setup.robot);
        let states = setup.initial_states(&plan);
        let rs = setup.robot_static();
        let tf = TiledFrames::new(&scen);
        let c = Consts::<V>::new(&rs);
        let mut groups: Vec<FastLanes<V>> = states
            .chunks(V::L)
            .map(|s| {
                let g: Vec<&[f32]> = s
                    .iter()
                    .map(|s| genomes[s.genome as usize].genes())
                    .collect();
                FastLanes::load(&rs, s, &g)
            })
            .collect();
        let src = scen.info.source;
        for k in 0..200 {
            for g in groups.iter_mut() {
                g.step(&rs, &c, src, &tf, k);
            }
        }
        let cline = |i: u32| (&tf.conc[i as usize] as *const u8 as usize) / 64;
        let wline = |i: u32| (&tf.wind[i as usize] as *const f32 as usize) / 64;
        let (mut read, mut covered) = ([0usize; 2], [0usize; 2]);
        for tile in 25..45u32 {
            let k = tile * TILE as u32;
            for g in groups.iter_mut() {
                let pl = g.prefetch_plan(&c, &tf, k);
                let mut planned = [HashSet::new(), HashSet::new()];
                for e in 0..PrefetchPlan::LEN {
                    let (slot, lane) = (e / MAX_L, e % MAX_L);
                    if lane < V::L {
                        if slot < PrefetchPlan::CONC {
                            planned[0].insert(cline(pl.idx[e]));
                        } else {
                            planned[1].insert(wline(pl.idx[e]));
                        }
                    }
                }
                let mut seen = [HashSet::new(), HashSet::new()];
                for kk in k..k + TILE as u32 {
                    let (mut xs, mut ys) = ([0f32; MAX_L], [0f32; MAX_L]);
                    g.x.store(&mut xs);
                    g.y.store(&mut ys);
                    for l in 0..V::L {
                        let (x, y) = (xs[l], ys[l]);
                        // the reads of `reading` and `upwind`
                        if x >= 0.0 && y >= 0.0 && x < rs.area && y < rs.area {
                            let cx = ((x / rs.cell) as u32).min(rs.nx - 1);
                            let cy = ((y / rs.cell) as u32).min(rs.ny - 1);
                            seen[0]
                                .insert(cline(tf.conc_base(kk) + (cy * rs.nx + cx) * TILE as u32));
                        }
                        let gx = ((x - rs.wx0) / rs.wdx).clamp(0.0, (rs.wnx - 1) as f32);
                        let gy = ((y - rs.wy0) / rs.wdx).clamp(0.0, (rs.wny - 1) as f32);
                        let i0 = (gx.floor() as u32).min(rs.wnx - 2);
                        let j0 = (gy.floor() as u32).min(rs.wny - 2);
                        let off =
                            tf.wind_base(kk) + (j0 * rs.wnx + i0) * (TILE * WIND_ENTRY) as u32;
                        for o in [off, off + c.wrow as u32] {
                            seen[1].insert(wline(o));
                            seen[1].insert(wline(o + 3));
                        }
                    }
                    g.step(&rs, &c, src, &tf, kk);
                }
                for m in 0..2 {
                    read[m] += seen[m].len();
                    covered[m] += seen[m].intersection(&planned[m]).count();
                }
            }
        }
        let share = |m: usize| covered[m] as f64 / read[m] as f64;
        eprintln!(
            "lines read in a tile that its plan holds: concentration {:.3} of {}, wind {:.3} of {}",
            share(0),
            read[0],
            share(1),
            read[1]
        );
        assert!(
            share(0) >= 0.9 && share(1) >= 0.9,
            "plans cover too few lines"
        );
    }
}
