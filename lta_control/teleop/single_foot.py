"""TS3a-d, the single-foot strategy: a CoM shift, then one foot follows the hand.

The strategy is an explicit state machine over :class:`Phase`; :data:`TRANSITIONS` is
its whole transition table, and an illegal transition raises.
"""

from __future__ import annotations

from enum import StrEnum

import numpy as np

from lta_control.errors import LtaError
from lta_control.teleop.mapping import RelativePoseMap
from lta_control.teleop.problem import NO_UPDATE, Problem, StrategyUpdate
from lta_control.teleop.strategy_base import ALL, TS3_FOOT, Strategy, base_hold_task
from lta_control.types import HandPose
from lta_control.wbc.constraints import HaltConstraint
from lta_control.wbc.support_polygon import shift_target, signed_margin
from lta_control.wbc.tasks import ComTask, FrameTask


class Phase(StrEnum):
    SHIFT = "shift"  # CoM into the support triangle of the other three feet
    LIFT = "lift"  # the foot rises by foot_clearance
    TELEOP = "teleop"  # the foot follows the hand
    LOWER = "lower"  # the foot goes back down (and probes for the ground)
    RECENTER = "recenter"  # CoM back to the four-foot centroid
    DONE = "done"


TRANSITIONS: dict[Phase, frozenset[Phase]] = {
    Phase.SHIFT: frozenset({Phase.LIFT, Phase.DONE}),
    Phase.LIFT: frozenset({Phase.TELEOP}),
    Phase.TELEOP: frozenset({Phase.LOWER}),
    Phase.LOWER: frozenset({Phase.RECENTER}),
    Phase.RECENTER: frozenset({Phase.DONE}),
    Phase.DONE: frozenset(),
}


