"""TS2a and TS2b, the base strategy: the base follows the hand with the EE halted in the world.

TS2a halts the EE position (its orientation held softly); TS2b halts the EE pose and, when
the CoM task keeps falling behind (eq 3.13's residual D past ``com_residual_limit`` for
``com_residual_hold_s``, with the body settled), takes one static-crawl cycle of automatic
steps toward the target, the EE still halted in the world. An operator's switch (TS0 above
all) ends the steps at the next four-feet-down moment. A base held short of the hand's
target, and a step that cannot be taken, are named (:attr:`Strategy.waiting`,
:attr:`Strategy.gave_up`). Frames: world, metres.
"""

from __future__ import annotations

import numpy as np

from lta_control.gait.static_crawl import StaticCrawl
from lta_control.teleop.crawl_problem import CrawlProblem
from lta_control.teleop.mapping import RelativePoseMap, yaw_rotation
from lta_control.teleop.problem import NO_UPDATE, Problem, StrategyUpdate
from lta_control.teleop.strategy_base import ALL, ORI, POS, Strategy, ee_hold_task
from lta_control.teleop.strategy_id import StrategyId
from lta_control.types import HandPose
from lta_control.wbc.constraints import HaltConstraint
from lta_control.wbc.tasks import ComTask, FrameTask, Task

#: TS2 says why its base is short of the hand's target beyond this distance (m) and time (s)
BASE_SHORT_M, BASE_SHORT_S = 0.015, 0.5


