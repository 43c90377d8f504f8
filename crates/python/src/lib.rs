//! `cep_rl._cep_rl`, the extension module under the `cep_rl` Python package: any env of the run lifecycle's
//! registry (the built-in `puck_hit` and `kuka_reach`) behind one class, `RustEnv`, whose
//! config is the env's `[env]` keys, checked as a run config's are. The Gymnasium classes and
//! their registration are Python (`python/cep_rl/`).
//!
//! A step runs with the GIL released. A bad action raises `ValueError`; a panic inside the env is
//! caught at the boundary and raised as `RuntimeError`, and the env then needs a reset.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Mutex;

use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

/// What an env (or each env of a vector env) is: its resolved `[env]` table as TOML, every key
/// written out, its spaces' bounds, and its time (`env::EnvSpec`: the control period `dt` in
/// seconds and `max_episode_steps`, `None` where the env has none).
#[pyclass(name = "EnvSpec", module = "cep_rl._cep_rl", frozen, get_all)]
#[derive(Clone)]
struct PyEnvSpec {
    config: String,
    observation_low: Vec<f64>,
    observation_high: Vec<f64>,
    action_low: Vec<f64>,
    action_high: Vec<f64>,
    dt: Option<f64>,
    max_episode_steps: Option<usize>,
}

/// The `[env]` table of env `name` with the keyword arguments `config`, checked and completed as
/// a run config's (`ValueError` naming the key), and the spec of an env made from it.
fn resolve(
    name: &str,
    config: &Bound<'_, PyDict>,
) -> PyResult<(toml::Table, lifecycle::EnvFactory)> {
    let mut table = table_of(config)?;
    table.insert("name".into(), name.into());
    lifecycle::bind_env(table).map_err(|e| PyValueError::new_err(e.to_string()))
}

impl PyEnvSpec {
    fn of(resolved: &toml::Table, env: &lifecycle::TrainEnv) -> Self {
        let (o, a) = (env.observation_space().clone(), env.action_space().clone());
        let time = env.spec();
        Self {
            config: toml::to_string(resolved).expect("a resolved config serialises"),
            observation_low: o.low,
            observation_high: o.high,
            action_low: a.low,
            action_high: a.high,
            dt: time.control_period,
            max_episode_steps: time.max_episode_steps,
        }
    }
}

/// One env of the registry, its state behind a lock (the class is shared with Python threads).
#[pyclass(module = "cep_rl._cep_rl")]
struct RustEnv {
    env: Mutex<Inner>,
    #[pyo3(get)]
    spec: PyEnvSpec,
}

struct Inner {
    env: lifecycle::TrainEnv,
    /// A panic left the env in an unknown state: only `reset` is accepted.
    broken: bool,
    /// The episode so far, drawn by `render` (with `render_mode="rgb_array"` only).
    trace: Option<Trace>,
}

/// What `render` draws an episode from.
enum Trace {
    /// PuckHit from above: its config and the paths so far.
    PuckHit(Box<env::puck_hit::EnvConfig>, lifecycle::plot::EpisodeTrace),
    /// KukaReach from the side and above: its scene (the target the episode's), the link
    /// capsules' radius and q at every step so far.
    KukaReach(Box<arm::scene::Scene>, f64, Vec<Vec<f64>>),
}

impl Trace {
    /// The trace `render` needs for env `name` with its resolved `[env]` table, or why it has none.
    fn new(name: &str, resolved: &toml::Table) -> PyResult<Self> {
        let mut t = resolved.clone();
        t.remove("name");
        let bad = |e: toml::de::Error| PyValueError::new_err(e.to_string());
        match name {
            env::puck_hit::NAME => Ok(Self::PuckHit(
                Box::new(toml::Value::Table(t).try_into().map_err(bad)?),
                lifecycle::plot::EpisodeTrace::default(),
            )),
            env::kuka_reach::NAME => {
                let cfg: env::kuka_reach::ReachConfig =
                    toml::Value::Table(t).try_into().map_err(bad)?;
                let scene = cfg
                    .scene()
                    .map_err(|e| PyValueError::new_err(e.to_string()))?;
                Ok(Self::KukaReach(
                    Box::new(scene),
                    cfg.link_radius,
                    Vec::new(),
                ))
            }
            _ => Err(PyValueError::new_err(format!(
                "render_mode=\"rgb_array\": `{name}` does not render; accepted: {}, {}",
                env::puck_hit::NAME,
                env::kuka_reach::NAME
            ))),
        }
    }

