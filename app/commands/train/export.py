"""``lta-console train export RUN/model_N.pt``: a PPO checkpoint's actor as a policy file
(:func:`app.learning.train.export_checkpoint`)."""

from __future__ import annotations

import argparse
import json
import sys

from app.commands.checks import EXISTING_FILE

NAME = "export"
HELP = (
    "write a PPO checkpoint's actor as RUN/policy_N.npz beside it, with the run's normaliser "
    "(to evaluate a run part-way)"
)


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(NAME, help=HELP, description=HELP)
    p.add_argument("checkpoint", type=EXISTING_FILE, metavar="RUN/model_N.pt", help="an rsl_rl checkpoint")


def run(args: argparse.Namespace) -> int:
    from app.learning.train import export_checkpoint

    try:
        path, sha = export_checkpoint(args.checkpoint)
    except (OSError, KeyError, RuntimeError, ValueError) as exc:
        print(f"lta-console train export {args.checkpoint}: {exc}", file=sys.stderr)
        return 2
    print(json.dumps({"policy": str(path), "sha256": sha}))
    return 0
