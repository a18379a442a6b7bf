//! clap structs: parsing only, no behaviour. Each command's options are
//! resolved in one step by its command module (defaults live with the
//! library types they belong to and are quoted into the help from there).

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};

use crate::analysis::replace::{PaperTest, With};
use crate::analysis::subject::Source;
use crate::config::{PresetKind, ScenarioSet};
use crate::error::Error;
use crate::eval::StartMode;
use crate::experiments::optimize::OPTIMIZE_DEFAULTS;
use crate::gpu::BackendChoice;
use crate::protocol::run_config::Overrides;
use crate::strategies::StrategyKind;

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
    /// No progress bars or progress lines (results and errors are still printed).
    #[arg(short, long, global = true, conflicts_with = "verbose")]
    pub quiet: bool,
    /// Also print the resolved configuration of a run and each stage's command.
    #[arg(short, long, global = true)]
    pub verbose: bool,
    /// Threads of the CPU backend and the CPU runners (default: all cores).
    #[arg(long, global = true, value_parser = clap::value_parser!(u32).range(1..=4096))]
    pub threads: Option<u32>,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Generate, inspect and render plume scenarios.
    #[command(subcommand)]
    Plume(PlumeCmd),
    /// Evolve CTRNN controllers with the paper's GA and protocol (the main job).
    Evolve(EvolveArgs),
    /// Combine finished evolve runs (a sweep, islands beside independent
    /// evolutions) into one summary table, one row per run and evolution.
    Merge(MergeArgs),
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
    /// The paper's whole protocol for each preset: evolutions, post-evaluation and
    /// tests, the optimised moth, the comparison with moth and FSM, the analyses;
    /// DIR/report.md and DIR/report.json beside the paper's numbers.
    Reproduce(ReproduceArgs),
    /// List the GPU adapters wgpu can see and what --backend auto picks.
    Adapters,
    /// Measure throughput (robot-steps/s; plume frames/s with --what plume) per backend.
    Bench(BenchArgs),
    /// Record one run of a controller: trace.csv, trajectory.png, activations.png, trace.json.
    Trace(TraceArgs),
    /// The paper's analyses of a controller (sections 3.2, 3.3, 4.2); PNG + CSV + JSON into --out.
    #[command(subcommand)]
    Analyze(AnalyzeCmd),
}

#[derive(Args, Debug, Clone, Copy)]
pub struct BackendArg {
    /// Where to compute: auto (a hardware GPU if present, else the native CPU
    /// path), gpu (any wgpu adapter, software ones included), cpu, or the
    /// opt-in cpu-fma (fused multiply-adds: faster, not bit-identical).
    #[arg(long, value_enum, env = "GPUEVO_BACKEND", default_value_t = BackendChoice::Auto)]
    pub backend: BackendChoice,
}

/// A built-in preset, or a preset file instead.
#[derive(Args, Debug, Clone)]
pub struct PresetArg {
    /// Turbulence preset: low (diffuse plume, C_thr 0) or high (filaments,
    /// C_thr 20). Default: the preset a genome file records, else low.
    #[arg(long, value_enum)]
    pub preset: Option<PresetKind>,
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
    /// The calibration table of a preset over several scenario seeds: the
    /// sensed fraction (plume area and world), the readings near and beside
    /// the source, the cross-wind profile, the moth with the paper's
    /// parameters from plume starts and the preset's FSM from random starts;
    /// per seed, then mean and std over seeds.
    Calibrate(CalibrateArgs),
    /// Build a scenario file from a recorded or external plume movie (.npy
    /// arrays): u8 = min(255, round(value * scale)), row 0 of a frame at
    /// y = 0; use it through a preset's [plume.scenario_files] (README,
    /// "Scenarios from recorded plumes").
    Import(ImportArgs),
}