    /// Starts the trace of a new episode at its first observation.
    fn restart(&mut self, obs: &[f64]) {
        match self {
            Self::PuckHit(_, t) => *t = lifecycle::plot::EpisodeTrace::default(),
            Self::KukaReach(_, _, qs) => qs.clear(),
        }
        self.record(obs, false);
    }

    /// Records an observation (and whether its step collided: PuckHit's table contact).
    fn record(&mut self, obs: &[f64], contact: bool) {
        match self {
            Self::PuckHit(_, t) => {
                use env::puck_hit::obs_index::{EE_POS, PUCK_POS, TARGET};
                let xy = |i: usize| (obs[i], obs[i + 1]);
                t.ee.push(xy(EE_POS));
                t.puck.push(xy(PUCK_POS));
                t.target = xy(TARGET);
                if contact {
                    t.contacts.push(xy(EE_POS));
                }
            }
            Self::KukaReach(scene, _, qs) => {
                use env::kuka_reach::obs::{Q, TARGET};
                scene.target.copy_from_slice(&obs[TARGET..TARGET + 3]);
                qs.push(obs[Q..Q + 7].to_vec());
            }
        }
    }

    /// The picture: (pixels, width, height).
    fn draw(&self) -> Result<(Vec<u8>, u32, u32), String> {
        match self {
            Self::PuckHit(cfg, t) => {
                lifecycle::plot::episode_rgb("cep_rl/PuckHit-v0", cfg, t).map_err(|e| e.to_string())
            }
            Self::KukaReach(scene, radius, qs) => {
                let title = format!("cep_rl/KukaReach-v0, {}: step {}", scene.name, qs.len() - 1);
                reactive::benchmark::arm_episode_rgb(&title, scene, qs, *radius)
                    .map_err(|e| e.to_string())
            }
        }
    }
}

impl Inner {
    /// Records an observation (and whether its step touched the table) in the trace.
    fn record(&mut self, obs: &[f64], contact: bool) {
        if let Some(t) = &mut self.trace {
            t.record(obs, contact);
        }
    }
}

/// A Python value (of a keyword argument) as TOML, or what it is not.
fn to_toml(v: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return Ok(toml::Value::Integer(v.extract()?));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract()?));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        return Ok(toml::Value::Table(table_of(d)?));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items: Vec<Bound<'_, PyAny>> = v.try_iter()?.collect::<PyResult<_>>()?;
        return Ok(toml::Value::Array(
            items.iter().map(to_toml).collect::<PyResult<_>>()?,
        ));
    }
    // A NumPy scalar or array converts through its Python value.
    if v.hasattr("tolist")? {
        return to_toml(&v.call_method0("tolist")?);
    }
    Err(PyTypeError::new_err(format!(
        "{} is not a config value: give a bool, int, float, str, list or dict",
        v.get_type().name()?
    )))
}

fn table_of(d: &Bound<'_, PyDict>) -> PyResult<toml::Table> {
    let mut t = toml::Table::new();
    for (k, v) in d.iter() {
        let key: String = k
            .extract()
            .map_err(|_| PyTypeError::new_err("config keys are strings"))?;
        t.insert(key, to_toml(&v)?);
    }
    Ok(t)
}

fn array<'py>(py: Python<'py>, v: Vec<f64>) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_vec(py, v)
}

