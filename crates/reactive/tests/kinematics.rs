//! The geometric Jacobian of every KUKA LWR link frame against central finite differences of the
//! forward kinematics, at random configurations within the limits: within 1e-6.

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use reactive::kinematics::Arm;

#[test]
fn jacobians_match_finite_differences() {
    let arm = Arm::kuka_lwr();
    let mut rng = StdRng::seed_from_u64(17);
    let h = 1e-6;
    for _ in 0..50 {
        let q: Vec<f64> = arm
            .joints
            .iter()
            .map(|j| rng.random_range(-j.limit..j.limit))
            .collect();
        arm.check_limits(&q).unwrap();
        for frame in 1..=arm.dof() {
            let jac = arm.jacobian(&q, frame);
            for i in 0..arm.dof() {
                let (mut qp, mut qm) = (q.clone(), q.clone());
                qp[i] += h;
                qm[i] -= h;
                let (fp, fm) = (arm.forward(&qp)[frame], arm.forward(&qm)[frame]);
                let lin = (fp.translation.vector - fm.translation.vector) / (2.0 * h);
                // ω from the relative rotation R(q + h) R(q − h)ᵀ = exp(2h [ω]×).
                let ang = (fp.rotation * fm.rotation.inverse()).scaled_axis() / (2.0 * h);
                for r in 0..3 {
                    assert!(
                        (jac[(r, i)] - lin[r]).abs() < 1e-6,
                        "frame {frame}, joint {i}, row {r}: {} vs {}",
                        jac[(r, i)],
                        lin[r]
                    );
                    assert!(
                        (jac[(r + 3, i)] - ang[r]).abs() < 1e-6,
                        "frame {frame}, joint {i}, row {}: {} vs {}",
                        r + 3,
                        jac[(r + 3, i)],
                        ang[r]
                    );
                }
                if i >= frame {
                    assert!(
                        (0..6).all(|r| jac[(r, i)] == 0.0),
                        "joint {i} moves frame {frame}"
                    );
                }
            }
        }
    }
}