#[derive(Args, Debug)]
pub struct ImportArgs {
    /// Concentration movie: .npy of shape (frames, H, W), uint8 or float32/float64.
    #[arg(long, value_name = "MOVIE.npy")]
    pub conc: PathBuf,
    /// Wind: .npy of shape (frames, H', W', 2) (u, v in m/s per node), or
    /// (1, H', W', 2) for a steady field; default: a constant wind (--wind-mean).
    #[arg(long, value_name = "WIND.npy", conflicts_with = "wind_mean")]
    pub wind: Option<PathBuf>,
    /// Constant wind U,V (m/s) when the recording has none; default: the
    /// preset's mean wind along +x.
    #[arg(
        long,
        value_name = "U,V",
        value_delimiter = ',',
        num_args = 1,
        allow_negative_numbers = true
    )]
    pub wind_mean: Option<Vec<f32>>,
    /// Frame interval of the movie (s).
    #[arg(long, value_name = "S")]
    pub dt: f32,
    /// Side of a movie cell (m).
    #[arg(long, value_name = "M")]
    pub cell: f32,
    /// Source position X,Y (m), inside the plume area.
    #[arg(
        long,
        value_name = "X,Y",
        value_delimiter = ',',
        num_args = 1,
        required = true
    )]
    pub source: Vec<f32>,
    /// Output scenario file.
    #[arg(long)]
    pub out: PathBuf,
    /// Sensor mapping u8 = min(255, round(value * SCALE)); default 1 for
    /// uint8 movies, 255 / max for float movies.
    #[arg(long)]
    pub scale: Option<f64>,
    /// Repeat a movie shorter than the run (frame index modulo its frames).
    #[arg(long = "loop")]
    pub looped: bool,
    /// Resample a movie of another frame interval to the robot's (nearest frame in time).
    #[arg(long)]
    pub resample: bool,
    /// Pad a non-square movie with zeros (at high y or x) to a square.
    #[arg(long)]
    pub pad: bool,
    /// Border of the random toroid around the plume area (m); default: the preset's.
    #[arg(long)]
    pub border: Option<f32>,
    /// Position X,Y (m) of the wind grid's node (0, 0); default 0,0.
    #[arg(
        long,
        value_name = "X,Y",
        value_delimiter = ',',
        num_args = 1,
        allow_negative_numbers = true
    )]
    pub wind_origin: Option<Vec<f32>>,
    /// Spacing of the wind grid's nodes (m); default: the grid spans the movie.
    #[arg(long, value_name = "M")]
    pub wind_cell: Option<f32>,
    /// The scenario's seed (a label in its header).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    #[command(flatten)]
    pub preset: PresetArg,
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
    /// Sensing threshold C_thr: readings below it count as 0 (default: the
    /// C_thr of the preset the scenario was generated with, else 0).
    #[arg(long)]
    pub threshold: Option<u8>,
    /// Also the sensed fraction (and mean reading) per 8 m band along x (JSON key `by_x`).
    #[arg(long)]
    pub by_x: bool,
    /// Also the mean reading within R m of the source (JSON key `near`).
    #[arg(long, value_name = "R")]
    pub near: Option<f32>,
    /// Also, downwind of the source, per 4 m cross-wind band the fraction of
    /// time c >= C_thr, the mean reading, the temporal coefficient of
    /// variation and the temporal std, with the centre's and the border's
    /// CV and std (JSON key `edge`),
    /// and the sensed fraction just upwind and just downwind of the source
    /// (JSON key `source_sides`).
    #[arg(long)]
    pub edge: bool,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct CalibrateArgs {
    #[command(flatten)]
    pub preset: PresetArg,
    /// Scenario seeds, a list and/or ranges (`301-308,104`); default: the
    /// preset's test seed.
    #[arg(long, value_name = "SEEDS")]
    pub seeds: Option<String>,
    /// Runs per seed for the moth and the FSM.
    #[arg(long, default_value_t = 1000, value_parser = clap::value_parser!(u32).range(1..))]
    pub runs: u32,
    /// Seed of the start positions and toroid draws.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// FSM parameter file (from `gpuevo fsm optimize`); default: the built-in parameters.
    #[arg(long, value_name = "FILE")]
    pub fsm_params: Option<PathBuf>,
    /// Scenario cache folder (default: $GPUEVO_CACHE, else ~/.cache/gpuevo).
    #[arg(long)]
    pub cache: Option<PathBuf>,
    #[command(flatten)]
    pub backend: BackendArg,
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
    /// Write an animated GIF instead of a PNG (implied by an --out ending in .gif).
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
    /// CPU path), gpu (any wgpu adapter, software ones included), cpu, or
    /// the opt-in cpu-fma (fused multiply-adds: faster, not bit-identical)
    /// (default auto).
    #[arg(long, value_enum, env = "GPUEVO_BACKEND")]
    pub backend: Option<BackendChoice>,
    /// Scenario cache folder (default: $GPUEVO_CACHE, else ~/.cache/gpuevo).
    #[arg(long)]
    pub cache: Option<PathBuf>,
}

