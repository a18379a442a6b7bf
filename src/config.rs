//! Configuration: serde types for every parameter, the built-in presets
//! (`configs/low.toml`, `configs/high.toml`, compiled into the binary so that
//! no file has to be prepared), and validation into typed errors.
//!
//! A preset file holds the sensing threshold and scenario seeds, then one
//! table per pipeline stage: `[plume]` (required), `[robot]` and `[cost]`
//! (serde defaults: the paper's values).

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// The built-in preset texts, compiled in from `configs/`.
pub const PRESET_LOW: &str = include_str!("../configs/low.toml");
pub const PRESET_HIGH: &str = include_str!("../configs/high.toml");
/// The presets with the other plume model (`configs/<preset>-filaments.toml`),
/// compiled in too so that benches and tests can compare the two models.
pub const PRESET_LOW_FILAMENTS: &str = include_str!("../configs/low-filaments.toml");
pub const PRESET_HIGH_FILAMENTS: &str = include_str!("../configs/high-filaments.toml");

/// The built-in presets (`--preset`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum PresetKind {
    /// Low turbulence: a diffuse plume, C_thr 0 (paper section 3).
    Low,
    /// High turbulence: filaments of patches, C_thr 20 (paper section 4).
    High,
}

impl PresetKind {
    pub const ALL: [PresetKind; 2] = [PresetKind::Low, PresetKind::High];

    pub fn name(self) -> &'static str {
        match self {
            PresetKind::Low => "low",
            PresetKind::High => "high",
        }
    }

    /// The built-in preset of this name, if any.
    pub fn from_name(name: &str) -> Option<PresetKind> {
        PresetKind::ALL.into_iter().find(|k| k.name() == name)
    }

    /// The preset's TOML text, compiled in from `configs/`.
    pub fn text(self) -> &'static str {
        match self {
            PresetKind::Low => PRESET_LOW,
            PresetKind::High => PRESET_HIGH,
        }
    }

    /// The TOML text of the built-in preset of this name with the plume
    /// model `model` (`configs/<preset>.toml` for the field model,
    /// `configs/<preset>-filaments.toml` for the filaments): also the base
    /// a preset file that names its model is laid over, so it inherits that
    /// model's parameters, not the other's.
    pub fn text_for_model(self, model: PlumeModelKind) -> &'static str {
        match (self, model) {
            (PresetKind::Low, PlumeModelKind::Filaments) => PRESET_LOW_FILAMENTS,
            (PresetKind::High, PlumeModelKind::Filaments) => PRESET_HIGH_FILAMENTS,
            (_, PlumeModelKind::Field) => self.text(),
        }
    }
}

impl std::fmt::Display for PresetKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(self.name())
    }
}

/// Which scenarios of a preset.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ScenarioSet {
    /// The test scenario (the 4th seed).
    Test,
    /// The three training scenarios.
    Train,
}

/// A complete preset: the turbulence scenario family and its sensing threshold.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Preset {
    /// Preset name (`low` or `high`, or a user's own).
    pub name: String,
    /// Chemical sensing threshold C_thr: readings below it read 0 (paper: 0 low, 20 high).
    pub c_thr: u8,
    /// Scenario seeds: three for training and one for testing (paper 2.4).
    #[serde(default = "default_train_seeds")]
    pub train_seeds: [u64; 3],
    #[serde(default = "default_test_seed")]
    pub test_seed: u64,
    pub plume: PlumeParams,
    #[serde(default)]
    pub robot: RobotParams,
    #[serde(default)]
    pub cost: CostParams,
}

/// `[plume.scenario_files]` of a preset: the files of the three training seeds
/// (in the order of `train_seeds`; one file may stand for several) and of
/// the test seed. Paths are absolute or relative to the working folder.
/// Each file's plume area, cell, border and source must be the preset's
/// `[plume]` ones (checked when it is loaded). Every command that loads
/// the preset's scenarios (`plume::cache::load_all`) loads these files
/// instead of generating the seeds' scenarios.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFiles {
    pub train: [std::path::PathBuf; 3],
    pub test: std::path::PathBuf,
}

