//! The turbulent odor plume: model, CPU twin, GPU driver, scenario files,
//! statistics and rendering.
//!
//! # Model
//! A filament model after Farrell et al. (2002), the standard model of the
//! field (pompy, GADEN), reduced so that a WGSL kernel and its CPU twin agree:
//!
//! * **Wind** on a coarse grid (`wind_cell`, covering plume area and border,
//!   so the border has "wind as in the centre"): mean wind toward +x plus
//!   coloured-noise (Ornstein-Uhlenbeck, correlation time `wind_tau_s`) inflow
//!   disturbances that travel downwind at `wind_wave_speed`: the exact
//!   solution of linear advection of Farrell's coloured-noise boundary values.
//!   Three channels: along-wind gust u', a uniform cross-wind meander v', and
//!   a cross-wind shear mode v'' sin(2 pi y / lambda + phi). The noise series
//!   and the sine rows are computed once on the host and uploaded.
//!   On top, a divergence-free **eddy** velocity: the curl of a stream
//!   function psi carried per wind-grid node as an OU process (std of each
//!   velocity component `eddy_sigma`, correlation time `eddy_tau_s`),
//!   (u_e, v_e) = (d psi/dy, -d psi/dx) by central differences. It stirs
//!   filaments into patches and strands without piling them up (a per-node
//!   OU velocity, used before, has a divergence and gathers filaments in its
//!   sinks). psi is double-buffered by step parity in the node's z/w
//!   components, so the kernel `plume_wind` reads only values of the
//!   previous step and CPU and GPU agree to rounding.
//! * **Releases**: every `release_period_s` (6 s, the paper's 1/6 Hz) the
//!   source emits `filaments_per_puff` filaments with a small jitter.
//!   Filament slots form a ring of `n_puffs` puffs; a slot is recycled after
//!   `puff_lifetime_s`.
//! * **Filaments** (`plume_filaments`): advected by the bilinearly
//!   interpolated wind plus a centre-relative random walk of diffusivity
//!   `eddy_diffusivity` (x += u dt + sqrt(2 K dt) xi), growing as
//!   R^2 = r0^2 + growth * age; peak concentration peak0 (r0/R)^3 (a 3-D puff
//!   seen in its centre plane). A filament dies when it leaves the area
//!   downwind or its peak drops below `cutoff`.
//! * **Concentration** (`plume_raster`): each cell of the plume-area grid sums
//!   peak * exp(-d^2 / R^2) over the live filaments within the cutoff radius
//!   (where the contribution falls below `cutoff`), in slot order, then rounds
//!   to u8 (saturating at 255). The border always reads 0.
//!
//! Low vs high turbulence differ in filament growth (diffuse vs thin), the
//! eddy diffusivity and the wind's variability; see `configs/`.
//!
//! # Twins
//! Every kernel has a CPU twin with the same name and the same
//! per-invocation function: `wind.rs` twins `shaders/plume_wind.wgsl`,
//! `cpu.rs` the filament model's `shaders/plume_filaments.wgsl` and
//! `shaders/plume_raster.wgsl` (and re-exports the wind's), `field.rs` the
//! field model's `shaders/plume_field.wgsl`; `gpu.rs` drives them all. The
//! CPU raster visits only the filaments near each 8x8 tile but keeps slot
//! order, so it sums the same terms in the same order as the GPU.

pub mod cache;
pub mod cpu;
pub mod field;
pub mod field_model;
pub mod gpu;
pub mod import;
pub mod render;
pub mod scenario;
pub mod stats;
pub mod wind;

use bytemuck::{Pod, Zeroable};
use serde::{Deserialize, Serialize};

use crate::config::{PlumeParams, Preset};
use crate::rng;

pub use scenario::Scenario;

