//! Run configs: one TOML file per experiment with sections [run], [method], [env], [prior],
//! [ppo], [bc]. Unknown keys are rejected with the closest valid key suggested, values out of
//! range with the key's dotted path and the accepted range.

use std::path::{Path, PathBuf};

use cep::{ExpertConfig, ExpertsPriorConfig};
pub use files::strict_config::ConfigError;
pub(crate) use files::strict_config::{
    check_keys, check_run_name, into_config, parse_config, read_config,
};
use rl::{BcConfig, Method, PpoConfig};
use serde::{Deserialize, Serialize};

/// `[run]`: what to run and where its outputs go.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RunSection {
    /// Name of the experiment, the first part of the run directory's name (default: "run").
    pub name: String,
    /// Seed of every random draw of the run (default: 0).
    pub seed: u64,
    /// PPO fits (iterations of collect + update) to run (default: 48, ≈ 2 M env steps at the
    /// paper's 42 000 steps per fit).
    pub fits: usize,
    /// Write a checkpoint every this many fits, 0 = only at the end (default: 5).
    pub checkpoint_every: usize,
    /// Checkpoints kept, the newest (default: 3).
    pub keep_checkpoints: usize,
    /// Parent folder of run directories (default: "runs").
    pub out_dir: PathBuf,
    /// Write collisions.csv: every training step that collided, with its deepest pair and that
    /// pair's gaps over the last three steps, for envs that report them (the reaching task;
    /// default: false).
    pub log_collisions: bool,
    /// Record one episode of the policy every this many fits into
    /// `recordings/fit_<k>.rrd`, for the rerun viewer: the deterministic policy after fit k
    /// through the run's composer, on the evaluation's first seed (needs a build with the
    /// `viewer` feature; default: 0, never).
    pub record_every: usize,
}

impl Default for RunSection {
    fn default() -> Self {
        Self {
            name: "run".into(),
            seed: 0,
            fits: 48,
            checkpoint_every: 5,
            keep_checkpoints: 3,
            out_dir: PathBuf::from("runs"),
            log_collisions: false,
            record_every: 0,
        }
    }
}

/// `[prior]` of a run config: the task's coded prior, or a tree declared expert by expert.
/// A task's prior keeps its keys as a table, checked, completed and written back by the
/// registry with the task's own rules (as `[env]` is).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum PriorConfig {
    /// The coded PuckHit prior (the default; `kind` may be left out): `puck_hit`'s own prior,
    /// its keys (`env::puck_hit::PuckHitPriorConfig`) beside `kind`; only with `env.name =
    /// "puck_hit"`.
    PuckHit(toml::Table),
    /// A declared tree.
    Experts(ExpertsPriorConfig),
    /// The prior the env registers with itself (`kuka_reach`: the reactive benchmark's CEP,
    /// `env::kuka_reach::ReachPriorConfig`), its keys beside `kind`.
    Env(toml::Table),
}

/// A whole experiment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RunConfig {
    /// `[run]`.
    pub run: RunSection,
    /// `[method]`: the composer (kind = ppo | cep_ppo_fixed | cep_ppo_learned |
    /// cep_ppo_policy_sigma | cep_ppo_policy_sigma_fixed | residual_ppo | bc_ppo | prior).
    pub method: Method,
    /// `[env]`: `name`, a registered env (default "puck_hit", the PuckHit task of
    /// `env::puck_hit::EnvConfig`), and that env's own keys, every one written out once loaded.
    pub env: toml::Table,
    /// `[prior]`: the CEP prior and its optimiser — `kind = "puck_hit"` (the coded prior, the
    /// default) or `kind = "experts"` (a tree declared in `[[prior.expert]]` entries).
    pub prior: PriorConfig,
    /// `[learner]`: `kind`, a registered learner (default "ppo", whose keys are `[ppo]`'s), and
    /// that learner's own keys. Left out of a written config when it is PPO's.
    #[serde(skip_serializing_if = "is_ppo")]
    pub learner: toml::Table,
    /// `[ppo]`: the PPO learner.
    pub ppo: PpoConfig,
    /// `[bc]`: behavioural cloning (bc_ppo only).
    pub bc: BcConfig,
}

