"""``lta-console robot-sim``: the MuJoCo robot in real time as its own process behind Zenoh
(what ``--backend zenoh`` drives; the template of a real robot's bridge)."""

from __future__ import annotations

import argparse
import sys

from app.commands.checks import MILLISECONDS, PORT_OR_FREE, RATE_HZ, TIME_SCALE, existing_file
from app.commands.common import listen_problem
from app.commands.specs import ROBOT, ROBOT_ID, ZENOH_LISTEN
from robots import registry

NAME = "robot-sim"


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("robot-sim", help="the MuJoCo robot in real time behind Zenoh (the robot side)")
    p.add_argument("--robot", type=ROBOT, default=registry.DEFAULT, help=f"one of {registry.names()}")
    p.add_argument(
        "--robot-id", dest="robot_id", type=ROBOT_ID, help="key prefix lta/<robot_id>/ (default: --robot)"
    )
    p.add_argument(
        "--listen", action="append", type=ZENOH_LISTEN, default=[], help="Zenoh endpoint (tcp/127.0.0.1:7447)"
    )
    p.add_argument(
        "--zenoh-config", dest="zenoh_config", type=existing_file(str), help="Zenoh JSON5 configuration file"
    )
    p.add_argument(
        "--status-port",
        dest="status_port",
        type=PORT_OR_FREE,
        help="serve GET /state on 127.0.0.1:P (0: any free port, printed)",
    )
    p.add_argument(
        "--watchdog-ms", dest="watchdog_ms", type=MILLISECONDS, default=50.0, help="run -> damping after"
    )
    p.add_argument("--rate", type=RATE_HZ, default=1000.0, help="PD loop and state rate, Hz")
    p.add_argument("--time-scale", dest="time_scale", type=TIME_SCALE, default=1.0,
                   help="robot seconds per wall second, in (0, 1]: run slower than real time on a host "
                        "that cannot keep up (the console paces itself to match)")  # fmt: skip


def run(args: argparse.Namespace) -> int:
    from app.backends.zenoh_session import LinkConfigError
    from app.robot.robot_sim import RobotSimConfig, run_robot_sim

    if args.status_port is not None:
        why = listen_problem(RobotSimConfig.status_host, args.status_port)
        if why is not None:
            print(f"lta-console robot-sim: --status-port {args.status_port}: {why}", file=sys.stderr)
            return 2
    try:
        return run_robot_sim(
            RobotSimConfig(
                robot=args.robot,
                robot_id=args.robot_id,
                listen=tuple(args.listen) or ("tcp/127.0.0.1:7447",),
                zenoh_config=args.zenoh_config,
                status_port=args.status_port,
                watchdog_ms=args.watchdog_ms,
                rate_hz=args.rate,
                time_scale=args.time_scale,
            )
        )
    except (LinkConfigError, KeyError, ValueError) as exc:
        print(f"lta-console robot-sim: {exc}", file=sys.stderr)
        return 2