#[derive(Args, Debug)]
#[command(
    after_help = "Each RUN must be a finished `gpuevo evolve` folder whose files match its manifest.json. Prints a Markdown table (every evolution, then per run the best and mean P(d_T <= 6 m) and I/H); with --out DIR also writes merged.csv (for pandas), merged.md, merged.json (format gpuevo-merge, version 1) and manifest.json."
)]
pub struct MergeArgs {
    /// Finished run folders (`gpuevo evolve --out DIR`).
    #[arg(required = true, value_name = "RUN")]
    pub runs: Vec<PathBuf>,
    /// Folder for merged.csv, merged.md, merged.json and manifest.json
    /// (created; it may hold only an earlier merge's files).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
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
    /// Seed of the start positions and toroid draws (every command's seed defaults to 1).
    #[arg(long, default_value_t = 1)]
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
    /// Where scenarios are generated when missing: auto, gpu or cpu (the
    /// strategies themselves run on the CPU runner).
    #[arg(long, value_enum, env = "GPUEVO_BACKEND", default_value_t = BackendChoice::Auto)]
    pub backend: BackendChoice,
    /// Scenario cache folder.
    #[arg(long)]
    pub cache: Option<PathBuf>,
    /// What to minimise: d-t (mean final distance; the moth's, which only
    /// follows plumes), p (1 - P(d_T <= 6 m), ties broken by d_T; the FSMs'
    /// default) or cost (the paper's cost, Eq. 12, as the CTRNNs are evolved on).
    #[arg(long, value_enum)]
    pub objective: Option<crate::experiments::optimize::Objective>,
}

#[derive(Args, Debug)]
pub struct CompareArgs {
    /// Turbulence preset: low or high. Default: the preset the run was evolved on.
    #[arg(long, value_enum)]
    pub preset: Option<PresetKind>,
    /// An `evolve` output folder (its champion.json is compared).
    #[arg(long)]
    pub run: PathBuf,
    /// Moth parameter file; without it the moth is optimised first (and cached).
    #[arg(long)]
    pub moth: Option<PathBuf>,
    /// Generations of that optimisation when no --moth is given (the
    /// paper's 400; a moth of any other number is cached under its own
    /// name, never in place of the default one).
    #[arg(long, default_value_t = OPTIMIZE_DEFAULTS.generations, value_parser = clap::value_parser!(u32).range(1..))]
    pub moth_generations: u32,
    /// FSM parameter file (from `gpuevo fsm optimize`); default: the built-in FSM parameters.
    #[arg(long)]
    pub fsm: Option<PathBuf>,
    /// Test runs per strategy and start mode.
    #[arg(long, default_value_t = 1000, value_parser = clap::value_parser!(u32).range(1..))]
    pub runs: u32,
    /// Seed of the test starts and the bootstrap (every command's seed defaults to 1).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Also write one CSV row per run: strategy,scenario,start_x,start_y,start_psi,d_T,c_mean,passed,ended,mi_norm,cost.
    #[arg(long, value_name = "FILE.csv")]
    pub save_runs: Option<PathBuf>,
    /// Also draw the empirical CDF of d_T per strategy and start kind (PNG).
    #[arg(long, value_name = "FILE.png")]
    pub cdf: Option<PathBuf>,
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
    /// Seed of the start positions and toroid draws (every command's seed defaults to 1).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Scenario cache folder (default: $GPUEVO_CACHE, else ~/.cache/gpuevo).
    #[arg(long)]
    pub cache: Option<PathBuf>,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// Also write one CSV row per run: strategy,scenario,start_x,start_y,start_psi,d_T,c_mean,passed,ended,mi_norm,cost.
    #[arg(long, value_name = "FILE.csv")]
    pub save_runs: Option<PathBuf>,
    #[command(flatten)]
    pub backend: BackendArg,
}

