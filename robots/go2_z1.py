"""Unitree Go2 with a Unitree Z1 arm, composed here (no such URDF upstream).

``go2.urdf`` + ``z1.urdf`` (its ``world`` dummy root removed), ``link00`` fixed
on the Go2 base. On the B1 the Z1 sits at x = 0.35 m (1.01 x the front-hip x
0.3455 m), 15 mm above the trunk top. On the Go2 the same rule gives x = 1.01 x
0.1934 = 0.196 m; the base mesh top there is z = 0.089 m, and 15 mm scaled by
the body height ratio (0.11 / 0.15) gives 11 mm, so z = 0.10 m.

Source problems fixed by the generic processing: all collisions are STL meshes
(bounding boxes; feet become spheres r = 22.9 mm reaching the lowest foot-mesh
vertex, centred at the foot link origin); ``imu``/``radar`` have zero-mass
inertials (removed); Z1 ``gripperStator`` joint/link name clash (renamed).

Gains: B1 legs use Kp 300 for 91-140 N m actuators; the Go2 has 23.7 / 45.4 N m,
about 0.27-0.32 of the B1 limits, and 0.35 of its mass (16.1 + 5.2 kg arm vs
55.7 + 5.2 kg), so Kp 300 x 0.27 ≈ 80. Kd keeps the B1 damping ratio
Kd / (2 sqrt(Kp J)) for a ~5x smaller joint inertia J (armature 0.01 vs 0.05 kg m²
dominates): 8 x sqrt(0.27 x 0.2) ≈ 1.9 → 2.0. Arm: Z1 values from the thesis
(Kp 600 / Kd 12). Armature: Go2 legs 0.01 kg m² (the MuJoCo Menagerie Go2 value),
Z1 as on the B1.
"""

from __future__ import annotations

from robots.b1_z1 import ARM, GRIPPER, Z1_EE, Z1_GRIPPER_CLOSED, Z1_GRIPPER_OPEN, Z1_HOME, unitree_leg_home
from robots.description import FOOT_ORDER
from robots.recipe import Frame, JointGroup, Mount, RobotRecipe

LEGS = tuple(f"{f}_{p}_joint" for f in FOOT_ORDER for p in ("hip", "thigh", "calf"))

RECIPE = RobotRecipe(
    name="go2_z1",
    summary="Unitree Go2 (16 kg) + Z1 arm (5.2 kg) on the base top, composed from go2.urdf + z1.urdf",
    urdf="go2_description/urdf/go2.urdf",
    mounts=(Mount("z1_description/urdf/z1.urdf", "base", "z1_mount_joint", (0.196, 0.0, 0.10)),),
    base_frame="base",
    foot_links={f: f"{f}_foot" for f in FOOT_ORDER},
    imu_link="imu",
    arm_base_frame="link00",
    ee=Z1_EE,
    camera=Frame("camera", "base", (0.33, 0.0, 0.02)),  # front face of the head (mesh x max 0.346 m)
    leg_joints=LEGS,
    arm_joints=ARM,
    gripper_joint=GRIPPER,
    gripper_open=Z1_GRIPPER_OPEN,
    gripper_closed=Z1_GRIPPER_CLOSED,
    groups=(
        JointGroup(LEGS, kp=80.0, kd=2.0, armature=0.01),
        JointGroup(ARM, kp=600.0, kd=12.0, armature=0.01),
        JointGroup((GRIPPER,), kp=600.0, kd=12.0, armature=0.005),
    ),
    home={**unitree_leg_home(), **Z1_HOME},
)
