"""``lta-console evaluate``: a thesis Table 6.1 experiment (LTA-M) and its errors.

The experiment itself is :mod:`app.learning.evaluate`.

The heavy imports (torch, rsl_rl, the rollout) wait until the command runs.
"""

from __future__ import annotations

import argparse

from app.commands.checks import EXISTING_FILE, FINITE, NON_NEGATIVE, OUTPUT_FILE, SEED
from app.commands.specs import GAIT, ROBOT
from robots import registry

NAME = "evaluate"


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("evaluate", help="run a thesis Table 6.1 experiment (LTA-M) and report its errors")
    p.add_argument("--experiment", required=True, choices=("constant", "sinusoidal"))
    p.add_argument("--terrain", default="flat", choices=("flat", "rough"))
    p.add_argument("--locomotion", default="lta-m", choices=("lta-m", "kinematic"))
    p.add_argument("--robot", type=ROBOT, default=registry.DEFAULT, help=f"one of {registry.names()}")
    p.add_argument("--seed", type=SEED, default=0)
    p.add_argument("--policy", type=EXISTING_FILE, help="policy .npz (default: the shipped one)")
    p.add_argument(
        "--p-amp",
        type=NON_NEGATIVE,
        nargs=3,
        default=[0.3, 0.3, 0.6],  # app.learning.evaluate.P_AMP_THESIS (not imported here: heavy)
        metavar=("X", "Y", "Z"),
        help="p_cmd amplitudes about the nominal EE, m (default: §6.3.1 as written)",
    )
    p.add_argument(
        "--cycle",
        type=GAIT,
        nargs="+",
        metavar="GAIT",
        help="gait cycle, 2 s each after 1 s standing (default: trot run limp amble hop, §6.3.1)",
    )
    p.add_argument(
        "--p-shift",
        type=FINITE,
        default=0.0,
        metavar="S",
        help="read the p_cmd sinusoids S s later (default 0)",
    )
    p.add_argument("--report", type=OUTPUT_FILE, help="write the report JSON here")


def run(args: argparse.Namespace) -> int:
    from app.learning.evaluate import cmd_evaluate

    return cmd_evaluate(args)