#[derive(Args, Debug)]
pub struct ReproduceArgs {
    /// Presets to reproduce (comma-separated).
    #[arg(long, value_enum, value_delimiter = ',', default_value = "low,high")]
    pub presets: Vec<PresetKind>,
    /// Plume model of the presets: field (the built-in presets) or
    /// filaments (configs/<preset>-filaments.toml). Default: the presets' own.
    #[arg(long, value_enum)]
    pub model: Option<crate::config::PlumeModelKind>,
    /// Evolutions per preset, stepped in one batch (the paper ran 6).
    #[arg(long, default_value_t = 6, value_parser = clap::value_parser!(u32).range(1..=1024))]
    pub evolutions: u32,
    /// Every preset's evolutions as independent runs, the paper's text (with
    /// --restart-stalled G, stalled ones restarted). Default per preset
    /// (docs/GA_STUDY.md, "Stalls"): high, the islands of one archipelago
    /// (PaGMO's ring, one migrant after every eighth of the run: 50 of 400
    /// generations), where about one independent evolution in six settles
    /// in a patrol-and-flag optimum; low, independent evolutions, stalled
    /// ones restarted after every quarter of the run (100 of 400).
    #[arg(long, conflicts_with = "migrate_every")]
    pub independent: bool,
    /// Every preset's evolutions as islands migrating after every G generations.
    #[arg(long, value_name = "G", value_parser = clap::value_parser!(u32).range(1..), conflicts_with = "restart_stalled")]
    pub migrate_every: Option<u32>,
    /// Master seed (evolution e uses seed + e; also the test starts and the bootstrap).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Several master seeds (comma-separated): the whole protocol once per
    /// seed into OUT/seed-<S>/, then one table over the seeds
    /// (OUT/seeds.md, seeds.json, seeds.csv). The moth is optimised once
    /// (it does not depend on the seed) and reused.
    #[arg(long, value_delimiter = ',', conflicts_with = "seed")]
    pub seeds: Vec<u64>,
    /// Generations of the evolutions and of the moth's optimisation (default: the paper's 400).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=100000))]
    pub generations: Option<u64>,
    /// Test runs per strategy and start kind (the paper: 1000).
    #[arg(long, default_value_t = 1000, value_parser = clap::value_parser!(u32).range(1..))]
    pub test_runs: u32,
    /// Every preset's evolutions independent, stalled ones restarted after
    /// every G generations up to half of the run, as `gpuevo evolve
    /// --restart-stalled` (0: never, the paper's protocol).
    #[arg(long, value_name = "G")]
    pub restart_stalled: Option<u32>,
    /// Output folder (continued where it stopped when it exists).
    #[arg(long, default_value = "reproduction")]
    pub out: PathBuf,
    #[arg(long, value_enum, env = "GPUEVO_BACKEND", default_value_t = BackendChoice::Auto)]
    pub backend: BackendChoice,
    /// Scenario cache folder (default: $GPUEVO_CACHE, else ~/.cache/gpuevo).
    #[arg(long)]
    pub cache: Option<PathBuf>,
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
    /// Backends to measure (`--backends` is accepted too).
    #[arg(long = "backend", alias = "backends", value_enum, default_value_t = BenchBackends::All)]
    pub backends: BenchBackends,
    /// With the cpu rows: also measure the opt-in fused-multiply-add CPU
    /// path (`--backend cpu-fma` elsewhere; rows with "backend": "cpu-fma").
    #[arg(long)]
    pub fma: bool,
    /// With --what plume|all: also measure the GPU raster kernel that culls
    /// filaments per tile first (same frames, bit for bit; an extra gpu row
    /// with "raster": "tile-cull").
    #[arg(long)]
    pub raster_cull: bool,
    /// With --what plume|all: the plume model to measure (default: both,
    /// the preset's own and its twin with the other model).
    #[arg(long, value_enum)]
    pub model: Option<crate::config::PlumeModelKind>,
}

