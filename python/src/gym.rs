//! The gym world, its reference policies and imported scenarios for
//! Python: thin wrappers of `gpuevo::gym` and `gpuevo::plume::import`
//! (the pure-Python `gpuevo.gym` builds the Gymnasium environments on
//! `World`). Arrays come in C-contiguous (the Python side makes them so)
//! and go out as fresh numpy arrays.

use std::path::PathBuf;

use numpy::{
    PyArray1, PyArray2, PyArrayDyn, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use gpuevo::config::{Preset, PresetKind, ScenarioSet};
use gpuevo::eval::{EvalSetup, StartMode};
use gpuevo::gym::exec::SpinPool;
use gpuevo::gym::world::{ActionMode, Autoreset, GymOptions, RewardMode, VecWorld, SENSES};
use gpuevo::gym::{ControllerPolicy, CtrnnPolicy};
use gpuevo::plume::import::{Conc, Movie, Wind};
use gpuevo::plume::Scenario;
use gpuevo::strategies::params::{FsmFile, MothFile};
use gpuevo::strategies::{Strategy, StrategyKind};

use crate::{genomes_from, parse_enum, py_err};

fn preset_of(preset: &str, config: Option<&PathBuf>) -> PyResult<Preset> {
    match config {
        Some(p) => gpuevo::protocol::run_config::preset_from_file(p).map_err(py_err),
        None => Preset::builtin(parse_enum::<PresetKind>("preset", preset)?).map_err(py_err),
    }
}

fn pool(threads: Option<usize>) -> PyResult<rayon::ThreadPool> {
    if threads == Some(0) {
        return Err(PyValueError::new_err("threads must be at least 1"));
    }
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        b = b.num_threads(n);
    }
    b.build()
        .map_err(|e| PyRuntimeError::new_err(format!("thread pool: {e}")))
}

/// N robots in the plume world (`gpuevo::gym::VecWorld`): the engine of
/// `gpuevo.gym.PlumeNavVectorEnv`.
#[pyclass(module = "gpuevo._gpuevo")]
pub struct World {
    w: VecWorld,
    pool: rayon::ThreadPool,
    /// Runs the steps (threads that stay awake between them: see
    /// `gpuevo::gym::exec`); the rayon pool loads and resets.
    spin: SpinPool,
    seeds: Vec<u64>,
    files: Vec<String>,
}

impl World {
    /// The step's info columns: every step d, passed, c_sum, counts,
    /// reset; where an episode ended (`final`) or began (`reset`) also
    /// its episode, run and scenario, and where one ended its result.
    fn info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let out = self.w.out();
        let n = out.len();
        let d = PyDict::new(py);
        d.set_item(
            "d",
            PyArray1::from_vec(py, out.iter().map(|o| o.d).collect()),
        )?;
        d.set_item(
            "passed",
            PyArray1::from_vec(py, out.iter().map(|o| o.passed).collect()),
        )?;
        d.set_item(
            "c_sum",
            PyArray1::from_vec(py, out.iter().map(|o| o.c_sum).collect()),
        )?;
        let flat: Vec<u32> = out.iter().flat_map(|o| o.n).collect();
        let counts = numpy::ndarray::Array2::from_shape_vec((n, 4), flat)
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        d.set_item("counts", PyArray2::from_owned_array(py, counts))?;
        let reset: Vec<bool> = out.iter().map(|o| o.reset).collect();
        let fin: Vec<bool> = out.iter().map(|o| o.truncated).collect();
        let any_fin = fin.iter().any(|&f| f);
        if any_fin || reset.iter().any(|&r| r) {
            let eps = self.w.episodes();
            let col = |f: fn(&gpuevo::gym::world::EpisodeOf) -> u32| {
                PyArray1::from_vec(py, eps.iter().map(|e| f(e) as i64).collect())
            };
            d.set_item("episode", col(|e| e.episode))?;
            d.set_item("run", col(|e| e.run))?;
            d.set_item("scenario", col(|e| e.scenario))?;
            d.set_item("steps", col(|e| e.steps))?;
        }
        if any_fin {
            let res = self.w.results();
            let col = |f: fn(&gpuevo::cost::RunResult) -> f64| {
                PyArray1::from_vec(
                    py,
                    res.iter()
                        .zip(&fin)
                        .map(|(r, &f_)| if f_ { f(r) } else { f64::NAN })
                        .collect(),
                )
            };
            d.set_item("cost", col(|x| x.cost))?;
            d.set_item("d_T", col(|x| x.d_t))?;
            d.set_item("c_mean", col(|x| x.c_mean))?;
            d.set_item("mi_norm", col(|x| x.mi_norm))?;
            d.set_item(
                "ended",
                PyArray1::from_vec(
                    py,
                    res.iter().zip(&fin).map(|(r, &f_)| f_ && r.ended).collect(),
                ),
            )?;
            d.set_item(
                "final_passed",
                PyArray1::from_vec(
                    py,
                    res.iter()
                        .zip(&fin)
                        .map(|(r, &f_)| f_ && r.passed)
                        .collect(),
                ),
            )?;
        }
        d.set_item("final", PyArray1::from_vec(py, fin))?;
        d.set_item("reset", PyArray1::from_vec(py, reset))?;
        Ok(d)
    }

    fn obs_array<'py>(&self, py: Python<'py>, v: &[f32]) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let shape = (self.w.num_envs(), self.w.obs_dim());
        let view = numpy::ndarray::ArrayView2::from_shape(shape, v)
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        Ok(PyArray2::from_array(py, &view))
    }
}

