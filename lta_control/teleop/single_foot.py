"""TS3a-d, the single-foot strategy: a CoM shift, then one foot follows the hand.

The strategy is an explicit state machine over :class:`Phase`; :data:`TRANSITIONS` is
its whole transition table, and an illegal transition raises.

It starts from whatever posture the last strategy left (TS2a lowers and tilts the base
within its ranges): during the shift the base is brought level and to its nominal height
above the feet, so the legs shift the CoM from the posture the shift was tuned on. A shift
that does not reach its depth, or a body that does not settle, within
``TeleopConfig.ts3_settle_timeout_s`` after the shift's profile gives up: the robot holds on four feet and the
strategy names why (:attr:`Strategy.gave_up`).
"""

from __future__ import annotations

from enum import StrEnum

import numpy as np
import pinocchio as pin

from lta_control.errors import LtaError
from lta_control.gait.static_crawl import min_triangle_depth
from lta_control.teleop.mapping import RelativePoseMap
from lta_control.teleop.problem import NO_UPDATE, Problem, StrategyUpdate
from lta_control.teleop.strategy_base import ALL, TS3_FOOT, Strategy, base_hold_task
from lta_control.types import HandPose
from lta_control.wbc.constraints import HaltConstraint
from lta_control.wbc.support_polygon import shift_target, signed_margin, triangle_depth
from lta_control.wbc.tasks import ComTask, FrameTask


class Phase(StrEnum):
    SHIFT = "shift"  # CoM into the support triangle of the other three feet; base levelled
    LIFT = "lift"  # the foot rises by foot_clearance
    TELEOP = "teleop"  # the foot follows the hand
    LOWER = "lower"  # the foot goes back down (and probes for the ground)
    GAVE_UP = "gave_up"  # the shift did not get there in time: holding on four feet
    DONE = "done"


TRANSITIONS: dict[Phase, frozenset[Phase]] = {
    Phase.SHIFT: frozenset({Phase.LIFT, Phase.GAVE_UP, Phase.DONE}),
    Phase.LIFT: frozenset({Phase.TELEOP, Phase.LOWER}),
    Phase.TELEOP: frozenset({Phase.LOWER}),
    Phase.LOWER: frozenset({Phase.DONE}),
    Phase.GAVE_UP: frozenset({Phase.DONE}),
    Phase.DONE: frozenset(),
}


