//! The shader registry: every WGSL source compiled into the binary, the
//! constants WGSL shares with Rust, and the assembly of every kernel.
//!
//! Nothing shared is written twice: array lengths, genome offsets, the
//! workgroup size and the RNG purpose tags reach WGSL only through
//! [`constants`], generated from their Rust definitions (`ctrnn`, `rng`,
//! [`WORKGROUP_SIZE`], `fastmath`'s pi constants); a test fails when one of them appears as a literal in
//! a `.wgsl` file. The registry depends only on those leaf modules, so the
//! kernel drivers (`plume::gpu`, `robot::robots_step`) use it without an
//! import circle.
//!
//! Every kernel is `constants() + common parts + its own file`:
//! | kernel | parts | CPU twin |
//! |---|---|---|
//! | `plume_wind`, `plume_filaments`, `plume_raster` | rng, wind, plume_types | `plume::cpu::<same name>` |
//! | `field_velocity`, `field_release`, `field_step`, `field_record` | rng, wind, plume_types | `plume::field::<same name>` |
//! | `robots_step` | rng, math, wind, robot_types | `robot::Lanes::robots_step` |
//! | `rng_test` | rng | `rng::rand_u32` and friends |

use crate::{ctrnn, fastmath, rng};
// (and crate::config::FIELD_FLUSH, a leaf constant)

/// Workgroup size of every kernel (WGSL: `WORKGROUP_SIZE`).
pub const WORKGROUP_SIZE: u32 = 64;

pub const RNG: &str = include_str!("../../shaders/common/rng.wgsl");
pub const MATH: &str = include_str!("../../shaders/common/math.wgsl");
pub const WIND: &str = include_str!("../../shaders/common/wind.wgsl");
pub const PLUME_TYPES: &str = include_str!("../../shaders/common/plume_types.wgsl");
pub const ROBOT_TYPES: &str = include_str!("../../shaders/common/robot_types.wgsl");
pub const PLUME_WIND: &str = include_str!("../../shaders/plume_wind.wgsl");
pub const PLUME_FILAMENTS: &str = include_str!("../../shaders/plume_filaments.wgsl");
pub const PLUME_RASTER: &str = include_str!("../../shaders/plume_raster.wgsl");
pub const PLUME_FIELD: &str = include_str!("../../shaders/plume_field.wgsl");
pub const ROBOTS_STEP: &str = include_str!("../../shaders/robots_step.wgsl");
pub const RNG_TEST: &str = include_str!("../../shaders/rng_test.wgsl");

/// Every `.wgsl` file, by its path under `shaders/` (for source checks).
pub const FILES: [(&str, &str); 11] = [
    ("common/rng.wgsl", RNG),
    ("common/math.wgsl", MATH),
    ("common/wind.wgsl", WIND),
    ("common/plume_types.wgsl", PLUME_TYPES),
    ("common/robot_types.wgsl", ROBOT_TYPES),
    ("plume_wind.wgsl", PLUME_WIND),
    ("plume_filaments.wgsl", PLUME_FILAMENTS),
    ("plume_raster.wgsl", PLUME_RASTER),
    ("plume_field.wgsl", PLUME_FIELD),
    ("robots_step.wgsl", ROBOTS_STEP),
    ("rng_test.wgsl", RNG_TEST),
];

/// The constants shared with Rust, as WGSL declarations: network sizes and
/// genome offsets (`ctrnn`), the workgroup size, and every RNG purpose
/// (`rng::purpose::ALL`, as `P_<NAME>`).
pub fn constants() -> String {
    use ctrnn::*;
    let mut s = String::from("// generated from Rust by gpu::shaders::constants()\n");
    for (name, v) in [
        ("N_IN", N_IN),
        ("N_HID", N_HID),
        ("N_OUT", N_OUT),
        ("N_GENES", N_GENES),
        ("G_W_IN", W_IN),
        ("G_W_HH", W_HH),
        ("G_THETA_H", THETA_H),
        ("G_W_HO", W_HO),
        ("G_THETA_O", THETA_O),
        ("G_INV_TAU", INV_TAU),
        ("WORKGROUP_SIZE", WORKGROUP_SIZE as usize),
    ] {
        s += &format!("const {name}: u32 = {v}u;\n");
    }
    for (name, v) in rng::purpose::ALL {
        s += &format!("const P_{name}: u32 = {v}u;\n");
    }
    for (name, v) in [
        ("FIELD_FLUSH", crate::config::FIELD_FLUSH),
        ("PI_F", fastmath::PI),
        ("FRAC_PI_2_F", fastmath::FRAC_PI_2),
        ("FRAC_PI_4_F", fastmath::FRAC_PI_4),
    ] {
        // `{:?}` prints the shortest decimal that parses back to the same f32
        s += &format!("const {name}: f32 = {v:?};\n");
    }
    s
}

/// A kernel: its entry point name and its assembled source.
pub struct Kernel {
    pub entry: &'static str,
    pub source: String,
}

fn kernel(entry: &'static str, parts: &[&str]) -> Kernel {
    let mut source = constants();
    for p in parts {
        source.push('\n');
        source.push_str(p);
    }
    Kernel { entry, source }
}

/// The plume kernels, in dispatch order: wind, filaments, raster; then the
/// raster's tile-culling variant (`plume::gpu::Raster::TileCull`).
pub fn plume_kernels() -> [Kernel; 4] {
    [
        ("plume_wind", PLUME_WIND),
        ("plume_filaments", PLUME_FILAMENTS),
        ("plume_raster", PLUME_RASTER),
        ("plume_raster_tiled", PLUME_RASTER),
    ]
    .map(|(entry, body)| kernel(entry, &[RNG, WIND, PLUME_TYPES, body]))
}

/// The field model's kernels, in dispatch order within a step: velocity,
/// release, step (sub-steps), record.
pub fn field_kernels() -> [Kernel; 4] {
    [
        "field_velocity",
        "field_release",
        "field_step",
        "field_record",
    ]
    .map(|entry| kernel(entry, &[RNG, WIND, PLUME_TYPES, PLUME_FIELD]))
}

/// The robot kernel.
pub fn robots_step() -> Kernel {
    kernel("robots_step", &[RNG, MATH, WIND, ROBOT_TYPES, ROBOTS_STEP])
}

/// The RNG test kernel (tests compare it with `rng`).
pub fn rng_test() -> Kernel {
    kernel("rng_test", &[RNG, RNG_TEST])
}

/// Every kernel the project dispatches.
pub fn all() -> Vec<Kernel> {
    let mut v: Vec<Kernel> = plume_kernels().into();
    v.extend(field_kernels());
    v.push(robots_step());
    v.push(rng_test());
    v
}