fn mask_of(mask: &Option<PyReadonlyArray1<'_, bool>>) -> PyResult<Option<Vec<bool>>> {
    mask.as_ref()
        .map(|m| {
            m.as_slice()
                .map(|s| s.to_vec())
                .map_err(|_| PyValueError::new_err("mask must be a contiguous bool array"))
        })
        .transpose()
}

#[pymethods]
impl World {
    /// World(num_envs, preset="low", config=None, scenario="test", seed=1,
    /// start="random", threads=None, reward="dense", action="outputs",
    /// readings=False, senses=False, autoreset="next-step", cache=None)
    ///
    /// scenario: "test", "train" or a scenario file (its geometry must be
    /// the preset's).
    #[new]
    #[pyo3(signature = (num_envs, preset="low", config=None, scenario="test", seed=1, start="random", threads=None, reward="dense", action="outputs", readings=false, senses=false, autoreset="next-step", cache=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        num_envs: usize,
        preset: &str,
        config: Option<PathBuf>,
        scenario: &str,
        seed: u64,
        start: &str,
        threads: Option<usize>,
        reward: &str,
        action: &str,
        readings: bool,
        senses: bool,
        autoreset: &str,
        cache: Option<PathBuf>,
    ) -> PyResult<Self> {
        let p = preset_of(preset, config.as_ref())?;
        let start: StartMode = parse_enum("start", start)?;
        let reward: RewardMode = parse_enum("reward", reward)?;
        let action: ActionMode = parse_enum("action", action)?;
        let autoreset: Autoreset = parse_enum("autoreset", autoreset)?;
        if num_envs == 0 {
            return Err(PyValueError::new_err("num_envs must be at least 1"));
        }
        let pool = pool(threads)?;
        let cache = cache.unwrap_or_else(gpuevo::plume::cache::default_dir);
        let (set, seeds, files, scen) = match scenario {
            "test" | "train" => {
                let set: ScenarioSet = parse_enum("scenario", scenario)?;
                let seeds = p.seeds(set);
                let files = seeds
                    .iter()
                    .map(|&s| {
                        gpuevo::plume::cache::named_file(&p, s)
                            .map(|f| f.display().to_string())
                            .unwrap_or_default()
                    })
                    .collect();
                let scen = py
                    .detach(|| {
                        pool.install(|| {
                            gpuevo::plume::cache::load_all(
                                &cache,
                                &p,
                                &seeds,
                                &gpuevo::gpu::Backend::Cpu,
                                &mut |_, _, _| {},
                            )
                        })
                    })
                    .map_err(py_err)?;
                (set, seeds, files, scen)
            }
            file => {
                let path = PathBuf::from(file);
                if !path.exists() {
                    return Err(PyValueError::new_err(format!(
                        "scenario must be \"test\", \"train\" or a scenario file; {file} does not exist"
                    )));
                }
                let s = py
                    .detach(|| gpuevo::plume::cache::load_for(&p, &path))
                    .map_err(py_err)?;
                (
                    ScenarioSet::Test,
                    vec![s.info.seed],
                    vec![file.to_string()],
                    vec![s],
                )
            }
        };
        let setup = EvalSetup::new(&p, scen).map_err(py_err)?;
        let opts = GymOptions {
            num_envs,
            set,
            start,
            seed,
            reward,
            action,
            readings,
            senses,
            autoreset,
        };
        let w = VecWorld::new(setup, opts).map_err(py_err)?;
        let spin = SpinPool::new(pool.current_num_threads())
            .map_err(|e| PyRuntimeError::new_err(format!("thread pool: {e}")))?;
        Ok(World {
            w,
            pool,
            spin,
            seeds,
            files,
        })
    }

    /// reset(seed=None, mask=None) -> (obs, info): seed an int (all envs)
    /// or a list (one per env); mask: which envs (bool array).
    #[pyo3(signature = (seed=None, mask=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<Vec<u64>>,
        mask: Option<PyReadonlyArray1<'py, bool>>,
    ) -> PyResult<(Bound<'py, PyArray2<f32>>, Bound<'py, PyDict>)> {
        let mask = mask_of(&mask)?;
        self.w
            .reset(seed.as_deref(), mask.as_deref())
            .map_err(py_err)?;
        Ok((self.obs_array(py, self.w.obs())?, self.info(py)?))
    }

    /// step(actions (num_envs, 4) float32) -> (obs, reward, terminated, truncated, info)
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray2<'py, f32>,
    ) -> PyResult<(
        Bound<'py, PyArray2<f32>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyDict>,
    )> {
        let n = self.w.num_envs();
        if actions.shape() != [n, 4] {
            return Err(PyValueError::new_err(format!(
                "actions must have shape ({n}, 4), got {:?}",
                actions.shape()
            )));
        }
        let a = actions
            .as_slice()
            .map_err(|_| PyValueError::new_err("actions must be C-contiguous"))?;
        let (w, spin) = (&mut self.w, &self.spin);
        py.detach(|| w.step_on(a, spin)).map_err(py_err)?;
        let out = self.w.out();
        let reward = PyArray1::from_vec(py, out.iter().map(|o| o.reward).collect());
        let term = PyArray1::from_vec(py, vec![false; n]);
        let trunc = PyArray1::from_vec(py, out.iter().map(|o| o.truncated).collect());
        Ok((
            self.obs_array(py, self.w.obs())?,
            reward,
            term,
            trunc,
            self.info(py)?,
        ))
    }

    /// The final observations of the envs that ended in the last step
    /// (autoreset "same-step"; other rows are stale).
    fn final_obs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        self.obs_array(py, self.w.final_obs())
    }

    /// The senses of the last observation, (num_envs, 8) float32: t, c,
    /// c_left, c_right, upwind x, y, heading x, y (senses=True only).
    fn senses<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        if !self.w.options().senses {
            return Err(PyValueError::new_err(
                "this world was made without senses (senses=True)",
            ));
        }
        PyArray1::from_slice(py, self.w.senses()).reshape([self.w.num_envs(), SENSES])
    }

    /// (num_envs, 3) float32: x, y (m) and heading (rad) of every robot now.
    fn poses<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let p = self.w.poses();
        PyArray1::from_vec(py, p.iter().flat_map(|&(x, y, a, _)| [x, y, a]).collect())
            .reshape([p.len(), 3])
    }

    /// An RGB frame (H, W, 3) uint8 of the plume env 0 senses and the robots.
    fn render<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<u8>>> {
        let (h, w, px) = gpuevo::gym::render::rgb(&self.w);
        PyArray1::from_vec(py, px).reshape(vec![h as usize, w as usize, 3])
    }

    #[getter]
    fn num_envs(&self) -> usize {
        self.w.num_envs()
    }
    #[getter]
    fn obs_dim(&self) -> usize {
        self.w.obs_dim()
    }
    /// Steps of an episode (T / dt).
    #[getter]
    fn steps(&self) -> u32 {
        self.w.steps()
    }
    #[getter]
    fn dt(&self) -> f32 {
        self.w.setup().robot.dt
    }
    #[getter]
    fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }
    /// The robot's limits and the cost weights, as a dict.
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = self.w.setup();
        let d = PyDict::new(py);
        d.set_item("v_max", s.robot.v_max)?;
        d.set_item("psi_dot_max", s.robot.psi_dot_max)?;
        d.set_item("c_max", s.robot.c_max)?;
        d.set_item("near_radius", s.robot.near_radius)?;
        d.set_item("c_thr", s.c_thr)?;
        d.set_item("w_d", s.cost.w_d)?;
        d.set_item("w_c", s.cost.w_c)?;
        d.set_item("b1", s.cost.b1)?;
        d.set_item("b2", s.cost.b2)?;
        d.set_item("w_s", s.cost.w_s)?;
        let i = &s.scenarios[0].info;
        d.set_item("area", i.area)?;
        d.set_item("border", i.border)?;
        d.set_item("source", (i.source[0], i.source[1]))?;
        d.set_item("scenario_seeds", self.seeds.clone())?;
        d.set_item("scenario_files", self.files.clone())?;
        d.set_item("preset", s.scenarios[0].info.preset.clone())?;
        Ok(d)
    }
}

