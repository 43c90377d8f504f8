//! Learners by name (`[learner] kind = "ppo"`), as envs are: a user's crate registers its
//! [`rl::Learner`] with the type of its `[learner]` keys and a constructor, and every run,
//! sweep, resume and evaluation builds it through the factory its config resolves to. PPO is
//! the registry's first entry, registered through the same typed entry as a user's learner
//! (its keys a `rl::PpoConfig`, its constructor `build_ppo`); its keys may be given in
//! `[learner]` beside `kind = "ppo"` or in `[ppo]` (a run's config.toml records them under
//! `[ppo]`, which the prior's fits and every learner's env count also read).

use std::collections::BTreeMap;
use std::sync::{Arc, LazyLock, RwLock};

use env::VecEnv;
use rl::{Composed, Learner, Ppo, PpoConfig};
use serde::Serialize;
use serde::de::DeserializeOwned;

use super::TrainEnv;
use crate::error::TrainError;
use files::strict_config::ConfigError;

/// The built-in learner, the default of `learner.kind`.
pub const PPO: &str = "ppo";

/// What a learner is built with.
pub struct LearnerInputs<'a> {
    /// Env `i` of the run (seed `run.seed + i`), behind the run's composer: the learner's
    /// actions are the agent's a_H.
    pub make_env: &'a dyn Fn(u64) -> Result<Composed<TrainEnv>, String>,
    /// `run.seed`: every random draw of the learner comes from it.
    pub seed: u64,
    /// Built to evaluate a checkpoint (one env is enough), not to train.
    pub evaluation: bool,
    /// The run's env count (`ppo.num_envs`; 1 to evaluate).
    pub num_envs: usize,
    /// The threads the run's envs step on (`ppo.env_threads`; 0: one per core, at most one per
    /// env).
    pub env_threads: usize,
    /// The run's method: what the composers in front of the envs do with the learner's
    /// actions (its agent space, [`rl::Method::agent_space`]; what PPO's derived settings
    /// follow, [`rl::Method::configure`]).
    pub method: rl::Method,
}

impl LearnerInputs<'_> {
    /// The run's envs `0..num_envs` behind their composers, as one vector env stepping them on
    /// `env_threads` threads (what PPO steps).
    pub fn vec_env(&self) -> Result<VecEnv<Composed<TrainEnv>>, String> {
        let envs = (0..self.num_envs as u64)
            .map(self.make_env)
            .collect::<Result<Vec<_>, _>>()?;
        VecEnv::new(envs, self.env_threads).map_err(|e| format!("env threads: {e}"))
    }
}

/// The run's learner, built from its inputs (once to train, once per evaluation): the
/// learner's keys were typed once, when the factory was bound.
pub type LearnerFactory =
    Arc<dyn Fn(&LearnerInputs) -> Result<Box<dyn Learner>, TrainError> + Send + Sync>;

/// Types a `[learner]` table (without `kind`) into the factory of its learners; the error is
/// the table's (unknown keys, wrong types).
type Bind = dyn Fn(&toml::Table) -> Result<LearnerFactory, String> + Send + Sync;

struct Entry {
    /// The `[learner]` keys beside `kind`, with their defaults.
    defaults: toml::Table,
    bind: Box<Bind>,
}

/// The registry, which starts with the built-in PPO, registered as a user's learner is.
static LEARNERS: LazyLock<RwLock<BTreeMap<String, Arc<Entry>>>> = LazyLock::new(|| {
    RwLock::new(BTreeMap::from([(
        PPO.to_string(),
        Arc::new(typed_entry(build_ppo)),
    )]))
});

/// PPO on the run's envs (`ppo.num_envs`, one to evaluate, on `ppo.env_threads` threads):
/// the built-in learner's constructor.
fn build_ppo(cfg: &PpoConfig, inputs: &LearnerInputs) -> Result<Box<dyn Learner>, TrainError> {
    let mut ppo = cfg.clone();
    inputs.method.configure(&mut ppo);
    if inputs.evaluation {
        ppo.steps_per_fit = 1;
    }
    ppo.num_envs = inputs.num_envs;
    let envs = (0..ppo.num_envs as u64)
        .map(inputs.make_env)
        .collect::<Result<Vec<_>, _>>()
        .map_err(TrainError::Build)?;
    Ok(Box::new(Ppo::new(envs, ppo, inputs.seed)?))
}

/// A kind's entry: its keys' defaults and the binding that types them into a `C` once.
fn typed_entry<C>(
    build: impl Fn(&C, &LearnerInputs) -> Result<Box<dyn Learner>, TrainError> + Send + Sync + 'static,
) -> Entry
where
    C: Serialize + DeserializeOwned + Default + Send + Sync + 'static,
{
    let defaults = match toml::Value::try_from(C::default()) {
        Ok(toml::Value::Table(t)) => t,
        _ => toml::Table::new(),
    };
    let build = Arc::new(build);
    let bind = move |keys: &toml::Table| -> Result<LearnerFactory, String> {
        let cfg: C = toml::Value::Table(keys.clone())
            .try_into()
            .map_err(|e: toml::de::Error| e.message().to_string())?;
        let build = build.clone();
        Ok(Arc::new(move |inputs: &LearnerInputs| build(&cfg, inputs)))
    };
    Entry {
        defaults,
        bind: Box::new(bind),
    }
}

