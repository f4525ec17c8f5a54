"""Behaviour cloning of π_LM from expert (o_LM, a_LM) pairs (the warm start before PPO).

Normalisation from the data: observation mean/std (std floored at 0.05 of the unit, so
constant entries such as a never-used contact do not blow up), action offset/scale the
expert actions' mean/std (floored at 0.02: Δp_ref is 0 in the walker's labels). The loss
is the MSE in normalised action units; Adam; one CPU thread by default. Writes TensorBoard
scalars (``loss/train``, ``loss/val``) when given a writer.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import torch

from lta_control.policies.mlp_policy import MlpPolicy
from lta_control.training.torch_policy import load_into, make_mlp, normalise_obs, to_numpy_policy


@dataclass(frozen=True)
class BcConfig:
    epochs: int = 30
    batch: int = 512
    lr: float = 1e-3
    lr_final: float = 1e-4
    val_fraction: float = 0.05
    seed: int = 0
    threads: int = 1


def normaliser_from(obs: np.ndarray, act: np.ndarray, meta: dict | None = None) -> MlpPolicy:
    """A policy shell (random layers) carrying the data's normalisation."""
    from lta_control.policies.mlp_policy import random_policy

    pol = random_policy(obs.shape[1], act.shape[1])
    pol.obs_mean = obs.mean(axis=0)
    pol.obs_std = np.maximum(obs.std(axis=0), 0.05)
    pol.act_offset = act.mean(axis=0)
    pol.act_scale = np.maximum(act.std(axis=0), 0.02)
    pol.meta = dict(meta or {})
    return pol


def fit(
    obs: np.ndarray,
    act: np.ndarray,
    cfg: BcConfig,
    init: MlpPolicy | None = None,
    writer=None,
    progress: Callable[[int, float, float], None] | None = None,
) -> tuple[MlpPolicy, list[dict]]:
    """Fit π_LM to (obs, act); returns the numpy policy and the per-epoch curve."""
    torch.set_num_threads(cfg.threads)
    torch.manual_seed(cfg.seed)
    rng = np.random.default_rng(cfg.seed)
    shell = init if init is not None else normaliser_from(obs, act)
    x = torch.as_tensor(normalise_obs(shell, obs), dtype=torch.float32)
    y = torch.as_tensor((act - shell.act_offset) / shell.act_scale, dtype=torch.float32)
    idx = rng.permutation(len(x))
    nval = max(1, int(cfg.val_fraction * len(x)))
    val, tr = idx[:nval], idx[nval:]
    net = make_mlp(obs.shape[1], act.shape[1])
    if init is not None:
        load_into(net, init)
    opt = torch.optim.Adam(net.parameters(), lr=cfg.lr)
    gamma = (cfg.lr_final / cfg.lr) ** (1.0 / max(1, cfg.epochs))
    sched = torch.optim.lr_scheduler.ExponentialLR(opt, gamma)
    curve = []
    for ep in range(cfg.epochs):
        t0 = time.time()
        net.train()
        perm = torch.as_tensor(rng.permutation(tr))
        tot, nb = 0.0, 0
        for i in range(0, len(perm), cfg.batch):
            b = perm[i : i + cfg.batch]
            loss = torch.mean((net(x[b]) - y[b]) ** 2)
            opt.zero_grad()
            loss.backward()
            opt.step()
            tot += float(loss)
            nb += 1
        sched.step()
        net.eval()
        with torch.no_grad():
            vl = float(torch.mean((net(x[val]) - y[val]) ** 2))
        row = {"epoch": ep + 1, "train": tot / max(1, nb), "val": vl, "s": time.time() - t0}
        curve.append(row)
        if writer is not None:
            writer.add_scalar("loss/train", row["train"], ep + 1)
            writer.add_scalar("loss/val", vl, ep + 1)
        if progress is not None:
            progress(ep + 1, row["train"], vl)
    return to_numpy_policy(net, shell), curve
