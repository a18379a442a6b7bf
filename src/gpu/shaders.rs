//! The shader registry: every WGSL source compiled into the binary, the
//! constants WGSL shares with Rust, and the assembly of every kernel.
//!
//! Nothing shared is written twice: array lengths, genome offsets, the
//! workgroup size and the RNG purpose tags reach WGSL only through
//! [`constants`], generated from their Rust definitions (`ctrnn`, `rng`,
//! [`WORKGROUP_SIZE`], `fastmath`'s pi constants); a test fails when one of them appears as a literal in
//! a `.wgsl` file. The registry depends only on those leaf modules, so the
//! kernel drivers (`plume::gpu`, `robot::gpu`) use it without an
//! import circle.
//!
//! Every kernel is `constants() + common parts + its own file`:
//! | kernel | parts | CPU twin |
//! |---|---|---|
//! | `plume_wind`, `plume_filaments`, `plume_raster` | rng, wind, plume_types | `plume::cpu::<same name>` |
//! | `field_velocity`, `field_release`, `field_step`, `field_record` | rng, wind, plume_types | `plume::field::<same name>` |
//! | `robots_step` | rng, math, wind, robot_types, the generated CTRNN ([`ctrnn_wgsl`]) | `robot::Lanes::robots_step` |
//! | `rng_test` | rng | `rng::rand_u32` and friends |

use crate::{ctrnn, fastmath, rng};
// (and crate::config::FIELD_FLUSH, a leaf constant)

/// Workgroup size of every kernel (WGSL: `WORKGROUP_SIZE`).
pub const WORKGROUP_SIZE: u32 = 64;

/// Steps per `robots_step` dispatch (WGSL: `CHUNK_STEPS`, the constant
/// bound of its time loop), so no GPU watchdog fires.
pub const CHUNK_STEPS: u32 = 100;

/// Most genomes one workgroup of `robots_step` steps (WGSL:
/// `GENOME_SLOTS`): the weights it stages in workgroup memory,
/// `GENOME_SLOTS * N_GENES` f32 = 13 KiB, under WebGPU's 16 KiB minimum.
pub const GENOME_SLOTS: u32 = 16;

/// Most scenarios in one page, the one storage binding through which the
/// robot kernel reads frames and wind (WGSL: `PAGE_SCENARIOS`).
pub const PAGE_SCENARIOS: usize = 8;

/// A robot's entry in the kernel's plan: `scenario slot << ROW_BITS | genome
/// row` (WGSL: `ROW_BITS`, `ROW_MASK`), or [`NO_ROBOT`] for an empty slot.
pub const ROW_BITS: u32 = 29;
pub const ROW_MASK: u32 = (1 << ROW_BITS) - 1;
/// An empty robot slot (WGSL: `NO_ROBOT`).
pub const NO_ROBOT: u32 = u32::MAX;
const _: () = assert!((PAGE_SCENARIOS as u32) <= (1 << (32 - ROW_BITS)));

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
        ("CHUNK_STEPS", CHUNK_STEPS as usize),
        ("GENOME_SLOTS", GENOME_SLOTS as usize),
        ("WEIGHT_SLOTS", GENOME_SLOTS as usize * N_GENES),
        ("PAGE_SCENARIOS", PAGE_SCENARIOS),
        ("ROW_BITS", ROW_BITS as usize),
        ("ROW_MASK", ROW_MASK as usize),
        ("NO_ROBOT", NO_ROBOT as usize),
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

/// Where `robots_step` keeps the weights of a robot's genome while it steps
/// it (the same arithmetic, the same bits, either way; tested on the
/// software adapter).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Weights {
    /// Each invocation copies its genome's `N_GENES` weights into private
    /// memory once per dispatch; the unrolled CTRNN then reads them at
    /// constant indices. Best where the adapter is a CPU (llvmpipe,
    /// lavapipe: per-lane gathers from a buffer are what is slow there),
    /// too many registers for a GPU.
    Private,
    /// The workgroup copies its genomes (at most [`GENOME_SLOTS`]) into
    /// workgroup memory once per dispatch, and every step reads them there:
    /// for GPUs, whose robots of a workgroup then share a few genomes
    /// instead of re-reading them from global memory every step.
    Workgroup,
}

impl Weights {
    pub fn name(self) -> &'static str {
        match self {
            Weights::Private => "private",
            Weights::Workgroup => "workgroup",
        }
    }

    /// The variant for an adapter: private on a CPU-type (software)
    /// adapter, workgroup on a GPU; `GPUEVO_ROBOT_WEIGHTS=private|workgroup`
    /// overrides (to measure both on one device).
    pub fn for_adapter(software: bool) -> Weights {
        match std::env::var("GPUEVO_ROBOT_WEIGHTS").as_deref() {
            Ok("private") => Weights::Private,
            Ok("workgroup") => Weights::Workgroup,
            _ if software => Weights::Private,
            _ => Weights::Workgroup,
        }
    }
}

const _: () = assert!(ctrnn::N_IN == 4 && ctrnn::N_OUT == 4);

