"""The replay report's account of what strategies could not do and how fast TS0 was obeyed.

Give-ups (a strategy that stopped trying and holds the robot, with its reason, e.g. TS3's
"CoM 22 of 50 mm inside the triangle after 3.0 s") are counted per strategy and per reason,
the reason's numbers masked (``#``) so that one cause counts as one. The TS0 latency is
the simulated time from a selection of TS0 (the operator's gesture after its debounce, or
a lost stream) to the robot's TS0 (a busy strategy first sets its foot down).
"""

from __future__ import annotations

import re

import numpy as np

_NUMBER = re.compile(r"-?\d+(\.\d+)?")


def reason_kind(reason: str) -> str:
    """A give-up reason with its numbers masked: "CoM # of # mm inside the triangle after # s"."""
    return _NUMBER.sub("#", reason)


def give_up_summary(events: list[tuple[float, str, str]]) -> dict:
    """``{"count", "by_strategy": {strategy: {reason kind: count}}, "events": [...]}`` of
    the controller's (t s, strategy, reason) give-ups."""
    by: dict[str, dict[str, int]] = {}
    for _, name, reason in events:
        kinds = by.setdefault(name, {})
        kind = reason_kind(reason)
        kinds[kind] = kinds.get(kind, 0) + 1
    return {
        "count": len(events),
        "by_strategy": {k: dict(sorted(v.items())) for k, v in sorted(by.items())},
        "events": [{"t": round(t, 3), "strategy": name, "reason": reason} for t, name, reason in events],
    }


def latency_summary(latencies: list[float]) -> dict:
    """``{"count", "median", "max", "values"}`` of TS0 latencies (s); None figures when there
    were none."""
    if not latencies:
        return {"count": 0, "median": None, "max": None, "values": []}
    a = np.asarray(latencies)
    return {
        "count": int(a.size),
        "median": round(float(np.median(a)), 4),
        "max": round(float(a.max()), 4),
        "values": [round(float(v), 4) for v in a],
    }