impl Default for RunConfig {
    fn default() -> Self {
        Self {
            run: RunSection::default(),
            method: Method::CEP_PPO_LEARNED,
            env: crate::registry::env_defaults(crate::registry::PUCK_HIT)
                .expect("puck_hit is built in"),
            prior: PriorConfig::PuckHit(
                crate::registry::prior_defaults(
                    &crate::registry::env_defaults(crate::registry::PUCK_HIT)
                        .expect("puck_hit is built in"),
                )
                .expect("puck_hit registers its prior"),
            ),
            learner: toml::Table::new(),
            ppo: PpoConfig::default(),
            bc: BcConfig::default(),
        }
    }
}

/// `[learner]` says PPO (or nothing): written configs leave it out.
fn is_ppo(learner: &toml::Table) -> bool {
    learner.keys().all(|k| k == "kind")
        && learner
            .get("kind")
            .is_none_or(|k| k.as_str() == Some(crate::registry::PPO))
}

/// The string a config gives at `section.key` (the last `section.key=` override, else the
/// file's), for its keys' template: `env.name` (the env) and `prior.kind`; `default` when it
/// gives none or cannot be parsed (the parse reports that).
fn named_in(
    file: &toml::Table,
    overrides: &[String],
    section: &str,
    key: &str,
    default: &str,
) -> String {
    let dotted = format!("{section}.{key}");
    let over = overrides.iter().rev().find_map(|o| {
        let (k, v) = o.split_once('=')?;
        (k.trim() == dotted).then(|| v.trim().trim_matches('"').to_string())
    });
    over.or_else(|| file.get(section)?.get(key)?.as_str().map(str::to_string))
        .unwrap_or_else(|| default.to_string())
}

/// `[prior]` before it is typed, after `[env]` is resolved: `kind` defaults to `puck_hit`
/// (a config may leave it out). A task's prior (`puck_hit`, `env`)
/// is checked, completed and written back by the registry; a declared one's keys are checked
/// and each `[[prior.expert]]` entry typed on its own so that an error names it.
fn check_prior(doc: &mut toml::Value) -> Result<(), ConfigError> {
    let env = doc
        .get("env")
        .and_then(|e| e.as_table())
        .cloned()
        .unwrap_or_default();
    let ppo = doc
        .get("method")
        .and_then(|m| m.get("kind"))
        .and_then(|k| k.as_str())
        == Some("ppo");
    let Some(root) = doc.as_table_mut() else {
        return Ok(());
    };
    let prior = root
        .entry("prior")
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    let Some(prior) = prior.as_table_mut() else {
        return Err(ConfigError::new("prior", "must be a table"));
    };
    let kind = prior
        .entry("kind")
        .or_insert_with(|| "puck_hit".into())
        .clone();
    let mut body = prior.clone();
    body.remove("kind");
    let env_name = env
        .get("name")
        .and_then(|n| n.as_str())
        .unwrap_or(crate::registry::PUCK_HIT)
        .to_string();
    match kind.as_str() {
        Some(k @ ("puck_hit" | "env")) => {
            if k == "puck_hit" && env_name != crate::registry::PUCK_HIT {
                if ppo && body.is_empty() {
                    return Ok(()); // PPO on a user's env: the default prior is never built
                }
                return Err(ConfigError::new(
                    "prior.kind",
                    format!(
                        "\"puck_hit\" is the prior of env.name = \"puck_hit\", not of \
                         `{env_name}`; declare the prior of another env with kind = \"experts\" \
                         and [[prior.expert]] entries"
                    ),
                ));
            }
            let resolved = crate::registry::resolve_prior(&env, body)?;
            prior.retain(|key, _| key == "kind");
            prior.extend(resolved);
            Ok(())
        }
        Some("experts") => {
            let template = toml::Value::try_from(ExpertsPriorConfig::default())
                .expect("the default priors serialise");
            let body = toml::Value::Table(body);
            check_keys(&body, &template, "prior")?;
            if let Some(experts) = prior.get("expert") {
                let list = experts.as_array().ok_or_else(|| {
                    ConfigError::new("prior.expert", "must be a list of [[prior.expert]] tables")
                })?;
                for (i, e) in list.iter().enumerate() {
                    check_expert_kind(e, i)?;
                    let expert = files::strict_config::into_config_at::<ExpertConfig>(
                        e.clone(),
                        &format!("prior.expert[{i}]"),
                    )?;
                    if let ExpertConfig::Custom(c) = expert {
                        c.check().map_err(|e| {
                            ConfigError::new(format!("prior.expert[{i}]"), e.to_string())
                        })?;
                    }
                }
            }
            // A value of the wrong type or an unknown variant (`optimizer.solver = "exat"`) is
            // an error under `prior`, not the whole config.
            files::strict_config::into_config_at::<ExpertsPriorConfig>(body, "prior").map(drop)
        }
        _ => Err(ConfigError::new(
            "prior.kind",
            format!(
                "{kind} is not a prior; accepted: \"puck_hit\" (the coded PuckHit prior, the \
                 default), \"experts\" (a tree declared in [[prior.expert]] entries) or \
                 \"env\" (the prior the env registers, e.g. kuka_reach's CEP)"
            ),
        )),
    }
}

