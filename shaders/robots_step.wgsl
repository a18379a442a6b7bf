// robots_step: advances the robots of workgroups [dp.wg0, dp.wg_end) of
// one page by steps [dp.k0, dp.k1): sensors, CTRNN, cost accumulators,
// kinematics, random toroid. One invocation per robot slot; each step of
// its loop is the CPU twin robot::Lanes::robots_step
// (src/robot/cpu.rs). The CTRNN (load_weights, w_*, ctrnn_*) is
// generated from Rust (gpu::shaders::ctrnn_wgsl), unrolled, in one of two
// variants: weights in private memory or in workgroup memory.

// The u8 reading of frame k at (x, y) of the scenario whose frames start at
// word `base` of the page; 0 outside the plume area.
fn conc_lookup(base: u32, k: u32, x: f32, y: f32) -> u32 {
    if (x >= 0.0 && y >= 0.0 && x < rs.area && y < rs.area) {
        let cx = min(u32(x / rs.cell), rs.nx - 1u);
        let cy = min(u32(y / rs.cell), rs.ny - 1u);
        let idx = k * (rs.nx * rs.ny) + cy * rs.nx + cx;
        return (page[base + (idx >> 2u)] >> (8u * (idx & 3u))) & 0xffu;
    }
    return 0u;
}

// Wind node n (frame-major) of the scenario whose wind starts at word `base`.
fn wind_node(base: u32, n: u32) -> vec2<f32> {
    let i = base + 2u * n;
    return vec2<f32>(bitcast<f32>(page[i]), bitcast<f32>(page[i + 1u]));
}

// Bilinear wind at (x, y) in frame k (common/wind.wgsl).
fn wind_at(base: u32, k: u32, x: f32, y: f32) -> vec2<f32> {
    let c = wind_cell(x, y, rs.wx0, rs.wy0, rs.wdx, rs.wnx, rs.wny);
    let n = k * (rs.wnx * rs.wny) + c.n;
    return wind_mix(c, wind_node(base, n), wind_node(base, n + 1u), wind_node(base, n + rs.wnx),
        wind_node(base, n + rs.wnx + 1u));
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn robots_step(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    // a 2-D grid where the workgroups exceed one dimension's limit
    let wg = dp.wg0 + wid.y * nwg.x + wid.x;
    if (wg >= dp.wg_end) {
        return;
    }
    let r = wg * WORKGROUP_SIZE + lid;
    let m = plan[dp.meta0 + r];
    let empty = m == NO_ROBOT;
    // every invocation of the workgroup takes part in staging the weights
    load_weights(wg, lid, select(m & ROW_MASK, 0u, empty));
    if (empty) {
        return;
    }
    let slot = dp.slots[m >> ROW_BITS];
    let src_x = slot.src_x;
    let src_y = slot.src_y;
    var st = robots[r];
    ctrnn_load(st.h);
    let lo = -rs.border;
    let hi = rs.area + rs.border;
    let span = hi - lo;
    for (var i = 0u; i < CHUNK_STEPS; i = i + 1u) {
        let k = dp.k0 + i;
        if (k >= dp.k1) {
            break;
        }
        // 1. sense
        let raw = conc_lookup(slot.conc_base, k, st.x, st.y);
        let rd = select(0u, raw, raw >= rs.thr);
        st.c_sum = st.c_sum + rd;
        let c = f32(rd);
        let u = wind_at(slot.wind_base, k, st.x, st.y);
        let ux = -u.x;
        let uy = -u.y;
        let cf = max(rs.cf_alpha * st.cf + (1.0 - rs.cf_alpha) * c, rs.cf_floor);
        st.cf = cf;
        let s0 = (c - cf) / cf;
        let s1 = 2.0 * cf / rs.c_max - 1.0;
        let dotp = st.hx * ux + st.hy * uy;
        let cr = st.hx * uy - st.hy * ux;
        let s2 = 2.0 * atan2_approx(abs(cr), dotp) / PI_F - 1.0;
        let s3 = 2.0 * atan2_approx(abs(dotp), cr) / PI_F - 1.0;
        // 2. CTRNN
        let o = ctrnn_step(s0, s1, s2, s3);
        // 3. accumulate
        let dx = st.x - src_x;
        let dy = st.y - src_y;
        let q = select(0u, 1u, dx * dx + dy * dy <= rs.near_r2);
        let o4 = select(0u, 1u, o.w >= 0.0);
        st.n[q * 2u + o4] = st.n[q * 2u + o4] + 1u;
        st.passed = st.passed | q;
        // 4. act
        let v = (o.z + 1.0) * 0.5 * rs.v_max;
        let wr = (o.y - o.x) * 0.5 * rs.psi_dot_max;
        st.x = st.x + v * st.hx * rs.dt;
        st.y = st.y + v * st.hy * rs.dt;
        let cs = sincos_small(wr * rs.dt);
        let nhx = st.hx * cs.x - st.hy * cs.y;
        let nhy = st.hx * cs.y + st.hy * cs.x;
        let f = (3.0 - (nhx * nhx + nhy * nhy)) * 0.5;
        st.hx = nhx * f;
        st.hy = nhy * f;
        // 5. random toroid
        if (st.y > hi || st.y < lo) {
            st.y = st.y + select(span, -span, st.y > hi);
            st.x = lo + span * rand_uniform(st.key, st.entity, k, P_TOROID_X);
        }
        if (st.x > hi || st.x < lo) {
            st.x = st.x + select(span, -span, st.x > hi);
            st.y = lo + span * rand_uniform(st.key, st.entity, k, P_TOROID_Y);
        }
    }
    st.h = ctrnn_state();
    robots[r] = st;
}
