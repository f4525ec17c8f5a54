"""The single-foot strategy's state machine: its transition table is the whole story."""

from __future__ import annotations

import pytest

from lta_control.errors import LtaError
from lta_control.teleop.single_foot import TRANSITIONS, Foot, Phase
from lta_control.teleop.strategy_id import StrategyId


def test_every_phase_has_an_entry_and_done_is_reachable_from_each():
    assert set(TRANSITIONS) == set(Phase)
    for start in Phase:
        seen, todo = {start}, [start]
        while todo:
            for nxt in TRANSITIONS[todo.pop()]:
                if nxt not in seen:
                    seen.add(nxt)
                    todo.append(nxt)
        assert Phase.DONE in seen, start


def test_a_transition_outside_the_table_raises_naming_both_phases():
    foot = Foot.__new__(Foot)  # the state machine alone, no controller
    foot.name, foot.phase, foot.t_phase = StrategyId.TS3A, Phase.SHIFT, 0.3
    with pytest.raises(LtaError, match="shift -> teleop"):
        foot._go(Phase.TELEOP)
    foot._go(Phase.LIFT)
    assert foot.phase is Phase.LIFT and foot.t_phase == 0.0
