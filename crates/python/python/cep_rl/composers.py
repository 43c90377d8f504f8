"""CEP from Python: a run's prior (``Prior``), and a Gymnasium ``ActionWrapper`` for each composer
of the paper, so that any Python agent acts through CEP-PPO's product, residual RL or the prior
alone. The wrappers choose the env action with the function ``rl::Composed`` steps with
(``rl::compose``), so that they give its actions for the same inputs (tested against a file
``rl::Composed`` writes: crates/python/tests/fixtures/composed.csv)."""

from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from ._cep_rl import RustPrior
from ._cep_rl import agent_space as _agent_space


class Prior:
    """The prior of env ``name`` (its ``[env]`` keys ``env_config``) configured by ``[prior]``'s
    keys (``kind="puck_hit"``; ``"experts"`` with ``expert=[...]``; ``"env"``; without ``kind``
    the env's own: PuckHit's coded prior, or the prior another env registers with itself),
    checked as a run config's are. Batched over rows of observations."""

    def __init__(self, name: str, env_config: dict | None = None, **prior_config: Any):
        self._prior = RustPrior(name, dict(env_config or {}), prior_config)
        self.obs_dim = self._prior.obs_dim
        self.action_dim = self._prior.action_dim
        self.high_level_dim = self._prior.high_level_dim

    @classmethod
    def of(cls, env: gymnasium.Env, **prior_config: Any) -> "Prior":
        """The prior of a cep_rl env (its name and keyword arguments)."""
        u = env.unwrapped
        return cls(u.name, u.env_config, **prior_config)

    def optimum(self, obs, seed: int = 0):
        """a* = argmax π_q(a | s) per row: (actions, fallback flags)."""
        return self._prior.optimum(_rows(obs), seed)

    def compose(self, obs, mu_h, sigma_h, seed: int = 0):
        """argmax π_q(a | s) · N(μ_H, diag(σ_H²)) per row: (actions, fallback flags)."""
        return self._prior.compose(_rows(obs), _rows(mu_h), _rows(sigma_h), seed)

    def act(self, method: str, obs, a_h, seed: int = 0, sigma_h: float | None = None):
        """The env actions of ``method`` for agent actions ``a_h`` (rl::compose), per row."""
        return self._prior.act(method, _rows(obs), _rows(a_h), seed, sigma_h)


def _rows(x):
    a = np.ascontiguousarray(x, dtype=np.float64)
    return a[None] if a.ndim == 1 else a


def agent_space(method: str, env_space: spaces.Box, high_level_dim: int) -> spaces.Box:
    """The agent's action space a_H of ``method`` over an env whose action box is ``env_space``,
    bounded by what the composer accepts, so that any learner (Stable-Baselines3's PPO among
    them) can draw from it: the bounds ``rl::Method::agent_space`` gives the Rust composer, one
    definition for both.

    - ``prior``: a_H is not read; the env's box.
    - ``residual_ppo``: a = a* + a_H with a* in the box, so a_H in [low - high, high - low] reaches
      every action of the box from every a*.
    - ``cep_ppo_fixed``: μ_H in the env's box where the agent's Gaussian is over the action;
      over a task space of its own (KukaReach's flange acceleration), each entry within the
      box's largest bound.
    - ``cep_ppo_learned``: (μ_H, log σ_H), log σ_H within rl's clip range ``LOG_SIGMA_H_RANGE``.
    """
    low, high = _agent_space(
        method,
        [float(v) for v in env_space.low],
        [float(v) for v in env_space.high],
        int(high_level_dim),
    )
    return spaces.Box(np.asarray(low, np.float64), np.asarray(high, np.float64), dtype=np.float64)


class Composer(gymnasium.ActionWrapper, gymnasium.utils.RecordConstructorArgs):
    """An env seen through a composer: its action is the agent's a_H, in the bounded space
    ``agent_space`` gives. ``info`` of each step adds ``env_action`` and ``prior_fallback``. ``seed`` fixes the prior's optimiser noise, as
    ``rl::Composed``'s."""

    method: str = ""

    def __init__(self, env: gymnasium.Env, prior: Prior | None = None, seed: int = 0, **prior_config):
        # Recorded as Gymnasium's own wrappers do, so that `env.spec` can rebuild the stack.
        gymnasium.utils.RecordConstructorArgs.__init__(self, prior=prior, seed=seed, **prior_config)
        gymnasium.ActionWrapper.__init__(self, env)
        self.prior = prior or Prior.of(env, **prior_config)
        self.seed = seed
        self.sigma_h: float | None = None
        self.action_space = agent_space(self.method, env.action_space, self.prior.high_level_dim)
        self._obs = None
        self._last = (None, None)

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self._obs = obs
        return obs, info

    def action(self, action):
        if self._obs is None:
            raise RuntimeError("call reset before stepping")
        a, fallback = self.prior.act(self.method, self._obs, action, self.seed, self.sigma_h)
        self._last = (a[0], bool(fallback[0]))
        return a[0]

    def step(self, action):
        obs, reward, terminated, truncated, info = super().step(action)
        self._obs = obs
        info = dict(info, env_action=self._last[0], prior_fallback=self._last[1])
        return obs, reward, terminated, truncated, info


class FixedSigmaCep(Composer):
    """CEP with a fixed Σ_H = σ_H² I: a = argmax π_q(a | s) · N(a_H, σ_H² I)."""

    method = "cep_ppo_fixed"

    def __init__(self, env, sigma_h: float, prior: Prior | None = None, seed: int = 0, **prior_config):
        super().__init__(env, prior, seed, **prior_config)
        self._saved_kwargs = dict(self._saved_kwargs, sigma_h=sigma_h)
        self.sigma_h = float(sigma_h)


class LearnedSigmaCep(Composer):
    """CEP with a learned Σ_H: a_H = (μ_H, log σ_H), log σ_H clipped to rl's range."""

    method = "cep_ppo_learned"


class Residual(Composer):
    """Residual RL: a = a* + a_H."""

    method = "residual_ppo"


class PriorOnly(Composer):
    """The prior alone: a = a*, whatever a_H."""

    method = "prior"
