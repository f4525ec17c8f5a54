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
    train             train π_LM (behaviour cloning warm start + PPO with rsl_rl)
    evaluate          run a thesis Table 6.1 experiment (LTA-M) and report its errors
"""

from __future__ import annotations

import argparse
import sys

from app.commands import calibrate, evaluate, mocap_serve, replay, robot_sim, robots, serve, train, walk
from app.commands import dataset as dataset_commands

#: Subcommand modules (``NAME`` or ``NAMES``, ``add_parser(sub)``, ``run(args)``), in ``--help`` order.
COMMANDS = (
    replay,
    walk,
    train,
    evaluate,
    calibrate,
    mocap_serve,
    robot_sim,
    robots,
    serve,
    dataset_commands,
)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="lta-console", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    sub = parser.add_subparsers(dest="command", required=True)
    handlers = {}
    for module in COMMANDS:
        module.add_parser(sub)
        for name in module.NAMES if hasattr(module, "NAMES") else (module.NAME,):
            handlers[name] = module.run
    args = parser.parse_args(argv)
    return handlers[args.command](args)


if __name__ == "__main__":
    sys.exit(main())
