"""The CLI's ``record`` and ``dataset check|replay`` subcommands (listed in ``app.cli``)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from app.commands.common import add_rerun, rerun_targets
from robots import registry

NAMES = ("record", "dataset")


def add_parser(sub: argparse._SubParsersAction) -> None:
    r = sub.add_parser("record", help="record teleoperated episodes into a LeRobot v3.0 dataset, headless")
    r.add_argument(
        "--mocap",
        required=True,
        help="replay:FILE.bvh | virtual | axis:HOST:PORT | axis-udp:[HOST:]PORT (live, real time)",
    )
    r.add_argument("--task", required=True, help="the task, in words (LeRobot's task text)")
    r.add_argument("--episodes", type=int, default=1, help="episodes to record")
    r.add_argument("--episode-time-s", dest="episode_time_s", type=float, required=True, help="seconds each")
    r.add_argument("--root", type=Path, required=True, help="the dataset's folder")
    r.add_argument("--robot", default=registry.DEFAULT, help=f"one of {registry.names()}")
    r.add_argument("--fps", type=int, default=30, help="recording rate, frames per second (integer)")
    r.add_argument("--resume", action="store_true", help="add episodes to the dataset at --root")
    r.add_argument("--calibration", type=Path, help="operator calibration TOML (lta-console calibrate)")
    add_rerun(r)
    d = sub.add_parser("dataset", help="check or replay a recorded dataset")
    dsub = d.add_subparsers(dest="dataset_command", required=True)
    c = dsub.add_parser(
        "check", help="validate layout, schema, counts, stats and videos; remove a partial episode"
    )
    c.add_argument("root", type=Path)
    p = dsub.add_parser(
        "replay", help="replay an episode's actions in the simulator against its recorded states"
    )
    p.add_argument("root", type=Path)
    p.add_argument("--episode", type=int, default=0)
    p.add_argument("--report", type=Path, help="write the report JSON here")


def run(args: argparse.Namespace) -> int:
    if args.command == "record":
        return cmd_record(args, rerun_targets(args, "record"))
    return cmd_dataset(args)


def cmd_record(args: argparse.Namespace, rerun: tuple) -> int:
    from app.dataset.record import RecordConfig, main_record

    cfg = RecordConfig(
        mocap=args.mocap,
        task=args.task,
        episodes=args.episodes,
        episode_time_s=args.episode_time_s,
        root=args.root,
        robot=args.robot,
        fps=args.fps,
        resume=args.resume,
        rerun=rerun,
        calibration=args.calibration,
    )
    return main_record(cfg)


def cmd_dataset(args: argparse.Namespace) -> int:
    from app.dataset.layout import DatasetError

    try:
        if args.dataset_command == "check":
            from app.dataset.check import check_dataset

            summary = check_dataset(args.root)
            for path in summary["removed"]:
                print(f"dataset check: removed a partial episode's file {path}")
            print(json.dumps(summary, indent=2))
            return 0
        from app.dataset.replay import replay_episode, write_report

        report = replay_episode(args.root, args.episode)
        if args.report:
            write_report(args.report, report)
        print(json.dumps(report, indent=2))
        return 0
    except (DatasetError, KeyError) as exc:
        print(f"lta-console dataset {args.dataset_command}: {exc}", file=sys.stderr)
        return 1