/// Robot, sensors and run length (paper 2.2-2.4).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct RobotParams {
    /// Maximum forward speed (m/s). Paper: 0.4.
    pub v_max: f32,
    /// Maximum turn rate (rad/s). Paper: 0.5.
    pub psi_dot_max: f32,
    /// Sense/act interval (s). Paper: 0.5 (2 Hz).
    pub dt: f32,
    /// Steps per run: T / dt (paper: 1200 s / 0.5 s = 2400).
    pub steps: u32,
    /// Maximum measurable concentration c_max. Paper: 255.
    pub c_max: f32,
    /// Initial value of the low-pass filter c_f. Spec: 1.0.
    pub cf_init: f32,
    /// c_f <- cf_alpha * c_f + (1 - cf_alpha) * c. Paper: 0.9.
    pub cf_alpha: f32,
    /// "Close to the source" radius (m). Paper: 6.
    pub near_radius: f32,
    /// Start box for `--start random` (paper: x in [56, 80], y in [0, 80]).
    pub random_box: [f32; 4],
    /// Start box for `--start plume` (paper: x in [40, 60], y in [25, 55]).
    pub plume_box: [f32; 4],
}

impl Default for RobotParams {
    fn default() -> Self {
        RobotParams {
            v_max: 0.4,
            psi_dot_max: 0.5,
            dt: 0.5,
            steps: 2400,
            c_max: 255.0,
            cf_init: 1.0,
            cf_alpha: 0.9,
            near_radius: 6.0,
            random_box: [56.0, 80.0, 0.0, 80.0],
            plume_box: [40.0, 60.0, 25.0, 55.0],
        }
    }
}

/// Weights of the cost (paper Eq. 8-12); the cost is minimised.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct CostParams {
    pub w_d: f32,
    pub w_c: f32,
    pub b1: f32,
    pub b2: f32,
    pub w_s: f32,
}

impl Default for CostParams {
    fn default() -> Self {
        CostParams {
            w_d: 1.0,
            w_c: 2.0,
            b1: 50.0,
            b2: 50.0,
            w_s: 150.0,
        }
    }
}

fn default_train_seeds() -> [u64; 3] {
    [1, 2, 3]
}
fn default_test_seed() -> u64 {
    4
}

/// Every parameter of the plume model (see `src/plume/mod.rs` for the model).
/// Units: metres, seconds, concentration in u8 units before quantisation.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PlumeParams {
    /// Side of the square plume area (m). Paper: 80.
    pub area: f32,
    /// Concentration grid cell (m). About 0.5.
    pub cell: f32,
    /// Random-toroid border around the plume area, zero odor (m). Paper: 20.
    pub border: f32,
    /// Source position inside the plume area (m).
    pub source: [f32; 2],
    /// Recorded frames (2 Hz for 1200 s = 2400).
    pub frames: u32,
    /// Frame interval and simulation step (s). Paper: 0.5.
    pub dt: f32,
    /// Simulated time before frame 0 so that the plume is developed (s).
    pub spinup_s: f32,

    /// Mean wind toward +x (m/s).
    pub wind_mean: f32,
    /// Spacing of the wind grid that covers plume area and border (m).
    pub wind_cell: f32,
    /// Correlation time of the coloured-noise inflow (s).
    pub wind_tau_s: f32,
    /// Speed at which inflow disturbances travel downwind (m/s).
    pub wind_wave_speed: f32,
    /// Std of the along-wind gust u' (m/s).
    pub gust_sigma: f32,
    /// Std of the uniform cross-wind meander v' (m/s).
    pub meander_sigma: f32,
    /// Std of the cross-wind shear mode amplitude (m/s).
    pub shear_sigma: f32,
    /// Wavelength of the cross-wind shear mode across y (m).
    pub shear_wavelength: f32,
    /// Std of each component of the eddy velocity (m/s): a divergence-free
    /// coloured-noise field (the curl of a stream function on the wind grid)
    /// that stirs neighbouring filaments into patches and strands.
    pub eddy_sigma: f32,
    /// Correlation time of the eddy field (s).
    pub eddy_tau_s: f32,

    /// Interval between instantaneous releases (s). Paper: 6 (1/6 Hz).
    pub release_period_s: f32,
    /// Filaments emitted by one release.
    #[serde(default = "fil::filaments_per_puff")]
    pub filaments_per_puff: u32,
    /// Filament slots are recycled after this long (s).
    #[serde(default = "fil::puff_lifetime_s")]
    pub puff_lifetime_s: f32,
    /// Peak concentration of a filament at release (u8 units).
    #[serde(default = "fil::peak0")]
    pub peak0: f32,
    /// Filament radius at release (m).
    #[serde(default = "fil::r0")]
    pub r0: f32,
    /// Filament growth: R^2 = r0^2 + growth * age (m^2/s).
    #[serde(default = "fil::growth")]
    pub growth: f32,
    /// Turbulent diffusivity of each filament's centre-relative random walk (m^2/s).
    #[serde(default = "fil::eddy_diffusivity")]
    pub eddy_diffusivity: f32,
    /// Std of the filaments' position jitter at release (m).
    #[serde(default = "fil::init_spread")]
    pub init_spread: f32,
    /// Contributions below this concentration are dropped (u8 units).
    #[serde(default = "fil::cutoff")]
    pub cutoff: f32,

    /// Which model makes the concentration: `filaments` (Lagrangian
    /// filaments rasterised per frame; the fields above from
    /// `filaments_per_puff` on) or `field` (advection-diffusion of a
    /// concentration field on the cell grid; the `[plume.field]` table).
    /// Absent means `filaments`, the model of every file written before the
    /// field model existed (a preset file laid over a built-in preset
    /// takes the built-in's model instead, unless it sets a filament-only
    /// parameter: `protocol::run_config`). Always written.
    #[serde(default)]
    pub model: PlumeModelKind,
    /// Parameters of the field model (`model = "field"`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub field: Option<FieldParams>,
    /// Scenario files (an imported movie, `gpuevo plume import`) to use
    /// instead of generating the seeds' scenarios ([`ScenarioFiles`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scenario_files: Option<ScenarioFiles>,
}

