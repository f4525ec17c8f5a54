"""What a teleoperation strategy may see and call of the controller that runs it.

Strategies (``strategies.py``) are typed against this Protocol, not against
:class:`~lta_control.teleop.controller.TeleopController`, so that they do not import
the controller that imports them. It lists, as a contract, everything a strategy reads
(the model, the measured robot, the IK model), nothing it may write: a strategy changes the
controller only through what it returns (:mod:`lta_control.teleop.problem`). Frames:
world, metres, radians.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from lta_control.model.robot_frames import RobotFrames
from lta_control.policies.kinematic_walker import KinematicWalker
from lta_control.policies.lta_m_controller import LtaMController
from lta_control.teleop.config import TeleopConfig
from lta_control.types import MeasuredState
from lta_control.wbc.kinematics import KinematicModel
from robots.description import RobotDescription


class StrategyContext(Protocol):
    """The controller as its strategies see it (read only)."""

    # -- the robot and its model -------------------------------------------------------------
    desc: RobotDescription
    config: TeleopConfig
    frames: RobotFrames
    kin: KinematicModel  # the IK model, at this tick's configuration
    wbc: bool  # False: the Fig. 3.5 direct baseline (EE-only IK)
    all_feet: tuple[str, ...]
    # -- the tick ------------------------------------------------------------------------------
    t: float  # controller time, s
    q: np.ndarray  # the IK configuration (pinocchio order)
    measured: MeasuredState | None
    com_residual: np.ndarray | None  # eq 3.13's D from the last solve

    @property
    def stance(self) -> tuple[str, ...]: ...

    def foot_positions(self) -> dict[str, np.ndarray]: ...

    def nominal_offsets(self) -> dict[str, np.ndarray]: ...

    def nominal_height(self) -> float: ...

    def level_pose(self, height_above_feet: float | None = None) -> tuple[np.ndarray, np.ndarray]: ...

    def base_yaw(self) -> float: ...

    def support_points(self, feet: tuple[str, ...]) -> np.ndarray: ...

    def com_xy(self) -> np.ndarray: ...

    def foot_in_contact(self, foot: str) -> bool: ...

    def body_settled(self) -> bool: ...

    def kinematic_walker(self) -> KinematicWalker: ...

    def lta_m_controller(self) -> LtaMController: ...
