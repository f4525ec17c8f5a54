"""``lta-console train STEP``: π_LM's training, one step a module.

``imitate`` (imitation data from the kinematic walker) → ``clone`` (behaviour cloning on
it) → ``ppo`` (PPO fine-tuning with rsl_rl) → ``export`` (a checkpoint's actor as a policy
file) → ``card`` (the shipped policy's model card); ``curve`` draws the training curves.
The work itself is in :mod:`app.learning`; its heavy imports (torch, rsl_rl, the rollout)
wait until a step runs.
"""

from __future__ import annotations

import argparse
import sys

from app.commands.train import card, clone, curve, export, imitate, ppo

NAME = "train"
#: The steps, in the order a policy is made (``--help`` order).
STEPS = (imitate, clone, ppo, export, card, curve)


def add_parser(sub: argparse._SubParsersAction) -> None:
    lines = "\n".join(f"  {step.NAME:<8} {step.HELP}" for step in STEPS)
    p = sub.add_parser(
        "train",
        help="π_LM's training steps: imitate, clone, ppo, export, card, curve",
        description=f"π_LM's training, one step at a time:\n{lines}",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    steps = p.add_subparsers(dest="step", metavar="STEP")
    for step in STEPS:
        step.add_parser(steps)


def run(args: argparse.Namespace) -> int:
    if args.step is None:
        print(
            "lta-console train: name a step (lta-console train STEP --help for its flags):", file=sys.stderr
        )
        for step in STEPS:
            print(f"  {step.NAME:<8} {step.HELP}", file=sys.stderr)
        return 2
    return {step.NAME: step for step in STEPS}[args.step].run(args)
