"""The in-process MuJoCo backend honours the Backend / SimulatedBackend seams."""

from __future__ import annotations

import numpy as np
import pytest

from app.backends.base import Backend, BackendMode, SimulatedBackend
from app.backends.mujoco_sim import MujocoSim
from app.backends.registry import UnknownBackendError, open_backend
from lta_control.model.robot_frames import RobotFrames
from lta_control.types import JointCommand
from lta_control.wbc.kinematics import KinematicModel
from robots import registry


@pytest.fixture(scope="module")
def desc():
    return registry.get("b1_z1")


@pytest.fixture
def sim(desc) -> MujocoSim:
    frames = RobotFrames(desc, KinematicModel(desc.urdf_xml))
    q0 = frames.home_q()
    return MujocoSim(desc, np.concatenate([q0[:7], frames.joints_of(q0)]))


def _hold(sim: MujocoSim, desc) -> JointCommand:
    n = len(desc.joints)
    m = sim.read()
    return JointCommand(m.q, np.zeros(n), np.zeros(n), np.full(n, 100.0), np.full(n, 5.0))


def test_it_is_a_simulated_backend_and_a_context_manager(sim, desc):
    assert isinstance(sim, Backend) and isinstance(sim, SimulatedBackend)
    assert sim.joint_names == tuple(j.name for j in desc.joints)
    assert sim.mode is BackendMode.RUN
    with sim as s:
        assert s is sim


def test_send_clips_set_points_to_the_joint_range_and_returns_what_it_sent(sim, desc):
    cmd = _hold(sim, desc)
    lower = np.array([j.lower for j in desc.joints])
    upper = np.array([j.upper for j in desc.joints])
    cmd.q = cmd.q.copy()
    cmd.q[0], cmd.q[1] = lower[0] - 1.0, upper[1] + 1.0
    sent = sim.send(cmd)
    assert sent.q[0] == lower[0] and sent.q[1] == upper[1]
    assert np.array_equal(sent.q[2:], cmd.q[2:]) and sent.tau_ff is cmd.tau_ff


def test_advance_moves_time_and_read_reports_fresh_sensors(sim, desc):
    with pytest.raises(RuntimeError, match="no command"):
        sim.advance(0.002)
    sim.send(_hold(sim, desc))
    a = sim.read()
    for _ in range(250):  # 0.5 s: the robot settles on its feet
        sim.advance(0.002)
    b = sim.read()
    assert b.t == pytest.approx(a.t + 0.5)
    n = len(desc.joints)
    assert b.q.shape == b.dq.shape == b.tau.shape == (n,)
    assert b.imu is not None and b.imu.acc[2] > 5.0  # standing: gravity's specific force, up
    assert b.foot_force is not None and b.foot_force.sum() > 100.0  # the robot's weight on its feet
    assert np.array_equal(b.foot_contact, b.foot_force > sim.contact_threshold)
    b.q[:] = 99.0  # the reading is the caller's: the simulator is untouched
    assert not np.allclose(sim.read().q, 99.0)


def test_scene_is_neutral_and_poses_cover_its_bodies(sim):
    scene = sim.scene()
    poses = sim.body_poses()
    assert poses.pos.shape == (len(scene.body_names), 3) and poses.quat_wxyz.shape[1] == 4
    assert scene.primitives and {p.shape for p in scene.primitives} <= {
        "box", "sphere", "capsule", "cylinder", "ellipsoid"
    }  # fmt: skip
    assert all(0 <= p.body < len(scene.body_names) for p in scene.primitives)


def test_offscreen_camera_renders_the_robot(sim):
    img = sim.render("free", 160, 120)
    assert img.shape == (120, 160, 3) and img.dtype == np.uint8
    assert float(img.std()) > 5.0  # not a blank frame


def test_backends_open_by_name_and_an_unknown_one_is_refused(desc, sim):
    q0 = np.concatenate([sim.read().base_pos, sim.read().base_quat, sim.read().q])
    assert isinstance(open_backend("mujoco", desc, q0), MujocoSim)
    with pytest.raises(UnknownBackendError, match=r"choose one of \['mujoco', 'zenoh'\]"):
        open_backend("zenohh", desc, q0)
