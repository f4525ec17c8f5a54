"""``lta-console calibrate``: record an operator's open hands and fists; a calibration TOML."""

from __future__ import annotations

import argparse
import sys

from app.commands.checks import EXISTING_FILE, OUTPUT_FILE
from app.commands.specs import RECORDED_OR_LIVE_MOCAP, WINDOW

NAME = "calibrate"


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("calibrate", help="record open hands and fists, write an operator calibration TOML")
    p.add_argument(
        "--mocap",
        required=True,
        type=RECORDED_OR_LIVE_MOCAP,
        help="replay:FILE.bvh | axis:HOST:PORT | axis-udp:[HOST:]PORT (live: timed prompts, 3 s each)",
    )
    p.add_argument(
        "--open", dest="open_w", type=WINDOW, help="A:B seconds of the clip where both hands are open"
    )
    p.add_argument(
        "--fist", dest="fist_w", type=WINDOW, help="C:D seconds of the clip where both hands are fists"
    )
    p.add_argument("--out", type=OUTPUT_FILE, required=True, help="calibration TOML to write")
    p.add_argument(
        "--mocap-template",
        dest="mocap_template",
        type=EXISTING_FILE,
        help="live: the avatar's BVH hierarchy",
    )


def run(args: argparse.Namespace) -> int:
    from app.operator.calibrate import run, summary
    from app.operator.calibration import CalibrationError

    try:
        cal = run(args.mocap, args.open_w, args.fist_w, args.out, args.mocap_template)
    except CalibrationError as exc:
        print(f"lta-console calibrate: {exc}", file=sys.stderr)
        return 2
    print(summary(cal))
    print(f"wrote {args.out}")
    return 0
