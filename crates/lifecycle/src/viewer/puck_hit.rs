//! PuckHit episodes in 3-D: the iiwa's links as their URDF capsules posed by the simulation,
//! the mallet, the table with its rims and target, the puck with its velocity arrow and the
//! table contacts, beside the policy's signals.

use std::cell::RefCell;
use std::collections::BTreeSet;
use std::path::Path;
use std::sync::Arc;

use env::Env as _;
use env::puck_hit::{EnvConfig, PuckHit, PuckHitInfo, iiwa};
use rl::{Composed, ComposedInfo, Method};

use super::bodies::log_bodies;
use super::{Recorded, Recording, f32x3, layout, rgb};
use crate::error::TrainError;
use crate::resolve::Resolved;
use crate::run::{EVAL_SEED, eval_policy, load_resolved};

/// The puck's velocity arrow points where the puck will be this many seconds on (m/s → m).
pub const ARROW_SECONDS: f64 = 0.2;

/// The plots beside the 3-D view: (title, entity folder).
const PLOTS: [(&str, &str); 5] = [
    ("reward and its terms", "/signals/reward"),
    ("command a and the prior's optimum a*", "/signals/action"),
    ("agent: μ_H, σ_H (or a_H)", "/signals/agent"),
    ("joint speed / KUKA's limit", "/signals/joint_speed"),
    (
        "mallet above the table (m), prior fallback",
        "/signals/safety",
    ),
];

/// Records the first `episodes` evaluation episodes of the run in `dir` into `out`: the
/// episodes [`evaluate`](crate::evaluate) runs (seeds 1 000 000 + k), with the deterministic
/// policy of its newest checkpoint through the run's composer.
pub fn record_eval(dir: &Path, episodes: usize, out: &Path) -> Result<Recorded, TrainError> {
    let run = load_resolved(dir)?;
    let (cfg, _, policy) = eval_policy(dir)?;
    let name = format!(
        "{} seed {} ({})",
        cfg.run.name,
        cfg.run.seed,
        cfg.method.kind()
    );
    record_policy(&run, &*policy, episodes, EVAL_SEED, out, &name)
}

/// Records `episodes` episodes of `policy` (observation → a_H) on the run `run`, seeds `seed` +
/// k, through the run's composer, into `out` under the recording name `name`: PuckHit with its
/// arm, table and puck and the prior's signals, any other env from its bodies
/// (`env::Env::bodies`).
pub fn record_policy(
    run: &Resolved,
    policy: &dyn Fn(&[f64]) -> Vec<f64>,
    episodes: usize,
    seed: u64,
    out: &Path,
    name: &str,
) -> Result<Recorded, TrainError> {
    let cfg = run.config();
    let Some(env_cfg) = cfg.puck_hit_env() else {
        return super::bodies::record_bodies(run, policy, episodes, seed, out, name);
    };
    let prior = if cfg.method.uses_prior() {
        Some(run.prior()?)
    } else {
        None
    };
    let inner = PuckHit::new(env_cfg.clone(), cfg.run.seed)?;
    let mut env = Composed::new(inner, cfg.method, prior.clone(), cfg.run.seed);
    let rec = Recording::create(out, name)?;
    scene(&rec, &env_cfg)?;
    rec.blueprint(layout(&PLOTS))?;
    let episode = Episode {
        rec: &rec,
        cfg: &env_cfg,
        method: cfg.method,
        prior: prior.as_ref(),
        seed: cfg.run.seed,
        shapes: RefCell::default(),
    };
    // The timeline: each episode's start at its own step, then one step per control step.
    let mut at = 0;
    let mut done = Vec::with_capacity(episodes);
    for k in 0..episodes {
        let s = seed.wrapping_add(k as u64);
        let ret = episode.run(&mut env, policy, s, &mut at, k)?;
        done.push((s, ret));
        at += 1;
    }
    Ok(Recorded {
        path: rec.finish()?,
        episodes: done,
        steps: at - episodes,
    })
}

/// One episode's recording context.
struct Episode<'a> {
    rec: &'a Recording,
    cfg: &'a EnvConfig,
    method: Method,
    prior: Option<&'a Arc<dyn cep::Prior>>,
    /// The composer's seed (the run's), for the prior's optimum a*.
    seed: u64,
    /// The bodies whose shapes are logged.
    shapes: RefCell<BTreeSet<String>>,
}

