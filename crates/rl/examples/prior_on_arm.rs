//! Where the PuckHit prior's striker touches the table on the iiwa: EPISODES 1400-step episodes
//! of the prior's optimum a* (seeds 0, 1, …), counting striker–table contact steps, the lowest
//! mallet centre, and on contact steps the mallet's tilt from vertical, its centre's height,
//! its distance from the base, and whether the prior was commanding a descent there.
//!
//! `cargo run --release -p rl --example prior_on_arm [ORIENTATION_GAIN|-] [EPISODES]` (default,
//! or `-`: the env's gain; 1 episode)

use cep::{PuckHitPrior, PuckHitPriorConfig};
use env::{Env, EnvConfig, PuckHit};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

fn main() {
    let mut cfg = EnvConfig::default();
    if let Some(gain) = std::env::args().nth(1).filter(|g| g != "-") {
        cfg.iiwa.orientation_gain = gain.parse().expect("ORIENTATION_GAIN: a number");
    }
    let episodes: u64 = std::env::args()
        .nth(2)
        .map_or(1, |e| e.parse().expect("EPISODES: a count"));
    let gain = cfg.iiwa.orientation_gain;
    let base = cfg.iiwa.base;
    let prior = PuckHitPrior::new(PuckHitPriorConfig::default()).expect("default prior");
    let mut env = PuckHit::new(cfg, 0).expect("a reachable start region");
    let (mut contacts, mut lowest) = (0usize, f64::INFINITY);
    let (mut tilt_sum, mut height_sum, mut reach_sum) = (0.0, 0.0, 0.0);
    let (mut tilted, mut descending, mut far, mut episodes_with) = (0, 0, 0, 0);
    for episode in 0..episodes {
        let mut obs = env.reset(Some(episode));
        let before = contacts;
        for _ in 0..1400 {
            let a = prior.optimum(&obs, 0).expect("finite observation").action;
            let step = env.step(&a).expect("a valid action");
            let p = env.ee_position();
            lowest = lowest.min(p[2]);
            if step.info.striker_contact {
                let r = env.link_poses().expect("the iiwa")[7].1;
                let q = UnitQuaternion::from_quaternion(Quaternion::new(r[3], r[0], r[1], r[2]));
                let tilt = (q * Vector3::z()).angle(&-Vector3::z());
                let reach = (p[0] - base[0]).hypot(p[1] - base[1]);
                tilt_sum += tilt;
                height_sum += p[2];
                reach_sum += reach;
                tilted += usize::from(tilt > 0.1);
                descending += usize::from(a[2] < 0.0);
                far += usize::from(reach > 0.7);
                contacts += 1;
            }
            let done = step.done();
            obs = step.obs;
            if done {
                break;
            }
        }
        episodes_with += usize::from(contacts > before);
    }
    let n = contacts.max(1) as f64;
    println!(
        "orientation gain {gain}, {episodes} episode(s): {contacts} striker-table contact steps \
         ({:.1} per episode, in {episodes_with} episodes); lowest mallet centre {lowest:.4} m; \
         on contact steps the mallet centre at {:.4} m on average, tilted {:.3} rad from vertical \
         ({tilted} steps above 0.1 rad), {:.3} m from the base ({far} beyond 0.7 m), the prior \
         commanding a descent on {descending}",
        contacts as f64 / episodes as f64,
        height_sum / n,
        tilt_sum / n,
        reach_sum / n
    );
}
