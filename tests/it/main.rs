//! The integration tests, in one binary to keep compile and link time down.
//! GPU tests run on whatever adapter wgpu finds (llvmpipe's GL backend on a
//! machine without a GPU) and fail loudly when there is none.

mod analysis;
mod cli;
mod common;
mod cost_balance;
mod evolve;
mod field;
mod files;
mod ga_fidelity;
mod golden;
mod gpu_batch;
mod gym;
mod islands;
mod mechanisms;
mod merge;
mod modules;
#[cfg(feature = "mpi")]
mod mpi;
mod plume_parity;
mod plume_physics;
mod reliability;
mod reproduce;
mod rng_parity;
mod robot_formulas;
mod robot_parity;
mod shaders;
mod strategies;
