// Structs and bindings of the robot kernel. Twin of the Pod structs in
// src/robot/robots_step.rs; a test checks sizes and offsets with naga.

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

struct RobotChunk {
    k0: u32,
    k1: u32,
    robot0: u32,
    count: u32,
    src_x: f32,
    src_y: f32,
    _pad0: u32,
    _pad1: u32,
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
@group(0) @binding(1) var<uniform> ch: RobotChunk;
@group(0) @binding(2) var<storage, read> genomes: array<f32>;
@group(0) @binding(3) var<storage, read_write> robots: array<RobotState>;
@group(0) @binding(4) var<storage, read> conc: array<u32>;
@group(0) @binding(5) var<storage, read> wind: array<vec2<f32>>;
