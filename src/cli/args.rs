//! clap structs: parsing only, no behaviour.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

use crate::gpu::BackendChoice;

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
    #[arg(long, value_enum, env = "GPUEVO_BACKEND", default_value = "auto")]
    pub backend: BackendChoice,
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
    /// Turbulence preset: low (diffuse) or high (filamentous).
    #[arg(long, default_value = "low")]
    pub preset: String,
    /// Preset file (TOML) to use instead of a built-in preset.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Scenario seed (a non-negative integer).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output scenario file.
    #[arg(long)]
    pub out: PathBuf,
    /// Number of frames (overrides the preset; 2400 = 1200 s at 2 Hz).
    #[arg(long)]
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
    #[arg(long, default_value_t = 2)]
    pub every: u32,
    /// With --gif: at most this many frames.
    #[arg(long, default_value_t = 300)]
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
    /// Turbulence preset: low (C_thr 0) or high (C_thr 20). Default: low.
    #[arg(long)]
    pub preset: Option<String>,
    /// Generations (default 400).
    #[arg(long)]
    pub generations: Option<usize>,
    /// Population size mu (default 30).
    #[arg(long)]
    pub pop: Option<usize>,
    /// Parents selected by roulette, lambda (default 6).
    #[arg(long)]
    pub lambda: Option<usize>,
    /// Runs per individual per generation, spread over the 3 training scenarios (default 6).
    #[arg(long)]
    pub runs: Option<u32>,
    /// Master seed; evolution e uses seed + e (default 1).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Independent evolutionary runs stepped in one batch (default 1; the paper ran 6).
    #[arg(long)]
    pub evolutions: Option<u32>,
    /// Post-evaluation runs of every generation's best (default 30).
    #[arg(long)]
    pub post_runs: Option<u32>,
    /// Test runs of the champion, from random starts and inside the plume (default 1000 each).
    #[arg(long)]
    pub test_runs: Option<u32>,
    /// Checkpoint every K generations (default 10).
    #[arg(long)]
    pub checkpoint_every: Option<u32>,
    /// GA: paper-text (paper 2.4 as written: generation-best elite, roulette
    /// of lambda parents) or pygmo (PyGMO 1.x sga: selection of all mu slots,
    /// best-ever elite, population and best ever re-evaluated each
    /// generation). Default paper-text.
    #[arg(long, value_enum, value_name = "VARIANT")]
    pub ga_variant: Option<crate::ga::Variant>,
    /// Selection of the pygmo variant: roulette (default) or best20.
    #[arg(long, value_enum)]
    pub selection: Option<crate::ga::Selection>,
    /// Common random numbers: one set of starts, scenarios and toroid draws
    /// per generation, shared by every individual (`--crn` = `--crn true`).
    #[arg(long, num_args = 0..=1, default_missing_value = "true", value_name = "BOOL")]
    pub crn: Option<bool>,
    /// Output folder (default runs/<preset>-seed<seed>-<time>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Run configuration (TOML; any subset of config.toml's fields). Flags win over the file.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Where to compute: auto, gpu or cpu (default auto).
    #[arg(long, value_enum, env = "GPUEVO_BACKEND")]
    pub backend: Option<BackendChoice>,
    /// Continue the run in DIR from its last checkpoint.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["out", "config", "preset", "generations", "pop", "lambda", "runs", "seed", "evolutions", "post_runs", "test_runs", "checkpoint_every", "ga_variant", "selection", "crn"])]
    pub resume: Option<PathBuf>,
    /// Overwrite a non-empty output folder.
    #[arg(long)]
    pub force: bool,
    /// Scenario cache folder (default: $GPUEVO_CACHE, else ~/.cache/gpuevo).
    #[arg(long)]
    pub cache: Option<PathBuf>,
}

#[derive(Subcommand, Debug)]
pub enum MothCmd {
    /// Optimise the moth's four parameters with the GA on the training scenarios.
    Optimize(MothOptimizeArgs),
}

#[derive(Args, Debug)]
pub struct MothOptimizeArgs {
    /// Turbulence preset: low or high.
    #[arg(long, default_value = "low")]
    pub preset: String,
    /// Parameter file to write (default moth-<preset>.json or fsm-<preset>.json).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// GA generations.
    #[arg(long, default_value_t = 400)]
    pub generations: usize,
    /// Runs per individual per generation (from inside the plume).
    #[arg(long, default_value_t = 6)]
    pub runs: u32,
    /// Post-evaluation runs of each generation's best.
    #[arg(long, default_value_t = 30)]
    pub post_runs: u32,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Scenario cache folder.
    #[arg(long)]
    pub cache: Option<PathBuf>,
}

#[derive(Subcommand, Debug)]
pub enum FsmCmd {
    /// Optimise the preset's FSM parameters with the GA on the training scenarios (random starts).
    Optimize(MothOptimizeArgs),
}

#[derive(Args, Debug)]
pub struct CompareArgs {
    /// Turbulence preset: low or high.
    #[arg(long, default_value = "low")]
    pub preset: String,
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
    #[arg(long, default_value_t = 1000)]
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

#[derive(Args, Debug)]
pub struct EvalArgs {
    /// Genome file: {"format": "gpuevo-genome", "version": 1, "genes": [204 numbers]}.
    pub genome: PathBuf,
    /// Turbulence preset: low or high.
    #[arg(long, default_value = "low")]
    pub preset: String,
    /// Preset file (TOML) instead of a built-in preset.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Evaluate on the test scenario or the three training scenarios.
    #[arg(long, default_value = "test", value_parser = ["test", "train"])]
    pub scenario: String,
    /// Number of runs (spread evenly over the scenarios).
    #[arg(long, default_value_t = 1000)]
    pub runs: u32,
    /// Start positions: random (x in [56, 80], y in [0, 80]) or plume (x in [40, 60], y in [25, 55]).
    #[arg(long, value_enum, default_value = "random")]
    pub start: crate::eval::StartMode,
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

#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Print a JSON list of rows instead of text.
    #[arg(long)]
    pub json: bool,
    /// Frames generated per plume measurement.
    #[arg(long, default_value_t = 600)]
    pub frames: u32,
    /// Robot batch sizes to measure (comma-separated).
    #[arg(long, value_delimiter = ',', default_value = "180,4096,65536")]
    pub batches: Vec<usize>,
    /// What to measure.
    #[arg(long, default_value = "robots", value_parser = ["all", "plume", "robots"])]
    pub what: String,
    /// Scenario cache folder for the robot bench.
    #[arg(long)]
    pub cache: Option<PathBuf>,
    /// Preset to generate.
    #[arg(long, default_value = "low")]
    pub preset: String,
    /// Backends to measure: all (cpu, plus gpu when an adapter exists), cpu or gpu.
    #[arg(long, default_value = "all", value_parser = ["all", "cpu", "gpu"])]
    pub backends: String,
}