/// Which FSM.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum FsmChoice {
    /// FSM-low (paper Fig. 11).
    Low,
    /// FSM-high (paper Fig. 22).
    High,
}

/// The controller an analysis studies, its preset, scenarios and outputs.
#[derive(Args, Debug, Clone)]
pub struct StrategyArgs {
    /// An `evolve` output folder: its champion (champion.json; champion_e<K>.json with --evolution K).
    #[arg(long, value_name = "DIR", conflicts_with_all = ["genome", "moth", "fsm"])]
    pub run: Option<PathBuf>,
    /// With --run: the champion of evolution K instead of the best one.
    #[arg(long, value_name = "K", requires = "run")]
    pub evolution: Option<u32>,
    /// A genome file (JSON) instead of a run folder.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["moth", "fsm"])]
    pub genome: Option<PathBuf>,
    /// A moth parameter file (from `gpuevo moth optimize`).
    #[arg(long, value_name = "FILE", conflicts_with = "fsm")]
    pub moth: Option<PathBuf>,
    /// A built-in FSM with its default parameters.
    #[arg(long, value_enum)]
    pub fsm: Option<FsmChoice>,
    /// Preset (default: the one recorded in the run folder or file; FSM-high: high; else low).
    #[arg(long, value_enum)]
    pub preset: Option<PresetKind>,
    /// Run on the test scenario or the three training scenarios.
    #[arg(long, value_enum, default_value_t = ScenarioSet::Test)]
    pub scenario: ScenarioSet,
    /// Output folder (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Seed of the starts and toroid draws (every command's seed defaults to 1).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Scenario cache folder (default: $GPUEVO_CACHE, else ~/.cache/gpuevo).
    #[arg(long)]
    pub cache: Option<PathBuf>,
    #[command(flatten)]
    pub backend: BackendArg,
}

impl StrategyArgs {
    /// The controller the flags name.
    pub fn source(&self) -> crate::error::Result<Source<'_>> {
        let fsm = self.fsm.map(|f| match f {
            FsmChoice::Low => StrategyKind::FsmLow,
            FsmChoice::High => StrategyKind::FsmHigh,
        });
        let (run, genome, moth) = (
            self.run.as_deref(),
            self.genome.as_deref(),
            self.moth.as_deref(),
        );
        Source::from_flags(run, self.evolution, genome, moth, fsm)
    }
}

#[derive(Args, Debug)]
#[command(
    after_help = "Angles in radians (psi = 0 faces +x, downwind; 3.1416 faces upwind). \
trace.csv columns: t,x,y,psi,c,c_f,s1..s4,h1..h10,o1..o4,v,psi_dot,d (h: hidden activations tanh(y + theta); \
s, h and o empty for the moth and the FSMs)."
)]
pub struct TraceArgs {
    #[command(flatten)]
    pub strategy: StrategyArgs,
    /// Start pose x,y,psi (m, m, rad); must lie in the world [-border, area + border].
    #[arg(
        long,
        value_name = "X,Y,PSI",
        allow_hyphen_values = true,
        conflicts_with = "start_seed"
    )]
    pub start: Option<String>,
    /// Draw the start from this seed (in the --start-mode box) instead of --start.
    #[arg(long, value_name = "N", conflicts_with = "typical")]
    pub start_seed: Option<u64>,
    /// Trace the typical successful run instead: of the first 200 random
    /// starts of --seed on the test scenario, the success (d_T <= 6 m)
    /// whose d_T is closest to the successes' median d_T.
    #[arg(long, conflicts_with = "start")]
    pub typical: bool,
    /// Box of drawn starts: random (x in [56, 80]) or plume (x in [40, 60], y in [25, 55]).
    #[arg(long, value_enum, default_value_t = StartMode::Random)]
    pub start_mode: StartMode,
    /// Which scenario of the set (0-based; test has one, train three).
    #[arg(long, default_value_t = 0)]
    pub scenario_index: u32,
    /// Also write the run as an animated GIF to FILE: the plume's frames
    /// under the path so far (white o4 >= 0, black o4 < 0), the source and
    /// its 6 m circle, the wind the robot reads, the time.
    #[arg(long, value_name = "FILE.gif")]
    pub animate: Option<PathBuf>,
    /// The same as --animate OUT/trajectory.gif.
    #[arg(long)]
    pub gif: bool,
    /// With --animate: one frame every K steps (0.5 s each; 8: 300 frames
    /// for a 1200 s run).
    #[arg(long, alias = "gif-every", default_value_t = 8, value_parser = clap::value_parser!(u32).range(1..))]
    pub every: u32,
    /// With --animate: frames per second of the animation.
    #[arg(long, default_value_t = 15.0, value_parser = parse_fps)]
    pub fps: f32,
}