/// Concentrations below this (u8 units) are set to zero after each
/// sub-step (WGSL: `FIELD_FLUSH`, generated from this constant; `plume::field` uses it). Without it
/// both schemes spread non-zero values one cell per sub-step until the
/// whole world holds tiny (eventually subnormal) values; with it the field
/// is exactly zero away from the plume, which the CPU sub-steps skip. The
/// mass it removes is below 1e-9 x the cells at the plume's edge per
/// sub-step (about 1e-5 of a release per step).
pub const FIELD_FLUSH: f32 = 1e-9;

/// The plume model (`[plume] model`).
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize, clap::ValueEnum,
)]
#[serde(rename_all = "lowercase")]
pub enum PlumeModelKind {
    /// Lagrangian filaments (Farrell et al. 2002), rasterised per frame.
    #[default]
    Filaments,
    /// A concentration field advected by the wind and diffused on the cell
    /// grid (the paper's kind of model).
    Field,
}

impl PlumeModelKind {
    pub fn name(self) -> &'static str {
        match self {
            PlumeModelKind::Filaments => "filaments",
            PlumeModelKind::Field => "field",
        }
    }
}

impl std::fmt::Display for PlumeModelKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(self.name())
    }
}

/// Where the field meets the edge of the world.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FieldBoundary {
    /// Odor leaves with the wind and by diffusion; clean air flows in.
    #[default]
    Outflow,
    /// No flux through the edge (mass is conserved without decay; tests).
    Closed,
}