impl Episode<'_> {
    /// Runs episode `k` (seed `seed`), its start at timeline step `*step` and its control
    /// steps after; returns its return, `*step` at its last step.
    fn run(
        &self,
        env: &mut Composed<PuckHit>,
        policy: &dyn Fn(&[f64]) -> Vec<f64>,
        seed: u64,
        step: &mut usize,
        k: usize,
    ) -> Result<f64, TrainError> {
        let rec = self.rec;
        let dt = self.cfg.ctrl_dt;
        let mut obs = env.reset(Some(seed));
        rec.at(*step, dt);
        rec.log(
            "log",
            &rerun::TextLog::new(format!("episode {k}: seed {seed}")),
        )?;
        // The last episode's contact marks go.
        rec.log("world/contacts", &rerun::Clear::flat())?;
        self.state(env.inner(), &[], true)?;
        let mut contacts: Vec<[f32; 3]> = Vec::new();
        let mut ret = 0.0;
        loop {
            let a_h = policy(&obs);
            let optimum = match self.prior {
                Some(p) => Some(p.optimum(&obs, self.seed)?.action.to_vec()),
                None => None,
            };
            let s = env
                .step(&a_h)
                .map_err(|e| TrainError::Build(format!("episode {k}, seed {seed}: {e}")))?;
            *step += 1;
            rec.at(*step, dt);
            ret += s.reward;
            let world = env.inner();
            // Where on the table: under the mallet, and under each link that touched it.
            let on_table = |p: [f64; 3]| [p[0] as f32, p[1] as f32, 0.0];
            if s.info.inner.striker_contact || s.info.inner.table_collision {
                contacts.push(on_table(world.ee_position()));
            }
            let links = world.link_poses().unwrap_or_default();
            for (i, (p, _)) in links.iter().enumerate().skip(1) {
                if s.info.inner.link_contacts & (1 << (i - 1)) != 0 {
                    contacts.push(on_table(*p));
                }
            }
            self.state(world, &contacts, false)?;
            self.signals(world, &s.info, s.reward, &a_h, optimum.as_deref())?;
            obs = s.obs;
            if s.terminated || s.truncated {
                return Ok(ret);
            }
        }
    }

    /// The bodies after a step (the env's own, `Env::bodies`: links, mallet, puck, table and
    /// target, the ones that stay only at an episode's start, `start`), the puck's velocity
    /// arrow and the contacts so far.
    fn state(&self, world: &PuckHit, contacts: &[[f32; 3]], start: bool) -> Result<(), TrainError> {
        let rec = self.rec;
        log_bodies(rec, &world.bodies(), &mut self.shapes.borrow_mut(), start)?;
        let (p, v) = (world.puck_position(), world.puck_velocity());
        rec.log(
            "world/puck_velocity",
            &rerun::Arrows3D::from_vectors([f32x3(v.map(|c| c * ARROW_SECONDS))])
                .with_origins([f32x3(p)])
                .with_colors([rgb(230, 120, 20)]),
        )?;
        if !contacts.is_empty() {
            rec.log(
                "world/contacts",
                &rerun::Points3D::new(contacts.iter().copied())
                    .with_radii([0.012])
                    .with_colors([rgb(220, 30, 30)]),
            )?;
        }
        Ok(())
    }

    /// The step's signals: reward and terms, a and a*, the agent's a_H (μ_H and σ_H for
    /// learned Σ_H), the fallback flag, joint speeds against KUKA's limits, the mallet's height.
    fn signals(
        &self,
        world: &PuckHit,
        info: &ComposedInfo<PuckHitInfo>,
        reward: f64,
        a_h: &[f64],
        optimum: Option<&[f64]>,
    ) -> Result<(), TrainError> {
        let rec = self.rec;
        rec.scalar("signals/reward/total", reward)?;
        for (name, v) in info.inner.reward_terms() {
            rec.scalar(&format!("signals/reward/{name}"), v)?;
        }
        for (i, v) in info.env_action.iter().enumerate() {
            rec.scalar(&format!("signals/action/a/{}", axis_name(i)), *v)?;
        }
        for (i, v) in optimum.unwrap_or_default().iter().enumerate() {
            rec.scalar(&format!("signals/action/a_star/{}", axis_name(i)), *v)?;
        }
        if let Some(sigma_h) = self.method.sigma_h(a_h) {
            for (i, sigma) in sigma_h.into_iter().enumerate() {
                rec.scalar(&format!("signals/agent/mu_h/{}", axis_name(i)), a_h[i])?;
                rec.scalar(&format!("signals/agent/sigma_h/{}", axis_name(i)), sigma)?;
            }
        } else {
            let what = match self.method {
                Method::CepPpoFixed { .. } => "mu_h",
                _ => "a_h",
            };
            for (i, v) in a_h.iter().enumerate() {
                rec.scalar(&format!("signals/agent/{what}/{}", axis_name(i)), *v)?;
            }
        }
        if let Some(qd) = world.joint_velocities() {
            for (i, (v, limit)) in qd.iter().zip(iiwa::velocity_limits()).enumerate() {
                rec.scalar(&format!("signals/joint_speed/a{}", i + 1), v.abs() / limit)?;
            }
        }
        let ee = world.ee_position();
        rec.scalar("signals/safety/mallet_height", ee[2] - self.cfg.ee_radius)?;
        rec.scalar(
            "signals/safety/fallback",
            f64::from(u8::from(info.fallback)),
        )?;
        rec.scalar(
            "signals/puck_target_distance",
            info.inner.puck_target_distance,
        )?;
        Ok(())
    }
}

/// `x`, `y`, `z` for the first three entries of an action, their index after.
fn axis_name(i: usize) -> String {
    ["x", "y", "z"]
        .get(i)
        .map_or_else(|| i.to_string(), |s| (*s).to_owned())
}

/// What is not one of the env's bodies: the axes and the target region.
fn scene(rec: &Recording, cfg: &EnvConfig) -> Result<(), TrainError> {
    rec.log_static("world", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())?;
    let t = &cfg.target;
    rec.log_static(
        "world/table/target_region",
        &rerun::Boxes3D::from_centers_and_half_sizes(
            [f32x3([
                0.5 * (t.x[0] + t.x[1]),
                0.5 * (t.y[0] + t.y[1]),
                0.001,
            ])],
            [f32x3([
                0.5 * (t.x[1] - t.x[0]),
                0.5 * (t.y[1] - t.y[0]),
                0.001,
            ])],
        )
        .with_colors([rgb(30, 160, 60)]),
    )?;
    Ok(())
}