impl TraceArgs {
    /// `--start` as (x, y, psi).
    pub fn start_pose(&self) -> crate::error::Result<Option<[f32; 3]>> {
        let Some(s) = self.start.as_deref() else {
            return Ok(None);
        };
        let bad = || Error::Input(format!("--start {s}: expected three numbers x,y,psi"));
        let v: Vec<f32> = s
            .split(',')
            .map(|p| p.trim().parse::<f32>())
            .collect::<std::result::Result<_, _>>()
            .map_err(|_| bad())?;
        if v.len() != 3 || v.iter().any(|x| !x.is_finite()) {
            return Err(bad());
        }
        Ok(Some([v[0], v[1], v[2]]))
    }

    /// Where `--animate` or `--gif` puts the animation.
    pub fn gif_path(&self) -> Option<PathBuf> {
        let gif = || self.gif.then(|| self.strategy.out.join("trajectory.gif"));
        self.animate.clone().or_else(gif)
    }
}

fn parse_fps(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(v) if (0.5..=50.0).contains(&v) => Ok(v),
        Ok(v) => Err(format!("{v} is outside 0.5..=50 frames per second")),
        Err(_) => Err(format!("{s} is not a number")),
    }
}

/// Which runs a single-run test uses (`analysis::typical`).
#[derive(Args, Debug, Clone, Copy)]
pub struct SampleArgs {
    /// Random starts the typical run and the pool are chosen from.
    #[arg(long, default_value_t = crate::analysis::typical::CANDIDATES, value_parser = clap::value_parser!(u32).range(1..))]
    pub candidates: u32,
    /// Successful runs of the distribution (the first successes).
    #[arg(long, default_value_t = crate::analysis::typical::POOL as u32, value_parser = clap::value_parser!(u32).range(1..))]
    pub pool: u32,
}

#[derive(Subcommand, Debug)]
pub enum AnalyzeCmd {
    /// Plume search without odor: heading relative to the wind, mean and sd (paper Fig. 8; -51.9 +- 5.0 deg low, -59.0 +- 15.7 high); --all-evolutions for every champion of a run.
    WindAngle(WindAngleArgs),
    /// Generalisation maps: P(d_T <= 6 m), final distance and class (ends / passes / never) from every start cell, on the toroid or in an infinite world (Figs. 7, 18).
    Grid(GridArgs),
    /// Heading relative to the concentration gradient, in odor and over the entire run (paper Figs. 9, 19).
    Gradient(GradientArgs),
    /// Replace CTRNN inputs on a shadow network (the robot drives on the normal one, the copy's o4 is scored): by an independent run's value, a constant, or the paper's tests (3.3, 4.2.3), on random starts, the typical run or the pool of successes.
    Replace(ReplaceArgs),
    /// Artificial puffs without a plume: at t = 200, 350, 380, 456 s with c_f held at 0 and s2 clamped as variants (Fig. 20), and around an artificial source, c = 30 and 75 (Fig. 21).
    Puffs(PuffsArgs),
    /// The paper's sensor replacements for an interval only, on a shadow network: how short a replacement still moves o4 (3.3, 4.2.3).
    IntervalReplace(IntervalArgs),
    /// Correlations of the inputs s1..s4 with the outputs o1..o4 and psi_dot at the same step (3.2.2).
    Correlations(CorrelationsArgs),
    /// Runs on a plume held still, a snapshot frame and an artificial Gaussian plume: the isoline level followed (Fig. 10).
    StaticPlume(StaticArgs),
    /// Histograms of o4 within 6 m of the source and farther away (Figs. 15, 24).
    O4Histogram(O4Args),
}

