"""The composer wrappers give rl::Composed's env actions for the same inputs (the file
``cargo run -p rl --example composed_fixture`` writes, held current by rl's test), and the prior
from Python: batched, keyed errors."""

from pathlib import Path

import gymnasium
import numpy as np
import pytest

from cep_rl import FixedSigmaCep, LearnedSigmaCep, Prior, PriorOnly, Residual

FIXTURE = Path(__file__).parent / "fixtures" / "composed.csv"
WRAPPERS = {
    "prior": lambda env: PriorOnly(env, seed=7),
    "residual_ppo": lambda env: Residual(env, seed=7),
    "cep_ppo_fixed": lambda env: FixedSigmaCep(env, sigma_h=0.3, seed=7),
    "cep_ppo_learned": lambda env: LearnedSigmaCep(env, seed=7),
}


def rows():
    out = {}
    for line in FIXTURE.read_text().splitlines()[1:]:
        method, _, step, fallback, obs, a_h, action = line.split(",")
        vec = lambda s: np.array([float(x) for x in s.split()])
        out.setdefault(method, []).append((int(fallback), vec(obs), vec(a_h), vec(action)))
    return out


@pytest.mark.parametrize("method", list(WRAPPERS))
def test_the_wrappers_act_as_rl_composed(method):
    steps = rows()[method]
    env = WRAPPERS[method](gymnasium.make("cep_rl/PuckHit-v0", robot="point"))
    assert env.action_space.shape == steps[0][2].shape
    obs, _ = env.reset(seed=11)
    for fallback, want_obs, a_h, want_action in steps:
        assert np.array_equal(obs, want_obs)
        obs, _, _, _, info = env.step(a_h)
        assert np.array_equal(info["env_action"], want_action), method
        assert info["prior_fallback"] == bool(fallback)


def test_the_prior_from_python_is_batched_and_deterministic():
    prior = Prior("puck_hit", {"robot": "point"})
    env = gymnasium.make("cep_rl/PuckHit-v0", robot="point")
    obs = np.stack([env.reset(seed=s)[0] for s in range(4)])
    a, fallback = prior.optimum(obs)
    assert a.shape == (4, 3) and fallback.shape == (4,)
    assert np.all(np.abs(a) <= 2.0 + 1e-12)  # the prior's speed box: the env's ee_max_speed
    assert np.array_equal(a, prior.optimum(obs)[0])
    assert np.array_equal(a[2], prior.optimum(obs[2])[0][0])
    # A tight agent Gaussian at a feasible point pulls the product onto it.
    mu = np.tile([0.3, -0.2, 0.0], (4, 1))
    b, _ = prior.compose(obs, mu, np.full((4, 3), 1e-3))
    assert np.allclose(b, mu, atol=1e-2)


def test_the_prior_from_python_refuses_bad_input():
    with pytest.raises(ValueError, match=r"prior\.gain"):
        Prior("puck_hit", {"robot": "point"}, gainn=2.0)
    with pytest.raises(ValueError, match=r"prior\.max_speed"):
        Prior("puck_hit", {"robot": "point"}, max_speed=5.0)
    prior = Prior("puck_hit", {"robot": "point"})
    with pytest.raises(ValueError, match=r"shape"):
        prior.optimum(np.zeros((2, 17)))
    with pytest.raises(ValueError, match="sigma_h"):
        prior.compose(np.zeros((1, 18)), np.zeros((1, 3)), np.zeros((1, 3)))
    reach = Prior("kuka_reach", {}, kind="env")
    assert (reach.obs_dim, reach.action_dim, reach.high_level_dim) == (23, 7, 3)


COMPOSERS = {
    "prior": PriorOnly,
    "residual_ppo": Residual,
    "cep_ppo_fixed": lambda env: FixedSigmaCep(env, sigma_h=0.3),
    "cep_ppo_learned": LearnedSigmaCep,
}
COMPOSED_ENVS = [
    ("cep_rl/PuckHit-v0", {"robot": "point"}),
    ("cep_rl/KukaReach-v0", {}),
]


@pytest.mark.parametrize("env_id,kwargs", COMPOSED_ENVS)
@pytest.mark.parametrize("method", list(COMPOSERS))
def test_every_composer_has_a_bounded_space_gymnasiums_checker_takes(method, env_id, kwargs):
    from gymnasium.utils.env_checker import check_env

    # The wrapper's default prior is the wrapped env's own (KukaReach's registered CEP).
    env = COMPOSERS[method](gymnasium.make(env_id, **kwargs))
    space = env.action_space
    assert np.all(np.isfinite(space.low)) and np.all(np.isfinite(space.high)), method
    assert np.all(space.low < space.high)
    inner = env.env.action_space
    if method == "residual_ppo":
        assert np.array_equal(space.high, inner.high - inner.low)
    if method == "cep_ppo_learned":
        d = space.shape[0] // 2
        lo, hi = cep_rl_range()
        assert np.all(space.low[d:] == lo) and np.all(space.high[d:] == hi)
    check_env(env, skip_render_check=True)
    env.reset(seed=0)
    for _ in range(3):
        _, _, _, _, info = env.step(space.sample())
        assert np.all(np.isfinite(info["env_action"]))


def cep_rl_range():
    from cep_rl._cep_rl import LOG_SIGMA_H_RANGE

    return LOG_SIGMA_H_RANGE


@pytest.mark.parametrize("env_id,kwargs", COMPOSED_ENVS)
@pytest.mark.parametrize("method", list(COMPOSERS))
def test_stable_baselines3_takes_every_composer(method, env_id, kwargs):
    # Needs the `sb3` extra (PyTorch, ~6 GB), which CI installs; skipped where it is not.
    sb3 = pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = COMPOSERS[method](gymnasium.make(env_id, **kwargs))
    sb3_check_env(env, warn=True, skip_render_check=True)
    model = sb3.PPO("MlpPolicy", env, n_steps=64, batch_size=32, n_epochs=1, seed=0, device="cpu")
    model.learn(total_timesteps=64)
