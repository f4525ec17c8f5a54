"""Robot registry: URDF (pinocchio, placo) and MJCF (MuJoCo) agree and stand at home.

Real pinocchio, placo and MuJoCo; every claim is a numerical check that could fail.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pinocchio as pin
import placo
import pytest

from robots import registry
from robots.description import FOOT_ORDER, RobotDescription
from robots.errors import RobotDataError, UnknownRobotError
from robots.mjcf_tools import FREE_JOINT
from robots.package_data import model_file
from robots.urdf_tools import equivalent_box, inertia_is_valid, rpy_to_matrix

ROBOTS = registry.names()
# Expected actuated joints: 12 legs + 6 arm (+ 1 gripper for the Z1).
N_JOINTS = {"b1_z1": 19, "go2_z1": 19, "anymal_kinova": 18}


@pytest.fixture(scope="module", params=ROBOTS)
def desc(request: pytest.FixtureRequest) -> RobotDescription:
    return registry.get(request.param)


def pin_model(d: RobotDescription) -> tuple[pin.Model, pin.Data]:
    model = pin.buildModelFromXML(d.urdf_xml, pin.JointModelFreeFlyer())
    return model, model.createData()


def mj_model(d: RobotDescription) -> tuple[mujoco.MjModel, mujoco.MjData]:
    model = mujoco.MjModel.from_xml_string(d.mjcf_xml)
    return model, mujoco.MjData(model)


def home_q_pin(d: RobotDescription, model: pin.Model) -> np.ndarray:
    q = pin.neutral(model)
    q[2] = d.home_base_height
    for j in d.joints:
        q[model.idx_qs[model.getJointId(j.name)]] = j.home
    return q


def pin_to_mj_qpos(d: RobotDescription, pm: pin.Model, q: np.ndarray, mm: mujoco.MjModel) -> np.ndarray:
    """Map a pinocchio configuration to MuJoCo qpos by joint name (quaternion xyzw -> wxyz)."""
    qpos = mm.qpos0.copy()
    adr = mm.jnt_qposadr[mm.joint(FREE_JOINT).id]
    qpos[adr : adr + 3] = q[:3]
    qpos[adr + 3 : adr + 7] = [q[6], q[3], q[4], q[5]]
    for j in d.joints:
        qpos[mm.jnt_qposadr[mm.joint(j.name).id]] = q[pm.idx_qs[pm.getJointId(j.name)]]
    return qpos


# ------------------------------------------------------------------------------------------ registry


def test_registry_names_and_default() -> None:
    assert ROBOTS[0] == "b1_z1"
    assert set(ROBOTS) == {"b1_z1", "go2_z1", "anymal_kinova"}
    assert registry.get() is registry.get("b1_z1")  # cached
    lines = registry.summaries()
    assert len(lines) == len(ROBOTS) and all(line.split()[0] in ROBOTS for line in lines)


def test_unknown_name_lists_valid_names() -> None:
    with pytest.raises(KeyError) as exc:
        registry.get("spot_arm")
    assert isinstance(exc.value, UnknownRobotError)
    for name in ROBOTS:
        assert name in str(exc.value)


def test_description_consistent(desc: RobotDescription) -> None:
    assert set(desc.foot_frames) == set(FOOT_ORDER)
    assert len(desc.leg_joints) == 12 and len(desc.arm_joints) == 6
    order = (*desc.leg_joints, *desc.arm_joints, *((desc.gripper_joint,) if desc.gripper_joint else ()))
    assert tuple(j.name for j in desc.joints) == order
    assert len(desc.joints) == N_JOINTS[desc.name]
    for j in desc.joints:
        assert j.lower < j.upper and j.lower <= j.home <= j.upper, j
        assert j.upper - j.lower <= 2 * math.pi + 1e-9, j
        assert j.kp > 0 and j.kd > 0 and j.effort > 0 and j.velocity > 0, j
    if desc.gripper_joint:
        g = desc.joint(desc.gripper_joint)
        m = 1e-3  # never a set-point on the hard limit (robots.recipe.GRIPPER_LIMIT_MARGIN)
        for v in (desc.gripper_open, desc.gripper_closed):
            assert g.lower + m <= v <= g.upper - m
        assert desc.gripper_open != desc.gripper_closed


# ------------------------------------------------------------------------------------------ URDF


def test_urdf_loads_in_pinocchio_with_free_flyer(desc: RobotDescription) -> None:
    model, _ = pin_model(desc)
    n = len(desc.joints)
    assert (model.nq, model.nv) == (7 + n, 6 + n)
    assert model.joints[1].shortname() == "JointModelFreeFlyer"
    assert set(model.names[2:]) == {j.name for j in desc.joints}
    # The free-flyer body is the base frame.
    assert model.frames[model.getFrameId(desc.base_frame)].parentJoint == 1
    for name in (desc.ee_frame, desc.camera_frame, desc.base_frame, *desc.foot_frames.values()):
        assert model.existFrame(name), name
    # Frame names are unique (no joint named like a link).
    names = [f.name for f in model.frames]
    assert len(names) == len(set(names))
    for j in desc.joints:
        jid = model.getJointId(j.name)
        assert model.lowerPositionLimit[model.idx_qs[jid]] == pytest.approx(j.lower)
        assert model.upperPositionLimit[model.idx_qs[jid]] == pytest.approx(j.upper)
        assert model.effortLimit[model.idx_vs[jid]] == pytest.approx(j.effort)
    for inertia in model.inertias[1:]:
        assert inertia.mass > 0 and inertia_is_valid(inertia.inertia)


def test_urdf_loads_in_placo(desc: RobotDescription, tmp_path) -> None:
    path = tmp_path / f"{desc.name}.urdf"
    path.write_text(desc.urdf_xml)
    robot = placo.RobotWrapper(str(path))
    assert set(robot.joint_names()) == {j.name for j in desc.joints}
    frames = set(robot.frame_names())
    assert {desc.ee_frame, desc.camera_frame, *desc.foot_frames.values()} <= frames
    assert robot.model.nq == 7 + len(desc.joints)


# ------------------------------------------------------------------------------------------ MJCF


def test_mjcf_structure(desc: RobotDescription) -> None:
    model, _ = mj_model(desc)
    assert model.opt.timestep == pytest.approx(0.001)
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    free = model.joint(FREE_JOINT)
    assert free.type[0] == mujoco.mjtJoint.mjJNT_FREE
    assert model.body(free.bodyid[0]).name == desc.base_frame
    assert model.body(desc.base_frame).parentid[0] == 0
    act_names = {model.actuator(i).name for i in range(model.nu)}
    assert act_names == {j.name for j in desc.joints}
    jnt_names = {model.joint(i).name for i in range(model.njnt)} - {FREE_JOINT}
    assert jnt_names == act_names
    for j in desc.joints:
        act = model.actuator(j.name)
        assert model.joint(act.trnid[0]).name == j.name
        np.testing.assert_allclose(act.ctrlrange, [-j.effort, j.effort])
        assert act.gainprm[0] == 1.0 and act.biastype[0] == mujoco.mjtBias.mjBIAS_NONE  # motor
        jm = model.joint(j.name)
        np.testing.assert_allclose(jm.range, [j.lower, j.upper])
        assert model.dof_armature[jm.dofadr[0]] > 0.0
    for s in ("imu_quat", "imu_gyro", "imu_acc", *(f"{f}_touch" for f in FOOT_ORDER)):
        model.sensor(s)  # raises KeyError if missing
    assert model.sensor("imu_quat").type[0] == mujoco.mjtSensor.mjSENS_FRAMEQUAT
    for f in FOOT_ORDER:
        geom = model.geom(f"{f}_foot_geom")
        assert geom.type[0] == mujoco.mjtGeom.mjGEOM_SPHERE and geom.condim[0] == 3
        assert geom.size[0] == pytest.approx(desc.foot_radius)
        model.site(f"{f}_site")
    floor = model.geom("floor")
    assert floor.friction[0] == 1.0
    assert not any(
        model.geom_dataid[i] >= 0 and model.geom_type[i] == mujoco.mjtGeom.mjGEOM_MESH
        for i in range(model.ngeom)
    )
    assert model.body_mass.min() >= 0 and (model.body_mass[1:] > 0).sum() > 20


def test_fk_agrees_pinocchio_mujoco(desc: RobotDescription) -> None:
    """Feet (sites), ee, camera and every URDF link (bodies) coincide within 1e-6 m / 1e-6 rad."""
    pm, pd = pin_model(desc)
    mm, md = mj_model(desc)
    rng = np.random.default_rng(7)
    configs = [home_q_pin(desc, pm)]
    for _ in range(3):
        q = pin.randomConfiguration(pm)  # joints uniform within limits
        q[:3] = rng.uniform(-1.0, 1.0, 3)
        quat = rng.normal(size=4)
        q[3:7] = quat / np.linalg.norm(quat)
        configs.append(q)
    bodies = [mm.body(i).name for i in range(1, mm.nbody)]
    assert {desc.ee_frame, desc.camera_frame, *desc.foot_frames.values()} <= set(bodies)
    for q in configs:
        pin.framesForwardKinematics(pm, pd, q)
        md.qpos[:] = pin_to_mj_qpos(desc, pm, q, mm)
        mujoco.mj_kinematics(mm, md)
        for key, frame in desc.foot_frames.items():
            p = pd.oMf[pm.getFrameId(frame)].translation
            np.testing.assert_allclose(md.site(f"{key}_site").xpos, p, atol=1e-6)
        for name in bodies:
            T = pd.oMf[pm.getFrameId(name, pin.FrameType.BODY)]
            np.testing.assert_allclose(md.body(name).xpos, T.translation, atol=1e-6, err_msg=name)
            np.testing.assert_allclose(md.body(name).xmat.reshape(3, 3), T.rotation, atol=1e-6, err_msg=name)


def test_home_feet_touch_floor_only(desc: RobotDescription) -> None:
    mm, md = mj_model(desc)
    mujoco.mj_resetDataKeyframe(mm, md, mm.key("home").id)
    assert md.qpos[2] == pytest.approx(desc.home_base_height)
    mujoco.mj_forward(mm, md)
    floor = mm.geom("floor").id
    feet = {mm.geom(f"{f}_foot_geom").id for f in FOOT_ORDER}
    pairs = [(md.contact[i].geom1, md.contact[i].geom2) for i in range(md.ncon)]
    assert len(pairs) == 4, [(mm.geom(a).name, mm.geom(b).name) for a, b in pairs]
    assert {a if b == floor else b for a, b in pairs} == feet
    assert all(floor in p for p in pairs)
    for f in FOOT_ORDER:
        assert md.sensor(f"{f}_touch").data[0] > 0.0
    # Every foot sphere touches: its lowest point is at the floor within the 0.1 mm preload.
    for f in FOOT_ORDER:
        assert md.site(f"{f}_site").xpos[2] - desc.foot_radius == pytest.approx(-1e-4, abs=1e-6)
    np.testing.assert_allclose(md.sensor("imu_quat").data, [1, 0, 0, 0], atol=1e-12)


def pd_gravity_rollout(desc: RobotDescription, seconds: float) -> tuple[float, float, float]:
    """Hold home with PD + qfrc_bias feed-forward; returns (min base z, worst limit violation, s/step)."""
    import time

    mm, md = mj_model(desc)
    mujoco.mj_resetDataKeyframe(mm, md, mm.key("home").id)
    names = [mm.actuator(i).name for i in range(mm.nu)]
    spec = {j.name: j for j in desc.joints}
    qadr = np.array([mm.jnt_qposadr[mm.joint(n).id] for n in names])
    vadr = np.array([mm.jnt_dofadr[mm.joint(n).id] for n in names])
    kp = np.array([spec[n].kp for n in names])
    kd = np.array([spec[n].kd for n in names])
    q_home = np.array([spec[n].home for n in names])
    effort = np.array([spec[n].effort for n in names])
    lower = np.array([spec[n].lower for n in names])
    upper = np.array([spec[n].upper for n in names])
    z_min, violation, t_step = math.inf, 0.0, 0.0
    steps = round(seconds / mm.opt.timestep)
    for _ in range(steps):
        q, v = md.qpos[qadr], md.qvel[vadr]
        md.ctrl[:] = np.clip(kp * (q_home - q) - kd * v + md.qfrc_bias[vadr], -effort, effort)
        t0 = time.perf_counter()
        mujoco.mj_step(mm, md)
        t_step += time.perf_counter() - t0
        z_min = min(z_min, md.qpos[2])
        q = md.qpos[qadr]
        violation = max(violation, float(np.max(lower - q)), float(np.max(q - upper)))
    return z_min, violation, t_step / steps


def test_pd_gravity_rollout_stands(desc: RobotDescription) -> None:
    z_min, violation, t_step = pd_gravity_rollout(desc, 2.0)
    print(
        f"{desc.name}: min base z {z_min:.4f} m (home {desc.home_base_height:.4f}), "
        f"mj_step {t_step * 1e6:.1f} us"
    )
    assert z_min > 0.85 * desc.home_base_height
    assert violation < 1e-3  # MuJoCo limits are soft: allow 1 mrad


# ------------------------------------------------------------------------------------------ home pose


def test_home_arm_pose(desc: RobotDescription) -> None:
    """EE 0.3-0.47 m ahead of / above the arm base, pointing forward-down, away from limits/singularities."""
    model = pin.buildModelFromXML(desc.urdf_xml)
    data = model.createData()
    q = pin.neutral(model)
    for j in desc.joints:
        q[model.idx_qs[model.getJointId(j.name)]] = j.home
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    ee = model.getFrameId(desc.ee_frame)
    T_ee = data.oMf[ee]
    p_base_ee = T_ee.translation - data.oMf[model.getFrameId(desc.extra["arm_base_frame"])].translation
    assert 0.3 <= p_base_ee[0] <= 0.47 and 0.15 <= p_base_ee[2] <= 0.35 and abs(p_base_ee[1]) < 0.02
    approach = T_ee.rotation[:, 0]
    pitch_down = math.degrees(math.asin(-approach[2]))
    assert approach[0] > 0.85 and 10.0 <= pitch_down <= 35.0
    for name in desc.arm_joints:
        j = desc.joint(name)
        assert min(j.home - j.lower, j.upper - j.home) >= 0.25, name
    iv = [model.idx_vs[model.getJointId(n)] for n in desc.arm_joints]
    J = pin.getFrameJacobian(model, data, ee, pin.LOCAL_WORLD_ALIGNED)[:, iv]
    manipulability = math.sqrt(np.linalg.det(J @ J.T))
    sigma_min = np.linalg.svd(J, compute_uv=False).min()
    print(f"{desc.name}: arm manipulability at home {manipulability:.4f}, min singular value {sigma_min:.3f}")
    assert manipulability > 5e-3
    assert sigma_min > 0.08


def test_home_legs_symmetric(desc: RobotDescription) -> None:
    """All four foot spheres are at one height at home, so all of them touch the floor."""
    model, data = pin_model(desc)
    pin.framesForwardKinematics(model, data, home_q_pin(desc, model))
    z = [data.oMf[model.getFrameId(f)].translation[2] for f in desc.foot_frames.values()]
    np.testing.assert_allclose(np.array(z) - desc.foot_radius, -1e-4, atol=1e-9)


# ------------------------------------------------------------------------------------------ processing


def test_missing_model_file_is_a_clear_error() -> None:
    with pytest.raises(RobotDataError, match="nope_description"):
        model_file("nope_description/urdf/nope.urdf")


def test_equivalent_box_inverts_box_inertia() -> None:
    mass, size = 2.0, np.array([0.3, 0.1, 0.05])
    a, b, c = size
    inertia_box = mass / 12.0 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])
    R = rpy_to_matrix((0.3, -0.2, 1.1))
    got, R_got = equivalent_box(mass, R @ inertia_box @ R.T)
    assert sorted(got) == pytest.approx(sorted(size))
    inertia_back = mass / 12.0 * np.diag([g @ g - x * x for g in [got] for x in got])
    np.testing.assert_allclose(R_got @ inertia_back @ R_got.T, R @ inertia_box @ R.T, atol=1e-12)


def test_source_problems_fixed() -> None:
    b1 = pin.buildModelFromXML(registry.get("b1_z1").urdf_xml)
    assert not b1.existFrame("base") and b1.existFrame(
        "gripperStator_joint"
    )  # dummy root gone, joint renamed
    anymal = pin.buildModelFromXML(registry.get("anymal_kinova").urdf_xml)
    assert not anymal.existFrame("base_inertia")
    assert anymal.frames[anymal.getFrameId("base")].inertia.mass > 16.0  # base_inertia's 16.8 kg moved in
    go2 = registry.get("go2_z1")
    assert "package://" not in go2.urdf_xml and "<mesh" not in go2.urdf_xml
    assert not pin.buildModelFromXML(go2.urdf_xml).existFrame("world")
