"""Generic MJCF generation from a processed URDF with MuJoCo's URDF importer + ``MjSpec`` edits.

The URDF is imported with ``fusestatic="false"`` so every URDF link, including
the massless frames (``ee``, ``camera``, foot centres), stays a MuJoCo body of
the same name, and with ``discardvisual="true"``. Then:

* a free joint ``root_joint`` (pinocchio's name for its free flyer) on the base body;
* ``option``: timestep 1 ms, ``implicitfast`` integrator, elliptic cones, impratio 10;
* floor plane ``floor`` (friction 1.0, contype 1, conaffinity 1); robot geoms get
  contype 2 / conaffinity 1, so they touch the floor and anything else with
  contype 1 but never each other (self-collision off);
* per joint: ``armature`` (reflected rotor inertia), ``damping``, frictionloss 0
  (the URDF friction/damping of the Z1 are replaced: the PD gains carry the damping);
* one ``motor`` actuator per actuated joint, named like the joint, ctrlrange ±effort;
* site ``imu`` in the base body at the URDF IMU link position, axes of the base frame;
  sensors ``imu_quat`` (framequat), ``imu_gyro``, ``imu_acc``;
* per foot: the sole sphere geom named ``<FOOT>_foot_geom`` (condim 3), a site
  ``<FOOT>_site`` at the sphere centre (= the foot frame; in the sphere's body,
  as touch sensors only see their own body's geoms; site radius 1.2 x the foot
  radius so it contains the sole contact points) and touch sensor ``<FOOT>_touch``;
* cameras (``MjcfCamera``, for datasets and telemetry): ``front`` tracks the base from
  1.6 m ahead, ``wrist`` is fixed to the end-effector frame looking along its x axis;
* keyframe ``home``.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from robots.errors import RobotDataError

FREE_JOINT = "root_joint"
ROBOT_CONTYPE, ROBOT_CONAFFINITY = 2, 1
FLOOR_CONTYPE, FLOOR_CONAFFINITY = 1, 1
TIMESTEP_S = 0.001
TOUCH_SITE_SCALE = 1.2


@dataclass(frozen=True)
class MjcfJoint:
    """Actuated joint data the MJCF needs: torque limit N m, armature kg m², damping N m s / rad."""

    name: str
    effort: float
    armature: float
    damping: float


@dataclass(frozen=True)
class MjcfFoot:
    """``key`` in FOOT_ORDER; ``geom_body`` holds the sole sphere, centred at ``centre`` (body frame, m)."""

    key: str
    geom_body: str
    centre: tuple[float, float, float]
    radius: float


@dataclass(frozen=True)
class MjcfCamera:
    """A camera in ``body`` at ``pos`` (body frame, m) whose image x / y axes are ``xaxis``
    / ``yaxis`` (body frame; it looks along -(x × y)). track: keep the offset and
    orientation fixed in the world (follows the body's position only)."""

    name: str
    body: str
    pos: tuple[float, float, float]
    xaxis: tuple[float, float, float]
    yaxis: tuple[float, float, float]
    fovy_deg: float = 60.0
    track: bool = False


def _add_camera(spec: mujoco.MjSpec, cam: MjcfCamera) -> None:
    x, y = np.array(cam.xaxis, float), np.array(cam.yaxis, float)
    x /= np.linalg.norm(x)
    y -= x * (x @ y)
    y /= np.linalg.norm(y)
    R = np.column_stack([x, y, np.cross(x, y)])
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, R.ravel())
    mode = mujoco.mjtCamLight.mjCAMLIGHT_TRACK if cam.track else mujoco.mjtCamLight.mjCAMLIGHT_FIXED
    _body(spec, cam.body).add_camera(
        name=cam.name, pos=list(cam.pos), quat=quat.tolist(), fovy=cam.fovy_deg, mode=mode
    )


def _body(spec: mujoco.MjSpec, name: str) -> mujoco.MjsBody:
    body = spec.body(name)
    if body is None:
        raise RobotDataError(f"MJCF has no body {name!r}; bodies: {[b.name for b in spec.bodies]}")
    return body


