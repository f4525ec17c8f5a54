"""``lta-console walk``: walk the robot headless (gait scheduler, estimator, metrics); a report."""

from __future__ import annotations

import argparse
import json
import sys

from app.commands.checks import DURATION_S, OUTPUT_FILE, SEED
from app.commands.common import add_link_flags, add_rerun, link_options, rerun_targets, write_report
from app.commands.specs import PROFILE, ROBOT
from robots import registry

NAME = "walk"


def add_parser(sub: argparse._SubParsersAction) -> None:
    from app.walk.run import GAIT_CHOICES
    from lta_control.gait.scheduler import TransitionMethod

    p = sub.add_parser("walk", help="walk the robot headless in MuJoCo (BGS + IK-WBC + estimator)")
    p.add_argument("--robot", type=ROBOT, default=registry.DEFAULT, help=f"one of {registry.names()}")
    p.add_argument(
        "--gait",
        default="trot",
        choices=GAIT_CHOICES,
        metavar="GAIT",
        help=f"one of {', '.join(GAIT_CHOICES)}",
    )
    p.add_argument(
        "--profile",
        type=PROFILE,
        default="ramp:0.5:0.25",
        help="ramp:VMAX:ACC (forward, m/s, m/s^2) or a CSV file with t,vx,vy,wz[,gait]",
    )
    p.add_argument("--duration", type=DURATION_S, default=10.0, help="simulated seconds")
    p.add_argument("--seed", type=SEED, default=0, help="friction, sensor noise and start-pose seed")
    p.add_argument(
        "--method",
        default="bio",
        choices=[m.value for m in TransitionMethod],
        metavar="METHOD",
        help="gait transition: hard | linear | bio (Ch. 4) | arbitrary (Ch. 5)",
    )
    p.add_argument(
        "--state",
        dest="state_source",
        default="estimator",
        choices=("estimator", "truth"),
        help="what the controller sees: the state estimator (default) or the simulator's state",
    )
    p.add_argument("--report", type=OUTPUT_FILE, help="write the report JSON here")
    p.add_argument(
        "--locomotion",
        default="kinematic",
        choices=("kinematic", "lta-m"),
        help="legs: the model-based kinematic walker (default: measures better, see notes) or π_LM",
    )
    add_rerun(p)
    add_link_flags(p)


def run(args: argparse.Namespace) -> int:
    from app.walk.run import WalkConfig, WalkError, check, run_walk
    from app.walk.velocity_profile import ProfileError, parse
    from lta_control.errors import LtaError

    cfg = WalkConfig(
        robot=args.robot,
        gait=args.gait,
        duration_s=args.duration,
        seed=args.seed,
        method=args.method,
        state_source=args.state_source,
        rerun=rerun_targets(args, "walk"),
        backend=args.backend,
        link=link_options(args),
    )
    try:
        check(cfg)
        if args.locomotion == "lta-m":
            from app.walk.lta_m import run_lta_m_walk

            report = run_lta_m_walk(cfg, parse(args.profile, args.duration))
        else:
            report = run_walk(cfg, parse(args.profile, args.duration))
    except (ProfileError, WalkError, KeyError, LtaError) as exc:
        print(f"lta-console walk: {exc}", file=sys.stderr)
        return 2
    if args.report:
        write_report(args.report, report)
    print(json.dumps(report, indent=2, default=float))
    return 0