class Foot(Strategy):
    """TS3a-d: one foot follows the hand; CoM shifted into the new support triangle first.

    Phases (:class:`Phase`, transitions in :data:`TRANSITIONS`): shift (CoM task to the
    triangle centroid, 4 feet down) -> lift (foot up by ``foot_clearance``) -> teleop
    (foot = lifted anchor + μ Δhand) -> on exit: lower (foot straight down to the ground
    height it left) -> recenter (CoM back to the 4-foot centroid) -> done. Leaving
    during the shift goes straight to done (no foot was lifted).
    """

    def enter(self, hand: HandPose | None) -> Problem:
        c = self.ctl
        cfg = c.config
        self.foot = TS3_FOOT[self.name]
        self.others = tuple(k for k in c.all_feet if k != self.foot)
        self.phase = Phase.SHIFT
        self.t_phase = 0.0
        self.ground_z = c.kin.placement(c.frames.feet[self.foot]).translation[2]
        halt = HaltConstraint(c.kin, c.desc.ee_frame, ALL, name="halt:ee")
        hold = base_hold_task(c, cfg.w_base_hold, np.array([0, 0, 1, 1, 1, 1], dtype=bool))
        self.com_task = ComTask(c.kin, np.array([cfg.w_com, cfg.w_com, 0.0]), cfg.com_gain)
        self.com_from = c.kin.com[:2].copy()
        self.tri = c.support_points(self.others)
        # Goal in the IK CoM's terms, depth measured on the real support triangle.
        offset = c.kin.com[:2] - c.com_xy()
        self.com_goal = shift_target(c.com_xy(), self.tri, cfg.ts3_triangle_margin) + offset
        self.hand0 = hand
        self.map = RelativePoseMap(cfg.mu_position, cfg.mu_rotation)
        return Problem(stance=c.all_feet, tasks=(hold, self.com_task), constraints=(halt,), ee_halt=halt)

    def _go(self, phase: Phase) -> None:
        """Enter ``phase`` (its clock from 0); only the transitions of the table."""
        if phase not in TRANSITIONS[self.phase]:
            raise LtaError(f"{self.name}: no transition {self.phase} -> {phase}")
        self.phase, self.t_phase = phase, 0.0

    @property
    def busy(self) -> bool:
        return self.phase not in (Phase.SHIFT, Phase.DONE)

    def _smooth(self, duration: float) -> float:
        s = min(self.t_phase / duration, 1.0)
        return s * s * s * (10.0 + s * (-15.0 + 6.0 * s))  # minimum jerk

    def update(self, hand: HandPose | None) -> StrategyUpdate:
        c = self.ctl
        cfg = c.config
        self.t_phase += cfg.dt
        if self.phase is Phase.SHIFT:
            s = self._smooth(cfg.ts3_shift_s)
            self.com_task.target[:2] = (1 - s) * self.com_from + s * self.com_goal
            self.tri = c.support_points(self.others)
            inside = signed_margin(c.com_xy(), self.tri) > cfg.ts3_triangle_margin - 0.01
            if self.finishing:
                self._go(Phase.DONE)
            elif not c.wbc or (
                s >= 1.0 and inside and c.body_settled()
            ):  # the baseline has no CoM shift: the foot lifts at once (Fig. 3.5)
                return self._lift(hand)
        elif self.phase is Phase.LIFT:
            s = self._smooth(cfg.ts3_lift_s)
            p = self.p_ground + np.array([0.0, 0.0, cfg.foot_clearance * s])
            self.foot_task.set_target(p, np.eye(3))
            if s >= 1.0:
                self._go(Phase.TELEOP)
                if hand is not None:
                    self.map.anchor(hand, p, np.eye(3), c.kin.placement(c.frames.base).rotation)
                self.p_lifted = p
        elif self.phase is Phase.TELEOP:
            if self.finishing:
                self._lower()
            elif hand is not None:
                if not self.map.anchored:
                    self.map.anchor(hand, self.p_lifted, np.eye(3), c.kin.placement(c.frames.base).rotation)
                p, _ = self.map.target(hand)
                d = p - self.p_lifted
                n = float(np.linalg.norm(d))
                if n > cfg.ts3_max_offset:
                    p = self.p_lifted + d * (cfg.ts3_max_offset / n)
                p[2] = max(p[2], self.ground_z + 0.01)
                self.foot_task.set_target(p, np.eye(3))
        elif self.phase is Phase.LOWER:
            s = self._smooth(cfg.ts3_lower_s)
            p = self.p_from.copy()
            p[2] = (1 - s) * self.p_from[2] + s * self.ground_z
            if s >= 1.0 and not c.foot_in_contact(self.foot) and self.probe < cfg.crawl.probe_depth:
                self.probe += cfg.crawl.probe_speed * cfg.dt  # not down yet: keep searching for the ground
                p[2] -= self.probe
                self.foot_task.set_target(p, np.eye(3))
            else:
                self.foot_task.set_target(p, np.eye(3))
                if s >= 1.0:
                    return self._recenter()
        elif self.phase is Phase.RECENTER:
            s = self._smooth(cfg.ts3_recenter_s)
            self.com_task.target[:2] = (1 - s) * self.com_from + s * self.com_goal
            if s >= 1.0:
                self._go(Phase.DONE)
        return NO_UPDATE

    def finish(self) -> StrategyUpdate:
        self.finishing = True
        u = self.update(None)
        if self.phase is Phase.TELEOP:  # the lift completed its profile this tick: lower
            self._lower()
        return u

    def _lift(self, hand: HandPose | None) -> StrategyUpdate:
        c = self.ctl
        cfg = c.config
        self._go(Phase.LIFT)
        self.p_ground = c.kin.placement(c.frames.feet[self.foot]).translation.copy()
        self.foot_task = FrameTask(
            c.kin,
            c.desc.foot_frames[self.foot],
            np.array([cfg.w_foot] * 3 + [0.0] * 3),
            cfg.foot_gain,
            name="foot",
        )
        return StrategyUpdate(stance=self.others, add=(self.foot_task,))

    def _lower(self) -> None:
        self._go(Phase.LOWER)
        self.probe = 0.0
        self.p_from = self.ctl.kin.placement(self.ctl.frames.feet[self.foot]).translation.copy()

    def _recenter(self) -> StrategyUpdate:
        c = self.ctl
        self._go(Phase.RECENTER)
        self.com_from = c.kin.com[:2].copy()
        feet = c.foot_positions()
        self.com_goal = np.array([feet[k][:2] for k in c.all_feet]).mean(axis=0)
        return StrategyUpdate(stance=c.all_feet, remove=(self.foot_task,))
