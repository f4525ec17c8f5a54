"""Compare two report JSONs (``replay`` or ``walk``) field by field, timings apart.

    python bench/report_diff.py OLD.json NEW.json [--rel 0.01]

Prints every differing leaf with both values. Timing fields (``tick_us``, ``qp_solve_us``,
``realtime_factor``, ``deadline_misses``: the host's speed, not the arithmetic) are listed
separately and never fail the comparison. Exit 0 when every other leaf is equal (with
``--rel R``: equal within a relative R), 1 otherwise. Used to show that a restructuring
left the reports alone.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

TIMING = ("tick_us", "qp_solve_us", "realtime_factor", "deadline_misses")


def leaves(d: object, path: str = "") -> dict[str, object]:
    if isinstance(d, dict):
        return {k: v for key, val in d.items() for k, v in leaves(val, f"{path}/{key}").items()}
    if isinstance(d, list):
        return {k: v for i, val in enumerate(d) for k, v in leaves(val, f"{path}[{i}]").items()}
    return {path: d}


def _close(a: object, b: object, rel: float) -> bool:
    if a == b:
        return True
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    if isinstance(a, float) and isinstance(b, float) and rel > 0:
        return math.isclose(a, b, rel_tol=rel)
    return False


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("old", type=Path)
    ap.add_argument("new", type=Path)
    ap.add_argument("--rel", type=float, default=0.0, help="relative tolerance for floats (0: exact)")
    args = ap.parse_args(argv)
    a, b = leaves(json.loads(args.old.read_text())), leaves(json.loads(args.new.read_text()))
    differ, timing = [], []
    for k in sorted(set(a) | set(b)):
        if _close(a.get(k), b.get(k), args.rel):
            continue
        (timing if any(f"/{t}" in k for t in TIMING) else differ).append(k)
    for k in differ:
        print(f"DIFF   {k}: {a.get(k)!r} -> {b.get(k)!r}")
    for k in timing:
        print(f"timing {k}: {a.get(k)!r} -> {b.get(k)!r}")
    print(f"{args.old.name}: {len(a)} fields, {len(differ)} differ, {len(timing)} timing fields moved")
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())
