"""Unitree B1 with the Unitree Z1 arm (example-robot-data ``b1-z1.urdf``).

Source problems fixed by the generic processing: root ``base`` is a 1e-6 kg dummy
fixed to ``trunk`` (removed, ``trunk`` is the floating base); fixed joint
``gripperStator`` shares its link's name (renamed ``gripperStator_joint``); the
Z1 gripper collision STLs become bounding boxes.

Gains (thesis §6.2.1): legs Kp 300 / Kd 8, arm and gripper Kp 600 / Kd 12.
Armature: legs 0.05 kg m² (large B1 actuators, 56 kg robot), Z1 joints
0.01 kg m², gripper 0.005 kg m² — chosen, not identified.
"""

from __future__ import annotations

from robots.description import FOOT_ORDER
from robots.recipe import Frame, JointGroup, RobotRecipe

LEGS = tuple(f"{f}_{p}_joint" for f in FOOT_ORDER for p in ("hip", "thigh", "calf"))
ARM = tuple(f"joint{i}" for i in range(1, 7))
GRIPPER = "jointGripper"

#: Z1 jaws meet on the plane z = -9 mm of the stator frame, pads span x = 95..149 mm.
Z1_EE = Frame("ee", "gripperStator", (0.12, 0.0, -0.009))
#: Z1 arm home: upper arm near vertical, forearm forward and down, gripper pitched 23 deg down;
#: tool centre 0.37 m ahead of and 0.25 m above link00, every joint >= 0.7 rad from its limits,
#: manipulability sqrt(det J J^T) = 0.011 (checked in tests/test_robots.py).
#: Gripper home -0.1 rad: nearly closed but off the 0 rad stop, so the PD does not push into the limit.
Z1_HOME = {
    "joint1": 0.0,
    "joint2": 1.25,
    "joint3": -0.7,
    "joint4": -0.15,
    "joint5": 0.0,
    "joint6": 0.0,
    GRIPPER: -0.1,
}
# rad; 0 = jaws closed (the joint's upper limit), negative opens. "Closed" is commanded 5 mrad
# inside the limit: a set-point on the hard limit made the simulator sit 3e-9 rad past it.
Z1_GRIPPER_OPEN, Z1_GRIPPER_CLOSED = -1.0, -0.005


def unitree_leg_home(thigh: float = 0.8, calf: float = -1.5) -> dict[str, float]:
    return {
        f"{f}_{p}_joint": v for f in FOOT_ORDER for p, v in (("hip", 0.0), ("thigh", thigh), ("calf", calf))
    }


RECIPE = RobotRecipe(
    name="b1_z1",
    summary="Unitree B1 (56 kg) + Z1 6-DoF arm with 1-DoF gripper (5.2 kg); URDF b1-z1.urdf",
    urdf="b1_description/urdf/b1-z1.urdf",
    base_frame="trunk",
    foot_links={f: f"{f}_foot" for f in FOOT_ORDER},
    imu_link="imu_link",
    arm_base_frame="link00",
    ee=Z1_EE,
    camera=Frame("camera", "trunk", (0.3235, 0.0, 0.0)),  # centre of the trunk box front face
    leg_joints=LEGS,
    arm_joints=ARM,
    gripper_joint=GRIPPER,
    gripper_open=Z1_GRIPPER_OPEN,
    gripper_closed=Z1_GRIPPER_CLOSED,
    groups=(
        JointGroup(LEGS, kp=300.0, kd=8.0, armature=0.05),
        JointGroup(ARM, kp=600.0, kd=12.0, armature=0.01),
        JointGroup((GRIPPER,), kp=600.0, kd=12.0, armature=0.005),
    ),
    home={**unitree_leg_home(), **Z1_HOME},
)
