"""The loco-manipulation configuration of the IK-WBC, thesis §6.2.2 (eqs 6.9-6.16).

Same solver and library as the teleoperation configuration (``solver.WholeBodyIK``), other
tasks: an EE Cartesian task with a log-map orientation error (eq 6.14), a joint-tracking
task on the policy's leg references (eq 6.15), the base-EE collision constraint (eq 6.16),
and the solver's joint velocity and position bounds (eqs 6.11-6.12). No halt, no CoM task,
no CoM polygon (§6.2.2: the legs follow the policy's joint references; running has flight
phases).

The IK model's floating base is set to the estimated base pose each tick and *locked*
(its six q̇ entries fixed at zero): the base moves by the legs pushing on the ground, which
the policy decides; a free base would let the QP "reach" the EE target by moving a base
it does not control. The joints are the IK's own integrated set-points (smooth, as in the
teleoperation configuration), so the leg task low-passes ``q_ref`` at K_p^Jnt = 0.45 per tick.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lta_control.model.robot_frames import RobotFrames
from lta_control.wbc.constraints import CollisionConstraint
from lta_control.wbc.errors import InfeasibleQPError
from lta_control.wbc.kinematics import KinematicModel
from lta_control.wbc.solver import JointLimits, WholeBodyIK
from lta_control.wbc.tasks import CartesianLogTask, JointTrackingTask
from robots.description import FOOT_ORDER


@dataclass(frozen=True)
class LocoWbcConfig:
    """Thesis values (§6.2.2); units in the task/constraint docstrings."""

    dt: float = 0.002
    kp_cart: float = 500.0
    kd_cart: float = 0.0
    kp_joint: float = 0.45
    kd_joint: float = 0.001
    d_influence: float = 0.3
    d_security: float = 0.2
    collision_xi: float = 1.0
    #: Orientation rows' weight against the position rows (thesis: none, i.e. 1). The Z1's
    #: wrist cannot point at every reachable target (joint4's limit binds for targets at or
    #: below the shoulder), and at equal weight the QP then trades ~0.13 m of position for
    #: 0.06 rad of orientation (measured at the home EE); 0.2 keeps the position exact and
    #: the orientation as close as the wrist allows.
    rot_weight: float = 0.2


class LocoManipulationWbc:
    """One QP per tick: the EE on (p_ref, R_cmd), the legs on q_ref, the EE off the base."""

    def __init__(self, kin: KinematicModel, frames: RobotFrames, config: LocoWbcConfig | None = None) -> None:
        self.config = c = config or LocoWbcConfig()
        self.kin, self.frames = kin, frames
        self.ik = WholeBodyIK(kin, JointLimits(frames.lower, frames.upper, frames.velocity), c.dt)
        self.ik.lock(np.arange(6))
        d = frames.desc
        self.leg_v = np.concatenate([frames.leg_iv[k] for k in FOOT_ORDER])
        self.ee_task = self.ik.add_task(
            CartesianLogTask(kin, d.ee_frame, c.kp_cart, c.kd_cart, c.dt, rot_weight=c.rot_weight)
        )
        self.leg_task = self.ik.add_task(JointTrackingTask(kin, self.leg_v, c.kp_joint, c.kd_joint, c.dt))
        self.collision = self.ik.add_constraint(
            CollisionConstraint(kin, d.base_frame, d.ee_frame, c.d_influence, c.d_security, c.collision_xi)
        )
        self.failures = 0

    def solve(
        self,
        q: np.ndarray,
        q_ref_legs: np.ndarray,
        dq_legs: np.ndarray,
        p_ref: np.ndarray,
        R_cmd: np.ndarray,
    ) -> np.ndarray:
        """q̇ (nv,) at configuration ``q`` (pinocchio order); zero when the QP fails
        (counted in :attr:`failures`: the set-points then hold)."""
        self.kin.update(q, com=False)  # no CoM task or constraint here (§6.2.2)
        self.leg_task.q_ref = q_ref_legs
        self.leg_task.dq = dq_legs
        self.ee_task.set_target(p_ref, R_cmd)
        try:
            return self.ik.solve()
        except InfeasibleQPError:
            self.failures += 1
            return np.zeros(self.kin.nv)