/// Parameters every plume kernel reads (uniform binding 0). Layout checked
/// against the WGSL struct `PlumeStatic` by naga reflection in a test.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct PlumeStatic {
    pub key: u32,
    pub nx: u32,
    pub ny: u32,
    pub wnx: u32,
    pub wny: u32,
    pub n_slots: u32,
    pub fil_per_puff: u32,
    pub ou_len: u32,
    pub cell: f32,
    pub dt: f32,
    pub wx0: f32,
    pub wy0: f32,
    pub wdx: f32,
    pub wind_mean: f32,
    pub gust_sigma: f32,
    pub meander_sigma: f32,
    pub shear_sigma: f32,
    pub lag_per_node: f32,
    pub src_x: f32,
    pub src_y: f32,
    pub r0_sq: f32,
    pub growth_dt: f32,
    pub walk_sigma: f32,
    pub init_spread: f32,
    pub peak0: f32,
    pub cutoff: f32,
    pub kill_x: f32,
    pub kill_y_lo: f32,
    pub kill_y_hi: f32,
    pub area: f32,
    /// Stream-function OU update: psi <- eddy_a * psi + eddy_b * xi (psi
    /// stored pre-divided by 2 wdx, so each eddy velocity component has std
    /// `eddy_sigma`).
    pub eddy_a: f32,
    pub eddy_b: f32,
}

/// Per-step parameters (uniform binding 1, one 256-byte slot per step of a
/// chunk, selected with a dynamic offset).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq, Default)]
pub struct PlumeStep {
    /// Simulation step counted from the start of spin-up.
    pub step: u32,
    /// 1 when this step's frame is recorded.
    pub record: u32,
    /// Frame index written when `record` is 1.
    pub frame: u32,
    /// 1 when a puff is released at this step.
    pub release: u32,
    /// Puff slot reused by this step's release.
    pub release_slot: u32,
    pub _pad0: u32,
    pub _pad1: u32,
    pub _pad2: u32,
}

/// One filament slot (storage binding 6). `amp <= 0` marks a dead slot.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq, Default)]
pub struct Filament {
    pub x: f32,
    pub y: f32,
    pub r2: f32,
    pub amp: f32,
    /// Squared cutoff radius: contributions beyond it are below `cutoff`.
    pub rc2: f32,
    /// -1 / R^2, so a contribution is amp * exp(d^2 * neg_inv_r2).
    pub neg_inv_r2: f32,
    pub _pad0: f32,
    pub _pad1: f32,
}

/// A preset and a seed turned into everything the kernels need.
#[derive(Clone, Debug)]
pub struct PlumeModel {
    pub preset: String,
    pub seed: u64,
    pub params: PlumeParams,
    pub stat: PlumeStatic,
    /// Coloured-noise inflow series, one `[gust, meander, shear, 0]` per step.
    pub ou: Vec<[f32; 4]>,
    /// sin(2 pi y / lambda + phi) for each wind-grid row.
    pub shear_rows: Vec<f32>,
    pub spinup_steps: u32,
    pub release_steps: u32,
    pub n_puffs: u32,
    /// The field model's grid, constants and release stamp (`model =
    /// "field"`); `None` for the filament model.
    pub field: Option<field_model::FieldModel>,
}

/// Geometry and provenance of a scenario (the file header).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ScenarioInfo {
    pub preset: String,
    pub seed: u64,
    pub nx: u32,
    pub ny: u32,
    pub cell: f32,
    pub frames: u32,
    pub dt: f32,
    pub wnx: u32,
    pub wny: u32,
    pub wx0: f32,
    pub wy0: f32,
    pub wdx: f32,
    pub area: f32,
    pub border: f32,
    pub source: [f32; 2],
    /// The model parameters the scenario was generated with.
    pub params: PlumeParams,
    /// Which backend and adapter produced it.
    pub backend: String,
    /// Set when the frames were imported from a recorded or external
    /// movie (`plume::import`) instead of generated from `params`; absent
    /// from generated files, so files written before it stay readable.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub imported: Option<ImportInfo>,
}

