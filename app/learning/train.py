"""``lta-console train ppo``: behaviour cloning warm start and PPO (rsl_rl); :func:`train`.

``--init bc`` (default): fit π_LM to kinematic-walker data (``--bc-data`` files, made by
``lta-console train imitate``; or the shipped policy as the start when none is given),
then PPO-fine-tune it. ``--init scratch``: PPO from random layers (the shipped policy's
normaliser). ``--init PATH``: start from that policy file. Writes under ``--out``:
TensorBoard event files, rsl_rl checkpoints ``model_N.pt`` (``--resume`` continues from
the newest), the TorchScript export ``policy.pt``, and the numpy ``policy.npz`` the
controller loads, with ``curve.json``; ``init_policy.npz`` is the start (its normaliser is
the run's). rsl_rl prints per-iteration progress with an ETA. ``lta-console train export
RUN/model_N.pt`` (:func:`export_checkpoint`) writes that checkpoint's actor as
``RUN/policy_N.npz`` (to evaluate a run part-way).

Scale-out: ``--device cuda`` trains on a GPU (rsl_rl on CUDA); several processes train one
policy under ``torchrun --nproc_per_node N -m app.cli train ppo ...`` (rsl_rl's multi-GPU mode:
parameters broadcast from rank 0 at the start, gradients all-reduced every mini-batch). On
CUDA each rank takes ``cuda:LOCAL_RANK`` and NCCL, as rsl_rl does; on CPUs (``--device
cpu``) the same mode runs over gloo, which is how it is smoke-tested here without a GPU
(``tests/app/learning/test_distributed.py``: two processes, the actors equal after training).
Each rank steps its own environments (seed + rank); rank 0 alone writes the logs, the
checkpoints and the exports, and every rank writes ``rank{R}_params.sha256`` (its actor's
parameters) so a run can check that they stayed in sync. Nothing here needs a GPU.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np
import torch

from lta_control.policies.mlp_policy import MlpPolicy
from lta_control.training.ppo_config import ppo_config
from lta_control.training.torch_policy import load_into, to_numpy_policy

SHIPPED = Path(__file__).resolve().parents[2] / "lta_control" / "policies" / "weights" / "lta_m_b1_z1.npz"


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
    device: str = "cpu"  # cpu | cuda (under torchrun: cuda:LOCAL_RANK)
    critic_warmup: int | None = None  # None: 20 updates for a warm-started actor, else 0
    table61_share: float = 0.0  # EnvConfig.table61_share
    rough_share: float = 0.0  # EnvConfig.rough_share
    reward: tuple[tuple[str, float], ...] = ()  # RewardWeights fields changed from their defaults
    init_std: float | None = None  # ppo_config's (normalised action units; None: its default)
    min_std: float = 0.2  # Table 5.2


def parse_reward(items: list[str] | None) -> tuple[tuple[str, float], ...]:
    """``--reward NAME=VALUE`` items → (name, value) pairs of :class:`RewardWeights` fields.

    Raises:
        ValueError: an item without ``=``, an unknown field (the message lists them) or a
            value that is not a number.
    """
    from lta_control.training.reward import RewardWeights

    known = {f.name: f for f in fields(RewardWeights)}
    out: list[tuple[str, float]] = []
    for item in items or ():
        name, sep, value = item.partition("=")
        if not sep:
            raise ValueError(f"--reward {item!r}: write NAME=VALUE")
        if name not in known or known[name].type == "bool":
            floats = ", ".join(n for n, f in known.items() if f.type != "bool")
            raise ValueError(f"--reward {item!r}: unknown weight {name!r} (known: {floats})")
        try:
            v = float(value)
        except ValueError:
            raise ValueError(f"--reward {item!r}: {value!r} is not a number") from None
        out.append((name, v))
    try:
        RewardWeights(**dict(out))
    except ValueError as exc:
        raise ValueError(f"--reward: {exc}") from None
    return tuple(out)


def _weights(cfg: TrainConfig):
    from lta_control.training.reward import RewardWeights

    return RewardWeights(**dict(cfg.reward))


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


def _runner_class():
    """rsl_rl's ``OnPolicyRunner`` whose multi-process mode also runs on CPUs."""
    from rsl_rl.runners import OnPolicyRunner

    class Runner(OnPolicyRunner):
        """On CUDA, rsl_rl's own multi-GPU set-up (NCCL, ``cuda:LOCAL_RANK``); on CPUs the
        same ranks over gloo (rsl_rl 5.5.1 insists on a CUDA device per rank)."""

        def _configure_multi_gpu(self) -> None:
            world = int(os.getenv("WORLD_SIZE", "1"))
            if world <= 1 or not str(self.device).startswith("cpu"):
                super()._configure_multi_gpu()
                return
            self.gpu_world_size, self.is_distributed = world, True
            self.gpu_local_rank = int(os.getenv("LOCAL_RANK", "0"))
            self.gpu_global_rank = int(os.getenv("RANK", "0"))
            self.cfg["multi_gpu"] = {
                "global_rank": self.gpu_global_rank,
                "local_rank": self.gpu_local_rank,
                "world_size": world,
            }
            torch.distributed.init_process_group(backend="gloo", rank=self.gpu_global_rank, world_size=world)

    return Runner


