// plume_raster: concentration of 4 consecutive cells (one packed u32 word),
// one invocation per word. Sums live filaments in slot order, rounds to u8.
// Twin: plume::cpu::plume_raster.

@compute @workgroup_size(WORKGROUP_SIZE)
fn plume_raster(@builtin(global_invocation_id) gid: vec3<u32>) {
    let w = gid.x;
    let wpr = ps.nx / 4u;
    let words = wpr * ps.ny;
    if (w >= words || st.record == 0u) {
        return;
    }
    let row = w / wpr;
    let col = (w % wpr) * 4u;
    let cy = (f32(row) + 0.5) * ps.cell;
    var c = vec4<f32>(0.0, 0.0, 0.0, 0.0);
    let cx = (vec4<f32>(f32(col), f32(col + 1u), f32(col + 2u), f32(col + 3u)) + 0.5) * ps.cell;
    for (var k = 0u; k < ps.n_slots; k = k + 1u) {
        let f = filaments[k];
        if (f.rc2 <= 0.0) {
            continue;
        }
        let dy = cy - f.y;
        let dy2 = dy * dy;
        if (dy2 > f.rc2) {
            continue;
        }
        for (var j = 0u; j < 4u; j = j + 1u) {
            let dx = cx[j] - f.x;
            let d2 = dx * dx + dy2;
            if (d2 <= f.rc2) {
                c[j] = c[j] + f.amp * exp(d2 * f.neg_inv_r2);
            }
        }
    }
    var packed = 0u;
    for (var j = 0u; j < 4u; j = j + 1u) {
        let q = u32(min(floor(c[j] + 0.5), 255.0));
        packed = packed | (q << (8u * j));
    }
    conc_frames[st.frame * words + w] = packed;
}
