"""The cep_rl package's Gymnasium envs: Gymnasium's own checker on every registered env, the
config and action errors, the episode's end, and determinism by seed."""

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import cep_rl

ENVS = [
    ("cep_rl/PuckHit-v0", {"robot": "iiwa"}),
    ("cep_rl/PuckHit-v0", {"robot": "point"}),
    ("cep_rl/KukaReach-v0", {}),
    ("cep_rl/KukaReach-v0", {"scene": "cross"}),
]


@pytest.mark.parametrize("env_id,kwargs", ENVS)
def test_gymnasiums_checker_passes(env_id, kwargs):
    env = gymnasium.make(env_id, **kwargs)
    check_env(env.unwrapped)
    obs, info = env.reset(seed=3)
    assert env.observation_space.contains(obs)
    assert info == {}


@pytest.mark.parametrize("robot", ["point", "iiwa"])
def test_rgb_array_renders_the_episode_from_above(robot):
    env = gymnasium.make("cep_rl/PuckHit-v0", robot=robot, render_mode="rgb_array")
    check_env(env.unwrapped)
    env.reset(seed=0)
    first = env.render()
    assert first.dtype == np.uint8 and first.ndim == 3 and first.shape[2] == 3
    assert first.shape[1] == 1000 and 300 < first.shape[0] < first.shape[1]
    for _ in range(60):
        env.step(np.array([2.0, 0.0, 0.0]))
    later = env.render()
    assert later.shape == first.shape
    # The end effector's path has grown: the picture changed, and most of it is the table.
    assert np.count_nonzero(np.any(later != first, axis=2)) > 100
    assert len(np.unique(later.reshape(-1, 3), axis=0)) > 5
    with pytest.raises(ValueError, match="render_mode"):
        cep_rl.CepRlEnv("puck_hit", render_mode="ansi")


def _red(img):
    """Pixels of the obstacles' red, at any of the picture's blends with white."""
    r, g, b = (img[..., k].astype(int) for k in range(3))
    return (r > 200) & (g < 180) & (b < 180) & (r - g > 60)


@pytest.mark.parametrize("scene", ["three_obstacles", "cross"])
def test_kuka_reach_renders_the_arm_from_the_side_and_above(scene):
    env = gymnasium.make("cep_rl/KukaReach-v0", scene=scene, render_mode="rgb_array")
    check_env(env.unwrapped)
    env.reset(seed=1)
    first = env.render()
    assert first.dtype == np.uint8 and first.shape == (640, 1200, 3)
    # Both views show the scene's obstacles.
    assert _red(first[:, :600]).sum() > 500 and _red(first[:, 600:]).sum() > 500
    for _ in range(200):
        env.step(np.full(7, 20.0))
    later = env.render()
    assert later.shape == first.shape
    # The arm moved: its final pose and the flange's path are drawn where the start pose was not.
    assert np.count_nonzero(np.any(later != first, axis=2)) > 1000
    # Another scene draws other obstacles.
    other = gymnasium.make("cep_rl/KukaReach-v0", scene="one_obstacle", render_mode="rgb_array")
    other.reset(seed=1)
    assert _red(other.render()).sum() != _red(first).sum()


def test_the_envs_are_registered_under_gymnasiums_names():
    assert {"cep_rl/PuckHit-v0", "cep_rl/KukaReach-v0"} <= set(gymnasium.registry)
    assert {"puck_hit", "kuka_reach"} <= set(cep_rl.env_names())
    # One registration per name of the Rust registry, no subclass per env.
    for name in cep_rl.env_names():
        spec = gymnasium.registry[cep_rl.gymnasium_id(name)]
        assert spec.entry_point == "cep_rl.envs:CepRlEnv" and spec.kwargs == {"name": name}
    assert gymnasium.make("cep_rl/KukaReach-v0").unwrapped.name == "kuka_reach"


def test_spaces_are_the_rust_envs():
    env = gymnasium.make("cep_rl/PuckHit-v0", robot="point", ee_max_speed=1.5)
    assert env.observation_space.shape == (18,) and env.action_space.shape == (3,)
    assert np.all(env.action_space.high == 1.5) and np.all(env.action_space.low == -1.5)
    assert env.action_space.dtype == np.float64
    reach = gymnasium.make("cep_rl/KukaReach-v0", max_acceleration=20.0)
    assert reach.observation_space.shape == (23,) and reach.action_space.shape == (7,)
    assert np.all(reach.action_space.high == 20.0)
    # The resolved [env] table, every key written out, as a run directory records it.
    assert 'name = "kuka_reach"' in reach.unwrapped.config
    assert "max_acceleration = 20.0" in reach.unwrapped.config


