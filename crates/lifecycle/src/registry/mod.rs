//! Envs by name (`[env] name = "puck_hit"`), as Gymnasium's `register`: a user's crate registers
//! its env with the type of its `[env]` table and a constructor, then runs configs through
//! [`run`](crate::run), `train::run_sweep` or `train::cli_main` and gets
//! run directories, checkpoints, TensorBoard, sweeps and reports like the built-in task.

mod bind;
mod builtin;
mod learners;

pub(crate) use bind::{BindError, Bound, PriorSpec, bind};

pub use learners::{LearnerFactory, LearnerInputs, PPO, learner_kinds, register_learner};
pub(crate) use learners::{bind_learner, fold_ppo_keys, learner_template};

use std::collections::BTreeMap;
use std::sync::{Arc, LazyLock, RwLock};

use cep::Prior;
use env::{ActionError, BoxSpace, Env, EnvConfigError, Step, StepStats};
use serde::Serialize;
use serde::de::DeserializeOwned;

use files::strict_config::{ConfigError, check_keys, merge};

/// The name of the built-in task, the default of `env.name`.
pub const PUCK_HIT: &str = "puck_hit";
/// The built-in reaching task of the KUKA LWR (`env::kuka_reach::KukaReach`), with its own prior.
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
    /// The step's reward had the task been left as its episode started, if the env has it.
    pub untouched_reward: Option<f64>,
    /// The reward's named terms.
    pub reward_terms: Vec<(&'static str, f64)>,
    /// The step's named scalars ([`StepStats::scalars`]).
    pub scalars: Vec<(&'static str, f64)>,
    /// The ended episode's named metrics ([`StepStats::episode_scalars`]).
    pub episode_scalars: Vec<(&'static str, f64)>,
    /// The env's named running totals ([`StepStats::counters`]).
    pub counters: Vec<(&'static str, f64)>,
    /// A collision step's details, if the env reports them.
    pub collision_record: Option<rl::CollisionRecord>,
    /// The joints' speed and position against their limits, if the env has them.
    pub joint_limit_ratios: Option<[f64; 2]>,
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

    fn untouched_reward(&self) -> Option<f64> {
        self.untouched_reward
    }

    fn scalars(&self) -> Vec<(&'static str, f64)> {
        self.scalars.clone()
    }

    fn episode_scalars(&self) -> Vec<(&'static str, f64)> {
        self.episode_scalars.clone()
    }

    fn counters(&self) -> Vec<(&'static str, f64)> {
        self.counters.clone()
    }

    fn reward_terms(&self) -> Vec<(&'static str, f64)> {
        self.reward_terms.clone()
    }

    fn collision_record(&self) -> Option<rl::CollisionRecord> {
        self.collision_record
    }

    fn joint_limit_ratios(&self) -> Option<[f64; 2]> {
        self.joint_limit_ratios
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

    fn bodies(&self) -> Vec<env::Body> {
        self.0.bodies()
    }

    fn spec(&self) -> env::EnvSpec {
        self.0.spec()
    }

    fn restore_counters(&mut self, counters: &[(&'static str, f64)]) {
        self.0.restore_counters(counters);
    }

    fn step(&mut self, action: &[f64]) -> Result<Step<StepInfo>, ActionError> {
        let s = self.0.step(action)?;
        let info = StepInfo {
            collision: s.info.collision(),
            link_collision: s.info.link_collision(),
            distance: s.info.distance(),
            success: s.info.success(),
            untouched_reward: s.info.untouched_reward(),
            reward_terms: s.info.reward_terms(),
            scalars: s.info.scalars(),
            episode_scalars: s.info.episode_scalars(),
            counters: s.info.counters(),
            collision_record: s.info.collision_record(),
            joint_limit_ratios: s.info.joint_limit_ratios(),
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

/// Builds one env of a run, seeded: an env's config typed once, captured.
pub type EnvFactory = Arc<dyn Fn(u64) -> Result<TrainEnv, String> + Send + Sync>;

/// An `[env]` table (without `name`) typed and validated once: the table written back with every
/// key, and the factory of its envs.
type Resolve = dyn Fn(toml::Table) -> Result<(toml::Table, EnvFactory), ConfigError> + Send + Sync;
/// A `[prior]` table (without `kind`, given keys only) resolved against a resolved `[env]`.
type ResolvePrior =
    dyn Fn(&toml::Table, toml::Table) -> Result<toml::Table, ConfigError> + Send + Sync;
/// The prior of a resolved `[env]` and a resolved `[prior]`.
type MakePrior = dyn Fn(&toml::Table, &toml::Table) -> Result<Arc<dyn Prior>, String> + Send + Sync;

/// The prior an env registers with itself (`[prior] kind = "env"`), configured under `[prior]`.
#[derive(Clone)]
struct PriorEntry {
    defaults: toml::Table,
    resolve: Arc<ResolvePrior>,
    make: Arc<MakePrior>,
}

/// One registered env.
#[derive(Clone)]
struct Entry {
    defaults: toml::Table,
    resolve: Arc<Resolve>,
    prior: Option<PriorEntry>,
    /// `[env]` keys the env once had, with where they went.
    moved: Vec<(String, String)>,
}

static REGISTRY: LazyLock<RwLock<BTreeMap<String, Entry>>> =
    LazyLock::new(|| RwLock::new(builtin::builtins().into_iter().collect()));

/// The dotted path under `prefix` of the first key named `name` in `v` (a table's own keys
/// before those of its tables), for range errors reported by a crate that only knows the
/// field's name.
pub(crate) fn path_in(v: &toml::Value, name: &str, prefix: &str) -> Option<String> {
    let t = v.as_table()?;
    if t.contains_key(name) {
        return Some(format!("{prefix}.{name}"));
    }
    t.iter()
        .find_map(|(k, v)| path_in(v, name, &format!("{prefix}.{k}")))
}

/// An env's registration, built up and then [`register`](Registration::register)ed:
/// `Registration::new(name, make)`, optionally its own validation, its prior (configured under
/// `[prior]`, used by `[prior] kind = "env"`) and the keys it moved. [`register_env`] and
/// [`register_env_with_prior`] are its two common forms; the built-in tasks use it whole.
pub struct Registration<C> {
    name: String,
    entry: Entry,
    /// The env's constructor, kept typed for [`validated_by`](Self::validated_by).
    make: Arc<TypedMake<C>>,
}

/// An env's constructor from its typed config and a seed.
type TypedMake<C> = dyn Fn(&C, u64) -> Result<TrainEnv, String> + Send + Sync;

impl<C> Registration<C>
where
    C: Serialize + DeserializeOwned + Default + Send + Sync + 'static,
{
    /// The env `name`: its `[env]` table (without `name`) is a `C` (unknown keys are refused with
    /// the closest key, missing keys take `C::default()`), and `make(&cfg, seed)` builds one env;
    /// the config is valid when `make(&cfg, 0)` succeeds (the probe env a run's resolution builds
    /// for the spaces, its error shown under `env`), and, with
    /// [`validated_by`](Self::validated_by), the env's own check passes before that.
    pub fn new<E>(
        name: &str,
        make: impl Fn(&C, u64) -> Result<E, String> + Send + Sync + 'static,
    ) -> Self
    where
        E: Env + Send + 'static,
        E::Info: StepStats,
    {
        let make: Arc<TypedMake<C>> =
            Arc::new(move |cfg, seed| Ok(Box::new(Erased(make(cfg, seed)?)) as TrainEnv));
        Self {
            name: name.to_string(),
            entry: Entry {
                defaults: to_table(&C::default()),
                // No probe here: the run's resolution builds the one probe env it needs.
                resolve: resolver(|_: &C| Ok(()), make.clone()),
                prior: None,
                moved: Vec::new(),
            },
            make,
        }
    }

    /// Validates `[env]` with the env's own check, whose error names its key under `env`.
    pub fn validated_by(
        mut self,
        validate: impl Fn(&C) -> Result<(), EnvConfigError> + Send + Sync + 'static,
    ) -> Self {
        let make = self.make.clone();
        self.entry.resolve = resolver(
            move |cfg: &C| {
                validate(cfg).map_err(|e| ConfigError::new(format!("env.{}", e.key), e.reason))
            },
            make,
        );
        self
    }

    /// The env's own prior, a `P` under `[prior]` (with `kind = "env"`; unknown keys refused,
    /// missing ones the defaults', table by table), built by `make(&env, &prior)`.
    pub fn with_prior<P>(
        self,
        make: impl Fn(&C, &P) -> Result<Arc<dyn Prior>, String> + Send + Sync + 'static,
    ) -> Self
    where
        P: Serialize + DeserializeOwned + Default + 'static,
    {
        self.with_prior_resolved(|_: &C, _: &[&str], p: P| Ok(p), make)
    }

    /// [`with_prior`](Self::with_prior) whose `[prior]` is completed from the env first:
    /// `resolve(&env, given keys, prior)`, an error `(key, why)` with the key's dotted path.
    pub fn with_prior_resolved<P>(
        mut self,
        resolve: impl Fn(&C, &[&str], P) -> Result<P, (String, String)> + Send + Sync + 'static,
        make: impl Fn(&C, &P) -> Result<Arc<dyn Prior>, String> + Send + Sync + 'static,
    ) -> Self
    where
        P: Serialize + DeserializeOwned + Default + 'static,
    {
        let defaults = to_table(&P::default());
        let env_of = |t: &toml::Table| -> Result<C, ConfigError> {
            files::strict_config::into_config_at(toml::Value::Table(t.clone()), "env")
        };
        let template = defaults.clone();
        self.entry.prior = Some(PriorEntry {
            defaults: defaults.clone(),
            resolve: Arc::new(move |env, given| {
                check_keys(
                    &toml::Value::Table(given.clone()),
                    &toml::Value::Table(template.clone()),
                    "prior",
                )?;
                let keys: Vec<&str> = given.keys().map(String::as_str).collect();
                // Tables merge key by key: a `[prior]` that gives one key of `[prior.optimizer]`
                // keeps the task's other defaults there.
                let mut full = template.clone();
                merge(&mut full, given.clone());
                let prior: P =
                    files::strict_config::into_config_at(toml::Value::Table(full), "prior")?;
                let prior = resolve(&env_of(env)?, &keys, prior)
                    .map_err(|(key, reason)| ConfigError::new(key, reason))?;
                Ok(to_table(&prior))
            }),
            make: Arc::new(move |env, prior| {
                let env = env_of(env).map_err(|e| e.to_string())?;
                let prior: P = files::strict_config::into_config_at(
                    toml::Value::Table(prior.clone()),
                    "prior",
                )
                .map_err(|e| e.to_string())?;
                make(&env, &prior)
            }),
        });
        self
    }

    /// `[env]` keys the env once had: a config that gives one is refused with `where_now`.
    pub fn moved_keys(mut self, moved: &[(&str, &str)]) -> Self {
        self.entry.moved = moved
            .iter()
            .map(|(k, w)| (k.to_string(), w.to_string()))
            .collect();
        self
    }

    /// Registers it; a name registered again is replaced.
    pub fn register(self) {
        let (name, entry) = self.into_parts();
        REGISTRY
            .write()
            .expect("the env registry is never poisoned")
            .insert(name, entry);
    }

    fn into_parts(self) -> (String, Entry) {
        (self.name, self.entry)
    }
}

/// An env's `[env]` resolver: the table typed as a `C` (an error under its dotted key),
/// checked by `validate`, written back, and bound with its typed config into a factory.
fn resolver<C>(
    validate: impl Fn(&C) -> Result<(), ConfigError> + Send + Sync + 'static,
    make: Arc<TypedMake<C>>,
) -> Arc<Resolve>
where
    C: Serialize + DeserializeOwned + Send + Sync + 'static,
{
    Arc::new(move |t| {
        let cfg: C = files::strict_config::into_config_at(toml::Value::Table(t), "env")?;
        validate(&cfg)?;
        let table = to_table(&cfg);
        let make = make.clone();
        let factory: EnvFactory = Arc::new(move |seed| make(&cfg, seed));
        Ok((table, factory))
    })
}

fn to_table<C: Serialize>(cfg: &C) -> toml::Table {
    match toml::Value::try_from(cfg) {
        Ok(toml::Value::Table(t)) => t,
        _ => panic!("a config serialises to a table"),
    }
}

/// Registers the env `name`: its `[env]` table (without `name`) is a `C` (unknown keys are
/// refused with the closest key, missing keys take `C::default()`), and `make(&cfg, seed)`
/// builds one env; the config is valid when `make(&cfg, 0)` succeeds, and its error is shown
/// under `env`. Registering a name again replaces it; `puck_hit` and `kuka_reach` are built in.
pub fn register_env<C, E>(
    name: &str,
    make: impl Fn(&C, u64) -> Result<E, String> + Send + Sync + 'static,
) where
    C: Serialize + DeserializeOwned + Default + Send + Sync + 'static,
    E: Env + Send + 'static,
    E::Info: StepStats,
{
    Registration::new(name, make).register();
}

/// [`register_env`] with the env's own prior for `[prior] kind = "env"`: a `P` read from
/// `[prior]` (its keys beside `kind`), built with the env's config by `prior(&env, &p)` (as the
/// built-in `kuka_reach` registers the reactive benchmark's CEP).
pub fn register_env_with_prior<C, E, P>(
    name: &str,
    make: impl Fn(&C, u64) -> Result<E, String> + Send + Sync + 'static,
    prior: impl Fn(&C, &P) -> Result<Arc<dyn Prior>, String> + Send + Sync + 'static,
) where
    C: Serialize + DeserializeOwned + Default + Send + Sync + 'static,
    E: Env + Send + 'static,
    E::Info: StepStats,
    P: Serialize + DeserializeOwned + Default + 'static,
{
    Registration::new(name, make).with_prior(prior).register();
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
/// (what a run directory's config.toml records), `name` first: an unknown key is refused with the
/// closest valid one, a bad value under its dotted path (what the Python package's keyword
/// arguments go through).
pub fn resolve_env(table: toml::Table) -> Result<toml::Table, ConfigError> {
    bind_env(table).map(|(resolved, _)| resolved)
}

/// [`resolve_env`]'s table and the factory of its envs, in one pass: the env's config is typed
/// once here, and each call of the factory builds one env with its seed.
pub fn bind_env(mut table: toml::Table) -> Result<(toml::Table, EnvFactory), ConfigError> {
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
    check_moved(&name, table.keys().map(String::as_str))?;
    check_keys(
        &toml::Value::Table(table.clone()),
        &toml::Value::Table(entry.defaults.clone()),
        "env",
    )?;
    let (resolved, factory) = (entry.resolve)(table)?;
    let mut out = toml::Table::new();
    out.insert("name".into(), name.into());
    out.extend(resolved);
    Ok((out, factory))
}

/// Refuses an `[env]` key (its first segment) that env `name` has moved out of `[env]`, with
/// where it is now; unknown names pass (their lookup reports them).
pub(crate) fn check_moved<'a>(
    name: &str,
    keys: impl IntoIterator<Item = &'a str>,
) -> Result<(), ConfigError> {
    let Ok(entry) = lookup(name) else {
        return Ok(());
    };
    for key in keys {
        let first = key.split(['.', '[']).next().unwrap_or(key);
        if let Some((_, where_now)) = entry.moved.iter().find(|(k, _)| k == first) {
            return Err(ConfigError::new(
                format!("env.{first}"),
                format!("moved out of [env]: {where_now}"),
            ));
        }
    }
    Ok(())
}

/// The env's own prior of a resolved `[env]` table (`None` if it registers none).
fn prior_entry(env: &toml::Table) -> Result<(String, Option<PriorEntry>), ConfigError> {
    let name = match env.get("name") {
        Some(toml::Value::String(s)) => s.clone(),
        _ => PUCK_HIT.to_string(),
    };
    let entry = lookup(&name)?;
    Ok((name, entry.prior))
}

fn without_name(env: &toml::Table) -> toml::Table {
    let mut t = env.clone();
    t.remove("name");
    t
}

/// The `[prior]` keys (with every default) of the prior the env of a resolved `[env]`
/// registered, `None` if it registered none.
pub(crate) fn prior_defaults(env: &toml::Table) -> Option<toml::Table> {
    prior_entry(env).ok()?.1.map(|p| p.defaults)
}

/// A `[prior]` table of the env's own prior (its keys without `kind`) checked, completed and
/// written back with every key, against a resolved `[env]`.
pub(crate) fn resolve_prior(
    env: &toml::Table,
    given: toml::Table,
) -> Result<toml::Table, ConfigError> {
    let (name, prior) = prior_entry(env)?;
    let prior = prior.ok_or_else(|| no_prior(&name))?;
    (prior.resolve)(&without_name(env), given)
}

fn no_prior(name: &str) -> ConfigError {
    ConfigError::new(
        "prior.kind",
        format!(
            "env `{name}` registers no prior of its own; declare one with kind = \"experts\" \
             and [[prior.expert]] entries"
        ),
    )
}

/// The prior a resolved `[env]` table's env registered with itself, of a resolved `[prior]`.
pub(crate) fn make_prior(env: &toml::Table, prior: &toml::Table) -> Result<Arc<dyn Prior>, String> {
    let (name, entry) = prior_entry(env).map_err(|e| e.to_string())?;
    let entry = entry.ok_or_else(|| no_prior(&name).to_string())?;
    (entry.make)(&without_name(env), prior)
}
