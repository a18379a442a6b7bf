//! clap structs: parsing only, no behaviour. Each command's options are
//! resolved in one step by its command module (defaults live with the
//! library types they belong to and are quoted into the help from there).

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};

use crate::config::PresetKind;
use crate::eval::StartMode;
use crate::gpu::BackendChoice;
use crate::protocol::config::Overrides;
use crate::protocol::optimize::OPTIMIZE_DEFAULTS;

#[derive(Parser, Debug)]
#[command(
    name = "gpuevo",
    version,
    about = "Evolve CTRNN odor-source-localisation controllers in turbulent plumes, in parallel on the GPU",
    long_about = "gpuevo reproduces de Croon et al. (2013): robots with one chemical and one wind \
                  sensor, driven by evolved CTRNNs, find the source of a turbulent odor plume. \
                  Plumes and robots are simulated in WGSL compute shaders (any GPU through wgpu), \
                  with a native multi-core CPU path that computes the same maths."
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Generate, inspect and render plume scenarios.
    #[command(subcommand)]
    Plume(PlumeCmd),
    /// Evolve CTRNN controllers with the paper's GA and protocol (the main job).
    Evolve(EvolveArgs),
    /// The silkworm moth benchmark strategy.
    #[command(subcommand)]
    Moth(MothCmd),
    /// The FSM re-implementations of the evolved behaviours.
    #[command(subcommand)]
    Fsm(FsmCmd),
    /// Compare an evolved champion with the optimised moth and the FSM (paper 3.2, 4.2).
    Compare(CompareArgs),
    /// Evaluate one genome (JSON) on a preset's scenarios.
    Eval(EvalArgs),
    /// List the GPU adapters wgpu can see and what --backend auto picks.
    Adapters,
    /// Measure throughput (robot-steps/s; plume frames/s with --what plume) per backend.
    Bench(BenchArgs),
}

#[derive(Args, Debug, Clone, Copy)]
pub struct BackendArg {
    /// Where to compute: auto (a hardware GPU if present, else the native CPU
    /// path), gpu (any wgpu adapter, software ones included), cpu.
    #[arg(long, value_enum, env = "GPUEVO_BACKEND", default_value_t = BackendChoice::Auto)]
    pub backend: BackendChoice,
}

/// A built-in preset, or a preset file instead.
#[derive(Args, Debug, Clone)]
pub struct PresetArg {
    /// Turbulence preset: low (diffuse plume, C_thr 0) or high (filaments, C_thr 20).
    #[arg(long, value_enum, default_value_t = PresetKind::Low)]
    pub preset: PresetKind,
    /// Preset file (TOML, as configs/low.toml) to use instead of a built-in preset.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
}

#[derive(Subcommand, Debug)]
pub enum PlumeCmd {
    /// Generate one scenario (2400 frames at 2 Hz by default) and write it to a file.
    Generate(GenerateArgs),
    /// Print statistics of a scenario file (sensed fraction, wind, ...).
    Stats(StatsArgs),
    /// Render a frame to PNG, or an animation to GIF.
    Render(RenderArgs),
}

#[derive(Args, Debug)]
pub struct GenerateArgs {
    #[command(flatten)]
    pub preset: PresetArg,
    /// Scenario seed (a non-negative integer).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output scenario file.
    #[arg(long)]
    pub out: PathBuf,
    /// Number of frames (overrides the preset; 2400 = 1200 s at 2 Hz).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub frames: Option<u32>,
    #[command(flatten)]
    pub backend: BackendArg,
}

#[derive(Args, Debug)]
pub struct StatsArgs {
    /// Scenario file written by `gpuevo plume generate`.
    pub file: PathBuf,
    /// Sensing threshold C_thr: readings below it count as 0.
    #[arg(long, default_value_t = 0)]
    pub threshold: u8,
    /// Also the sensed fraction (and mean reading) per 8 m band along x (JSON key `by_x`).
    #[arg(long)]
    pub by_x: bool,
    /// Also the mean reading within R m of the source (JSON key `near`).
    #[arg(long, value_name = "R")]
    pub near: Option<f32>,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct RenderArgs {
    /// Scenario file written by `gpuevo plume generate`.
    pub file: PathBuf,
    /// Output image (PNG, or GIF with --gif).
    #[arg(long)]
    pub out: PathBuf,
    /// Frame to render (the first frame of the animation with --gif).
    #[arg(long, default_value_t = 0)]
    pub frame: u32,
    /// Write an animated GIF instead of a PNG.
    #[arg(long)]
    pub gif: bool,
    /// With --gif: use every K-th frame.
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u32).range(1..))]
    pub every: u32,
    /// With --gif: at most this many frames.
    #[arg(long, default_value_t = 300, value_parser = clap::value_parser!(u32).range(1..))]
    pub max_frames: u32,
    /// Show readings at or above this threshold in black (paper Fig. 16); 0 shows grey levels.
    #[arg(long, default_value_t = 0)]
    pub threshold: u8,
    /// Pixels per cell.
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=16))]
    pub scale: u32,
}