/// The field model (`[plume.field]`): a concentration c (u8 units before
/// quantisation) on the cell grid over the whole world (plume area and
/// border), advanced every `dt` in `substeps` sub-steps of donor-cell
/// upwind advection by the wind, explicit diffusion and first-order decay;
/// an instantaneous Gaussian release at the source every
/// `release_period_s`. See `src/plume/field.rs`.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FieldParams {
    /// Diffusivity along the mean wind, x (m^2/s): molecular plus turbulent.
    pub diffusivity_along: f32,
    /// Diffusivity across the mean wind, y (m^2/s).
    pub diffusivity_cross: f32,
    /// First-order decay rate of the "reactions" (1/s).
    pub decay_per_s: f32,
    /// Mass of one release (u8 units x m^2: the integral of c over the area).
    pub release_mass: f32,
    /// Standard deviation of the released Gaussian (m).
    pub release_sigma: f32,
    /// Sub-steps per step dt (stability: see `speed_cap`).
    pub substeps: u32,
    /// Cap on |u| + |v| of the velocity that carries the odor (m/s); the
    /// wind sensor reads the uncapped wind. The scheme stays positive (and
    /// so stable) when f speed_cap h / cell + 2 (D_along + D_cross) h /
    /// cell^2 <= 1 with h = dt / substeps (f = 1 for upwind advection, 2 for
    /// MC); parameters that break it are refused.
    pub speed_cap: f32,
    #[serde(default)]
    pub boundary: FieldBoundary,
    /// The advection scheme: `upwind` (first-order donor cell, diffusive)
    /// or `mc` (second order, monotonized-central limited slopes: sharper
    /// puffs, twice the sub-steps).
    #[serde(default, skip_serializing_if = "FieldAdvection::is_upwind")]
    pub advection: FieldAdvection,
}

/// How the field model advects (`[plume.field] advection`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FieldAdvection {
    /// First-order donor-cell upwind.
    #[default]
    Upwind,
    /// Second-order upwind with monotonized-central (MC) limited slopes.
    Mc,
}

impl FieldAdvection {
    pub fn is_upwind(&self) -> bool {
        *self == FieldAdvection::Upwind
    }
    /// Largest outflow per unit Courant number: 1 for donor cell, 2 for MC
    /// (a limited face value is at most twice the cell's value).
    pub fn outflow_factor(self) -> f64 {
        match self {
            FieldAdvection::Upwind => 1.0,
            FieldAdvection::Mc => 2.0,
        }
    }
}

impl FieldParams {
    /// The stability number f speed_cap h / cell + 2 (D_x + D_y) h / cell^2
    /// (at most 1 for a positive scheme; f = 1 for upwind, 2 for MC).
    pub fn stability_number(&self, dt: f32, cell: f32) -> f64 {
        let h = dt as f64 / self.substeps.max(1) as f64;
        let c = cell as f64;
        self.advection.outflow_factor() * self.speed_cap as f64 * h / c
            + 2.0 * (self.diffusivity_along as f64 + self.diffusivity_cross as f64) * h / (c * c)
    }

    /// The fewest sub-steps that keep the scheme stable.
    pub fn min_substeps(&self, dt: f32, cell: f32) -> u32 {
        let one = FieldParams {
            substeps: 1,
            ..self.clone()
        };
        one.stability_number(dt, cell).ceil().max(1.0) as u32
    }

    pub fn validate(&self, dt: f32, cell: f32) -> std::result::Result<(), String> {
        let nonneg = |name: &str, v: f32| -> std::result::Result<(), String> {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(format!("plume.field.{name} must be a number >= 0, got {v}"))
            }
        };
        let pos = |name: &str, v: f32| -> std::result::Result<(), String> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(format!(
                    "plume.field.{name} must be a positive number, got {v}"
                ))
            }
        };
        nonneg("diffusivity_along", self.diffusivity_along)?;
        nonneg("diffusivity_cross", self.diffusivity_cross)?;
        nonneg("decay_per_s", self.decay_per_s)?;
        pos("release_mass", self.release_mass)?;
        pos("release_sigma", self.release_sigma)?;
        pos("speed_cap", self.speed_cap)?;
        if !(1..=256).contains(&self.substeps) {
            return Err(format!(
                "plume.field.substeps must be in 1..=256, got {}",
                self.substeps
            ));
        }
        let s = self.stability_number(dt, cell);
        if s > 1.0 {
            return Err(format!(
                "plume.field breaks the stability limit: f speed_cap h / cell + 2 (diffusivity_along + diffusivity_cross) h / cell^2 = {s:.3} > 1 (f = 1 upwind, 2 mc) (h = dt / substeps = {:.4} s); use substeps >= {}, or a lower speed_cap or diffusivity",
                dt / self.substeps as f32,
                self.min_substeps(dt, cell)
            ));
        }
        Ok(())
    }
}

