//! Batch evaluation: given genomes, a set of scenarios and a run plan (which
//! genome, scenario, start and toroid stream for each run), return each
//! run's cost components. Two backends behind one trait:
//! [`cpu::CpuEvaluator`] (all cores, lane groups of `cpu::LANES` = 16
//! robots in explicit vectors) and [`gpu::GpuEvaluator`] (WGSL, one
//! invocation per robot, chunked time loop, accumulators on the device,
//! buffers kept across evaluations);
//! [`scalar::ScalarEvaluator`] is the one-thread baseline of the benches.
//! A run's result depends on its spec only, so an evaluator may batch,
//! sort or split the runs of a plan freely. Nothing here knows about the GA.

pub mod backend;
pub mod cpu;
pub mod fast;
pub mod frames;
pub mod gpu;
pub mod plan;
pub mod scalar;
pub mod simd;

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use crate::config::{CostParams, Preset, RobotParams};
use crate::cost::{self, RunResult};
use crate::ctrnn::Genome;
use crate::error::{Error, Result};
use crate::plume::Scenario;
use crate::robot::{RobotState, RobotStatic, CF_FLOOR};

pub use backend::evaluator;
pub use plan::{RunPlan, RunSpec, StartMode};

/// What an evaluator needs besides genomes and a plan: the scenarios and the
/// robot, sensor and cost parameters.
#[derive(Clone)]
pub struct EvalSetup {
    pub scenarios: Arc<Vec<Scenario>>,
    pub robot: RobotParams,
    pub cost: CostParams,
    pub c_thr: u8,
    /// The scenarios' frames tiled for the CPU fast path, made on first use
    /// and shared by every clone (see [`EvalSetup::tiled`]).
    tiled: Arc<std::sync::OnceLock<TiledCache>>,
}

/// Tiled frames and the scenario list they were made of.
struct TiledCache {
    of: std::sync::Weak<Vec<Scenario>>,
    frames: Arc<Vec<frames::TiledFrames>>,
}

impl EvalSetup {
    pub fn new(preset: &Preset, scenarios: Vec<Scenario>) -> Result<EvalSetup> {
        let setup = EvalSetup {
            scenarios: Arc::new(scenarios),
            robot: preset.robot.clone(),
            cost: preset.cost.clone(),
            c_thr: preset.c_thr,
            tiled: Default::default(),
        };
        setup.check()?;
        Ok(setup)
    }

    /// The scenarios' frames tiled for the CPU fast path (`eval::frames`),
    /// made once and shared by every clone of this setup; a clone whose
    /// `scenarios` were replaced gets frames of its own scenarios, made
    /// anew on each call.
    pub fn tiled(&self) -> Arc<Vec<frames::TiledFrames>> {
        use rayon::prelude::*;
        let make = || {
            Arc::new(
                self.scenarios
                    .par_iter()
                    .map(frames::TiledFrames::new)
                    .collect(),
            )
        };
        let c = self.tiled.get_or_init(|| TiledCache {
            of: Arc::downgrade(&self.scenarios),
            frames: make(),
        });
        if std::ptr::eq(c.of.as_ptr(), Arc::as_ptr(&self.scenarios)) {
            c.frames.clone()
        } else {
            make()
        }
    }

    fn check(&self) -> Result<()> {
        let first = self
            .scenarios
            .first()
            .ok_or_else(|| Error::Input("no scenarios to evaluate on".into()))?;
        for s in self.scenarios.iter() {
            let (a, b) = (&s.info, &first.info);
            if (a.nx, a.ny, a.wnx, a.wny) != (b.nx, b.ny, b.wnx, b.wny)
                || a.cell != b.cell
                || a.wdx != b.wdx
            {
                return Err(Error::Input(
                    "all scenarios of an evaluation must share one geometry".into(),
                ));
            }
            if a.frames < self.robot.steps {
                return Err(Error::Input(format!(
                    "scenario seed {} has {} frames but a run needs {} steps",
                    a.seed, a.frames, self.robot.steps
                )));
            }
            if (a.dt - self.robot.dt).abs() > 1e-6 {
                return Err(Error::Input(
                    "scenario frame interval differs from the robot's dt".into(),
                ));
            }
        }
        Ok(())
    }

    /// The batch parameters of the robot kernel (`robots_step`'s binding 0).
    pub fn robot_static(&self) -> RobotStatic {
        let i = &self.scenarios[0].info;
        let r = &self.robot;
        RobotStatic {
            thr: self.c_thr as u32,
            nx: i.nx,
            ny: i.ny,
            wnx: i.wnx,
            wny: i.wny,
            cell: i.cell,
            area: i.area,
            border: i.border,
            dt: r.dt,
            wx0: i.wx0,
            wy0: i.wy0,
            wdx: i.wdx,
            v_max: r.v_max,
            psi_dot_max: r.psi_dot_max,
            cf_alpha: r.cf_alpha,
            c_max: r.c_max,
            near_r2: r.near_radius * r.near_radius,
            cf_floor: CF_FLOOR,
            _pad0: 0,
            _pad1: 0,
        }
    }