/// A CTRNN per env (`gpuevo::gym::CtrnnPolicy`).
#[pyclass(module = "gpuevo._gpuevo", name = "CtrnnPolicy")]
pub struct PyCtrnnPolicy {
    p: CtrnnPolicy,
}

#[pymethods]
impl PyCtrnnPolicy {
    #[new]
    #[pyo3(signature = (genes, num_envs, dt=0.5))]
    fn new(genes: &Bound<'_, PyAny>, num_envs: usize, dt: f32) -> PyResult<Self> {
        let (g, _) = genomes_from(genes)?;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(PyValueError::new_err(format!(
                "dt must be positive, got {dt}"
            )));
        }
        Ok(PyCtrnnPolicy {
            p: CtrnnPolicy::new(&g, num_envs, dt).map_err(py_err)?,
        })
    }

    /// Outputs (num_envs, 4) float32 for observations (num_envs, >= 4) float32.
    fn act<'py>(
        &mut self,
        py: Python<'py>,
        obs: PyReadonlyArray2<'py, f32>,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let n = self.p.num_envs();
        let dim = obs.shape()[1];
        let s = obs
            .as_slice()
            .map_err(|_| PyValueError::new_err("observations must be C-contiguous"))?;
        let mut out = vec![0f32; n * 4];
        self.p.act(s, dim, &mut out).map_err(py_err)?;
        PyArray1::from_vec(py, out).reshape([n, 4])
    }

    #[pyo3(signature = (mask=None))]
    fn reset(&mut self, mask: Option<PyReadonlyArray1<'_, bool>>) -> PyResult<()> {
        let m = mask_of(&mask)?;
        self.p.reset(m.as_deref()).map_err(py_err)
    }

    #[getter]
    fn num_envs(&self) -> usize {
        self.p.num_envs()
    }
}