/// Defaults of the filament-only parameters, so that a field preset may
/// leave them out (they are the low filament preset's values).
mod fil {
    pub fn filaments_per_puff() -> u32 {
        30
    }
    pub fn puff_lifetime_s() -> f32 {
        150.0
    }
    pub fn peak0() -> f32 {
        150.0
    }
    pub fn r0() -> f32 {
        0.6
    }
    pub fn growth() -> f32 {
        0.2
    }
    pub fn eddy_diffusivity() -> f32 {
        0.1
    }
    pub fn init_spread() -> f32 {
        0.4
    }
    pub fn cutoff() -> f32 {
        0.05
    }
}

impl Preset {
    /// Loads a built-in preset.
    pub fn builtin(kind: PresetKind) -> Result<Preset> {
        Preset::from_toml(kind.text(), &format!("built-in preset '{kind}'"))
    }

    /// The built-in preset `kind` with plume model `model`: the default
    /// preset, or its twin with the other model (`configs/<preset>-filaments.toml`).
    pub fn builtin_with_model(kind: PresetKind, model: PlumeModelKind) -> Result<Preset> {
        let q = Preset::from_toml(
            kind.text_for_model(model),
            &format!("built-in {kind} preset with the {model} model"),
        )?;
        if q.plume.model != model {
            return Err(Error::Config(format!(
                "no built-in {kind} preset with the {model} model"
            )));
        }
        Ok(q)
    }

    /// The seeds of a scenario set: the three training scenarios or the test one.
    pub fn seeds(&self, set: ScenarioSet) -> Vec<u64> {
        match set {
            ScenarioSet::Test => vec![self.test_seed],
            ScenarioSet::Train => self.train_seeds.to_vec(),
        }
    }

    /// Which built-in preset this is by name (`None` for a user's own).
    pub fn kind(&self) -> Option<PresetKind> {
        PresetKind::from_name(&self.name)
    }

    /// Parses and validates a preset from TOML text.
    pub fn from_toml(text: &str, origin: &str) -> Result<Preset> {
        let p: Preset =
            toml::from_str(text).map_err(|e| Error::Config(format!("{origin}: {e}")))?;
        p.validate()
            .map_err(|e| Error::Config(format!("{origin}: {e}")))?;
        Ok(p)
    }

    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).expect("preset serialises")
    }

    pub fn validate(&self) -> std::result::Result<(), String> {
        self.plume.validate()?;
        let r = &self.robot;
        for (n, v) in [
            ("v_max", r.v_max),
            ("psi_dot_max", r.psi_dot_max),
            ("dt", r.dt),
            ("c_max", r.c_max),
            ("cf_init", r.cf_init),
            ("near_radius", r.near_radius),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("robot.{n} must be a positive number, got {v}"));
            }
        }
        if !(0.0..1.0).contains(&r.cf_alpha) {
            return Err(format!(
                "robot.cf_alpha must be in [0, 1), got {}",
                r.cf_alpha
            ));
        }
        if r.psi_dot_max * r.dt > 0.5 {
            return Err("robot.psi_dot_max * robot.dt must be at most 0.5 rad per step".into());
        }
        if r.steps == 0 {
            return Err("robot.steps must be at least 1".into());
        }
        if (r.dt - self.plume.dt).abs() > 1e-6 {
            return Err(format!(
                "robot.dt ({}) must equal plume.dt ({}): robots sense one frame per step",
                r.dt, self.plume.dt
            ));
        }
        if r.steps > self.plume.frames {
            return Err(format!(
                "robot.steps ({}) exceeds the scenario's frames ({})",
                r.steps, self.plume.frames
            ));
        }
        let (lo, hi) = (-self.plume.border, self.plume.area + self.plume.border);
        for (n, b) in [("random_box", r.random_box), ("plume_box", r.plume_box)] {
            if !(b.iter().all(|v| v.is_finite()) && b[0] <= b[1] && b[2] <= b[3]) {
                return Err(format!(
                    "robot.{n} must be [x_lo, x_hi, y_lo, y_hi] with lo <= hi"
                ));
            }
            if b.iter().any(|&v| v < lo || v > hi) {
                return Err(format!(
                    "robot.{n} = {b:?} must lie inside the world [{lo}, {hi}] m (plume area and border)"
                ));
            }
        }
        let c = &self.cost;
        for (n, v) in [
            ("w_d", c.w_d),
            ("w_c", c.w_c),
            ("b1", c.b1),
            ("b2", c.b2),
            ("w_s", c.w_s),
        ] {
            if !v.is_finite() {
                return Err(format!("cost.{n} must be a finite number"));
            }
        }
        Ok(())
    }
}

