"""``lta-console robots``: list the robots in the registry."""

from __future__ import annotations

import argparse

from robots import registry

NAME = "robots"


def add_parser(sub: argparse._SubParsersAction) -> None:
    sub.add_parser("robots", help="list the robots in the registry")


def run(args: argparse.Namespace) -> int:
    for line in registry.summaries():
        print(line)
    return 0
