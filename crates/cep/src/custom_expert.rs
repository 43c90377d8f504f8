//! Experts of a user's kind in `[[prior.expert]]`: a crate registers a kind with the type of its
//! keys and the energy it builds from an observation ([`register_expert`]), and a declared prior
//! uses it by name like a built-in expert, its keys checked where the config is read.

use std::collections::BTreeMap;
use std::sync::{Arc, LazyLock, RwLock};

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::energy::{BoxBounds, Energy, Gaussian, HalfSpace};
use crate::error::CepError;

/// The built-in kinds of `[[prior.expert]]`, in [`ExpertConfig`](crate::ExpertConfig)'s order.
pub const BUILTIN_EXPERTS: [&str; 5] = ["go_to", "gaussian", "half_space", "box", "approach_limit"];

/// The energy a registered expert builds for one observation, over its action entries.
#[derive(Debug)]
pub enum ExpertEnergy {
    /// A Gaussian expert: it joins the product the search starts from.
    Gaussian(Gaussian),
    /// A hard half-space: the fallback projects onto it where no sample is feasible.
    HalfSpace(HalfSpace),
    /// A hard box: the fallback clips to it.
    Box(BoxBounds),
    /// Any other energy, evaluated on the search's samples only.
    Other(Box<dyn Energy>),
    /// Inactive for this observation (an approach limit far from its surface).
    Inactive,
}

/// Whether a registered kind is a Gaussian expert: the declared prior needs a Gaussian on every
/// action entry (the search starts from their product), and counts only these.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExpertRole {
    /// It always builds an [`ExpertEnergy::Gaussian`].
    Gaussian,
    /// A constraint or any other energy.
    Other,
}

/// One `[[prior.expert]]` entry of a registered kind: `kind`, `beta` and `action` as every
/// expert has them, and the kind's own keys.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CustomExpert {
    /// The registered kind.
    pub kind: String,
    /// Weight β (default 1; 0 switches it off).
    #[serde(default = "one")]
    pub beta: f64,
    /// Action entries the expert is defined on (default: all).
    #[serde(default)]
    pub action: Vec<usize>,
    /// The kind's own keys, typed by its registration.
    #[serde(flatten)]
    pub keys: toml::Table,
}

fn one() -> f64 {
    1.0
}

/// A registered expert's energy for an observation, its keys typed once.
pub(crate) type BuildEnergy = dyn Fn(&[f64]) -> Result<ExpertEnergy, CepError> + Send + Sync;

/// Types a kind's keys into its energy builder; the error names what is wrong.
type Bind = dyn Fn(&toml::Table) -> Result<Arc<BuildEnergy>, String> + Send + Sync;

struct Entry {
    role: ExpertRole,
    bind: Arc<Bind>,
    /// The keys typed and written back: those given, and the type's defaults for the rest.
    complete: Arc<Complete>,
}

/// Types a registered kind's keys and writes them back whole.
type Complete = dyn Fn(&toml::Table) -> Result<toml::Table, String> + Send + Sync;

static EXPERTS: LazyLock<RwLock<BTreeMap<String, Entry>>> =
    LazyLock::new(|| RwLock::new(BTreeMap::new()));