class Foot(Strategy):
    """TS3a-d: one foot follows the hand; CoM shifted into the new support triangle first.

    Phases (:class:`Phase`, transitions in :data:`TRANSITIONS`): shift (CoM task into
    the triangle, base to level at its nominal height, 4 feet down) -> lift (foot up by
    ``foot_clearance``) -> teleop (foot = lifted anchor + μ Δhand) -> on exit: lower (foot
    straight down to the ground height it left, probing below it) -> done. Leaving during
    the shift goes straight to done (no foot was lifted); leaving during the lift lowers
    the foot from where it is. Only a foot off the ground makes the strategy busy, so
    a switch (TS0 above all) waits at most ``ts3_lower_s`` + probe_depth / probe_speed
    (0.6 + 0.4 s by default). There is no CoM recentering: four feet down already hold
    the CoM inside their polygon, and TS5 brings the body home.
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
        hold = base_hold_task(c, cfg.ts3_w_base_level, np.array([0, 0, 1, 1, 1, 1], dtype=bool))
        self.base_hold = hold
        M = c.kin.placement(c.frames.base)
        self.base_from = (M.translation.copy(), M.rotation.copy())
        self.base_to = c.level_pose()
        self.com_task = ComTask(c.kin, np.array([cfg.ts3_w_com, cfg.ts3_w_com, 0.0]), cfg.com_gain)
        self.com_from = c.kin.com[:2].copy()
        self.tri = c.support_points(self.others)
        # Goal in the IK CoM's terms, depth measured on the real support triangle.
        offset = c.kin.com[:2] - c.com_xy()
        # Lift-off depth: ts3_triangle_margin - 1 cm, or 45 % of the nominal stance's triangle
        # depth where that is less: go2_z1's triangles are 95 mm deep (b1_z1's 146), and its
        # CoM stalled at 47-49 of 50 mm in 12 of 64 fuzzed TS3 episodes.
        nominal = triangle_depth(np.array([v for k, v in c.nominal_offsets().items() if k != self.foot]))
        self.need = min(cfg.ts3_triangle_margin - 0.01, 0.45 * nominal)
        goal = min(cfg.ts3_triangle_margin, 0.65 * nominal)  # the CoM settles ~1 cm short of it
        self.com_goal = shift_target(c.com_xy(), self.tri, goal) + offset
        # Far shifts (from the far side of the last triangle: 15-17 cm diagonally) go slower:
        # at 1.5 s the body overshot by 6 cm and the halted EE lagged 34 mm behind it.
        self.shift_s = max(
            cfg.ts3_shift_s, float(np.linalg.norm(self.com_goal - self.com_from)) / cfg.ts3_shift_speed
        )
        self.hand0 = hand
        self.map = RelativePoseMap(cfg.mu_position, cfg.mu_rotation)
        # No stance-shank orientation holds (as in the crawl): against them the CoM shift from
        # the far side of the last triangle stalled 24-27 mm inside (sample clip, TS3b/TS3d).
        return Problem(
            stance=c.all_feet,
            tasks=(hold, self.com_task),
            constraints=(halt,),
            ee_halt=halt,
            foot_orientation=False,
        )

    def _go(self, phase: Phase) -> None:
        """Enter ``phase`` (its clock from 0); only the transitions of the table."""
        if phase not in TRANSITIONS[self.phase]:
            raise LtaError(f"{self.name}: no transition {self.phase} -> {phase}")
        self.phase, self.t_phase = phase, 0.0

    @property
    def busy(self) -> bool:
        """A foot is off the ground (or on its way back down)."""
        return self.phase in (Phase.LIFT, Phase.TELEOP, Phase.LOWER)

    def _smooth(self, duration: float) -> float:
        s = min(self.t_phase / duration, 1.0)
        return s * s * s * (10.0 + s * (-15.0 + 6.0 * s))  # minimum jerk

    def update(self, hand: HandPose | None) -> StrategyUpdate:
        c = self.ctl
        cfg = c.config
        self.t_phase += cfg.dt
        if self.phase is Phase.SHIFT and self.t_phase <= cfg.dt and c.wbc:
            depth = triangle_depth(self.tri)
            need = min_triangle_depth(c.nominal_offsets(), cfg.crawl, cfg.ts3_triangle_margin)
            if depth < need:  # a stance the last strategy left too thin to stand on three feet
                self.gave_up = (
                    f"the triangle of the other feet is {depth * 1e3:.0f} mm deep (needs {need * 1e3:.0f})"
                )
                self._go(Phase.GAVE_UP)
                return self._hold_here()
        if self.phase is Phase.SHIFT:
            s = self._smooth(self.shift_s)
            self.com_task.target[:2] = (1 - s) * self.com_from + s * self.com_goal
            self._level_base(s)
            self.tri = c.support_points(self.others)
            depth = signed_margin(c.com_xy(), self.tri)
            need = self.need
            settled = c.body_settled()
            if self.finishing:
                self._go(Phase.DONE)
            elif not c.wbc or (
                s >= 1.0 and depth > need and settled
            ):  # the baseline has no CoM shift: the foot lifts at once (Fig. 3.5)
                self.waiting = ""
                return self._lift(hand)
            elif s >= 1.0:
                self.waiting = self._shift_wait(depth, need, settled)
                if self.t_phase >= self.shift_s + cfg.ts3_settle_timeout_s:
                    self.gave_up = f"{self.waiting} after {self.t_phase:.1f} s"
                    self.waiting = ""
                    self._go(Phase.GAVE_UP)
                    return self._hold_here()
            else:
                self.waiting = "CoM shifting"
        elif self.phase is Phase.GAVE_UP:
            if self.finishing:
                self._go(Phase.DONE)
        elif self.phase is Phase.LIFT:
            s = self._smooth(cfg.ts3_lift_s)
            p = self.p_ground + np.array([0.0, 0.0, cfg.foot_clearance * s])
            self.foot_task.set_target(p, np.eye(3))
            if self.finishing:  # the operator left mid-lift: straight back down from here
                self._lower()
            elif s >= 1.0:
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
                    return self._down()
        return NO_UPDATE

    def _hold_here(self) -> StrategyUpdate:
        """Given up: the CoM and base targets stop where the IK body is now (four feet down)."""
        c = self.ctl
        self.com_task.target[:2] = c.kin.com[:2]
        M = c.kin.placement(c.frames.base)
        self.base_hold.set_target(M.translation.copy(), M.rotation.copy())
        return NO_UPDATE

    def _level_base(self, s: float) -> None:
        """Base height and roll/pitch from where the shift began toward level at the nominal
        height, by the shift's profile s (0..1); x, y and heading are left to the CoM task."""
        (p0, R0), (p1, R1) = self.base_from, self.base_to
        p = p0.copy()
        p[2] = (1 - s) * p0[2] + s * p1[2]
        # rotation from R0 toward R1 by s about the axis of R0ᵀR1 (pinocchio's log/exp)
        self.base_hold.set_target(p, R0 @ pin.exp3(s * pin.log3(R0.T @ R1)))

    def _shift_wait(self, depth: float, need: float, settled: bool) -> str:
        """What the lift-off waits on, in the operator's words."""
        if depth <= need:
            return f"CoM {max(depth, 0.0) * 1e3:.0f} of {need * 1e3:.0f} mm inside the triangle"
        m = self.ctl.measured
        speed = 0.0 if m is None else float(np.hypot(m.base_lin_vel[0], m.base_lin_vel[1]))
        return f"body settling: {speed:.2f} of {self.ctl.config.settle_speed:.2f} m/s"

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

    def _down(self) -> StrategyUpdate:
        """The foot is down: four-foot stance, the foot task gone."""
        self._go(Phase.DONE)
        return StrategyUpdate(stance=self.ctl.all_feet, remove=(self.foot_task,))