impl PlumeParams {
    pub fn validate(&self) -> std::result::Result<(), String> {
        let pos = |name: &str, v: f32| -> std::result::Result<(), String> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(format!("plume.{name} must be a positive number, got {v}"))
            }
        };
        let nonneg = |name: &str, v: f32| -> std::result::Result<(), String> {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(format!("plume.{name} must be >= 0, got {v}"))
            }
        };
        pos("area", self.area)?;
        pos("cell", self.cell)?;
        nonneg("border", self.border)?;
        pos("dt", self.dt)?;
        nonneg("spinup_s", self.spinup_s)?;
        pos("wind_mean", self.wind_mean)?;
        pos("wind_cell", self.wind_cell)?;
        pos("wind_tau_s", self.wind_tau_s)?;
        pos("wind_wave_speed", self.wind_wave_speed)?;
        nonneg("gust_sigma", self.gust_sigma)?;
        nonneg("meander_sigma", self.meander_sigma)?;
        nonneg("shear_sigma", self.shear_sigma)?;
        pos("shear_wavelength", self.shear_wavelength)?;
        nonneg("eddy_sigma", self.eddy_sigma)?;
        pos("eddy_tau_s", self.eddy_tau_s)?;
        pos("release_period_s", self.release_period_s)?;
        pos("puff_lifetime_s", self.puff_lifetime_s)?;
        pos("peak0", self.peak0)?;
        pos("r0", self.r0)?;
        nonneg("growth", self.growth)?;
        nonneg("eddy_diffusivity", self.eddy_diffusivity)?;
        nonneg("init_spread", self.init_spread)?;
        pos("cutoff", self.cutoff)?;
        if self.frames == 0 {
            return Err("plume.frames must be at least 1".into());
        }
        match (self.model, &self.field) {
            (PlumeModelKind::Field, None) => {
                return Err("plume.model = \"field\" needs a [plume.field] table".into())
            }
            (PlumeModelKind::Field, Some(f)) => {
                f.validate(self.dt, self.cell)?;
                let b = (self.border / self.cell).round();
                if (b * self.cell - self.border).abs() > 1e-3 {
                    return Err(format!(
                        "plume.border / plume.cell must be a whole number of cells for the field model, got {}",
                        self.border / self.cell
                    ));
                }
            }
            (PlumeModelKind::Filaments, Some(_)) => {
                return Err(
                    "plume.field is set but plume.model is \"filaments\": set model = \"field\" or remove the table".into(),
                )
            }
            _ => {}
        }
        if self.filaments_per_puff == 0 || self.filaments_per_puff > 4096 {
            return Err("plume.filaments_per_puff must be in 1..=4096".into());
        }
        let n = (self.area / self.cell).round();
        if (n * self.cell - self.area).abs() > 1e-3 || !(n as u32).is_multiple_of(4) || n > 4096.0 {
            return Err(format!(
                "plume.area / plume.cell must be a whole multiple of 4 cells (at most 4096), got {}",
                self.area / self.cell
            ));
        }
        let steps = (self.release_period_s / self.dt).round();
        if (steps * self.dt - self.release_period_s).abs() > 1e-4 || steps < 1.0 {
            return Err("plume.release_period_s must be a whole number of steps dt".into());
        }
        for (i, s) in self.source.iter().enumerate() {
            if !(s.is_finite() && *s >= 0.0 && *s <= self.area) {
                return Err(format!(
                    "plume.source[{i}] must lie inside the plume area, got {s}"
                ));
            }
        }
        // physical and size limits, so that no size derived from the
        // parameters can overflow or ask for absurd amounts of memory
        let at_most =
            |name: &str, v: f64, max: f64, unit: &str| -> std::result::Result<(), String> {
                if v <= max {
                    Ok(())
                } else {
                    Err(format!(
                        "plume.{name} must be at most {max} {unit}, got {v}"
                    ))
                }
            };
        at_most("area", self.area as f64, LIMITS.area_m, "m")?;
        at_most("border", self.border as f64, LIMITS.border_m, "m")?;
        at_most("spinup_s", self.spinup_s as f64, LIMITS.time_s, "s")?;
        at_most(
            "puff_lifetime_s",
            self.puff_lifetime_s as f64,
            LIMITS.time_s,
            "s",
        )?;
        at_most("frames", self.frames as f64, LIMITS.frames as f64, "frames")?;
        if self.dt < LIMITS.min_dt_s {
            return Err(format!(
                "plume.dt must be at least {} s, got {}",
                LIMITS.min_dt_s, self.dt
            ));
        }
        let span = (self.area + 2.0 * self.border) as f64;
        let nodes = (span / self.wind_cell as f64).ceil() + 1.0;
        if nodes > LIMITS.wind_nodes_per_side as f64 {
            return Err(format!(
                "plume.wind_cell = {} m gives {nodes} wind-grid nodes per side; at most {} (use a coarser wind_cell)",
                self.wind_cell, LIMITS.wind_nodes_per_side
            ));
        }
        let steps = (self.spinup_s / self.dt).round() as f64 + self.frames as f64;
        let lag = (span / (nodes - 1.0)) / (self.wind_wave_speed as f64 * self.dt as f64) * nodes;
        if steps + lag > LIMITS.frames as f64 * 4.0 {
            return Err(format!(
                "spin-up plus frames ({steps} steps) and the inflow delay across the grid ({lag:.0} steps) exceed {} steps: lower spinup_s or frames, or raise wind_wave_speed",
                LIMITS.frames * 4
            ));
        }
        let puffs = (self.puff_lifetime_s / self.release_period_s).ceil() as f64;
        let slots = puffs * self.filaments_per_puff as f64;
        if slots > LIMITS.filament_slots as f64 {
            return Err(format!(
                "puff_lifetime_s / release_period_s x filaments_per_puff = {slots} filament slots; at most {} (shorten puff_lifetime_s or use fewer filaments)",
                LIMITS.filament_slots
            ));
        }
        Ok(())
    }
}