#[derive(Args, Debug)]
pub struct IntervalArgs {
    #[command(flatten)]
    pub strategy: StrategyArgs,
    #[command(flatten)]
    pub sample: SampleArgs,
    /// The replacements, each for an interval (default all three).
    #[arg(long, value_enum, value_delimiter = ',')]
    pub test: Vec<crate::analysis::replace::PaperTest>,
    /// Durations of the interval (s, comma-separated).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "0.5,1,1.5,2,2.5,3,4,5,10,20"
    )]
    pub durations: Vec<f32>,
    /// Onsets per run (inside 6 m, o4 in the source state, 10 s apart).
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..))]
    pub onsets: u32,
}

impl IntervalArgs {
    /// The tests named (default all three).
    pub fn tests(&self) -> Vec<PaperTest> {
        match self.test.is_empty() {
            true => PaperTest::ALL.to_vec(),
            false => self.test.clone(),
        }
    }
}

#[derive(Args, Debug)]
pub struct CorrelationsArgs {
    #[command(flatten)]
    pub strategy: StrategyArgs,
    #[command(flatten)]
    pub sample: SampleArgs,
}

#[derive(Args, Debug)]
pub struct O4Args {
    #[command(flatten)]
    pub strategy: StrategyArgs,
    #[command(flatten)]
    pub sample: SampleArgs,
}

#[derive(Args, Debug)]
pub struct StaticArgs {
    #[command(flatten)]
    pub strategy: StrategyArgs,
    /// Which static plumes (comma-separated).
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "snapshot,artificial"
    )]
    pub plume: Vec<crate::analysis::static_plume::PlumeKind>,
    /// The snapshot's frame (0.5 s each; default t = 600 s).
    #[arg(long, default_value_t = crate::analysis::static_plume::SNAPSHOT_FRAME)]
    pub frame: u32,
    /// Runs of the pool from the plume box (x in [40, 60], y in [25, 55]).
    #[arg(long, default_value_t = 50, value_parser = clap::value_parser!(u32).range(1..))]
    pub runs: u32,
}

#[derive(Args, Debug)]
pub struct WindAngleArgs {
    #[command(flatten)]
    pub strategy: StrategyArgs,
    /// Runs (paper: 10).
    #[arg(long, default_value_t = crate::analysis::wind_angle::PAPER_RUNS, value_parser = clap::value_parser!(u32).range(1..))]
    pub runs: u32,
    /// Keep samples at t > this (s; paper 200).
    #[arg(long, default_value_t = crate::analysis::wind_angle::PAPER_T_MIN_S)]
    pub t_min: f32,
    /// With --run: also every evolution's champion (champion_e<K>.json):
    /// wind_angle_evolutions.{csv,json,png}.
    #[arg(long, requires = "run")]
    pub all_evolutions: bool,
}

#[derive(Args, Debug)]
pub struct GridArgs {
    #[command(flatten)]
    pub strategy: StrategyArgs,
    /// Side of a start cell (m); must divide the 80 m area.
    #[arg(long, default_value_t = crate::analysis::grid::PAPER_CELL_M)]
    pub cell: f32,
    /// Runs per cell (random headings).
    #[arg(long, default_value_t = crate::analysis::grid::PAPER_RUNS_PER_CELL, value_parser = clap::value_parser!(u32).range(1..))]
    pub runs: u32,
    /// toroid: the evolution's random toroid; infinite: one plume, no wrap.
    #[arg(long, value_enum, default_value_t = crate::strategies::World::Toroid)]
    pub world: crate::strategies::World,
}

#[derive(Args, Debug)]
pub struct GradientArgs {
    #[command(flatten)]
    pub strategy: StrategyArgs,
    /// Runs (paper: 30).
    #[arg(long, default_value_t = 30, value_parser = clap::value_parser!(u32).range(1..))]
    pub runs: u32,
    /// Start positions.
    #[arg(long, value_enum, default_value_t = StartMode::Random)]
    pub start: StartMode,
}

