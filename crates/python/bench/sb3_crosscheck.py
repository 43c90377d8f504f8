"""Stable-Baselines3's PPO on cep_rl/PuckHit-v0 (point robot), as a cross-check of train's PPO:
the hyperparameters of configs/ppo.toml, or of configs/residual_ppo.toml through the
Residual wrapper, one run per seed, one CSV row per fit (a rollout of 42 000 steps and its update).

    python crates/python/bench/sb3_crosscheck.py --method ppo --seed 0 --out runs/sb3
    python crates/python/bench/sb3_crosscheck.py --method residual_ppo --seed 0 --out runs/sb3

Needs the cep_rl package and the optional extra ``sb3`` (``pip install "./crates/python[sb3]"``,
which pulls PyTorch). docs/python.md has the commands of the published runs and
``sb3_compare.py``, which sets them beside train's.

The mapping of train's PPO (crates/rl/src/config.rs, ``PpoConfig``) onto SB3's:

- rollout: 30 envs × 1400 steps (``n_steps``), γ = 0.997, λ = 0.95, truncation bootstraps from
  the final observation, both as train's;
- networks: tanh MLPs, actor [128, 128], critic [256, 256], no shared layers, orthogonal
  initialisation with gains √2 / 0.01 / 1 (SB3's ``ortho_init``, train's), the state-independent
  log σ from log std0 = 0; residual PPO's mean head starts at exactly zero (train's
  ``actor_out_gain`` = 0);
- losses: the clipped surrogate (ε = 0.2) with per-minibatch normalised advantages, no entropy
  bonus, the critic's mean((V - R)²) with no value clipping;
- optimiser: SB3 has one Adam and one learning rate; here it has two parameter groups, the
  actor's at 1e-4 and the critic's at 3e-4 (Adam's steps are per parameter, so that is train's
  two Adams, with train's ε = 1e-8 (SB3's default is 1e-5)), and SB3's learning-rate update
  leaves them as set;
- epochs: SB3 has one count for both losses. Here its update runs the actor's 2 epochs (both
  losses together, minibatches of 256) and then the critic's 8 more alone (same minibatches),
  which is train's 2 actor and 10 critic epochs;
- gradient clipping at 0.5: SB3 clips the norm of all parameters together (``--clip global``,
  SB3 as shipped); train clips each tensor on its own (``--clip per-tensor`` does that here).
  ``vf_coef`` = 1: train's critic loss has no ½, and with two parameter groups the coefficient
  only matters to the global clip.

What cannot be mapped: the random streams (SB3 draws with torch's RNG, train with its own), the
minibatch order (train's actor and critic shuffle on their own), and float32 kernels.
"""

import argparse
import csv
import math
import time
from pathlib import Path

import gymnasium
import numpy as np
import torch as th
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.policies import ActorCriticPolicy

import cep_rl  # noqa: F401  (registers the envs)
from cep_rl.composers import Residual

# configs/ppo.toml and configs/residual_ppo.toml over PpoConfig's defaults.
STEPS_PER_FIT = 42_000
NUM_ENVS = 30
LR_ACTOR, LR_CRITIC = 1e-4, 3e-4
BATCH = 256
EPOCHS_ACTOR, EPOCHS_CRITIC = 2, 10
ADAM_EPS = 1e-8  # train's (crates/rl/src/ppo.rs; SB3's policies default to 1e-5)


class TwoRatePolicy(ActorCriticPolicy):
    """SB3's MLP actor-critic with the actor's and the critic's parameters in two Adam groups,
    and, when ``zero_mean_head``, the mean head's weights at zero (residual PPO)."""

    def __init__(self, *args, zero_mean_head: bool = False, per_tensor_clip: float = 0.0, **kw):
        self.zero_mean_head = zero_mean_head
        self.per_tensor_clip = per_tensor_clip
        super().__init__(*args, **kw)

    def critic_parameters(self):
        return [*self.mlp_extractor.value_net.parameters(), *self.value_net.parameters()]

    def _build(self, lr_schedule):
        super()._build(lr_schedule)
        if self.zero_mean_head:
            th.nn.init.zeros_(self.action_net.weight)
            th.nn.init.zeros_(self.action_net.bias)
        actor = [*self.mlp_extractor.policy_net.parameters(), *self.action_net.parameters()]
        actor.append(self.log_std)
        critic = self.critic_parameters()
        assert len(actor) + len(critic) == len(list(self.parameters())), "a parameter is left out"
        self.optimizer = th.optim.Adam(
            [{"params": actor, "lr": LR_ACTOR}, {"params": critic, "lr": LR_CRITIC}], eps=ADAM_EPS
        )
        if self.per_tensor_clip > 0:
            clip = self.per_tensor_clip

            def clip_each(optimizer, args, kwargs):
                for group in optimizer.param_groups:
                    for p in group["params"]:
                        if p.grad is not None:
                            th.nn.utils.clip_grad_norm_([p], clip)

            self.optimizer.register_step_pre_hook(clip_each)


