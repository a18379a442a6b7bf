//! CPU twin of the wind kernel (`shaders/plume_wind.wgsl`), which every
//! plume model runs first in each step.

use super::{PlumeModel, PlumeStatic, PlumeStep};
use crate::rng::{self, purpose};

/// Twin of `plume_wind` for grid node `n`; `grid` is the wind grid as the
/// previous step left it, per node `(u, v, psi_even, psi_odd)`.
///
/// The eddy velocity is the curl of a stream function psi carried on the
/// grid nodes (an OU process per node), so it is divergence-free on the
/// grid's central-difference stencil: it stirs filaments without piling them
/// up. psi is double-buffered by step parity: step s reads every node's psi
/// from the component written at step s - 1 (z at odd s, w at even s; zero
/// at step 0) and writes the node's new psi into the other one, so nodes
/// never read a value written in the same step, on the GPU or here. psi is
/// stored pre-divided by 2 wdx, so (u_e, v_e) = (psi[j+1] - psi[j-1],
/// -(psi[i+1] - psi[i-1])), indices clamped at the grid's edge.
/// Returns the node's new value: (u, v) and the new psi in this step's
/// component; the other component is returned unchanged.
#[inline]
pub fn plume_wind(
    ps: &PlumeStatic,
    st: &PlumeStep,
    ou: &[[f32; 4]],
    shear_rows: &[f32],
    grid: &[[f32; 4]],
    n: u32,
) -> [f32; 4] {
    let ix = n % ps.wnx;
    let iy = n / ps.wnx;
    let q = st.step as f32 + (ps.wnx - 1 - ix) as f32 * ps.lag_per_node;
    let qf = q.floor();
    let i0 = (qf as u32).min(ps.ou_len - 2) as usize;
    let t = q - qf;
    let g: [f32; 3] = std::array::from_fn(|c| ou[i0][c] * (1.0 - t) + ou[i0 + 1][c] * t);
    // component written at this step (2 = z at even steps, 3 = w at odd) and the one read
    let even = st.step.is_multiple_of(2);
    let (wc, rc) = if even { (2, 3) } else { (3, 2) };
    let psi = |i: u32, j: u32| grid[(j * ps.wnx + i) as usize][rc];
    let (xm, xp) = (ix.saturating_sub(1), (ix + 1).min(ps.wnx - 1));
    let (ym, yp) = (iy.saturating_sub(1), (iy + 1).min(ps.wny - 1));
    let ex = psi(ix, yp) - psi(ix, ym);
    let ey = psi(xm, iy) - psi(xp, iy);
    let own = grid[n as usize];
    let psi_new =
        ps.eddy_a * own[rc] + ps.eddy_b * rng::normal_approx(ps.key, n, st.step, purpose::EDDY_X);
    let u = ps.wind_mean + ps.gust_sigma * g[0] + ex;
    let v = ps.meander_sigma * g[1] + ps.shear_sigma * g[2] * shear_rows[iy as usize] + ey;
    let mut out = [u, v, own[2], own[3]];
    out[wc] = psi_new;
    out
}

/// Runs `plume_wind` for every node of the wind grid at step `st`. In
/// place is exact: node n reads only the components no node writes this step.
pub fn advance_wind(m: &PlumeModel, st: &PlumeStep, wind_cur: &mut [[f32; 4]]) {
    for n in 0..wind_cur.len() {
        wind_cur[n] = plume_wind(&m.stat, st, &m.ou, &m.shear_rows, wind_cur, n as u32);
    }
}
