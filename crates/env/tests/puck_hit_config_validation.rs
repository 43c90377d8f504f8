//! Impossible configs are rejected with an error that names the offending field.

// Tests are exempt from the workspace's 120-line rule (clippy.toml).
#![allow(clippy::too_many_lines)]

use env::puck_hit::{EnvConfig, PuckHit, Region, Volume};

fn rejects(field: &str, cfg: EnvConfig) {
    let err = cfg.validate().expect_err(field);
    assert_eq!(err.key, field, "wrong key named: {err}");
    assert!(err.to_string().contains(field), "{err}");
    assert!(PuckHit::new(cfg, 0).is_err());
}

#[test]
fn invalid_configs_name_their_field() {
    let d = EnvConfig::default;
    rejects(
        "table_length",
        EnvConfig {
            table_length: -1.0,
            ..d()
        },
    );
    rejects(
        "puck_mass",
        EnvConfig {
            puck_mass: 0.0,
            ..d()
        },
    );
    rejects(
        "puck_radius",
        EnvConfig {
            puck_radius: f64::NAN,
            ..d()
        },
    );
    rejects(
        "ee_radius",
        EnvConfig {
            ee_radius: -0.03,
            ..d()
        },
    );
    rejects(
        "rim_restitution",
        EnvConfig {
            rim_restitution: 1.5,
            ..d()
        },
    );
    rejects(
        "puck_table_friction",
        EnvConfig {
            puck_table_friction: -0.1,
            ..d()
        },
    );
    rejects(
        "ctrl_dt",
        EnvConfig {
            ctrl_dt: 1.5 / 240.0,
            ..d()
        },
    );
    rejects(
        "ctrl_dt",
        EnvConfig {
            ctrl_dt: 0.5 / 240.0,
            ..d()
        },
    );
    rejects("sim_dt", EnvConfig { sim_dt: 0.0, ..d() });
    rejects(
        "episode_steps",
        EnvConfig {
            episode_steps: 0,
            ..d()
        },
    );
    rejects(
        "rim_height",
        EnvConfig {
            rim_height: 0.003,
            ..d()
        },
    );
    rejects(
        "target.x",
        EnvConfig {
            target: Region {
                x: [0.4, 1.2],
                y: [-0.3, 0.3],
            },
            ..d()
        },
    );
    rejects(
        "target.y",
        EnvConfig {
            target: Region {
                x: [0.4, 0.8],
                y: [0.3, -0.3],
            },
            ..d()
        },
    );
    rejects(
        "puck_start.y",
        EnvConfig {
            puck_start: Region {
                x: [-0.5, -0.2],
                y: [-0.6, 0.0],
            },
            ..d()
        },
    );
    rejects(
        "ee_start.z",
        EnvConfig {
            ee_start: Volume {
                x: [-0.85, -0.7],
                y: [-0.3, 0.3],
                z: [0.01, 0.1],
            },
            ..d()
        },
    );
    rejects(
        "ee_start.x",
        EnvConfig {
            ee_start: Volume {
                x: [-1.2, -0.7],
                y: [-0.3, 0.3],
                z: [0.05, 0.1],
            },
            ..d()
        },
    );
    rejects(
        "ee_max_height",
        EnvConfig {
            ee_max_height: 0.02,
            ..d()
        },
    );
    rejects(
        "solver_iterations",
        EnvConfig {
            solver_iterations: 0,
            ..d()
        },
    );
    rejects(
        "solver_pgs_iterations",
        EnvConfig {
            solver_pgs_iterations: 0,
            ..d()
        },
    );
    let mut no_passes = d();
    no_passes.iiwa.solver_pgs_iterations = 0;
    rejects("iiwa.solver_pgs_iterations", no_passes);
}

#[test]
fn toml_rejects_unknown_keys_and_fills_defaults() {
    let cfg: EnvConfig =
        toml::from_str("puck_mass = 0.02\n[target]\nx = [0.5, 0.6]\ny = [0.0, 0.1]").unwrap();
    assert_eq!(cfg.puck_mass, 0.02);
    assert_eq!(cfg.target.x, [0.5, 0.6]);
    assert_eq!(cfg.table_length, EnvConfig::default().table_length);
    let err = toml::from_str::<EnvConfig>("puck_mas = 0.02").unwrap_err();
    assert!(err.to_string().contains("puck_mas"), "{err}");
}
