"""WBC tasks (thesis eqs 3.9-3.11): frame, CoM, joint and posture tasks and the manipulability
gradient, Jacobians vs finite differences. Constraint rows: ``test_wbc_constraint_rows.py``.

Every row block ``A`` (tasks) or ``C`` (constraints) is checked against a central
difference of the quantity it claims to differentiate, taken on the configuration
manifold with ``pin.integrate`` (q ⊕ h v), at random in-limit configurations of
b1_z1. Real pinocchio kinematics and the real daqp QP; no mocks.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from wbc_finite_differences import SEEDS, assert_close, central_diff, random_q, rot_central_diff, setup

from lta_control.model.robot_frames import RobotFrames
from lta_control.wbc.kinematics import KinematicModel
from lta_control.wbc.manipulability import Limb, ManipulabilityGradient, limb_manipulability
from lta_control.wbc.solver import JointLimits, WholeBodyIK
from lta_control.wbc.tasks import ComTask, FrameTask, JointTask, PostureTask

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


# -- FrameTask --------------------------------------------------------------------------------


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("frame_attr", ["ee", "base", "FL"])
def test_frame_task_position_rows_match_finite_differences(kin, frames, desc, seed, frame_attr):
    rng, q, v = setup(kin, frames, seed)
    frame = desc.foot_frames["FL"] if frame_attr == "FL" else getattr(desc, f"{frame_attr}_frame")
    w = np.array([2.0, 3.0, 0.5, 0.0, 0.0, 0.0])
    task = FrameTask(kin, frame, w, gain=7.0)
    task.set_target(rng.normal(size=3), pin.exp3(rng.normal(size=3)))
    A, b = task.rows(kin)
    assert A.shape == (3, kin.nv) and b.shape == (3,)
    # e = p_target - p(q): d e / dh = -J_lin v, so A v = -w ⊙ de/dh.
    de = central_diff(kin, q, v, lambda k: task.error(k)[:3])
    assert_close(A @ v, -w[:3] * de)
    assert np.allclose(b, w[:3] * 7.0 * task.error(kin)[:3], rtol=0, atol=1e-12)


@pytest.mark.parametrize("seed", SEEDS)
def test_frame_task_orientation_rows_match_finite_differences(kin, frames, desc, seed):
    _rng, q, v = setup(kin, frames, seed)
    w = np.array([0.0, 0.0, 0.0, 1.0, 2.0, 4.0])
    task = FrameTask(kin, desc.ee_frame, w, gain=3.0)  # target latched at the current pose
    A, b = task.rows(kin)
    assert A.shape == (3, kin.nv)
    # The angular rows are the world angular velocity of the frame ...
    omega = rot_central_diff(kin, q, v, lambda k: k.placement(task.fid).rotation)
    assert_close(A @ v, w[3:] * omega)
    # ... and, at the target, minus the derivative of the log3 error.
    de = central_diff(kin, q, v, lambda k: task.error(k)[3:])
    assert_close(A @ v, -w[3:] * de)
    assert np.allclose(b, 0.0, atol=1e-12)


@pytest.mark.parametrize("seed", SEEDS)
def test_frame_task_full_6d_rows_match_finite_differences(kin, frames, desc, seed):
    rng, q, v = setup(kin, frames, seed)
    w = np.array([1.0, 2.0, 3.0, 0.5, 0.7, 0.9])
    task = FrameTask(kin, desc.foot_frames["RR"], w, gain=5.0)
    p_t = kin.placement(task.fid).translation + rng.normal(scale=0.1, size=3)
    task.set_target(p_t, kin.placement(task.fid).rotation, v=np.arange(6.0))
    A, b = task.rows(kin)
    assert A.shape == (6, kin.nv)
    dp = central_diff(kin, q, v, lambda k: k.placement(task.fid).translation)
    omega = rot_central_diff(kin, q, v, lambda k: k.placement(task.fid).rotation)
    assert_close(A @ v, w * np.concatenate([dp, omega]))
    assert_close(b, w * (np.arange(6.0) + 5.0 * task.error(kin)), rtol=1e-12)


@pytest.mark.parametrize("seed", SEEDS)
def test_frame_error_is_zero_at_target(kin, frames, desc, seed):
    rng, q, _ = setup(kin, frames, seed)
    task = FrameTask(kin, desc.ee_frame, np.ones(6), gain=1.0)
    assert np.allclose(task.error(kin), 0.0, atol=1e-12)
    # A target taken from another configuration is reached exactly there.
    q2 = random_q(kin, frames, rng)
    kin.update(q2)
    M = kin.placement(task.fid)
    task.set_target(M.translation.copy(), M.rotation.copy())
    kin.update(q)
    assert np.linalg.norm(task.error(kin)) > 1e-3
    kin.update(q2)
    assert np.allclose(task.error(kin), 0.0, atol=1e-12)
    _A, b = task.rows(kin)
    assert np.allclose(b, 0.0, atol=1e-12)


def test_frame_error_orientation_is_shortest_rotation(kin, frames, desc):
    kin.update(frames.home_q())
    task = FrameTask(kin, desc.ee_frame, np.ones(6), gain=1.0)
    R = kin.placement(task.fid).rotation
    axis = np.array([0.0, 0.6, 0.8])
    task.set_target(kin.placement(task.fid).translation, pin.exp3(1.2 * axis) @ R)
    assert np.allclose(task.error(kin)[3:], 1.2 * axis, atol=1e-12)
    # 3.0 rad one way is 3.0 rad; 3.5 rad is shorter the other way (2π - 3.5).
    task.set_target(kin.placement(task.fid).translation, pin.exp3(3.5 * axis) @ R)
    assert np.allclose(task.error(kin)[3:], -(2 * np.pi - 3.5) * axis, atol=1e-9)


def _limits(frames: RobotFrames) -> JointLimits:
    return JointLimits(frames.lower, frames.upper, frames.velocity)


@pytest.mark.parametrize("lock_base", [False, True])
def test_single_frame_task_converges_monotonically(kin, frames, desc, lock_base):
    q_home = frames.home_q()
    # Target: the EE pose at a nearby configuration (reachable with the arm alone).
    q_goal = q_home.copy()
    arm_q = frames.arm_iv + 1
    q_goal[arm_q] += np.array([0.3, -0.2, 0.2, 0.25, -0.3, 0.4])
    kin.update(q_goal)
    fid = kin.frame_id(desc.ee_frame)
    M_goal = kin.placement(fid).copy()
    kin.update(q_home)
    dt = 0.01
    ik = WholeBodyIK(kin, _limits(frames), dt)
    task = ik.add_task(FrameTask(kin, desc.ee_frame, np.ones(6), gain=50.0))
    task.set_target(M_goal.translation, M_goal.rotation)
    if lock_base:
        ik.lock(range(6))
    q = q_home.copy()
    errors = [float(np.linalg.norm(task.error(kin)))]
    assert errors[0] > 0.1
    for _ in range(200):
        dq = ik.solve()
        q = kin.integrate(q, dq, dt)
        kin.update(q)
        errors.append(float(np.linalg.norm(task.error(kin))))
        if errors[-1] < 1e-6:
            break
    diffs = np.diff(errors)
    assert np.all(diffs < 0.0), f"error rose at steps {np.flatnonzero(diffs >= 0)}"
    assert errors[-1] < 1e-4
    n_below = int(np.argmax(np.array(errors) < 1e-4))
    assert n_below <= 150
    if lock_base:
        assert np.allclose(q[:7], q_home[:7], atol=1e-12)


# -- ComTask -----------------------------------------------------------------------------------


@pytest.mark.parametrize("seed", SEEDS)
def test_com_task_rows_match_finite_differences(kin, frames, seed):
    _rng, q, v = setup(kin, frames, seed)
    w = np.array([0.3, 0.7, 0.0])
    task = ComTask(kin, w, gain=10.0)
    assert np.allclose(task.target, kin.com)
    task.target = kin.com + np.array([0.1, -0.05, 0.2])
    task.v_target = np.array([0.01, 0.02, 0.03])
    A, b = task.rows(kin)
    dcom = central_diff(kin, q, v, lambda k: k.com.copy())
    assert_close(A @ v, w * dcom)
    expected_v = task.v_target + 10.0 * (task.target - kin.com)
    assert np.allclose(task.desired_velocity, expected_v, atol=1e-12)
    assert np.allclose(b, w * expected_v, atol=1e-12)


def test_com_matches_mass_weighted_link_positions(kin, frames):
    q = frames.home_q()
    kin.update(q)
    data = kin.model.createData()
    pin.forwardKinematics(kin.model, data, q)
    m_total = 0.0
    c = np.zeros(3)
    for jid in range(1, kin.model.njoints):
        inertia = kin.model.inertias[jid]
        c += inertia.mass * (data.oMi[jid].act(inertia.lever))
        m_total += inertia.mass
    assert np.allclose(kin.com, c / m_total, atol=1e-9)


# -- JointTask (eq 3.11) and PostureTask -------------------------------------------------------


def _limbs(desc, frames) -> list[Limb]:
    limbs = frames.limbs()
    return limbs


@pytest.mark.parametrize("seed", SEEDS[:2])
def test_joint_task_without_gradient_is_damping_to_previous(kin, frames, seed):
    rng, q, v = setup(kin, frames, seed)
    task = JointTask(kin, weight=0.5, w_mnp=0.2, gradient=None)
    task.dq_prev = rng.normal(size=kin.nv)
    A, b = task.rows(kin)
    n = kin.nv - 6
    assert A.shape == (n, kin.nv)
    # S selects the actuated joints: A v equals the joint-position rate along q ⊕ h v.
    dqj = central_diff(kin, q, v, lambda k: k.q[7:].copy())
    assert_close(A @ v, 0.5 * dqj)
    assert np.allclose(A[:, :6], 0.0)
    assert np.allclose(b, 0.5 * 0.8 * task.dq_prev[6:], atol=1e-12)


@pytest.mark.parametrize("seed", SEEDS[:2])
def test_joint_task_with_manipulability_gradient(kin, frames, desc, seed):
    rng, q, _v = setup(kin, frames, seed)
    mg = ManipulabilityGradient(kin, _limbs(desc, frames))
    grad = mg.compute(q)
    task = JointTask(kin, weight=2.0, w_mnp=0.3, gradient=lambda k: mg.compute(k.q))
    task.dq_prev = rng.normal(size=kin.nv)
    A, b = task.rows(kin)
    assert np.allclose(A, 2.0 * np.hstack([np.zeros((kin.nv - 6, 6)), np.eye(kin.nv - 6)]))
    assert np.allclose(b, 2.0 * (0.7 * task.dq_prev[6:] + 0.3 * grad[6:]), atol=1e-10)
    # The incremental (stride) gradient used at 500 Hz converges to the full one
    # after stride * depth calls at a fixed configuration (forward vs central differences).
    inc = JointTask(kin, weight=1.0, w_mnp=1.0, gradient=mg)
    assert inc.w_prev == 0.0
    for _ in range(mg.stride * 6):
        _, b_inc = inc.rows(kin)
    assert_close(b_inc, grad[6:], rtol=2e-3)


def test_joint_task_rejects_weights_outside_unit_interval(kin):
    with pytest.raises(ValueError, match="w_mnp"):
        JointTask(kin, 1.0, 1.5, None)


@pytest.mark.parametrize("seed", SEEDS[:2])
def test_posture_task_rows(kin, frames, seed):
    rng, q, v = setup(kin, frames, seed)
    q_ref = random_q(kin, frames, rng)
    task = PostureTask(kin, q_ref, weight=3.0, gain=2.0)
    A, b = task.rows(kin)
    err = lambda k: q_ref[7:] - k.q[7:]  # noqa: E731
    derr = central_diff(kin, q, v, err)
    assert_close(A @ v, -3.0 * derr)
    assert np.allclose(b, 3.0 * 2.0 * (q_ref[7:] - q[7:]), atol=1e-12)


# -- Manipulability (eq 3.11) ------------------------------------------------------------------


def brute_force_f(kin: KinematicModel, limbs: list[Limb], q: np.ndarray) -> float:
    data = kin.model.createData()
    pin.computeJointJacobians(kin.model, data, q)
    pin.updateFramePlacements(kin.model, data)
    total = 0.0
    for limb in limbs:
        J = pin.getFrameJacobian(kin.model, data, kin.model.getFrameId(limb.frame), LWA)
        J = (J[:3] if limb.position_only else J)[:, list(limb.v_indices)]
        total += np.sqrt(max(np.linalg.det(J @ J.T), 0.0))
    return float(total)


@pytest.mark.parametrize("seed", SEEDS[:3])
def test_manipulability_gradient_matches_brute_force(kin, frames, desc, seed):
    rng = np.random.default_rng(seed)
    q = random_q(kin, frames, rng)
    limbs = _limbs(desc, frames)
    mg = ManipulabilityGradient(kin, limbs)
    grad = mg.compute(q)
    assert grad.shape == (kin.nv,)
    assert np.isclose(mg.value, brute_force_f(kin, limbs, q), rtol=1e-9)
    h = 1e-6
    expected = np.zeros(kin.nv)
    for _jname, jidx in kin.joints.items():
        qp, qm = q.copy(), q.copy()
        qp[jidx.iq] += h
        qm[jidx.iq] -= h
        expected[jidx.iv] = (brute_force_f(kin, limbs, qp) - brute_force_f(kin, limbs, qm)) / (2 * h)
    assert np.allclose(grad[:6], 0.0)
    assert np.linalg.norm(expected) > 1e-3
    assert_close(grad, expected, rtol=1e-5)
    # The gripper is in no limb: its gradient is zero both ways.
    g_iv = kin.joints[desc.gripper_joint].iv
    assert grad[g_iv] == 0.0 and abs(expected[g_iv]) < 1e-9


def test_leg_manipulability_drops_near_stretched_leg(kin, frames, desc):
    q = frames.home_q()
    fid = kin.frame_id(desc.foot_frames["FL"])
    iv = list(frames.leg_iv["FL"])
    calf_iq = kin.joints["FL_calf_joint"].iq
    values = []
    for calf in (-1.5, -1.0, -0.6, -0.3, -0.1, -0.01):
        q[calf_iq] = calf
        kin.update(q)
        values.append(limb_manipulability(kin.jacobian(fid)[:3, iv]))
    assert np.all(np.diff(values) < 0.0), values
    assert values[-1] < 0.02 * values[0]
    # Fully stretched (calf 0): rank-deficient, manipulability ~ 0.
    q[calf_iq] = 0.0
    kin.update(q)
    assert limb_manipulability(kin.jacobian(fid)[:3, iv]) < 1e-6 * values[0] + 1e-12
