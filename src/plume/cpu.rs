//! CPU twin of the plume kernels (`shaders/plume_*.wgsl`): the same
//! per-invocation functions, with the same names, run over all invocations.
//!
//! `plume_wind` and `plume_filaments` are literal twins. `plume_raster`
//! computes each 4-cell word exactly as the WGSL kernel does, but instead of
//! scanning every filament slot for every word it first bins the live
//! filaments into 8x8-cell tiles (in slot order), so each word visits only
//! the filaments that can reach it: the same terms, in the same order, at a
//! fraction of the cost. Rows of tiles run in parallel on all cores (rayon).

use rayon::prelude::*;

pub use super::wind::{advance_wind, plume_wind};
use super::{wind_sample, Filament, PlumeModel, PlumeStatic, PlumeStep, Scenario};
use crate::rng::{self, purpose};

/// Side of a raster tile in cells (a multiple of 4 so words do not straddle tiles).
const TILE: u32 = 8;

/// Twin of `filament_derive`.
#[inline]
pub fn filament_derive(ps: &PlumeStatic, x: f32, y: f32, r2: f32, amp: f32) -> Filament {
    let rc2 = if amp > ps.cutoff {
        r2 * (amp / ps.cutoff).ln()
    } else {
        0.0
    };
    Filament {
        x,
        y,
        r2,
        amp,
        rc2,
        neg_inv_r2: -1.0 / r2,
        _pad0: 0.0,
        _pad1: 0.0,
    }
}

/// Twin of `plume_filaments` for slot `i`; `wind_cur` is this step's grid.
#[inline]
pub fn plume_filaments(
    ps: &PlumeStatic,
    st: &PlumeStep,
    wind_cur: &[[f32; 4]],
    f: &Filament,
    i: u32,
) -> Filament {
    let puff = i / ps.fil_per_puff;
    if st.release == 1 && puff == st.release_slot {
        let x =
            ps.src_x + ps.init_spread * rng::normal_approx(ps.key, i, st.step, purpose::FIL_INIT_X);
        let y =
            ps.src_y + ps.init_spread * rng::normal_approx(ps.key, i, st.step, purpose::FIL_INIT_Y);
        return filament_derive(ps, x, y, ps.r0_sq, ps.peak0);
    }
    if f.amp <= 0.0 {
        return *f;
    }
    let w = wind_sample(wind_cur, ps.wnx, ps.wny, ps.wx0, ps.wy0, ps.wdx, f.x, f.y);
    let x = f.x
        + w[0] * ps.dt
        + ps.walk_sigma * rng::normal_approx(ps.key, i, st.step, purpose::FIL_WALK_X);
    let y = f.y
        + w[1] * ps.dt
        + ps.walk_sigma * rng::normal_approx(ps.key, i, st.step, purpose::FIL_WALK_Y);
    let r2 = f.r2 + ps.growth_dt;
    let q = ps.r0_sq / r2;
    let mut amp = ps.peak0 * q * q.sqrt();
    if x > ps.kill_x || x < ps.wx0 || y < ps.kill_y_lo || y > ps.kill_y_hi || amp <= ps.cutoff {
        amp = 0.0;
    }
    filament_derive(ps, x, y, r2, amp)
}

