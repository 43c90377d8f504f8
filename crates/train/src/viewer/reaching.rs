//! The reactive benchmark's episodes in 3-D: the KUKA LWR's link capsules (its collision model)
//! posed by the forward kinematics at every control step, the scene's spheres, the goal and the
//! flange's path, beside the clearance, the goal errors and the joint speeds.

use std::path::{Path, PathBuf};

use reactive::benchmark::bench::{Bench, slug};
use reactive::benchmark::episode::{run_episode, start_configuration};
use reactive::benchmark::scene::{EpisodeOutcome, Scene};
use reactive::kinematics::Arm;
use reactive::{Kinematics, LINKS, clearance_of, goal_errors};

use lifecycle::TrainError;
use lifecycle::viewer::rerun;
use lifecycle::viewer::{Recording, f32x3, layout, rgb};

/// The plots beside the 3-D view: (title, entity folder).
const PLOTS: [(&str, &str); 3] = [
    (
        "clearance to the nearest obstacle (m)",
        "/signals/clearance",
    ),
    ("goal errors (m, rad)", "/signals/goal"),
    ("joint speeds (rad/s)", "/signals/joint_speed"),
];

/// One recorded benchmark episode: its file and outcome (the row of episodes.csv it replays).
#[derive(Debug, Clone)]
pub struct RecordedEpisode {
    /// The file written.
    pub path: PathBuf,
    /// The episode, as the benchmark scored it.
    pub outcome: EpisodeOutcome,
}

/// Records start 0 of every method × environment of `bench` into `dir`, one file each,
/// `<method>__<environment>.rrd`: the episodes `train reactive` ran first for each, replayed
/// (the benchmark is deterministic) with every control step traced.
pub fn record_bench(bench: &Bench, dir: &Path) -> Result<Vec<RecordedEpisode>, TrainError> {
    let cfg = &bench.cfg;
    let r = &cfg.reactive;
    let arm = Arm::kuka_lwr();
    std::fs::create_dir_all(dir).map_err(|source| TrainError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let mut out = Vec::new();
    for &method in &r.methods {
        for (e, scene) in bench.environments.iter().enumerate() {
            let q0 = start_configuration(&arm, &cfg.start, scene, r.link_radius, r.seed, 0)?;
            let mut trace = Vec::new();
            let outcome = run_episode(cfg, method, scene, e, 0, &q0, Some((&mut trace, 1)))?;
            let path = dir.join(format!("{}__{}.rrd", method.key(), slug(&scene.name)));
            let name = format!("{} in {}, start 0", method.title(), scene.name);
            let rec = Recording::create(&path, &name)?;
            record_trace(&rec, &arm, scene, bench, &trace)?;
            out.push(RecordedEpisode {
                path: rec.finish()?,
                outcome,
            });
        }
    }
    Ok(out)
}

/// The scene once, then every traced configuration `q` (one per control step, and the last).
fn record_trace(
    rec: &Recording,
    arm: &Arm,
    scene: &Scene,
    bench: &Bench,
    trace: &[Vec<f64>],
) -> Result<(), TrainError> {
    let r = &bench.cfg.reactive;
    let dt = 1.0 / r.rate_hz;
    rec.blueprint(layout(&PLOTS))?;
    rec.log_static("world", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())?;
    if !scene.obstacles.is_empty() {
        rec.log_static(
            "world/obstacles",
            &rerun::Ellipsoids3D::from_centers_and_radii(
                scene.obstacles.iter().map(|o| f32x3(o.center)),
                scene.obstacles.iter().map(|o| o.radius as f32),
            )
            .with_colors([rgb(120, 130, 150)])
            .with_fill_mode(rerun::FillMode::Solid),
        )?;
    }
    let goal = scene.goal(r.task);
    rec.log_static(
        "world/goal",
        &rerun::Points3D::new([f32x3(goal.position)])
            .with_radii([0.02])
            .with_colors([rgb(30, 160, 60)])
            .with_labels(["goal"]),
    )?;
    let path_every = (r.rate_hz / 10.0).round().max(1.0) as usize;
    let mut path: Vec<[f32; 3]> = Vec::new();
    let mut contacts: Vec<[f32; 3]> = Vec::new();
    for (k, q) in trace.iter().enumerate() {
        rec.at(k, dt);
        let frames = arm.forward(q);
        let ends = |i: usize| f32x3(frames[i].translation.vector.into());
        rec.log(
            "world/arm/links",
            &rerun::Capsules3D::from_endpoints_and_radii(
                LINKS.map(|(a, _)| ends(a)),
                LINKS.map(|(_, b)| ends(b)),
                [r.link_radius as f32; LINKS.len()],
            )
            .with_colors([rgb(235, 110, 20)]),
        )?;
        // The flange's path so far, a point every tenth of a second (and the last), as the
        // benchmark's picture draws it: logged whole, it grows with each point.
        if k % path_every == 0 || k + 1 == trace.len() {
            path.push(ends(arm.dof()));
            rec.log(
                "world/flange_path",
                &rerun::LineStrips3D::new([path.clone()]).with_colors([rgb(40, 90, 200)]),
            )?;
        }
        let clearance = clearance_of(&frames, &scene.obstacles, r.link_radius);
        rec.scalar("signals/clearance/nearest", clearance)?;
        if clearance < 0.0 {
            contacts.extend(touches(&frames, scene, r.link_radius));
            rec.log(
                "world/contacts",
                &rerun::Points3D::new(contacts.iter().copied())
                    .with_radii([0.01])
                    .with_colors([rgb(220, 30, 30)]),
            )?;
        }
        let (position, orientation) = goal_errors(&Kinematics::new(arm, q), &goal);
        rec.scalar("signals/goal/position_error", position)?;
        rec.scalar("signals/goal/orientation_error", orientation)?;
        if let Some(next) = trace.get(k + 1) {
            for (i, (a, b)) in q.iter().zip(next).enumerate() {
                rec.scalar(
                    &format!("signals/joint_speed/a{}", i + 1),
                    (b - a).abs() / dt,
                )?;
            }
        }
    }
    Ok(())
}

/// Where the arm touches the obstacles at `frames`: for each capsule that intersects a sphere,
/// the point of the sphere's surface nearest the capsule's axis.
fn touches(frames: &[nalgebra::Isometry3<f64>], scene: &Scene, link_radius: f64) -> Vec<[f32; 3]> {
    let mut out = Vec::new();
    for &(a, b) in &LINKS {
        let (pa, pb) = (frames[a].translation.vector, frames[b].translation.vector);
        for o in &scene.obstacles {
            let c = nalgebra::Vector3::from(o.center);
            let ab = pb - pa;
            let t = if ab.norm_squared() > 0.0 {
                ((c - pa).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let p = pa + ab * t;
            let d = (p - c).norm();
            if d - o.radius - link_radius < 0.0 && d > 0.0 {
                out.push(f32x3((c + (p - c) * (o.radius / d)).into()));
            }
        }
    }
    out
}
