"""The console's line under the strategy name: what it waits on, or why it gave up."""

from __future__ import annotations

import dataclasses

import numpy as np

from app.serve.snapshot import Snapshot
from operator_ui.strategy_state import strategy_state


def _snap(**kw) -> Snapshot:
    fields = {f.name: None for f in dataclasses.fields(Snapshot)}
    fields |= {"strategy": "TS3a", "phase": "shift", "ee": np.zeros(3), "waiting": "", "gave_up": None}
    return dataclasses.replace(Snapshot(**fields), **kw)


def test_waiting_and_giving_up_are_shown() -> None:
    assert strategy_state(_snap()) == ""
    assert strategy_state(_snap(waiting="CoM 22 of 50 mm inside the triangle")).endswith(
        "waiting: CoM 22 of 50 mm inside the triangle"
    )
    line = strategy_state(_snap(waiting="x", gave_up="CoM 22 of 50 mm inside the triangle after 3.0 s"))
    assert (
        "gave up: CoM 22 of 50 mm inside the triangle after 3.0 s (holding)" in line and "waiting" not in line
    )
