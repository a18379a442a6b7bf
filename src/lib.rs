//! # gpuevo
//!
//! Evolves small continuous-time recurrent neural networks (CTRNNs) that
//! steer a robot to the source of a turbulent odor plume, reproducing
//! de Croon, O'Connor, Nicol and Izzo, "Evolutionary robotics approach to odor
//! source localization" (Neurocomputing 2013), with the plume and the whole
//! population of robots simulated in parallel on the GPU (wgpu/WGSL) and a
//! CPU twin of every kernel.
//!
//! Pipeline: **config** (presets, TOML) -> **plume** scenarios (wind field,
//! puff releases, filaments, u8 concentration frames; GPU kernels and CPU
//! twin, cached on disk) -> robots and CTRNNs stepped over them -> cost ->
//! GA -> protocol -> reports.
//!
//! Modules, in pipeline order (each owns what its line says; nothing
//! upstream imports anything downstream):
//! * [`config`] — parameters of plume, robot and cost; built-in presets
//!   ([`config::PresetKind`]); validation.
//! * [`rng`] — the counter-based RNG shared with WGSL, its purpose tags, and
//!   the host stream [`rng::Draws`] (GA, bootstrap).
//! * [`fastmath`] — tanh/atan2/sincos from + - * /, twin of `math.wgsl`,
//!   generic over [`fastmath::Real`] (f32 and the CPU fast path's vectors).
//! * [`io`] — atomic writes, CRC-32 checksums, run-folder locks.
//! * [`resources`] — memory estimates checked before large allocations.
//! * [`provenance`] — version, commit, date and host of every result.
//! * [`figures`] — plotters figures with an embedded font (line plots,
//!   histograms, stacked panels, maps of the world with colour bars).
//! * [`ctrnn`] — the genome layout (one table of offsets and bounds) and the
//!   validated [`ctrnn::Genome`] with its file format.
//! * [`gpu`] — adapter selection, device, pipelines, error scopes; the shader
//!   registry [`gpu::shaders`] (every kernel's assembly, and the WGSL
//!   constants generated from Rust).
//! * [`plume`] — the plume model: kernels' CPU twins (`plume::cpu`), GPU
//!   driver, scenario files, cache, stats, pictures.
//! * [`robot`] — the world every controller lives in (sensing, kinematics,
//!   toroid, accumulators) and the `robots_step` kernel module
//!   ([`robot::robots_step`]: structs, CPU twin, bind layout, GPU driver).
//! * [`cost`] — cost components and mutual information.
//! * [`eval`] — run plans and the [`eval::Evaluator`] trait with its CPU and
//!   GPU backends (the CPU fast path: [`eval::fast`] over the vectors of
//!   [`eval::simd`]); traces.
//! * [`strategies`] — the [`strategies::Controller`] trait, the moth and the
//!   FSMs, [`strategies::StrategyKind`], their parameter files.
//! * [`ga`] — the simple GA (genomes and costs only).
//! * [`protocol`] — evolve with checkpoints, post-evaluation and test; the
//!   strategies' optimisation; the comparison; reports and plots.
//! * [`analysis`] — the paper's analyses of a controller (sections 3.2,
//!   4.2): a probing runner with switchable world (odor off, puffs,
//!   constant wind, infinite world, replaced inputs), traces, wind-angle and
//!   gradient histograms, generalisation maps, input replacement.
//! * [`bench`] — throughput measurements behind `gpuevo bench`.
//! * `cluster` — (`--features mpi`) the MPI transport of the island model
//!   (`protocol::islands`): rsmpi's world communicator.
//! * [`cli`] — clap structs (parse only) and the commands.
//! * [`error`] — typed errors and their exit codes.
//!
//! Messages: every `eprintln!` in the crate is the macro below, which
//! writes through [`io::stderr_write`] and ignores a closed stderr instead
//! of panicking (stdout's results go through `cli::output::out`, which ends
//! quietly on a closed pipe).

/// `std::eprintln!` without its panic on a failed write (see the crate docs).
macro_rules! eprintln {
    () => {
        $crate::io::stderr_write(format_args!("\n"))
    };
    ($($t:tt)*) => {
        $crate::io::stderr_write(format_args!("{}\n", format_args!($($t)*)))
    };
}

pub mod analysis;
pub mod bench;
pub mod cli;
#[cfg(feature = "mpi")]
pub mod cluster;
pub mod config;
pub mod cost;
pub mod ctrnn;
pub mod error;
pub mod eval;
pub mod fastmath;
pub mod figures;
pub mod ga;
pub mod gpu;
pub mod io;
pub mod paper;
pub mod plume;
pub mod protocol;
pub mod provenance;
pub mod reproduce;
pub mod resources;
pub mod rng;
pub mod robot;
pub mod strategies;

pub use error::{Error, Result};