/// How an imported scenario was made from its movie (the file header's
/// `imported`): what came in and how it was mapped.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ImportInfo {
    /// Where the movie came from (file names, or "numpy arrays").
    pub origin: String,
    /// The movie's frames, rows (H) and columns (W) as given.
    pub frames_in: u32,
    pub height_in: u32,
    pub width_in: u32,
    /// Its element type ("uint8", "float32", "float64").
    pub dtype: String,
    /// Its frame interval (s).
    pub dt_in: f32,
    /// The sensor mapping: u8 = min(255, round(value * scale)).
    pub scale: f64,
    /// The movie's largest value.
    pub max_in: f64,
    /// Whether it was padded with zeros to a square (at high x or y).
    pub padded: bool,
    /// How frames map to the robot's steps: "as recorded", "looped",
    /// "resampled (nearest frame)" or "resampled (nearest frame), looped".
    pub time: String,
    /// The wind: "movie HxW", "steady field HxW" or "constant (u, v)".
    pub wind: String,
}

impl PlumeModel {
    pub fn new(preset: &Preset, seed: u64) -> PlumeModel {
        Self::from_params(&preset.name, &preset.plume, seed)
    }

    pub fn from_params(preset: &str, p: &PlumeParams, seed: u64) -> PlumeModel {
        let key = rng::key_from_seed(seed);
        let nx = (p.area / p.cell).round() as u32;
        let ny = nx;
        let span = p.area + 2.0 * p.border;
        let wn = (span / p.wind_cell).ceil() as u32 + 1;
        let wdx = span / (wn - 1) as f32;
        let spinup_steps = (p.spinup_s / p.dt).round() as u32;
        let total_steps = spinup_steps + p.frames;
        let lag_per_node = wdx / (p.wind_wave_speed * p.dt);
        let ou_len = total_steps + ((wn - 1) as f32 * lag_per_node).ceil() as u32 + 2;
        let release_steps = (p.release_period_s / p.dt).round() as u32;
        let n_puffs = ((p.puff_lifetime_s / p.release_period_s).ceil() as u32).max(1);
        let fil_per_puff = p.filaments_per_puff;

        // Coloured noise: unit-variance OU processes started in equilibrium.
        let a = (-(p.dt as f64) / p.wind_tau_s as f64).exp();
        let b = (1.0 - a * a).sqrt();
        let mut g = [0f64; 3];
        for (c, gc) in g.iter_mut().enumerate() {
            *gc = rng::normal_box_muller(key, c as u32, u32::MAX, rng::purpose::WIND_OU);
        }
        let mut ou = Vec::with_capacity(ou_len as usize);
        for i in 0..ou_len {
            ou.push([g[0] as f32, g[1] as f32, g[2] as f32, 0.0]);
            for (c, gc) in g.iter_mut().enumerate() {
                *gc = a * *gc + b * rng::normal_box_muller(key, c as u32, i, rng::purpose::WIND_OU);
            }
        }
        let phase =
            std::f64::consts::TAU * rng::uniform(key, 0, 0, rng::purpose::WIND_PHASE) as f64;
        let wy0 = -p.border;
        let shear_rows = (0..wn)
            .map(|j| {
                let y = wy0 as f64 + j as f64 * wdx as f64;
                (std::f64::consts::TAU * y / p.shear_wavelength as f64 + phase).sin() as f32
            })
            .collect();

        let stat = PlumeStatic {
            key,
            nx,
            ny,
            wnx: wn,
            wny: wn,
            n_slots: n_puffs * fil_per_puff,
            fil_per_puff,
            ou_len,
            cell: p.cell,
            dt: p.dt,
            wx0: -p.border,
            wy0,
            wdx,
            wind_mean: p.wind_mean,
            gust_sigma: p.gust_sigma,
            meander_sigma: p.meander_sigma,
            shear_sigma: p.shear_sigma,
            lag_per_node,
            src_x: p.source[0],
            src_y: p.source[1],
            r0_sq: p.r0 * p.r0,
            growth_dt: p.growth * p.dt,
            walk_sigma: (2.0 * p.eddy_diffusivity * p.dt).sqrt(),
            init_spread: p.init_spread,
            peak0: p.peak0,
            cutoff: p.cutoff,
            kill_x: p.area + 10.0,
            kill_y_lo: -p.border,
            kill_y_hi: p.area + p.border,
            area: p.area,
            eddy_a: (-p.dt / p.eddy_tau_s).exp(),
            // u_e = psi[j+1] - psi[j-1] of two independent nodes: var 2 var(psi)
            eddy_b: p.eddy_sigma
                * std::f32::consts::FRAC_1_SQRT_2
                * (1.0 - (-2.0 * p.dt / p.eddy_tau_s).exp()).sqrt(),
        };
        PlumeModel {
            preset: preset.to_string(),
            seed,
            params: p.clone(),
            stat,
            ou,
            shear_rows,
            spinup_steps,
            release_steps,
            n_puffs,
            field: match (p.model, &p.field) {
                (crate::config::PlumeModelKind::Field, Some(f)) => {
                    Some(field_model::FieldModel::new(p, f))
                }
                _ => None,
            },
        }
    }

