"""Leg kinematics in the base frame: foot positions and velocities from joint angles and rates.

The model is the robot's URDF with a free-flyer root (as in
:class:`lta_control.wbc.kinematics.KinematicModel`) held at the identity with zero
velocity, so every world quantity of this model *is* a base-frame quantity.
The arm and gripper joints cannot move a foot: they are locked at their neutral
value (``pinocchio.buildReducedModel``), which leaves 12 leg joints and a
cheaper forward-kinematics pass.

Per update::

    p_base_foot[i] = FK_i(q_legs)                       m, base frame
    v_base_foot[i] = J_i(q_legs) q̇_legs                 m/s, base frame (base at rest)
    w_base_foot[i] = angular velocity of the foot link, rad/s, base frame (base at rest)

(``v`` and ``w`` are pinocchio ``LOCAL_WORLD_ALIGNED`` frame velocities of the
foot frames, i.e. J q̇ without building the Jacobians.)
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from robots.description import FOOT_ORDER, RobotDescription

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class LegOdometry:
    """Body-frame foot kinematics of a :class:`RobotDescription` (legs in ``desc.leg_joints`` order).

    Attributes (rewritten in place by :meth:`update`, rows in FOOT_ORDER; views into :attr:`kin`):
        p_base_foot: (4, 3) foot-frame origins in the base frame, m.
        v_base_foot: (4, 3) their velocities due to joint motion, base axes, m/s.
        w_base_foot: (4, 3) foot-link angular velocities due to joint motion, base axes, rad/s.
        p_base_imu: (3,) IMU position in the base frame, m (from the URDF frame
            ``desc.extra["imu_frame"]``; zero when the description names none).
    """

    def __init__(self, desc: RobotDescription) -> None:
        self.desc = desc
        full = pin.buildModelFromXML(desc.urdf_xml, pin.JointModelFreeFlyer())
        names = [j.name for j in desc.joints]
        missing = [n for n in desc.leg_joints if not full.existJointName(n)]
        if missing or len(desc.leg_joints) != 3 * len(FOOT_ORDER):
            raise ValueError(
                f"{desc.name}: leg_joints must be 12 URDF joints in FOOT_ORDER; "
                f"got {len(desc.leg_joints)}, missing from the URDF: {missing}"
            )
        self.n_all = len(names)
        #: positions of the leg joints inside a full ``desc.joints``-order vector
        self.leg_index = np.array([names.index(n) for n in desc.leg_joints])
        lock = [
            full.getJointId(full.names[j])
            for j in range(2, full.njoints)
            if full.names[j] not in desc.leg_joints
        ]
        q_ref = pin.neutral(full)
        self.model: pin.Model = pin.buildReducedModel(full, lock, q_ref) if lock else full
        self.data: pin.Data = self.model.createData()
        m = self.model
        self._iq = np.array([m.idx_qs[m.getJointId(n)] for n in desc.leg_joints])
        self._iv = np.array([m.idx_vs[m.getJointId(n)] for n in desc.leg_joints])
        for k in FOOT_ORDER:
            if not m.existFrame(desc.foot_frames[k]):
                raise ValueError(
                    f"{desc.name}: foot frame {desc.foot_frames[k]!r} ({k}) not in the URDF; "
                    f"frames: {sorted({f.name for f in m.frames})}"
                )
        self.foot_fids = tuple(m.getFrameId(desc.foot_frames[k]) for k in FOOT_ORDER)
        # plain slices instead of index arrays when the layouts allow (they do for our robots)
        self._src = _as_slice(self.leg_index)
        self._dst_q = _as_slice(self._iq)
        self._dst_v = _as_slice(self._iv)
        self._q = pin.neutral(m)  # base at the origin, identity orientation
        self._v = np.zeros(m.nv)  # base at rest
        #: (4, 10) per foot [p (3), v (3), w (3), 1]: the layout the estimator multiplies at once
        self.kin = np.zeros((4, 10))
        self.kin[:, 9] = 1.0
        self.p_base_foot = self.kin[:, 0:3]
        self.v_base_foot = self.kin[:, 3:6]
        self.w_base_foot = self.kin[:, 6:9]
        self._vw = self.kin[:, 3:9]
        imu = desc.extra.get("imu_frame")
        self.p_base_imu = np.zeros(3)
        if imu is not None and m.existFrame(imu):
            pin.framesForwardKinematics(m, self.data, self._q)
            self.p_base_imu = self.data.oMf[m.getFrameId(imu)].translation.copy()
        self.update(np.array([desc.joint(n).home for n in desc.leg_joints]), np.zeros(12))

    def legs(self, x: np.ndarray) -> np.ndarray:
        """The 12 leg values of ``x``: ``x`` itself (12,) or a ``desc.joints``-order vector."""
        n = x.shape[0]
        if n == 12:
            return x
        if n == self.n_all:
            return x[self.leg_index]
        raise ValueError(
            f"{self.desc.name}: joint vector must have 12 (legs) or {self.n_all} (desc.joints) "
            f"entries, got {n}"
        )

    def update(self, q: np.ndarray, dq: np.ndarray) -> None:
        """Foot kinematics at joint positions ``q`` (rad) and rates ``dq`` (rad/s).

        ``q``/``dq``: the 12 leg joints (``desc.leg_joints`` order) or every joint
        (``desc.joints`` order; non-leg entries are ignored).
        """
        m, d = self.model, self.data
        n = q.shape[0]
        if n == self.n_all and dq.shape[0] == n:
            src = self._src
            self._q[self._dst_q] = q[src]
            self._v[self._dst_v] = dq[src]
        else:
            self._q[self._dst_q] = self.legs(q)
            self._v[self._dst_v] = self.legs(dq)
        pin.forwardKinematics(m, d, self._q, self._v)
        P, VW = self.p_base_foot, self._vw
        for i, fid in enumerate(self.foot_fids):
            P[i] = pin.updateFramePlacement(m, d, fid).translation
            VW[i] = pin.getFrameVelocity(m, d, fid, _LWA).vector  # [linear, angular]

    def __repr__(self) -> str:
        return f"LegOdometry({self.desc.name}, {self.model.nv - 6} joints, feet {self.desc.foot_frames})"


def _as_slice(idx: np.ndarray) -> slice | np.ndarray:
    """``idx`` as a slice when it is a contiguous increasing run, else ``idx`` itself."""
    i0 = int(idx[0])
    if np.array_equal(idx, np.arange(i0, i0 + len(idx))):
        return slice(i0, i0 + len(idx))
    return idx
