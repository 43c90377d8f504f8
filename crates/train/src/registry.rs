//! Envs by name (`[env] name = "puck_hit"`), as Gymnasium's `register`: a user's crate registers
//! its env with the type of its `[env]` table and a constructor, then runs configs through
//! [`run`](crate::run), [`run_sweep`](crate::run_sweep) or [`cli_main`](crate::cli_main) and gets
//! run directories, checkpoints, TensorBoard, sweeps and reports like the built-in task.

use std::collections::BTreeMap;
use std::sync::{Arc, LazyLock, RwLock};

use cep::Prior;
use env::{ActionError, BoxSpace, Env, EnvConfig, KukaReach, PuckHit, ReachConfig, Step};
use rl::StepStats;
use serde::Serialize;
use serde::de::DeserializeOwned;

use runkit::{ConfigError, check_keys};

/// The name of the built-in task, the default of `env.name`.
pub const PUCK_HIT: &str = "puck_hit";
/// The built-in reaching task of the KUKA LWR (`env::KukaReach`), with its own prior.
pub const KUKA_REACH: &str = "kuka_reach";

/// What `train` keeps of a step's diagnostics, whatever the env ([`StepStats`]).
#[derive(Debug, Clone, PartialEq)]
pub struct StepInfo {
    /// The step counts as a collision.
    pub collision: bool,
    /// A link other than the end effector collided.
    pub link_collision: bool,
    /// The task distance, if the env has one.
    pub distance: Option<f64>,
    /// The ended episode's success, if the env says.
    pub success: Option<bool>,
    /// The reward's named terms.
    pub reward_terms: Vec<(&'static str, f64)>,
    /// A collision step's details, if the env reports them.
    pub collision_record: Option<rl::CollisionRecord>,
}

impl StepStats for StepInfo {
    fn collision(&self) -> bool {
        self.collision
    }

    fn link_collision(&self) -> bool {
        self.link_collision
    }

    fn distance(&self) -> Option<f64> {
        self.distance
    }

    fn success(&self) -> Option<bool> {
        self.success
    }

    fn reward_terms(&self) -> Vec<(&'static str, f64)> {
        self.reward_terms.clone()
    }