#[derive(Args, Debug)]
#[command(
    after_help = "Outputs in DIR: config.toml, generations.csv, best_per_generation.jsonl, champion.json, \
results.json, results.md, fitness.png, checkpoint.json. Scenarios are generated on first use and cached \
(--cache, default $GPUEVO_CACHE or ~/.cache/gpuevo)."
)]
pub struct EvolveArgs {
    #[command(flatten)]
    pub run: Overrides,
    /// Output folder (default runs/<preset>-seed<seed>-<time>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Run configuration (TOML; any subset of config.toml's fields). Flags win over the file.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Continue the run in DIR from its last checkpoint (only --backend and --cache may be given with it).
    #[arg(long, value_name = "DIR", conflicts_with_all = ["Overrides", "out", "config"])]
    pub resume: Option<PathBuf>,
    /// Overwrite a non-empty output folder.
    #[arg(long)]
    pub force: bool,
    /// Where to compute: auto (a hardware GPU if present, else the native
    /// CPU path), gpu (any wgpu adapter, software ones included), cpu
    /// (default auto).
    #[arg(long, value_enum, env = "GPUEVO_BACKEND")]
    pub backend: Option<BackendChoice>,
    /// Scenario cache folder (default: $GPUEVO_CACHE, else ~/.cache/gpuevo).
    #[arg(long)]
    pub cache: Option<PathBuf>,
}

#[derive(Subcommand, Debug)]
pub enum MothCmd {
    /// Optimise the moth's four parameters with the GA on the training scenarios (starts inside the plume).
    Optimize(OptimizeArgs),
    /// Evaluate moth parameters (a file, or the four values) on a preset's scenarios.
    Eval(MothEvalArgs),
}

#[derive(Args, Debug)]
#[command(group(clap::ArgGroup::new("moth_params").required(true).multiple(true).args(["params", "t_m", "v", "c_m", "turn"])))]
pub struct MothEvalArgs {
    #[command(flatten)]
    pub preset: PresetArg,
    /// Moth parameter file (from `gpuevo moth optimize`).
    #[arg(long, conflicts_with_all = ["t_m", "v", "c_m", "turn"])]
    pub params: Option<PathBuf>,
    /// Surge time t_m (s), [0, 10]; with --v, --c-m and --turn.
    #[arg(long = "t-m", requires_all = ["v", "c_m", "turn"])]
    pub t_m: Option<f32>,
    /// Speed (m/s), [0, 1].
    #[arg(long, requires_all = ["t_m", "c_m", "turn"])]
    pub v: Option<f32>,
    /// Detection threshold C_m, [0, 100].
    #[arg(long = "c-m", requires_all = ["t_m", "v", "turn"])]
    pub c_m: Option<f32>,
    /// Turn rate (deg/s), [0, 72].
    #[arg(long, requires_all = ["t_m", "v", "c_m"])]
    pub turn: Option<f32>,
    #[command(flatten)]
    pub common: StrategyEvalArgs,
}

