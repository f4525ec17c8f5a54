"""WBC constraints bind (thesis eqs 3.3-3.5, 3.7, 3.12): real pinocchio + real daqp, b1_z1.

Each test runs ``solve → integrate`` loops against tasks that pull the robot
*against* a constraint and checks the constraint still holds; plus a hypothesis fuzz of
task sets. The support polygon's geometry: ``test_support_polygon.py``.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from lta_control.model.robot_frames import RobotFrames
from lta_control.wbc.constraints import ComPolygonConstraint, HaltConstraint
from lta_control.wbc.errors import InfeasibleQPError, WbcError
from lta_control.wbc.kinematics import KinematicModel
from lta_control.wbc.manipulability import ManipulabilityGradient
from lta_control.wbc.solver import JointLimits, WholeBodyIK
from lta_control.wbc.support_polygon import shift_target, signed_margin
from lta_control.wbc.tasks import ComTask, FrameTask, JointTask, PostureTask
from robots import registry
from robots.description import FOOT_ORDER

DT = 0.002
POS = np.array([1, 1, 1, 0, 0, 0], dtype=bool)
ORI = ~POS
ALL = np.ones(6, dtype=bool)


@pytest.fixture(scope="module")
def desc():
    return registry.get("b1_z1")


@pytest.fixture(scope="module")
def kin(desc) -> KinematicModel:
    return KinematicModel(desc.urdf_xml)


@pytest.fixture(scope="module")
def frames(desc, kin) -> RobotFrames:
    return RobotFrames(desc, kin)


def fresh(kin: KinematicModel, frames: RobotFrames, **limit_kw) -> tuple[np.ndarray, WholeBodyIK]:
    q = frames.home_q()
    kin.update(q)
    return q, WholeBodyIK(kin, JointLimits(frames.lower, frames.upper, frames.velocity, **limit_kw), DT)


def halt_feet(ik: WholeBodyIK, kin, desc, feet=FOOT_ORDER) -> None:
    for k in feet:
        ik.add_constraint(HaltConstraint(kin, desc.foot_frames[k], POS, name=f"halt:{k}"))


def feet_xy(kin, frames, feet=FOOT_ORDER) -> np.ndarray:
    return np.array([kin.placement(frames.feet[k]).translation[:2] for k in feet])


def step(ik: WholeBodyIK, kin: KinematicModel, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    dq = ik.solve()
    q = kin.integrate(q, dq, DT)
    kin.update(q)
    return q, dq


# -- (a) halts ---------------------------------------------------------------------------------


def _pull_ee(kin, frames, desc, offset: np.ndarray, n: int = 500):
    q, ik = fresh(kin, frames)
    p_feet0 = {k: kin.placement(frames.feet[k]).translation.copy() for k in FOOT_ORDER}
    halt_feet(ik, kin, desc)
    # eq 3.11 damping toward the previous solution (the controller's w_Jnt): the thesis
    # QP always has it, and without it a target beyond reach leaves the problem
    # ill-conditioned (the legs chatter at period 2 against the reach limit).
    joint = ik.add_task(JointTask(kin, 0.1, 0.0, None))
    ee = ik.add_task(FrameTask(kin, desc.ee_frame, np.ones(6), gain=150.0, name="ee"))
    M = kin.placement(frames.ee)
    ee.set_target(M.translation + offset, M.rotation)
    e0 = float(np.linalg.norm(ee.error(kin)[:3]))
    dqs = []
    for _ in range(n):
        q, dq = step(ik, kin, q)
        joint.dq_prev = dq
        dqs.append(dq.copy())
    drift = max(np.linalg.norm(kin.placement(frames.feet[k]).translation - p_feet0[k]) for k in FOOT_ORDER)
    return q, np.array(dqs), drift, e0, float(np.linalg.norm(ee.error(kin)[:3]))


def test_foot_halts_hold_while_ee_pulls_within_reach(kin, frames, desc):
    q, _dqs, drift, e0, e1 = _pull_ee(kin, frames, desc, np.array([0.2, 0.1, 0.1]))
    assert e1 < 1e-3 * e0  # the EE got there ...
    assert np.linalg.norm(q[:3] - frames.home_q()[:3]) > 0.01  # ... moving the body on its legs
    assert drift < 1e-4  # ... and the feet did not slide


def test_foot_halts_hold_while_ee_pulls_far_away(kin, frames, desc):
    """A 1.2 m pull (beyond reach): the body leans as far as it can, the feet stay."""
    _q, _dqs, drift, e0, e1 = _pull_ee(kin, frames, desc, np.array([1.0, 0.5, 0.5]))
    assert e1 < e0 - 0.1  # the EE moved toward the target
    assert drift < 1e-4, f"halted feet slid by {drift * 1e3:.2f} mm"


def test_local_halt_keeps_ee_fixed_in_base_frame(kin, frames, desc):
    q, ik = fresh(kin, frames)
    halt_feet(ik, kin, desc)
    ik.add_constraint(HaltConstraint(kin, desc.ee_frame, POS, relative_to=desc.base_frame))
    B0, M0 = kin.placement(frames.base).copy(), kin.placement(frames.ee).copy()
    rel0 = B0.rotation.T @ (M0.translation - B0.translation)
    base = ik.add_task(FrameTask(kin, desc.base_frame, np.ones(6), gain=40.0, name="base"))
    base.set_target(
        B0.translation + np.array([0.04, -0.03, -0.03]), pin.exp3(np.array([0, 0, 0.1])) @ B0.rotation
    )
    # An EE task pulling elsewhere: only the local halt stops the arm from following it.
    ee = ik.add_task(FrameTask(kin, desc.ee_frame, np.array([1.0, 1, 1, 0, 0, 0]), gain=150.0, name="ee"))
    ee.set_target(M0.translation + np.array([0.0, 0.3, 0.2]), M0.rotation)
    worst = 0.0
    for _ in range(500):
        q, _ = step(ik, kin, q)
        B, M = kin.placement(frames.base), kin.placement(frames.ee)
        worst = max(worst, float(np.linalg.norm(B.rotation.T @ (M.translation - B.translation) - rel0)))
    B, M = kin.placement(frames.base), kin.placement(frames.ee)
    assert np.linalg.norm(B.translation - B0.translation) > 0.03
    assert np.linalg.norm(M.translation - M0.translation) > 0.03  # moved in the world ...
    assert worst < 1e-4  # ... but not relative to the base


# -- (b) CoM polygon ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("stance", "push"),
    [
        (FOOT_ORDER, np.array([0.0, 0.4, 0.0])),
        (FOOT_ORDER, np.array([0.0, -0.4, 0.0])),
        (("FR", "RL", "RR"), np.array([0.3, 0.3, 0.0])),  # FL lifted: toward the missing corner
    ],
)
def test_com_polygon_stops_com_at_shrunk_boundary(kin, frames, desc, stance, push):
    margin = 0.03
    q, ik = fresh(kin, frames)
    halt_feet(ik, kin, desc, stance)
    verts = feet_xy(kin, frames, stance)
    # Start 'margin' inside: the triangle case first moves the CoM into the triangle.
    if signed_margin(kin.com[:2], verts) < margin:
        com = ik.add_task(ComTask(kin, np.array([1.0, 1.0, 0.0]), gain=10.0))
        com.target[:2] = shift_target(kin.com[:2], verts, margin + 0.01)
        for _ in range(600):
            q, _ = step(ik, kin, q)
        ik.remove_task(com)
    assert signed_margin(kin.com[:2], verts) >= margin
    ik.add_constraint(ComPolygonConstraint(verts, margin=margin))
    ik.add_task(JointTask(kin, 0.1, 0.0, None))
    com = ik.add_task(ComTask(kin, np.array([1.0, 1.0, 0.0]), gain=10.0))
    com.target = kin.com + push
    assert signed_margin(com.target[:2], verts) < 0.0  # the target is outside the polygon
    margins = []
    for _ in range(1200):
        q, _ = step(ik, kin, q)
        margins.append(signed_margin(kin.com[:2], verts))
    margins = np.array(margins)
    assert margins.min() >= margin - 1e-4, f"CoM went {1e3 * (margin - margins.min()):.3f} mm past"
    assert abs(margins[-1] - margin) < 2e-3, f"CoM ended {margins[-1]:.4f} m inside (boundary {margin})"


def test_com_polygon_recovers_at_bounded_speed_from_outside(kin, frames, desc):
    q, ik = fresh(kin, frames)
    c = kin.com[:2].copy()
    verts = c + np.array([[0.02, -0.2], [0.4, -0.2], [0.4, 0.2], [0.02, 0.2]])  # CoM 2 cm behind
    con = ik.add_constraint(ComPolygonConstraint(verts, margin=0.0, recovery_speed=0.05))
    assert con.equality is False
    m0 = signed_margin(c, verts)
    assert m0 == pytest.approx(-0.02)
    for _ in range(100):
        q, _ = step(ik, kin, q)  # feasible although the CoM starts outside
    # The minimum-norm motion meets the bound n·ċ <= -recovery_speed exactly: 0.05 m/s · 0.2 s.
    assert signed_margin(kin.com[:2], verts) == pytest.approx(m0 + 0.05 * 100 * DT, abs=2e-4)


# -- (c) joint limits (eqs 3.4, 3.5) -----------------------------------------------------------


@pytest.mark.parametrize(
    ("joint", "beyond"),
    [("FL_calf_joint", +0.4), ("RR_thigh_joint", -0.5), ("joint2", -0.5), ("joint4", +0.5)],
)
def test_posture_beyond_limit_stops_margin_inside(kin, frames, desc, joint, beyond):
    q, ik = fresh(kin, frames)
    spec = desc.joint(joint)
    iq = kin.joints[joint].iq
    limit = spec.upper if beyond > 0 else spec.lower
    inner = limit - ik.limits.margin if beyond > 0 else limit + ik.limits.margin
    q_ref = frames.home_q()
    q_ref[iq] = limit + beyond
    ik.add_task(PostureTask(kin, q_ref, weight=1.0, gain=50.0))
    vals = []
    for _ in range(600):
        q, _ = step(ik, kin, q)
        vals.append(q[iq])
    vals = np.array(vals)
    past = (vals - inner) if beyond > 0 else (inner - vals)
    assert past.max() <= 1e-9, f"{joint} went {past.max():.2e} rad past limit - margin"
    assert abs(vals[-1] - inner) < 1e-6


def test_joint_velocities_never_exceed_half_the_hardware_limit(kin, frames, desc):
    q, ik = fresh(kin, frames)
    rng = np.random.default_rng(7)
    q_ref = frames.home_q()
    q_ref[7:] = rng.uniform(frames.lower, frames.upper)
    ik.add_task(PostureTask(kin, q_ref, weight=1.0, gain=500.0))
    ratio_max = np.zeros(kin.nv - 6)
    moving = frames.velocity > 0
    for _ in range(100):
        q, dq = step(ik, kin, q)
        assert np.all(np.isfinite(dq))
        assert np.all(np.abs(dq[6:][~moving]) == 0.0)  # zero-velocity joints (gripper) stay put
        ratio_max[moving] = np.maximum(ratio_max[moving], np.abs(dq[6:][moving]) / frames.velocity[moving])
    assert ratio_max.max() <= 0.5 + 1e-9  # thesis: safety factor 2 on eq 3.4
    assert ratio_max[moving].max() > 0.49  # and the bound was actually reached


def test_joint_started_outside_margin_only_moves_back(kin, frames, desc):
    q, ik = fresh(kin, frames)
    iq, iv = kin.joints["FR_calf_joint"].iq, kin.joints["FR_calf_joint"].iv
    upper = desc.joint("FR_calf_joint").upper
    q[iq] = upper - 0.01  # inside the hardware limit, outside the 0.03 margin
    kin.update(q)
    lo, hi = ik.joint_bounds(q)
    assert hi[iv - 6] == 0.0 and lo[iv - 6] < 0.0
    q_ref = q.copy()
    q_ref[iq] = upper + 0.5
    ik.add_task(PostureTask(kin, q_ref, 1.0, 50.0))
    for _ in range(50):
        q_prev = q[iq]
        q, _ = step(ik, kin, q)
        assert q[iq] <= q_prev + 1e-12


# -- (d) infeasible problems raise, never NaN --------------------------------------------------


def test_contradictory_halts_raise_infeasible(kin, frames, desc):
    _q, ik = fresh(kin, frames)
    ik.add_task(FrameTask(kin, desc.base_frame, np.ones(6), 10.0))
    ik.add_constraint(HaltConstraint(kin, desc.ee_frame, POS, name="halt:a"))
    b = ik.add_constraint(HaltConstraint(kin, desc.ee_frame, POS, name="halt:b"))
    b.p_lock = b.p_lock + np.array([0.01, 0.0, 0.0])  # same rows, different right-hand side
    before = ik.last_dq.copy()
    with pytest.raises(InfeasibleQPError) as info:
        ik.solve()
    assert isinstance(info.value, WbcError)
    assert info.value.exitflag < 1 and ik.last_exitflag < 1
    assert {"halt:a", "halt:b"} <= set(info.value.active)
    assert np.array_equal(ik.last_dq, before) and np.all(np.isfinite(ik.last_dq))


def test_com_polygon_excluding_com_with_everything_locked_raises(kin, frames, desc):
    _q, ik = fresh(kin, frames)
    halt_feet(ik, kin, desc)
    ik.lock(range(kin.nv))  # base and every joint frozen
    c = kin.com[:2]
    ik.add_constraint(ComPolygonConstraint(c + np.array([[1.0, 1.0], [2.0, 1.0], [2.0, 2.0], [1.0, 2.0]])))
    with pytest.raises(InfeasibleQPError) as info:
        ik.solve()
    assert info.value.exitflag < 1
    assert "com_polygon" in str(info.value)
    assert np.all(np.isfinite(ik.last_dq))
    # Unlocked, the same problem is feasible (recovery speed bounds the motion back).
    ik.unlock_all()
    dq = ik.solve()
    assert np.all(np.isfinite(dq)) and ik.last_exitflag >= 1


def test_non_finite_solution_is_rejected():
    with pytest.raises(InfeasibleQPError, match="non-finite"):
        InfeasibleQPError.check(np.array([0.0, np.nan]), 1, [])
    InfeasibleQPError.check(np.array([0.0, 1.0]), 1, [])  # finite + success: no error


# -- (e) fuzz: random targets and strategy-like task sets --------------------------------------


@pytest.fixture(scope="module")
def mgrad(desc, kin, frames) -> ManipulabilityGradient:
    limbs = frames.limbs()
    return ManipulabilityGradient(kin, limbs)


vec3 = st.tuples(*[st.floats(-1.0, 1.0)] * 3).map(np.array)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    stance=st.sets(st.sampled_from(FOOT_ORDER), min_size=2, max_size=4),
    ee_mode=st.sampled_from(["task", "halt_world", "halt_local", "none"]),
    ee_off=vec3,
    ee_rot=vec3,
    base_off=st.none() | vec3,
    com_off=st.none() | vec3,
    posture=st.none() | st.integers(0, 2**31 - 1),
    w_mnp=st.sampled_from([0.0, 0.2, 1.0]),
)
# found by the fuzz on a clean clone: daqp returned 5e-7 rad/s over a velocity bound
# (its primal tolerance); the solver now projects its solution onto the box
@example(
    stance={"FL", "FR", "RL"},
    ee_mode="task",
    ee_off=np.array([0.0, -0.06, 0.0]),
    ee_rot=np.zeros(3),
    base_off=None,
    com_off=None,
    posture=None,
    w_mnp=0.0,
)
def test_fuzz_limits_hold_for_random_task_sets(
    kin, frames, desc, mgrad, stance, ee_mode, ee_off, ee_rot, base_off, com_off, posture, w_mnp
):
    q, ik = fresh(kin, frames)
    stance = tuple(k for k in FOOT_ORDER if k in stance)
    halt_feet(ik, kin, desc, stance)
    if len(stance) >= 3:
        ik.add_constraint(ComPolygonConstraint(feet_xy(kin, frames, stance), margin=0.0))
    joint = ik.add_task(JointTask(kin, 0.02, w_mnp, mgrad))
    M = kin.placement(frames.ee)
    if ee_mode == "task":
        ee = ik.add_task(FrameTask(kin, desc.ee_frame, np.ones(6), 150.0, name="ee"))
        ee.set_target(M.translation + 0.6 * ee_off, pin.exp3(1.5 * ee_rot) @ M.rotation)
    elif ee_mode == "halt_world":
        ik.add_constraint(HaltConstraint(kin, desc.ee_frame, ALL, name="halt:ee"))
    elif ee_mode == "halt_local":
        ik.add_constraint(HaltConstraint(kin, desc.ee_frame, POS, relative_to=desc.base_frame))
    if base_off is not None:
        B = kin.placement(frames.base)
        base = ik.add_task(FrameTask(kin, desc.base_frame, np.ones(6), 40.0, name="base"))
        base.set_target(B.translation + 0.15 * base_off, pin.exp3(0.4 * base_off[::-1]) @ B.rotation)
    if com_off is not None:
        com = ik.add_task(ComTask(kin, np.array([0.3, 0.3, 0.0]), 10.0))
        com.target = kin.com + 0.3 * com_off
    if posture is not None:
        q_ref = frames.home_q()
        q_ref[7:] = np.random.default_rng(posture).uniform(frames.lower - 0.5, frames.upper + 0.5)
        ik.add_task(PostureTask(kin, q_ref, 1.0, 5.0))
    vmax = frames.velocity / 2.0
    lo = frames.lower + ik.limits.margin
    hi = frames.upper - ik.limits.margin
    for _ in range(40):
        dq = ik.solve()
        assert dq.shape == (kin.nv,) and np.all(np.isfinite(dq))
        assert np.all(np.abs(dq[6:]) <= vmax + 1e-9)
        joint.dq_prev = dq
        q = kin.integrate(q, dq, DT)
        kin.update(q)
        assert np.all(q[7:] >= lo - 1e-9) and np.all(q[7:] <= hi + 1e-9)
        assert np.isclose(np.linalg.norm(q[3:7]), 1.0)