def _params_sha256(module: torch.nn.Module) -> str:
    h = hashlib.sha256()
    for k, v in module.state_dict().items():
        h.update(k.encode())
        h.update(v.detach().cpu().contiguous().numpy().tobytes())
    return h.hexdigest()


def train(cfg: TrainConfig) -> dict:
    """Run PPO; returns a summary (losses of the last update, sha256 of the export)."""
    from app.learning.env import EnvConfig, LtaMVecEnv

    world, rank = int(os.getenv("WORLD_SIZE", "1")), int(os.getenv("RANK", "0"))
    device = cfg.device
    if device == "cuda" and world > 1:
        device = f"cuda:{int(os.getenv('LOCAL_RANK', '0'))}"
    torch.set_num_threads(1)
    torch.manual_seed(cfg.seed)  # the same initial layers on every rank (rank 0's win anyway)
    cfg.out.mkdir(parents=True, exist_ok=True)
    shell, warm = _start_policy(cfg)
    if rank == 0:
        shell.save(cfg.out / "init_policy.npz")
    env_cfg = EnvConfig(
        num_envs=cfg.envs,
        seed=cfg.seed + rank,
        episode_s=cfg.episode_s,
        table61_share=cfg.table61_share,
        rough_share=cfg.rough_share,
        weights=_weights(cfg),
    )
    env = LtaMVecEnv(env_cfg, shell)
    rcfg = ppo_config(cfg.steps_per_env, fine_tune=warm, init_std=cfg.init_std, min_std=cfg.min_std)
    runner = _runner_class()(env, rcfg, log_dir=str(cfg.out), device=device)
    ckpts = sorted(cfg.out.glob("model_*.pt"), key=lambda p: int(p.stem.split("_")[1]))
    if cfg.resume and ckpts:
        runner.load(str(ckpts[-1]))
    elif warm:
        load_into(runner.alg.actor.mlp, shell)
    losses: list[dict] = []
    update = runner.alg.update
    warmup = cfg.critic_warmup if cfg.critic_warmup is not None else (20 if warm else 0)
    if cfg.resume and ckpts:
        warmup = 0
    lr0 = runner.alg.learning_rate

    def logged_update():
        # A warm-started actor beside a random critic: the first updates' advantages are the
        # critic's noise, and PPO spends them unlearning the actor. So the first ``warmup``
        # updates fit the critic alone (the actor's parameters frozen); the adaptive schedule
        # reads KL = 0 then and would raise the learning rate, so it is reset after each.
        frozen = len(losses) < warmup
        if frozen:
            for prm in runner.alg.actor.parameters():
                prm.requires_grad_(False)
        try:
            out = update()
        finally:
            if frozen:
                for prm in runner.alg.actor.parameters():
                    prm.requires_grad_(True)
                runner.alg.learning_rate = lr0
                for g in runner.alg.optimizer.param_groups:
                    g["lr"] = lr0
        losses.append({k: float(v) for k, v in out.items()} | {"actor_frozen": float(frozen)})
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
        "critic_warmup": warmup,
        "decimation": env.cfg.decimation,
        "table61_share": env.cfg.table61_share,
        "rough_share": env.cfg.rough_share,
        "reward": asdict(env.cfg.weights),
        "std": {"init": rcfg["actor"]["distribution_cfg"]["init_std"], "min": cfg.min_std},
        "wall_s": round(wall, 1),
    }
    if world > 1:
        (cfg.out / f"rank{rank}_params.sha256").write_text(_params_sha256(runner.alg.actor) + "\n")
    summary = {"losses": losses, "sha256": None, "wall_s": wall, "env_steps": env.steps, "rank": rank}
    if rank == 0:
        pol = to_numpy_policy(
            runner.alg.actor.mlp.cpu(), shell, {**shell.meta, "ppo": {**meta, "world": world}}
        )
        summary["sha256"] = pol.save(cfg.out / "policy.npz")
        runner.export_policy_to_jit(str(cfg.out))
        (cfg.out / "curve.json").write_text(json.dumps(summary, indent=1))
    if world > 1 and torch.distributed.is_initialized():
        torch.distributed.destroy_process_group()
    summary["runner"] = runner
    summary["env"] = env
    return summary


def export_checkpoint(ckpt: Path) -> tuple[Path, str]:
    """An rsl_rl checkpoint's actor as a numpy policy file beside it (``policy_N.npz``),
    with the normaliser of the run's ``init_policy.npz``; returns (path, sha256)."""
    from lta_control.training.torch_policy import make_mlp, to_numpy_policy

    init = ckpt.parent / "init_policy.npz"
    if not init.is_file():
        raise FileNotFoundError(f"{init}: missing (the run's start policy, written by train)")
    shell = MlpPolicy.load(init)
    state = torch.load(ckpt, map_location="cpu", weights_only=False)
    net = make_mlp(shell.obs_dim, shell.act_dim)
    net.load_state_dict({k[4:]: v for k, v in state["actor_state_dict"].items() if k.startswith("mlp.")})
    it = int(state.get("iter", ckpt.stem.split("_")[-1]))
    pol = to_numpy_policy(net, shell, {**shell.meta, "ppo_checkpoint": {"file": ckpt.name, "iteration": it}})
    out = ckpt.parent / f"policy_{it}.npz"
    return out, pol.save(out)
