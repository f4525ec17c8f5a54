"""Forward kinematics of the *measured* robot, beside the IK model's own configuration.

The controller integrates its IK configuration open loop; what the robot really does
reaches it as a :class:`~lta_control.types.MeasuredState`. This places the measured
robot's CoM, feet and EE (world frame, metres), and pulls the IK's floating base toward
the measured one.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from lta_control.model.robot_frames import RobotFrames
from lta_control.types import MeasuredState
from lta_control.wbc.kinematics import KinematicModel


class MeasuredKinematics:
    """The measured configuration's CoM, foot centres and EE, by pinocchio."""

    def __init__(self, kin: KinematicModel, frames: RobotFrames) -> None:
        self.model, self.frames = kin.model, frames
        self.data = kin.model.createData()
        self._q = pin.neutral(kin.model)

    def update(self, m: MeasuredState) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """(CoM (3,), foot name -> centre (3,)) of the measured robot; the EE is placed too."""
        q = self._q
        q[:3], q[3:7] = m.base_pos, m.base_quat
        q[self.frames.iq] = m.q
        model, data = self.model, self.data
        # centerOfMass runs the forward kinematics; then only the frames used are placed
        # (the feet and the EE): the model has ~80 frames.
        com = pin.centerOfMass(model, data, q, False).copy()
        upd = pin.updateFramePlacement
        feet = {k: upd(model, data, fid).translation.copy() for k, fid in self.frames.feet.items()}
        upd(model, data, self.frames.ee)
        return com, feet

    def ee_position(self) -> np.ndarray:
        """The measured EE position (3,) as of the last :meth:`update`, m."""
        return self.data.oMf[self.frames.ee].translation.copy()


def pull_base_toward(q: np.ndarray, m: MeasuredState, gain: float) -> None:
    """Move the floating base of the IK configuration ``q`` (in place) a fraction ``gain``
    (per call, 0..1) of the way to the measured base pose, on SE(3); 1 resets it."""
    if gain >= 1.0:
        q[:3], q[3:7] = m.base_pos, m.base_quat
        return
    M_ik = pin.XYZQUATToSE3(q[:7])
    M_meas = pin.XYZQUATToSE3(np.concatenate([m.base_pos, m.base_quat]))
    q[:7] = pin.SE3ToXYZQUAT(M_ik * pin.exp6(gain * pin.log6(M_ik.inverse() * M_meas)))
