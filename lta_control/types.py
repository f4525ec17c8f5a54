"""Typed data crossing the controller boundary (backends, sources and UIs meet the controller here).

Operator frames: the one frame type every mocap source yields (BVH replay, live suit,
virtual hands). Robot convention throughout: x forward, y left, z up, metres, radians.
Hand poses are expressed in the operator's *hip* frame (origin at the hips joint, axes
turned with the pelvis' heading so that x points where the operator faces).
"""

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
class BaseState:
    """The floating base's state, world frame: position (3,) m, orientation x-y-z-w (4,),
    linear velocity (3,) m/s and angular velocity (3,) rad/s, world axes. What a walker or
    policy acts on, from the estimator or the simulator; ``MeasuredState.base()`` and
    ``EstimatedState.base()`` give theirs (views, no copies)."""

    position: np.ndarray
    quat_xyzw: np.ndarray
    lin_vel: np.ndarray
    ang_vel: np.ndarray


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

    def base(self) -> BaseState:
        """The base part of this measurement (the same arrays)."""
        return BaseState(self.base_pos, self.base_quat, self.base_lin_vel, self.base_ang_vel)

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


#: Digit order used everywhere: thumb, index, middle, ring, pinky.
DIGITS: tuple[str, ...] = ("thumb", "index", "middle", "ring", "pinky")


@dataclass(frozen=True)
class HandPose:
    """A hand (wrist) pose in the hip frame.

    Attributes:
        position: (3,) metres, hip frame.
        rotation: (3, 3) rotation matrix hip-frame <- hand-frame. The hand frame
            is x along the fingers (wrist -> middle knuckle), z out of the back of
            the hand for the right hand (palm normal points -z), y completing.
    """

    position: np.ndarray
    rotation: np.ndarray


@dataclass(frozen=True)
class OperatorFrame:
    """One sample of operator input.

    Attributes:
        t: seconds since the start of the source.
        right_hand, left_hand: hand poses in the hip frame, or None if the
            source has no such hand (or no hips to refer it to).
        head_rotation: (3, 3) hip-frame <- head-frame rotation, or None.
        right_flexion, left_flexion: (5,) signed flexion per digit (thumb..pinky),
            dimensionless: 0 at the digit's open reference posture, 1 at its
            closed (fist) one (``mocap_adapters.digit_flexion``), or None when
            the source has no finger data ("unknown").
        valid: False when the source flagged the sample as malformed; the
            consumer must treat it as missing (hold / TS0 after a timeout).
    """

    t: float
    right_hand: HandPose | None
    left_hand: HandPose | None
    head_rotation: np.ndarray | None = None
    right_flexion: np.ndarray | None = None
    left_flexion: np.ndarray | None = None
    valid: bool = True


#: A hand's posture: one digit per finger (thumb..pinky), 0 = open, 1 = closed.
Code = tuple[int, int, int, int, int]


def code(s: str) -> Code:
    """'01111' -> (0, 1, 1, 1, 1)."""
    if len(s) != 5 or set(s) - {"0", "1"}:
        raise ValueError(f"hand code must be 5 digits of 0/1, got {s!r}")
    return tuple(int(c) for c in s)  # type: ignore[return-value]
