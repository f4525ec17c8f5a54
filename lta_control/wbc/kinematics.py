"""Kinematic state of the floating-base robot, recomputed once per controller tick.

All quantities are in the *world* frame of the IK model (x forward, y left, z up,
metres). Jacobians are pinocchio ``LOCAL_WORLD_ALIGNED``: rows 0-2 map q̇ to the
linear velocity of the frame origin in world axes, rows 3-5 to the angular
velocity in world axes. Generalised velocity q̇ follows pinocchio's convention:
``[v_base (3, base-local axes), ω_base (3, base-local), joint rates (n)]``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from lta_control.wbc.errors import UnknownFrameError

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@dataclass(frozen=True)
class JointIndex:
    """Where an actuated joint lives in q and q̇ (pinocchio order)."""

    name: str
    iq: int
    iv: int


class KinematicModel:
    """A pinocchio model with a free-flyer base and cached per-tick quantities.

    Call :meth:`update` once per tick with the configuration; afterwards
    :meth:`jacobian`, :meth:`placement`, :attr:`com` and :attr:`J_com` are
    valid for that configuration. Jacobians are cached per frame and per
    update, so several tasks sharing a frame pay once.
    """

    def __init__(self, urdf_xml: str) -> None:
        self.model: pin.Model = pin.buildModelFromXML(urdf_xml, pin.JointModelFreeFlyer())
        self.data: pin.Data = self.model.createData()
        self.nq: int = self.model.nq
        self.nv: int = self.model.nv
        self.joints: dict[str, JointIndex] = {}
        for jid in range(2, self.model.njoints):  # 0 universe, 1 free flyer
            name = self.model.names[jid]
            self.joints[name] = JointIndex(name, self.model.idx_qs[jid], self.model.idx_vs[jid])
        self.q = pin.neutral(self.model)
        self.com = np.zeros(3)
        self.J_com = np.zeros((3, self.nv))
        self._jac_cache: dict[int, np.ndarray] = {}
        self._frame_ids: dict[str, int] = {}
        self.lower = self.model.lowerPositionLimit.copy()
        self.upper = self.model.upperPositionLimit.copy()

    def frame_id(self, name: str) -> int:
        fid = self._frame_ids.get(name)
        if fid is None:
            if not self.model.existFrame(name):
                names = sorted({f.name for f in self.model.frames})
                raise UnknownFrameError(f"unknown frame {name!r}; frames: {names}")
            fid = self.model.getFrameId(name)
            self._frame_ids[name] = fid
        return fid

    def update(self, q: np.ndarray, com: bool = True) -> None:
        """Recompute kinematics, frame placements, CoM and its Jacobian at ``q``.

        ``com=False`` skips the CoM and its Jacobian (left stale) for configurations
        with no CoM task or constraint (the loco-manipulation WBC).
        """
        self.q = q
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        if com:
            # jacobianCenterOfMass re-runs a kinematic pass; cheaper than centerOfMass + separate J.
            self.J_com = pin.jacobianCenterOfMass(self.model, self.data, q, False)
            self.com = self.data.com[0]
        self._jac_cache.clear()

    def placement(self, fid: int) -> pin.SE3:
        """World placement of frame ``fid`` (valid after :meth:`update`)."""
        return self.data.oMf[fid]

    def jacobian(self, fid: int) -> np.ndarray:
        """(6, nv) LOCAL_WORLD_ALIGNED Jacobian of frame ``fid``; read-only, cached."""
        J = self._jac_cache.get(fid)
        if J is None:
            J = pin.getFrameJacobian(self.model, self.data, fid, _LWA)
            J.setflags(write=False)
            self._jac_cache[fid] = J
        return J

    def integrate(self, q: np.ndarray, dq: np.ndarray, dt: float) -> np.ndarray:
        """q ⊕ dq·dt on the configuration manifold."""
        return pin.integrate(self.model, q, dq * dt)

    def q_from_joints(
        self, base_pos: np.ndarray, base_quat_xyzw: np.ndarray, joints: dict[str, float]
    ) -> np.ndarray:
        """Build a configuration from a base pose and joint positions by name."""
        q = pin.neutral(self.model)
        q[0:3] = base_pos
        q[3:7] = base_quat_xyzw
        for name, value in joints.items():
            q[self.joints[name].iq] = value
        return q
