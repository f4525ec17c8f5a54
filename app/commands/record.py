"""``lta-console record``: teleoperated episodes into a LeRobot v3.0 dataset, headless.

The recording itself is :mod:`app.dataset.record`.
"""

from __future__ import annotations

import argparse

from app.commands.checks import COUNT, DURATION_S, EXISTING_FILE, FPS, OUTPUT_DIR, TEXT
from app.commands.common import add_rerun, rerun_targets
from app.commands.specs import MOCAP, ROBOT
from robots import registry

NAME = "record"


def add_parser(sub: argparse._SubParsersAction) -> None:
    r = sub.add_parser("record", help="record teleoperated episodes into a LeRobot v3.0 dataset, headless")
    r.add_argument(
        "--mocap",
        required=True,
        type=MOCAP,
        help="replay:FILE.bvh | virtual | axis:HOST:PORT | axis-udp:[HOST:]PORT (live, real time)",
    )
    r.add_argument("--task", required=True, type=TEXT, help="the task, in words (LeRobot's task text)")
    r.add_argument("--episodes", type=COUNT, default=1, help="episodes to record")
    r.add_argument(
        "--episode-time-s", dest="episode_time_s", type=DURATION_S, required=True, help="seconds each"
    )
    r.add_argument("--root", type=OUTPUT_DIR, required=True, help="the dataset's folder")
    r.add_argument("--robot", type=ROBOT, default=registry.DEFAULT, help=f"one of {registry.names()}")
    r.add_argument("--fps", type=FPS, default=30, help="recording rate, frames per second (integer)")
    r.add_argument("--resume", action="store_true", help="add episodes to the dataset at --root")
    r.add_argument(
        "--calibration", type=EXISTING_FILE, help="operator calibration TOML (lta-console calibrate)"
    )
    add_rerun(r)


def run(args: argparse.Namespace) -> int:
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
        rerun=rerun_targets(args, "record"),
        calibration=args.calibration,
    )
    return main_record(cfg)