/// The CTRNN of `robots_step`, generated from the genome layout of `ctrnn`:
/// `load_weights` (once per dispatch), `ctrnn_load` (h from the robot's
/// state, a = tanh(h + theta)), `ctrnn_step` (one Euler step, the outputs
/// as a vec4) and `ctrnn_state`. Every loop of the CPU twin
/// (`robot::step::think`) is unrolled in the twin's order, so the state
/// lives in scalars and every weight index is a constant: the same
/// expressions in the same order as the twin, which no compiler has to
/// unroll itself.
pub fn ctrnn_wgsl(weights: Weights) -> String {
    use ctrnn::*;
    use std::fmt::Write;
    let (nh, ni, no) = (N_HID, N_IN, N_OUT);
    let mut s =
        format!("// generated from Rust by gpu::shaders::ctrnn_wgsl(Weights::{weights:?})\n");
    let w = |base: &str, i: usize| match weights {
        Weights::Private => format!("wp[{base} + {i}u]"),
        Weights::Workgroup => format!("wsh[wb + {base} + {i}u]"),
    };
    match weights {
        Weights::Private => {
            s += "var<private> wp: array<f32, N_GENES>;\n\n";
            s += "// this invocation's genome row into private memory\n";
            s += "fn load_weights(wg: u32, lid: u32, row: u32) {\n";
            s += "    let g = row * N_GENES;\n";
            for i in 0..N_GENES {
                let _ = writeln!(s, "    wp[{i}u] = genomes[g + {i}u];");
            }
            s += "}\n\n";
        }
        Weights::Workgroup => {
            s += "var<workgroup> wsh: array<f32, WEIGHT_SLOTS>;\n";
            s += "var<private> wb: u32;\n\n";
            s += "// the workgroup's genome rows into workgroup memory (every\n";
            s += "// invocation takes part), then this robot's row within them\n";
            s += "fn load_weights(wg: u32, lid: u32, row: u32) {\n";
            s += "    let row0 = plan[2u * wg];\n";
            s += "    let n = min(plan[2u * wg + 1u], GENOME_SLOTS) * N_GENES;\n";
            s += "    let g0 = row0 * N_GENES;\n";
            s += "    for (var t = lid; t < n; t = t + WORKGROUP_SIZE) {\n";
            s += "        wsh[t] = genomes[g0 + t];\n";
            s += "    }\n";
            s += "    workgroupBarrier();\n";
            s += "    wb = (row - row0) * N_GENES;\n";
            s += "}\n\n";
        }
    }
    for v in ["h", "a"] {
        for i in 0..nh {
            let _ = writeln!(s, "var<private> {v}{i}: f32;");
        }
    }
    s += "\nfn ctrnn_load(h: array<f32, N_HID>) {\n";
    for i in 0..nh {
        let _ = writeln!(s, "    h{i} = h[{i}u];");
    }
    for i in 0..nh {
        let _ = writeln!(s, "    a{i} = tanh_approx(h{i} + {});", w("G_THETA_H", i));
    }
    s += "}\n\nfn ctrnn_state() -> array<f32, N_HID> {\n    return array<f32, N_HID>(";
    s += &(0..nh)
        .map(|i| format!("h{i}"))
        .collect::<Vec<_>>()
        .join(", ");
    s += ");\n}\n\n";
    let params: Vec<String> = (0..ni).map(|k| format!("s{k}: f32")).collect();
    let _ = writeln!(
        s,
        "// one Euler step from inputs s (robot::step::think), the outputs o1..o4\nfn ctrnn_step({}) -> vec4<f32> {{",
        params.join(", ")
    );
    for i in 0..nh {
        let _ = writeln!(s, "    var c{i} = -h{i};");
    }
    for j in 0..nh {
        for i in 0..nh {
            let _ = writeln!(s, "    c{i} = c{i} + {} * a{j};", w("G_W_HH", j * nh + i));
        }
    }
    for k in 0..ni {
        for i in 0..nh {
            let _ = writeln!(s, "    c{i} = c{i} + {} * s{k};", w("G_W_IN", k * nh + i));
        }
    }
    for i in 0..nh {
        let _ = writeln!(
            s,
            "    h{i} = h{i} + (rs.dt * {}) * c{i};",
            w("G_INV_TAU", i)
        );
        let _ = writeln!(s, "    a{i} = tanh_approx(h{i} + {});", w("G_THETA_H", i));
    }
    for i in 0..no {
        let _ = writeln!(s, "    var z{i} = {};", w("G_THETA_O", i));
    }
    for j in 0..nh {
        for i in 0..no {
            let _ = writeln!(s, "    z{i} = z{i} + {} * a{j};", w("G_W_HO", j * no + i));
        }
    }
    let outs: Vec<String> = (0..no).map(|i| format!("tanh_approx(z{i})")).collect();
    let _ = writeln!(s, "    return vec4<f32>({});\n}}", outs.join(", "));
    s
}

/// The robot kernel with the weights kept as `weights` says.
pub fn robots_step(weights: Weights) -> Kernel {
    let ctrnn = ctrnn_wgsl(weights);
    kernel(
        "robots_step",
        &[RNG, MATH, WIND, ROBOT_TYPES, ctrnn.as_str(), ROBOTS_STEP],
    )
}

/// The RNG test kernel (tests compare it with `rng`).
pub fn rng_test() -> Kernel {
    kernel("rng_test", &[RNG, RNG_TEST])
}

/// Every kernel the project dispatches.
pub fn all() -> Vec<Kernel> {
    let mut v: Vec<Kernel> = plume_kernels().into();
    v.extend(field_kernels());
    v.push(robots_step(Weights::Private));
    v.push(robots_step(Weights::Workgroup));
    v.push(rng_test());
    v
}
