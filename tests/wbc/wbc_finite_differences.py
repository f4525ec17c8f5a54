"""Finite differences shared by the WBC Jacobian tests (``test_wbc_tasks.py``,
``test_wbc_constraint_rows.py``): random in-limit configurations of b1_z1 and central
differences along q ⊕ h v on the configuration manifold (``pin.integrate``).

Positions in m, rotations as world angular velocities in rad/s per unit of v (h in q̇ units · s).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from lta_control.model.robot_frames import RobotFrames
from lta_control.wbc.kinematics import KinematicModel

H = 1e-6  # central-difference step (q̇ units · s)
SEEDS = [0, 1, 2, 3]


def random_q(kin: KinematicModel, frames: RobotFrames, rng: np.random.Generator) -> np.ndarray:
    """Random base pose and every actuated joint uniform inside its (description) limits."""
    q = pin.neutral(kin.model)
    q[:3] = rng.uniform(-0.5, 0.5, 3) + np.array([0.0, 0.0, 0.5])
    quat = rng.normal(size=4)
    q[3:7] = quat / np.linalg.norm(quat)
    lo, hi = frames.lower, frames.upper
    q[7:] = rng.uniform(lo + 0.05 * (hi - lo), hi - 0.05 * (hi - lo))
    return q


def central_diff(kin: KinematicModel, q: np.ndarray, v: np.ndarray, fn) -> np.ndarray:
    """d/dh fn(q ⊕ h v) at h = 0 (fn returns a vector, evaluated after kin.update)."""
    qp = pin.integrate(kin.model, q, H * v)
    qm = pin.integrate(kin.model, q, -H * v)
    kin.update(qp)
    fp = np.array(fn(kin), dtype=float)
    kin.update(qm)
    fm = np.array(fn(kin), dtype=float)
    kin.update(q)
    return (fp - fm) / (2.0 * H)


def rot_central_diff(kin: KinematicModel, q: np.ndarray, v: np.ndarray, rot_fn) -> np.ndarray:
    """World angular velocity of a rotation-valued fn along q ⊕ h v: log3(R+ R-ᵀ)/(2h)."""
    qp = pin.integrate(kin.model, q, H * v)
    qm = pin.integrate(kin.model, q, -H * v)
    kin.update(qp)
    Rp = np.array(rot_fn(kin))
    kin.update(qm)
    Rm = np.array(rot_fn(kin))
    kin.update(q)
    return pin.log3(Rp @ Rm.T) / (2.0 * H)


def assert_close(actual: np.ndarray, expected: np.ndarray, rtol: float = 1e-5) -> None:
    scale = max(float(np.linalg.norm(expected)), 1.0)
    err = float(np.linalg.norm(np.asarray(actual) - np.asarray(expected)))
    assert err <= rtol * scale, f"mismatch {err:.3e} > {rtol:.0e} * {scale:.3e}\n{actual}\n{expected}"


def setup(kin, frames, seed):
    rng = np.random.default_rng(seed)
    q = random_q(kin, frames, rng)
    kin.update(q)
    v = rng.normal(size=kin.nv)
    return rng, q, v
