"""What the rest of lta-console knows about a robot.

A :class:`RobotDescription` is plain data: the processed URDF text (for
pinocchio, floating base added by the consumer), the MJCF text generated from it
(for MuJoCo), frame and joint names, home pose, limits and PD gains.
"""

from __future__ import annotations

from dataclasses import dataclass, field

#: Foot order used everywhere in lta-console (trace columns, contact arrays).
FOOT_ORDER: tuple[str, ...] = ("FL", "FR", "RL", "RR")


@dataclass(frozen=True)
class JointSpec:
    """One actuated joint.

    Attributes:
        name: joint name, identical in the URDF and the MJCF.
        lower, upper: position limits, rad.
        velocity: velocity limit, rad/s (hardware value, no safety factor).
        effort: torque limit, N m.
        kp: PD stiffness, N m / rad.  kd: PD damping, N m s / rad.
        home: home (standing) position, rad.
    """

    name: str
    lower: float
    upper: float
    velocity: float
    effort: float
    kp: float
    kd: float
    home: float


@dataclass(frozen=True)
class RobotDescription:
    """A legged manipulator, ready for pinocchio and MuJoCo.

    Attributes:
        name: registry key, e.g. ``"b1_z1"``.
        urdf_xml: processed URDF text (unique joint/link names, no meshes
            needed, base inertia fixed). Fixed base; consumers add the free flyer.
        mjcf_xml: MJCF text: floor, free joint on the base body, one ``motor``
            actuator per actuated joint named like the joint (ctrlrange =
            ±effort), sensors ``imu_quat`` (framequat), ``imu_gyro``,
            ``imu_acc`` on site ``imu``, and per foot a touch sensor
            ``<FOOT>_touch`` and a site ``<FOOT>_site`` at the sole centre.
            Robot self-collision disabled; robot geoms collide with the floor.
        base_frame: URDF link of the floating base.
        foot_frames: foot contact-point frame per foot key in FOOT_ORDER.
        foot_radius: radius of the foot sphere, m (contact point = frame origin
            minus this radius along world z).
        ee_frame: arm end-effector frame (tool centre point).
        camera_frame: frame carrying the operator's camera.
        leg_joints: the 12 leg joints in FOOT_ORDER, hip→knee per leg.
        arm_joints: arm joints from base to wrist (without gripper).
        gripper_joint: the gripper joint, or None.
        gripper_open, gripper_closed: gripper joint positions, rad.
        joints: every actuated joint (legs, arm, gripper) with limits and gains.
        home_base_height: base-frame height above the floor at home, m.
    """

    name: str
    urdf_xml: str
    mjcf_xml: str
    base_frame: str
    foot_frames: dict[str, str]
    foot_radius: float
    ee_frame: str
    camera_frame: str
    leg_joints: tuple[str, ...]
    arm_joints: tuple[str, ...]
    gripper_joint: str | None
    gripper_open: float
    gripper_closed: float
    joints: tuple[JointSpec, ...]
    home_base_height: float
    summary: str = ""
    extra: dict[str, str] = field(default_factory=dict)

    def joint(self, name: str) -> JointSpec:
        for j in self.joints:
            if j.name == name:
                return j
        raise KeyError(f"robot {self.name!r} has no joint {name!r}; joints: {[j.name for j in self.joints]}")
