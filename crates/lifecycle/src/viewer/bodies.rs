//! Any registered env's episodes in 3-D, from its bodies (`env::Env::bodies`): KukaReach's
//! capsules, obstacles and target, or a user's env, beside the reward and its terms, the
//! command, the agent's a_H, the distance and the collision and fallback flags.

use std::collections::BTreeSet;
use std::path::Path;

use env::{Body, Env, Shape};

use super::{Recorded, Recording, f32x3, layout, rgb};
use crate::error::TrainError;
use crate::resolve::Resolved;

/// The plots beside the 3-D view: (title, entity folder).
const PLOTS: [(&str, &str); 4] = [
    ("reward and its terms", "/signals/reward"),
    ("command a (env action)", "/signals/action"),
    ("agent: a_H", "/signals/agent"),
    (
        "task distance, collision, prior fallback",
        "/signals/safety",
    ),
];

/// [`record_policy`](super::record_policy) for an env other than PuckHit: its composed env
/// from the run's registry, drawn from its bodies.
pub(super) fn record_bodies(
    run: &Resolved,
    policy: &dyn Fn(&[f64]) -> Vec<f64>,
    episodes: usize,
    seed: u64,
    out: &Path,
    name: &str,
) -> Result<Recorded, TrainError> {
    let mut env = run.composed_env(0).map_err(TrainError::Build)?;
    // The env's own control period; one second a step for an env whose steps are not timed.
    let dt = env.spec().control_period.unwrap_or(1.0);
    let rec = Recording::create(out, name)?;
    rec.log_static("world", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())?;
    rec.blueprint(layout(&PLOTS))?;
    let mut shapes = BTreeSet::new();
    let (mut at, mut done) = (0, Vec::with_capacity(episodes));
    for k in 0..episodes {
        let s = seed.wrapping_add(k as u64);
        let mut obs = env.reset(Some(s));
        rec.at(at, dt);
        rec.log(
            "log",
            &rerun::TextLog::new(format!("episode {k}: seed {s}")),
        )?;
        log_bodies(&rec, &env.bodies(), &mut shapes, true)?;
        let mut ret = 0.0;
        loop {
            let a_h = policy(&obs);
            let step = env
                .step(&a_h)
                .map_err(|e| TrainError::Build(format!("episode {k}, seed {s}: {e}")))?;
            at += 1;
            rec.at(at, dt);
            ret += step.reward;
            log_bodies(&rec, &env.bodies(), &mut shapes, false)?;
            let info = &step.info;
            rec.scalar("signals/reward/total", step.reward)?;
            for (term, v) in &info.inner.reward_terms {
                rec.scalar(&format!("signals/reward/{term}"), *v)?;
            }
            for (i, v) in info.env_action.iter().enumerate() {
                rec.scalar(&format!("signals/action/a/{i}"), *v)?;
            }
            for (i, v) in a_h.iter().enumerate() {
                rec.scalar(&format!("signals/agent/a_h/{i}"), *v)?;
            }
            if let Some(d) = info.inner.distance {
                rec.scalar("signals/safety/distance", d)?;
            }
            rec.scalar(
                "signals/safety/collision",
                f64::from(u8::from(info.inner.collision)),
            )?;
            rec.scalar(
                "signals/safety/fallback",
                f64::from(u8::from(info.fallback)),
            )?;
            obs = step.obs;
            if step.terminated || step.truncated {
                break;
            }
        }
        done.push((s, ret));
        at += 1;
    }
    Ok(Recorded {
        path: rec.finish()?,
        episodes: done,
        steps: at - episodes,
    })
}

/// Logs `bodies`: each one's shape once (in its frame, at `world/<name>/shape`), and its pose at
/// `world/<name>` now if it moves, or if `all` (an episode's start: a target moves between
/// episodes).
pub(super) fn log_bodies(
    rec: &Recording,
    bodies: &[Body],
    shapes: &mut BTreeSet<String>,
    all: bool,
) -> Result<(), TrainError> {
    for b in bodies {
        let entity = format!("world/{}", b.name);
        if shapes.insert(entity.clone()) {
            log_shape(rec, &format!("{entity}/shape"), b)?;
        }
        if b.moves || all {
            rec.log(
                &entity,
                &rerun::Transform3D::from_translation_rotation(
                    f32x3(b.position),
                    rerun::Quaternion::from_xyzw(b.rotation.map(|v| v as f32)),
                ),
            )?;
        }
    }
    Ok(())
}

/// A body's colour by its role, read from its name: the target green, the puck red, the mallet
/// blue, an obstacle a darker grey, anything else that moves (the arm's links) orange and the
/// rest (the table) grey.
fn colour(b: &Body) -> rerun::Color {
    let name = b.name.rsplit('/').next().unwrap_or_default();
    match name {
        "target" | "goal" => rgb(40, 200, 80),
        "puck" => rgb(210, 40, 40),
        "mallet" => rgb(40, 100, 220),
        _ if name.starts_with("obstacle") => rgb(90, 95, 110),
        _ if b.moves => rgb(235, 110, 20),
        _ => rgb(120, 130, 150),
    }
}

/// The shape of `b`, centred on its frame's origin along z, at `entity` for all times.
fn log_shape(rec: &Recording, entity: &str, b: &Body) -> Result<(), TrainError> {
    let colour = colour(b);
    match b.shape {
        Shape::Capsule { radius, length } => rec.log_static(
            entity,
            &rerun::Capsules3D::from_lengths_and_radii([length as f32], [radius as f32])
                .with_translations([[0.0, 0.0, -0.5 * length as f32]])
                .with_colors([colour])
                .with_fill_mode(rerun::FillMode::Solid),
        ),
        Shape::Cylinder { radius, length } => rec.log_static(
            entity,
            &rerun::Cylinders3D::from_lengths_and_radii([length as f32], [radius as f32])
                .with_colors([colour])
                .with_fill_mode(rerun::FillMode::Solid),
        ),
        Shape::Cuboid { half_extents } => rec.log_static(
            entity,
            &rerun::Boxes3D::from_half_sizes([f32x3(half_extents)])
                .with_colors([colour])
                .with_fill_mode(rerun::FillMode::Solid),
        ),
        Shape::Sphere { radius } => rec.log_static(
            entity,
            &rerun::Ellipsoids3D::from_centers_and_radii([[0.0f32; 3]], [radius as f32])
                .with_colors([colour])
                .with_fill_mode(rerun::FillMode::Solid),
        ),
    }
}
