// The field plume model's kernels: a concentration field on the cell grid
// over the whole world, advected by the wind, diffused, decaying, fed by
// Gaussian releases at the source. Twins: plume::field::<same name> (the
// same expressions in the same order). Group 0 is the plume kernels' group
// (common/plume_types.wgsl: ps, st, wind_cur, conc_frames); group 1 below.
// Per step: field_velocity, field_release (release steps), `substeps` x
// field_step (cur -> nxt, the driver swaps the two), field_record
// (recorded steps).

struct FieldStatic {
    fnx: u32,
    fny: u32,
    off: u32,
    n_stamp: u32,
    closed: u32,
    substeps: u32,
    scheme: u32,
    _pad1: u32,
    cell: f32,
    fx0: f32,
    fy0: f32,
    hoc: f32,
    kx: f32,
    ky: f32,
    decay: f32,
    speed_cap: f32,
}

struct StampEntry {
    idx: u32,
    amount: f32,
}

@group(1) @binding(0) var<uniform> fs: FieldStatic;
@group(1) @binding(1) var<storage, read> stamp: array<StampEntry>;
@group(1) @binding(2) var<storage, read_write> vel: array<vec2<f32>>;
@group(1) @binding(3) var<storage, read_write> cur: array<f32>;
@group(1) @binding(4) var<storage, read_write> nxt: array<f32>;

// The wind at each cell centre, scaled so that |u| + |v| <= speed_cap.
@compute @workgroup_size(WORKGROUP_SIZE)
fn field_velocity(@builtin(global_invocation_id) gid: vec3<u32>) {
    let n = gid.x;
    if (n >= fs.fnx * fs.fny) {
        return;
    }
    let i = n % fs.fnx;
    let j = n / fs.fnx;
    let x = fs.fx0 + (f32(i) + 0.5) * fs.cell;
    let y = fs.fy0 + (f32(j) + 0.5) * fs.cell;
    let w = wind_sample(x, y);
    let s = abs(w.x) + abs(w.y);
    var out = w;
    if (s > fs.speed_cap) {
        let k = fs.speed_cap / s;
        out = vec2<f32>(w.x * k, w.y * k);
    }
    vel[n] = out;
}

// Adds the release stamp (dispatched on release steps only).
@compute @workgroup_size(WORKGROUP_SIZE)
fn field_release(@builtin(global_invocation_id) gid: vec3<u32>) {
    let k = gid.x;
    if (k >= fs.n_stamp) {
        return;
    }
    let e = stamp[k];
    cur[e.idx] = cur[e.idx] + e.amount;
}

// Values below FIELD_FLUSH (generated from plume::field::FIELD_FLUSH) are
// set to zero after each sub-step.
fn flush(v: f32) -> f32 {
    return select(v, 0.0, v < FIELD_FLUSH);
}

// ---- donor-cell upwind (scheme 0) ----

fn field_update(c0: f32, cw: f32, ce: f32, cs: f32, cn: f32, inw: f32, ine: f32, ins: f32, inn: f32, out: f32) -> f32 {
    let adv = (inw * cw + ine * ce) + (ins * cs + inn * cn) - out * c0;
    let dif = fs.kx * ((cw + ce) - 2.0 * c0) + fs.ky * ((cs + cn) - 2.0 * c0);
    return flush(max(c0 + fs.hoc * adv + dif, 0.0) * fs.decay);
}

fn upwind_step(n: u32) -> f32 {
    let nx = fs.fnx;
    let ny = fs.fny;
    let i = n % nx;
    let j = n / nx;
    let c0 = cur[n];
    let v0 = vel[n];
    let closed = fs.closed == 1u;
    let ghost = select(0.0, c0, closed);
    var cw = ghost;
    var inw = 0.0;
    if (i > 0u) {
        cw = cur[n - 1u];
        inw = max(vel[n - 1u].x, 0.0);
    }
    var ce = ghost;
    var ine = 0.0;
    if (i + 1u < nx) {
        ce = cur[n + 1u];
        ine = max(-vel[n + 1u].x, 0.0);
    }
    var cs = ghost;
    var ins = 0.0;
    if (j > 0u) {
        cs = cur[n - nx];
        ins = max(vel[n - nx].y, 0.0);
    }
    var cn = ghost;
    var inn = 0.0;
    if (j + 1u < ny) {
        cn = cur[n + nx];
        inn = max(-vel[n + nx].y, 0.0);
    }
    var ox = abs(v0.x);
    var oy = abs(v0.y);
    if (closed) {
        if ((i == 0u && v0.x < 0.0) || (i + 1u == nx && v0.x > 0.0)) {
            ox = 0.0;
        }
        if ((j == 0u && v0.y < 0.0) || (j + 1u == ny && v0.y > 0.0)) {
            oy = 0.0;
        }
    }
    return field_update(c0, cw, ce, cs, cn, inw, ine, ins, inn, ox + oy);
}

// ---- MC-limited second order (scheme 1) ----

