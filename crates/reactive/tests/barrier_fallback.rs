//! The discrete barrier's fallback is exact: where the sampler finds nothing (here, a sampler
//! too small to), the decision still meets every barrier row whenever some q̈ in the box does,
//! and where none does, no q̈ in the box keeps more room on its tightest row.

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use reactive::kinematics::Arm;
use reactive::{DiscreteBarrier, GoalPose, Kinematics, ReachState, ReactiveCep, Sphere, clearance};

/// The least room over the rows n · q̈ <= c, as predicted gap after the step ((c − n·q̈) dt²).
fn room(rows: &[(Vec<f64>, f64)], a: &[f64], dt: f64) -> f64 {
    rows.iter()
        .map(|(n, c)| (c - n.iter().zip(a).map(|(x, y)| x * y).sum::<f64>()) * dt * dt)
        .fold(f64::INFINITY, f64::min)
}

/// A posture with the arm near an obstacle placed just off its hand, moving towards it at
/// `speed` rad/s on every joint.
fn scene(speed: f64) -> (Arm, Vec<f64>, Vec<f64>, Vec<Sphere>) {
    let arm = Arm::kuka_lwr();
    let q = vec![-0.8, -0.6, 0.0, 1.4, 0.0, -0.6, 0.0];
    let hand = Kinematics::new(&arm, &q).flange();
    let obstacle = Sphere {
        center: [hand[0] + 0.14, hand[1], hand[2]],
        radius: 0.05,
    };
    assert!(clearance(&arm, &q, &[obstacle], 0.06) > 0.0);
    // The velocity that moves the flange towards the obstacle fastest: J_posᵀ (x_o − x).
    let kin = Kinematics::new(&arm, &q);
    let j = &kin.flange_jacobian;
    let towards: Vec<f64> = (0..7)
        .map(|c| {
            (0..3)
                .map(|r| j[(r, c)] * (obstacle.center[r] - hand[r]))
                .sum()
        })
        .collect();
    let norm = towards.iter().map(|v| v * v).sum::<f64>().sqrt();
    let qd = towards.iter().map(|v| speed * v / norm).collect();
    (arm, q, qd, vec![obstacle])
}

#[test]
fn the_fallback_meets_every_row_where_the_box_allows_and_is_the_least_violating_where_not() {
    let barrier = DiscreteBarrier::default();
    let dt = 1.0 / barrier.rate_hz;
    let b = barrier.max_acceleration;
    // A sampler of 2 samples and 1 iteration, drawn far out: it often finds nothing.
    let mut cep = ReactiveCep {
        discrete_barrier: Some(barrier),
        proposal_scale: 1e3,
        ..ReactiveCep::default()
    };
    cep.optimizer.samples = 2;
    cep.optimizer.iterations = 1;
    let mut rng = StdRng::seed_from_u64(7);
    let (mut met, mut least, mut decided) = (0, 0, 0);
    for speed in [0.0, 0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 1.9] {
        let (arm, q, qd, obstacles) = scene(speed);
        let kin = Kinematics::new(&arm, &q);
        // The decision's goal; the barrier's rows do not read it.
        let goal = GoalPose {
            position: obstacles[0].center,
            orientation: None,
        };
        let s = &ReachState {
            arm: &arm,
            q: &q,
            qd: &qd,
            goal: &goal,
            obstacles: &obstacles,
            link_radius: 0.06,
        };
        let rows = barrier.rows(s, &kin).unwrap();
        let a = barrier.least_approaching(s, &kin).unwrap();
        assert!(
            a.iter().all(|x| x.abs() <= b + 1e-9),
            "{a:?} outside the box"
        );
        let got = room(&rows, &a, dt);
        // No q̈ of 20 000 drawn in the box (nor the brake) keeps more room.
        let best_drawn = (0..20_000)
            .map(|_| {
                let x: Vec<f64> = (0..7).map(|_| rng.random_range(-b..=b)).collect();
                room(&rows, &x, dt)
            })
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(
            got >= best_drawn - 1e-9,
            "speed {speed}: {got} < drawn {best_drawn}"
        );
        let brake = room(&rows, &barrier.brake(&qd), dt);
        assert!(
            got >= brake - 1e-9,
            "speed {speed}: {got} < the brake's {brake}"
        );
        if best_drawn >= 0.0 {
            assert!(
                got >= -1e-12,
                "speed {speed}: the box allows the rows, the fallback not"
            );
            met += 1;
        } else {
            least += 1;
        }
        // The decision falls back to exactly this action.
        let none = |_: &mut cep::EnergyTree| Ok(());
        let (chosen, fell_back) = cep.decide(s, &kin, &none, 3).unwrap();
        if fell_back {
            assert_eq!(chosen, a, "speed {speed}: the decision's fallback");
            decided += 1;
        } else {
            assert!(
                room(&rows, &chosen, dt) >= -1e-12,
                "a sampled action meets the rows"
            );
        }
    }
    eprintln!("{met} states the box allows, {least} it does not, {decided} decisions fell back");
    assert!(
        met > 0 && least > 0 && decided > 0,
        "{met} {least} {decided}"
    );
}

/// cep::least_violating on a programme solved by hand: max t s.t. a + t <= 1, −a + t <= 1 in
/// the box [−5, 5] is t = 1 at a = 0; with a + t <= −1 and −a + t <= −1 added, t = −1.
#[test]
fn the_least_violating_action_of_a_small_programme() {
    let (lo, hi) = ([-5.0], [5.0]);
    let (a, t) =
        cep::least_violating(&[vec![1.0], vec![-1.0]], &[1.0, 1.0], &[1.0, 1.0], &lo, &hi).unwrap();
    assert!(a[0].abs() < 1e-6 && (t - 1.0).abs() < 1e-6, "{a:?} {t}");
    let rows = [vec![1.0], vec![-1.0], vec![1.0], vec![-1.0]];
    let (a, t) = cep::least_violating(&rows, &[1.0, 1.0, -1.0, -1.0], &[1.0; 4], &lo, &hi).unwrap();
    assert!(a[0].abs() < 1e-6 && (t + 1.0).abs() < 1e-6, "{a:?} {t}");
}
