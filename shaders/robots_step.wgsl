// robots_step: advances robots [robot0, robot0 + count) of one scenario by
// steps [k0, k1): sensors, CTRNN, cost accumulators, kinematics, random
// toroid. One invocation per robot; each step of its loop is the CPU twin
// robot::Lanes::robots_step (src/robot/robots_step.rs).

fn conc_lookup(k: u32, x: f32, y: f32) -> u32 {
    if (x >= 0.0 && y >= 0.0 && x < rs.area && y < rs.area) {
        let cx = min(u32(x / rs.cell), rs.nx - 1u);
        let cy = min(u32(y / rs.cell), rs.ny - 1u);
        let idx = k * (rs.nx * rs.ny) + cy * rs.nx + cx;
        return (conc[idx >> 2u] >> (8u * (idx & 3u))) & 0xffu;
    }
    return 0u;
}

// Bilinear wind at (x, y) in frame k (common/wind.wgsl).
fn wind_at(k: u32, x: f32, y: f32) -> vec2<f32> {
    let c = wind_cell(x, y, rs.wx0, rs.wy0, rs.wdx, rs.wnx, rs.wny);
    let n = k * (rs.wnx * rs.wny) + c.n;
    return wind_mix(c, wind[n], wind[n + 1u], wind[n + rs.wnx], wind[n + rs.wnx + 1u]);
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn robots_step(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x >= ch.count) {
        return;
    }
    let r = ch.robot0 + gid.x;
    var st = robots[r];
    let g0 = st.genome * N_GENES;
    var h: array<f32, N_HID>;
    var a: array<f32, N_HID>;
    for (var j = 0u; j < N_HID; j = j + 1u) {
        h[j] = st.h[j];
        a[j] = tanh_approx(h[j] + genomes[g0 + G_THETA_H + j]);
    }
    let lo = -rs.border;
    let hi = rs.area + rs.border;
    let span = hi - lo;
    for (var k = ch.k0; k < ch.k1; k = k + 1u) {
        // 1. sense
        let raw = conc_lookup(k, st.x, st.y);
        let rd = select(0u, raw, raw >= rs.thr);
        st.c_sum = st.c_sum + rd;
        let c = f32(rd);
        let u = wind_at(k, st.x, st.y);
        let ux = -u.x;
        let uy = -u.y;
        let cf = max(rs.cf_alpha * st.cf + (1.0 - rs.cf_alpha) * c, rs.cf_floor);
        st.cf = cf;
        var s: array<f32, N_IN>;
        s[0] = (c - cf) / cf;
        s[1] = 2.0 * cf / rs.c_max - 1.0;
        let dotp = st.hx * ux + st.hy * uy;
        let cr = st.hx * uy - st.hy * ux;
        s[2] = 2.0 * atan2_approx(abs(cr), dotp) / PI_F - 1.0;
        s[3] = 2.0 * atan2_approx(abs(dotp), cr) / PI_F - 1.0;
        // 2. CTRNN
        var acc: array<f32, N_HID>;
        for (var i = 0u; i < N_HID; i = i + 1u) {
            acc[i] = -h[i];
        }
        for (var j = 0u; j < N_HID; j = j + 1u) {
            let aj = a[j];
            for (var i = 0u; i < N_HID; i = i + 1u) {
                acc[i] = acc[i] + genomes[g0 + G_W_HH + j * N_HID + i] * aj;
            }
        }
        for (var kk = 0u; kk < N_IN; kk = kk + 1u) {
            let sk = s[kk];
            for (var i = 0u; i < N_HID; i = i + 1u) {
                acc[i] = acc[i] + genomes[g0 + G_W_IN + kk * N_HID + i] * sk;
            }
        }
        for (var i = 0u; i < N_HID; i = i + 1u) {
            h[i] = h[i] + (rs.dt * genomes[g0 + G_INV_TAU + i]) * acc[i];
            a[i] = tanh_approx(h[i] + genomes[g0 + G_THETA_H + i]);
        }
        var o: array<f32, N_OUT>;
        for (var i = 0u; i < N_OUT; i = i + 1u) {
            var z = genomes[g0 + G_THETA_O + i];
            for (var j = 0u; j < N_HID; j = j + 1u) {
                z = z + genomes[g0 + G_W_HO + j * N_OUT + i] * a[j];
            }
            o[i] = tanh_approx(z);
        }
        // 3. accumulate
        let dx = st.x - ch.src_x;
        let dy = st.y - ch.src_y;
        let q = select(0u, 1u, dx * dx + dy * dy <= rs.near_r2);
        let o4 = select(0u, 1u, o[3] >= 0.0);
        st.n[q * 2u + o4] = st.n[q * 2u + o4] + 1u;
        st.passed = st.passed | q;
        // 4. act
        let v = (o[2] + 1.0) * 0.5 * rs.v_max;
        let wr = (o[1] - o[0]) * 0.5 * rs.psi_dot_max;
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
    for (var j = 0u; j < N_HID; j = j + 1u) {
        st.h[j] = h[j];
    }
    robots[r] = st;
}
