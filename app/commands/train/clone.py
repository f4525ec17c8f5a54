"""``lta-console train clone``: behaviour cloning of π_LM on imitation data
(:func:`app.learning.behaviour_cloning.clone`)."""

from __future__ import annotations

import argparse
import json
import sys

from app.commands.checks import COUNT, EXISTING_FILE, OUTPUT_DIR, SEED

NAME = "clone"
HELP = (
    "behaviour cloning: fit π_LM to imitation data (--data, from train imitate); writes "
    "--out/policy.npz, --out/bc_curve.json and TensorBoard logs"
)


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(NAME, help=HELP, description=HELP)
    p.add_argument("--data", type=EXISTING_FILE, nargs="+", required=True, help="imitation data .npz files")
    p.add_argument("--out", type=OUTPUT_DIR, required=True, help="the run's folder")
    p.add_argument("--epochs", type=COUNT, default=30, help="passes over the data (default 30)")
    p.add_argument("--seed", type=SEED, default=0, help="initial layers and batch order")
    p.add_argument("--init", type=EXISTING_FILE, help="start from this policy (keeps its normaliser)")


def run(args: argparse.Namespace) -> int:
    from app.learning.behaviour_cloning import clone

    try:
        out = clone(
            args.data, args.out, args.epochs, args.seed, args.init, say=lambda s: print(s, flush=True)
        )
    except (OSError, KeyError, ValueError) as exc:  # not imitation data, or not a policy file
        print(f"lta-console train clone: {exc}", file=sys.stderr)
        return 2
    print(json.dumps(out))
    return 0