/// The moth or an FSM per env (`gpuevo::gym::ControllerPolicy`).
#[pyclass(module = "gpuevo._gpuevo", name = "ControllerPolicy")]
pub struct PyControllerPolicy {
    // (a controller is Send, not Sync)
    p: std::sync::Mutex<ControllerPolicy>,
}

impl PyControllerPolicy {
    fn get(&self) -> PyResult<std::sync::MutexGuard<'_, ControllerPolicy>> {
        self.p
            .lock()
            .map_err(|_| PyRuntimeError::new_err("a previous call panicked inside the policy"))
    }
}

#[pymethods]
impl PyControllerPolicy {
    /// kind: "moth", "fsm-low" or "fsm-high"; params: the parameter
    /// values (moth: t_m, v, c_m, turn_deg_s) or a parameter file
    /// (`gpuevo moth optimize` / `fsm optimize`); default: the moth of
    /// the paper (the preset's paper parameters) or the FSM's built-in ones.
    #[new]
    #[pyo3(signature = (kind, num_envs, params=None, file=None, preset="low", dt=0.5))]
    fn new(
        kind: &str,
        num_envs: usize,
        params: Option<Vec<f32>>,
        file: Option<PathBuf>,
        preset: &str,
        dt: f32,
    ) -> PyResult<Self> {
        let k: StrategyKind = parse_enum("strategy", kind)?;
        if params.is_some() && file.is_some() {
            return Err(PyValueError::new_err("give params or file, not both"));
        }
        let strategy = match k {
            StrategyKind::Ctrnn => {
                return Err(PyValueError::new_err(
                    "a CTRNN genome runs as gpuevo.gym.CtrnnPolicy",
                ))
            }
            StrategyKind::Moth => {
                let p = match (&params, &file) {
                    (Some(v), _) => {
                        if v.len() != 4 {
                            return Err(PyValueError::new_err(
                                "moth params are four values: t_m, v, c_m, turn_deg_s",
                            ));
                        }
                        gpuevo::strategies::moth::MothParams::from_genes(v)
                    }
                    (_, Some(f)) => MothFile::load(f).map_err(py_err)?.body.params,
                    _ => {
                        let kind: PresetKind = parse_enum("preset", preset)?;
                        gpuevo::paper::paper(kind).moth_params
                    }
                };
                p.validate().map_err(PyValueError::new_err)?;
                Strategy::Moth(p)
            }
            fsm => {
                let genes = match (&params, &file) {
                    (Some(v), _) => {
                        let b = gpuevo::strategies::params::fsm_bounds(fsm).expect("an FSM");
                        if v.len() != b.len() {
                            return Err(PyValueError::new_err(format!(
                                "{fsm} params are {} values",
                                b.len()
                            )));
                        }
                        Some(v.clone())
                    }
                    (_, Some(f)) => {
                        let file = FsmFile::load(f).map_err(py_err)?;
                        if file.body.strategy != fsm {
                            return Err(PyValueError::new_err(format!(
                                "{} holds {} parameters, not {fsm}",
                                f.display(),
                                file.body.strategy
                            )));
                        }
                        Some(file.body.genes)
                    }
                    _ => None,
                };
                Strategy::fsm(fsm, genes.as_deref())
            }
        };
        Ok(PyControllerPolicy {
            p: std::sync::Mutex::new(
                ControllerPolicy::new(strategy, num_envs, dt).map_err(py_err)?,
            ),
        })
    }

