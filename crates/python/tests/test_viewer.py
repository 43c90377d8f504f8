"""``cep_rl.RerunRecorder``: recordings of PuckHit on the iiwa and of KukaReach, read back with
rerun's own dataframe API (``pip install "cep_rl[rerun]"``), hold every body of the env and the
steps' own values. Skipped where rerun-sdk is not installed; CI installs it."""

import gymnasium
import numpy as np
import pytest

import cep_rl

rr = pytest.importorskip("rerun")
pytest.importorskip("datafusion")
from rerun.server import Server  # noqa: E402


def read_back(path):
    """The recording at ``path`` as an Arrow table, one row per ``step``."""
    with Server(datasets={"recording": [str(path)]}) as server:
        dataset = server.client().get_dataset("recording")
        return dataset.reader(index="step").to_arrow_table()


def column(table, entity, component):
    """The values of ``entity``'s ``component`` (e.g. ``Scalars:scalars``) by step."""
    steps = table.column("step").to_pylist()
    values = table.column(f"/{entity}:{component}").to_pylist()
    return {s: v for s, v in zip(steps, values) if v is not None}


def test_a_puck_hit_recording_holds_the_arm_table_and_puck_and_the_steps_values(tmp_path):
    path = tmp_path / "puck_hit.rrd"
    env = cep_rl.RerunRecorder(
        gymnasium.make("cep_rl/PuckHit-v0", robot="iiwa", episode_steps=30), path
    )
    obs, _ = env.reset(seed=3)
    seen = [obs]
    rewards, terms = [], []
    rng = np.random.default_rng(0)
    for _ in range(30):
        obs, reward, terminated, truncated, info = env.step(rng.uniform(-1, 1, 3))
        seen.append(obs)
        rewards.append(reward)
        terms.append(info["reward_terms"])
        if terminated or truncated:
            break
    bodies = env.unwrapped.bodies()
    env.close()

    table = read_back(path)
    entities = {c.split(":")[0].lstrip("/") for c in table.column_names if c.startswith("/")}
    names = {b["name"] for b in bodies}
    assert {"table/top", "table/rim_0", "puck", "mallet", "target"} <= names
    links = {n for n in names if n.startswith("arm/link_")}
    assert len(links) >= 7, links
    for name in names:
        assert f"world/{name}/shape" in entities, name
    # The steps' own values: each reward and term, and the puck and mallet where the
    # observations put them (obs[0:3] the end effector, obs[3:6] the puck).
    reward = column(table, "signals/reward/total", "Scalars:scalars")
    assert [reward[s][0] for s in sorted(reward)] == pytest.approx(rewards, abs=0)
    distance = column(table, "signals/reward/distance", "Scalars:scalars")
    assert [distance[s][0] for s in sorted(distance)] == [t["distance"] for t in terms]
    puck = column(table, "world/puck", "Transform3D:translation")
    mallet = column(table, "world/mallet", "Transform3D:translation")
    assert sorted(puck) == list(range(len(seen)))
    for step, o in enumerate(seen):
        assert puck[step][0] == pytest.approx(o[3:6], abs=1e-6)
        assert mallet[step][0] == pytest.approx(o[0:3], abs=1e-6)


def test_a_kuka_reach_recording_holds_the_capsules_obstacles_and_target(tmp_path):
    path = tmp_path / "reach.rrd"
    env = cep_rl.RerunRecorder(gymnasium.make("cep_rl/KukaReach-v0", scene="cross"), path)
    obs, _ = env.reset(seed=1)
    for _ in range(5):
        obs, *_ = env.step(np.zeros(7))
    env.close()
    table = read_back(path)
    entities = {c.split(":")[0].lstrip("/") for c in table.column_names if c.startswith("/")}
    for k in range(4):
        assert f"world/arm/link_{k}/shape" in entities
    assert any(e.startswith("world/obstacle_") for e in entities), entities
    target = column(table, "world/target", "Transform3D:translation")
    # The observation's x* (entries 17..20) is the target the recording shows.
    assert target[0][0] == pytest.approx(obs[17:20], abs=1e-6)
    assert len(column(table, "signals/distance", "Scalars:scalars")) == 5


def test_the_recorder_takes_a_path_or_a_recording():
    env = gymnasium.make("cep_rl/PuckHit-v0", robot="point")
    with pytest.raises(ValueError, match="a path to save to, or a recording"):
        cep_rl.RerunRecorder(env)