/// A PPO key's override (`ppo.std0=…` or `learner.std0=…`) at the section the file gives that
/// key in, [ppo] or [learner]; any other override as it is.
fn ppo_override_place(file: &toml::Table, template: &toml::Value, o: &str) -> String {
    let Some((key, value)) = o.split_once('=') else {
        return o.to_string();
    };
    let key = key.trim();
    let (section, rest) = match key.split_once('.') {
        Some((s @ ("ppo" | "learner"), rest)) => (s, rest),
        _ => return o.to_string(),
    };
    let first = rest.split(['.', '[']).next().unwrap_or(rest);
    let is_ppo_key = template.get("ppo").and_then(|p| p.get(first)).is_some();
    let in_learner = file.get("learner").and_then(|l| l.get(first)).is_some();
    match (section, is_ppo_key && first != "kind", in_learner) {
        ("ppo", true, true) => format!("learner.{rest}={value}"),
        ("learner", true, false) => format!("ppo.{rest}={value}"),
        _ => o.to_string(),
    }
}

/// `prior.expert[i].kind` names a built-in or registered expert kind (`cep::register_expert`).
fn check_expert_kind(expert: &toml::Value, i: usize) -> Result<(), ConfigError> {
    match expert.get("kind").and_then(toml::Value::as_str) {
        Some(kind) if !cep::expert_kinds().iter().any(|k| k == kind) => Err(ConfigError::new(
            format!("prior.expert[{i}].kind"),
            format!(
                "unknown variant `{kind}`, expected one of {}",
                cep::expert_kinds()
                    .iter()
                    .map(|k| format!("`{k}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        )),
        _ => Ok(()),
    }
}

impl RunConfig {
    /// Reads a config file with its keys and values checked and its `[env]` typed, without
    /// building the probe env, the prior or the learner: what a caller needs that only reads
    /// the config (a progress label, `--fits` rewriting a run's `run.fits`).
    pub fn read(path: &Path, overrides: &[String]) -> Result<Self, ConfigError> {
        let (cfg, _) = Self::parse(&read_config(path)?, overrides)?;
        cfg.check_values()?;
        Ok(cfg)
    }

    /// The config of `text` with `overrides`, and the factory of its envs from typing `[env]`.
    pub(crate) fn parse(
        text: &str,
        overrides: &[String],
    ) -> Result<(Self, crate::registry::EnvFactory), ConfigError> {
        // A key the env moved out of [env] (kuka_reach's [env.cep]) names its new place, in the
        // file or in an override.
        // The file's tables, read once here for the names that choose the keys' template (a
        // file that does not parse gets its error from `parse_config`).
        let file: toml::Table = toml::from_str(text).unwrap_or_default();
        let name = named_in(&file, overrides, "env", "name", crate::registry::PUCK_HIT);
        let file_env: Vec<String> = file
            .get("env")
            .and_then(|e| e.as_table())
            .map(|e| e.keys().cloned().collect())
            .unwrap_or_default();
        let overridden = overrides
            .iter()
            .filter_map(|o| o.split_once('=')?.0.trim().strip_prefix("env."));
        crate::registry::check_moved(&name, file_env.iter().map(String::as_str).chain(overridden))?;
        let mut template =
            toml::Value::try_from(RunConfig::default()).expect("the default config serialises");
        // [env]'s keys are those of the env it names.
        if let Ok(defaults) = crate::registry::env_defaults(&name) {
            // [prior]'s are those of the prior it names: the env's own, or a declared one.
            let kind = named_in(&file, overrides, "prior", "kind", "puck_hit");
            let mut prior = match kind.as_str() {
                "experts" => toml::Value::try_from(ExpertsPriorConfig::default())
                    .ok()
                    .and_then(|v| v.as_table().cloned()),
                _ => crate::registry::prior_defaults(&defaults),
            }
            .unwrap_or_default();
            prior.insert("kind".into(), kind.into());
            template["prior"] = toml::Value::Table(prior);
            template["env"] = toml::Value::Table(defaults);
        }
        // [learner]'s keys are those of the learner it names.
        let learner = named_in(&file, overrides, "learner", "kind", crate::registry::PPO);
        if let Some(t) = template.as_table_mut() {
            let learner = crate::registry::learner_template(&learner)?;
            t.insert("learner".into(), toml::Value::Table(learner));
        }
        // PPO's keys may live in [ppo] or in [learner]: an override of one sets it where the
        // file has it, so that it overrides the file rather than clash with it.
        let overrides: Vec<String> = if learner == crate::registry::PPO {
            overrides
                .iter()
                .map(|o| ppo_override_place(&file, &template, o))
                .collect()
        } else {
            overrides.to_vec()
        };
        let mut doc = parse_config(text, &overrides, &template)?;
        crate::registry::fold_ppo_keys(&mut doc)?;
        let env = match doc.get("env") {
            Some(toml::Value::Table(t)) => t.clone(),
            Some(_) => return Err(ConfigError::new("env", "must be a table")),
            None => toml::Table::new(),
        };
        let (env, envs) = crate::registry::bind_env(env)?;
        let env = toml::Value::Table(env);
        if let Some(t) = doc.as_table_mut() {
            t.insert("env".into(), env);
        }
        check_prior(&mut doc)?;
        let given = |section: &str, key: &str| doc.get(section).and_then(|t| t.get(key)).is_some();
        let gain_given = given("ppo", "actor_out_gain");
        let mut cfg: RunConfig = into_config(doc, "config")?;
        // Residual PPO's own default: the residual mean starts at exactly zero, so the first
        // actions are the prior's. Resolved here so the run directory's config.toml says it.
        if cfg.method == Method::ResidualPpo && !gain_given {
            cfg.ppo.actor_out_gain = 0.0;
        }
        // The policy-σ kinds hand PPO's σ to the composer, the fixed one freezes it: the
        // method says so, not a key of its own.
        cfg.method.configure(&mut cfg.ppo);
        Ok((cfg, envs))
    }

    /// The registered learner `[learner]` names (`ppo` when it names none).
    pub fn learner_kind(&self) -> &str {
        self.learner
            .get("kind")
            .and_then(|v| v.as_str())
            .unwrap_or(crate::registry::PPO)
    }

    /// The registered env `[env]` names.
    pub fn env_name(&self) -> &str {
        self.env
            .get("name")
            .and_then(|v| v.as_str())
            .unwrap_or(crate::registry::PUCK_HIT)
    }

    /// `[env]` as PuckHit's config, when the env is PuckHit.
    pub fn puck_hit_env(&self) -> Option<env::puck_hit::EnvConfig> {
        if self.env_name() != crate::registry::PUCK_HIT {
            return None;
        }
        let mut t = self.env.clone();
        t.remove("name");
        toml::Value::Table(t).try_into().ok()
    }

    /// `[prior]` as the coded PuckHit prior's config, when it is that prior.
    pub fn puck_hit_prior(&self) -> Option<env::puck_hit::PuckHitPriorConfig> {
        match &self.prior {
            PriorConfig::PuckHit(t) => toml::Value::Table(t.clone()).try_into().ok(),
            _ => None,
        }
    }

    /// The resolved config as TOML (what a run directory stores).
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).expect("the config serialises")
    }
}

/// A config given by path, or a bare name looked up in `configs_dir` (`cep_ppo` or
/// `cep_ppo.toml`).
pub fn resolve_config_path(arg: &str, configs_dir: &Path) -> PathBuf {
    let given = PathBuf::from(arg);
    if given.exists() || given.components().count() > 1 {
        return given;
    }
    let name = if arg.ends_with(".toml") {
        arg.to_string()
    } else {
        format!("{arg}.toml")
    };
    configs_dir.join(name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_override_inside_a_missing_nested_table_keeps_its_other_defaults() {
        let d = RunConfig::default();
        let cfg = RunConfig::from_toml(
            "[env]\nepisode_steps = 10\n",
            &[
                "env.puck_start.x=[-0.55, -0.45]".into(),
                "prior.table.beta=0.1".into(),
            ],
        )
        .unwrap();
        let (env, d_env) = (cfg.puck_hit_env().unwrap(), d.puck_hit_env().unwrap());
        assert_eq!(env.puck_start.x, [-0.55, -0.45]);
        assert_eq!(env.puck_start.y, d_env.puck_start.y);
        assert_eq!(env.episode_steps, 10);
        let (Some(p), Some(dp)) = (cfg.puck_hit_prior(), d.puck_hit_prior()) else {
            panic!("the coded prior");
        };
        assert_eq!(p.table.beta, 0.1);
        assert_eq!(p.table.gamma, dp.table.gamma);
        // The file's own table is not replaced by the defaults.
        let cfg = RunConfig::from_toml(
            "[env.puck_start]\nx = [-0.5, -0.45]\ny = [0.0, 0.1]\n",
            &["env.puck_start.x=[-0.55, -0.45]".into()],
        )
        .unwrap();
        assert_eq!(cfg.puck_hit_env().unwrap().puck_start.y, [0.0, 0.1]);
    }

    #[test]
    fn unknown_keys_get_the_closest_suggestion() {
        let err = RunConfig::from_toml("[ppo]\nlr_acotr = 1e-3\n", &[]).unwrap_err();
        assert_eq!(err.key, "ppo.lr_acotr");
        assert!(err.reason.contains("did you mean `ppo.lr_actor`"), "{err}");
        let err = RunConfig::from_toml("[envv]\n", &[]).unwrap_err();
        assert!(err.reason.contains("`env`"), "{err}");
    }

    #[test]
    fn out_of_range_values_name_their_path() {
        let err = RunConfig::from_toml("[ppo]\nclip = 2.0\n", &[]).unwrap_err();
        assert_eq!(err.key, "ppo.clip");
        let err = RunConfig::from_toml("[env]\npuck_mass = -1.0\n", &[]).unwrap_err();
        assert_eq!(err.key, "env.puck_mass");
        let err = RunConfig::from_toml("[prior.optimizer]\nsamples = 0\n", &[]).unwrap_err();
        assert_eq!(err.key, "prior.optimizer.samples");
        let err = RunConfig::from_toml("[method]\nkind = \"cep_ppo_fixed\"\nsigma_h = -1.0\n", &[])
            .unwrap_err();
        assert_eq!(err.key, "method.sigma_h");
    }

    #[test]
    fn overrides_apply_and_are_validated() {
        let cfg =
            RunConfig::from_toml("", &["ppo.lr_actor=3e-4".into(), "run.name=abc".into()]).unwrap();
        assert_eq!(cfg.ppo.lr_actor, 3e-4);
        assert_eq!(cfg.run.name, "abc");
        let err = RunConfig::from_toml("", &["ppo.gamma=1.5".into()]).unwrap_err();
        assert_eq!(err.key, "ppo.gamma");
        let err = RunConfig::from_toml("", &["ppo.gama=0.9".into()]).unwrap_err();
        assert!(err.reason.contains("ppo.gamma"), "{err}");
        // The resolved config round-trips.
        let again = RunConfig::from_toml(&cfg.to_toml(), &[]).unwrap();
        assert_eq!(again.config(), cfg.config());
    }

    /// A section that is not a table is named, whether the file or an override reaches into it.
    #[test]
    fn a_section_that_is_not_a_table_is_named() {
        let err = RunConfig::from_toml("run = 3\n", &["run.name=\"x\"".into()]).unwrap_err();
        assert_eq!(err.key, "run");
        assert!(err.reason.contains("of type integer, not a table"), "{err}");
        let err = RunConfig::from_toml("ppo = \"fast\"\n", &[]).unwrap_err();
        assert_eq!(err.key, "ppo");
    }
}
