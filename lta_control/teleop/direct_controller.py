"""The thesis' Fig. 3.5 baseline ("direct"): end-effector-only IK, no whole-body control.

The commanded limb's joints alone move: the arm in TS1, the TS3 foot's own leg (no CoM
shift first), every joint in TS5; base and legs are otherwise frozen, and there are no
whole-body tasks, halts or CoM polygon (:class:`~lta_control.teleop.ik_problem.DirectIkProblem`
keeps only a strategy's ``limb`` tasks). Base strategies (TS2) and locomotion (TS4) are
impossible without the WBC: they hold, as TS0 does, under their own name. Joint limits
stay enforced. ``lta-console replay --controller direct``; on the sample clip it falls
when TS3a lifts a foot.
"""

from __future__ import annotations

from lta_control.teleop.controller import TeleopController
from lta_control.teleop.ik_problem import DirectIkProblem, IkProblem
from lta_control.teleop.strategies import TS3_FOOT, Strategy, make_strategy
from lta_control.teleop.strategy_id import StrategyId


class DirectController(TeleopController):
    """TeleopController with the whole-body parts taken out (see the module docstring)."""

    wbc = False
    problem_class: type[IkProblem] = DirectIkProblem

    def _make(self, name: StrategyId | str) -> Strategy:
        sid = StrategyId(name)
        if sid.family in ("TS2", "TS4"):
            held = make_strategy(self, StrategyId.TS0)  # impossible without whole-body control
            held.name = sid
            return held
        return make_strategy(self, sid)

    def _before_enter(self, s: Strategy) -> None:
        self.ik.clear()

    def _after_enter(self, s: Strategy) -> None:
        """Only the joints of the commanded limb may move."""
        f = self.frames
        free: list[int] = []
        if s.name.family == "TS1":
            free = list(f.arm_iv)
        elif s.name.family == "TS3":
            free = list(f.leg_iv[TS3_FOOT[s.name]])
        elif s.name is StrategyId.TS5:
            free = list(range(6, self.kin.nv))
        locked = [i for i in range(self.kin.nv) if i not in free]
        self.ik.lock(locked)