    fn collision_record(&self) -> Option<rl::CollisionRecord> {
        self.collision_record
    }
}

/// Any registered env, behind one type.
pub type TrainEnv = Box<dyn Env<Info = StepInfo> + Send>;

/// Wraps an env so that its info is a [`StepInfo`].
struct Erased<E>(E);

impl<E: Env> Env for Erased<E>
where
    E::Info: StepStats,
{
    type Info = StepInfo;

    fn observation_space(&self) -> &BoxSpace {
        self.0.observation_space()
    }

    fn action_space(&self) -> &BoxSpace {
        self.0.action_space()
    }

    fn reset(&mut self, seed: Option<u64>) -> Vec<f64> {
        self.0.reset(seed)
    }

    fn step(&mut self, action: &[f64]) -> Result<Step<StepInfo>, ActionError> {
        let s = self.0.step(action)?;
        let info = StepInfo {
            collision: s.info.collision(),
            link_collision: s.info.link_collision(),
            distance: s.info.distance(),
            success: s.info.success(),
            reward_terms: s.info.reward_terms(),
            collision_record: s.info.collision_record(),
        };
        Ok(Step {
            obs: s.obs,
            reward: s.reward,
            terminated: s.terminated,
            truncated: s.truncated,
            info,
        })
    }
}

type Make = dyn Fn(&toml::Table, u64) -> Result<TrainEnv, String> + Send + Sync;
type MakePrior = dyn Fn(&toml::Table) -> Result<Arc<dyn Prior>, String> + Send + Sync;
type Resolve = dyn Fn(toml::Table) -> Result<toml::Table, ConfigError> + Send + Sync;

/// One registered env.
#[derive(Clone)]
struct Entry {
    defaults: toml::Table,
    resolve: Arc<Resolve>,
    make: Arc<Make>,
    /// The prior of `[prior] kind = "env"`, if the env has one.
    prior: Option<Arc<MakePrior>>,
}

static REGISTRY: LazyLock<RwLock<BTreeMap<String, Entry>>> = LazyLock::new(|| {
    let mut map = BTreeMap::new();
    map.insert(
        PUCK_HIT.to_string(),
        entry::<EnvConfig, _>(
            |cfg| {
                cfg.validate()
                    .map_err(|e| ConfigError::new(format!("env.{}", e.key), e.reason))
            },
            |cfg, seed| PuckHit::new(cfg.clone(), seed).map_err(|e| e.to_string()),
        ),
    );
    let mut reach = entry::<ReachConfig, _>(
        |cfg| {
            cfg.validate()
                .map_err(|e| ConfigError::new(format!("env.{}", e.key), e.reason))
        },
        |cfg, seed| KukaReach::new(cfg.clone(), seed).map_err(|e| e.to_string()),
    );
    reach.prior = Some(typed_prior(|cfg: &ReachConfig| {
        Ok(Arc::new(cfg.prior().map_err(|e| e.to_string())?) as Arc<dyn Prior>)
    }));
    map.insert(KUKA_REACH.to_string(), reach);
    RwLock::new(map)
});

/// A prior builder over an env's typed config.
fn typed_prior<C: DeserializeOwned + 'static>(
    make: impl Fn(&C) -> Result<Arc<dyn Prior>, String> + Send + Sync + 'static,
) -> Arc<MakePrior> {
    Arc::new(move |t: &toml::Table| {
        let cfg: C = toml::Value::Table(t.clone())
            .try_into()
            .map_err(|e: toml::de::Error| e.message().to_string())?;
        make(&cfg)
    })
}

fn entry<C, E>(
    validate: impl Fn(&C) -> Result<(), ConfigError> + Send + Sync + 'static,
    make: impl Fn(&C, u64) -> Result<E, String> + Send + Sync + 'static,
) -> Entry
where
    C: Serialize + DeserializeOwned + Default + 'static,
    E: Env + Send + 'static,
    E::Info: StepStats,
{
    let defaults = to_table(&C::default());
    let make = Arc::new(make);
    let typed = |t: toml::Table| -> Result<C, ConfigError> {
        runkit::into_config_at(toml::Value::Table(t), "env")
    };
    let make_typed = make.clone();
    Entry {
        defaults,
        resolve: Arc::new(move |t| {
            let cfg = typed(t)?;
            validate(&cfg)?;
            Ok(to_table(&cfg))
        }),
        make: Arc::new(move |t, seed| {
            let cfg = typed(t.clone()).map_err(|e| e.to_string())?;
            let env = make_typed(&cfg, seed)?;
            Ok(Box::new(Erased(env)) as TrainEnv)
        }),
        prior: None,
    }
}

fn to_table<C: Serialize>(cfg: &C) -> toml::Table {
    match toml::Value::try_from(cfg) {
        Ok(toml::Value::Table(t)) => t,
        _ => panic!("an env config serialises to a table"),
    }
}

/// Registers the env `name`: its `[env]` table (without `name`) is a `C` (unknown keys are
/// refused with the closest key, missing keys take `C::default()`), and `make(&cfg, seed)`
/// builds one env; the config is valid when `make(&cfg, 0)` succeeds, and its error is shown
/// under `env`. Registering a name again replaces it; `puck_hit` is built in.
pub fn register_env<C, E>(
    name: &str,
    make: impl Fn(&C, u64) -> Result<E, String> + Send + Sync + Clone + 'static,
) where
    C: Serialize + DeserializeOwned + Default + 'static,
    E: Env + Send + 'static,
    E::Info: StepStats,
{
    let probe = make.clone();
    let validate = move |cfg: &C| {
        probe(cfg, 0)
            .map(drop)
            .map_err(|reason| ConfigError::new("env", reason))
    };
    REGISTRY
        .write()
        .expect("the env registry is never poisoned")
        .insert(name.to_string(), entry(validate, make));
}

