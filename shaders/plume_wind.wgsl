// plume_wind: the wind grid at this step, one invocation per grid node:
// mean wind + advected coloured-noise inflow + a divergence-free eddy
// velocity, the curl of a stream function psi carried per node (an OU
// process). psi is double-buffered by step parity: step s reads every
// node's psi from the component written at step s - 1 (z at odd s, w at even
// s) and writes this node's new psi into the other, so no invocation reads a
// value written in the same dispatch. psi is stored pre-divided by 2 wdx.
// Twin: plume::cpu::plume_wind.

fn psi_read(i: u32, j: u32, even: bool) -> f32 {
    let c = wind_cur[j * ps.wnx + i];
    if (even) {
        return c.w;
    }
    return c.z;
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn plume_wind(@builtin(global_invocation_id) gid: vec3<u32>) {
    let n = gid.x;
    let nodes = ps.wnx * ps.wny;
    if (n >= nodes) {
        return;
    }
    let ix = n % ps.wnx;
    let iy = n / ps.wnx;
    let q = f32(st.step) + f32(ps.wnx - 1u - ix) * ps.lag_per_node;
    let qf = floor(q);
    let i0 = min(u32(qf), ps.ou_len - 2u);
    let t = q - qf;
    let g = ou[i0] * (1.0 - t) + ou[i0 + 1u] * t;
    let even = (st.step % 2u) == 0u;
    let xm = select(ix - 1u, 0u, ix == 0u);
    let xp = min(ix + 1u, ps.wnx - 1u);
    let ym = select(iy - 1u, 0u, iy == 0u);
    let yp = min(iy + 1u, ps.wny - 1u);
    let ex = psi_read(ix, yp, even) - psi_read(ix, ym, even);
    let ey = psi_read(xm, iy, even) - psi_read(xp, iy, even);
    let psi_new = ps.eddy_a * psi_read(ix, iy, even)
        + ps.eddy_b * rand_normal_approx(ps.key, n, st.step, P_EDDY_X);
    let u = ps.wind_mean + ps.gust_sigma * g.x + ex;
    let v = ps.meander_sigma * g.y + ps.shear_sigma * g.z * shear_rows[iy] + ey;
    wind_cur[n].x = u;
    wind_cur[n].y = v;
    if (even) {
        wind_cur[n].z = psi_new;
    } else {
        wind_cur[n].w = psi_new;
    }
    if (st.record == 1u) {
        wind_frames[st.frame * nodes + n] = vec2<f32>(u, v);
    }
}
