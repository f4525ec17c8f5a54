"""``lta-console train --policy lta-m``: behaviour cloning warm start and PPO (rsl_rl).

``--init bc`` (default): fit π_LM to kinematic-walker data (``--bc-data`` files, made by
``python -m app.lta_m_imitation``; or the shipped policy as the start when none is given),
then PPO-fine-tune it. ``--init scratch``: PPO from random layers (the shipped policy's
normaliser). ``--init PATH``: start from that policy file. Writes under ``--out``:
TensorBoard event files, rsl_rl checkpoints ``model_N.pt`` (``--resume`` continues from
the newest), the TorchScript export ``policy.pt``, and the numpy ``policy.npz`` the
controller loads, with ``curve.json``. rsl_rl prints per-iteration progress with an ETA.

Scale-out: the same runner takes ``device="cuda"``; rsl_rl's multi-GPU mode starts from
``torchrun`` (``WORLD_SIZE``/``RANK`` environment); nothing here needs a GPU.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from lta_control.policies.mlp_policy import MlpPolicy
from lta_control.training.ppo_config import ppo_config
from lta_control.training.torch_policy import load_into, to_numpy_policy

SHIPPED = Path(__file__).resolve().parents[1] / "lta_control" / "policies" / "weights" / "lta_m_b1_z1.npz"


@dataclass
class TrainConfig:
    out: Path
    init: str = "bc"  # bc | scratch | PATH
    iterations: int = 10
    envs: int = 16
    steps_per_env: int = 400
    seed: int = 0
    resume: bool = False
    bc_data: tuple[Path, ...] = ()
    bc_epochs: int = 30
    episode_s: float = 10.0


def _start_policy(cfg: TrainConfig) -> tuple[MlpPolicy, bool]:
    """(policy whose normaliser the env uses, whether its layers warm-start the actor)."""
    from lta_control.policies.mlp_policy import random_policy

    if cfg.init == "bc":
        if cfg.bc_data:
            from lta_control.training.behaviour_cloning import BcConfig, fit

            obs = np.concatenate([np.load(p)["obs"] for p in cfg.bc_data])
            act = np.concatenate([np.load(p)["expert"] for p in cfg.bc_data])
            pol, curve = fit(obs, act, BcConfig(epochs=cfg.bc_epochs, seed=cfg.seed))
            (cfg.out / "bc_curve.json").write_text(json.dumps(curve))
            return pol, True
        return MlpPolicy.load(SHIPPED), True
    if cfg.init == "scratch":
        base = MlpPolicy.load(SHIPPED) if SHIPPED.exists() else random_policy(93, 15)
        fresh = random_policy(base.obs_dim, base.act_dim, cfg.seed)
        fresh.obs_mean, fresh.obs_std = base.obs_mean, base.obs_std
        fresh.act_offset, fresh.act_scale = base.act_offset, base.act_scale
        return fresh, False
    return MlpPolicy.load(Path(cfg.init)), True


def train(cfg: TrainConfig) -> dict:
    """Run PPO; returns a summary (losses of the last update, sha256 of the export)."""
    from rsl_rl.runners import OnPolicyRunner

    from app.lta_m_env import EnvConfig, LtaMVecEnv

    torch.set_num_threads(1)
    torch.manual_seed(cfg.seed)
    cfg.out.mkdir(parents=True, exist_ok=True)
    shell, warm = _start_policy(cfg)
    env = LtaMVecEnv(EnvConfig(num_envs=cfg.envs, seed=cfg.seed, episode_s=cfg.episode_s), shell)
    rcfg = ppo_config(cfg.steps_per_env, fine_tune=warm)
    runner = OnPolicyRunner(env, rcfg, log_dir=str(cfg.out), device="cpu")
    ckpts = sorted(cfg.out.glob("model_*.pt"), key=lambda p: int(p.stem.split("_")[1]))
    if cfg.resume and ckpts:
        runner.load(str(ckpts[-1]))
    elif warm:
        load_into(runner.alg.actor.mlp, shell)
    losses: list[dict] = []
    update = runner.alg.update

    def logged_update():
        out = update()
        losses.append({k: float(v) for k, v in out.items()})
        return out

    runner.alg.update = logged_update  # type: ignore[method-assign]
    t0 = time.time()
    runner.learn(cfg.iterations)
    wall = time.time() - t0
    meta = {
        "trained": "ppo",
        "init": cfg.init,
        "iterations": cfg.iterations,
        "envs": cfg.envs,
        "steps_per_env": cfg.steps_per_env,
        "seed": cfg.seed,
        "wall_s": round(wall, 1),
    }
    pol = to_numpy_policy(runner.alg.actor.mlp, shell, {**shell.meta, "ppo": meta})
    sha = pol.save(cfg.out / "policy.npz")
    runner.export_policy_to_jit(str(cfg.out))
    summary = {"losses": losses, "sha256": sha, "wall_s": wall, "env_steps": env.steps}
    (cfg.out / "curve.json").write_text(json.dumps(summary, indent=1))
    summary["runner"] = runner
    summary["env"] = env
    return summary


def cmd_train(args) -> int:
    if args.policy != "lta-m":
        print(f"lta-console train: --policy {args.policy!r}: only lta-m")
        return 2
    s = train(
        TrainConfig(
            out=args.out,
            init=args.init,
            iterations=args.iterations,
            envs=args.envs,
            steps_per_env=args.steps,
            seed=args.seed,
            resume=args.resume,
            bc_data=tuple(args.bc_data or ()),
        )
    )
    print(json.dumps({k: v for k, v in s.items() if k in ("sha256", "wall_s", "env_steps")}, indent=1))
    return 0
