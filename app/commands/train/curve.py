"""``lta-console train curve OUT.png RUN_DIR[:TAG] ...``: training curves as a PNG
(:func:`app.learning.curve_png.write_curves`)."""

from __future__ import annotations

import argparse
import sys

from app.commands.checks import output_file
from app.commands.specs import RUN_TAG

NAME = "curve"
HELP = (
    "draw training curves into a PNG, one panel per run: each run folder's TensorBoard scalar "
    "(default loss/val for clone runs, Train/mean_reward for ppo runs)"
)


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(NAME, help=HELP, description=HELP)
    p.add_argument("out", type=output_file(suffix=".png"), metavar="OUT.png", help="the PNG to write")
    p.add_argument("runs", type=RUN_TAG, nargs="+", metavar="RUN_DIR[:TAG]", help="a run folder, its scalar")


def run(args: argparse.Namespace) -> int:
    from app.learning.curve_png import write_curves

    try:
        write_curves(args.out, args.runs)
    except (OSError, ValueError) as exc:
        print(f"lta-console train curve: {exc}", file=sys.stderr)
        return 2
    return 0
