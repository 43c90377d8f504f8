//! Evaluating a run's last checkpoint: its deterministic policy through the run's composer, and
//! the picture of one episode.

use std::path::Path;

use env::Env;
use rl::{Composed, Method, try_roll_out};

use super::checkpoints::restore_newest;
use super::{in_env, load_resolved};
use crate::config::RunConfig;
use crate::error::TrainError;
use crate::registry::TrainEnv;

/// Seed of the first evaluation episode (episode k uses this + k), apart from training's.
pub const EVAL_SEED: u64 = 1_000_000;

/// A deterministic policy from agent observations to agent actions a_H.
pub use rl::Policy;

/// The run in `dir`'s config, its env behind its composer, and its deterministic policy:
/// a_H = μ_θ(s) from the newest intact checkpoint (ignored by the `prior` method, whose env
/// action is the prior's optimum). What [`evaluate`] and [`render_episode`] run.
pub fn eval_policy(dir: &Path) -> Result<(RunConfig, Composed<TrainEnv>, Policy), TrainError> {
    let run = load_resolved(dir)?;
    let cfg = run.config().clone();
    let env = run.composed_env(0).map_err(TrainError::Build)?;
    if cfg.method == Method::Prior {
        let dim = env.action_space().dim();
        return Ok((cfg, env, Box::new(move |_: &[f64]| vec![0.0; dim])));
    }
    let mut learner = run.learner(true)?;
    restore_newest(dir, learner.as_mut())?.ok_or_else(|| {
        TrainError::Build(format!("{} has no checkpoint to evaluate", dir.display()))
    })?;
    Ok((cfg, env, learner.policy()))
}

/// Evaluates the run in `dir` with its last checkpoint: `episodes` episodes (seeds
/// 1 000 000 + k, apart from training's) of the deterministic policy a_H = μ_θ(s) through the
/// run's composer (the prior's optimum for `prior` runs).
pub fn evaluate(dir: &Path, episodes: usize) -> Result<rl::EvalMetrics, TrainError> {
    let (cfg, mut env, policy) = eval_policy(dir)?;
    let r = try_roll_out(&mut env, |o| Ok(policy(o)), episodes, EVAL_SEED);
    Ok(r.map_err(in_env(&cfg))?.metrics)
}

/// The file [`record_evaluation`] writes into a run directory.
pub const EVALUATION_JSON: &str = "evaluation.json";

/// [`evaluate`]s the run in `dir` and writes the result into its `evaluation.json` (through a
/// temporary file and a rename): episodes, their first seed, return, untouched return, contacts
/// and final distance of the last checkpoint's deterministic policy. What `train eval` and a
/// sweep's `sweep.eval_episodes` leave for the sweep report's deterministic score.
pub fn record_evaluation(dir: &Path, episodes: usize) -> Result<rl::EvalMetrics, TrainError> {
    let m = evaluate(dir, episodes)?;
    let value = serde_json::json!({
        "episodes": m.episodes,
        "first_seed": EVAL_SEED,
        "policy": "deterministic: a_H = μ_θ(s) of the newest intact checkpoint",
        "episodic_return": m.episodic_return,
        "untouched_return": m.untouched_return,
        "collisions_per_episode": m.collisions_per_episode,
        "final_distance": m.final_distance,
    });
    let text = serde_json::to_string_pretty(&value).expect("json serialises");
    super::write_atomic(&dir.join(EVALUATION_JSON), text.as_bytes())?;
    Ok(m)
}

/// The deterministic return and episode count of the run in `dir`'s `evaluation.json`, where
/// one was written and is readable.
pub fn read_evaluation(dir: &Path) -> Option<(f64, usize)> {
    let text = std::fs::read_to_string(dir.join(EVALUATION_JSON)).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    Some((
        v.get("episodic_return")?.as_f64()?,
        v.get("episodes")?.as_u64()? as usize,
    ))
}

/// Draws the first evaluation episode of the run in `dir` (the one [`evaluate`] starts with)
/// from above into the PNG `out`: table, rims, target, end-effector and puck paths, table
/// contacts. Returns that episode's metrics.
pub fn render_episode(dir: &Path, out: &Path) -> Result<rl::EvalMetrics, TrainError> {
    use env::puck_hit::obs_index::{EE_POS, PUCK_POS, TARGET};
    let (cfg, mut env, policy) = eval_policy(dir)?;
    let puck_hit = cfg.puck_hit_env().ok_or_else(|| {
        TrainError::Build(format!(
            "--render draws PuckHit episodes; this run's env is `{}`",
            cfg.env_name()
        ))
    })?;
    let r = try_roll_out(&mut env, |o| Ok(policy(o)), 1, EVAL_SEED).map_err(in_env(&cfg))?;
    let dim = env.observation_space().dim();
    let mut trace = crate::plot::EpisodeTrace::default();
    // An end-effector centre this close to the table is a contact (the env's own test).
    let contact_height = puck_hit.ee_radius + puck_hit.table_contact_tolerance;
    for obs in r.obs.chunks_exact(dim) {
        let ee = (obs[EE_POS], obs[EE_POS + 1]);
        trace.ee.push(ee);
        trace.puck.push((obs[PUCK_POS], obs[PUCK_POS + 1]));
        trace.target = (obs[TARGET], obs[TARGET + 1]);
        if obs[EE_POS + 2] <= contact_height {
            trace.contacts.push(ee);
        }
    }
    let title = format!(
        "{} seed {}: return {:.1}, final distance {:.3} m, {} table contacts",
        cfg.run.name,
        cfg.run.seed,
        r.metrics.episodic_return,
        r.metrics.final_distance,
        r.metrics.collisions_per_episode
    );
    crate::plot::episode_png(out, &title, &puck_hit, &trace)?;
    Ok(r.metrics)
}
