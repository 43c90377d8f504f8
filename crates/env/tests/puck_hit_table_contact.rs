//! The point robot commanded into the table: it stops on the surface, and each contact step is
//! flagged and penalised exactly once. (The iiwa's contacts: tests/iiwa.rs.)

use env::Env;
use env::puck_hit::{EnvConfig, PuckHit, Robot};

fn point() -> EnvConfig {
    EnvConfig {
        robot: Robot::Point,
        ..EnvConfig::default()
    }
}

#[test]
fn pressing_down_stays_on_the_surface_and_is_penalised_per_step() {
    let cfg = point();
    let (radius, penalty, dt) = (cfg.ee_radius, cfg.table_penalty, cfg.ctrl_dt);
    let mut env = PuckHit::new(cfg.clone(), 5).unwrap();
    env.set_puck([0.5, 0.3], [0.0, 0.0]);
    let start_height = 0.1;
    env.set_ee([-0.5, 0.0, start_height]);
    let speed = 1.0;
    let mut contacts = 0;
    for k in 1..=100 {
        let step = env.step(&[0.0, 0.0, -speed]).unwrap();
        let z = env.ee_position()[2];
        assert!(
            z >= radius - 1e-6,
            "step {k}: the sphere entered the table (z = {z})"
        );
        // Free fall at the commanded speed until the sphere reaches the surface.
        let free = start_height - speed * dt * k as f64;
        let touching = free <= radius + cfg.table_contact_tolerance;
        assert_eq!(step.info.table_collision, touching, "step {k}, z = {z}");
        let expected_table_term = if touching { -penalty } else { 0.0 };
        assert_eq!(step.info.reward_table, expected_table_term, "step {k}");
        assert_eq!(step.reward, step.info.reward_distance + expected_table_term);
        contacts += usize::from(step.info.table_collision);
        if touching {
            assert!(
                (z - radius).abs() < 1e-6,
                "step {k}: not resting on the surface, z = {z}"
            );
        }
    }
    // 0.1 m down to the 0.03 m radius at 1 m/s and 240 Hz takes 16.8 steps: 84 contact steps.
    assert_eq!(contacts, 84);
}

#[test]
fn hovering_just_above_the_surface_is_not_a_collision() {
    let cfg = point();
    let mut env = PuckHit::new(cfg.clone(), 5).unwrap();
    env.set_ee([-0.5, 0.0, cfg.ee_radius + 5.0 * cfg.table_contact_tolerance]);
    for _ in 0..50 {
        let step = env.step(&[0.3, 0.0, 0.0]).unwrap();
        assert!(!step.info.table_collision);
        assert_eq!(step.info.reward_table, 0.0);
    }
}

/// `env.table_rule = "position"` (the paper's r_T) on the iiwa: the striker pressed onto the
/// table is a collision by its height as by rapier's contacts, and a striker held 2 mm above the
/// surface is neither; the striker_contact bit stays rapier's under either rule.
#[test]
fn the_paper_position_rule_counts_the_striker_on_the_table() {
    for rule in [
        env::puck_hit::TableRule::Contacts,
        env::puck_hit::TableRule::Position,
    ] {
        let cfg = EnvConfig {
            table_rule: rule,
            ..EnvConfig::default()
        };
        let mut env = PuckHit::new(cfg.clone(), 5).unwrap();
        env.set_puck([0.5, 0.3], [0.0, 0.0]);
        env.set_ee([-0.6, 0.0, 0.08]);
        let (mut collisions, mut contacts, mut agree) = (0, 0, 0);
        for _ in 0..240 {
            let step = env.step(&[0.0, 0.0, -1.0]).unwrap();
            collisions += usize::from(step.info.table_collision);
            contacts += usize::from(step.info.striker_contact);
            let low = env.ee_position()[2] - cfg.ee_radius <= cfg.table_contact_tolerance;
            let by_rule = match rule {
                env::puck_hit::TableRule::Contacts => step.info.striker_contact,
                env::puck_hit::TableRule::Position => low,
            };
            agree += usize::from(step.info.table_collision == by_rule);
            assert_eq!(
                step.info.reward_table == -cfg.table_penalty,
                step.info.table_collision,
                "{rule:?}: r_T and the collision bit disagree"
            );
        }
        assert_eq!(agree, 240, "{rule:?}");
        assert!(
            collisions > 100 && contacts > 100,
            "{rule:?}: {collisions}, {contacts}"
        );
        // Held just above the table: no collision under either rule.
        let mut env = PuckHit::new(cfg.clone(), 5).unwrap();
        env.set_puck([0.5, 0.3], [0.0, 0.0]);
        env.set_ee([-0.6, 0.0, cfg.ee_radius + 0.002]);
        for _ in 0..120 {
            let step = env.step(&[0.0, 0.0, 0.0]).unwrap();
            assert!(
                !step.info.table_collision,
                "{rule:?}: hovering is a collision"
            );
        }
    }
}
