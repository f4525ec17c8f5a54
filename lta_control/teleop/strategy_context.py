"""What a teleoperation strategy may see and call of the controller that runs it.

Strategies (``strategies.py``) are typed against this Protocol, not against
:class:`~lta_control.teleop.controller.TeleopController`, so that they do not import
the controller that imports them. It lists, as a contract, everything a strategy reads
(the model, the measured robot, the IK problem) and the calls by which it changes the
IK problem (tasks, constraints, stance, crawl). Frames: world, metres, radians.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from lta_control.gait.static_crawl import StaticCrawl
from lta_control.model.robot_frames import RobotFrames
from lta_control.policies.kinematic_walker import KinematicWalker
from lta_control.teleop.config import TeleopConfig
from lta_control.types import MeasuredState
from lta_control.wbc.kinematics import KinematicModel
from lta_control.wbc.solver import WholeBodyIK
from lta_control.wbc.tasks import FrameTask
from robots.description import RobotDescription


class StrategyContext(Protocol):
    """The controller as its strategies see it."""

    # -- the robot and its model (read) ----------------------------------------------------
    desc: RobotDescription
    config: TeleopConfig
    frames: RobotFrames
    kin: KinematicModel
    wbc: bool  # False: the Fig. 3.5 direct baseline (EE-only IK)
    all_feet: tuple[str, ...]
    # -- the tick (read) -------------------------------------------------------------------
    t: float  # controller time, s
    q: np.ndarray  # the IK configuration (pinocchio order)
    measured: MeasuredState | None
    stance: tuple[str, ...]
    com_residual: np.ndarray | None
    qp_failures: int
    last_error: str | None
    # -- the IK problem and bookkeeping (strategies change these) ---------------------------
    ik: WholeBodyIK
    targets: dict[str, tuple[np.ndarray, np.ndarray]]
    walker: KinematicWalker | None
    velocity_command: np.ndarray
    auto_steps: int

    def reset_problem(self, stance: tuple[str, ...], foot_orientation: bool = True) -> None: ...

    def set_stance(self, stance: tuple[str, ...]) -> None: ...

    def hold_base(self, weight: float, mask: np.ndarray = ...) -> FrameTask: ...

    def hold_ee(self, weight: float, mask: np.ndarray = ...) -> FrameTask: ...

    def foot_positions(self) -> dict[str, np.ndarray]: ...

    def nominal_offsets(self) -> dict[str, np.ndarray]: ...

    def base_yaw(self) -> float: ...

    def begin_crawl(self, crawl: StaticCrawl) -> None: ...

    def crawl_tick(self, crawl: StaticCrawl, v_body: np.ndarray, yaw_rate: float) -> None: ...

    def support_points(self, feet: tuple[str, ...]) -> np.ndarray: ...

    def com_xy(self) -> np.ndarray: ...

    def foot_in_contact(self, foot: str) -> bool: ...

    def body_settled(self) -> bool: ...
