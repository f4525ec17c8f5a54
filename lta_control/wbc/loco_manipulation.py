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

With the base locked the QP separates, and :meth:`LocoManipulationWbc.solve` solves it in
its two parts: no EE or collision row has a leg column (the legs are not on the base → EE
chain) and the base's columns are fixed at zero, so the legs see only their own unit
diagonal (eq 6.15) and box bounds — their optimum is the clipped desired rate — and the
rest is a QP over the arm's joints alone (the EE rows, the collision row when it is
active, the arm's bounds, and the arm posture task that this project adds, see
``LocoWbcConfig.arm_posture_weight``). Same optimum as the whole QP (:meth:`solve_whole`, checked
against it in the tests), at a fraction of its assembly cost (bench/lta_m_tick.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import daqp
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
    #: Not in the thesis: a weak pull of the arm toward its home posture (a joint-tracking
    #: task on the six arm joints, ``arm_posture_kp`` of the error per tick, rows weighted
    #: ``arm_posture_weight``; 0 = off, the thesis' QP). Without it nothing in the QP
    #: prefers one arm configuration over another, and Table 6.1's p_cmd (±0.6 m in z about
    #: the nominal EE) leaves the Z1's reach for part of each period. With it, over Table
    #: 6.1 seeds 0-5, the shipped π_LM's mean p_err fell 13-22 % and θ_err 11-20 % on every
    #: row (falls 16/24, against 20/24 without: within their seed-to-seed spread).
    arm_posture_weight: float = 0.3
    arm_posture_kp: float = 0.01
    #: m: the posture's weight grows linearly with the EE position error up to this, then
    #: stays at ``arm_posture_weight`` (0: always full). A reachable target is met within
    #: a tick (K_p^Cart δt = 1), so there the pull all but vanishes and the EE is exact.
    arm_posture_full_at_m: float = 0.02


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
        rest = np.setdiff1d(np.arange(6, kin.nv), self.leg_v)
        self.posture_task: JointTrackingTask | None = None
        if c.arm_posture_weight > 0.0:  # the arm's joints (not a gripper): toward home
            arm = frames.arm_iv
            self.posture_task = pt = JointTrackingTask(
                kin, arm, c.arm_posture_kp, 0.0, c.dt, name="arm_posture", weight=c.arm_posture_weight
            )
            pt.q_ref = frames.home_q()[arm + 1]
            self.ik.add_task(pt)
            cols = np.searchsorted(rest, arm)  # its columns in the arm QP, and q's entries
            self._post_cols, self._post_q = _as_slice(cols), _as_slice(arm + 1)
            n = len(rest)
            self._post_diag = (
                slice(int(cols[0]) * (n + 1), int(cols[-1]) * (n + 1) + 1, n + 1)
                if isinstance(self._post_cols, slice)
                else cols * (n + 1)
            )  # H's diagonal entries of those columns, in H.flat
            self._post_err = np.empty(len(arm))
        self.collision = self.ik.add_constraint(
            CollisionConstraint(kin, d.base_frame, d.ee_frame, c.d_influence, c.d_security, c.collision_xi)
        )
        self.failures = 0
        # the separable form's index sets (module docstring)
        nv = kin.nv
        self.arm_v = _as_slice(rest)
        self._n_arm = len(rest)
        self._eps_arm = self.ik.tikhonov * np.eye(self._n_arm)
        self._leg_scale = 1.0 / (1.0 + self.ik.tikhonov)
        self._lo = np.empty(nv - 6)
        self._hi = np.empty(nv - 6)
        self._leg_b = self.leg_v - 6  # leg entries of the (nv - 6,) joint bounds
        self._arm_b = _as_slice(rest - 6)
        self._sense_box = np.zeros(self._n_arm, dtype=np.int32)
        self._sense_row = np.zeros(self._n_arm + 1, dtype=np.int32)
        self._no_rows = np.zeros((0, self._n_arm))

    def solve(
        self,
        q: np.ndarray,
        q_ref_legs: np.ndarray,
        dq_legs: np.ndarray,
        p_ref: np.ndarray,
        R_cmd: np.ndarray,
    ) -> np.ndarray:
        """q̇ (nv,) at configuration ``q`` (pinocchio order); zero when the QP fails
        (counted in :attr:`failures`: the set-points then hold). The separable form
        (module docstring)."""
        ik = self.ik
        cons = ik.constraints
        with_collision = len(cons) == 1 and cons[0] is self.collision
        n_tasks = 2 if self.posture_task is None else 3
        if len(ik.tasks) != n_tasks or not (with_collision or not cons):  # composed otherwise: the whole QP
            return self.solve_whole(q, q_ref_legs, dq_legs, p_ref, R_cmd)
        kin = self.kin
        self._set_targets(q, q_ref_legs, dq_legs, p_ref, R_cmd)
        lo, hi = self._lo, self._hi
        ik._joint_bounds_into(kin.q, lo, hi)
        dq = np.zeros(kin.nv)
        # legs: H = (1 + ε) I, f = -desired, box bounds → the clipped optimum
        legs = self.leg_task.desired_rates(kin)
        legs *= self._leg_scale
        np.minimum(legs, hi[self._leg_b], out=legs)
        np.maximum(legs, lo[self._leg_b], out=legs)
        # arm: the EE rows (and the collision row when active) over the arm's columns
        ee = self.ee_task
        b = ee.error(kin)
        b[:3] *= ee.kp + ee.kd / ee.dt  # eq 6.14's b, as CartesianLogTask.rows
        b[3:] *= ee.kp
        b *= ee._w
        Ja = kin.jacobian(ee.fid)[:, self.arm_v] * ee._wcol
        H = Ja.T @ Ja
        H += self._eps_arm
        f = -(b @ Ja)
        pt = self.posture_task
        if pt is not None and pt.weight > 0.0:  # unit-diagonal rows on the arm's columns, weighted
            w2 = pt.weight * pt.weight
            H.flat[self._post_diag] += w2
            e = self._post_err  # w² · desired_rates (its K_d is 0: no q̇ term)
            np.subtract(pt.q_ref, kin.q[self._post_q], out=e)
            e *= w2 * pt.kp / pt.dt
            f[self._post_cols] -= e
        blo, bhi = lo[self._arm_b], hi[self._arm_b]
        if with_collision and self._collision_near(kin):
            C, c_lo, c_hi = self.collision.rows(kin, ik.dt)
        if with_collision and self.collision.active:
            rows, sense = np.ascontiguousarray(C[:, self.arm_v]), self._sense_row
            blo, bhi = np.concatenate((blo, c_lo)), np.concatenate((bhi, c_hi))
        else:
            rows, sense = self._no_rows, self._sense_box
        x, _, exitflag, _ = daqp.solve(H, f, rows, bhi, blo, sense)
        ik.last_exitflag = int(exitflag)
        try:
            InfeasibleQPError.check(np.asarray(x), exitflag, [c.name for c in ik.constraints])
        except InfeasibleQPError:
            self.failures += 1
            return np.zeros(kin.nv)
        # daqp meets the box to its primal tolerance (1e-9 rad/s over, in a fuzz): project
        # onto it, as WholeBodyIK does, so the joint limits hold exactly
        x = np.asarray(x)
        n = self._n_arm
        np.maximum(x, blo[:n], out=x)
        np.minimum(x, bhi[:n], out=x)
        dq[self.leg_v] = legs
        dq[self.arm_v] = x
        ik.last_dq = dq
        return dq

    def _set_targets(
        self, q: np.ndarray, q_ref_legs: np.ndarray, dq_legs: np.ndarray, p_ref: np.ndarray, R_cmd: np.ndarray
    ) -> None:
        """Kinematics at ``q`` and this tick's targets, for either form of the solve."""
        kin = self.kin
        kin.update(q, com=False)  # no CoM task or constraint here (§6.2.2)
        self.leg_task.q_ref = q_ref_legs
        self.leg_task.dq = dq_legs
        self.ee_task.set_target(p_ref, R_cmd)
        pt, c = self.posture_task, self.config
        if pt is not None:
            w = c.arm_posture_weight
            if c.arm_posture_full_at_m > 0.0:
                pe = kin.placement(self.ee_task.fid).translation
                dx, dy, dz = float(p_ref[0] - pe[0]), float(p_ref[1] - pe[1]), float(p_ref[2] - pe[2])
                w *= min(1.0, math.sqrt(dx * dx + dy * dy + dz * dz) / c.arm_posture_full_at_m)
            pt.weight = w

    def _collision_near(self, kin: KinematicModel) -> bool:
        """Whether the EE is inside the collision constraint's influence distance (its row
        is then built); beyond, the row is unbounded, and only its state is updated here."""
        c = self.collision
        pb = kin.placement(c.bid).translation
        pe = kin.placement(c.eid).translation
        dx, dy, dz = float(pb[0] - pe[0]), float(pb[1] - pe[1]), float(pb[2] - pe[2])
        d = math.sqrt(dx * dx + dy * dy + dz * dz)
        if d >= c.d_i:
            c.distance, c.active = d, False
            return False
        return True

    def solve_whole(
        self,
        q: np.ndarray,
        q_ref_legs: np.ndarray,
        dq_legs: np.ndarray,
        p_ref: np.ndarray,
        R_cmd: np.ndarray,
    ) -> np.ndarray:
        """:meth:`solve` as one QP over every q̇ (the library's generic assembly): the
        reference the separable form is tested against."""
        self._set_targets(q, q_ref_legs, dq_legs, p_ref, R_cmd)
        try:
            return self.ik.solve()
        except InfeasibleQPError:
            self.failures += 1
            return np.zeros(self.kin.nv)


def _as_slice(idx: np.ndarray) -> slice | np.ndarray:
    """``idx`` as a slice when it is a contiguous increasing run (cheaper indexing)."""
    i0 = int(idx[0])
    if np.array_equal(idx, np.arange(i0, i0 + len(idx))):
        return slice(i0, i0 + len(idx))
    return idx