/// Twin of the per-word body of `plume_raster`: the 4 cells of word `w`,
/// summing the filaments listed in `slots` (which must be, in slot order,
/// a superset of those that reach the word).
#[inline]
pub fn plume_raster_word(
    ps: &PlumeStatic,
    fils: &[Filament],
    slots: impl Iterator<Item = u32>,
    w: u32,
) -> u32 {
    let wpr = ps.nx / 4;
    let row = w / wpr;
    let col = (w % wpr) * 4;
    let cy = (row as f32 + 0.5) * ps.cell;
    let cx: [f32; 4] = std::array::from_fn(|j| ((col + j as u32) as f32 + 0.5) * ps.cell);
    let mut c = [0f32; 4];
    for k in slots {
        let f = &fils[k as usize];
        if f.rc2 <= 0.0 {
            continue;
        }
        let dy = cy - f.y;
        let dy2 = dy * dy;
        if dy2 > f.rc2 {
            continue;
        }
        for j in 0..4 {
            let dx = cx[j] - f.x;
            let d2 = dx * dx + dy2;
            if d2 <= f.rc2 {
                c[j] += f.amp * (d2 * f.neg_inv_r2).exp();
            }
        }
    }
    let mut packed = 0u32;
    for (j, cj) in c.iter().enumerate() {
        let q = (cj + 0.5).floor().min(255.0) as u32;
        packed |= q << (8 * j);
    }
    packed
}

/// Rasterises one frame into `out` (nx * ny bytes, row-major in y) through
/// tile bins. Equivalent to running `plume_raster_word` for every word with
/// all slots.
pub fn plume_raster(ps: &PlumeStatic, fils: &[Filament], out: &mut [u8]) {
    let tiles_x = ps.nx.div_ceil(TILE);
    let tiles_y = ps.ny.div_ceil(TILE);
    let tile_m = TILE as f32 * ps.cell;
    let mut bins: Vec<Vec<u32>> = vec![Vec::new(); (tiles_x * tiles_y) as usize];
    for (k, f) in fils.iter().enumerate() {
        if f.rc2 <= 0.0 {
            continue;
        }
        // Conservative: pad by one cell so rounding never drops a filament.
        let rc = f.rc2.sqrt() + ps.cell;
        let tx0 = ((f.x - rc) / tile_m).floor().max(0.0) as i64;
        let tx1 = ((f.x + rc) / tile_m).floor().min(tiles_x as f32 - 1.0) as i64;
        let ty0 = ((f.y - rc) / tile_m).floor().max(0.0) as i64;
        let ty1 = ((f.y + rc) / tile_m).floor().min(tiles_y as f32 - 1.0) as i64;
        for ty in ty0..=ty1 {
            for tx in tx0..=tx1 {
                bins[(ty as u32 * tiles_x + tx as u32) as usize].push(k as u32);
            }
        }
    }
    let nx = ps.nx as usize;
    let wpr = ps.nx / 4;
    let rows_per_band = TILE as usize * nx;
    out.par_chunks_mut(rows_per_band)
        .enumerate()
        .for_each(|(ty, band)| {
            for (r, row_bytes) in band.chunks_mut(nx).enumerate() {
                let row = ty as u32 * TILE + r as u32;
                for tx in 0..tiles_x {
                    let bin = &bins[(ty as u32 * tiles_x + tx) as usize];
                    for wx in 0..TILE / 4 {
                        let word_col = tx * (TILE / 4) + wx;
                        if word_col >= wpr {
                            break;
                        }
                        let packed = if bin.is_empty() {
                            0
                        } else {
                            plume_raster_word(ps, fils, bin.iter().copied(), row * wpr + word_col)
                        };
                        let c0 = word_col as usize * 4;
                        row_bytes[c0..c0 + 4].copy_from_slice(&packed.to_le_bytes());
                    }
                }
            }
        });
}

/// The CPU generator's state between steps (filaments and current wind).
pub struct CpuPlume<'m> {
    pub model: &'m PlumeModel,
    pub filaments: Vec<Filament>,
    /// Per node `(u, v, psi_even, psi_odd)`, as the GPU's `wind_cur`.
    pub wind_cur: Vec<[f32; 4]>,
    pub step: u32,
}

impl<'m> CpuPlume<'m> {
    pub fn new(model: &'m PlumeModel) -> Self {
        CpuPlume {
            model,
            filaments: vec![Filament::default(); model.stat.n_slots as usize],
            wind_cur: vec![[0.0; 4]; model.wind_nodes()],
            step: 0,
        }
    }