    /// Initial robot states of a plan.
    pub fn initial_states(&self, plan: &RunPlan) -> Vec<RobotState> {
        plan.runs.iter().map(|r| self.start_state(r)).collect()
    }

    /// The state a run starts from.
    pub fn start_state(&self, r: &RunSpec) -> RobotState {
        RobotState::start(
            r.x0,
            r.y0,
            r.psi0,
            r.genome,
            r.key,
            r.stream,
            self.robot.cf_init,
        )
    }

    /// The cost components of a finished run.
    pub fn finalize(&self, st: &RobotState, spec: &RunSpec) -> RunResult {
        let src = self.scenarios[spec.scenario as usize].info.source;
        let dx = st.x as f64 - src[0] as f64;
        let dy = st.y as f64 - src[1] as f64;
        let d_t = (dx * dx + dy * dy).sqrt();
        let ended = d_t <= self.robot.near_radius as f64;
        let passed = st.passed != 0 || ended;
        let c_mean = st.c_sum as f64 / self.robot.steps as f64;
        let mi_norm = cost::mi_normalised(st.n);
        RunResult {
            cost: cost::cost(&self.cost, d_t, c_mean, passed, ended, mi_norm),
            d_t,
            c_mean,
            passed,
            ended,
            mi_norm,
        }
    }

    pub fn check_plan(&self, genomes: &[Genome], plan: &RunPlan) -> Result<()> {
        for (i, r) in plan.runs.iter().enumerate() {
            if r.genome as usize >= genomes.len() {
                return Err(Error::Input(format!(
                    "run {i} names genome {} of {}",
                    r.genome,
                    genomes.len()
                )));
            }
            if r.scenario as usize >= self.scenarios.len() {
                return Err(Error::Input(format!(
                    "run {i} names scenario {} of {}",
                    r.scenario,
                    self.scenarios.len()
                )));
            }
        }
        Ok(())
    }
}

/// How a GPU evaluator's kernel was built.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct KernelInfo {
    /// Where the weights live: "private" or "workgroup".
    pub weights: String,
    /// Whether naga's forced loop bounding was on.
    pub loop_bounding: bool,
    /// Seconds to create the shader module and pipeline and run the
    /// warm-up dispatch (which is where llvmpipe's GL compiles).
    pub pipeline_seconds: f64,
}

/// Robot-steps run in this process by every evaluator and by the scalar
/// runner (`strategies::run_all`, `run_one`): what the stages of a
/// reproduction divide by their time for their end-to-end rate.
static ROBOT_STEPS: AtomicU64 = AtomicU64::new(0);

/// Counts `n` more robot-steps run (see [`robot_steps`]).
pub fn count_robot_steps(n: u64) {
    ROBOT_STEPS.fetch_add(n, Ordering::Relaxed);
}

/// Robot-steps run in this process so far.
pub fn robot_steps() -> u64 {
    ROBOT_STEPS.load(Ordering::Relaxed)
}

/// A batch evaluator backend.
pub trait Evaluator {
    /// Backend and adapter, for reports.
    fn describe(&self) -> String;
    /// Runs every robot of `plan` for the full run length and returns the
    /// final states (in plan order).
    fn run_states(&mut self, genomes: &[Genome], plan: &RunPlan) -> Result<Vec<RobotState>>;
    fn setup(&self) -> &EvalSetup;

    /// Device seconds the last evaluation spent in the robot kernel, where
    /// the backend measures it (GPU timestamp queries); `None` elsewhere.
    fn kernel_seconds(&self) -> Option<f64> {
        None
    }

    /// The runs this evaluator takes in one call of a chunked evaluation
    /// ([`evaluate_in_chunks`]): on the CPU [`CHUNK_RUNS`], so Ctrl-C and
    /// progress are honoured within a second or two; on the GPU a whole
    /// device-sized batch (a generation of every evolution, a
    /// post-evaluation, a test), up to what its bindings and memory hold.
    fn batch_runs(&self) -> usize {
        CHUNK_RUNS
    }

    /// How the GPU kernel was built, for bench rows (`None` on the CPU).
    fn kernel_info(&self) -> Option<KernelInfo> {
        None
    }

    /// Per-run cost components, in plan order.
    fn evaluate(&mut self, genomes: &[Genome], plan: &RunPlan) -> Result<Vec<RunResult>> {
        let states = self.run_states(genomes, plan)?;
        let setup = self.setup();
        Ok(states
            .iter()
            .zip(&plan.runs)
            .map(|(s, r)| setup.finalize(s, r))
            .collect())
    }
}

/// Runs per chunk of [`evaluate_in_chunks`] on the CPU (its
/// [`Evaluator::batch_runs`]): about a second of work on a 2-core CPU, so
/// Ctrl-C and progress are honoured within a second or two (the chunk
/// size changes no result: streams are part of the plan).
pub const CHUNK_RUNS: usize = 8192;

