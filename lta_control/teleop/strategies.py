"""Teleoperation strategies TS0-TS5 (thesis Table 3.1, §3.2.3).

Each strategy returns its IK problem on entry (a :class:`~lta_control.teleop.problem.Problem`,
anchored at the current IK state, so nothing jumps) and, every tick, moves its tasks'
targets from the right hand and returns a :class:`~lta_control.teleop.problem.StrategyUpdate`
(stance changes, swing tasks, the EE target, a gait's velocity command); the controller
applies both. Strategies that leave the robot in a state that must not be abandoned (a
foot in the air, a crawl step half done) report ``busy`` and are driven to a safe end by
:meth:`Strategy.finish` before the next one starts.
"""

from __future__ import annotations

import math

import numpy as np

from lta_control.errors import LtaError
from lta_control.gait.gait_table import Gait
from lta_control.gait.moving_crawl import MovingCrawl
from lta_control.gait.scheduler import VelocityCommand
from lta_control.gait.static_crawl import StaticCrawl
from lta_control.teleop.base_strategy import Base
from lta_control.teleop.crawl_problem import CrawlProblem
from lta_control.teleop.mapping import RelativePoseMap, yaw_rotation
from lta_control.teleop.problem import NO_UPDATE, Problem, StrategyUpdate
from lta_control.teleop.single_foot import Foot
from lta_control.teleop.strategy_base import (
    ALL,
    LOCKS,
    ORI,
    POS,
    TS3_FOOT,
    Strategy,
    base_hold_task,
)
from lta_control.teleop.strategy_context import StrategyContext
from lta_control.teleop.strategy_id import StrategyId
from lta_control.types import BaseState, HandPose
from lta_control.wbc.tasks import FrameTask, PostureTask


class Hold(Strategy):
    """TS0: no reference sent; the IK state (and so the PD set-point) is frozen."""

    solves = False


class EndEffector(Strategy):
    """TS1a/b/c: feet locked, EE pose / orientation / position follows the hand."""

    def enter(self, hand: HandPose | None) -> Problem:
        c = self.ctl
        cfg = c.config
        hold = base_hold_task(c, cfg.w_base_hold)
        self.task = FrameTask(
            c.kin,
            c.desc.ee_frame,
            np.full(6, cfg.w_ee),
            cfg.ee_gain,
            name="ee",
            max_speed=cfg.ee_max_speed,
        )
        M = c.kin.placement(c.frames.ee)
        self.map = RelativePoseMap(cfg.mu_position, cfg.mu_rotation)
        assert hand is not None
        self.map.anchor(hand, M.translation, M.rotation, c.kin.placement(c.frames.base).rotation)
        self.p0, self.R0 = M.translation.copy(), M.rotation.copy()
        return Problem(stance=c.all_feet, tasks=(hold,), limb=(self.task,))

    def update(self, hand: HandPose | None) -> StrategyUpdate:
        if hand is None:
            return NO_UPDATE
        p, R = self.map.target(hand)
        if self.name is StrategyId.TS1B:
            p = self.p0
        elif self.name is StrategyId.TS1C:
            R = self.R0
        self.task.set_target(p, R)
        return StrategyUpdate(ee_target=(p, R))


def _hand_velocity(c: StrategyContext, hand_map: RelativePoseMap, hand: HandPose) -> tuple[np.ndarray, float]:
    """TS4's command from the right hand's offset since its anchor: (v_xy (m/s, base-yaw
    frame), ω_z (rad/s)), the position offset past ``ts4_deadband`` times the TS4 gains."""
    cfg = c.config
    dp, dw = hand_map.displacement(hand)
    R = yaw_rotation(c.kin.placement(c.frames.base).rotation)
    off = (R.T @ dp)[:2]
    n = math.hypot(float(off[0]), float(off[1]))
    off = off * max(0.0, n - cfg.ts4_deadband) / n if n > 1e-9 else off
    return cfg.ts4_velocity_gain * off, cfg.ts4_yaw_gain * float(dw[2])


