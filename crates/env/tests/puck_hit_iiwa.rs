//! The simulated KUKA LBR iiwa 14 of PuckHit: its URDF matches the kinematic model the tracking
//! law uses, the start region is reachable from the home posture, the striker tracks the
//! Cartesian velocity command, the table stops it with contacts, and the joints stay inside
//! their limits.

use arm::kinematics::Arm;
use env::Env;
use env::puck_hit::{EnvConfig, PuckHit, iiwa};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

fn corners(cfg: &EnvConfig) -> Vec<[f64; 3]> {
    let v = cfg.ee_start;
    (0..8)
        .map(|c| [v.x[c & 1], v.y[(c >> 1) & 1], v.z[(c >> 2) & 1]])
        .collect()
}

#[test]
fn urdf_links_sit_where_the_dh_model_puts_them() {
    let cfg = EnvConfig::default();
    let mut env = PuckHit::new(cfg.clone(), 0).unwrap();
    let arm = Arm::kuka_iiwa14();
    let base = Vector3::from(cfg.iiwa.base);
    // The URDF's limits are the model's (both KUKA's spec sheet).
    for (joint, limit) in arm.joints.iter().zip(iiwa::position_limits()) {
        assert!(
            (joint.limit - limit).abs() < 1e-5,
            "{} vs {limit}",
            joint.limit
        );
    }
    let mut rng = StdRng::seed_from_u64(7);
    for _ in 0..20 {
        let q: [f64; 7] =
            std::array::from_fn(|i| rng.random_range(-0.8..0.8) * arm.joints[i].limit);
        env.set_joint_positions(&q);
        let frames = arm.forward(&q);
        let poses = env.link_poses().unwrap();
        // The origin of URDF link i+1 lies on joint i+1's axis, at the height the URDF gives;
        // the DH frame i sits on the same axis. Compare the wrist (link 6 on axis 6: DH frame 5),
        // the elbow (link 4 on axis 4: DH frame 3) and the flange orientation (link 7 vs frame 7).
        for (link, frame) in [(2usize, 1usize), (4, 3), (6, 5)] {
            let (p, _) = poses[link];
            let got = Vector3::from(p);
            let want = frames[frame].translation.vector + base;
            assert!(
                (got - want).norm() < 1e-4,
                "link {link}: {got} vs DH {want} at {q:?}"
            );
        }
        let (_, r) = poses[7];
        let r = UnitQuaternion::from_quaternion(Quaternion::new(r[3], r[0], r[1], r[2]));
        let tool = r * Vector3::z();
        let want = frames[7].rotation * Vector3::z();
        assert!((tool - want).norm() < 1e-4, "tool axis {tool} vs {want}");
        let striker = Vector3::from(env.ee_position());
        let want = frames[7].translation.vector + want * iiwa::STRIKER_LENGTH + base;
        assert!(
            (striker - want).norm() < 1e-4,
            "striker {striker:?} vs {want:?}"
        );
    }
}

#[test]
fn the_start_region_is_reachable_from_the_home_posture() {
    let cfg = EnvConfig::default();
    let mut env = PuckHit::new(cfg.clone(), 0).unwrap();
    for corner in corners(&cfg) {
        let got = env.set_ee(corner);
        let err = (Vector3::from(got) - Vector3::from(corner)).norm();
        assert!(
            err < 2e-4,
            "corner {corner:?} reached {got:?} ({err} m off)"
        );
        let q = env.joint_positions().unwrap();
        for (i, (&qi, lim)) in q.iter().zip(iiwa::position_limits()).enumerate() {
            assert!(
                qi.abs() < 0.95 * lim,
                "joint {i} at {qi} near its limit {lim}"
            );
        }
    }
    // Out of reach: the config is refused, naming the key.
    let far = EnvConfig {
        iiwa: env::puck_hit::IiwaConfig {
            base: [-1.6, 0.0, -0.1],
            ..env::puck_hit::IiwaConfig::default()
        },
        ..EnvConfig::default()
    };
    let err = PuckHit::new(far, 0).unwrap_err();
    assert_eq!(err.key, "ee_start");
}