/// [`register_env`] with the env's own prior, built from the same `[env]` table, for
/// `[prior] kind = "env"` (as the built-in `kuka_reach` registers the reactive benchmark's CEP).
pub fn register_env_with_prior<C, E>(
    name: &str,
    make: impl Fn(&C, u64) -> Result<E, String> + Send + Sync + Clone + 'static,
    prior: impl Fn(&C) -> Result<Arc<dyn Prior>, String> + Send + Sync + 'static,
) where
    C: Serialize + DeserializeOwned + Default + 'static,
    E: Env + Send + 'static,
    E::Info: StepStats,
{
    register_env(name, make);
    if let Some(e) = REGISTRY
        .write()
        .expect("the env registry is never poisoned")
        .get_mut(name)
    {
        e.prior = Some(typed_prior(prior));
    }
}

/// The registered env names.
pub fn env_names() -> Vec<String> {
    REGISTRY
        .read()
        .expect("the env registry is never poisoned")
        .keys()
        .cloned()
        .collect()
}

fn lookup(name: &str) -> Result<Entry, ConfigError> {
    REGISTRY
        .read()
        .expect("the env registry is never poisoned")
        .get(name)
        .cloned()
        .ok_or_else(|| {
            ConfigError::new(
                "env.name",
                format!(
                    "`{name}` is not a registered env; registered: {} (a user's crate adds its \
                     own with train::register_env)",
                    env_names().join(", ")
                ),
            )
        })
}

/// The `[env]` table of env `name` with every key at its default, `name` included.
pub(crate) fn env_defaults(name: &str) -> Result<toml::Table, ConfigError> {
    let mut t = lookup(name)?.defaults;
    t.insert("name".into(), name.into());
    Ok(t)
}

/// `[env]` checked against its env's keys, typed, validated and written back with every key
/// (what a run directory's config.toml records), `name` first.
pub(crate) fn resolve_env(mut table: toml::Table) -> Result<toml::Table, ConfigError> {
    let name = match table.remove("name") {
        None => PUCK_HIT.to_string(),
        Some(toml::Value::String(s)) => s,
        Some(other) => {
            return Err(ConfigError::new(
                "env.name",
                format!("{other} must be a string naming a registered env"),
            ));
        }
    };
    let entry = lookup(&name)?;
    check_keys(
        &toml::Value::Table(table.clone()),
        &toml::Value::Table(entry.defaults.clone()),
        "env",
    )?;
    let resolved = (entry.resolve)(table)?;
    let mut out = toml::Table::new();
    out.insert("name".into(), name.into());
    out.extend(resolved);
    Ok(out)
}

/// One env of a resolved `[env]` table.
pub(crate) fn make_env(table: &toml::Table, seed: u64) -> Result<TrainEnv, String> {
    let mut t = table.clone();
    let name = match t.remove("name") {
        Some(toml::Value::String(s)) => s,
        _ => PUCK_HIT.to_string(),
    };
    let entry = lookup(&name).map_err(|e| e.to_string())?;
    (entry.make)(&t, seed)
}

/// The prior a resolved `[env]` table's env registered with itself.
pub(crate) fn make_prior(table: &toml::Table) -> Result<Arc<dyn Prior>, String> {
    let mut t = table.clone();
    let name = match t.remove("name") {
        Some(toml::Value::String(s)) => s,
        _ => PUCK_HIT.to_string(),
    };
    let entry = lookup(&name).map_err(|e| e.to_string())?;
    let make = entry.prior.ok_or_else(|| {
        format!(
            "env `{name}` registers no prior of its own; use kind = \"experts\" (or \"puck_hit\" \
             for puck_hit)"
        )
    })?;
    make(&t)
}
