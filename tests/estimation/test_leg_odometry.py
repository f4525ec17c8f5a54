"""Leg odometry of the state estimator (thesis §4.2.1): foot positions and velocities in the base
frame equal pinocchio's full floating-base kinematics, foot angular velocities a finite
difference, and the IMU lever arm from the URDF is the MuJoCo IMU site. Frames: base; m, rad.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from scipy.spatial.transform import Rotation

from lta_control.estimation.leg_odometry import LegOdometry
from robots import registry
from robots.description import FOOT_ORDER

# -- leg odometry ------------------------------------------------------------------------------


def test_leg_odometry_equals_full_floating_base_fk_in_the_base_frame(b1):
    odo = LegOdometry(b1)
    full = pin.buildModelFromXML(b1.urdf_xml, pin.JointModelFreeFlyer())
    data = full.createData()
    rng = np.random.default_rng(3)
    names = [j.name for j in b1.joints]
    lo = np.array([j.lower for j in b1.joints])
    hi = np.array([j.upper for j in b1.joints])
    for _ in range(20):
        q_joints = rng.uniform(lo, hi)  # arm and gripper too: they must not matter
        dq_joints = rng.normal(0.0, 2.0, len(names))
        M = pin.SE3(Rotation.random(random_state=rng).as_matrix(), rng.normal(0.0, 1.0, 3))
        q = pin.neutral(full)
        q[:7] = pin.SE3ToXYZQUAT(M)
        for n, v in zip(names, q_joints, strict=True):
            q[full.idx_qs[full.getJointId(n)]] = v
        pin.framesForwardKinematics(full, data, q)
        odo.update(q_joints, dq_joints)
        for i, k in enumerate(FOOT_ORDER):
            p_world = data.oMf[full.getFrameId(b1.foot_frames[k])].translation
            expect = M.rotation.T @ (p_world - M.translation)
            assert np.abs(odo.p_base_foot[i] - expect).max() < 1e-9, k
        # foot velocity (base at rest) = d/dt FK along dq: central difference
        P0, V0, W0 = odo.p_base_foot.copy(), odo.v_base_foot.copy(), odo.w_base_foot.copy()
        h = 1e-6
        rots = []
        for sgn in (1.0, -1.0):
            odo.update(q_joints + sgn * h * dq_joints, dq_joints)
            rots.append(odo.p_base_foot.copy())
        assert np.abs((rots[0] - rots[1]) / (2 * h) - V0).max() < 1e-5
        # the 12-leg vector gives the same as the full one
        legs = np.array([q_joints[names.index(n)] for n in b1.leg_joints])
        dlegs = np.array([dq_joints[names.index(n)] for n in b1.leg_joints])
        odo.update(legs, dlegs)
        assert np.array_equal(odo.p_base_foot, P0) and np.array_equal(odo.v_base_foot, V0)
        assert np.array_equal(odo.w_base_foot, W0)


def test_leg_odometry_foot_angular_velocity_vs_finite_difference(b1):
    odo = LegOdometry(b1)
    full = pin.buildModelFromXML(b1.urdf_xml, pin.JointModelFreeFlyer())
    data = full.createData()
    rng = np.random.default_rng(5)
    names = [j.name for j in b1.joints]
    q_joints = np.array([j.home for j in b1.joints]) + rng.normal(0.0, 0.2, len(names))
    dq_joints = rng.normal(0.0, 1.0, len(names))
    odo.update(q_joints, dq_joints)
    h = 1e-6

    def foot_rotations(qj):
        q = pin.neutral(full)
        for n, v in zip(names, qj, strict=True):
            q[full.idx_qs[full.getJointId(n)]] = v
        pin.framesForwardKinematics(full, data, q)
        return [data.oMf[full.getFrameId(b1.foot_frames[k])].rotation.copy() for k in FOOT_ORDER]

    Rp, Rm = foot_rotations(q_joints + h * dq_joints), foot_rotations(q_joints - h * dq_joints)
    for i in range(4):
        w = pin.log3(Rp[i] @ Rm[i].T) / (2 * h)  # base-frame angular velocity
        assert np.abs(w - odo.w_base_foot[i]).max() < 1e-5


@pytest.mark.parametrize("robot", ["b1_z1", "go2_z1", "anymal_kinova"])
def test_imu_lever_arm_from_the_urdf_is_the_mujoco_imu_site(robot):
    desc = registry.get(robot)
    m = mujoco.MjModel.from_xml_string(desc.mjcf_xml)
    site = m.site("imu")
    assert m.body(m.site_bodyid[site.id]).name == desc.base_frame
    assert np.allclose(site.quat, [1, 0, 0, 0])  # IMU axes = base axes
    assert np.abs(LegOdometry(desc).p_base_imu - site.pos).max() < 1e-9


def test_leg_odometry_rejects_a_joint_vector_of_the_wrong_length(b1):
    odo = LegOdometry(b1)
    with pytest.raises(ValueError, match=r"12 \(legs\) or 19"):
        odo.update(np.zeros(7), np.zeros(7))