    /// Motion actions (num_envs, 4) float32 from senses (num_envs, 8) float32.
    fn act<'py>(
        &mut self,
        py: Python<'py>,
        senses: PyReadonlyArray2<'py, f32>,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let mut p = self.get()?;
        let n = p.num_envs();
        let s = senses
            .as_slice()
            .map_err(|_| PyValueError::new_err("senses must be C-contiguous"))?;
        let mut out = vec![0f32; n * 4];
        p.act(s, &mut out).map_err(py_err)?;
        PyArray1::from_vec(py, out).reshape([n, 4])
    }

    #[pyo3(signature = (mask=None))]
    fn reset(&mut self, mask: Option<PyReadonlyArray1<'_, bool>>) -> PyResult<()> {
        let m = mask_of(&mask)?;
        self.get()?.reset(m.as_deref()).map_err(py_err)
    }

    #[getter]
    fn num_envs(&self) -> PyResult<usize> {
        Ok(self.get()?.num_envs())
    }

    /// The strategy's kind and parameter values.
    #[getter]
    fn strategy(&self) -> PyResult<(String, Vec<f32>)> {
        let p = self.get()?;
        let s = p.strategy();
        let genes = match s {
            Strategy::Moth(p) => p.genes(),
            Strategy::FsmLow(p) => p.genes(),
            Strategy::FsmHigh(p) => p.genes(),
            Strategy::Ctrnn(g) => g.genes().to_vec(),
        };
        Ok((s.kind().name().to_string(), genes))
    }
}

/// A scenario in memory (`gpuevo::plume::Scenario`): loaded, from a
/// preset's cache, or imported from arrays.
#[pyclass(module = "gpuevo._gpuevo", name = "Scenario")]
pub struct PyScenario {
    s: Scenario,
}