def test_dt_and_render_fps_are_the_envs_control_period():
    # As MuJoCo's envs: env.unwrapped.dt in seconds, metadata["render_fps"] = round(1 / dt).
    puck = gymnasium.make("cep_rl/PuckHit-v0", robot="point", ctrl_dt=1 / 60, sim_dt=1 / 240)
    assert puck.unwrapped.dt == pytest.approx(1 / 60)
    assert puck.metadata["render_fps"] == 60
    reach = gymnasium.make("cep_rl/KukaReach-v0", rate_hz=250.0)
    assert reach.unwrapped.dt == pytest.approx(1 / 250)
    assert reach.metadata["render_fps"] == 250
    # The class's own metadata is left as it was.
    assert cep_rl.CepRlEnv.metadata["render_fps"] == 30


def test_an_unknown_key_names_the_closest_valid_key():
    with pytest.raises(ValueError, match=r"env\.robott: unknown key; did you mean `env\.robot`"):
        gymnasium.make("cep_rl/PuckHit-v0", robott="point")
    with pytest.raises(ValueError, match=r"env\.scen\b.*env\.scene"):
        gymnasium.make("cep_rl/KukaReach-v0", scen="cross")


def test_a_bad_value_names_its_key():
    with pytest.raises(ValueError, match=r"env\.puck_mass"):
        gymnasium.make("cep_rl/PuckHit-v0", puck_mass=-1.0)
    with pytest.raises(ValueError, match=r"env\.robot.*ur5"):
        gymnasium.make("cep_rl/PuckHit-v0", robot="ur5")
    with pytest.raises(ValueError, match=r"env\.scene"):
        gymnasium.make("cep_rl/KukaReach-v0", scene="cage_iii")
    # The prior's keys are not the env's: the reaching prior moved to [prior].
    with pytest.raises(ValueError, match=r"env\.cep: moved out of \[env\]"):
        gymnasium.make("cep_rl/KukaReach-v0", cep={"kp": 1.0})
    with pytest.raises(TypeError, match="not a config value"):
        gymnasium.make("cep_rl/PuckHit-v0", robot=object())


def test_bad_actions_raise_and_leave_the_env_usable():
    env = gymnasium.make("cep_rl/PuckHit-v0", robot="point").unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"action\[1\] is NaN"):
        env.step(np.array([0.0, np.nan, 0.0]))
    with pytest.raises(ValueError, match=r"shape \(4,\)"):
        env.step(np.zeros(4))
    with pytest.raises(ValueError, match=r"shape \(3, 1\)"):
        env.step(np.zeros((3, 1)))
    obs, reward, terminated, truncated, info = env.step(np.zeros(3))
    assert np.isfinite(reward) and not terminated and not truncated
    assert set(info) == {
        "collision", "link_collision", "distance", "success", "untouched_reward", "reward_terms"
    }
    assert info["reward_terms"]["distance"] + info["reward_terms"]["table"] == pytest.approx(reward)
    # The striker at rest leaves the puck where it started: the step earns the reference.
    assert info["untouched_reward"] == pytest.approx(reward, rel=1e-6)


def test_stepping_a_finished_episode_raises_until_reset():
    env = gymnasium.make("cep_rl/PuckHit-v0", robot="point", episode_steps=3).unwrapped
    env.reset(seed=0)
    ends = [env.step(np.zeros(3))[3] for _ in range(3)]
    assert ends == [False, False, True]
    with pytest.raises(RuntimeError, match="call reset"):
        env.step(np.zeros(3))
    env.reset()
    assert env.step(np.zeros(3))[3] is False


@pytest.mark.parametrize("env_id,kwargs", ENVS[1:3])
def test_the_same_seed_gives_the_same_episode(env_id, kwargs):
    def episode(seed):
        env = gymnasium.make(env_id, **kwargs).unwrapped
        rng = np.random.default_rng(7)
        obs = [env.reset(seed=seed)[0]]
        for _ in range(50):
            obs.append(env.step(rng.uniform(env.action_space.low, env.action_space.high))[0])
        return np.array(obs)

    a = episode(5)
    assert np.array_equal(a, episode(5))
    assert not np.array_equal(a, episode(6))


def test_a_panic_in_a_rust_step_is_a_python_exception_and_reset_recovers():
    env = cep_rl.CepRlEnv("panic_probe")
    env.reset(seed=0)
    assert env.step(np.array([0.5]))[1] == 0.5
    with pytest.raises(RuntimeError, match="panicked in step: the probe panics"):
        env.step(np.array([1.5]))
    with pytest.raises(RuntimeError, match="call reset"):
        env.step(np.array([0.5]))
    env.reset()
    assert env.step(np.array([0.25]))[1] == 0.25
    vec = cep_rl.CepRlVectorEnv("panic_probe", 2)
    vec.reset(seed=0)
    with pytest.raises(RuntimeError, match="panicked in step"):
        vec.step(np.array([[0.0], [1.5]]))
    with pytest.raises(RuntimeError, match="make a new vector env"):
        vec.reset(seed=1)
