"""cep-rl from Python: its tasks as Gymnasium envs.

Importing the package registers every env of the Rust registry (``env_names()``), under
Gymnasium's conventions (``gymnasium_id("puck_hit")`` is ``"cep_rl/PuckHit-v0"``)::

    gymnasium.make("cep_rl/PuckHit-v0", robot="iiwa")    # the paper's task on the KUKA iiwa
    gymnasium.make("cep_rl/PuckHit-v0", robot="point")   # the point end effector
    gymnasium.make("cep_rl/KukaReach-v0", scene="cross") # the reaching task of the KUKA LWR

The keyword arguments are the env's ``[env]`` keys (README, docs/results.md), checked as a run
config's are: an unknown key raises ``ValueError`` naming the closest valid key.
``cep_rl.CepRlVectorEnv("puck_hit", num_envs=8, robot="point")`` steps N of them on Rust threads;
``cep_rl.RerunRecorder(env, "episode.rrd")`` records an env's episodes for the rerun viewer.
"""

import gymnasium

from ._cep_rl import env_names
from .composers import FixedSigmaCep, LearnedSigmaCep, Prior, PriorOnly, Residual
from .envs import CepRlEnv, gymnasium_id
from .vector import CepRlVectorEnv
from .viewer import RerunRecorder

__all__ = [
    "CepRlEnv",
    "CepRlVectorEnv",
    "FixedSigmaCep",
    "LearnedSigmaCep",
    "Prior",
    "PriorOnly",
    "RerunRecorder",
    "Residual",
    "env_names",
    "gymnasium_id",
]

# Every env of the Rust registry under its Gymnasium id, as Gymnasium's own
# `register(id, entry_point, kwargs)`: `puck_hit` is cep_rl/PuckHit-v0.
for _name in env_names():
    gymnasium.register(id=gymnasium_id(_name), entry_point="cep_rl.envs:CepRlEnv", kwargs={"name": _name})
