"""Limb manipulability f(q) = Σ_i sqrt(det(J_i J_iᵀ)) and its gradient (eq 3.11).

Limbs are the four legs (3x3 foot *position* Jacobians: point feet have no
orientation) and the arm (6xk end-effector Jacobian). Each limb's Jacobian
depends only on its own joints, so one central difference perturbs joint ``k`` of
*every* limb at once: the gradient costs ``2 * max_k`` kinematic passes instead
of ``2 * n``. In the 500 Hz loop even that (~12 passes, ~700 µs) would blow
the p99 budget, and the gradient changes slowly, so :class:`ManipulabilityGradient`
refreshes one joint index every ``stride`` calls with a forward difference that
reuses the tick's own Jacobians for f(q): one extra kinematic pass every
``stride`` ticks; the whole gradient is renewed every ``stride * max_k`` ticks
(10 * 6 = 60 ticks = 120 ms at 500 Hz).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from lta_control.wbc.kinematics import KinematicModel

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@dataclass(frozen=True)
class Limb:
    """A kinematic chain: its tip frame, its joints' q̇ indices, which Jacobian rows count."""

    frame: str
    v_indices: tuple[int, ...]
    q_indices: tuple[int, ...]
    position_only: bool


def limb_manipulability(J: np.ndarray) -> float:
    """sqrt(det(J Jᵀ)), clipped at 0 against round-off."""
    return float(np.sqrt(max(np.linalg.det(J @ J.T), 0.0)))


class ManipulabilityGradient:
    """∇f(q) over the actuated joints, refreshed every ``period`` calls."""

    def __init__(self, kin: KinematicModel, limbs: list[Limb], step: float = 1e-5, stride: int = 10) -> None:
        self.kin = kin
        self.limbs = limbs
        self.h = float(step)
        self._data = kin.model.createData()
        self._fids = [kin.frame_id(limb.frame) for limb in limbs]
        # Square limb Jacobian: sqrt(det(J Jᵀ)) = |det J| (cheaper, same value).
        self._square = np.array([(3 if lb.position_only else 6) == len(lb.v_indices) for lb in limbs])
        shapes: dict[tuple[int, bool], list[int]] = {}
        for i, lb in enumerate(limbs):
            shapes.setdefault((len(lb.v_indices), lb.position_only), []).append(i)
        self._groups = [np.array(v) for v in shapes.values()]
        self._slices: list[tuple[slice, slice | np.ndarray]] = []
        for lb in limbs:
            v = np.asarray(lb.v_indices)
            contiguous = v.size and np.array_equal(v, np.arange(v[0], v[0] + v.size))
            cols = slice(int(v[0]), int(v[0]) + v.size) if contiguous else v
            self._slices.append((slice(0, 3) if lb.position_only else slice(0, 6), cols))
        self.stride = int(stride)
        self._grad = np.zeros(kin.nv)
        self._calls = 0
        self.value = 0.0

    def _f_per_limb(self, q: np.ndarray) -> np.ndarray:
        model, data = self.kin.model, self._data
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        return self._f(lambda fid: pin.getFrameJacobian(model, data, fid, _LWA))

    def _f(self, jacobian) -> np.ndarray:
        # np.linalg.det costs ~10 µs per call from Python (more than a 6×6 LU): 3×3
        # limb matrices (legs) use the cofactor formula in floats, others one det each.
        out = np.empty(len(self.limbs))
        for i in range(len(self.limbs)):
            rows, cols = self._slices[i]
            J = jacobian(self._fids[i])[rows, cols]
            if not self._square[i]:
                J = J @ J.T
            if J.shape == (3, 3):
                (a, b, c), (d, e, f), (g, h, k) = J.tolist()
                det = a * (e * k - f * h) - b * (d * k - f * g) + c * (d * h - e * g)
            else:
                det = float(np.linalg.det(J))
            out[i] = abs(det) if self._square[i] else math.sqrt(max(det, 0.0))
        return out

    def compute(self, q: np.ndarray) -> np.ndarray:
        """Full recomputation of ∇f at q (nv-vector, zeros on the base)."""
        grad = np.zeros(self.kin.nv)
        self.value = float(self._f_per_limb(q).sum())
        depth = max(len(limb.q_indices) for limb in self.limbs)
        for k in range(depth):
            qp, qm = q.copy(), q.copy()
            for limb in self.limbs:
                if k < len(limb.q_indices):
                    qp[limb.q_indices[k]] += self.h
                    qm[limb.q_indices[k]] -= self.h
            df = (self._f_per_limb(qp) - self._f_per_limb(qm)) / (2.0 * self.h)
            for i, limb in enumerate(self.limbs):
                if k < len(limb.q_indices):
                    grad[limb.v_indices[k]] = df[i]
        return grad

    def __call__(self, kin: KinematicModel) -> np.ndarray:
        """Gradient with joint index ``calls mod max_k`` of every limb refreshed at kin.q."""
        depth = max(len(limb.q_indices) for limb in self.limbs)
        calls = self._calls
        self._calls += 1
        if calls % self.stride:
            return self._grad
        k = (calls // self.stride) % depth
        f0 = self._f(kin.jacobian)
        self.value = float(f0.sum())
        qp = kin.q.copy()
        for limb in self.limbs:
            if k < len(limb.q_indices):
                qp[limb.q_indices[k]] += self.h
        df = (self._f_per_limb(qp) - f0) / self.h
        for i, limb in enumerate(self.limbs):
            if k < len(limb.q_indices):
                self._grad[limb.v_indices[k]] = df[i]
        return self._grad