fn panic_message(e: &(dyn std::any::Any + Send)) -> String {
    e.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| e.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

#[pymethods]
impl RustEnv {
    /// The env `name` of the registry with `config`, its `[env]` keys (a dict); unknown keys and
    /// bad values raise `ValueError` naming the key (and the closest valid one).
    /// With `render`, the env keeps the episode's paths for `render()` (PuckHit and KukaReach).
    #[new]
    #[pyo3(signature = (name, config, seed = 0, render = false))]
    fn new(name: &str, config: &Bound<'_, PyDict>, seed: u64, render: bool) -> PyResult<Self> {
        let (resolved, make) = resolve(name, config)?;
        let env = make(seed).map_err(PyValueError::new_err)?;
        let spec = PyEnvSpec::of(&resolved, &env);
        let trace = if render {
            Some(Trace::new(name, &resolved)?)
        } else {
            None
        };
        Ok(Self {
            env: Mutex::new(Inner {
                env,
                broken: false,
                trace,
            }),
            spec,
        })
    }

    /// Starts an episode (with `seed`, or the env's own stream without), returns the observation.
    #[pyo3(signature = (seed = None))]
    fn reset<'py>(
        &self,
        py: Python<'py>,
        seed: Option<u64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let obs = py.detach(|| {
            let mut inner = self.env.lock().unwrap_or_else(|p| p.into_inner());
            let obs = catch_unwind(AssertUnwindSafe(|| inner.env.reset(seed)));
            inner.broken = obs.is_err();
            if let (Ok(o), Some(t)) = (&obs, &mut inner.trace) {
                t.restart(o);
            }
            obs.map_err(|e| panic_message(&*e))
        });
        match obs {
            Ok(obs) => Ok(array(py, obs)),
            Err(m) => Err(PyRuntimeError::new_err(format!(
                "the env panicked in reset: {m}"
            ))),
        }
    }

    /// The env's bodies now, for a viewer (`env::Env::bodies`): a list of dicts with `name`,
    /// `shape` ("capsule", "cylinder", "cuboid" or "sphere"), its sizes (`radius` and
    /// `length`, or `half_extents`), `position` [x, y, z], `rotation` [x, y, z, w] and `moves`.
    fn bodies<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let inner = self.env.lock().unwrap_or_else(|p| p.into_inner());
        let out = PyList::empty(py);
        for b in inner.env.bodies() {
            let d = PyDict::new(py);
            d.set_item("name", &b.name)?;
            match b.shape {
                env::Shape::Capsule { radius, length } => {
                    d.set_item("shape", "capsule")?;
                    d.set_item("radius", radius)?;
                    d.set_item("length", length)?;
                }
                env::Shape::Cylinder { radius, length } => {
                    d.set_item("shape", "cylinder")?;
                    d.set_item("radius", radius)?;
                    d.set_item("length", length)?;
                }
                env::Shape::Cuboid { half_extents } => {
                    d.set_item("shape", "cuboid")?;
                    d.set_item("half_extents", half_extents.to_vec())?;
                }
                env::Shape::Sphere { radius } => {
                    d.set_item("shape", "sphere")?;
                    d.set_item("radius", radius)?;
                }
            }
            d.set_item("position", b.position.to_vec())?;
            d.set_item("rotation", b.rotation.to_vec())?;
            d.set_item("moves", b.moves)?;
            out.append(d)?;
        }
        Ok(out)
    }

    /// The episode so far, an (height, width, 3) uint8 array: PuckHit from above, as `eval
    /// --render` draws it; KukaReach from the side and above, as the reactive benchmark's
    /// pictures (the arm at the start, along the way and now, the flange's path).
    fn render<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let inner = self.env.lock().unwrap_or_else(|p| p.into_inner());
        let Some(trace) = &inner.trace else {
            return Err(PyRuntimeError::new_err(
                "this env was made without render_mode=\"rgb_array\"",
            ));
        };
        let (pixels, w, h) = trace.draw().map_err(PyRuntimeError::new_err)?;
        Ok(PyArray1::from_vec(py, pixels)
            .reshape([h as usize, w as usize, 3])?
            .into_any())
    }

    /// One step: (observation, reward, terminated, truncated, info), info with the step's
    /// collision, link collision, distance, success, untouched reward and named reward terms.
    fn step<'py>(
        &self,
        py: Python<'py>,
        action: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let action = action.as_slice()?.to_vec();
        let step = py.detach(|| {
            let mut inner = self.env.lock().unwrap_or_else(|p| p.into_inner());
            if inner.broken {
                return Err(PyRuntimeError::new_err(
                    "the env panicked in an earlier step; call reset before stepping again",
                ));
            }
            match catch_unwind(AssertUnwindSafe(|| inner.env.step(&action))) {
                Ok(Ok(step)) => {
                    inner.record(&step.obs, step.info.collision);
                    Ok(step)
                }
                Ok(Err(e @ env::ActionError::NeedsReset)) => {
                    Err(PyRuntimeError::new_err(e.to_string()))
                }
                Ok(Err(e)) => Err(PyValueError::new_err(e.to_string())),
                Err(p) => {
                    inner.broken = true;
                    Err(PyRuntimeError::new_err(format!(
                        "the env panicked in step: {}; call reset",
                        panic_message(&*p)
                    )))
                }
            }
        })?;
        let info = PyDict::new(py);
        info.set_item("collision", step.info.collision)?;
        info.set_item("link_collision", step.info.link_collision)?;
        info.set_item("distance", step.info.distance)?;
        info.set_item("success", step.info.success)?;
        info.set_item("untouched_reward", step.info.untouched_reward)?;
        let terms = PyDict::new(py);
        for (name, v) in &step.info.reward_terms {
            terms.set_item(*name, *v)?;
        }
        info.set_item("reward_terms", terms)?;
        PyTuple::new(
            py,
            [
                array(py, step.obs).into_any(),
                step.reward.into_pyobject(py)?.into_any(),
                PyBool::new(py, step.terminated).to_owned().into_any(),
                PyBool::new(py, step.truncated).to_owned().into_any(),
                info.into_any(),
            ],
        )
    }
}