/// Registers expert `kind` for `[[prior.expert]]`: its keys beside `kind`, `beta` and `action`
/// are a `C` (unknown keys are refused where the config is read when `C` says
/// `#[serde(deny_unknown_fields)]`, and ignored otherwise), and `build(&c, obs)` is its energy for an observation, over its action entries.
/// Registering a kind again replaces it.
///
/// # Panics
/// If `kind` is a built-in kind ([`BUILTIN_EXPERTS`]).
///
/// ```
/// use cep::{ExpertEnergy, ExpertRole, Gaussian};
///
/// /// Hold still: N(0, σ² I) over the expert's action entries.
/// #[derive(serde::Serialize, serde::Deserialize)]
/// #[serde(deny_unknown_fields)]
/// struct Still {
///     sigma: f64,
///     dim: usize,
/// }
///
/// cep::register_expert("still", ExpertRole::Gaussian, |c: &Still, _obs| {
///     Gaussian::diagonal(&vec![0.0; c.dim], &vec![c.sigma * c.sigma; c.dim]).map(ExpertEnergy::Gaussian)
/// });
/// assert!(cep::expert_kinds().contains(&"still".to_string()));
/// ```
pub fn register_expert<C>(
    kind: &str,
    role: ExpertRole,
    build: impl Fn(&C, &[f64]) -> Result<ExpertEnergy, CepError> + Send + Sync + 'static,
) where
    C: Serialize + DeserializeOwned + Send + Sync + 'static,
{
    assert!(
        !BUILTIN_EXPERTS.contains(&kind),
        "`{kind}` is a built-in expert kind; register yours under another name"
    );
    let build = Arc::new(build);
    let bind = move |keys: &toml::Table| -> Result<Arc<BuildEnergy>, String> {
        let c: C = toml::Value::Table(keys.clone())
            .try_into()
            .map_err(|e: toml::de::Error| e.to_string().trim().replace('\n', " "))?;
        let build = build.clone();
        Ok(Arc::new(move |obs: &[f64]| build(&c, obs)))
    };
    let complete = |keys: &toml::Table| -> Result<toml::Table, String> {
        let c: C = toml::Value::Table(keys.clone())
            .try_into()
            .map_err(|e: toml::de::Error| e.to_string().trim().replace('\n', " "))?;
        match toml::Value::try_from(&c) {
            Ok(toml::Value::Table(t)) => Ok(t),
            Ok(_) => Err("its keys do not write back as a table".into()),
            Err(e) => Err(e.to_string()),
        }
    };
    let entry = Entry {
        role,
        bind: Arc::new(bind),
        complete: Arc::new(complete),
    };
    EXPERTS
        .write()
        .expect("the expert registry is never poisoned")
        .insert(kind.to_string(), entry);
}

/// Every kind `[[prior.expert]]` accepts: the built-in ones, then the registered ones.
pub fn expert_kinds() -> Vec<String> {
    let registered = EXPERTS
        .read()
        .expect("the expert registry is never poisoned");
    BUILTIN_EXPERTS
        .iter()
        .map(|k| k.to_string())
        .chain(registered.keys().cloned())
        .collect()
}

/// A registered kind's keys as its type reads them: those given, and its defaults for the rest
/// (what a run's config.toml records, so that a changed default cannot change a resumed run).
pub(crate) fn complete_keys(kind: &str, keys: &toml::Table) -> Result<toml::Table, String> {
    let complete = EXPERTS
        .read()
        .expect("the expert registry is never poisoned")
        .get(kind)
        .map(|e| e.complete.clone())
        .ok_or_else(|| format!("`{kind}` is not a registered expert kind"))?;
    complete(keys)
}

/// `kind` is a registered (not built-in) expert kind.
pub fn is_registered_expert(kind: &str) -> bool {
    EXPERTS
        .read()
        .expect("the expert registry is never poisoned")
        .contains_key(kind)
}

impl CustomExpert {
    /// Its kind's role and its keys typed into its energy builder.
    pub(crate) fn bind(&self) -> Result<(ExpertRole, Arc<BuildEnergy>), CepError> {
        let entry = EXPERTS
            .read()
            .expect("the expert registry is never poisoned")
            .get(&self.kind)
            .map(|e| (e.role, e.bind.clone()));
        let (role, bind) = entry.ok_or_else(|| CepError::UnknownExpert {
            kind: self.kind.clone(),
            accepted: expert_kinds().join(", "),
        })?;
        let build = bind(&self.keys).map_err(|reason| CepError::ExpertKeys {
            kind: self.kind.clone(),
            reason,
        })?;
        Ok((role, build))
    }

    /// Its keys type as its kind's (the check a config reader makes before building).
    pub fn check(&self) -> Result<(), CepError> {
        self.bind().map(drop)
    }
}
