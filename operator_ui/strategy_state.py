"""The line under the strategy's name in the console: what it waits on, or why it gave up."""

from __future__ import annotations

from app.serve.snapshot import Snapshot


def strategy_state(snap: Snapshot) -> str:
    """Markdown after the phase: " — waiting: CoM 22 of 50 mm inside the triangle", or
    " — gave up: … (holding)" in red; "" when the strategy neither waits nor gave up."""
    if snap.gave_up:
        return f" — <span style='color:#dc2626'>gave up: {snap.gave_up} (holding)</span>"
    if snap.waiting:
        return f" — waiting: {snap.waiting}"
    return ""