#[test]
fn the_striker_tracks_a_constant_command_anywhere_in_the_start_region() {
    let cfg = EnvConfig::default();
    let mut env = PuckHit::new(cfg.clone(), 0).unwrap();
    let directions = [
        [1.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, -1.0],
        [0.6, 0.8, 0.0],
    ];
    let mut centre = corners(&cfg);
    let v = cfg.ee_start;
    centre.push([
        0.5 * (v.x[0] + v.x[1]),
        0.5 * (v.y[0] + v.y[1]),
        0.5 * (v.z[0] + v.z[1]),
    ]);
    let mut worst = 0.0_f64;
    let mut cut = 0;
    for start in &centre {
        for dir in directions {
            // Downwards the tracking law brakes for the table (√(2 a h) at a gap h, 0.49 m/s at
            // the top of the start region): tested below, from higher up.
            if dir[2] < 0.0 {
                continue;
            }
            env.reset(Some(0));
            env.set_puck([0.5, 0.3], [0.0, 0.0]);
            env.set_ee(*start);
            let command = dir.map(|d| 0.5 * d);
            for _ in 0..20 {
                env.step(&command).unwrap();
            }
            let got = Vector3::from(env.ee_velocity());
            let want = Vector3::from(command);
            // Radially (±x, and diagonally at the region's sides) a level striker at 0.5 m/s
            // needs A4 past its speed limit: the arm does what the limits allow, along the
            // command.
            let fraction = got.dot(&want) / want.norm_squared();
            let qd = env.joint_velocities().unwrap();
            let fastest = (0..7)
                .map(|i| qd[i].abs() / iiwa::velocity_limits()[i])
                .fold(0.0, f64::max);
            let err = if fastest > 0.9 {
                assert!(
                    fraction > 0.6,
                    "from {start:?} along {dir:?}: {fraction:.2} of the command with the \
                     fastest joint at {fastest:.2} of its limit"
                );
                cut += 1;
                (got - want * fraction).norm() / want.norm()
            } else {
                (got - want).norm() / want.norm()
            };
            worst = worst.max(err);
            assert!(
                err < 0.05,
                "from {start:?} along {dir:?}: {got:?} (error {err:.3})"
            );
        }
    }
    eprintln!("worst relative tracking error after 20 steps: {worst:.4}, {cut} commands cut");
    // The ±x commands from the 9 starts at least.
    assert!(
        (18..40).contains(&cut),
        "{cut} of the 54 commands cut at a speed limit"
    );
    // Straight down from 0.3 m at 0.3 m/s, still far from the table after 20 steps.
    env.reset(Some(0));
    env.set_ee([-0.6, 0.0, 0.3]);
    for _ in 0..20 {
        env.step(&[0.0, 0.0, -0.3]).unwrap();
    }
    let got = Vector3::from(env.ee_velocity());
    let err = (got - Vector3::new(0.0, 0.0, -0.3)).norm() / 0.3;
    assert!(err < 0.05, "downwards: {got:?} (error {err:.3})");
}

#[test]
fn a_command_into_the_table_makes_contact_without_sinking_in() {
    let cfg = EnvConfig::default();
    let mut env = PuckHit::new(cfg.clone(), 0).unwrap();
    env.set_puck([0.5, 0.3], [0.0, 0.0]);
    env.set_ee([-0.6, 0.0, 0.08]);
    let mut contacts = 0;
    let mut lowest = f64::INFINITY;
    for _ in 0..240 {
        let step = env.step(&[0.0, 0.0, -1.0]).unwrap();
        contacts += usize::from(step.info.striker_contact);
        assert_eq!(step.info.table_collision, step.info.striker_contact);
        lowest = lowest.min(env.ee_position()[2]);
    }
    let penetration = cfg.ee_radius - lowest;
    eprintln!("{contacts} contact steps, deepest penetration {penetration:.5} m");
    assert!(
        contacts > 150,
        "pressed into the table for 1 s: {contacts} contact steps"
    );
    assert!(
        penetration <= 2e-3,
        "the striker sank {penetration} m into the table"
    );
    // Sliding along the table while pressing keeps the contact.
    let step = env.step(&[0.5, 0.0, -0.2]).unwrap();
    assert!(step.info.touching().contains(&"striker"));
}

