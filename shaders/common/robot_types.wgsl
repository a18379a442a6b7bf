// Structs and bindings of the robot kernel. Twin of the Pod structs in
// src/robot/types.rs; a test checks sizes and offsets with naga.

struct RobotStatic {
    thr: u32,
    nx: u32,
    ny: u32,
    wnx: u32,
    wny: u32,
    cell: f32,
    area: f32,
    border: f32,
    dt: f32,
    wx0: f32,
    wy0: f32,
    wdx: f32,
    v_max: f32,
    psi_dot_max: f32,
    cf_alpha: f32,
    c_max: f32,
    near_r2: f32,
    cf_floor: f32,
    _pad0: u32,
    _pad1: u32,
}

// Where one scenario of a page lies in the page buffer, and its source.
struct ScenarioSlot {
    @align(16) src_x: f32,
    src_y: f32,
    // first u32 word of its u8 frames (4 cells a word) in the page
    conc_base: u32,
    // first u32 word of its wind (2 words, the f32 bits of u and v, per node)
    wind_base: u32,
}

// One dispatch: steps [k0, k1) of workgroups [wg0, wg_end) of one page.
struct RobotDispatch {
    k0: u32,
    k1: u32,
    wg0: u32,
    wg_end: u32,
    // first word of the robots' entries in `plan`
    meta0: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
    slots: array<ScenarioSlot, PAGE_SCENARIOS>,
}

struct RobotState {
    x: f32,
    y: f32,
    hx: f32,
    hy: f32,
    cf: f32,
    c_sum: u32,
    genome: u32,
    passed: u32,
    n: vec4<u32>,
    h: array<f32, N_HID>,
    entity: u32,
    key: u32,
}

@group(0) @binding(0) var<uniform> rs: RobotStatic;
@group(0) @binding(1) var<uniform> dp: RobotDispatch;
// genome rows in workgroup order (N_GENES f32 each)
@group(0) @binding(2) var<storage, read> genomes: array<f32>;
// per workgroup (first row, rows); then per robot slot
// (scenario slot << ROW_BITS | row), or NO_ROBOT for an empty slot
@group(0) @binding(3) var<storage, read> plan: array<u32>;
@group(0) @binding(4) var<storage, read_write> robots: array<RobotState>;
// the page: the frames and wind of up to PAGE_SCENARIOS scenarios
@group(0) @binding(5) var<storage, read> page: array<u32>;
