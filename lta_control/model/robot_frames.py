"""Index maps between a RobotDescription and the pinocchio model (by name, never by index)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lta_control.wbc.kinematics import KinematicModel
from lta_control.wbc.manipulability import Limb
from robots.description import FOOT_ORDER, RobotDescription


@dataclass
class RobotFrames:
    """Frame ids, joint index arrays and limits of one robot in the IK model.

    Arrays ``iq``/``iv`` give, for each joint of ``desc.joints`` (in that order),
    its index in q and q̇. Limits are in q̇ order of the actuated joints
    (length nv - 6).
    """

    desc: RobotDescription
    kin: KinematicModel

    def __post_init__(self) -> None:
        kin, desc = self.kin, self.desc
        missing = [j.name for j in desc.joints if j.name not in kin.joints]
        if missing:
            raise KeyError(f"robot {desc.name!r}: joints {missing} not in the URDF model")
        self.iq = np.array([kin.joints[j.name].iq for j in desc.joints])
        self.iv = np.array([kin.joints[j.name].iv for j in desc.joints])
        self.feet = {k: kin.frame_id(desc.foot_frames[k]) for k in FOOT_ORDER}
        self.base = kin.frame_id(desc.base_frame)
        self.ee = kin.frame_id(desc.ee_frame)
        self.camera = kin.frame_id(desc.camera_frame)
        n = kin.nv - 6
        self.lower = np.full(n, -np.pi)
        self.upper = np.full(n, np.pi)
        self.velocity = np.full(n, 0.0)  # joints absent from desc.joints stay locked
        for j, v in zip(desc.joints, self.iv, strict=True):
            self.lower[v - 6], self.upper[v - 6], self.velocity[v - 6] = j.lower, j.upper, j.velocity
        if desc.gripper_joint is not None:
            self.gripper_iq = kin.joints[desc.gripper_joint].iq
            self.velocity[kin.joints[desc.gripper_joint].iv - 6] = 0.0  # commanded directly, not by the IK
        else:
            self.gripper_iq = None
        self.kp = np.array([j.kp for j in desc.joints])
        self.kd = np.array([j.kd for j in desc.joints])
        self.effort = np.array([j.effort for j in desc.joints])
        self.arm_iv = np.array([kin.joints[n].iv for n in desc.arm_joints])
        self.leg_iv = {
            k: np.array([kin.joints[n].iv for n in desc.leg_joints[3 * i : 3 * i + 3]])
            for i, k in enumerate(FOOT_ORDER)
        }

    def limbs(self) -> list[Limb]:
        """The manipulability limbs: each leg (to its foot) and the arm (to the EE), with
        their q̇ and q indices."""
        desc = self.desc
        limbs = [
            Limb(
                desc.foot_frames[k],
                tuple(int(i) for i in self.leg_iv[k]),
                tuple(int(i) + 1 for i in self.leg_iv[k]),
                True,
            )
            for k in FOOT_ORDER
        ]
        arm = self.arm_iv
        limbs.append(Limb(desc.ee_frame, tuple(int(i) for i in arm), tuple(int(i) + 1 for i in arm), False))
        return limbs

    def home_q(self) -> np.ndarray:
        """Home configuration: base at home height, level, joints at home."""
        q = self.kin.q_from_joints(
            np.array([0.0, 0.0, self.desc.home_base_height]),
            np.array([0.0, 0.0, 0.0, 1.0]),
            {j.name: j.home for j in self.desc.joints},
        )
        if self.gripper_iq is not None:
            q[self.gripper_iq] = self.desc.gripper_open
        return q

    def joints_of(self, q: np.ndarray) -> np.ndarray:
        """Actuated joint positions in desc.joints order."""
        return q[self.iq]