/// A CTRNN input.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum InputName {
    S1,
    S2,
    S3,
    S4,
}

/// `analyze replace --paper`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum PaperChoice {
    S1Baseline,
    S2Low,
    WindDelayed,
    All,
}

/// Which runs `analyze replace` replaces on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum RunSample {
    Random,
    Typical,
    Pool,
}

#[derive(Args, Debug)]
pub struct ReplaceArgs {
    #[command(flatten)]
    pub strategy: StrategyArgs,
    /// Inputs to replace in turn (comma-separated; default all four).
    #[arg(long, value_enum, value_delimiter = ',')]
    pub input: Vec<InputName>,
    /// Replace by this constant instead of an independent run's value.
    #[arg(long, allow_hyphen_values = true)]
    pub constant: Option<f32>,
    /// One of the paper's tests instead: s1-baseline (s1 = -1 where s1 < 1.5),
    /// s2-low (s2 = -1), wind-delayed (s3, s4 after 700 s from 500 s earlier),
    /// or all (the three, one row each).
    #[arg(long, value_enum, conflicts_with_all = ["input", "constant"])]
    pub paper: Option<PaperChoice>,
    /// Which runs: random (--runs random starts), typical (the typical
    /// successful run) or pool (the first --pool successes).
    #[arg(long, value_enum, default_value_t = RunSample::Random)]
    pub sample: RunSample,
    #[command(flatten)]
    pub pool: SampleArgs,
    /// Which network sees the replaced inputs: shadow (the paper's test: a
    /// copy whose o4 alone is scored; trajectories and P unchanged) or
    /// driving (the replaced network drives the robot).
    #[arg(long, value_enum, default_value_t = crate::strategies::ReplaceOn::Shadow)]
    pub network: crate::strategies::ReplaceOn,
    /// Runs per row.
    #[arg(long, default_value_t = 200, value_parser = clap::value_parser!(u32).range(1..))]
    pub runs: u32,
    /// Start positions.
    #[arg(long, value_enum, default_value_t = StartMode::Random)]
    pub start: StartMode,
}

impl ReplaceArgs {
    /// The inputs replaced in turn (0 = s1).
    pub fn inputs(&self) -> Vec<usize> {
        match self.input.is_empty() {
            true => (0..4).collect(),
            false => self.input.iter().map(|i| *i as usize).collect(),
        }
    }

    /// What replaces them.
    pub fn with(&self) -> With {
        match (self.paper, self.constant) {
            (Some(PaperChoice::S1Baseline), _) => With::Paper(PaperTest::S1Baseline),
            (Some(PaperChoice::S2Low), _) => With::Paper(PaperTest::S2Low),
            (Some(PaperChoice::WindDelayed), _) => With::Paper(PaperTest::WindDelayed),
            (Some(PaperChoice::All), _) => With::Papers,
            (None, Some(v)) => With::Constant(v),
            (None, None) => With::Independent,
        }
    }
}

#[derive(Args, Debug)]
pub struct PuffsArgs {
    #[command(flatten)]
    pub strategy: StrategyArgs,
    /// Puff concentrations, one run each.
    #[arg(long, value_delimiter = ',', default_value = "30,75")]
    pub levels: Vec<f32>,
    /// Time of the first puff of the artificial-source test (s).
    #[arg(long, default_value_t = 200.0)]
    pub t_first: f32,
    /// Onsets of the timed puffs (s; the paper's Fig. 20; at most 16).
    #[arg(long, value_delimiter = ',', default_value = "200,350,380,456")]
    pub onsets: Vec<f32>,
    /// Concentration of the timed puffs.
    #[arg(long, default_value_t = crate::analysis::puffs::PAPER_LEVEL)]
    pub onset_level: f32,
    /// Random starts of the distributions.
    #[arg(long, default_value_t = 50, value_parser = clap::value_parser!(u32).range(1..))]
    pub pool: u32,
}
