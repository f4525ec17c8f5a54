"""``lta-console train card POLICY.npz CARD.json``: a policy's model card
(:func:`app.learning.model_card.write_card`)."""

from __future__ import annotations

import argparse
import sys

from app.commands.checks import EXISTING_FILE, OUTPUT_FILE

NAME = "card"
HELP = (
    "write the model card CARD.json of a policy .npz: its sha256, sizes and metadata, the "
    "commands that made it, summaries of its training curves, its evaluations"
)


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(NAME, help=HELP, description=HELP)
    p.add_argument("policy", type=EXISTING_FILE, metavar="POLICY.npz", help="the policy file")
    p.add_argument("card", type=OUTPUT_FILE, metavar="CARD.json", help="the card to write")
    p.add_argument(
        "--command", dest="commands", action="append", default=[], help="a command that made it (repeatable)"
    )
    p.add_argument("--curve", type=EXISTING_FILE, action="append", default=[],
                   help="bc_curve.json or curve.json (repeatable)")  # fmt: skip
    p.add_argument("--eval", type=EXISTING_FILE, action="append", default=[],
                   help="an evaluate --report JSON (repeatable)")  # fmt: skip
    p.add_argument("--note", default="", help="free text")


def run(args: argparse.Namespace) -> int:
    import json

    from app.learning.model_card import write_card

    try:
        write_card(args.policy, args.card, args.commands, args.curve, args.eval, args.note)
    except (OSError, KeyError, ValueError, json.JSONDecodeError) as exc:
        print(f"lta-console train card: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {args.card}")
    return 0
