//! `gpuevo._gpuevo`: gpuevo's batch evaluator for Python (PyO3 + numpy).
//!
//! The Rust crate stays the one implementation: this module converts numpy
//! arrays to genomes and names to the library's enums, builds the plan of
//! `gpuevo eval` ([`gpuevo::eval::RunPlan::eval`]) and evaluates it with the
//! library's evaluator in chunks of its `batch_runs()` (on the CPU
//! [`gpuevo::eval::CHUNK_RUNS`] runs, on the GPU a device-sized batch;
//! [`gpuevo::eval::evaluate_in_chunks`]), without the GIL; between chunks
//! it takes the GIL to check for signals (Ctrl-C raises KeyboardInterrupt).
//! The pure-Python package `gpuevo` (`pysrc/gpuevo`) re-exports it and adds
//! `gpuevo.pygmo.OdorProblem`.

mod gym;

use std::path::PathBuf;
use std::sync::Mutex;

use clap::ValueEnum;
use numpy::{PyArray1, PyArray2, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use gpuevo::config::{Preset, PresetKind, ScenarioSet};
use gpuevo::cost::RunResult;
use gpuevo::ctrnn::{self, Genome, N_GENES};
use gpuevo::eval::{self, cpu::CpuEvaluator, gpu::GpuEvaluator, EvalSetup};
use gpuevo::eval::{RunPlan, StartMode};
use gpuevo::gpu::{Backend, BackendChoice};

/// A library error as Python sees it: bad input (exit code 2 in the CLI)
/// is `ValueError`, anything else `RuntimeError`; the message is the CLI's.
fn py_err(e: gpuevo::Error) -> PyErr {
    if e.exit_code() == 2 {
        PyValueError::new_err(e.to_string())
    } else {
        PyRuntimeError::new_err(e.to_string())
    }
}

/// A value of one of the CLI's enums by its CLI name, or the CLI's message.
fn parse_enum<T: ValueEnum>(flag: &str, s: &str) -> PyResult<T> {
    T::from_str(s, false).map_err(|_| {
        let names: Vec<String> = T::value_variants()
            .iter()
            .filter_map(|v| v.to_possible_value().map(|p| p.get_name().to_string()))
            .collect();
        PyValueError::new_err(format!(
            "invalid value '{s}' for '--{flag} <{}>' [possible values: {}]",
            flag.to_uppercase(),
            names.join(", ")
        ))
    })
}

/// The evaluator of one backend, concrete so that it can cross threads.
enum Backed {
    Cpu(CpuEvaluator),
    Gpu(Box<GpuEvaluator>),
}

impl Backed {
    fn get(&mut self) -> &mut dyn eval::Evaluator {
        match self {
            Backed::Cpu(e) => e,
            Backed::Gpu(e) => e.as_mut(),
        }
    }
}

/// What evaluation needs: the backend, the thread pool and one evaluator
/// per scenario set (opened, and its scenarios loaded, on first use).
struct Inner {
    backend: Backend,
    /// Indexed by [`set_index`].
    evaluators: [Option<Backed>; 2],
}

/// gpuevo's batch evaluator: CTRNN genomes (numpy arrays of shape (n, 204))
/// in, cost components out, with the plan and numbers of `gpuevo eval`.
#[pyclass(module = "gpuevo._gpuevo", frozen)]
struct Evaluator {
    preset: Preset,
    cache: PathBuf,
    pool: rayon::ThreadPool,
    backend_name: &'static str,
    inner: Mutex<Inner>,
}

fn set_index(s: ScenarioSet) -> usize {
    match s {
        ScenarioSet::Test => 0,
        ScenarioSet::Train => 1,
    }
}

/// An evaluator whose batches run on a thread pool (the caller's thread
/// stays where it is: between chunks it checks for signals, which only the
/// main thread can).
struct Pooled<'a> {
    ev: &'a mut Backed,
    pool: &'a rayon::ThreadPool,
}

