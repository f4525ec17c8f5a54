"""``lta-console``: command-line entry point.

Subcommands (one module each in :mod:`app.commands`):
    replay FILE.bvh   drive the simulated robot from a recorded clip, headless, print/write a report
    robots            list the robots in the registry
    walk              walk the simulated robot headless (gait scheduler, estimator, metrics)
    record            record teleoperated episodes into a LeRobot v3.0 dataset, headless
    dataset           check a dataset, or replay an episode's actions
    serve             start the operator console: MuJoCo in real time, browser UI, prints the URL
    calibrate         record an operator's open hands and fists, write a calibration TOML
    mocap-serve       stream a BVH file like the Axis software (TCP server / UDP sender)
    robot-sim         the MuJoCo robot as its own process behind Zenoh (what --backend zenoh drives)
    train STEP        π_LM's training steps: imitate, clone, ppo, export, card, curve
    evaluate          run a thesis Table 6.1 experiment (LTA-M) and report its errors

A bad value stops at the flag that takes it ("lta-console X: error: --flag VALUE: why",
exit status 2). `lta-console X --help` says what each subcommand reads and writes.
"""

from __future__ import annotations

import argparse
import sys

from app.commands import (
    calibrate,
    dataset,
    evaluate,
    mocap_serve,
    record,
    replay,
    robot_sim,
    robots,
    serve,
    train,
    walk,
)
from app.commands.checks import CliParser

#: Subcommand modules (``NAME``, ``add_parser(sub)``, ``run(args)``), in ``--help`` order.
COMMANDS = (replay, walk, train, evaluate, calibrate, mocap_serve, robot_sim, robots, serve, record, dataset)


def build_parser() -> argparse.ArgumentParser:
    """The ``lta-console`` parser with every subcommand's (a :class:`CliParser` each)."""
    parser = CliParser(
        prog="lta-console", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    sub = parser.add_subparsers(dest="command", required=True)
    for module in COMMANDS:
        module.add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run ``lta-console ARGV``; the exit status (2: a bad or missing argument, said on
    stderr; 0 after ``--help``)."""
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:  # argparse's --help (0) or its error (2)
        return exc.code if isinstance(exc.code, int) else 2
    handlers = {module.NAME: module.run for module in COMMANDS}
    return handlers[args.command](args)


if __name__ == "__main__":
    sys.exit(main())