fn conc_of<'a>(a: &'a Bound<'_, PyAny>, keep: &'a mut Keep) -> PyResult<(Conc<'a>, Vec<usize>)> {
    if let Ok(x) = a.cast::<PyArrayDyn<u8>>() {
        keep.u8 = Some(x.readonly().as_array().iter().copied().collect());
        return Ok((Conc::U8(keep.u8.as_deref().unwrap()), x.shape().to_vec()));
    }
    if let Ok(x) = a.cast::<PyArrayDyn<f32>>() {
        keep.f32 = Some(x.readonly().as_array().iter().copied().collect());
        return Ok((Conc::F32(keep.f32.as_deref().unwrap()), x.shape().to_vec()));
    }
    if let Ok(x) = a.cast::<PyArrayDyn<f64>>() {
        keep.f64 = Some(x.readonly().as_array().iter().copied().collect());
        return Ok((Conc::F64(keep.f64.as_deref().unwrap()), x.shape().to_vec()));
    }
    Err(PyValueError::new_err(
        "conc must be a numpy array of uint8, float32 or float64",
    ))
}

#[derive(Default)]
struct Keep {
    u8: Option<Vec<u8>>,
    f32: Option<Vec<f32>>,
    f64: Option<Vec<f64>>,
}

#[pymethods]
impl PyScenario {
    /// from_arrays(conc, wind=None, dt=0.5, cell=0.5, source=(12, 40), ...)
    /// (see gpuevo.Scenario.from_arrays for the arguments).
    #[staticmethod]
    #[pyo3(signature = (conc, wind=None, wind_mean=None, dt=0.5, cell=0.5, source=(12.0, 40.0), scale=None, looped=false, resample=false, pad=false, border=None, wind_origin=None, wind_cell=None, seed=0, preset="low", config=None, origin="numpy arrays"))]
    #[allow(clippy::too_many_arguments)]
    fn from_arrays(
        py: Python<'_>,
        conc: &Bound<'_, PyAny>,
        wind: Option<Bound<'_, PyAny>>,
        wind_mean: Option<(f32, f32)>,
        dt: f32,
        cell: f32,
        source: (f32, f32),
        scale: Option<f64>,
        looped: bool,
        resample: bool,
        pad: bool,
        border: Option<f32>,
        wind_origin: Option<(f32, f32)>,
        wind_cell: Option<f32>,
        seed: u64,
        preset: &str,
        config: Option<PathBuf>,
        origin: &str,
    ) -> PyResult<PyScenario> {
        let p = preset_of(preset, config.as_ref())?;
        let mut keep = Keep::default();
        let (c, shape) = conc_of(conc, &mut keep)?;
        let shape: [usize; 3] = shape.as_slice().try_into().map_err(|_| {
            PyValueError::new_err(format!(
                "conc must have shape (frames, H, W), got {shape:?}"
            ))
        })?;
        let wv: Option<(Vec<f32>, Vec<usize>)> = match wind {
            Some(w) => {
                let a = w
                    .cast::<PyArrayDyn<f32>>()
                    .map_err(|_| PyValueError::new_err("wind must be a float32 numpy array"))?;
                let r = a.readonly();
                Some((r.as_array().iter().copied().collect(), r.shape().to_vec()))
            }
            None => None,
        };
        let w = match &wv {
            Some((v, sh)) => match sh[..] {
                [f, h, ww, 2] => Wind::Grid {
                    data: v,
                    shape: [f, h, ww],
                },
                _ => {
                    return Err(PyValueError::new_err(format!(
                        "wind must have shape (frames, H', W', 2), got {sh:?}"
                    )))
                }
            },
            None => Wind::Constant(match wind_mean {
                Some((u, v)) => [u, v],
                None => [p.plume.wind_mean, 0.0],
            }),
        };
        let movie = Movie {
            conc: c,
            shape,
            wind: w,
            dt,
            cell,
            source: [source.0, source.1],
            scale,
            looped,
            resample,
            pad,
            border,
            wind_origin: wind_origin.map(|(x, y)| [x, y]),
            wind_cell,
            seed,
            origin: origin.to_string(),
        };
        let s = py
            .detach(|| gpuevo::plume::import::import(&movie, &p))
            .map_err(py_err)?;
        Ok(PyScenario { s })
    }

