"""``lta-console dataset check|replay``: validate a recorded dataset, or replay an episode's
actions in the simulator against its recorded states."""

from __future__ import annotations

import argparse
import json
import sys

from app.commands.checks import EXISTING_DIR, INDEX, OUTPUT_FILE

NAME = "dataset"


def add_parser(sub: argparse._SubParsersAction) -> None:
    d = sub.add_parser("dataset", help="check or replay a recorded dataset")
    dsub = d.add_subparsers(dest="dataset_command", required=True)
    c = dsub.add_parser(
        "check", help="validate layout, schema, counts, stats and videos; remove a partial episode"
    )
    c.add_argument("root", type=EXISTING_DIR, help="the dataset's folder (lta-console record --root)")
    p = dsub.add_parser(
        "replay", help="replay an episode's actions in the simulator against its recorded states"
    )
    p.add_argument("root", type=EXISTING_DIR, help="the dataset's folder")
    p.add_argument("--episode", type=INDEX, default=0, help="the episode's index (default 0)")
    p.add_argument("--report", type=OUTPUT_FILE, help="write the report JSON here")


def run(args: argparse.Namespace) -> int:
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
