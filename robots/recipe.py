"""Per-robot data (:class:`RobotRecipe`) and the generic build into a :class:`RobotDescription`.

A recipe names the source URDF(s), the links that matter (base, feet, IMU,
arm base), the frames to add (``ee``, ``camera``), the joint grouping with PD
gains / armature, and the home pose. :func:`build` runs the generic URDF
repairs (:mod:`robots.urdf_tools`), computes the home base height by forward
kinematics and generates the MJCF (:mod:`robots.mjcf_tools`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from robots.description import FOOT_ORDER, JointSpec, RobotDescription
from robots.errors import RobotDataError
from robots.mjcf_tools import MjcfCamera, MjcfFoot, MjcfJoint, build_mjcf
from robots.package_data import model_file
from robots.urdf_tools import Urdf

#: Home foot spheres sink this far into the floor so MuJoCo reports the 4 contacts at mj_forward, m.
HOME_PRELOAD_M = 1e-4


@dataclass(frozen=True)
class Frame:
    """A frame added as a massless fixed link: pose of ``name`` in ``parent`` (m, rad rpy)."""

    name: str
    parent: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Mount:
    """Another URDF (path under example-robot-data/robots) fixed onto ``parent``."""

    urdf: str
    parent: str
    joint_name: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    prefix: str = ""  # applied only to names that collide


@dataclass(frozen=True)
class JointGroup:
    """Joints sharing PD gains (kp N m/rad, kd N m s/rad) and MuJoCo armature (kg m²) / damping."""

    joints: tuple[str, ...]
    kp: float
    kd: float
    armature: float
    damping: float = 0.05


@dataclass(frozen=True)
class RobotRecipe:
    """Everything robot-specific needed to build a :class:`RobotDescription`."""

    name: str
    summary: str
    urdf: str
    base_frame: str
    foot_links: Mapping[str, str]  # FOOT_ORDER key -> URDF link carrying the sole sphere
    imu_link: str
    arm_base_frame: str
    ee: Frame
    camera: Frame
    leg_joints: tuple[str, ...]
    arm_joints: tuple[str, ...]
    gripper_joint: str | None
    gripper_open: float
    gripper_closed: float
    groups: tuple[JointGroup, ...]
    home: Mapping[str, float]
    mounts: tuple[Mount, ...] = ()
    limit_overrides: Mapping[str, tuple[float, float]] = field(default_factory=dict)


def process_urdf(
    recipe: RobotRecipe, keep_visuals: bool = False
) -> tuple[Urdf, dict[str, str], dict[str, tuple[float, float, float]], float]:
    """Repaired URDF with added frames; per foot key its frame and sphere centre (foot link axes); radius.

    ``keep_visuals``: keep the visual meshes (for drawing, :mod:`robots.visuals`); the
    kinematic and MuJoCo models are built without them.
    """
    urdf = Urdf.from_file(model_file(recipe.urdf))
    urdf.strip_tags()
    if not keep_visuals:
        urdf.drop_mesh_visuals()
    urdf.remove_dummy_root()
    for m in recipe.mounts:
        other = Urdf.from_file(model_file(m.urdf))
        other.strip_tags()
        if not keep_visuals:
            other.drop_mesh_visuals()
        other.remove_dummy_root()
        urdf.attach(other, m.parent, m.joint_name, m.xyz, m.rpy, m.prefix)
    urdf.absorb_inertial_leaves()
    urdf.fix_name_collisions()
    urdf.repair_inertias()

    if set(recipe.foot_links) != set(FOOT_ORDER):
        raise RobotDataError(f"{recipe.name}: foot_links keys {sorted(recipe.foot_links)} != {FOOT_ORDER}")
    foot_frames: dict[str, str] = {}
    centres: dict[str, tuple[float, float, float]] = {}
    radii = []
    for key in FOOT_ORDER:
        link = recipe.foot_links[key]
        centre, radius = urdf.foot_sphere(link)
        centres[key] = (float(centre[0]), float(centre[1]), float(centre[2]))
        radii.append(radius)
        if np.linalg.norm(centre) < 1e-9:
            foot_frames[key] = link
        else:
            foot_frames[key] = f"{link}_center"
            urdf.add_frame(foot_frames[key], link, tuple(centre))
            urdf.log.append(f"foot {key}: added frame {foot_frames[key]!r} at the sphere centre {centre}")
    if max(radii) - min(radii) > 1e-9:
        raise RobotDataError(f"{recipe.name}: feet have different radii {radii}")
    urdf.mesh_collisions_to_primitives()
    for frame in (recipe.ee, recipe.camera):
        urdf.add_frame(frame.name, frame.parent, frame.xyz, frame.rpy)
    urdf.normalise_limits(recipe.limit_overrides)
    if urdf.root_link() != recipe.base_frame:
        raise RobotDataError(
            f"{recipe.name}: URDF root is {urdf.root_link()!r}, recipe says {recipe.base_frame!r}"
        )
    return urdf, foot_frames, centres, radii[0]


def joint_specs(recipe: RobotRecipe, urdf: Urdf) -> tuple[JointSpec, ...]:
    """JointSpecs in order legs (FOOT_ORDER), arm, gripper, checked against the URDF."""
    order = (
        *recipe.leg_joints,
        *recipe.arm_joints,
        *((recipe.gripper_joint,) if recipe.gripper_joint else ()),
    )
    found = {j.name: j for j in urdf.actuated_joints()}
    if len(recipe.leg_joints) != 12 or set(order) != set(found) or len(order) != len(found):
        raise RobotDataError(
            f"{recipe.name}: recipe joints {list(order)} do not match the URDF actuated joints {list(found)}"
        )
    group_of: dict[str, JointGroup] = {}
    for g in recipe.groups:
        for name in g.joints:
            if name in group_of:
                raise RobotDataError(f"{recipe.name}: joint {name!r} is in two gain groups")
            group_of[name] = g
    missing = [n for n in order if n not in group_of or n not in recipe.home]
    if missing or set(recipe.home) != set(order):
        raise RobotDataError(f"{recipe.name}: joints without gains/home or unknown home joints: {missing}")
    specs = []
    for name in order:
        j, g, home = found[name], group_of[name], recipe.home[name]
        if not j.lower <= home <= j.upper:
            raise RobotDataError(f"{recipe.name}: home {name}={home} outside [{j.lower}, {j.upper}]")
        specs.append(JointSpec(name, j.lower, j.upper, j.velocity, j.effort, g.kp, g.kd, home))
    return tuple(specs)


def home_base_height(
    urdf_xml: str, home: Mapping[str, float], foot_frames: Mapping[str, str], radius: float
) -> float:
    """Base height (m) with a level base at which the lowest foot sphere touches z=0 (minus the preload)."""
    model = pin.buildModelFromXML(urdf_xml)  # fixed base at the origin
    data = model.createData()
    q = pin.neutral(model)
    for name, value in home.items():
        q[model.idx_qs[model.getJointId(name)]] = value
    pin.framesForwardKinematics(model, data, q)
    z = [data.oMf[model.getFrameId(f)].translation[2] for f in foot_frames.values()]
    return float(-min(z) + radius - HOME_PRELOAD_M)


#: Wrist camera pitch below the end-effector's x axis, rad; front camera pitch below level.
_WRIST_PITCH, _FRONT_PITCH = math.radians(20.0), math.radians(12.0)


def dataset_cameras(recipe: RobotRecipe) -> tuple[MjcfCamera, ...]:
    """``front``: 1.6 m ahead of the base, 0.5 m up, looking back at the robot (tracking
    the base); ``wrist``: 20 cm behind and 10 cm above the tool centre point (on the
    forearm), looking along the end-effector's x axis, pitched down 20° (the gripper in
    view)."""
    sf, cf = math.sin(_FRONT_PITCH), math.cos(_FRONT_PITCH)
    sw, cw = math.sin(_WRIST_PITCH), math.cos(_WRIST_PITCH)
    return (
        MjcfCamera(
            "front",
            recipe.base_frame,
            (1.6, 0.0, 0.5),
            (0.0, 1.0, 0.0),
            (-sf, 0.0, cf),
            fovy_deg=50.0,
            track=True,
        ),
        MjcfCamera("wrist", recipe.ee.name, (-0.2, 0.0, 0.1), (0.0, -1.0, 0.0), (sw, 0.0, cw), fovy_deg=75.0),
    )


#: Gripper set-points must lie this far (rad or m) inside the joint's range: a set-point on a
#: hard limit has the PD (and the simulator) sit on it and a hair past it.
GRIPPER_LIMIT_MARGIN = 1e-3


def build(recipe: RobotRecipe) -> RobotDescription:
    urdf, foot_frames, centres, radius = process_urdf(recipe)
    specs = joint_specs(recipe, urdf)
    if recipe.gripper_joint is not None:
        g = next(s for s in specs if s.name == recipe.gripper_joint)
        m = GRIPPER_LIMIT_MARGIN
        for what, v in (("gripper_open", recipe.gripper_open), ("gripper_closed", recipe.gripper_closed)):
            if not g.lower + m <= v <= g.upper - m:
                raise RobotDataError(
                    f"{recipe.name}: {what}={v} must be {m} inside {g.name}'s range [{g.lower}, {g.upper}]"
                )
    urdf_xml = urdf.to_xml()
    home = {s.name: s.home for s in specs}
    height = home_base_height(urdf_xml, home, foot_frames, radius)
    imu_pos, _ = urdf.fixed_pose(recipe.imu_link, recipe.base_frame)
    group_of = {n: g for g in recipe.groups for n in g.joints}
    mjcf_xml = build_mjcf(
        urdf_xml,
        model_name=recipe.name,
        base_body=recipe.base_frame,
        joints=[
            MjcfJoint(s.name, s.effort, group_of[s.name].armature, group_of[s.name].damping) for s in specs
        ],
        feet=[MjcfFoot(k, recipe.foot_links[k], centres[k], radius) for k in FOOT_ORDER],
        imu_pos=imu_pos,
        home_joint_q=home,
        home_base_height=height,
        cameras=dataset_cameras(recipe),
    )
    return RobotDescription(
        name=recipe.name,
        urdf_xml=urdf_xml,
        mjcf_xml=mjcf_xml,
        base_frame=recipe.base_frame,
        foot_frames=dict(foot_frames),
        foot_radius=radius,
        ee_frame=recipe.ee.name,
        camera_frame=recipe.camera.name,
        leg_joints=recipe.leg_joints,
        arm_joints=recipe.arm_joints,
        gripper_joint=recipe.gripper_joint,
        gripper_open=recipe.gripper_open,
        gripper_closed=recipe.gripper_closed,
        joints=specs,
        home_base_height=height,
        summary=recipe.summary,
        extra={
            "source_urdf": str(model_file(recipe.urdf)),
            "arm_base_frame": recipe.arm_base_frame,
            "imu_frame": recipe.imu_link,
            "urdf_fixes": "\n".join(urdf.log),
        },
    )