#[test]
fn joints_stay_inside_their_limits_under_random_commands() {
    let cfg = EnvConfig::default();
    let bound = cfg.ee_max_speed;
    let one_physics_step = cfg.substeps() == 1;
    let mut env = PuckHit::new(cfg, 3).unwrap();
    let pos = iiwa::position_limits();
    let vel = iiwa::velocity_limits();
    let mut rng = StdRng::seed_from_u64(11);
    let mut action = [0.0; 3];
    let mut largest = [0.0_f64; 2];
    for k in 0..10_000 {
        // A new random command every 20 steps (1/12 s), so the arm travels far.
        if k % 20 == 0 {
            action = [0; 3].map(|_| rng.random_range(-bound..bound));
        }
        let step = env.step(&action).unwrap();
        let q = env.joint_positions().unwrap();
        let qd = env.joint_velocities().unwrap();
        // The step's info reports the same ratios the joints show (what training logs as
        // max_joint_speed_ratio and max_joint_angle_ratio).
        let ratios = step
            .info
            .joint_limit_ratios
            .expect("the iiwa's joint ratios");
        let seen = [
            (0..7).map(|i| qd[i].abs() / vel[i]).fold(0.0, f64::max),
            (0..7).map(|i| q[i].abs() / pos[i]).fold(0.0, f64::max),
        ];
        for j in 0..2 {
            assert!(
                ratios[j] >= seen[j] - 1e-12,
                "step {k}: {ratios:?} {seen:?}"
            );
            if one_physics_step {
                assert_eq!(ratios[j], seen[j], "step {k}");
            }
            largest[j] = largest[j].max(ratios[j]);
        }
        if step.done() {
            env.reset(None);
        }
        for i in 0..7 {
            assert!(
                q[i].abs() <= pos[i] + 1e-3,
                "step {k}: joint {i} at {} past ±{}",
                q[i],
                pos[i]
            );
            assert!(
                qd[i].abs() <= vel[i] + 1e-3,
                "step {k}: joint {i} at {} rad/s past ±{}",
                qd[i],
                vel[i]
            );
        }
    }
    // The commands drove some joint near its speed limit, and no reading passed it.
    assert!(largest[0] > 0.5 && largest[0] <= 1.0 + 1e-3, "{largest:?}");
}

/// The fastest joint, as a fraction of its speed limit, and the steps with a striker–table
/// contact, under ±2 m/s random steps held for 1/12 s with every vertical command −2 m/s: the
/// mallet pressed down as it slides along the table (residual PPO's strikes), from `seeds`.
fn fastest_joint_pressed_along_the_table(
    cfg: &EnvConfig,
    seeds: std::ops::Range<u64>,
) -> (f64, usize) {
    let bound = cfg.ee_max_speed;
    let vel = iiwa::velocity_limits();
    let (mut fastest, mut contacts) = (0.0_f64, 0);
    for seed in seeds {
        let mut env = PuckHit::new(cfg.clone(), seed).unwrap();
        let mut rng = StdRng::seed_from_u64(seed + 8);
        let mut action = [0.0; 3];
        for k in 0..10_000 {
            if k % 20 == 0 {
                action = [0; 3].map(|_| rng.random_range(-bound..bound));
                action[2] = -bound;
            }
            let step = env.step(&action).unwrap();
            contacts += usize::from(step.info.striker_contact);
            let qd = env.joint_velocities().unwrap();
            fastest = (0..7).map(|i| qd[i].abs() / vel[i]).fold(fastest, f64::max);
            if step.done() {
                env.reset(None);
            }
        }
    }
    (fastest, contacts)
}

/// The table's contacts keep the joints inside their speed limits too: the mallet's felt pad
/// neither bounces (`ee_table_restitution` 0) nor grips the table (`ee_table_friction` 0.02).
/// With the puck's material on the table (friction 0.1, restitution 0.5, before it had its
/// own), the same commands drag a joint past its limit, so this protocol can tell.
#[test]
fn joints_stay_inside_their_speed_limits_with_the_mallet_pressed_along_the_table() {
    let cfg = EnvConfig::default();
    let (fastest, contacts) = fastest_joint_pressed_along_the_table(&cfg, 3..9);
    assert!(
        contacts > 10_000,
        "the mallet touched the table in {contacts} steps"
    );
    assert!(
        fastest > 0.5 && fastest <= 1.0,
        "fastest joint at {fastest}× its speed limit"
    );
    let gripping = EnvConfig {
        ee_table_friction: 0.1,
        ee_table_restitution: 0.5,
        ..cfg
    };
    let (fastest, _) = fastest_joint_pressed_along_the_table(&gripping, 3..9);
    assert!(
        fastest > 1.0,
        "with the puck's material the fastest joint reached only {fastest}×"
    );
}