class Crawl(Strategy):
    """TS4: static crawl; body velocity from the right hand's offset; EE locked locally to the base."""

    def enter(self, hand: HandPose | None) -> Problem:
        c = self.ctl
        cfg = c.config
        make = MovingCrawl if cfg.ts4_moving_crawl else StaticCrawl
        self.crawl = make(
            feet=c.foot_positions(),
            nominal=c.nominal_offsets(),
            base_xy=c.kin.placement(c.frames.base).translation[:2],
            base_yaw=c.base_yaw(),
            config=cfg.ts4_crawl if cfg.ts4_moving_crawl else cfg.crawl,  # type: ignore[arg-type]
        )
        self.problem = CrawlProblem(c, self.crawl)
        self.map = RelativePoseMap(1.0, 1.0)
        assert hand is not None
        M = c.kin.placement(c.frames.base)
        self.map.anchor(hand, M.translation, M.rotation, M.rotation)
        self.hand = hand
        self.v_body = np.zeros(2)
        self.yaw_rate = 0.0
        self.settled = 0
        return self.problem.problem

    #: ticks that all four feet must be down (measured) before TS4 may end, once it is asked to
    SETTLE_TICKS = 150

    @property
    def busy(self) -> bool:
        """Leaving waits for a foot in the air to land (at most one swing) and for all four to
        have been down for SETTLE_TICKS (0.3 s), not for the leg's CoM shift, which four feet
        on the ground can abandon. Without the settle, TS5 starting 0.13 s after a touchdown
        slid the just-landed foot 30 mm (sample clip)."""
        return self.settled < self.SETTLE_TICKS

    def update(self, hand: HandPose | None) -> StrategyUpdate:
        c = self.ctl
        if hand is not None:
            self.hand = hand
        down = self.crawl.feet_down and all(c.foot_in_contact(k) for k in c.all_feet)
        self.settled = self.settled + 1 if down else 0
        if self.finishing:
            if self.crawl.feet_down:
                return NO_UPDATE
            v, wz = self.v_body, self.yaw_rate  # finish the step at the speed it started with
        else:
            v, wz = _hand_velocity(c, self.map, self.hand)
            self.v_body, self.yaw_rate = v, wz
        self.waiting = getattr(self.crawl, "blocked", "") or getattr(self.crawl, "waiting", "")
        return self.problem.tick(self.crawl, v, wz, velocity_command=np.array([v[0], v[1], wz]))


def anchor_walk(walk: Strategy, hand: HandPose | None):
    """The TS4 entry the walks share (GaitWalk, LtaMWalk): the gait from the config, the
    hand anchored at the base's pose (its offset becomes U_cmd), the settle count reset.
    Returns the base placement (pinocchio SE3, world) it anchored at."""
    c = walk.ctl
    walk.gait = "auto" if c.config.ts4_gait == "auto" else Gait(c.config.ts4_gait)
    walk.map = RelativePoseMap(1.0, 1.0)
    assert hand is not None
    M = c.kin.placement(c.frames.base)
    walk.map.anchor(hand, M.translation, M.rotation, M.rotation)
    walk.hand = hand
    walk.settled = 0
    walk._failures = 0
    return M