/// N envs of the registry stepped on Rust threads (`env::VecEnv`) with the GIL released, reset
/// the same step their episode ends (Gymnasium's `AutoresetMode.SAME_STEP`, SB3's): the step's
/// observation of a finished env is its next episode's first, its final one in `final_obs`.
#[pyclass(module = "cep_rl._cep_rl")]
struct RustVecEnv {
    /// The envs, and whether one panicked (its worker thread may be gone: the vector env is then
    /// refused from there on).
    envs: Mutex<(env::VecEnv<lifecycle::TrainEnv>, bool)>,
    #[pyo3(get)]
    num_envs: usize,
    /// Each env's spec.
    #[pyo3(get)]
    spec: PyEnvSpec,
}

#[pymethods]
impl RustVecEnv {
    /// `num_envs` envs `name` with `config` (its `[env]` keys), on `threads` threads (default:
    /// one per core, at most one per env); the numbers do not depend on the thread count.
    #[new]
    #[pyo3(signature = (name, config, num_envs, threads = None))]
    fn new(
        name: &str,
        config: &Bound<'_, PyDict>,
        num_envs: usize,
        threads: Option<usize>,
    ) -> PyResult<Self> {
        if num_envs == 0 {
            return Err(PyValueError::new_err("num_envs must be at least 1"));
        }
        let (resolved, make) = resolve(name, config)?;
        let envs = (0..num_envs)
            .map(|i| make(i as u64))
            .collect::<Result<Vec<_>, _>>()
            .map_err(PyValueError::new_err)?;
        let spec = PyEnvSpec::of(&resolved, &envs[0]);
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        let threads = threads.unwrap_or(cores).clamp(1, num_envs);
        let envs = env::VecEnv::new(envs, threads)
            .map_err(|e| PyRuntimeError::new_err(format!("cannot start the env threads: {e}")))?;
        Ok(Self {
            envs: Mutex::new((envs, false)),
            num_envs,
            spec,
        })
    }