/// Bounds on the parameters (far beyond any physical use), so that every
/// size derived from a configuration fits its integer type and memory.
pub struct Limits {
    pub area_m: f64,
    pub border_m: f64,
    pub time_s: f64,
    pub min_dt_s: f32,
    pub frames: u32,
    pub wind_nodes_per_side: u32,
    pub filament_slots: u32,
}

pub const LIMITS: Limits = Limits {
    area_m: 2048.0,
    border_m: 1000.0,
    time_s: 86_400.0,
    min_dt_s: 1e-3,
    frames: 1_000_000,
    wind_nodes_per_side: 2048,
    filament_slots: 1 << 20,
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_presets_load_and_validate() {
        let low = Preset::builtin(PresetKind::Low).unwrap();
        let high = Preset::builtin(PresetKind::High).unwrap();
        assert_eq!(low.name, "low");
        assert_eq!(high.name, "high");
        assert_eq!(low.c_thr, 0);
        assert_eq!(high.c_thr, 20);
        assert_eq!(low.plume.frames, 2400);
        assert_eq!(low.plume.dt, 0.5);
        assert_eq!(low.plume.area, 80.0);
        assert_eq!(low.plume.border, 20.0);
        assert_eq!(low.plume.release_period_s, 6.0);
    }

    #[test]
    fn roundtrip_toml() {
        let low = Preset::builtin(PresetKind::Low).unwrap();
        let again = Preset::from_toml(&low.to_toml(), "roundtrip").unwrap();
        assert_eq!(low, again);
    }

    fn low_kind() -> Option<PresetKind> {
        Preset::builtin(PresetKind::Low).unwrap().kind()
    }

    #[test]
    fn unknown_preset_and_bad_values_are_errors() {
        assert_eq!(PresetKind::from_name("medium"), None);
        assert_eq!(low_kind(), Some(PresetKind::Low));
        let bad = PRESET_LOW.replace("dt = 0.5", "dt = -1.0");
        let e = Preset::from_toml(&bad, "test").unwrap_err().to_string();
        assert!(e.contains("plume.dt"), "{e}");
        let unknown = format!("{PRESET_LOW}\nbogus = 3\n");
        assert!(Preset::from_toml(&unknown, "test").is_err());
    }
}
