"""``lta-console``: command-line entry point.

Subcommands:
    replay FILE.bvh   drive the simulated robot from a recorded clip, headless, print/write a report
    robots            list the robots in the registry
    serve             start the operator console (until it lands: headless replay of the sample clip)
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from robots import registry

SAMPLE_CLIP = Path(__file__).resolve().parents[1] / "recordings" / "sample_all_strategies.bvh"


def _replay_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("replay", help="replay a BVH clip headless through the controller and MuJoCo")
    p.add_argument("clip", type=Path, help="BVH file (Perception Neuron / Axis Studio or any BVH with hips)")
    p.add_argument("--robot", default=registry.DEFAULT, help=f"one of {registry.names()}")
    p.add_argument(
        "--headless", action="store_true", help="no viewer (the replay is always headless for now)"
    )
    p.add_argument("--speed", type=float, default=1.0, help="mocap seconds per simulated second")
    p.add_argument("--report", type=Path, help="write the report JSON here")
    p.add_argument("--trace", type=Path, help="write one CSV row per controller tick here")
    p.add_argument("--mirror", action="store_true", help="the LEFT hand is the control hand")
    p.add_argument(
        "--duration", type=float, help="stop after this many simulated seconds (default: clip + 1 s)"
    )
    p.add_argument(
        "--controller",
        choices=("wbc", "direct"),
        default="wbc",
        help="wbc: thesis IK-WBC; direct: EE-only IK baseline (thesis Fig. 3.5)",
    )


def _print_summary(report: dict) -> None:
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
    )
    brief = {k: report[k] for k in keys if k in report}
    brief["strategies"] = " -> ".join(s["name"] for s in report["strategies"])
    print(json.dumps(brief, indent=2, default=float))


def cmd_replay(args: argparse.Namespace) -> int:
    from app.replay import ReplayConfig, ReplayError, run_replay
    from mocap_adapters.bvh import BvhError

    if not args.clip.is_file():
        print(f"lta-console replay: {args.clip}: no such file", file=sys.stderr)
        return 2
    try:
        report = run_replay(
            ReplayConfig(
                clip=args.clip,
                robot=args.robot,
                speed=args.speed,
                controller=args.controller,
                mirror=args.mirror,
                trace=args.trace,
                duration_s=args.duration,
            )
        )
    except (ReplayError, BvhError, KeyError) as exc:
        print(f"lta-console replay: {exc}", file=sys.stderr)
        return 2
    if args.report:
        args.report.parent.mkdir(parents=True, exist_ok=True)
        args.report.write_text(json.dumps(report, indent=2, default=float))
    _print_summary(report)
    return 0


def cmd_robots(args: argparse.Namespace) -> int:
    for line in registry.summaries():
        print(line)
    return 0


def cmd_serve(args: argparse.Namespace) -> int:
    # The browser console is issue "Operator console"; until then serve runs the headless
    # replay of the shipped sample clip and prints its report.
    print("lta-console serve: the browser console is not built yet; replaying the sample clip headless.")
    args.clip, args.report, args.trace, args.mirror, args.controller = SAMPLE_CLIP, None, None, False, "wbc"
    args.duration = None
    return cmd_replay(args)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="lta-console", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    sub = parser.add_subparsers(dest="command", required=True)
    _replay_parser(sub)
    sub.add_parser("robots", help="list the robots in the registry")
    s = sub.add_parser("serve", help="start the operator console")
    s.add_argument("--robot", default=registry.DEFAULT, help=f"one of {registry.names()}")
    s.add_argument("--speed", type=float, default=1.0)
    args = parser.parse_args(argv)
    handler = {"replay": cmd_replay, "robots": cmd_robots, "serve": cmd_serve}[args.command]
    return handler(args)


if __name__ == "__main__":
    sys.exit(main())