    /// Resets env i with `seed + i` (Gymnasium's vector convention); the observations, one row
    /// per env.
    fn reset<'py>(&self, py: Python<'py>, seed: u64) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let obs = py.detach(|| {
            let mut guard = self.envs.lock().unwrap_or_else(|p| p.into_inner());
            let (envs, broken) = &mut *guard;
            if *broken {
                return Err(BROKEN.to_string());
            }
            let obs = catch_unwind(AssertUnwindSafe(|| envs.reset(seed)));
            *broken = obs.is_err();
            obs.map_err(|e| panic_message(&*e))
        });
        let obs =
            obs.map_err(|m| PyRuntimeError::new_err(format!("an env panicked in reset: {m}")))?;
        rows(py, obs, self.num_envs)
    }

    /// One step of every env with `actions` (one row per env): (observations, rewards,
    /// terminated, truncated, final observations (`None` where the episode goes on), and per env
    /// collision, link collision, distance (NaN where the env has none), success (-1 unknown,
    /// 0, 1) and untouched reward (NaN where the env has none)).
    fn step<'py>(
        &self,
        py: Python<'py>,
        actions: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let actions = actions.as_slice()?.to_vec();
        let step = py.detach(|| {
            let mut guard = self.envs.lock().unwrap_or_else(|p| p.into_inner());
            let (envs, broken) = &mut *guard;
            if *broken {
                return Err(PyRuntimeError::new_err(BROKEN));
            }
            match catch_unwind(AssertUnwindSafe(|| envs.step(&actions))) {
                Ok(Ok(step)) => Ok(step),
                Ok(Err(e)) => Err(PyValueError::new_err(e.to_string())),
                Err(p) => {
                    *broken = true;
                    Err(PyRuntimeError::new_err(format!(
                        "an env panicked in step: {}; make a new vector env",
                        panic_message(&*p)
                    )))
                }
            }
        })?;
        let final_obs = PyList::empty(py);
        for f in step.final_obs {
            match f {
                Some(o) => final_obs.append(array(py, o))?,
                None => final_obs.append(py.None())?,
            }
        }
        let info = &step.infos;
        let flags = |f: &dyn Fn(&lifecycle::StepInfo) -> bool| -> Vec<bool> {
            info.iter().map(f).collect()
        };
        let distance: Vec<f64> = info
            .iter()
            .map(|i| i.distance.unwrap_or(f64::NAN))
            .collect();
        let success: Vec<i8> = info
            .iter()
            .map(|i| i.success.map_or(-1, i8::from))
            .collect();
        let untouched: Vec<f64> = info
            .iter()
            .map(|i| i.untouched_reward.unwrap_or(f64::NAN))
            .collect();
        PyTuple::new(
            py,
            [
                rows(py, step.obs, self.num_envs)?.into_any(),
                PyArray1::from_vec(py, step.rewards).into_any(),
                PyArray1::from_vec(py, step.terminated).into_any(),
                PyArray1::from_vec(py, step.truncated).into_any(),
                final_obs.into_any(),
                PyArray1::from_vec(py, flags(&|i| i.collision)).into_any(),
                PyArray1::from_vec(py, flags(&|i| i.link_collision)).into_any(),
                PyArray1::from_vec(py, distance).into_any(),
                PyArray1::from_vec(py, success).into_any(),
                PyArray1::from_vec(py, untouched).into_any(),
            ],
        )
    }
}

const BROKEN: &str = "an env of this vector env panicked earlier; make a new vector env";

/// A flat env-major buffer as one row per env.
fn rows<'py>(py: Python<'py>, flat: Vec<f64>, n: usize) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let d = flat.len() / n;
    PyArray1::from_vec(py, flat).reshape([n, d])
}

/// A run's prior over its env (the task's coded prior, a declared one, or the env's own),
/// configured as `[env]` and `[prior]` are, deciding a batch of observations at a time.
#[pyclass(module = "cep_rl._cep_rl")]
struct RustPrior {
    prior: std::sync::Arc<dyn cep::Prior>,
    #[pyo3(get)]
    obs_dim: usize,
    #[pyo3(get)]
    action_dim: usize,
    /// The agent's Gaussian's dimension (the action's unless the prior says otherwise).
    #[pyo3(get)]
    high_level_dim: usize,
}

/// The composing method of `kind` (rl's `[method] kind`), with `sigma_h` for the fixed-Σ_H
/// composer.
fn method_of(kind: &str, sigma_h: Option<f64>) -> PyResult<rl::Method> {
    match rl::Method::from_kind(kind, sigma_h).map(|m| m.composer()) {
        Ok(rl::Method::Ppo) => Err(PyValueError::new_err(format!(
            "method `{kind}` composes nothing (a = a_H); accepted: cep_ppo_fixed, \
             cep_ppo_learned, cep_ppo_policy_sigma (a_h = a_H then the policy's log σ), \
             cep_ppo_policy_sigma_fixed, residual_ppo, prior"
        ))),
        Ok(m) => Ok(m),
        Err(e) => Err(PyValueError::new_err(e)),
    }
}

#[pymethods]
impl RustPrior {
    /// The prior of env `name` with `env_config` (its `[env]` keys) and `prior_config` (the
    /// `[prior]` keys: `kind` = "puck_hit", "experts" or "env"; without it, the env's own), checked
    /// as a run config's are.
    #[new]
    fn new(
        name: &str,
        env_config: &Bound<'_, PyDict>,
        prior_config: &Bound<'_, PyDict>,
    ) -> PyResult<Self> {
        let mut env = table_of(env_config)?;
        env.insert("name".into(), name.into());
        let mut doc = toml::Table::new();
        doc.insert("env".into(), toml::Value::Table(env));
        // Without a `kind`, the prior is the env's own: PuckHit's coded prior for `puck_hit`,
        // the prior another env registers with itself (`kind = "env"`) for the rest.
        let mut prior = table_of(prior_config)?;
        if !prior.contains_key("kind") && name != "puck_hit" {
            prior.insert("kind".into(), "env".into());
        }
        doc.insert("prior".into(), toml::Value::Table(prior));
        let mut method = toml::Table::new();
        method.insert("kind".into(), "prior".into());
        doc.insert("method".into(), toml::Value::Table(method));
        let text = toml::to_string(&doc).expect("a table serialises");
        let run = lifecycle::RunConfig::from_toml(&text, &[])
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        let (obs_dim, action_dim) = (run.obs_dim(), run.action_dim());
        let prior = run
            .prior()
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(Self {
            high_level_dim: prior.high_level_dim().unwrap_or(action_dim),
            prior,
            obs_dim,
            action_dim,
        })
    }

