// plume_filaments: release, advect, disperse and grow each filament slot,
// one invocation per slot. Twin: plume::cpu::plume_filaments.

fn filament_derive(x: f32, y: f32, r2: f32, amp_in: f32) -> Filament {
    var f: Filament;
    f.x = x;
    f.y = y;
    f.r2 = r2;
    f.amp = amp_in;
    f.neg_inv_r2 = -1.0 / r2;
    f.rc2 = 0.0;
    if (amp_in > ps.cutoff) {
        f.rc2 = r2 * log(amp_in / ps.cutoff);
    }
    f._pad0 = 0.0;
    f._pad1 = 0.0;
    return f;
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn plume_filaments(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= ps.n_slots) {
        return;
    }
    let puff = i / ps.fil_per_puff;
    if (st.release == 1u && puff == st.release_slot) {
        let x = ps.src_x + ps.init_spread * rand_normal_approx(ps.key, i, st.step, P_FIL_INIT_X);
        let y = ps.src_y + ps.init_spread * rand_normal_approx(ps.key, i, st.step, P_FIL_INIT_Y);
        filaments[i] = filament_derive(x, y, ps.r0_sq, ps.peak0);
        return;
    }
    let f = filaments[i];
    if (f.amp <= 0.0) {
        return;
    }
    let w = wind_sample(f.x, f.y);
    let x = f.x + w.x * ps.dt + ps.walk_sigma * rand_normal_approx(ps.key, i, st.step, P_FIL_WALK_X);
    let y = f.y + w.y * ps.dt + ps.walk_sigma * rand_normal_approx(ps.key, i, st.step, P_FIL_WALK_Y);
    let r2 = f.r2 + ps.growth_dt;
    let q = ps.r0_sq / r2;
    var amp = ps.peak0 * q * sqrt(q);
    if (x > ps.kill_x || x < ps.wx0 || y < ps.kill_y_lo || y > ps.kill_y_hi || amp <= ps.cutoff) {
        amp = 0.0;
    }
    filaments[i] = filament_derive(x, y, r2, amp);
}
