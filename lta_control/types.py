"""Typed data crossing the controller boundary (backends and UIs meet the controller here)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class JointCommand:
    """PD set-point per actuated joint, in ``RobotDescription.joints`` order.

    τ = kp (q - q_meas) + kd (dq - dq_meas) + tau_ff, clipped to the effort limit.
    Units: rad, rad/s, N m, N m/rad, N m s/rad.
    """

    q: np.ndarray
    dq: np.ndarray
    tau_ff: np.ndarray
    kp: np.ndarray
    kd: np.ndarray


@dataclass
class MeasuredState:
    """Robot state as a backend reports it (world frame, m, rad).

    t is the backend's own time stamp, s. base_quat is x-y-z-w. Joint arrays are in
    ``RobotDescription.joints`` order. foot_contact and foot_force follow ``FOOT_ORDER``.
    tau: the joint torques last applied, N m; imu: the IMU sample taken with this state;
    foot_force: normal contact force per foot, N (None where a backend has no such sensor).
    """

    t: float
    base_pos: np.ndarray
    base_quat: np.ndarray
    base_lin_vel: np.ndarray
    base_ang_vel: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    foot_contact: np.ndarray
    tau: np.ndarray | None = None
    imu: ImuSample | None = None
    foot_force: np.ndarray | None = None

    def configuration(self) -> np.ndarray:
        """pinocchio configuration [base xyz, quat xyzw, joints] of the measured robot."""
        return np.concatenate((self.base_pos, self.base_quat, self.q))


@dataclass(frozen=True)
class ImuSample:
    """One inertial measurement, in the IMU's axes (= the base frame in our MJCF).

    gyro: (3,) angular velocity, rad/s. acc: (3,) specific force (acceleration
    minus gravity, so +9.81 along the body's up axis at rest), m/s².
    """

    gyro: np.ndarray
    acc: np.ndarray