impl eval::Evaluator for Pooled<'_> {
    fn describe(&self) -> String {
        // inside the pool, so that the CPU evaluator counts its threads
        // (and keeps the rest of its description: lanes, fused multiply-adds)
        let ev = &*self.ev;
        self.pool.install(|| match ev {
            Backed::Cpu(e) => e.describe(),
            Backed::Gpu(e) => e.describe(),
        })
    }
    fn setup(&self) -> &EvalSetup {
        match &*self.ev {
            Backed::Cpu(e) => e.setup(),
            Backed::Gpu(e) => e.setup(),
        }
    }
    fn run_states(
        &mut self,
        genomes: &[Genome],
        plan: &RunPlan,
    ) -> gpuevo::Result<Vec<gpuevo::robot::RobotState>> {
        let ev = &mut *self.ev;
        self.pool.install(|| ev.get().run_states(genomes, plan))
    }
    fn evaluate(&mut self, genomes: &[Genome], plan: &RunPlan) -> gpuevo::Result<Vec<RunResult>> {
        let ev = &mut *self.ev;
        self.pool.install(|| ev.get().evaluate(genomes, plan))
    }
}

impl Evaluator {
    /// Runs `f` with the evaluator of scenario set `set` (loading its
    /// scenarios first), without the GIL; batches run on this evaluator's
    /// thread pool.
    fn with_eval<T: Send>(
        &self,
        py: Python<'_>,
        set: ScenarioSet,
        f: impl FnOnce(&mut dyn eval::Evaluator) -> PyResult<T> + Send,
    ) -> PyResult<T> {
        py.detach(|| {
            let mut inner = self.inner.lock().map_err(|_| {
                PyRuntimeError::new_err("a previous call panicked inside the evaluator")
            })?;
            let inner = &mut *inner;
            let slot = &mut inner.evaluators[set_index(set)];
            if slot.is_none() {
                let backend = &inner.backend;
                let ev = self.pool.install(|| -> PyResult<Backed> {
                    let seeds = self.preset.seeds(set);
                    let scen = gpuevo::plume::cache::load_all(
                        &self.cache,
                        &self.preset,
                        &seeds,
                        backend,
                        &mut |_, _, _| {},
                    )
                    .map_err(py_err)?;
                    let setup = EvalSetup::new(&self.preset, scen).map_err(py_err)?;
                    Ok(match backend {
                        Backend::Cpu => Backed::Cpu(CpuEvaluator::new(setup)),
                        Backend::CpuFma => Backed::Cpu(CpuEvaluator::with_math(
                            setup,
                            gpuevo::eval::cpu::Math::Fused,
                        )),
                        Backend::Gpu(ctx) => Backed::Gpu(Box::new(
                            GpuEvaluator::new(ctx.clone(), setup).map_err(py_err)?,
                        )),
                    })
                })?;
                *slot = Some(ev);
            }
            let ev = slot.as_mut().expect("filled above");
            f(&mut Pooled {
                ev,
                pool: &self.pool,
            })
        })
    }
}

/// Genomes from a float32/float64 array of shape (n, 204) or (204,),
/// validated as the CLI validates a genome file.
fn genomes_from(obj: &Bound<'_, PyAny>) -> PyResult<(Vec<Genome>, bool)> {
    let (flat, shape): (Vec<f32>, Vec<usize>) = if let Ok(a) = obj.cast::<PyArrayDyn<f32>>() {
        let r = a.readonly();
        (r.as_array().iter().copied().collect(), r.shape().to_vec())
    } else if let Ok(a) = obj.cast::<PyArrayDyn<f64>>() {
        let r = a.readonly();
        (
            r.as_array().iter().map(|&v| v as f32).collect(),
            r.shape().to_vec(),
        )
    } else {
        let what = match obj.getattr("dtype") {
            Ok(d) => format!("an array of dtype {}", d.str()?),
            Err(_) => format!("a {}", obj.get_type().name()?),
        };
        return Err(PyValueError::new_err(format!(
            "genomes must be a float32 or float64 numpy array of shape (n, {N_GENES}) or ({N_GENES},), not {what}"
        )));
    };
    let (n, single) = match shape[..] {
        [g] if g == N_GENES => (1, true),
        [n, g] if g == N_GENES && n > 0 => (n, false),
        _ => {
            return Err(PyValueError::new_err(format!(
                "genomes must have shape (n, {N_GENES}) with n >= 1, or ({N_GENES},); got {shape:?}"
            )))
        }
    };
    let genomes = (0..n)
        .map(|i| {
            Genome::new(flat[i * N_GENES..(i + 1) * N_GENES].to_vec()).map_err(|m| {
                PyValueError::new_err(if single {
                    format!("genome: {m}")
                } else {
                    format!("genome {i}: {m}")
                })
            })
        })
        .collect::<PyResult<Vec<_>>>()?;
    Ok((genomes, single))
}