class Base(Strategy):
    """TS2a (EE position halted) and TS2b (EE pose halted, automatic stepping, eq 3.13)."""

    def enter(self, hand: HandPose | None) -> Problem:
        c = self.ctl
        cfg = c.config
        self.stepping: StaticCrawl | None = None
        self.steps: CrawlProblem | None = None
        self.no_steps = False  # an automatic step was abandoned: no more this episode
        self._breach_since: float | None = None
        problem = self._track_problem()
        M = c.kin.placement(c.frames.base)
        self.map = RelativePoseMap(cfg.mu_position, cfg.mu_rotation)
        assert hand is not None
        self.map.anchor(hand, M.translation, M.rotation, M.rotation)
        self.base_p0 = M.translation.copy()
        self.com0 = c.kin.com.copy()
        self.hand = hand
        return problem

    def _track_problem(self) -> Problem:
        """Four feet halted, the base tracking the hand, the EE halted in the world."""
        c = self.ctl
        cfg = c.config
        self.base_task = FrameTask(
            c.kin, c.desc.base_frame, np.full(6, cfg.w_base), cfg.base_gain, name="base"
        )
        if self.name is StrategyId.TS2A:
            halt = HaltConstraint(c.kin, c.desc.ee_frame, POS, name="halt:ee")
            self.com_task: ComTask | None = None
            tasks: tuple[Task, ...] = (self.base_task, ee_hold_task(c, cfg.w_ee_hold, ORI))
        else:
            halt = HaltConstraint(c.kin, c.desc.ee_frame, ALL, name="halt:ee")
            self.com_task = ComTask(c.kin, np.array([cfg.w_com, cfg.w_com, 0.0]), cfg.com_gain)
            tasks = (self.base_task, self.com_task)
        return Problem(stance=c.all_feet, tasks=tasks, constraints=(halt,), ee_halt=halt)

    @property
    def busy(self) -> bool:
        return self.stepping is not None

    def update(self, hand: HandPose | None) -> StrategyUpdate:
        if hand is not None:
            self.hand = hand
        if self.stepping is not None:
            return self._update_stepping()
        if self.finishing:
            return NO_UPDATE
        p, R = self.map.target(self.hand)
        self.base_task.set_target(p, R)
        self._say_why_short(p)
        if self.com_task is not None:
            self.com_task.target = self.com0 + np.array([p[0] - self.base_p0[0], p[1] - self.base_p0[1], 0.0])
            return self._watch_residual()
        return NO_UPDATE

    def _say_why_short(self, p: np.ndarray) -> None:
        """Name what holds the base back once it has been over ``BASE_SHORT_M`` from its
        target for ``BASE_SHORT_S`` (the operator sees the base not following, and why)."""
        c = self.ctl
        err = float(np.linalg.norm(p - c.kin.placement(c.frames.base).translation))
        if err < BASE_SHORT_M:
            self._short_since, self.waiting = None, ""
            return
        if getattr(self, "_short_since", None) is None:
            self._short_since = c.t
        if c.t - self._short_since < BASE_SHORT_S:
            return
        f = c.frames
        q = f.joints_of(c.q)
        arm = f.arm_iv - 6
        margin = np.minimum(q[arm] - f.lower[arm], f.upper[arm] - q[arm]) if arm.size else np.ones(1)
        if float(np.min(margin)) < 0.02:
            why = "an arm joint is at its limit"
        elif float(np.min(np.minimum(q - f.lower, f.upper - q))) < 0.02:
            why = "a leg joint is at its limit"
        else:
            why = "the halted EE and the feet allow no more"
        self.waiting = f"base {err * 1e3:.0f} mm short of the hand's target: {why}"

    def _watch_residual(self) -> StrategyUpdate:
        """Eq 3.13: D = J_CoM q̇ - ẋ_CoM from the previous solve; sustained breach -> step."""
        c = self.ctl
        cfg = c.config
        D = c.com_residual
        if D is None:
            return NO_UPDATE
        # Not while the body still moves from what came before (TS4 left mid-shift): steps
        # started then fell (session seed 28); the breach must outlast the sway.
        if max(abs(D[0]), abs(D[1])) > cfg.com_residual_limit and not self.no_steps and c.body_settled():
            if self._breach_since is None:
                self._breach_since = c.t
            elif c.t - self._breach_since >= cfg.com_residual_hold_s:
                return self._start_stepping(-D[:2])
        else:
            self._breach_since = None
        return NO_UPDATE

    def _start_stepping(self, direction_world: np.ndarray) -> StrategyUpdate:
        """One static-crawl cycle toward the CoM target (the residual D points away from it)."""
        c = self.ctl
        cfg = c.config
        self._breach_since = None
        n = float(np.linalg.norm(direction_world))
        if n < 1e-9:
            return NO_UPDATE
        crawl = StaticCrawl(
            feet=c.foot_positions(),
            nominal=c.nominal_offsets(),
            base_xy=c.kin.placement(c.frames.base).translation[:2],
            base_yaw=c.base_yaw(),
            config=cfg.crawl,
        )
        R = yaw_rotation(c.kin.placement(c.frames.base).rotation)[:2, :2]
        self.step_v = R.T @ (direction_world / n) * (cfg.auto_step_length / cfg.crawl.cycle_s)
        self.stepping = crawl
        self.steps = CrawlProblem(c, crawl, ee_in_world=True)
        return StrategyUpdate(problem=self.steps.problem, auto_step=True)

    def _update_stepping(self) -> StrategyUpdate:
        c = self.ctl
        assert self.stepping is not None and self.steps is not None
        cfg = c.config
        self.waiting = self.stepping.waiting
        if self.stepping.blocked:
            self.gave_up = f"automatic step not taken: {self.stepping.blocked}"
            self.no_steps = True
            self.stepping = self.steps = None
            return StrategyUpdate(problem=self._track_problem())
        if self.stepping.waited_s > cfg.auto_step_wait_s:
            # The CoM cannot get deep enough into the next triangle (a thin stance that an
            # earlier strategy left): no automatic step this episode; the base tracks again.
            self.gave_up = f"automatic step abandoned: {self.waiting} after {self.stepping.waited_s:.1f} s"
            self.waiting = ""
            self.no_steps = True
            self.stepping = self.steps = None
            return StrategyUpdate(problem=self._track_problem())
        if self.finishing and self.stepping.feet_down:
            # The operator asked for another strategy (TS0 above all): no new leg starts;
            # a foot in the air has just been set down (this waits at most one swing).
            self.stepping = self.steps = None
            return StrategyUpdate(problem=self._track_problem())
        u = self.steps.tick(self.stepping, self.step_v, 0.0)
        if self.stepping.legs_done >= 4 and self.stepping.at_leg_boundary():
            self.stepping = self.steps = None
            # Resume tracking from where the steps left us; the base target stays where the
            # hand says. (The new problem replaces the crawl's, so the crawl tick's own stance
            # and swing changes, which it would reset, are not applied.)
            problem = self._track_problem()
            self.com0 = c.kin.com.copy() - np.array(
                [
                    c.kin.placement(c.frames.base).translation[0] - self.base_p0[0],
                    c.kin.placement(c.frames.base).translation[1] - self.base_p0[1],
                    0.0,
                ]
            )
            return StrategyUpdate(problem=problem)
        return u
