//! The reactive benchmark's published episodes, held: a few starts of every scene, both tasks,
//! re-run from the committed configs and compared with docs/reactive/{3d,6d}/episodes.csv,
//! every column but the timing, to the last bit (the CSV prints each f64 in full, so it reads
//! back exactly). A change to the controllers, the kinematics or the episode loop that moves any
//! published number fails here.

use std::path::Path;

use reactive::benchmark::bench::Bench;
use reactive::benchmark::episode::{run_episode, start_configuration};
use reactive::benchmark::scene::ControllerKind;
use reactive::kinematics::Arm;

fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

/// The published rows of `dir`, as (method, environment, start) → the other columns but the
/// last (decision time).
fn published(dir: &str) -> Vec<(String, String, usize, Vec<String>)> {
    let text = std::fs::read_to_string(root().join("docs/reactive").join(dir).join("episodes.csv"))
        .expect("the published episodes");
    text.lines()
        .skip(1)
        .map(|line| {
            let cells: Vec<&str> = line.split(',').collect();
            (
                cells[0].to_string(),
                cells[1].to_string(),
                cells[2].parse().expect("a start index"),
                cells[3..cells.len() - 1]
                    .iter()
                    .map(|c| c.to_string())
                    .collect(),
            )
        })
        .collect()
}

fn check(config: &str, dir: &str, methods: &[(ControllerKind, usize)]) {
    let bench = Bench::load(&root().join("configs").join(config), &[], None).expect("the config");
    let cfg = &bench.cfg;
    let r = &cfg.reactive;
    let rows = published(dir);
    let arm = Arm::kuka_lwr();
    let mut checked = 0;
    for (e, scene) in bench.environments.iter().enumerate() {
        for &(method, starts) in methods {
            for k in 0..starts {
                let q0 = start_configuration(&arm, &cfg.start, scene, r.link_radius, r.seed, k)
                    .expect("a start");
                let ep = run_episode(cfg, method, scene, e, k, &q0, None).expect("an episode");
                let m = &ep.motion;
                let ours = [
                    u8::from(ep.success).to_string(),
                    u8::from(ep.collided).to_string(),
                    ep.position_error.to_string(),
                    ep.orientation_error.to_string(),
                    ep.min_clearance.to_string(),
                    m.clearance.to_string(),
                    m.speed.to_string(),
                    m.closed.to_string(),
                    m.turned.to_string(),
                    m.path.to_string(),
                    ep.cause.map_or(String::new(), |c| c.key().to_string()),
                ];
                let (.., theirs) = rows
                    .iter()
                    .find(|(mm, env, s, _)| mm == method.key() && *env == scene.name && *s == k)
                    .unwrap_or_else(|| panic!("{dir}: no row {} {} {k}", method.key(), scene.name));
                assert_eq!(
                    &ours[..],
                    &theirs[..],
                    "{dir}: {} in {} from start {k}",
                    method.key(),
                    scene.name
                );
                checked += 1;
            }
        }
    }
    assert!(checked >= 6 * methods.len(), "{checked}");
}

#[test]
fn position_task_episodes_are_the_published_ones() {
    check(
        "reactive_3d.toml",
        "3d",
        &[
            (ControllerKind::Rmp, 3),
            (ControllerKind::Apf, 3),
            (ControllerKind::Cep, 1),
        ],
    );
}

#[test]
fn pose_task_episodes_are_the_published_ones() {
    check(
        "reactive_6d.toml",
        "6d",
        &[
            (ControllerKind::Rmp, 3),
            (ControllerKind::Apf, 3),
            (ControllerKind::Cep, 1),
        ],
    );
}