/// What `moth eval` and `fsm eval` share.
#[derive(Args, Debug)]
pub struct StrategyEvalArgs {
    /// Number of runs (spread evenly over the scenarios).
    #[arg(long, default_value_t = 1000, value_parser = clap::value_parser!(u32).range(1..))]
    pub runs: u32,
    /// Start positions: plume (x in [40, 60], y in [25, 55]) or random (x in [56, 80], y in [0, 80]).
    #[arg(long, value_enum)]
    pub start: Option<crate::eval::StartMode>,
    /// Evaluate on the test scenario or the three training scenarios.
    #[arg(long, value_enum, default_value_t = ScenarioSet::Test)]
    pub scenario: ScenarioSet,
    /// Seed of the start positions and toroid draws.
    #[arg(long, default_value_t = 2013)]
    pub seed: u64,
    /// Scenario cache folder (default: $GPUEVO_CACHE, else ~/.cache/gpuevo).
    #[arg(long)]
    pub cache: Option<PathBuf>,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct FsmEvalArgs {
    /// The preset (low: FSM-low, high: FSM-high) or a preset file.
    #[command(flatten)]
    pub preset: PresetArg,
    /// FSM parameter file (from `gpuevo fsm optimize`); default: the built-in parameters.
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// FSM-high only: where it searches (default right: the paper's, toward
    /// the bottom left for wind toward +x).
    #[arg(long, value_enum)]
    pub side: Option<crate::strategies::fsm::SearchSide>,
    #[command(flatten)]
    pub common: StrategyEvalArgs,
}

#[derive(Subcommand, Debug)]
pub enum FsmCmd {
    /// Optimise the preset's FSM parameters with the GA on the training scenarios (random starts).
    Optimize(OptimizeArgs),
    /// Evaluate the preset's FSM (built-in or a parameter file) on its scenarios (random starts by default).
    Eval(FsmEvalArgs),
}

#[derive(Args, Debug)]
pub struct OptimizeArgs {
    /// Turbulence preset: low or high.
    #[command(flatten)]
    pub preset: PresetArg,
    /// Parameter file to write (default moth-<preset>.json or fsm-<preset>.json).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// GA generations.
    #[arg(long, default_value_t = OPTIMIZE_DEFAULTS.generations, value_parser = clap::value_parser!(u32).range(1..))]
    pub generations: u32,
    /// Runs per individual per generation.
    #[arg(long, default_value_t = OPTIMIZE_DEFAULTS.runs, value_parser = clap::value_parser!(u32).range(1..))]
    pub runs: u32,
    /// Post-evaluation runs of each generation's best.
    #[arg(long, default_value_t = OPTIMIZE_DEFAULTS.post_runs, value_parser = clap::value_parser!(u32).range(1..))]
    pub post_runs: u32,
    /// Seed of the GA and the runs' starts.
    #[arg(long, default_value_t = OPTIMIZE_DEFAULTS.seed)]
    pub seed: u64,
    /// Scenario cache folder.
    #[arg(long)]
    pub cache: Option<PathBuf>,
}

#[derive(Args, Debug)]
pub struct CompareArgs {
    /// Turbulence preset: low or high.
    #[arg(long, value_enum, default_value_t = PresetKind::Low)]
    pub preset: PresetKind,
    /// An `evolve` output folder (its champion.json is compared).
    #[arg(long)]
    pub run: PathBuf,
    /// Moth parameter file; without it the moth is optimised first (and cached).
    #[arg(long)]
    pub moth: Option<PathBuf>,
    /// FSM parameter file (from `gpuevo fsm optimize`); default: the built-in FSM parameters.
    #[arg(long)]
    pub fsm: Option<PathBuf>,
    /// Test runs per strategy and start mode.
    #[arg(long, default_value_t = 1000, value_parser = clap::value_parser!(u32).range(1..))]
    pub runs: u32,
    /// Seed of the test starts and the bootstrap.
    #[arg(long, default_value_t = 2013)]
    pub seed: u64,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Scenario cache folder.
    #[arg(long)]
    pub cache: Option<PathBuf>,
    #[command(flatten)]
    pub backend: BackendArg,
}

/// Which scenarios of a preset.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ScenarioSet {
    /// The test scenario (the 4th seed).
    Test,
    /// The three training scenarios.
    Train,
}

#[derive(Args, Debug)]
pub struct EvalArgs {
    /// Genome file: {"format": "gpuevo-genome", "version": 1, "genes": [204 numbers]}.
    pub genome: PathBuf,
    #[command(flatten)]
    pub preset: PresetArg,
    /// Evaluate on the test scenario or the three training scenarios.
    #[arg(long, value_enum, default_value_t = ScenarioSet::Test)]
    pub scenario: ScenarioSet,
    /// Number of runs (spread evenly over the scenarios).
    #[arg(long, default_value_t = 1000, value_parser = clap::value_parser!(u32).range(1..))]
    pub runs: u32,
    /// Start positions: random (x in [56, 80], y in [0, 80]) or plume (x in [40, 60], y in [25, 55]).
    #[arg(long, value_enum, default_value_t = StartMode::Random)]
    pub start: StartMode,
    /// Seed of the start positions and toroid draws.
    #[arg(long, default_value_t = 2013)]
    pub seed: u64,
    /// Scenario cache folder (default: $GPUEVO_CACHE, else ~/.cache/gpuevo).
    #[arg(long)]
    pub cache: Option<PathBuf>,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub backend: BackendArg,
}

/// What `gpuevo bench` measures.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum BenchWhat {
    All,
    Plume,
    Robots,
}

/// Which backends `gpuevo bench` measures.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum BenchBackends {
    /// cpu, plus gpu when an adapter exists.
    All,
    Cpu,
    Gpu,
}

#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Print a JSON list of rows instead of text.
    #[arg(long)]
    pub json: bool,
    /// Frames generated per plume measurement.
    #[arg(long, default_value_t = 600, value_parser = clap::value_parser!(u32).range(1..))]
    pub frames: u32,
    /// Robot batch sizes to measure (comma-separated).
    #[arg(long, value_delimiter = ',', default_value = "180,4096,65536", value_parser = clap::value_parser!(u64).range(1..))]
    pub batches: Vec<u64>,
    /// What to measure.
    #[arg(long, value_enum, default_value_t = BenchWhat::Robots)]
    pub what: BenchWhat,
    /// Scenario cache folder for the robot bench.
    #[arg(long)]
    pub cache: Option<PathBuf>,
    /// Preset to generate.
    #[arg(long, value_enum, default_value_t = PresetKind::Low)]
    pub preset: PresetKind,
    /// Backends to measure.
    #[arg(long, value_enum, default_value_t = BenchBackends::All)]
    pub backends: BenchBackends,
}