fn mc_slope(cm: f32, c0: f32, cp: f32) -> f32 {
    let a = c0 - cm;
    let b = cp - c0;
    var s = min(min(2.0 * abs(a), 0.5 * abs(cp - cm)), 2.0 * abs(b));
    s = select(0.0, s, a * b > 0.0);
    return select(-s, s, a > 0.0);
}

fn mc_flux(cll: f32, cl: f32, cr: f32, crr: f32, ul: f32, ur: f32) -> f32 {
    let sl = mc_slope(cll, cl, cr);
    let sr = mc_slope(cl, cr, crr);
    let a = ul * (cl + 0.5 * (1.0 - fs.hoc * ul) * sl);
    let b = ur * (cr - 0.5 * (1.0 + fs.hoc * ur) * sr);
    let ta = select(0.0, a, ul > 0.0);
    let tb = select(0.0, b, ur < 0.0);
    return (ta + tb) * fs.hoc;
}

fn mc_inside(i: i32, j: i32) -> bool {
    return i >= 0 && j >= 0 && i < i32(fs.fnx) && j < i32(fs.fny);
}

// A cell's value; outside the world a ghost: 0 (outflow) or the nearest
// edge cell's value (closed).
fn mc_val(i: i32, j: i32) -> f32 {
    let nx = i32(fs.fnx);
    if (mc_inside(i, j)) {
        return cur[u32(j * nx + i)];
    }
    if (fs.closed == 1u) {
        return cur[u32(clamp(j, 0, i32(fs.fny) - 1) * nx + clamp(i, 0, nx - 1))];
    }
    return 0.0;
}

// A cell's velocity; none outside the world.
fn mc_vel(i: i32, j: i32) -> vec2<f32> {
    if (mc_inside(i, j)) {
        return vel[u32(j * i32(fs.fnx) + i)];
    }
    return vec2<f32>(0.0, 0.0);
}

fn mc_face_x(f: i32, j: i32) -> f32 {
    if (fs.closed == 1u && (f == 0 || f == i32(fs.fnx))) {
        return 0.0;
    }
    return mc_flux(mc_val(f - 2, j), mc_val(f - 1, j), mc_val(f, j), mc_val(f + 1, j), mc_vel(f - 1, j).x, mc_vel(f, j).x);
}

fn mc_face_y(i: i32, f: i32) -> f32 {
    if (fs.closed == 1u && (f == 0 || f == i32(fs.fny))) {
        return 0.0;
    }
    return mc_flux(mc_val(i, f - 2), mc_val(i, f - 1), mc_val(i, f), mc_val(i, f + 1), mc_vel(i, f - 1).y, mc_vel(i, f).y);
}

fn mc_update(c0: f32, fw: f32, fe: f32, fsouth: f32, fnorth: f32, cw: f32, ce: f32, cs: f32, cn: f32) -> f32 {
    let adv = (fw - fe) + (fsouth - fnorth);
    let dif = fs.kx * ((cw + ce) - 2.0 * c0) + fs.ky * ((cs + cn) - 2.0 * c0);
    return flush(max(c0 + adv + dif, 0.0) * fs.decay);
}

fn mc_step(n: u32) -> f32 {
    let i = i32(n % fs.fnx);
    let j = i32(n / fs.fnx);
    let c0 = cur[n];
    let g = select(0.0, c0, fs.closed == 1u);
    var cw = g;
    if (i > 0) {
        cw = cur[n - 1u];
    }
    var ce = g;
    if (i + 1 < i32(fs.fnx)) {
        ce = cur[n + 1u];
    }
    var cs = g;
    if (j > 0) {
        cs = cur[n - fs.fnx];
    }
    var cn = g;
    if (j + 1 < i32(fs.fny)) {
        cn = cur[n + fs.fnx];
    }
    return mc_update(c0, mc_face_x(i, j), mc_face_x(i + 1, j), mc_face_y(i, j), mc_face_y(i, j + 1), cw, ce, cs, cn);
}

// One sub-step: cur -> nxt.
@compute @workgroup_size(WORKGROUP_SIZE)
fn field_step(@builtin(global_invocation_id) gid: vec3<u32>) {
    let n = gid.x;
    if (n >= fs.fnx * fs.fny) {
        return;
    }
    if (fs.scheme == 1u) {
        nxt[n] = mc_step(n);
    } else {
        nxt[n] = upwind_step(n);
    }
}

// The plume-area cells of the field rounded to u8, 4 per word.
@compute @workgroup_size(WORKGROUP_SIZE)
fn field_record(@builtin(global_invocation_id) gid: vec3<u32>) {
    let w = gid.x;
    let wpr = ps.nx / 4u;
    let words = wpr * ps.ny;
    if (w >= words) {
        return;
    }
    let row = w / wpr;
    let col = (w % wpr) * 4u;
    let base = (row + fs.off) * fs.fnx + col + fs.off;
    var packed = 0u;
    for (var k = 0u; k < 4u; k = k + 1u) {
        let q = u32(min(floor(max(cur[base + k], 0.0) + 0.5), 255.0));
        packed = packed | (q << (8u * k));
    }
    conc_frames[st.frame * words + w] = packed;
}
