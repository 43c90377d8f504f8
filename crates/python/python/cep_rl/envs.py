"""Gymnasium envs over the Rust envs of cep-rl's registry (``cep_rl._cep_rl.RustEnv``)."""

from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from ._cep_rl import RustEnv, renders


def gymnasium_id(name: str) -> str:
    """The Gymnasium id of registered env ``name``: ``"puck_hit"`` is ``"cep_rl/PuckHit-v0"``."""
    return "cep_rl/" + "".join(part.capitalize() for part in name.split("_")) + "-v0"


def spaces_of(spec):
    """The float64 ``Box`` observation and action spaces of an ``EnvSpec`` (the Rust bounds)."""
    box = lambda low, high: spaces.Box(np.array(low), np.array(high), dtype=np.float64)
    return box(spec.observation_low, spec.observation_high), box(spec.action_low, spec.action_high)


class CepRlEnv(gymnasium.Env):
    """The registered env ``name`` with its ``[env]`` keys as keyword arguments (Gymnasium 1.x).

    Observations and actions are float64 ``Box`` spaces with the Rust env's bounds. ``info``
    holds the step's ``collision``, ``link_collision``, ``distance``, ``success``,
    ``untouched_reward`` (the reward had the task been left as the episode started; None where
    the env has no such reference) and ``reward_terms``. An action of the wrong shape or with a NaN raises ``ValueError``; stepping
    a finished episode raises ``RuntimeError`` until ``reset``. ``render_mode="rgb_array"``
    renders the episode so far: PuckHit from above, KukaReach from the side and above;
    ``metadata["render_modes"]`` says which envs do. ``dt`` is the env's control period in
    seconds (as MuJoCo's envs give it) and ``metadata["render_fps"]`` the steps per second it
    makes, both from the Rust env's spec.
    """

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 30}

    def __init__(self, name: str, render_mode: str | None = None, **config: Any):
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode={render_mode!r}: accepted: None or 'rgb_array'")
        self.render_mode = render_mode
        self.name = name
        # The render modes of this env (Gymnasium's checker reads them off the instance).
        self.metadata = dict(self.metadata, render_modes=["rgb_array"] if renders(name) else [])
        self.env_config = dict(config)
        self._env = RustEnv(name, config, 0, render_mode == "rgb_array")
        self.config = self._env.spec.config
        self.observation_space, self.action_space = spaces_of(self._env.spec)
        if self.dt is not None:
            self.metadata["render_fps"] = int(round(1.0 / self.dt))

    @property
    def dt(self) -> float | None:
        """Seconds of simulated time a step advances (None for an env whose steps are not
        timed)."""
        return self._env.spec.dt

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        if options:
            raise ValueError(f"options={options!r}: cep_rl envs take no reset options")
        # Without a seed the env's own stream goes on, as Gymnasium asks; a seed must fit u64.
        if seed is not None and not 0 <= seed < 2**64:
            raise ValueError(f"seed={seed}: give an integer in [0, 2**64)")
        return self._env.reset(seed), {}

    def render(self):
        """``render_mode="rgb_array"``: the episode so far, an (height, width, 3) uint8 array.
        PuckHit from above, as ``train eval --render`` draws it (table, rims, target,
        end-effector and puck paths, table contacts); KukaReach from the side and above, as the
        reactive benchmark's pictures (obstacles, target, the arm's link capsules at the start,
        along the way and now, the flange's path)."""
        if self.render_mode is None:
            return None
        return self._env.render()

    def bodies(self):
        """The env's bodies now, what a viewer draws (the Rust env's ``Env::bodies``): a list of
        dicts with ``name``, ``shape`` ("capsule", "cylinder", "cuboid" or "sphere"), its sizes
        (``radius`` and ``length``, or ``half_extents``), ``position``, ``rotation`` (a
        quaternion x, y, z, w) and ``moves``. ``cep_rl.RerunRecorder`` logs them."""
        return self._env.bodies()

    def step(self, action):
        a = np.ascontiguousarray(action, dtype=np.float64)
        if a.shape != self.action_space.shape:
            raise ValueError(
                f"action of shape {a.shape}; the action space has shape {self.action_space.shape}"
            )
        return self._env.step(a)