    /// Advances one step: wind, then filaments (the GPU's dispatch order).
    /// Returns the step's parameters (the caller rasterises if `record`).
    pub fn advance(&mut self) -> PlumeStep {
        let m = self.model;
        let st = m.step_params(self.step);
        advance_wind(m, &st, &mut self.wind_cur);
        let wind = &self.wind_cur;
        for (i, f) in self.filaments.iter_mut().enumerate() {
            *f = plume_filaments(&m.stat, &st, wind, f, i as u32);
        }
        self.step += 1;
        st
    }
}

/// Generates the whole scenario on the CPU with the model's kind
/// (filaments, or the field model of `plume::field`). `progress(frames_done)`
/// is called after each recorded frame.
pub fn generate(model: &PlumeModel, progress: impl FnMut(u32)) -> Scenario {
    if model.field.is_some() {
        super::field::generate(model, progress)
    } else {
        generate_filaments(model, progress)
    }
}

/// The filament model's CPU generator.
pub fn generate_filaments(model: &PlumeModel, mut progress: impl FnMut(u32)) -> Scenario {
    let cells = model.cells_per_frame();
    let nodes = model.wind_nodes();
    let frames = model.frames() as usize;
    let mut conc = super::scenario::huge_filled(cells * frames, 0u8);
    let mut wind = super::scenario::huge_filled(nodes * frames, [0f32; 2]);
    let mut sim = CpuPlume::new(model);
    for _ in 0..model.total_steps() {
        let st = sim.advance();
        if st.record == 1 {
            let f = st.frame as usize;
            for (dst, src) in wind[f * nodes..(f + 1) * nodes]
                .iter_mut()
                .zip(&sim.wind_cur)
            {
                *dst = [src[0], src[1]];
            }
            plume_raster(
                &model.stat,
                &sim.filaments,
                &mut conc[f * cells..(f + 1) * cells],
            );
            progress(st.frame + 1);
        }
    }
    Scenario {
        info: model.info("cpu"),
        conc,
        wind,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Preset;

    /// The eddy field is divergence-free on the grid's central-difference
    /// stencil (interior nodes), while it is far from zero and varies.
    #[test]
    fn eddy_velocity_is_divergence_free() {
        let mut p = Preset::builtin(crate::config::PresetKind::High)
            .unwrap()
            .plume;
        // eddies only: no mean wind, gusts, meander or shear
        p.wind_mean = 0.0;
        p.gust_sigma = 0.0;
        p.meander_sigma = 0.0;
        p.shear_sigma = 0.0;
        p.frames = 10;
        let m = PlumeModel::from_params("high", &p, 3);
        let mut sim = CpuPlume::new(&m);
        let (nx, ny) = (m.stat.wnx as usize, m.stat.wny as usize);
        let (mut div2, mut grad2, mut vel2) = (0f64, 0f64, 0f64);
        for _ in 0..200 {
            sim.advance();
            let w = &sim.wind_cur;
            let at = |i: usize, j: usize| w[j * nx + i];
            for j in 2..ny - 2 {
                for i in 2..nx - 2 {
                    let du = (at(i + 1, j)[0] - at(i - 1, j)[0]) as f64;
                    let dv = (at(i, j + 1)[1] - at(i, j - 1)[1]) as f64;
                    div2 += (du + dv) * (du + dv);
                    grad2 += du * du + dv * dv;
                    vel2 += (at(i, j)[0] as f64).powi(2);
                }
            }
        }
        let n = (200 * (nx - 4) * (ny - 4)) as f64;
        let (div, grad, vel) = ((div2 / n).sqrt(), (grad2 / n).sqrt(), (vel2 / n).sqrt());
        assert!(
            (vel - p.eddy_sigma as f64).abs() < 0.15 * p.eddy_sigma as f64,
            "eddy velocity std {vel}, want {}",
            p.eddy_sigma
        );
        assert!(div < 1e-5 * grad, "divergence {div} vs gradients {grad}");
    }
}