    pub fn total_steps(&self) -> u32 {
        self.spinup_steps + self.params.frames
    }

    pub fn frames(&self) -> u32 {
        self.params.frames
    }

    pub fn cells_per_frame(&self) -> usize {
        (self.stat.nx * self.stat.ny) as usize
    }

    pub fn wind_nodes(&self) -> usize {
        (self.stat.wnx * self.stat.wny) as usize
    }

    /// The per-step parameters of simulation step `step`.
    pub fn step_params(&self, step: u32) -> PlumeStep {
        let release = step.is_multiple_of(self.release_steps);
        let record = step >= self.spinup_steps;
        PlumeStep {
            step,
            record: record as u32,
            frame: if record { step - self.spinup_steps } else { 0 },
            release: release as u32,
            release_slot: (step / self.release_steps) % self.n_puffs,
            ..Default::default()
        }
    }

    pub fn info(&self, backend: &str) -> ScenarioInfo {
        let s = &self.stat;
        ScenarioInfo {
            preset: self.preset.clone(),
            seed: self.seed,
            nx: s.nx,
            ny: s.ny,
            cell: s.cell,
            frames: self.params.frames,
            dt: s.dt,
            wnx: s.wnx,
            wny: s.wny,
            wx0: s.wx0,
            wy0: s.wy0,
            wdx: s.wdx,
            area: self.params.area,
            border: self.params.border,
            source: self.params.source,
            params: self.params.clone(),
            backend: backend.to_string(),
            imported: None,
        }
    }
}

/// Bilinear interpolation of a wind grid (`wnx * wny` nodes, row-major in y),
/// clamped at the grid's edge. Twin of `wind_sample` in WGSL; the robots'
/// wind sensor reads the wind through this same function.
/// Nodes may carry extra components (the generator's eddy state); only the
/// first two (u_x, u_y) are read.
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn wind_sample<const N: usize>(
    grid: &[[f32; N]],
    wnx: u32,
    wny: u32,
    wx0: f32,
    wy0: f32,
    wdx: f32,
    x: f32,
    y: f32,
) -> [f32; 2] {
    let gx = ((x - wx0) / wdx).clamp(0.0, (wnx - 1) as f32);
    let gy = ((y - wy0) / wdx).clamp(0.0, (wny - 1) as f32);
    let i0 = (gx.floor() as u32).min(wnx - 2);
    let j0 = (gy.floor() as u32).min(wny - 2);
    let fx = gx - i0 as f32;
    let fy = gy - j0 as f32;
    let n = (j0 * wnx + i0) as usize;
    let w00 = grid[n];
    let w10 = grid[n + 1];
    let w01 = grid[n + wnx as usize];
    let w11 = grid[n + wnx as usize + 1];
    let mut out = [0f32; 2];
    for c in 0..2 {
        let a = mix(w00[c], w10[c], fx);
        let b = mix(w01[c], w11[c], fx);
        out[c] = mix(a, b, fy);
    }
    out
}

/// WGSL's `mix(a, b, t) = a * (1 - t) + b * t`.
#[inline(always)]
pub fn mix(a: f32, b: f32, t: f32) -> f32 {
    a * (1.0 - t) + b * t
}
