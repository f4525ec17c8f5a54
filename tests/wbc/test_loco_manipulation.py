"""The loco-manipulation IK-WBC (thesis eqs 6.9-6.16): Jacobians vs finite differences,
eq 6.15's rows by hand, the collision constraint binding, the EE reaching its target.

Real pinocchio kinematics and the real daqp QP at random in-limit configurations of b1_z1.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from lta_control.model.robot_frames import RobotFrames
from lta_control.policies.ee_command import pointing_rotation
from lta_control.wbc.constraints import CollisionConstraint
from lta_control.wbc.kinematics import KinematicModel
from lta_control.wbc.loco_manipulation import LocoManipulationWbc, LocoWbcConfig
from lta_control.wbc.tasks import CartesianLogTask, JointTrackingTask

H = 1e-6


def _random_q(frames: RobotFrames, rng) -> np.ndarray:
    q = frames.home_q()
    q[frames.iq] += rng.uniform(-0.3, 0.3, len(frames.iq))
    q[:3] += rng.uniform(-0.2, 0.2, 3)
    rpy = rng.uniform(-0.3, 0.3, 3)
    q[3:7] = pin.Quaternion(pin.rpy.rpyToMatrix(rpy)).coeffs()
    return q


def _fd(kin: KinematicModel, q: np.ndarray, f) -> np.ndarray:
    """Central difference of f(kin) along each q̇ direction: (k, nv)."""
    cols = []
    for i in range(kin.nv):
        v = np.zeros(kin.nv)
        v[i] = 1.0
        kin.update(pin.integrate(kin.model, q, v * H))
        fp = np.array(f(kin), dtype=float)
        kin.update(pin.integrate(kin.model, q, -v * H))
        fm = np.array(f(kin), dtype=float)
        cols.append((fp - fm) / (2 * H))
    kin.update(q)
    return np.array(cols).T


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_cartesian_log_task_jacobian_and_error(kin, frames, desc, seed: int) -> None:
    rng = np.random.default_rng(seed)
    q = _random_q(frames, rng)
    kin.update(q)
    t = CartesianLogTask(kin, desc.ee_frame, kp=500.0, kd=0.2, dt=0.002)
    M = kin.placement(t.fid)
    t.set_target(
        M.translation + np.array([0.01, -0.02, 0.03]), M.rotation @ pin.exp3(np.array([0.05, 0.0, -0.04]))
    )
    A, b = t.rows(kin)
    J_pos = _fd(kin, q, lambda k: k.placement(t.fid).translation)
    np.testing.assert_allclose(A[:3], J_pos, atol=1e-5)
    R0 = kin.placement(t.fid).rotation.copy()
    J_rot = _fd(kin, q, lambda k: pin.log3(k.placement(t.fid).rotation @ R0.T))  # world-axes rate
    np.testing.assert_allclose(A[3:], J_rot, atol=1e-5)
    # eq 6.14 by hand: (K_p + K_d/δt) e_p and K_p R_EE log(R_EEᵀ R_cmd)
    np.testing.assert_allclose(b[:3], (500.0 + 0.2 / 0.002) * np.array([0.01, -0.02, 0.03]), atol=1e-9)
    e_rot = M.rotation @ pin.log3(M.rotation.T @ t.R_cmd)
    np.testing.assert_allclose(b[3:], 500.0 * e_rot, atol=1e-9)
    np.testing.assert_allclose(e_rot, M.rotation @ np.array([0.05, 0.0, -0.04]), atol=1e-9)


@pytest.mark.parametrize("weight", [1.0, 0.3])
def test_joint_tracking_rows_by_hand(kin, frames, weight: float) -> None:
    q = frames.home_q()
    kin.update(q)
    legs = np.concatenate([frames.leg_iv[k] for k in ("FL", "FR", "RL", "RR")])
    t = JointTrackingTask(kin, legs, kp=0.45, kd=0.001, dt=0.002, weight=weight)
    t.q_ref = q[legs + 1] + 0.01
    t.dq = np.full(12, 2.0)
    A, b = t.rows(kin)
    assert A.shape == (12, kin.nv)
    np.testing.assert_array_equal(A[:, legs], weight * np.eye(12))
    assert np.count_nonzero(A) == 12  # arm and base columns are zero (S of eq 6.15)
    np.testing.assert_allclose(b, weight * (0.45 * 0.01 / 0.002 - 0.001 * 2.0))
    H1, f1 = np.zeros((kin.nv, kin.nv)), np.zeros(kin.nv)
    t.accumulate(kin, H1, f1)
    np.testing.assert_allclose(H1, A.T @ A)
    np.testing.assert_allclose(f1, -A.T @ b)


@pytest.mark.parametrize("seed", [0, 1])
def test_collision_row_is_the_distance_rate(kin, frames, desc, seed: int) -> None:
    q = _random_q(frames, np.random.default_rng(seed))
    kin.update(q)
    c = CollisionConstraint(kin, desc.base_frame, desc.ee_frame, d_influence=5.0, d_security=0.2)
    C, lo, _ = c.rows(kin, 0.002)
    assert c.active
    dist = lambda k: [np.linalg.norm(k.placement(c.bid).translation - k.placement(c.eid).translation)]  # noqa: E731
    np.testing.assert_allclose(C, _fd(kin, q, dist), atol=1e-5)
    assert lo[0] == pytest.approx(-1.0 * (c.distance - 0.2) / (5.0 - 0.2))
    c_far = CollisionConstraint(kin, desc.base_frame, desc.ee_frame, d_influence=0.3, d_security=0.2)
    _, lo2, _ = c_far.rows(kin, 0.002)
    assert c.distance > 0.3 and not c_far.active and lo2[0] < -1e29  # inactive: unbounded row


def _wbc_run(kin, frames, p_target, R_target, ticks: int, collision: bool = True):
    wbc = LocoManipulationWbc(kin, frames)
    if not collision:
        wbc.ik.remove_constraint(wbc.collision)
    q = frames.home_q()
    q_ref = q[wbc.leg_v + 1].copy()
    ds = []
    for _ in range(ticks):
        dq = wbc.solve(q, q_ref, np.zeros(12), p_target, R_target)
        q = kin.integrate(q, dq, 0.002)
        kin.update(q)
        pb, pe = kin.placement(frames.base).translation, kin.placement(frames.ee).translation
        ds.append(float(np.linalg.norm(pb - pe)))
    return wbc, ds


def test_ee_target_inside_the_base_keeps_security_distance(kin, frames) -> None:
    q = frames.home_q()
    kin.update(q)
    R0 = kin.placement(frames.ee).rotation.copy()
    target = q[:3].copy()  # the base origin itself
    wbc, ds = _wbc_run(kin, frames, target, R0, 1500)
    assert wbc.failures == 0
    assert min(ds) >= 0.2 - 1e-3  # d_s = 0.2 m
    _, ds_free = _wbc_run(kin, frames, target, R0, 1500, collision=False)
    assert min(ds_free) < min(ds) - 0.01  # without it the same target is approached closer


@pytest.mark.parametrize("offset", [[0.0, 0.0, 0.0], [0.1, 0.1, -0.1], [-0.1, 0.2, -0.2], [0.2, 0.0, 0.3]])
def test_targets_about_the_nominal_ee_are_reached_pointing(kin, frames, offset) -> None:
    q = frames.home_q()
    kin.update(q)
    target = kin.placement(frames.ee).translation + np.array(offset)
    R = pointing_rotation(target - (q[:3] + np.array([0.0, 0.0, 0.64])))  # the controller's pointing origin
    wbc, _ = _wbc_run(kin, frames, target, R, 1000)
    e = wbc.ee_task.error(kin)
    assert np.linalg.norm(e[:3]) < 2e-3 and np.linalg.norm(e[3:]) < 1e-2
    assert wbc.failures == 0


@pytest.mark.parametrize("posture", [0.0, 0.3])
def test_the_separable_solve_is_the_whole_qp(kin, frames, posture: float) -> None:
    """With the base locked the legs and the arm decouple: ``solve`` (legs clipped in closed
    form, an arm-only QP) gives the whole QP's optimum (``solve_whole``): at random
    configurations (leg rates at their bounds), and along a reach into the base (the
    collision row binding). With and without the arm posture task."""
    wbc = LocoManipulationWbc(kin, frames, LocoWbcConfig(arm_posture_weight=posture))
    assert (wbc.posture_task is not None) == (posture > 0.0)
    rng = np.random.default_rng(7)
    clipped = 0
    worst = 0.0

    def compare(q, q_ref, dq_legs, p, R) -> np.ndarray:
        nonlocal worst
        a = wbc.solve(q, q_ref, dq_legs, p, R).copy()
        b = wbc.solve_whole(q, q_ref, dq_legs, p, R)
        worst = max(worst, float(np.max(np.abs(a - b))))
        return a

    for _ in range(60):
        q = frames.home_q()
        q[frames.iq] += rng.uniform(-0.3, 0.3, len(frames.iq))
        q[:3] += rng.normal(0.0, 0.05, 3)
        q_ref = q[wbc.leg_v + 1] + rng.normal(0.0, 0.3, 12)  # large: some leg rates hit their bounds
        kin.update(q)
        M = kin.placement(frames.ee)
        a = compare(q, q_ref, rng.normal(0.0, 1.0, 12), M.translation + rng.normal(0.0, 0.1, 3), M.rotation)
        lo, hi = wbc.ik.joint_bounds(q)
        legs, llo, lhi = a[wbc.leg_v], lo[wbc.leg_v - 6], hi[wbc.leg_v - 6]
        clipped += int(np.any(np.isclose(legs, llo) | np.isclose(legs, lhi)))
    q = frames.home_q()
    kin.update(q)
    R0 = kin.placement(frames.ee).rotation.copy()
    q_ref = q[wbc.leg_v + 1].copy()
    active = 0
    for _ in range(600):  # the EE target at the base origin, as in the collision test above
        dq = compare(q, q_ref, np.zeros(12), q[:3].copy(), R0)
        active += wbc.collision.active
        q = kin.integrate(q, dq, 0.002)
    assert clipped > 20 and active > 100, (clipped, active)
    assert worst < 1e-8, worst
    assert wbc.failures == 0


def test_joint_rates_and_positions_stay_inside_their_bounds_exactly(kin, frames) -> None:
    """Far and twisted EE targets from configurations near the limits: every q̇ inside the
    solver's joint bounds (no tolerance: daqp's solution is projected onto the box; before,
    it came out up to 1.3e-9 rad/s over) and every integrated joint inside its limits."""
    wbc = LocoManipulationWbc(kin, frames)
    rng = np.random.default_rng(0)
    over = 0.0
    for _ in range(25):
        q = frames.home_q()
        q[frames.iq] += rng.uniform(-0.5, 0.5, len(frames.iq))
        q[7:] = np.clip(q[7:], frames.lower, frames.upper)
        kin.update(q)
        M = kin.placement(frames.ee)
        p, R = M.translation + rng.normal(0.0, 0.5, 3), pin.exp3(rng.normal(0.0, 1.5, 3)) @ M.rotation
        q_ref = q[wbc.leg_v + 1]
        for _ in range(100):
            dq = wbc.solve(q, q_ref, np.zeros(12), p, R)
            lo, hi = wbc.ik.joint_bounds(q)
            over = max(over, float(np.max(dq[6:] - hi)), float(np.max(lo - dq[6:])))
            q = kin.integrate(q, dq, 0.002)
            assert np.all(q[7:] >= frames.lower) and np.all(q[7:] <= frames.upper)
    assert over <= 0.0, over
    assert wbc.failures == 0


def test_the_arm_posture_pull_grows_with_the_ee_error_and_vanishes_at_the_target(kin, frames) -> None:
    """The posture's weight is arm_posture_weight · min(1, |e_p| / arm_posture_full_at_m):
    by hand at several EE errors; one tick toward a target a few cm off differs with and
    without it; and a reachable target, held 2 s from an arm 0.8 rad off home, ends where the
    thesis' QP (posture off) ends, the EE exact."""
    cfg = LocoWbcConfig()
    assert cfg.arm_posture_weight > 0.0 and cfg.arm_posture_full_at_m > 0.0  # on by default
    on = LocoManipulationWbc(kin, frames)
    off = LocoManipulationWbc(kin, frames, LocoWbcConfig(arm_posture_weight=0.0))
    assert off.posture_task is None
    arm = frames.arm_iv + 1
    q0 = frames.home_q()
    q0[arm] += np.array([0.4, 0.3, -0.3, 0.3, 0.3, 0.3])
    kin.update(q0)
    M = kin.placement(frames.ee)
    p0, R0 = M.translation.copy(), M.rotation.copy()
    q_ref = q0[on.leg_v + 1].copy()
    for d in (0.0, 0.005, 0.01, 0.03, 0.05, 0.2):
        p = p0 + np.array([d, 0.0, 0.0])
        dq_on = on.solve(q0, q_ref, np.zeros(12), p, R0).copy()
        w = cfg.arm_posture_weight * min(1.0, d / cfg.arm_posture_full_at_m)
        assert on.posture_task.weight == pytest.approx(w, abs=1e-12), d
        dq_off = off.solve(q0, q_ref, np.zeros(12), p, R0)
        if d == 0.03:  # (from ~5 cm on every arm rate is at its bound, with or without it)
            assert np.linalg.norm(dq_on - dq_off) > 1e-3, d  # the pull is there
    ends = []
    for wbc in (on, off):
        q = q0.copy()
        for _ in range(1000):
            q = kin.integrate(q, wbc.solve(q, q_ref, np.zeros(12), p0, R0), 0.002)
        kin.update(q)
        e = wbc.ee_task.error(kin)
        assert np.linalg.norm(e[:3]) < 1e-4 and np.linalg.norm(e[3:]) < 1e-3
        ends.append(q[arm])
    np.testing.assert_allclose(ends[0], ends[1], atol=1e-3)
    assert on.failures == off.failures == 0