    /// The env actions of `method` for agent actions `a_h`, one row per observation: the same
    /// function `rl::Composed` steps with (`rl::compose`), `seed` its optimiser's. Returns
    /// (actions, fallback flags).
    #[pyo3(signature = (method, obs, a_h, seed = 0, sigma_h = None))]
    fn act<'py>(
        &self,
        py: Python<'py>,
        method: &str,
        obs: PyReadonlyArray2<'py, f64>,
        a_h: PyReadonlyArray2<'py, f64>,
        seed: u64,
        sigma_h: Option<f64>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let method = method_of(method, sigma_h)?;
        let (o, a) = (obs.as_array(), a_h.as_array());
        // The agent's dimension as rl::Composed sets it: the high level's for CEP, the action's
        // for the residual and the prior alone.
        let want = if method.composes_gaussian() {
            method.agent_dim(self.high_level_dim)
        } else {
            self.action_dim
        };
        if o.ncols() != self.obs_dim || a.ncols() != want || o.nrows() != a.nrows() {
            return Err(PyValueError::new_err(format!(
                "obs of shape {:?} and a_h of shape {:?}; give (n, {}) and (n, {want})",
                o.shape(),
                a.shape(),
                self.obs_dim
            )));
        }
        let rows: Vec<(Vec<f64>, Vec<f64>)> = o
            .rows()
            .into_iter()
            .zip(a.rows())
            .map(|(o, a)| (o.to_vec(), a.to_vec()))
            .collect();
        let prior = &self.prior;
        let out = py.detach(|| {
            rows.iter()
                .map(|(o, a)| rl::compose_with_fallback(method, Some(prior.as_ref()), o, a, seed))
                .collect::<Result<Vec<_>, _>>()
        });
        let out = out.map_err(|e| PyValueError::new_err(e.to_string()))?;
        let fallback: Vec<bool> = out.iter().map(|(_, f)| *f).collect();
        let n = out.len();
        let flat: Vec<f64> = out.into_iter().flat_map(|(a, _)| a).collect();
        PyTuple::new(
            py,
            [
                rows_of(py, flat, n, self.action_dim)?.into_any(),
                PyArray1::from_vec(py, fallback).into_any(),
            ],
        )
    }

    /// a* = argmax π_q(a | s) for each row of `obs`: (actions, fallback flags).
    #[pyo3(signature = (obs, seed = 0))]
    fn optimum<'py>(
        &self,
        py: Python<'py>,
        obs: PyReadonlyArray2<'py, f64>,
        seed: u64,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let n = obs.as_array().nrows();
        let zeros = PyArray2::<f64>::zeros(py, [n, self.action_dim], false);
        self.act(py, "prior", obs, zeros.readonly(), seed, None)
    }

    /// argmax π_q(a | s) · N(μ_H, diag(σ_H²)) for each row (μ_H and σ_H one row per
    /// observation): (actions, fallback flags).
    #[pyo3(signature = (obs, mu_h, sigma_h, seed = 0))]
    fn compose<'py>(
        &self,
        py: Python<'py>,
        obs: PyReadonlyArray2<'py, f64>,
        mu_h: PyReadonlyArray2<'py, f64>,
        sigma_h: PyReadonlyArray2<'py, f64>,
        seed: u64,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let (mu, sigma) = (mu_h.as_array(), sigma_h.as_array());
        if mu.shape() != sigma.shape() || sigma.iter().any(|s| !(*s > 0.0 && s.is_finite())) {
            return Err(PyValueError::new_err(
                "mu_h and sigma_h need the same shape and sigma_h > 0 (finite)",
            ));
        }
        let a_h: Vec<f64> = mu
            .rows()
            .into_iter()
            .zip(sigma.rows())
            .flat_map(|(m, s)| {
                m.iter()
                    .copied()
                    .chain(s.iter().map(|s| s.ln()))
                    .collect::<Vec<_>>()
            })
            .collect();
        let n = mu.nrows();
        let a_h = rows_of(py, a_h, n, 2 * mu.ncols())?;
        self.act(py, "cep_ppo_learned", obs, a_h.readonly(), seed, None)
    }
}

