//! Where the PuckHit prior's striker touches the table on the iiwa: one 1400-step episode of the
//! prior's optimum a* (seed 0), counting striker–table contact steps, the lowest mallet centre,
//! and the mallet's tilt from vertical and its centre's height on contact steps.
//!
//! `cargo run --release -p rl --example prior_on_arm [ORIENTATION_GAIN]` (default: the env's)

use cep::{PuckHitPrior, PuckHitPriorConfig};
use env::{Env, EnvConfig, PuckHit};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

fn main() {
    let mut cfg = EnvConfig::default();
    if let Some(gain) = std::env::args().nth(1) {
        cfg.iiwa.orientation_gain = gain.parse().expect("ORIENTATION_GAIN: a number");
    }
    let gain = cfg.iiwa.orientation_gain;
    let prior = PuckHitPrior::new(PuckHitPriorConfig::default()).expect("default prior");
    let mut env = PuckHit::new(cfg, 0).expect("a reachable start region");
    let mut obs = env.reset(Some(0));
    let (mut contacts, mut lowest) = (0usize, f64::INFINITY);
    let (mut tilt_sum, mut height_sum) = (0.0, 0.0);
    for _ in 0..1400 {
        let a = prior.optimum(&obs, 0).expect("finite observation").action;
        let step = env.step(&a).expect("a valid action");
        let z = env.ee_position()[2];
        lowest = lowest.min(z);
        if step.info.striker_contact {
            let r = env.link_poses().expect("the iiwa")[7].1;
            let q = UnitQuaternion::from_quaternion(Quaternion::new(r[3], r[0], r[1], r[2]));
            tilt_sum += (q * Vector3::z()).angle(&-Vector3::z());
            height_sum += z;
            contacts += 1;
        }
        obs = step.obs;
    }
    let n = contacts.max(1) as f64;
    println!(
        "orientation gain {gain}: {contacts} striker-table contact steps of 1400; lowest mallet \
         centre {lowest:.4} m; on contact steps the mallet centre at {:.4} m on average, tilted \
         {:.3} rad from vertical",
        height_sum / n,
        tilt_sum / n
    );
}
