//! Exploration through the reaching task's prior never collides: the agents of
//! `examples/reach_safety.rs` that push a link into its obstacle, and random ones, one episode
//! each in every benchmark scene (30 episodes of 2500 control steps), under the discrete barrier (the
//! reach default) — and the paper's rule, run the same way, collides (so this test fails on
//! it). The 10⁶-step version is the example's default command.

#[allow(dead_code)]
#[path = "../examples/reach_safety.rs"]
mod safety;

#[test]
fn adversaries_never_collide_through_the_barrier_and_do_through_the_papers_rule() {
    let (mut barrier, mut paper) = (0u64, Vec::new());
    for scene in safety::SCENES {
        for agent in safety::AGENTS {
            let row = safety::run_single(&safety::config(scene, true, false), agent, 1);
            assert_eq!(
                row.collisions,
                0,
                "{scene}, {}: {:?}",
                agent.label(),
                row.details
            );
            // The barrier keeps its margin (1 mm) on every pair, every step.
            assert!(row.min_clearance > 0.0009, "{scene}: {}", row.min_clearance);
            barrier += row.steps;
        }
        let strongest = safety::AGENTS[0];
        let row = safety::run_single(&safety::config(scene, false, false), strongest, 1);
        paper.push((scene, row.collisions));
    }
    assert_eq!(
        barrier,
        30 * env::kuka_reach::ReachConfig::default().episode_steps as u64
    );
    // The paper's rule: the strongest adversary drives a link into an obstacle in most scenes.
    let collided = paper.iter().filter(|(_, c)| *c > 0).count();
    assert!(collided >= 4, "the paper's rule collided in {paper:?}");
}

#[test]
fn through_vec_env_the_barrier_holds_too() {
    for scene in ["three_obstacles", "cage_ii"] {
        let cfg = safety::config(scene, true, false);
        let row = safety::run_vec(&cfg, safety::AGENTS[4], 4);
        assert_eq!(row.steps, 4 * cfg.0.episode_steps as u64);
        assert_eq!(row.collisions, 0, "{scene}");
    }
}
