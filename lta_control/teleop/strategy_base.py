"""The strategy base class, the task masks and what each strategy locks (Table 3.1)."""

from __future__ import annotations

import numpy as np

from lta_control.teleop.problem import NO_UPDATE, Problem, StrategyUpdate
from lta_control.teleop.strategy_context import StrategyContext
from lta_control.teleop.strategy_id import StrategyId
from lta_control.types import HandPose
from lta_control.wbc.tasks import FrameTask

POS = np.array([1, 1, 1, 0, 0, 0], dtype=bool)
ORI = np.array([0, 0, 0, 1, 1, 1], dtype=bool)
ALL = np.ones(6, dtype=bool)

#: What each strategy locks, for UIs and reports.
LOCKS: dict[StrategyId, str] = {
    StrategyId.TS0: "nothing sent: robot holds its last command",
    StrategyId.TS1A: "feet (position); EE follows hand pose",
    StrategyId.TS1B: "feet; EE position held, orientation follows hand",
    StrategyId.TS1C: "feet; EE orientation held, position follows hand",
    StrategyId.TS2A: "feet, EE position (world); base follows hand",
    StrategyId.TS2B: "feet, EE pose (world); base follows hand; automatic stepping",
    StrategyId.TS3A: "other feet, EE pose (world); FR foot follows hand",
    StrategyId.TS3B: "other feet, EE pose (world); FL foot follows hand",
    StrategyId.TS3C: "other feet, EE pose (world); RR foot follows hand",
    StrategyId.TS3D: "other feet, EE pose (world); RL foot follows hand",
    StrategyId.TS4: "EE position locally to base; static crawl from hand offset",
    StrategyId.TS5: "feet; all joints return home",
}

#: The foot each single-foot strategy moves.
TS3_FOOT = {StrategyId.TS3A: "FR", StrategyId.TS3B: "FL", StrategyId.TS3C: "RR", StrategyId.TS3D: "RL"}


def base_hold_task(c: StrategyContext, weight: float, mask: np.ndarray = ALL) -> FrameTask:
    """Hold the base where it is now (``weight`` on the DoFs of ``mask``), gain ``base_gain``."""
    return FrameTask(c.kin, c.desc.base_frame, weight * mask, c.config.base_gain, name="base_hold")


def ee_hold_task(c: StrategyContext, weight: float, mask: np.ndarray = ALL) -> FrameTask:
    """Hold the EE where it is now (``weight`` on the DoFs of ``mask``), gain ``ee_gain``."""
    return FrameTask(c.kin, c.desc.ee_frame, weight * mask, c.config.ee_gain, name="ee_hold")


class Strategy:
    """One Table 3.1 strategy: returns its IK problem on entry (``enter``; None keeps the
    current one), moves its targets each tick (``update``, which returns what the controller
    must apply), and may need ticks to finish (``busy``). It reads the controller only
    through :class:`StrategyContext` and changes it only through what it returns."""

    name: StrategyId = StrategyId.TS0
    #: solve the QP this tick? TS0 sends no reference: the IK state is frozen.
    solves = True

    def __init__(self, ctl: StrategyContext, name: StrategyId | str) -> None:
        self.ctl = ctl
        self.name = StrategyId(name)
        self.finishing = False
        #: what the strategy is waiting on now, for the operator ("" while it is not waiting),
        #: e.g. "CoM 22 of 50 mm inside the triangle"
        self.waiting = ""
        #: why it stopped trying (the robot holds), once it has given up; None while it tries
        self.gave_up: str | None = None

    def enter(self, hand: HandPose | None) -> Problem | None:
        return None

    def update(self, hand: HandPose | None) -> StrategyUpdate:
        return NO_UPDATE

    @property
    def busy(self) -> bool:
        return False

    def finish(self) -> StrategyUpdate:
        """Called instead of update() once a switch is requested, until busy is False."""
        self.finishing = True
        return self.update(None)
