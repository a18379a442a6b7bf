// Structs and bindings shared by the plume kernels. Twin of the Pod structs
// in src/plume/mod.rs; a test checks sizes and offsets with naga.

struct PlumeStatic {
    key: u32,
    nx: u32,
    ny: u32,
    wnx: u32,
    wny: u32,
    n_slots: u32,
    fil_per_puff: u32,
    ou_len: u32,
    cell: f32,
    dt: f32,
    wx0: f32,
    wy0: f32,
    wdx: f32,
    wind_mean: f32,
    gust_sigma: f32,
    meander_sigma: f32,
    shear_sigma: f32,
    lag_per_node: f32,
    src_x: f32,
    src_y: f32,
    r0_sq: f32,
    growth_dt: f32,
    walk_sigma: f32,
    init_spread: f32,
    peak0: f32,
    cutoff: f32,
    kill_x: f32,
    kill_y_lo: f32,
    kill_y_hi: f32,
    area: f32,
    eddy_a: f32,
    eddy_b: f32,
}

struct PlumeStep {
    step: u32,
    record: u32,
    frame: u32,
    release: u32,
    release_slot: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

struct Filament {
    x: f32,
    y: f32,
    r2: f32,
    amp: f32,
    rc2: f32,
    neg_inv_r2: f32,
    _pad0: f32,
    _pad1: f32,
}

@group(0) @binding(0) var<uniform> ps: PlumeStatic;
@group(0) @binding(1) var<uniform> st: PlumeStep;
@group(0) @binding(2) var<storage, read> ou: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> shear_rows: array<f32>;
@group(0) @binding(4) var<storage, read_write> wind_cur: array<vec4<f32>>; // (u, v, eddy_u, eddy_v)
@group(0) @binding(5) var<storage, read_write> wind_frames: array<vec2<f32>>;
@group(0) @binding(6) var<storage, read_write> filaments: array<Filament>;
@group(0) @binding(7) var<storage, read_write> conc_frames: array<u32>;

// Bilinear wind at (x, y) from the current step's grid (common/wind.wgsl).
fn wind_sample(x: f32, y: f32) -> vec2<f32> {
    let c = wind_cell(x, y, ps.wx0, ps.wy0, ps.wdx, ps.wnx, ps.wny);
    let n = c.n;
    return wind_mix(c, wind_cur[n].xy, wind_cur[n + 1u].xy, wind_cur[n + ps.wnx].xy, wind_cur[n + ps.wnx + 1u].xy);
}
