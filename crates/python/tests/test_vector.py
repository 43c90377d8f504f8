"""The vector env over env::VecEnv: the same numbers as N single envs with the same seeds (and
SAME_STEP autoreset done by hand), whatever the thread count; its errors."""

import gymnasium
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

from cep_rl import CepRlVectorEnv


@pytest.mark.parametrize(
    "name,env_id,kwargs,threads",
    [
        ("puck_hit", "cep_rl/PuckHit-v0", {"robot": "point", "episode_steps": 7}, 2),
        ("puck_hit", "cep_rl/PuckHit-v0", {"robot": "iiwa", "episode_steps": 5}, 1),
        ("kuka_reach", "cep_rl/KukaReach-v0", {"episode_steps": 6}, 3),
    ],
)
def test_the_vector_env_equals_n_single_envs(name, env_id, kwargs, threads):
    n = 3
    vec = CepRlVectorEnv(name, n, threads=threads, **kwargs)
    assert vec.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    singles = [gymnasium.make(env_id, **kwargs).unwrapped for _ in range(n)]
    obs, _ = vec.reset(seed=10)
    assert np.array_equal(obs, np.stack([e.reset(seed=10 + i)[0] for i, e in enumerate(singles)]))
    rng = np.random.default_rng(0)
    ends = 0
    for _ in range(16):
        actions = rng.uniform(vec.action_space.low, vec.action_space.high)
        obs, rewards, terminated, truncated, infos = vec.step(actions)
        for i, e in enumerate(singles):
            o, r, term, trunc, info = e.step(actions[i])
            assert (rewards[i], terminated[i], truncated[i]) == (r, term, trunc)
            assert infos["collision"][i] == info["collision"]
            assert infos["distance"][i] == info["distance"]
            # NaN in the vector env where the single env has None (the reach task has none).
            u = info["untouched_reward"]
            assert np.isnan(infos["untouched_reward"][i]) if u is None else (
                infos["untouched_reward"][i] == u
            )
            if term or trunc:
                assert infos["_final_obs"][i]
                assert np.array_equal(infos["final_obs"][i], o)
                o, _ = e.reset()  # the env's own stream, as the vector env resets it
                ends += 1
            assert np.array_equal(obs[i], o)
    assert ends >= n * 2, "every env went through an autoreset"


def test_the_thread_count_does_not_change_the_numbers():
    def run(threads):
        vec = CepRlVectorEnv("puck_hit", 4, threads=threads, robot="point", episode_steps=9)
        out = [vec.reset(seed=1)[0]]
        rng = np.random.default_rng(3)
        for _ in range(20):
            out.append(vec.step(rng.uniform(-2.0, 2.0, (4, 3)))[0])
        return np.array(out)

    assert np.array_equal(run(1), run(2))


def test_vector_errors():
    with pytest.raises(ValueError, match=r"env\.robott"):
        CepRlVectorEnv("puck_hit", 2, robott="point")
    with pytest.raises(ValueError, match="num_envs"):
        CepRlVectorEnv("puck_hit", 0)
    vec = CepRlVectorEnv("puck_hit", 2, robot="point")
    with pytest.raises(RuntimeError, match="reset"):
        vec.step(np.zeros((2, 3)))
    vec.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(3, 3\)"):
        vec.step(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="NaN"):
        vec.step(np.array([[0.0, 0.0, 0.0], [np.nan, 0.0, 0.0]]))
    assert vec.step(np.zeros((2, 3)))[0].shape == (2, 18)