/// Registers learner `kind`: its `[learner]` table (without `kind`) is a `C` (unknown keys are
/// refused where the config is read, missing keys take `C::default()`), and
/// `build(&c, &inputs)` builds one. Registering a kind again replaces it. The built-in `ppo`
/// is registered the same way (its keys, a `rl::PpoConfig`, in `[learner]` or `[ppo]`).
///
/// # Panics
/// If `kind` is `ppo`: register a learner of your own under its own name.
pub fn register_learner<C>(
    kind: &str,
    build: impl Fn(&C, &LearnerInputs) -> Result<Box<dyn Learner>, String> + Send + Sync + 'static,
) where
    C: Serialize + DeserializeOwned + Default + Send + Sync + 'static,
{
    assert_ne!(
        kind, PPO,
        "`ppo` is the built-in learner; register yours under a name of its own"
    );
    let name = kind.to_string();
    let entry = typed_entry(move |cfg: &C, inputs: &LearnerInputs| {
        build(cfg, inputs).map_err(|e| TrainError::Build(format!("learner `{name}`: {e}")))
    });
    LEARNERS
        .write()
        .expect("the learner registry is never poisoned")
        .insert(kind.to_string(), Arc::new(entry));
}

/// The registered learner kinds, `ppo` first.
pub fn learner_kinds() -> Vec<String> {
    let registered = LEARNERS
        .read()
        .expect("the learner registry is never poisoned");
    std::iter::once(PPO.to_string())
        .chain(registered.keys().filter(|k| *k != PPO).cloned())
        .collect()
}

fn entry(kind: &str) -> Option<Arc<Entry>> {
    LEARNERS
        .read()
        .expect("the learner registry is never poisoned")
        .get(kind)
        .cloned()
}

fn unknown(kind: &str) -> ConfigError {
    ConfigError::new(
        "learner.kind",
        format!(
            "`{kind}` is not a registered learner; accepted: {}",
            learner_kinds().join(", ")
        ),
    )
}

/// The `[learner]` template of `kind` for the config's key check: `kind` and its keys'
/// defaults (PPO's are `[ppo]`'s).
pub(crate) fn learner_template(kind: &str) -> Result<toml::Table, ConfigError> {
    let mut table = entry(kind).ok_or_else(|| unknown(kind))?.defaults.clone();
    table.insert("kind".into(), kind.into());
    Ok(table)
}

/// The factory of the learner a `[learner]` table names: PPO with `ppo` (`ppo.num_envs` envs,
/// or one to evaluate), or the registered `learner.kind` with its keys, typed here once.
pub(crate) fn bind_learner(
    table: &toml::Table,
    ppo: &PpoConfig,
) -> Result<LearnerFactory, ConfigError> {
    let kind = table.get("kind").and_then(|v| v.as_str()).unwrap_or(PPO);
    let mut keys = table.clone();
    keys.remove("kind");
    // PPO's keys are `[ppo]`'s (`fold_ppo_keys` moved those given in [learner] there when the
    // config was read).
    if kind == PPO {
        if !keys.is_empty() {
            return Err(ConfigError::new(
                "learner",
                "PPO's keys in [learner] are read into [ppo] when the config is read",
            ));
        }
        keys = match toml::Value::try_from(ppo) {
            Ok(toml::Value::Table(t)) => t,
            _ => unreachable!("a PpoConfig serialises as a table"),
        };
    }
    let key = if kind == PPO { "ppo" } else { "learner" };
    (entry(kind).ok_or_else(|| unknown(kind))?.bind)(&keys).map_err(|e| ConfigError::new(key, e))
}

/// Moves PPO's keys given in `[learner]` (beside `kind = "ppo"`) into `[ppo]`, where the run
/// reads and records them; a key given in both is refused, naming both places.
pub(crate) fn fold_ppo_keys(doc: &mut toml::Value) -> Result<(), ConfigError> {
    let Some(learner) = doc.get_mut("learner").and_then(toml::Value::as_table_mut) else {
        return Ok(());
    };
    if learner
        .get("kind")
        .and_then(toml::Value::as_str)
        .unwrap_or(PPO)
        != PPO
    {
        return Ok(());
    }
    let kind = learner.remove("kind");
    let keys = std::mem::take(learner);
    if let Some(kind) = kind {
        learner.insert("kind".into(), kind);
    }
    if keys.is_empty() {
        return Ok(());
    }
    let template = toml::Value::try_from(PpoConfig::default()).expect("PPO's defaults serialise");
    files::strict_config::check_keys(&toml::Value::Table(keys.clone()), &template, "learner")?;
    // A value of the wrong type is named where it was written.
    let mut typed = template.as_table().cloned().unwrap_or_default();
    typed.extend(keys.clone());
    files::strict_config::into_config_at::<PpoConfig>(toml::Value::Table(typed), "learner")?;
    let table = doc.as_table_mut().expect("a config is a table");
    let ppo = table
        .entry("ppo")
        .or_insert_with(|| toml::Value::Table(toml::Table::new()))
        .as_table_mut()
        .ok_or_else(|| ConfigError::new("ppo", "must be a table"))?;
    for (key, value) in keys {
        if ppo.contains_key(&key) {
            return Err(ConfigError::new(
                format!("learner.{key}"),
                format!(
                    "also given as ppo.{key}: give each of PPO's keys once, in [learner] or in [ppo]"
                ),
            ));
        }
        ppo.insert(key, value);
    }
    Ok(())
}
