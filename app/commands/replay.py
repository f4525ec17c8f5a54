"""``lta-console replay FILE.bvh``: drive the robot from a recorded clip, headless; a report."""

from __future__ import annotations

import argparse
import json
import sys

from app.commands.checks import DURATION_S, EXISTING_FILE, OUTPUT_FILE, SPEED
from app.commands.common import add_link_flags, add_rerun, link_options, rerun_targets, write_report
from app.commands.specs import ROBOT
from robots import registry

NAME = "replay"


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("replay", help="replay a BVH clip headless through the controller and MuJoCo")
    p.add_argument(
        "clip", type=EXISTING_FILE, help="BVH file (Perception Neuron / Axis Studio or any BVH with hips)"
    )
    p.add_argument("--robot", type=ROBOT, default=registry.DEFAULT, help=f"one of {registry.names()}")
    p.add_argument(
        "--headless", action="store_true", help="no viewer (the replay is always headless for now)"
    )
    p.add_argument("--speed", type=SPEED, default=1.0, help="mocap seconds per simulated second")
    p.add_argument("--report", type=OUTPUT_FILE, help="write the report JSON here")
    p.add_argument("--trace", type=OUTPUT_FILE, help="write one CSV row per controller tick here")
    p.add_argument("--mirror", action="store_true", help="the LEFT hand is the control hand")
    p.add_argument(
        "--duration", type=DURATION_S, help="stop after this many simulated seconds (default: clip + 1 s)"
    )
    p.add_argument(
        "--calibration", type=EXISTING_FILE, help="operator calibration TOML (lta-console calibrate)"
    )
    p.add_argument(
        "--config",
        type=EXISTING_FILE,
        help="TOML whose [teleop] table sets TeleopConfig fields, as serve --config's "
        '(e.g. ts4_gait = "trot", ts4_locomotion = "lta-m"); its other keys are serve\'s',
    )
    p.add_argument(
        "--controller",
        choices=("wbc", "direct"),
        default="wbc",
        help="wbc: thesis IK-WBC; direct: EE-only IK baseline (thesis Fig. 3.5)",
    )
    add_rerun(p)
    add_link_flags(p)


def print_summary(report: dict) -> None:
    keys = (
        "robot",
        "controller",
        "fell",
        "joint_limit_violations",
        "ee_tracking_error_mm",
        "stance_foot_drift_mm",
        "halted_ee_drift_mm",
        "com_margin_mm",
        "auto_steps",
        "tick_us",
        "qp_solve_us",
        "deadline_misses",
        "realtime_factor",
        "mocap",
        "backend",
        "link",
        "paced",
    )
    brief = {k: report[k] for k in keys if k in report}
    brief["strategies"] = " -> ".join(s["name"] for s in report["strategies"])
    print(json.dumps(brief, indent=2, default=float))


def run(args: argparse.Namespace) -> int:
    from app.backends.registry import UnknownBackendError
    from app.commands.teleop_toml import load_teleop_toml
    from app.replay.run import ReplayConfig, ReplayError, run_replay
    from lta_control.errors import LtaError
    from lta_control.teleop.config import TeleopConfig
    from mocap_adapters.bvh import BvhError

    rerun = rerun_targets(args, "replay")
    try:
        teleop = TeleopConfig() if args.config is None else load_teleop_toml(args.config)
        report = run_replay(
            ReplayConfig(
                clip=args.clip,
                robot=args.robot,
                speed=args.speed,
                controller=args.controller,
                mirror=args.mirror,
                trace=args.trace,
                duration_s=args.duration,
                rerun=rerun,
                calibration=args.calibration,
                teleop=teleop,
                backend=args.backend,
                link=link_options(args),
            )
        )
    except (ReplayError, BvhError, KeyError, UnknownBackendError, LtaError) as exc:
        print(f"lta-console replay: {exc}", file=sys.stderr)
        return 2
    if args.report:
        write_report(args.report, report)
    print_summary(report)
    return 0
