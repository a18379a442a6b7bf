// plume_wind: the wind grid at this step, one invocation per grid node:
// mean wind + advected coloured-noise inflow + the node's eddy (OU state).
// Twin: plume::cpu::plume_wind.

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
    let prev = wind_cur[n];
    let ex = ps.eddy_a * prev.z + ps.eddy_b * rand_normal_approx(ps.key, n, st.step, P_EDDY_X);
    let ey = ps.eddy_a * prev.w + ps.eddy_b * rand_normal_approx(ps.key, n, st.step, P_EDDY_Y);
    let u = ps.wind_mean + ps.gust_sigma * g.x + ex;
    let v = ps.meander_sigma * g.y + ps.shear_sigma * g.z * shear_rows[iy] + ey;
    let w = vec2<f32>(u, v);
    wind_cur[n] = vec4<f32>(u, v, ex, ey);
    if (st.record == 1u) {
        wind_frames[st.frame * nodes + n] = w;
    }
}
