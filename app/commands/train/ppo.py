"""``lta-console train ppo``: PPO fine-tuning of π_LM with rsl_rl (:func:`app.learning.train.train`)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from app.commands.checks import COUNT, EXISTING_FILE, FRACTION, OUTPUT_DIR, SEED, STD, integer
from app.commands.specs import REWARD, TRAIN_INIT

NAME = "ppo"
HELP = (
    "PPO with rsl_rl from a behaviour-cloning warm start (or from scratch); writes under --out "
    "TensorBoard logs, checkpoints model_N.pt, policy.npz, policy.pt and curve.json"
)


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(NAME, help=HELP, description=HELP)
    p.add_argument("--policy", default="lta-m", choices=("lta-m",), help="the policy to train (only lta-m)")
    p.add_argument("--init", type=TRAIN_INIT, default="bc", help="bc | scratch | PATH to a policy .npz")
    p.add_argument("--iterations", type=COUNT, default=10, help="PPO iterations (default 10)")
    p.add_argument("--envs", type=COUNT, default=16, help="parallel environments (per rank)")
    p.add_argument("--steps", type=COUNT, default=400, help="steps per env per iteration (Table 5.2: 400)")
    p.add_argument("--seed", type=SEED, default=0, help="layers, environments (seed + rank)")
    p.add_argument("--out", type=OUTPUT_DIR, default=Path("out/runs/lta_m"), help="the run's folder")
    p.add_argument("--resume", action="store_true", help="continue from the newest model_N.pt in --out")
    p.add_argument(
        "--critic-warmup",
        type=integer(0, None, "PPO updates"),
        default=None,
        help="first N PPO updates fit the critic only (default: 20 for a warm-started actor, 0 from scratch)",
    )
    p.add_argument(
        "--device",
        default="cpu",
        choices=("cpu", "cuda"),
        help="under torchrun: one rank per CPU process or GPU",
    )
    p.add_argument(
        "--table61-share",
        type=FRACTION,
        default=0.0,
        help="fraction of episodes on Table 6.1's schedule (gait cycle, p_cmd sinusoids); default 0",
    )
    p.add_argument(
        "--rough-share",
        type=FRACTION,
        default=0.0,
        help="fraction of episodes on fractal terrain (unseen seeds, Table 6.1's height ratio); default 0",
    )
    p.add_argument(
        "--reward",
        action="append",
        type=REWARD,
        metavar="NAME=VALUE",
        help="a RewardWeights field (lta_control/training/reward.py), e.g. sigma_z=0.05 (repeatable)",
    )
    p.add_argument(
        "--init-std",
        type=STD,
        default=None,
        help="the policy's initial action std, normalised units (default: 0.25 fine-tuning, 1 from scratch)",
    )
    p.add_argument("--min-std", type=STD, default=0.2, help="the policy's action std floor (Table 5.2: 0.2)")
    p.add_argument(
        "--bc-data", type=EXISTING_FILE, nargs="*", help="imitation data .npz (lta-console train imitate)"
    )


def run(args: argparse.Namespace) -> int:
    from app.learning.train import TrainConfig, parse_reward, train
    from lta_control.training.ppo_config import ppo_config

    try:
        reward = parse_reward(args.reward)  # each checked already; together here
        ppo_config(init_std=args.init_std, min_std=args.min_std)  # validates the pair
    except ValueError as exc:
        print(f"lta-console train ppo: {exc}", file=sys.stderr)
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
            device=args.device,
            critic_warmup=args.critic_warmup,
            table61_share=args.table61_share,
            rough_share=args.rough_share,
            reward=reward,
            init_std=args.init_std,
            min_std=args.min_std,
        )
    )
    print(json.dumps({k: v for k, v in s.items() if k in ("sha256", "wall_s", "env_steps")}, indent=1))
    return 0
