"""The IK problem of a static crawl (TS4's gait, TS2b's automatic steps, ``walk --gait crawl``).

Base height and attitude held, the EE welded to the base (a halt relative to it; TS2b's
automatic steps: halted in the world instead, as TS2b promises), a CoM task following the
crawl's CoM shifts, and a swing-foot task while a leg is in the air.
It is a :class:`~lta_control.teleop.problem.Problem` on entry and a
:class:`~lta_control.teleop.problem.StrategyUpdate` (stance, swing task) each tick; the
controller applies them. Frames: world, metres.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from lta_control.gait.moving_crawl import MovingCrawl, MovingCrawlReference
from lta_control.gait.static_crawl import StaticCrawl
from lta_control.teleop.problem import Problem, StrategyUpdate
from lta_control.teleop.strategy_base import ALL, POS, ee_hold_task
from lta_control.teleop.strategy_context import StrategyContext
from lta_control.wbc.constraints import HaltConstraint
from lta_control.wbc.tasks import ComTask, FrameTask
from robots.description import FOOT_ORDER


class CrawlProblem:
    """Built on entry into a crawl (its IK problem is :attr:`problem`); ``tick`` each controller tick."""

    def __init__(
        self, ctl: StrategyContext, crawl: StaticCrawl | MovingCrawl, ee_in_world: bool = False
    ) -> None:
        """``ee_in_world``: halt the EE pose in the world (TS2b) instead of welding it to the base."""
        self.ctl = c = ctl
        cfg = c.config
        self.base_task = FrameTask(
            c.kin,
            c.desc.base_frame,
            np.array([0, 0, 1, 1, 1, 1.0]) * cfg.w_base,
            cfg.base_gain,
            name="base",
        )
        if ee_in_world:
            weld = HaltConstraint(c.kin, c.desc.ee_frame, ALL, name="halt:ee")
            ee_tasks: tuple[FrameTask, ...] = ()
        else:
            weld = HaltConstraint(
                c.kin, c.desc.ee_frame, POS, relative_to=c.desc.base_frame, name="halt:ee@base"
            )
            ee_tasks = (ee_hold_task(c, cfg.w_ee_hold, np.array([0, 0, 0, 1, 1, 1.0])),)
        # A moving crawl has its own CoM gain: its reference moves all the time (velocity
        # feed-forward), and TeleopConfig.com_gain (10 1/s) on a body lagging ~0.2 s behind
        # made it rock and fall.
        gain = crawl.config.com_gain if isinstance(crawl, MovingCrawl) else cfg.com_gain
        self.com_task = ComTask(c.kin, np.array([cfg.w_com, cfg.w_com, 0.0]), gain)
        self.problem = Problem(
            stance=FOOT_ORDER,
            tasks=(self.base_task, *ee_tasks, self.com_task),
            constraints=(weld,),
            ee_halt=weld if ee_in_world else None,
            foot_orientation=False,
            base_feedback=crawl.config.base_feedback if isinstance(crawl, MovingCrawl) else None,
        )
        self.foot_task: FrameTask | None = None  # the swing foot's, while a leg is in the air
        # Targets start at the current base pose (attitude included): a level-base target
        # here made the first crawl tick command joint rates of ~8 rad/s after a strategy
        # that had left the base pitched.
        # ... and are brought level (roll, pitch to zero, heading kept) over the crawl's
        # first CoM shift, before any foot lifts: TS2b's automatic steps from a base that
        # TS2b had rolled 0.08 rad fell sideways (operator session seed 13, bench/session_fuzz.py).
        self.z = c.kin.placement(c.frames.base).translation[2]
        self.R0 = c.kin.placement(c.frames.base).rotation.copy()
        self.yaw0 = crawl.base_yaw
        self._tilt = pin.log3(self.R0.T @ c.level_pose()[1])  # R0 -> level, in R0's axes
        self._level_s = crawl.config.shift_s
        self._t = 0.0

    def tick(
        self,
        crawl: StaticCrawl | MovingCrawl,
        v_body: np.ndarray,
        yaw_rate: float,
        velocity_command: np.ndarray | None = None,
    ) -> StrategyUpdate:
        """Advance the crawl one tick; move the swing-foot, CoM and base targets and return
        the stance and swing-task changes (``velocity_command`` is passed through)."""
        c = self.ctl
        contact = None
        if c.measured is not None:
            contact = bool(c.measured.foot_contact[FOOT_ORDER.index(crawl.swing_foot)])
        ref = crawl.step(c.config.dt, v_body, yaw_rate, c.kin.com[:2], contact)
        stance = ref.stance if ref.stance != c.stance else None
        add: tuple[FrameTask, ...] = ()
        remove: tuple[FrameTask, ...] = ()
        if ref.swing_foot is not None and not ref.touchdown:
            if self.foot_task is None:
                self.foot_task = FrameTask(
                    c.kin,
                    c.desc.foot_frames[ref.swing_foot],
                    np.array([c.config.w_foot] * 3 + [0.0] * 3),
                    c.config.foot_gain,
                    name="foot",
                )
                add = (self.foot_task,)
            assert ref.swing_target is not None
            self.foot_task.set_target(
                ref.swing_target, np.eye(3), np.concatenate([ref.swing_velocity, np.zeros(3)])
            )
        elif self.foot_task is not None:
            remove, self.foot_task = (self.foot_task,), None
            stance = FOOT_ORDER
        self.com_task.target[:2] = ref.com_target_xy
        if isinstance(ref, MovingCrawlReference):
            self.com_task.v_target[:2] = ref.com_velocity_xy
            kd = crawl.config.com_damping  # damps the body's sway mode on its PD legs (MovingCrawlConfig)
            if kd > 0.0 and c.measured is not None:  # world-frame base velocity against the reference's
                self.com_task.v_target[:2] += kd * (ref.com_velocity_xy - c.measured.base_lin_vel[:2])
        dyaw = ref.base_yaw - self.yaw0
        cy, sy = math.cos(dyaw), math.sin(dyaw)
        Rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
        self._t += c.config.dt
        x = min(self._t / self._level_s, 1.0)
        R = self.R0 @ pin.exp3(x * x * x * (10.0 + x * (-15.0 + 6.0 * x)) * self._tilt)  # min-jerk
        self.base_task.set_target(np.array([ref.base_xy[0], ref.base_xy[1], self.z]), Rz @ R)
        return StrategyUpdate(stance=stance, add=add, remove=remove, velocity_command=velocity_command)