def build_mjcf(
    urdf_xml: str,
    *,
    model_name: str,
    base_body: str,
    joints: Sequence[MjcfJoint],
    feet: Sequence[MjcfFoot],
    imu_pos: Sequence[float],
    home_joint_q: Mapping[str, float],
    home_base_height: float,
    cameras: Sequence[MjcfCamera] = (),
) -> str:
    """MJCF text for ``urdf_xml`` (see module docstring)."""
    ext = '<mujoco><compiler discardvisual="true" fusestatic="false" balanceinertia="false"/></mujoco>'
    urdf_for_mj = re.sub(r"(<robot\b[^>]*>)", r"\1" + ext, urdf_xml, count=1)
    spec = mujoco.MjSpec.from_string(urdf_for_mj)
    spec.modelname = model_name
    spec.option.timestep = TIMESTEP_S
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    # Elliptic friction cones with a high impratio: MuJoCo's default soft pyramidal
    # friction lets loaded feet creep ~1 cm per body shift, which is not what rubber
    # feet on a floor do (MuJoCo's docs recommend this for legged robots).
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = 10.0

    base = _body(spec, base_body)
    if base.parent.name != "world":
        raise RobotDataError(f"base body {base_body!r} is not the root of the MuJoCo tree")
    base.add_freejoint(name=FREE_JOINT)

    for g in spec.geoms:
        if g.contype or g.conaffinity:  # leave purely visual geoms (if any) non-colliding
            g.contype, g.conaffinity = ROBOT_CONTYPE, ROBOT_CONAFFINITY
    spec.worldbody.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[0.0, 0.0, 0.05],
        friction=[1.0, 0.005, 0.0001],
        contype=FLOOR_CONTYPE,
        conaffinity=FLOOR_CONAFFINITY,
        condim=3,
    )
    spec.worldbody.add_light(
        name="sun", pos=[0.0, 0.0, 3.0], dir=[0.0, 0.0, -1.0], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL
    )

    mj_joints = {j.name: j for j in spec.joints if j.name != FREE_JOINT}
    wanted = {j.name for j in joints}
    if set(mj_joints) != wanted:
        raise RobotDataError(
            f"MuJoCo joints {sorted(mj_joints)} differ from the actuated joints {sorted(wanted)}"
        )
    for j in joints:
        mj = mj_joints[j.name]
        mj.armature, mj.frictionloss = j.armature, 0.0
        mj.damping = [j.damping, 0.0, 0.0]  # MuJoCo 4: damping is a polynomial, [linear, ., .]
        act = spec.add_actuator(name=j.name, target=j.name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_motor()
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.ctrlrange = [-j.effort, j.effort]

    base.add_site(name="imu", pos=list(imu_pos), size=[0.01, 0.01, 0.01])
    site = mujoco.mjtObj.mjOBJ_SITE
    spec.add_sensor(name="imu_quat", type=mujoco.mjtSensor.mjSENS_FRAMEQUAT, objtype=site, objname="imu")
    spec.add_sensor(name="imu_gyro", type=mujoco.mjtSensor.mjSENS_GYRO, objtype=site, objname="imu")
    spec.add_sensor(name="imu_acc", type=mujoco.mjtSensor.mjSENS_ACCELEROMETER, objtype=site, objname="imu")

    for foot in feet:
        spheres = [g for g in _body(spec, foot.geom_body).geoms if g.type == mujoco.mjtGeom.mjGEOM_SPHERE]
        if len(spheres) != 1:
            raise RobotDataError(f"foot body {foot.geom_body!r} has {len(spheres)} sphere geoms, expected 1")
        spheres[0].name = f"{foot.key}_foot_geom"
        spheres[0].condim = 3
        # A touch sensor only counts contacts of geoms in the site's own body: site next to the sphere.
        _body(spec, foot.geom_body).add_site(
            name=f"{foot.key}_site",
            pos=list(foot.centre),
            type=mujoco.mjtGeom.mjGEOM_SPHERE,
            size=[TOUCH_SITE_SCALE * foot.radius, 0.0, 0.0],
        )
        spec.add_sensor(
            name=f"{foot.key}_touch",
            type=mujoco.mjtSensor.mjSENS_TOUCH,
            objtype=site,
            objname=f"{foot.key}_site",
        )

    for cam in cameras:
        _add_camera(spec, cam)

    model = spec.compile()
    qpos = model.qpos0.copy()
    adr = model.jnt_qposadr[model.joint(FREE_JOINT).id]
    qpos[adr : adr + 7] = [0.0, 0.0, home_base_height, 1.0, 0.0, 0.0, 0.0]
    for name, value in home_joint_q.items():
        qpos[model.jnt_qposadr[model.joint(name).id]] = value
    spec.add_key(name="home", qpos=qpos.tolist(), ctrl=np.zeros(model.nu).tolist())
    model = spec.compile()
    xml = full_precision_xml(spec, model)
    _check_same_model(model, mujoco.MjModel.from_xml_string(xml))
    return xml


# --------------------------------------------------------------------------- full-precision XML

# MjSpec.to_xml writes 6 significant digits (errors of ~1e-6 m / rad per body); the numbers below
# are rewritten from the compiled model's doubles (what to_xml writes is that model, e.g. the
# principal inertia). Elements are matched by name; a body's geoms by their order in the body.


def _set(elem: ET.Element, attr: str, values: np.ndarray) -> None:
    text = elem.get(attr)
    if text is None:
        return
    n = len(text.split())
    values = np.atleast_1d(values).ravel()
    if len(values) < n:
        raise RobotDataError(f"MJCF writer: <{elem.tag} {attr}> has {n} numbers, model {len(values)}")
    elem.set(attr, " ".join(repr(float(v)) for v in values[:n]))


def _patch_body(elem: ET.Element, m: mujoco.MjModel) -> None:
    b = m.body(elem.get("name")).id
    _set(elem, "pos", m.body_pos[b])
    _set(elem, "quat", m.body_quat[b])
    inertial = elem.find("inertial")
    if inertial is not None:
        _set(inertial, "pos", m.body_ipos[b])
        _set(inertial, "quat", m.body_iquat[b])
        _set(inertial, "mass", m.body_mass[b])
        _set(inertial, "diaginertia", m.body_inertia[b])
    for j in elem.iterfind("joint"):
        jid = m.joint(j.get("name")).id
        _set(j, "pos", m.jnt_pos[jid])
        _set(j, "axis", m.jnt_axis[jid])
        _set(j, "range", m.jnt_range[jid])
    geoms = elem.findall("geom")
    if len(geoms) != m.body_geomnum[b]:
        raise RobotDataError(
            f"MJCF writer: body {elem.get('name')!r} has {len(geoms)} geoms, model {m.body_geomnum[b]}"
        )
    for k, g in enumerate(geoms):
        gid = m.body_geomadr[b] + k
        _set(g, "pos", m.geom_pos[gid])
        _set(g, "quat", m.geom_quat[gid])
        _set(g, "size", m.geom_size[gid])
    for site in elem.iterfind("site"):
        sid = m.site(site.get("name")).id
        _set(site, "pos", m.site_pos[sid])
        _set(site, "quat", m.site_quat[sid])
        _set(site, "size", m.site_size[sid])
    for child in elem.iterfind("body"):
        _patch_body(child, m)


def full_precision_xml(spec: mujoco.MjSpec, model: mujoco.MjModel) -> str:
    """``spec.to_xml()`` with kinematic/inertial numbers written at full double precision from ``model``."""
    root = ET.fromstring(spec.to_xml())
    for body in root.find("worldbody").iterfind("body"):
        _patch_body(body, model)
    for act in root.iterfind("actuator/*"):
        a = model.actuator(act.get("name"))
        _set(act, "ctrlrange", a.ctrlrange)
        is_motor = (
            a.dyntype[0] == mujoco.mjtDyn.mjDYN_NONE
            and a.gaintype[0] == mujoco.mjtGain.mjGAIN_FIXED
            and a.biastype[0] == mujoco.mjtBias.mjBIAS_NONE
            and a.gainprm[0] == 1.0
        )
        if act.tag == "general" and is_motor and not act.get("gainprm") and not act.get("biasprm"):
            act.tag = "motor"  # same semantics, clearer text
    for key in root.iterfind("keyframe/key"):
        _set(key, "qpos", model.key(key.get("name")).qpos)
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="unicode") + "\n"


def _check_same_model(a: mujoco.MjModel, b: mujoco.MjModel) -> None:
    fields = (
        "body_pos",
        "body_quat",
        "body_ipos",
        "body_iquat",
        "body_mass",
        "body_inertia",
        "jnt_range",
        "jnt_axis",
        "geom_pos",
        "geom_quat",
        "geom_size",
        "site_pos",
        "dof_armature",
        "actuator_ctrlrange",
        "key_qpos",
        "actuator_gainprm",
        "actuator_biasprm",
        "actuator_gaintype",
        "actuator_biastype",
        "actuator_dyntype",
        "actuator_trnid",
        "actuator_gear",
        "dof_damping",
        "dof_frictionloss",
        "geom_contype",
        "geom_conaffinity",
        "geom_condim",
        "geom_friction",
        "opt.timestep",
    )

    def get(m: mujoco.MjModel, f: str) -> np.ndarray:
        obj = m
        for part in f.split("."):
            obj = getattr(obj, part)
        return np.asarray(obj, dtype=float)

    for f in fields:
        x, y = get(a, f), get(b, f)
        if x.shape != y.shape or not np.allclose(x, y, atol=1e-12):
            raise RobotDataError(f"MJCF writer: {f} differs after the XML round trip")
