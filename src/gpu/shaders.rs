//! The WGSL sources, compiled into the binary, and how kernels are assembled
//! from common parts. `ALL` lists every assembled kernel so a test can
//! validate each with naga on any machine.

pub const RNG: &str = include_str!("../../shaders/common/rng.wgsl");
pub const PLUME_TYPES: &str = include_str!("../../shaders/common/plume_types.wgsl");
pub const PLUME_WIND: &str = include_str!("../../shaders/plume_wind.wgsl");
pub const PLUME_FILAMENTS: &str = include_str!("../../shaders/plume_filaments.wgsl");
pub const PLUME_RASTER: &str = include_str!("../../shaders/plume_raster.wgsl");
pub const MATH: &str = include_str!("../../shaders/common/math.wgsl");
pub const ROBOT_TYPES: &str = include_str!("../../shaders/common/robot_types.wgsl");
pub const ROBOTS_STEP: &str = include_str!("../../shaders/robots_step.wgsl");
pub const RNG_TEST: &str = include_str!("../../shaders/rng_test.wgsl");

/// Concatenates WGSL parts in order.
pub fn assemble(parts: &[&str]) -> String {
    parts.join("\n")
}

/// A kernel: its entry point name and its assembled source.
pub struct Kernel {
    pub entry: &'static str,
    pub source: String,
}

pub fn plume_kernels() -> Vec<Kernel> {
    [
        ("plume_wind", PLUME_WIND),
        ("plume_filaments", PLUME_FILAMENTS),
        ("plume_raster", PLUME_RASTER),
    ]
    .into_iter()
    .map(|(entry, body)| Kernel {
        entry,
        source: assemble(&[RNG, PLUME_TYPES, body]),
    })
    .collect()
}

pub fn rng_test_kernel() -> Kernel {
    Kernel {
        entry: "rng_test",
        source: assemble(&[RNG, RNG_TEST]),
    }
}

/// Every kernel the project dispatches.
pub fn all() -> Vec<Kernel> {
    let mut v = plume_kernels();
    v.push(rng_test_kernel());
    v.push(Kernel {
        entry: "robots_step",
        source: crate::eval::gpu::kernel_source(),
    });
    v
}
