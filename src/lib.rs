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
//! Modules:
//! * [`config`] — parameters, built-in presets, validation.
//! * [`rng`] — the counter-based RNG shared with WGSL.
//! * [`gpu`] — adapter selection, device, pipelines, error scopes, shaders.
//! * [`plume`] — the plume model: CPU twin, GPU driver, files, stats, pictures.
//! * [`bench`] — throughput measurements behind `gpuevo bench`.
//! * [`error`] — typed errors and their exit codes.

pub mod bench;
pub mod cli;
pub mod config;
pub mod cost;
pub mod ctrnn;
pub mod error;
pub mod eval;
pub mod fastmath;
pub mod ga;
pub mod gpu;
pub mod io;
pub mod plume;
pub mod protocol;
pub mod rng;
pub mod robot;
pub mod strategies;

pub use error::{Error, Result};
