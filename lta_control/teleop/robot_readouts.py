"""What the teleoperation controller tells its strategies about the robot, read only.

:class:`RobotReadouts` holds the queries of
:class:`~lta_control.teleop.strategy_context.StrategyContext` that only read the robot: foot
positions and the nominal stance of the IK model, the base heading, and the support points,
CoM and contacts of the measured robot where a measurement came in (the IK model's otherwise).
:class:`~lta_control.teleop.controller.TeleopController` inherits them and keeps the state
they read (declared below). Frames: world, z up, unless a name says base-yaw frame (the world
frame rotated by the base heading about z); metres, radians, m/s.
"""

from __future__ import annotations

import math

import numpy as np

from lta_control.model.robot_frames import RobotFrames
from lta_control.teleop.config import TeleopConfig
from lta_control.types import MeasuredState
from lta_control.wbc.kinematics import KinematicModel
from robots.description import FOOT_ORDER


class RobotReadouts:
    """The robot as a strategy reads it, from the IK model and the last measurement."""

    # -- the state the controller keeps (set by TeleopController.__init__/reset/step) ---------
    config: TeleopConfig
    kin: KinematicModel  # the IK model, at this tick's configuration
    frames: RobotFrames
    measured: MeasuredState | None
    measured_feet: dict[str, np.ndarray] | None  # foot name -> (3,) by FK of the measured robot
    measured_com: np.ndarray | None  # (3,) by FK of the measured robot
    _nominal: dict[str, np.ndarray]  # foot name -> (2,) offset from the base, base-yaw frame, home pose
    _nominal_height: float  # base height above the mean foot height at the home pose, m

    def foot_positions(self) -> dict[str, np.ndarray]:
        return {k: self.kin.placement(self.frames.feet[k]).translation.copy() for k in FOOT_ORDER}

    def nominal_offsets(self) -> dict[str, np.ndarray]:
        """Foot (x, y) offsets from the base in the base-yaw frame at the home pose, m."""
        return {k: v.copy() for k, v in self._nominal.items()}

    def nominal_height(self) -> float:
        """Base-frame height above the mean height of the four foot frames at the home pose, m."""
        return self._nominal_height

    def level_pose(self, height_above_feet: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """The base pose "home in attitude" from where the robot stands now (world): the
        base's x, y and heading kept, roll and pitch zero, its height ``height_above_feet``
        (default :meth:`nominal_height`) above the mean height of the IK model's feet."""
        M = self.kin.placement(self.frames.base)
        h = self._nominal_height if height_above_feet is None else height_above_feet
        z_feet = float(np.mean([self.kin.placement(self.frames.feet[k]).translation[2] for k in FOOT_ORDER]))
        p = np.array([M.translation[0], M.translation[1], z_feet + h])
        yaw = self.base_yaw()
        c, s = math.cos(yaw), math.sin(yaw)
        return p, np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])

    def base_yaw(self) -> float:
        R = self.kin.placement(self.frames.base).rotation
        return math.atan2(float(R[1, 0]), float(R[0, 0]))

    def support_points(self, feet: tuple[str, ...]) -> np.ndarray:
        """(k, 2) ground positions of ``feet``: measured if available, else the IK's."""
        if self.measured_feet is not None:
            return np.array([self.measured_feet[k][:2] for k in feet])
        return np.array([self.kin.placement(self.frames.feet[k]).translation[:2] for k in feet])

    def com_xy(self) -> np.ndarray:
        """CoM ground projection: measured if available, else the IK model's."""
        return (self.measured_com if self.measured_com is not None else self.kin.com)[:2].copy()

    def foot_in_contact(self, foot: str) -> bool:
        """Measured contact of ``foot`` (True without a measurement: trust the plan)."""
        m = self.measured
        return m is None or bool(m.foot_contact[FOOT_ORDER.index(foot)])

    def body_settled(self) -> bool:
        """Measured base horizontal speed below ``settle_speed`` (True without a measurement)."""
        m = self.measured
        return (
            m is None
            or math.hypot(float(m.base_lin_vel[0]), float(m.base_lin_vel[1])) < self.config.settle_speed
        )


__all__ = ["RobotReadouts"]