class GaitWalk(Strategy):
    """TS4 with a periodic gait (``TeleopConfig.ts4_gait`` = a Gait name or "auto").

    The right hand's offset from its anchor (base-yaw frame) is the velocity command
    U_cmd = (v_x, v_y, ω_z, Γ) with the TS4 gains; the :class:`KinematicWalker` (BGS +
    its own IK-WBC, arm welded to the base) drives the robot and the controller's IK
    state follows the walker's. Leaving waits until the gait is back to *stand* (all
    feet down), so the next strategy starts from four stance feet.
    """

    solves = False
    #: ticks that all four feet must be down (planned and measured) before TS4 may end
    SETTLE_TICKS = 50

    def enter(self, hand: HandPose | None) -> None:
        self.ctl.kinematic_walker().reset(self.ctl.q)
        anchor_walk(self, hand)

    @property
    def busy(self) -> bool:
        # Done only once the gait is back to stand AND every foot is down, planned and
        # measured, for SETTLE_TICKS: the next strategy locks the feet where they are.
        return self.settled < self.SETTLE_TICKS

    def update(self, hand: HandPose | None) -> StrategyUpdate:
        c = self.ctl
        w = c.kinematic_walker()
        if hand is not None:
            self.hand = hand
        if self.finishing:
            v, wz, gait = np.zeros(2), 0.0, Gait.stand
        else:
            (v, wz), gait = _hand_velocity(c, self.map, self.hand), self.gait
        m = c.measured
        if m is not None:
            state = m.base()
            q_joints = m.q
        else:  # IK only: the IK's own base velocity stands in for a measurement
            lin, ang = w.ik_base_velocity()
            state = BaseState(w.q[:3].copy(), w.q[3:7].copy(), lin, ang)
            q_joints = c.frames.joints_of(w.q)
        command = w.step(c.t, state, q_joints, VelocityCommand(float(v[0]), float(v[1]), wz, gait))
        ref = w.reference
        assert ref is not None
        failures, error = w.qp_failures - self._failures, None
        if failures > 0:
            error = "walker QP infeasible (holding the last set-point)"
            self._failures = w.qp_failures
        s = w.scheduler
        down = s.gait is Gait.stand and not s.in_transition and all(c.foot_in_contact(k) for k in c.all_feet)
        self.settled = self.settled + 1 if self.finishing and down else 0
        return StrategyUpdate(
            command=command,
            q=w.q.copy(),
            velocity_command=np.array([v[0], v[1], wz]),
            # The controller's stance follows the gait: TS0's gravity feed-forward after an
            # e-stop mid-walk must not load a foot that is in the air.
            support=tuple(k for k, down in zip(c.all_feet, ref.c_ref, strict=True) if down),
            qp_failures=failures,
            error=error,
        )


class Home(Strategy):
    """TS5: every joint back to its home position and the base home in attitude (feet
    stay, CoM kept in the polygon).

    The base goes level at its nominal height above the feet, heading kept
    (:meth:`~lta_control.teleop.robot_readouts.RobotReadouts.level_pose`), weighted
    ``w_home_base`` above the posture: where earlier steps left the feet off their nominal
    places (the sample clip's TS4 leaves the left feet 5-6 cm inboard), home joints alone
    rolled the base 0.11 rad; the attitude wins and the joints come as close to home as the
    feet allow.
    """

    def enter(self, hand: HandPose | None) -> Problem:
        c = self.ctl
        cfg = c.config
        mask = np.array([0, 0, 1, 1, 1, 0.0])
        base = FrameTask(c.kin, c.desc.base_frame, cfg.w_home_base * mask, cfg.home_gain, name="base")
        base.set_target(*c.level_pose())
        return Problem(
            stance=c.all_feet,
            tasks=(base,),
            limb=(PostureTask(c.kin, c.frames.home_q(), cfg.w_home, cfg.home_gain),),
        )


S = StrategyId
STRATEGY_CLASSES: dict[StrategyId, type[Strategy]] = {
    S.TS0: Hold,
    S.TS1A: EndEffector,
    S.TS1B: EndEffector,
    S.TS1C: EndEffector,
    S.TS2A: Base,
    S.TS2B: Base,
    S.TS3A: Foot,
    S.TS3B: Foot,
    S.TS3C: Foot,
    S.TS3D: Foot,
    S.TS4: Crawl,
    S.TS5: Home,
}


def make_strategy(ctl: StrategyContext, name: StrategyId | str) -> Strategy:
    """The strategy ``name`` for ``ctl`` (TS4: the crawl, or a periodic gait per
    ``TeleopConfig.ts4_gait``)."""
    try:
        sid = StrategyId(name)
    except ValueError:
        raise LtaError(f"unknown strategy {name!r}; known: {[str(k) for k in STRATEGY_CLASSES]}") from None
    cls = STRATEGY_CLASSES[sid]
    if sid is StrategyId.TS4 and ctl.config.ts4_gait != "crawl":
        cls = GaitWalk
    return cls(ctl, sid)


__all__ = ["ALL", "LOCKS", "ORI", "POS", "STRATEGY_CLASSES", "TS3_FOOT", "Strategy", "make_strategy"]
