"""``lta-console train``: train π_LM (behaviour cloning warm start + PPO with rsl_rl).

The training itself is :mod:`app.learning.train`.

The heavy imports (torch, rsl_rl, the rollout) wait until the command runs.
"""

from __future__ import annotations

import argparse
from pathlib import Path

NAME = "train"


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("train", help="train π_LM (behaviour cloning warm start + PPO with rsl_rl)")
    p.add_argument("--policy", default="lta-m")
    p.add_argument("--init", default="bc", help="bc | scratch | PATH to a policy .npz")
    p.add_argument("--iterations", type=int, default=10)
    p.add_argument("--envs", type=int, default=16)
    p.add_argument("--steps", type=int, default=400, help="steps per env per iteration (Table 5.2: 400)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, default=Path("out/runs/lta_m"))
    p.add_argument("--resume", action="store_true")
    p.add_argument(
        "--critic-warmup",
        type=int,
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
        type=float,
        default=0.0,
        help="fraction of episodes on Table 6.1's schedule (gait cycle, p_cmd sinusoids); default 0",
    )
    p.add_argument(
        "--rough-share",
        type=float,
        default=0.0,
        help="fraction of episodes on fractal terrain (unseen seeds, Table 6.1's height ratio); default 0",
    )
    p.add_argument(
        "--reward",
        action="append",
        metavar="NAME=VALUE",
        help="a RewardWeights field (lta_control/training/reward.py), e.g. sigma_z=0.05 (repeatable)",
    )
    p.add_argument(
        "--export",
        type=Path,
        default=None,
        metavar="RUN/model_N.pt",
        help="write that checkpoint's actor as RUN/policy_N.npz and exit (no training)",
    )
    p.add_argument(
        "--init-std",
        type=float,
        default=None,
        help="the policy's initial action std, normalised units (default: 0.25 fine-tuning, 1 from scratch)",
    )
    p.add_argument(
        "--min-std", type=float, default=0.2, help="the policy's action std floor (Table 5.2: 0.2)"
    )
    p.add_argument("--bc-data", type=Path, nargs="*", help="imitation data .npz (app.learning.imitation)")


def run(args: argparse.Namespace) -> int:
    from app.learning.train import cmd_train

    return cmd_train(args)