    /// load(path): a scenario file.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<PyScenario> {
        let s = py.detach(|| Scenario::load(&path)).map_err(py_err)?;
        Ok(PyScenario { s })
    }

    /// of_preset(preset="low", scenario="test", index=0, cache=None, config=None):
    /// a scenario of a preset's set, from its cache (generated when missing).
    #[staticmethod]
    #[pyo3(signature = (preset="low", scenario="test", index=0, cache=None, config=None))]
    fn of_preset(
        py: Python<'_>,
        preset: &str,
        scenario: &str,
        index: usize,
        cache: Option<PathBuf>,
        config: Option<PathBuf>,
    ) -> PyResult<PyScenario> {
        let p = preset_of(preset, config.as_ref())?;
        let set: ScenarioSet = parse_enum("scenario", scenario)?;
        let seeds = p.seeds(set);
        let seed = *seeds.get(index).ok_or_else(|| {
            PyValueError::new_err(format!(
                "scenario index {index} is out of range: the {scenario} set has {}",
                seeds.len()
            ))
        })?;
        let cache = cache.unwrap_or_else(gpuevo::plume::cache::default_dir);
        let mut s = py
            .detach(|| {
                gpuevo::plume::cache::load_all(
                    &cache,
                    &p,
                    &[seed],
                    &gpuevo::gpu::Backend::Cpu,
                    &mut |_, _, _| {},
                )
            })
            .map_err(py_err)?;
        Ok(PyScenario { s: s.remove(0) })
    }

    /// Writes the scenario file (format version, CRC-32, atomic write).
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        py.detach(|| self.s.save(&path)).map_err(py_err)
    }

    /// The file header as a dict (geometry, provenance, `imported`).
    #[getter]
    fn info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let text = serde_json::to_string(&self.s.info)
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        py.import("json")?.call_method1("loads", (text,))
    }

    /// The u8 frames, (frames, ny, nx), row 0 at y = 0.
    #[getter]
    fn conc<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<u8>>> {
        let i = &self.s.info;
        PyArray1::from_slice(py, &self.s.conc).reshape(vec![
            i.frames as usize,
            i.ny as usize,
            i.nx as usize,
        ])
    }

    /// The wind, (frames, wny, wnx, 2) float32 (m/s).
    #[getter]
    fn wind<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
        let i = &self.s.info;
        let flat: &[f32] = self.s.wind.as_flattened();
        PyArray1::from_slice(py, flat).reshape(vec![
            i.frames as usize,
            i.wny as usize,
            i.wnx as usize,
            2,
        ])
    }

    /// An RGB frame (H, W, 3) uint8 of frame k (`gpuevo plume render`'s picture).
    #[pyo3(signature = (k=0, scale=2))]
    fn render<'py>(
        &self,
        py: Python<'py>,
        k: u32,
        scale: u32,
    ) -> PyResult<Bound<'py, PyArrayDyn<u8>>> {
        gpuevo::plume::render::check_frame(&self.s, k).map_err(py_err)?;
        let (w, h, px) = gpuevo::plume::render::frame_rgb(&self.s, k, 0, scale.max(1));
        PyArray1::from_vec(py, px).reshape(vec![h as usize, w as usize, 3])
    }

    fn __repr__(&self) -> String {
        let i = &self.s.info;
        format!(
            "gpuevo.Scenario({} frames of {}x{} cells of {} m, source ({}, {}){})",
            i.frames,
            i.nx,
            i.ny,
            i.cell,
            i.source[0],
            i.source[1],
            if i.imported.is_some() {
                ", imported"
            } else {
                ""
            }
        )
    }
}

/// load_genome(path) -> float32 array (204,): a genome file (a run
/// folder's champion.json), validated as `gpuevo eval` validates it.
#[pyfunction]
pub fn load_genome<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyArray1<f32>>> {
    let g = gpuevo::ctrnn::Genome::load(&path).map_err(py_err)?;
    Ok(PyArray1::from_slice(py, g.genes()))
}