/// The mallet stays level under white-noise commands of σ ≤ 0.3 m/s per axis per step (the
/// fidelity bench's measurement, one seed each): the tool axis within 0.05 rad of vertical at
/// every step and within 0.02 rad at the 99th percentile, whatever the speed limits cut.
#[test]
fn the_mallet_stays_level_under_white_noise() {
    use nalgebra::{Quaternion, UnitQuaternion};
    use rand_distr::{Distribution, StandardNormal};
    let mut tilts = Vec::new();
    for (seed, sigma) in [(0u64, 0.1), (1, 0.3)] {
        let mut env = PuckHit::new(EnvConfig::default(), 0).unwrap();
        env.reset(Some(seed));
        env.set_puck([0.6, 0.4], [0.0, 0.0]);
        env.set_ee([-0.6, 0.0, 0.1]);
        let mut rng = StdRng::seed_from_u64(seed);
        for _ in 0..1400 {
            let a: [f64; 3] = [0; 3].map(|_| {
                let e: f64 = StandardNormal.sample(&mut rng);
                sigma * e
            });
            env.step(&a).unwrap();
            let (_, r) = env.link_poses().unwrap()[7];
            let r = UnitQuaternion::from_quaternion(Quaternion::new(r[3], r[0], r[1], r[2]));
            tilts.push((r * Vector3::z()).angle(&-Vector3::z()));
        }
    }
    tilts.sort_by(f64::total_cmp);
    let p99 = tilts[(tilts.len() - 1) * 99 / 100];
    let max = *tilts.last().unwrap();
    eprintln!("tilt p99 {p99:.4} rad, max {max:.4} rad");
    assert!(p99 <= 0.02 && max <= 0.05, "tilt p99 {p99}, max {max}");
}

/// A link on the table: its bit in `link_contacts`, and r_T only with `env.penalise_links`
/// (the striker's own bit stays clear). Postures are drawn until one lays a link, not the
/// striker, on the table top.
#[test]
fn a_link_on_the_table_sets_its_bit_and_counts_only_with_penalise_links() {
    let mut rng = StdRng::seed_from_u64(5);
    let pos = iiwa::position_limits();
    let mut found = 0;
    for _ in 0..4000 {
        let q: [f64; 7] = std::array::from_fn(|i| rng.random_range(-0.9..0.9) * pos[i]);
        let mut seen = Vec::new();
        for penalise in [false, true] {
            let cfg = EnvConfig {
                penalise_links: penalise,
                ..EnvConfig::default()
            };
            let penalty = cfg.table_penalty;
            let mut env = PuckHit::new(cfg, 0).unwrap();
            env.reset(Some(0));
            env.set_puck([0.6, 0.4], [0.0, 0.0]);
            env.set_joint_positions(&q);
            let step = env.step(&[0.0; 3]).unwrap();
            let info = step.info;
            if info.link_contacts == 0 || info.striker_contact {
                break;
            }
            assert!(info.link_collision());
            assert!(info.touching().iter().all(|n| n.starts_with("link_")));
            assert_eq!(info.table_collision, penalise, "{q:?}");
            assert_eq!(info.reward_table, if penalise { -penalty } else { 0.0 });
            seen.push(info.link_contacts);
        }
        if seen.len() == 2 {
            assert_eq!(seen[0], seen[1], "the same links either way");
            found += 1;
            if found == 3 {
                return;
            }
        }
    }
    panic!("only {found} postures laid a link on the table");
}

/// rapier's contact, with the tracking law's floor clamp out of the way: a striker put 3 mm into
/// the table top (a posture set directly, no command) is pushed back out by the contact.
#[test]
fn the_table_pushes_a_sunken_striker_back_out() {
    let cfg = EnvConfig::default();
    let mut env = PuckHit::new(cfg.clone(), 0).unwrap();
    env.reset(Some(0));
    env.set_puck([0.6, 0.4], [0.0, 0.0]);
    let sunk = env.set_ee([-0.6, 0.0, cfg.ee_radius - 0.003]);
    assert!((sunk[2] - (cfg.ee_radius - 0.003)).abs() < 1e-4, "{sunk:?}");
    let mut contacts = 0;
    for _ in 0..120 {
        contacts += usize::from(env.step(&[0.0; 3]).unwrap().info.striker_contact);
    }
    let depth = cfg.ee_radius - env.ee_position()[2];
    eprintln!("{contacts} contact steps, depth after 0.5 s {depth:.5} m");
    assert!(contacts > 0, "the sunken striker never touched the table");
    assert!(depth < 1e-3, "still {depth} m deep after 0.5 s");
}