/// Evaluates `plan` in the library's chunks; between chunks the GIL is
/// taken to check for signals, and a KeyboardInterrupt stops the batch.
fn run_chunks(
    ev: &mut dyn eval::Evaluator,
    genomes: &[Genome],
    plan: &RunPlan,
) -> PyResult<Vec<RunResult>> {
    let mut signal: Option<PyErr> = None;
    let mut between = |_done: usize, _total: usize| -> bool {
        match Python::attach(|py| py.check_signals()) {
            Ok(()) => true,
            Err(e) => {
                signal = Some(e);
                false
            }
        }
    };
    let chunk = ev.batch_runs();
    let res = eval::evaluate_in_chunks(ev, genomes, plan, chunk, &mut between).map_err(py_err)?;
    match (res, signal) {
        (Some(r), _) => Ok(r),
        (None, Some(e)) => Err(e),
        (None, None) => Err(PyKeyboardInterrupt::new_err("evaluation interrupted")),
    }
}

#[pymethods]
impl Evaluator {
    /// Evaluator(preset="low", backend="cpu", cache=None, threads=None, config=None)
    ///
    /// preset: "low" or "high" (built-in presets); config: a preset file
    /// (TOML, as configs/low.toml, or a run's config.toml) instead.
    /// backend: "cpu", "gpu" (any wgpu adapter), "auto" (a hardware GPU
    /// if present, else the CPU) or "cpu-fma" (opt-in: the CPU with fused
    /// multiply-adds, statistically equal to "cpu"). cache: the scenario cache folder
    /// (default: $GPUEVO_CACHE, else ~/.cache/gpuevo). threads: CPU
    /// threads (default: all cores).
    #[new]
    #[pyo3(signature = (preset="low", backend="cpu", cache=None, threads=None, config=None))]
    fn new(
        py: Python<'_>,
        preset: &str,
        backend: &str,
        cache: Option<PathBuf>,
        threads: Option<usize>,
        config: Option<PathBuf>,
    ) -> PyResult<Self> {
        let kind: PresetKind = parse_enum("preset", preset)?;
        let choice: BackendChoice = parse_enum("backend", backend)?;
        if threads == Some(0) {
            return Err(PyValueError::new_err("threads must be at least 1"));
        }
        let preset = match &config {
            Some(p) => gpuevo::protocol::run_config::preset_from_file(p).map_err(py_err)?,
            None => Preset::builtin(kind).map_err(py_err)?,
        };
        let backend = py.detach(|| Backend::resolve(choice)).map_err(py_err)?;
        let mut pool = rayon::ThreadPoolBuilder::new();
        if let Some(n) = threads {
            pool = pool.num_threads(n);
        }
        let pool = pool
            .build()
            .map_err(|e| PyRuntimeError::new_err(format!("thread pool: {e}")))?;
        Ok(Evaluator {
            preset,
            cache: cache.unwrap_or_else(gpuevo::plume::cache::default_dir),
            pool,
            backend_name: backend.name(),
            inner: Mutex::new(Inner {
                backend,
                evaluators: [None, None],
            }),
        })
    }

    /// Number of genes of a genome (204).
    #[getter]
    fn n_genes(&self) -> usize {
        N_GENES
    }