class TrainPpo(PPO):
    """SB3's PPO whose update is train's: SB3's own epochs (both losses), then the critic's
    remaining epochs alone; the two learning rates stay as the policy set them."""

    def __init__(self, *args, epochs_critic: int, **kw):
        self.epochs_critic = epochs_critic
        super().__init__(*args, **kw)

    def _update_learning_rate(self, optimizers):
        self.logger.record("train/learning_rate", LR_ACTOR)

    def train(self):
        super().train()
        self.policy.set_training_mode(True)
        critic = self.policy.critic_parameters()
        for _ in range(self.epochs_critic - self.n_epochs):
            for data in self.rollout_buffer.get(self.batch_size):
                values = self.policy.predict_values(data.observations).flatten()
                loss = th.nn.functional.mse_loss(data.returns, values)
                self.policy.optimizer.zero_grad()
                (self.vf_coef * loss).backward()
                th.nn.utils.clip_grad_norm_(critic, self.max_grad_norm)
                self.policy.optimizer.step()


class PerFit(BaseCallback):
    """One CSV row per rollout, under metrics.csv's names: the mean return, untouched return
    (the env's ``untouched_reward`` summed over the episode) and final distance of the episodes
    that ended in it (each env ends one per rollout, as in train), and the wall time so far."""

    def __init__(self, path: Path):
        super().__init__()
        self.path, self.fit, self.pending = path, 0, None
        self.ended = {"episodic_return": [], "untouched_return": [], "final_distance": []}
        self.untouched = np.zeros(NUM_ENVS)
        self.t0 = time.perf_counter()
        self.file = open(path, "w", newline="")
        self.csv = csv.writer(self.file)
        self.csv.writerow(["fit", "env_steps", "episodes", *self.ended, "wall_seconds"])

    def _on_step(self):
        for i, info in enumerate(self.locals["infos"]):
            self.untouched[i] += info["untouched_reward"]
            if "episode" in info:
                self.ended["episodic_return"].append(float(info["episode"]["r"]))
                self.ended["untouched_return"].append(self.untouched[i])
                self.ended["final_distance"].append(float(info["distance"]))
                self.untouched[i] = 0.0
        return True

    def _on_rollout_end(self):
        # SB3 calls this before the update of the rollout; the row is written at the next
        # rollout's start (or at the end), after the update, so that its wall time includes it.
        self.pending = (self.num_timesteps, {k: np.mean(v) for k, v in self.ended.items()},
                        len(self.ended["episodic_return"]))
        self.ended = {k: [] for k in self.ended}

    def _on_rollout_start(self):
        self.flush()

    def flush(self):
        if self.pending is None:
            return
        steps, means, episodes = self.pending
        self.csv.writerow([self.fit, steps, episodes, *means.values(),
                           time.perf_counter() - self.t0])
        self.file.flush()
        self.fit += 1
        self.pending = None
        print(f"fit {self.fit - 1:4d} steps {steps:9d} return {means['episodic_return']:9.1f} "
              f"untouched {means['untouched_return']:9.1f}", flush=True)

    def _on_training_end(self):
        self.flush()
        self.file.close()


def residual(seed: int):
    """The Residual wrapper, whose a_H space is ±(hi - lo) of the env's action space
    (``cep_rl.composers.agent_space``). SB3 clips the a_H it sends (it stores the unclipped one
    for the log-probabilities), and the env action is the same as unbounded a_H's: a* lies in
    [lo, hi], so any a_H beyond hi - lo puts a* + a_H past hi, where the env clips it, as
    a_H = hi - lo does (the same below lo)."""
    return lambda env: Residual(env, seed=seed)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--method", choices=["ppo", "residual_ppo"], required=True)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--fits", type=int, default=12, help="fits of 42 000 steps (12 ≈ 500 000)")
    ap.add_argument("--clip", choices=["global", "per-tensor"], default="global")
    ap.add_argument("--threads", type=int, default=0, help="torch threads, 0 = its default")
    ap.add_argument("--out", type=Path, default=Path("runs/sb3"))
    args = ap.parse_args()
    if args.threads:
        th.set_num_threads(args.threads)

    is_residual = args.method == "residual_ppo"
    wrapper = residual(args.seed) if is_residual else None
    env = make_vec_env(
        lambda: gymnasium.make("cep_rl/PuckHit-v0", robot="point"),
        n_envs=NUM_ENVS,
        seed=args.seed,
        wrapper_class=wrapper,
    )
    per_tensor = args.clip == "per-tensor"
    model = TrainPpo(
        TwoRatePolicy,
        env,
        n_steps=STEPS_PER_FIT // NUM_ENVS,
        batch_size=BATCH,
        n_epochs=EPOCHS_ACTOR,
        epochs_critic=EPOCHS_CRITIC,
        gamma=0.997,
        gae_lambda=0.95,
        clip_range=0.2,
        ent_coef=0.0,
        vf_coef=1.0,
        max_grad_norm=math.inf if per_tensor else 0.5,
        normalize_advantage=True,
        learning_rate=LR_ACTOR,
        policy_kwargs=dict(
            net_arch=dict(pi=[128, 128], vf=[256, 256]),
            activation_fn=th.nn.Tanh,
            log_std_init=0.0,
            ortho_init=True,
            zero_mean_head=is_residual,
            per_tensor_clip=0.5 if per_tensor else 0.0,
        ),
        seed=args.seed,
        device="cpu",
        verbose=0,
    )
    args.out.mkdir(parents=True, exist_ok=True)
    name = f"{args.method}__{args.clip}__seed{args.seed}"
    callback = PerFit(args.out / f"{name}.csv")
    t = time.perf_counter()
    model.learn(total_timesteps=args.fits * STEPS_PER_FIT, callback=callback)
    print(f"{name}: {args.fits * STEPS_PER_FIT} steps in {time.perf_counter() - t:.1f} s")


if __name__ == "__main__":
    main()
