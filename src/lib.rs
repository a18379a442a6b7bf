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
//! upstream imports anything downstream, and inside a folder no file
//! imports one after it: `tests/it/modules.rs` checks both):
//! * [`error`] — typed errors and their exit codes.
//! * [`rng`] — the counter-based RNG shared with WGSL, its purpose tags, and
//!   the host stream [`rng::Draws`] (GA, bootstrap).
//! * [`fastmath`] — tanh/atan2/sincos from + - * /, twin of `math.wgsl`,
//!   generic over [`fastmath::Real`] (f32 and the CPU fast path's vectors).
//! * [`io`] — atomic writes, CRC-32 checksums, run-folder locks, framed
//!   files (checkpoints, reproduce's stage files), messages to stderr that
//!   never panic.
//! * [`provenance`] — version, commit, date and host of every result.
//! * [`table`] — the one table layer of every report (Markdown, CSV, the
//!   number formats) and the JSON writer that attaches the provenance.
//! * [`figures`] — plotters figures with an embedded font (line plots,
//!   histograms, grouped bars, stacked panels, maps of the world with
//!   colour bars).
//! * [`config`] — parameters of plume, robot and cost; built-in presets
//!   ([`config::PresetKind`]) and their scenario sets; validation.
//! * [`resources`] — memory estimates checked before large allocations.
//! * [`ctrnn`] — the genome layout (one table of offsets and bounds) and the
//!   validated [`ctrnn::Genome`] with its file format.
//! * [`gpu`] — adapter selection, device, pipelines, error scopes; the shader
//!   registry [`gpu::shaders`] (every kernel's assembly, and the WGSL
//!   constants generated from Rust).
//! * [`plume`] — the plume models: the kernels' CPU twins (the wind's in
//!   `plume::wind`, the filament model's in `plume::cpu`, the field
//!   model's in `plume::field`), their GPU driver (`plume::gpu`), scenario
//!   files, scenarios imported from recorded plumes (`plume::import`), the
//!   cache (and loading a preset's scenarios), stats, pictures.
//! * [`robot`] — the world every controller lives in (sensing, toroid,
//!   accumulators), the robot step's arithmetic written once for the CPU
//!   ([`robot::step`], generic over `Real`) and the `robots_step` kernel
//!   (its CPU twin [`robot::cpu`], its bind layout and GPU driver
//!   [`robot::gpu`]).
//! * [`cost`] — cost components and mutual information.
//! * [`eval`] — run plans (starts and toroid streams as data) and the
//!   [`eval::Evaluator`] trait with its CPU and GPU backends (the CPU fast
//!   path: [`eval::fast`] over the vectors of [`eval::simd`]).
//! * [`strategies`] — the [`strategies::Controller`] trait, the CTRNN, the
//!   moth and the FSMs, [`strategies::Strategy`] (a kind with its
//!   parameters), their parameter files, and the one scalar runner with
//!   the analyses' switches and records ([`strategies::run_one`]).
//! * [`paper`] — the paper's numbers, which every comparison reads.
//! * [`ga`] — the simple GA (genomes and costs only).
//! * [`protocol`] — one evolution run: its configuration, state,
//!   checkpoint and folder; evolve with post-evaluation and test; islands
//!   and their transport; reports and the merge of runs.
//! * [`analysis`] — the paper's analyses of a controller (sections 3.2,
//!   3.3, 4.2): traces and their animation, the typical-run rule,
//!   wind-angle and gradient histograms, generalisation maps, input
//!   replacement on a shadow network (whole runs and intervals), artificial
//!   puffs, correlations, static plumes, o4 histograms; the suite of them
//!   all that `reproduce` runs.
//! * [`gym`] — the plume world as a reinforcement-learning environment:
//!   N robots stepped together on the CPU (`gym::VecWorld`, behind the
//!   Python package's `gpuevo.gym`), the CTRNN, moth and FSM as batched
//!   reference policies, an RGB frame of plume and robots.
//! * [`experiments`] — the paper's experiments above a run: the
//!   strategies' optimisation, the comparison, plume calibration, the paper
//!   check (every quantitative result of the paper beside ours), the whole
//!   protocol per preset (`reproduce`) and once per master seed
//!   (`robustness`, `reproduce --seeds`).
//! * [`bench`](mod@bench) — throughput measurements behind `gpuevo bench`.
//! * `cluster` — (`--features mpi`) the MPI transport of the island model
//!   (`protocol::transport::Transport`): rsmpi's world communicator.
//! * [`cli`] — clap structs (parse only) and the commands.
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
pub mod experiments;
pub mod fastmath;
pub mod figures;
pub mod ga;
pub mod gpu;
pub mod gym;
pub mod io;
pub mod paper;
pub mod plume;
pub mod protocol;
pub mod provenance;
pub mod resources;
pub mod rng;
pub mod robot;
pub mod strategies;
pub mod table;

pub use error::{Error, Result};
