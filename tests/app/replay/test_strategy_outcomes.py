"""The replay report's give-up and TS0-latency summaries."""

from __future__ import annotations

from app.replay.strategy_outcomes import give_up_summary, latency_summary, reason_kind


def test_one_cause_counts_as_one_reason_whatever_its_numbers() -> None:
    events = [
        (3.0, "TS3a", "CoM 22 of 50 mm inside the triangle after 3.0 s"),
        (9.5, "TS3a", "CoM 31 of 50 mm inside the triangle after 3.4 s"),
        (12.0, "TS2b", "automatic step not taken: no foot can lift"),
    ]
    s = give_up_summary(events)
    assert s["count"] == 3
    assert s["by_strategy"] == {
        "TS2b": {"automatic step not taken: no foot can lift": 1},
        "TS3a": {"CoM # of # mm inside the triangle after # s": 2},
    }
    assert s["events"][1] == {"t": 9.5, "strategy": "TS3a", "reason": events[1][2]}
    assert reason_kind("base -18 mm short") == "base # mm short"


def test_latency_summary() -> None:
    assert latency_summary([]) == {"count": 0, "median": None, "max": None, "values": []}
    s = latency_summary([0.0, 0.6, 0.25])
    assert s["count"] == 3 and s["median"] == 0.25 and s["max"] == 0.6