    /// (lower, upper): float64 arrays of the genes' bounds.
    #[getter]
    fn bounds<'py>(
        &self,
        py: Python<'py>,
    ) -> (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>) {
        let (lo, hi): (Vec<f64>, Vec<f64>) = (0..N_GENES)
            .map(|g| {
                let (a, b) = ctrnn::bounds(g);
                (a as f64, b as f64)
            })
            .unzip();
        (PyArray1::from_vec(py, lo), PyArray1::from_vec(py, hi))
    }

    /// The preset's name.
    #[getter]
    fn preset(&self) -> String {
        self.preset.name.clone()
    }

    /// "cpu", "cpu-fma" or "gpu": the backend resolved.
    #[getter]
    fn backend_used(&self) -> &'static str {
        self.backend_name
    }

    /// Backend and adapter in words (the CLI's "adapter").
    #[getter]
    fn adapter(&self, py: Python<'_>) -> PyResult<String> {
        let d = py
            .detach(|| {
                self.inner
                    .lock()
                    .map(|i| i.backend.describe())
                    .map_err(|_| ())
            })
            .map_err(|_| {
                PyRuntimeError::new_err("a previous call panicked inside the evaluator")
            })?;
        Ok(match d.strip_prefix("cpu (native, ") {
            Some(_) => format!("cpu (native, {} threads)", self.pool.current_num_threads()),
            None => d,
        })
    }

    /// Robot steps of one run (the run length / dt).
    #[getter]
    fn steps(&self) -> u32 {
        self.preset.robot.steps
    }

    /// evaluate(genomes, runs=6, seed=1, scenario="train", start="random", crn=True) -> dict
    ///
    /// Runs every genome `runs` times on the scenario set ("train": the
    /// three training scenarios, runs spread evenly; "test": the test
    /// scenario) with the plan of `gpuevo eval` (starts and toroid draws
    /// from `seed`); with crn every genome gets the same runs, else genome
    /// i gets its own (genome 0 the same runs either way). Returns numpy
    /// arrays: cost (n,) (the mean over runs, as `eval --json`'s
    /// cost_mean), and per run (n, runs): d_T, c_mean, passed, ended,
    /// mi_norm, run_cost.
    #[pyo3(signature = (genomes, runs=6, seed=1, scenario="train", start="random", crn=true))]
    #[allow(clippy::too_many_arguments)]
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        genomes: &Bound<'py, PyAny>,
        runs: u32,
        seed: u64,
        scenario: &str,
        start: &str,
        crn: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        let set: ScenarioSet = parse_enum("scenario", scenario)?;
        let mode: StartMode = parse_enum("start", start)?;
        if runs == 0 {
            return Err(PyValueError::new_err("runs must be at least 1"));
        }
        let (genomes, _) = genomes_from(genomes)?;
        let n = genomes.len();
        gpuevo::resources::check(
            "this evaluation",
            (n as u64 * runs as u64) * gpuevo::resources::PER_RUN_BYTES
                + 3 * gpuevo::resources::scenario_bytes(&self.preset.plume),
        )
        .map_err(py_err)?;
        let n_scen = self.preset.seeds(set).len() as u32;
        let key = gpuevo::rng::key_from_seed(seed);
        let results = self.with_eval(py, set, |ev| {
            let plan = RunPlan::eval(key, n as u32, n_scen, runs, mode, &ev.setup().robot, crn);
            run_chunks(ev, &genomes, &plan)
        })?;
        let r = runs as usize;
        let cost: Vec<f64> = results
            .chunks(r)
            .map(|c| eval::summarize(c).cost_mean)
            .collect();
        let col = |f: fn(&RunResult) -> f64| -> PyResult<Bound<'py, PyArray2<f64>>> {
            PyArray1::from_vec(py, results.iter().map(f).collect()).reshape([n, r])
        };
        let flag = |f: fn(&RunResult) -> bool| -> PyResult<Bound<'py, PyArray2<bool>>> {
            PyArray1::from_vec(py, results.iter().map(f).collect()).reshape([n, r])
        };
        let d = PyDict::new(py);
        d.set_item("cost", PyArray1::from_vec(py, cost))?;
        d.set_item("d_T", col(|x| x.d_t)?)?;
        d.set_item("c_mean", col(|x| x.c_mean)?)?;
        d.set_item("passed", flag(|x| x.passed)?)?;
        d.set_item("ended", flag(|x| x.ended)?)?;
        d.set_item("mi_norm", col(|x| x.mi_norm)?)?;
        d.set_item("run_cost", col(|x| x.cost)?)?;
        Ok(d)
    }

    /// trace(genome, start=None, start_seed=None, start_mode="random", scenario="test", scenario_index=0, seed=1) -> dict
    ///
    /// Records one run of `genome` as `gpuevo trace --genome` does: from
    /// `start` = (x, y, psi) (m, m, rad; toroid draws from `seed`), else
    /// from the start drawn by `start_seed` (default 1) in the
    /// `start_mode` box. Returns float32 arrays named as trace.csv's
    /// columns (t, x, y, psi, c, c_f, s1..s4, h1..h10, o1..o4, v, psi_dot,
    /// d), so `pandas.DataFrame(ev.trace(g))` is trace.csv.
    #[pyo3(signature = (genome, start=None, start_seed=None, start_mode="random", scenario="test", scenario_index=0, seed=1))]
    #[allow(clippy::too_many_arguments)]
    fn trace<'py>(
        &self,
        py: Python<'py>,
        genome: &Bound<'py, PyAny>,
        start: Option<(f32, f32, f32)>,
        start_seed: Option<u64>,
        start_mode: &str,
        scenario: &str,
        scenario_index: u32,
        seed: u64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let set: ScenarioSet = parse_enum("scenario", scenario)?;
        let mode: StartMode = parse_enum("start-mode", start_mode)?;
        let (mut genomes, single) = genomes_from(genome)?;
        if !single || genomes.len() != 1 {
            return Err(PyValueError::new_err(format!(
                "trace takes one genome of shape ({N_GENES},)"
            )));
        }
        if start.is_some() && start_seed.is_some() {
            return Err(PyValueError::new_err(
                "the argument '--start <X,Y,PSI>' cannot be used with '--start-seed <N>'",
            ));
        }
        let start = start.map(|(x, y, p)| [x, y, p]);
        if let Some(s) = start {
            if s.iter().any(|v| !v.is_finite()) {
                return Err(PyValueError::new_err(format!(
                    "--start {},{},{}: expected three numbers x,y,psi",
                    s[0], s[1], s[2]
                )));
            }
            gpuevo::analysis::trace::check_start(&self.preset.plume, s[0], s[1]).map_err(py_err)?;
        }
        let strategy = gpuevo::strategies::Strategy::Ctrnn(genomes.remove(0));
        let cols = self.with_eval(py, set, |ev| {
            let setup = ev.setup();
            let spec =
                gpuevo::analysis::trace::spec(setup, scenario_index, start, start_seed, mode, seed)
                    .map_err(py_err)?;
            let mut ctrl = strategy.controller(setup);
            let (_, steps) = gpuevo::strategies::run_one(
                setup,
                &spec,
                ctrl.as_mut(),
                &gpuevo::strategies::Env::standard(),
                true,
            );
            Ok(gpuevo::analysis::trace::columns(&steps))
        })?;
        let d = PyDict::new(py);
        for (name, v) in cols {
            d.set_item(name, PyArray1::from_vec(py, v))?;
        }
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!(
            "gpuevo.Evaluator(preset={:?}, backend={:?}, cache={:?})",
            self.preset.name,
            self.backend_name,
            self.cache.display().to_string()
        )
    }
}

#[pymodule]
fn _gpuevo(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Evaluator>()?;
    m.add_class::<gym::World>()?;
    m.add_class::<gym::PyCtrnnPolicy>()?;
    m.add_class::<gym::PyControllerPolicy>()?;
    m.add_class::<gym::PyScenario>()?;
    m.add_function(wrap_pyfunction!(gym::load_genome, m)?)?;
    m.add("N_GENES", N_GENES)?;
    m.add("CHUNK_RUNS", eval::CHUNK_RUNS)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
