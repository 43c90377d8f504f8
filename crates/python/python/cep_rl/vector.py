"""A Gymnasium ``VectorEnv`` over ``env::VecEnv``: N envs stepped on Rust threads with the GIL
released."""

from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from ._cep_rl import RustVecEnv
from .envs import spaces_of


class CepRlVectorEnv(VectorEnv):
    """``num_envs`` envs ``name`` (``"puck_hit"``, ``"kuka_reach"``) with their ``[env]`` keys.

    Autoreset is Gymnasium's ``AutoresetMode.SAME_STEP``: on the step an episode ends, that env's
    observation is already its next episode's first, and ``infos["final_obs"][i]`` (with the mask
    ``infos["_final_obs"]``) is the last observation of the one that ended. ``reset(seed=s)``
    seeds env i with ``s + i``, as ``SyncVectorEnv`` does, so the numbers equal N single envs'.
    ``infos`` holds per-env arrays ``collision``, ``link_collision``, ``distance`` (NaN where the
    env has none), ``success`` (-1 where the env does not say) and ``untouched_reward`` (NaN
    where the env has none).
    """

    metadata: dict[str, Any] = {"render_modes": [], "autoreset_mode": AutoresetMode.SAME_STEP}

    def __init__(self, name: str, num_envs: int, threads: int | None = None, **config: Any):
        self._envs = RustVecEnv(name, config, num_envs, threads)
        self.num_envs = num_envs
        self.config = self._envs.spec.config
        self.render_mode = None
        self.single_observation_space, self.single_action_space = spaces_of(self._envs.spec)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._seeded = False

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        if options:
            raise ValueError(f"options={options!r}: cep_rl envs take no reset options")
        if seed is None:
            # Unseeded: a fresh seed from NumPy's entropy, as Gymnasium's own envs draw one.
            seed = int(np.random.SeedSequence().generate_state(1, dtype=np.uint64)[0]) // 2
        elif isinstance(seed, (list, tuple)):
            raise ValueError("give one seed: env i is seeded with seed + i")
        self._seeded = True
        return self._envs.reset(int(seed)), {}

    def step(self, actions):
        if not self._seeded:
            raise RuntimeError("call reset before stepping")
        a = np.ascontiguousarray(actions, dtype=np.float64)
        if a.shape != self.action_space.shape:
            raise ValueError(
                f"actions of shape {a.shape}; the batched action space has shape "
                f"{self.action_space.shape}"
            )
        (obs, rewards, terminated, truncated, final, collision, link, distance, success,
         untouched) = self._envs.step(a)
        infos: dict[str, Any] = {
            "collision": collision,
            "link_collision": link,
            "distance": distance,
            "success": success,
            "untouched_reward": untouched,
        }
        done = terminated | truncated
        if done.any():
            final_obs = np.empty(self.num_envs, dtype=object)
            final_obs[:] = final
            infos["final_obs"] = final_obs
            infos["_final_obs"] = done
        return obs, rewards, terminated, truncated, infos
