"""WBC constraint rows (thesis eqs 3.3, 3.7, 3.12): world, rolling and local halts and the CoM
polygon, Jacobians vs finite differences. Tasks: ``test_wbc_tasks.py``.

Every row block ``A`` (tasks) or ``C`` (constraints) is checked against a central
difference of the quantity it claims to differentiate, taken on the configuration
manifold with ``pin.integrate`` (q ⊕ h v), at random in-limit configurations of
b1_z1. Real pinocchio kinematics and the real daqp QP; no mocks.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from wbc_finite_differences import SEEDS, assert_close, central_diff, rot_central_diff, setup

from lta_control.wbc.constraints import ComPolygonConstraint, HaltConstraint
from lta_control.wbc.support_polygon import support_halfplanes

# -- HaltConstraint (eqs 3.3, 3.12) ------------------------------------------------------------


@pytest.mark.parametrize("seed", SEEDS)
def test_world_halt_rows_match_finite_differences(kin, frames, desc, seed):
    _rng, q, v = setup(kin, frames, seed)
    halt = HaltConstraint(kin, desc.ee_frame, np.ones(6, dtype=bool))
    C, lo, hi = halt.rows(kin, 0.002)
    assert C.shape == (6, kin.nv)
    assert np.array_equal(lo, hi)  # equality
    assert np.allclose(lo, 0.0, atol=1e-12)  # latched here: no drift yet
    dp = central_diff(kin, q, v, lambda k: k.placement(halt.fid).translation)
    omega = rot_central_diff(kin, q, v, lambda k: k.placement(halt.fid).rotation)
    assert_close(C @ v, np.concatenate([dp, omega]))
    # Masked rows: only y and yaw.
    halt2 = HaltConstraint(kin, desc.ee_frame, np.array([0, 1, 0, 0, 0, 1], dtype=bool), name="h2")
    C2, _, _ = halt2.rows(kin, 0.002)
    assert np.allclose(C2, C[[1, 5]])


@pytest.mark.parametrize("seed", SEEDS[:2])
def test_world_halt_drift_correction(kin, frames, desc, seed):
    _rng, q, v = setup(kin, frames, seed)
    halt = HaltConstraint(kin, desc.foot_frames["FL"], np.ones(6, dtype=bool), correction_gain=20.0)
    M0 = kin.placement(halt.fid).copy()
    q2 = pin.integrate(kin.model, q, 1e-3 * v)
    kin.update(q2)
    _, lo, _hi = halt.rows(kin, 0.002)
    M = kin.placement(halt.fid)
    assert np.allclose(lo[:3], 20.0 * (M0.translation - M.translation), atol=1e-12)
    assert np.allclose(lo[3:], 20.0 * pin.log3(M0.rotation @ M.rotation.T), atol=1e-12)
    assert np.linalg.norm(lo) > 0.0


@pytest.mark.parametrize("seed", SEEDS)
def test_rolling_halt_rows_are_sole_point_velocity(kin, frames, desc, seed):
    _rng, q, v = setup(kin, frames, seed)
    r = desc.foot_radius
    halt = HaltConstraint(kin, desc.foot_frames["RL"], np.array([1, 1, 1, 0, 0, 0], bool), rolling_radius=r)
    C, _lo, _hi = halt.rows(kin, 0.002)
    assert C.shape == (3, kin.nv)
    # The material point at the bottom of the sphere: rigidly attached to the foot frame.
    M0 = kin.placement(halt.fid)
    offset_local = M0.rotation.T @ np.array([0.0, 0.0, -r])
    dp = central_diff(
        kin, q, v, lambda k: k.placement(halt.fid).translation + k.placement(halt.fid).rotation @ offset_local
    )
    assert_close(C @ v, dp)
    # Differs from the sphere-centre velocity whenever the shank rotates.
    centre = central_diff(kin, q, v, lambda k: k.placement(halt.fid).translation)
    assert np.linalg.norm(C @ v - centre) > 1e-3


def test_rolling_halt_rejects_orientation_or_local(kin, frames, desc):
    kin.update(frames.home_q())
    with pytest.raises(ValueError):
        HaltConstraint(kin, desc.foot_frames["FL"], np.ones(6, bool), rolling_radius=0.02)
    with pytest.raises(ValueError):
        HaltConstraint(
            kin,
            desc.foot_frames["FL"],
            np.array([1, 1, 1, 0, 0, 0], bool),
            relative_to="trunk",
            rolling_radius=0.02,
        )


def test_rolling_halt_lock_follows_rolling(kin, frames, desc):
    q = frames.home_q()
    kin.update(q)
    r = desc.foot_radius
    halt = HaltConstraint(kin, desc.foot_frames["FL"], np.array([1, 1, 1, 0, 0, 0], bool), rolling_radius=r)
    p0 = halt.p_lock.copy()
    fid = halt.fid
    dq = np.zeros(kin.nv)
    dq[kin.joints["FL_thigh_joint"].iv] = 1.0  # pitches the shank about y
    omega = kin.jacobian(fid)[3:] @ dq
    halt.advance(kin, dq, 0.01)
    # A sphere rolling with ω has its centre moving by -(r ẑ) × ω · dt.
    assert np.allclose(halt.p_lock - p0, -np.cross([0.0, 0.0, r], omega) * 0.01, atol=1e-12)
    assert abs(halt.p_lock[0] - p0[0]) > 1e-5


@pytest.mark.parametrize("seed", SEEDS)
def test_local_halt_rows_match_finite_differences(kin, frames, desc, seed):
    rng, q, v = setup(kin, frames, seed)
    halt = HaltConstraint(kin, desc.ee_frame, np.ones(6, dtype=bool), relative_to=desc.base_frame)
    assert halt.name == f"halt:{desc.ee_frame}@{desc.base_frame}"
    C, lo, hi = halt.rows(kin, 0.002)
    assert np.allclose(lo, 0.0, atol=1e-12) and np.array_equal(lo, hi)
    fid, rid = halt.fid, halt.rid
    R_B0 = kin.placement(rid).rotation.copy()

    def rel_pos(k):
        B, M = k.placement(rid), k.placement(fid)
        return B.rotation.T @ (M.translation - B.translation)

    def rel_rot(k):
        return k.placement(rid).rotation.T @ k.placement(fid).rotation

    # (J_halt - J_local) q̇: the frame's velocity relative to the attached point, world axes.
    dp = R_B0 @ central_diff(kin, q, v, rel_pos)
    # Rel = R_Bᵀ R_M, so log3(Rel+ Rel-ᵀ)/(2h) = R_Bᵀ (ω_M - ω_B): base axes, rotate to world.
    dw = R_B0 @ rot_central_diff(kin, q, v, rel_rot)
    assert_close(C[:3] @ v, dp)
    assert_close(C[3:] @ v, dw)
    # Pure base motion (all joints still) leaves the relative pose unchanged: C v = 0.
    v_base = np.zeros(kin.nv)
    v_base[:6] = rng.normal(size=6)
    assert np.linalg.norm(C @ v_base) < 1e-9
    assert np.linalg.norm(C @ v) > 1e-3


# -- ComPolygonConstraint (eq 3.7) -------------------------------------------------------------


@pytest.mark.parametrize("seed", SEEDS)
def test_com_polygon_rows_match_finite_differences(kin, frames, seed):
    _rng, q, v = setup(kin, frames, seed)
    c_xy = kin.com[:2]
    verts = c_xy + np.array([[0.3, 0.2], [-0.3, 0.25], [-0.25, -0.3], [0.35, -0.2]])
    con = ComPolygonConstraint(verts, margin=0.02, recovery_speed=0.05)
    dt = 0.002
    C, lo, hi = con.rows(kin, dt)
    N, d = support_halfplanes(verts, 0.02)
    assert C.shape == (4, kin.nv)
    dn = central_diff(kin, q, v, lambda k: N @ k.com[:2])
    assert_close(C @ v, dn)
    assert np.allclose(hi, (d - N @ c_xy) / dt)
    assert np.all(lo < -1e20)


def test_com_polygon_bound_clamps_to_recovery_speed_outside(kin, frames):
    kin.update(frames.home_q())
    c = kin.com[:2]
    verts = c + np.array([[0.1, 0.1], [0.3, 0.1], [0.3, 0.3], [0.1, 0.3]])  # CoM outside
    con = ComPolygonConstraint(verts, margin=0.0, recovery_speed=0.07)
    _, _, hi = con.rows(kin, 0.002)
    # Edges the CoM is beyond are bounded at -recovery_speed (not at -distance/dt).
    N, d = support_halfplanes(verts, 0.0)
    slack = d - N @ c
    assert np.all(slack[slack < 0] < -0.05)
    assert np.allclose(hi[slack < 0], -0.07)
    assert np.allclose(hi[slack >= 0], slack[slack >= 0] / 0.002)
