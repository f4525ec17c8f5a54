"""ANYbotics ANYmal B with a Kinova Jaco2 j2s6s200 arm (example-robot-data ``anymal-kinova.urdf``).

Feet map LF→FL, RF→FR, LH→RL, RH→RR; URDF joint names are kept.

Source problems fixed by the generic processing: root ``base`` has 1e-6 kg and
an invalid inertia, the real inertia is in the fixed leaf ``base_inertia``
(moved into ``base``); leg limits ±9.42 rad and Kinova joints 1/4/6 ±2π are
"no limit" placeholders (set to ±π); Kinova collision meshes are .dae
(inertia-equivalent boxes); the foot link origin is 23.25 mm below the sole
sphere centre, so frames ``<LEG>_FOOT_center`` are added. The Kinova finger
joints are fixed in this URDF (fingers open): there is no gripper joint.

Gains: ANYmal 30.5 kg + 5.2 kg arm, 80 N m on every leg joint, i.e. 0.59 of the
B1 + Z1 mass and 0.6-0.9 of its torque limits: Kp 300 x 0.67 ≈ 200; Kd for the
B1 damping ratio with armature 0.03 vs 0.05 kg m²: 8 x sqrt(0.67 x 0.6) ≈ 5.
Kinova: shoulder/elbow (40/80/40 N m, like the Z1's 30/60/30) Kp 600 / Kd 12 as
the Z1; wrist (20 N m, 2/3 of the Z1 wrist) Kp 400 / Kd 8. Armature: legs
0.03 kg m² (high-ratio series-elastic drives), Kinova shoulder 0.02 and wrist
0.01 kg m² (harmonic drives): chosen, not identified.
"""

from __future__ import annotations

import math

from robots.description import FOOT_ORDER
from robots.recipe import Frame, JointGroup, RobotRecipe

LEG_PREFIX = {"FL": "LF", "FR": "RF", "RL": "LH", "RR": "RH"}
LEGS = tuple(f"{LEG_PREFIX[f]}_{p}" for f in FOOT_ORDER for p in ("HAA", "HFE", "KFE"))
ARM = tuple(f"j2s6s200_joint_{i}" for i in range(1, 7))


def _leg_home(foot: str) -> dict[str, float]:
    front = foot.startswith("F")
    p = LEG_PREFIX[foot]
    return {f"{p}_HAA": 0.0, f"{p}_HFE": 0.4 if front else -0.4, f"{p}_KFE": -0.8 if front else 0.8}


#: Kinova home: j1 = -pi/2 undoes the mount yaw, shoulder back, elbow folded (the Jaco's usual home
#: shape), wrist pitched: tool centre 0.46 m ahead of and 0.27 m above the arm base, pointing
#: forward 25 deg down; nearest limit j3 (0.32 rad); manipulability 0.012 (checked in tests).
ARM_HOME = {
    "j2s6s200_joint_1": -math.pi / 2,
    "j2s6s200_joint_2": 3.4,
    "j2s6s200_joint_3": 0.65,
    "j2s6s200_joint_4": 0.0,
    "j2s6s200_joint_5": 2.4,
    "j2s6s200_joint_6": 0.0,
}

RECIPE = RobotRecipe(
    name="anymal_kinova",
    summary="ANYbotics ANYmal B (30 kg) + Kinova Jaco2 6-DoF arm (fingers fixed open); anymal-kinova.urdf",
    urdf="anymal_b_simple_description/robots/anymal-kinova.urdf",
    base_frame="base",
    foot_links={f: f"{LEG_PREFIX[f]}_FOOT" for f in FOOT_ORDER},
    imu_link="imu_link",
    arm_base_frame="j2s6s200_link_base",
    # Kinova's TCP (= j2s6s200_end_effector): 0.16 m down the wrist axis, between the fingertips;
    # x = approach direction.
    ee=Frame("ee", "j2s6s200_link_6", (0.0, 0.0, -0.16), (math.pi, math.pi / 2, 0.0)),
    camera=Frame("camera", "base", (0.2655, 0.0, 0.15)),  # front face of the base box, above the arm mount
    leg_joints=LEGS,
    arm_joints=ARM,
    gripper_joint=None,
    gripper_open=0.0,
    gripper_closed=0.0,
    groups=(
        JointGroup(LEGS, kp=200.0, kd=5.0, armature=0.03),
        # kd 20, not the Z1's 12: with the Jaco's shoulder/elbow inertia (0.22-0.35 kg m²
        # at home) 12 gives a damping ratio of 0.41-0.53, and joint_2 overshot its
        # 0.63 rad/s limit in the PD loop (0.66 rad/s while commanded 0.31) in TS2b.
        # 20 gives 0.68-0.89.
        JointGroup(ARM[:3], kp=600.0, kd=20.0, armature=0.02),
        JointGroup(ARM[3:], kp=400.0, kd=8.0, armature=0.01),
    ),
    home={k: v for f in FOOT_ORDER for k, v in _leg_home(f).items()} | ARM_HOME,
)
