"""The arm's reachable sphere and the EE targets clamped into it (arm_workspace)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from lta_control.model.robot_frames import RobotFrames
from lta_control.policies.arm_workspace import ArmWorkspace, shoulder_reach
from lta_control.wbc.kinematics import KinematicModel
from robots import registry


@pytest.fixture(scope="module")
def model():
    desc = registry.get("b1_z1")
    kin = KinematicModel(desc.urdf_xml)
    return kin, RobotFrames(desc, kin)


def test_reach_is_the_largest_shoulder_ee_distance(model) -> None:
    """The centre lies on joint 1's axis (joint 1 does not move it); the reach bounds the
    shoulder-EE distance of fresh random arm configurations and is nearly attained."""
    kin, frames = model
    c_b, reach = shoulder_reach(kin, frames)
    assert 0.7 < reach < 1.0  # the Z1: ~0.87 m
    m, data = kin.model, kin.model.createData()
    q = frames.home_q()
    arm_iq = np.array([kin.joints[n].iq for n in frames.desc.arm_joints])
    lo, hi = m.lowerPositionLimit[arm_iq], m.upperPositionLimit[arm_iq]
    rng = np.random.default_rng(123)  # not the module's seed
    dists = []
    for _ in range(500):
        q[arm_iq] = rng.uniform(lo, hi)
        pin.framesForwardKinematics(m, data, q)
        base = data.oMf[frames.base]
        c_w = base.act(c_b)
        dists.append(float(np.linalg.norm(data.oMf[frames.ee].translation - c_w)))
        # joint 1's origin lies on the vertical through the centre
        j1 = data.oMi[m.getJointId(frames.desc.arm_joints[0])].translation
        np.testing.assert_allclose(base.actInv(j1)[:2], c_b[:2], atol=1e-9)
    assert max(dists) <= reach + 1e-9
    assert max(dists) > 0.9 * reach


def test_outside_targets_move_onto_the_sphere_along_the_shoulder_line(model) -> None:
    kin, frames = model
    ws = ArmWorkspace(kin, frames, margin=0.95)
    base = np.array([1.0, -2.0, 0.5])
    R = pin.rpy.rpyToMatrix(0.1, -0.2, 0.7)
    c_w = base + R @ ws.centre_base
    far = c_w + 2.0 * np.array([0.6, 0.0, 0.8])  # 2 m from the shoulder
    p = ws.clamp(far.copy(), base, R)
    assert np.linalg.norm(p - c_w) == pytest.approx(ws.radius, abs=1e-12)
    np.testing.assert_allclose((p - c_w) / ws.radius, [0.6, 0.0, 0.8], atol=1e-12)
    assert ws.clamped == 1
    near = c_w + np.array([0.2, 0.1, -0.3])
    np.testing.assert_array_equal(ws.clamp(near.copy(), base, R), near)
    assert ws.clamped == 1


def test_the_controller_plans_the_clamped_target_and_keeps_the_command(model) -> None:
    """LtaMController: the WBC's p_ref lies on the sphere, p_cmd_world (what evaluate and the
    reward score) is the unclamped command."""
    from lta_control.gait.scheduler import VelocityCommand
    from lta_control.policies.lta_m_controller import LtaMController, SensorInputs
    from lta_control.types import BaseState

    desc = registry.get("b1_z1")
    ctl = LtaMController(desc, None)
    f = ctl.frames
    q0 = f.home_q()
    ctl.reset(q0)
    est = BaseState(q0[:3].copy(), q0[3:7].copy(), np.zeros(3), np.zeros(3))
    qj = f.joints_of(q0)
    sensors = SensorInputs(qj, np.zeros(len(qj)), np.zeros(len(qj)), np.ones(4, bool))
    p_cmd = ctl.p_cmd.copy()
    p_cmd[0] += 1.5  # 1.5 m further ahead: out of reach
    ctl.observe(est, sensors, VelocityCommand(0.0, 0.0, 0.0, "stand"), p_cmd)
    ctl.apply(est, sensors, ctl.last_action.copy())
    ws = ctl.workspace
    assert ws is not None and ws.clamped == 1
    c_w = q0[:3] + pin.Quaternion(q0[6], *q0[3:6]).toRotationMatrix() @ ws.centre_base
    assert np.linalg.norm(ctl.p_ref_world - c_w) == pytest.approx(ws.radius, abs=1e-9)
    assert np.linalg.norm(ctl.p_cmd_world - c_w) > ws.radius + 1.0
