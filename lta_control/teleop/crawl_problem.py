"""The IK problem of a static crawl (TS4's gait, TS2b's automatic steps, ``walk --gait crawl``).

Base height and attitude held, the EE welded to the base (a halt relative to it), a CoM
task following the crawl's CoM shifts, and a swing-foot task while a leg is in the air;
stance changes go through the controller's ``set_stance``. Frames: world, metres.
"""

from __future__ import annotations

import math

import numpy as np

from lta_control.gait.static_crawl import StaticCrawl
from lta_control.teleop.strategy_base import POS
from lta_control.teleop.strategy_context import StrategyContext
from lta_control.wbc.constraints import HaltConstraint
from lta_control.wbc.tasks import ComTask, FrameTask
from robots.description import FOOT_ORDER


class CrawlProblem:
    """Built on entry into a crawl; ``tick`` each controller tick."""

    def __init__(self, ctl: StrategyContext, crawl: StaticCrawl) -> None:
        self.ctl = ctl
        c = ctl
        cfg = c.config
        c.reset_problem(stance=FOOT_ORDER, foot_orientation=False)
        self.base_task = c.ik.add_task(
            FrameTask(
                c.kin,
                c.desc.base_frame,
                np.array([0, 0, 1, 1, 1, 1.0]) * cfg.w_base,
                cfg.base_gain,
                name="base",
            )
        )
        c.ik.add_constraint(
            HaltConstraint(c.kin, c.desc.ee_frame, POS, relative_to=c.desc.base_frame, name="halt:ee@base")
        )
        c.hold_ee(cfg.w_ee_hold, np.array([0, 0, 0, 1, 1, 1.0]))
        self.com_task = c.ik.add_task(ComTask(c.kin, np.array([cfg.w_com, cfg.w_com, 0.0]), cfg.com_gain))
        # Targets start at the current base pose (attitude included): a level-base target
        # here made the first crawl tick command joint rates of ~8 rad/s after a strategy
        # that had left the base pitched.
        self.z = c.kin.placement(c.frames.base).translation[2]
        self.R0 = c.kin.placement(c.frames.base).rotation.copy()
        self.yaw0 = crawl.base_yaw

    def tick(self, crawl: StaticCrawl, v_body: np.ndarray, yaw_rate: float) -> None:
        """Advance the crawl one tick; move the stance, swing-foot, CoM and base targets."""
        c = self.ctl
        contact = None
        if c.measured is not None:
            contact = bool(c.measured.foot_contact[FOOT_ORDER.index(crawl.swing_foot)])
        ref = crawl.step(c.config.dt, v_body, yaw_rate, c.kin.com[:2], contact)
        if ref.stance != c.stance:
            c.set_stance(ref.stance)
        if ref.swing_foot is not None and not ref.touchdown:
            task = c.ik.tasks.get("foot")
            if task is None:
                task = c.ik.add_task(
                    FrameTask(
                        c.kin,
                        c.desc.foot_frames[ref.swing_foot],
                        np.array([c.config.w_foot] * 3 + [0.0] * 3),
                        c.config.foot_gain,
                        name="foot",
                    )
                )
            assert isinstance(task, FrameTask) and ref.swing_target is not None
            task.set_target(ref.swing_target, np.eye(3), np.concatenate([ref.swing_velocity, np.zeros(3)]))
            c.targets["foot"] = (ref.swing_target, np.eye(3))
        elif "foot" in c.ik.tasks:
            c.ik.remove_task("foot")
            c.set_stance(FOOT_ORDER)
        self.com_task.target[:2] = ref.com_target_xy
        dyaw = ref.base_yaw - self.yaw0
        cy, sy = math.cos(dyaw), math.sin(dyaw)
        Rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
        self.base_task.set_target(np.array([ref.base_xy[0], ref.base_xy[1], self.z]), Rz @ self.R0)