/// Evaluates `plan` in chunks of at most `chunk` runs, calling
/// `between(runs done, total)` after each; when it returns false while runs
/// remain, stops and returns `None` (a finished batch is always returned).
/// Runs are independent, so the results equal those of one batch (tested).
pub fn evaluate_in_chunks(
    ev: &mut dyn Evaluator,
    genomes: &[Genome],
    plan: &RunPlan,
    chunk: usize,
    between: &mut dyn FnMut(usize, usize) -> bool,
) -> Result<Option<Vec<RunResult>>> {
    let total = plan.len();
    if total <= chunk {
        let r = ev.evaluate(genomes, plan)?;
        between(total, total);
        return Ok(Some(r));
    }
    let mut out = Vec::with_capacity(total);
    for part in plan.runs.chunks(chunk.max(1)) {
        let sub = RunPlan {
            runs: part.to_vec(),
        };
        out.extend(ev.evaluate(genomes, &sub)?);
        if !between(out.len(), total) && out.len() < total {
            return Ok(None);
        }
    }
    Ok(Some(out))
}

/// Header of the per-run CSV files (`eval`/`compare --save-runs`).
pub const RUNS_CSV_HEADER: &str =
    "strategy,scenario,start_x,start_y,start_psi,d_T,c_mean,passed,ended,mi_norm,cost\n";

/// One line of a per-run CSV: the strategy, the scenario seed, the start
/// (m, m, rad) and the run's cost components (d_T in m).
pub fn runs_csv_line(strategy: &str, scenario_seed: u64, s: &RunSpec, r: &RunResult) -> String {
    format!(
        "{strategy},{scenario_seed},{},{},{},{},{},{},{},{},{}\n",
        s.x0, s.y0, s.psi0, r.d_t, r.c_mean, r.passed, r.ended, r.mi_norm, r.cost
    )
}

/// Means and standard deviations of the cost components over runs.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize, PartialEq)]
pub struct Summary {
    pub runs: usize,
    pub cost_mean: f64,
    pub cost_std: f64,
    #[serde(rename = "d_T_mean")]
    pub d_t_mean: f64,
    #[serde(rename = "d_T_std")]
    pub d_t_std: f64,
    pub c_mean_mean: f64,
    pub c_mean_std: f64,
    /// Fraction of runs that ever came within the radius (B1).
    pub p_passed: f64,
    /// P(d_T <= 6 m) (B2).
    pub p_within_6m: f64,
    pub mi_norm_mean: f64,
    pub mi_norm_std: f64,
}

pub fn summarize(r: &[RunResult]) -> Summary {
    let ms = |f: fn(&RunResult) -> f64| cost::mean_std(r.iter().map(f));
    let (cost_mean, cost_std) = ms(|x| x.cost);
    let (d_t_mean, d_t_std) = ms(|x| x.d_t);
    let (c_mean_mean, c_mean_std) = ms(|x| x.c_mean);
    let (mi_norm_mean, mi_norm_std) = ms(|x| x.mi_norm);
    let n = r.len().max(1) as f64;
    Summary {
        runs: r.len(),
        cost_mean,
        cost_std,
        d_t_mean,
        d_t_std,
        c_mean_mean,
        c_mean_std,
        p_passed: r.iter().filter(|x| x.passed).count() as f64 / n,
        p_within_6m: r.iter().filter(|x| x.ended).count() as f64 / n,
        mi_norm_mean,
        mi_norm_std,
    }
}

impl Summary {
    /// d_T's mean and standard deviation and P(d_T <= 6 m).
    pub fn distances(&self) -> crate::cost::Distances {
        crate::cost::Distances {
            d_t_mean: self.d_t_mean,
            d_t_std: self.d_t_std,
            p_within_6m: self.p_within_6m,
        }
    }

    /// The terms of Eq. 12 that make up `cost_mean` (`cost::Balance`).
    pub fn balance(&self, p: &CostParams) -> cost::Balance {
        cost::Balance::of(
            p,
            self.d_t_mean,
            self.c_mean_mean,
            self.p_passed,
            self.p_within_6m,
            self.mi_norm_mean,
        )
    }

    pub fn to_text(&self) -> String {
        format!(
            "runs              {}\ncost              {:.2} +- {:.2}\nd_T               {:.2} +- {:.2} m\nP(d_T <= 6 m)     {:.3}\nP(ever <= 6 m)    {:.3}\nc_mean            {:.2} +- {:.2}\nI(Q;O4)/H(Q)      {:.3} +- {:.3}\n",
            self.runs,
            self.cost_mean,
            self.cost_std,
            self.d_t_mean,
            self.d_t_std,
            self.p_within_6m,
            self.p_passed,
            self.c_mean_mean,
            self.c_mean_std,
            self.mi_norm_mean,
            self.mi_norm_std
        )
    }
}