fn rows_of<'py>(
    py: Python<'py>,
    flat: Vec<f64>,
    n: usize,
    d: usize,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    PyArray1::from_vec(py, flat).reshape([n, d])
}

/// The registered env names.
#[pyfunction]
fn env_names() -> Vec<String> {
    lifecycle::env_names()
}

/// The agent's action space of `method` over an env action box (`low`, `high`), for a Gaussian
/// over `high_level_dim` entries: `rl::Method::agent_space`, the bounds the Rust composer
/// declares, as (low, high). `ValueError` for an unknown method or bounds of unequal lengths.
#[pyfunction]
fn agent_space(
    method: &str,
    low: Vec<f64>,
    high: Vec<f64>,
    high_level_dim: usize,
) -> PyResult<(Vec<f64>, Vec<f64>)> {
    let sigma = (method == "cep_ppo_fixed").then_some(1.0);
    let method = rl::Method::from_kind(method, sigma).map_err(PyValueError::new_err)?;
    let ordered = low.iter().zip(&high).all(|(l, h)| l <= h);
    if low.len() != high.len() || !ordered {
        return Err(PyValueError::new_err(
            "agent_space: low and high must have one entry each per dimension, low <= high",
        ));
    }
    let space = method.agent_space(&env::BoxSpace::new(low, high), high_level_dim);
    Ok((space.low, space.high))
}

/// Whether env `name` renders (`render_mode="rgb_array"`): PuckHit, from above, and KukaReach,
/// from the side and above.
#[pyfunction]
fn renders(name: &str) -> bool {
    [env::puck_hit::NAME, env::kuka_reach::NAME].contains(&name)
}

/// The boundary's test probe, registered as `panic_probe` only when `CEP_RL_TEST_PROBES` is
/// set at import (crates/python/tests/conftest.py): one observation entry, one action entry in
/// [-2, 2], an episode of 10 steps; a step with an action above 1 panics.
mod probe {
    use env::{ActionError, BoxSpace, Env, Step};

    #[derive(Debug, Default, serde::Serialize, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    pub struct ProbeConfig {}

    pub struct Probe {
        t: usize,
        spaces: [BoxSpace; 2],
    }

    impl Probe {
        pub fn new(_: &ProbeConfig, _: u64) -> Result<Self, String> {
            Ok(Self {
                t: 0,
                spaces: [BoxSpace::symmetric(1, 10.0), BoxSpace::symmetric(1, 2.0)],
            })
        }
    }

    impl Env for Probe {
        type Info = ();

        fn observation_space(&self) -> &BoxSpace {
            &self.spaces[0]
        }

        fn action_space(&self) -> &BoxSpace {
            &self.spaces[1]
        }

        fn reset(&mut self, _: Option<u64>) -> Vec<f64> {
            self.t = 0;
            vec![0.0]
        }

        fn step(&mut self, action: &[f64]) -> Result<Step<()>, ActionError> {
            self.spaces[1].check(action)?;
            assert!(action[0] <= 1.0, "the probe panics on an action above 1");
            self.t += 1;
            Ok(Step {
                obs: vec![self.t as f64],
                reward: action[0],
                terminated: false,
                truncated: self.t == 10,
                info: (),
            })
        }
    }
}

#[pymodule]
fn _cep_rl(m: &Bound<'_, PyModule>) -> PyResult<()> {
    if std::env::var_os("CEP_RL_TEST_PROBES").is_some() {
        lifecycle::register_env("panic_probe", probe::Probe::new);
    }
    m.add_class::<PyEnvSpec>()?;
    m.add_class::<RustEnv>()?;
    m.add_class::<RustVecEnv>()?;
    m.add_class::<RustPrior>()?;
    m.add_function(wrap_pyfunction!(env_names, m)?)?;
    m.add_function(wrap_pyfunction!(renders, m)?)?;
    m.add_function(wrap_pyfunction!(agent_space, m)?)?;
    m.add("LOG_SIGMA_H_RANGE", rl::LOG_SIGMA_H_RANGE)?;
    Ok(())
}
