"""The arm's reachable sphere, and EE position targets clamped into it.

Table 6.1's p_cmd sinusoids (§6.3.1: 0.3 / 0.3 / 0.6 m about the nominal EE) put ~13 % of
the z path beyond the Z1's reach on b1_z1. Given an unreachable target, the loco WBC's
EE task stretches the arm to a straight elbow (a singularity) and its limits, and from
there it comes back slowly or not at all when the target returns. The thesis is silent; a
careful choice is what teleoperation stacks do: the position target is moved onto the
sphere the arm can reach (radius ``margin`` × the largest shoulder-EE distance), along
the line from the shoulder. ``evaluate`` still scores the error to the unclamped command.
Measured, the kinematic walker over seeds 0-2 (flat-ground runs, which do not fall):
p_err 0.115 → 0.105 m (constant) and θ_err 0.226 → 0.208 / 0.255 → 0.233 rad (constant /
sinusoidal); sinusoidal p_err unchanged (0.109 / 0.111 m). It does not keep the arm out
of every bad basin: a target passing near joint 1's axis (above or below the shoulder)
can still leave it with the elbow and wrist at their limits.

Frames: the sphere's centre is the origin of the arm's second joint (shoulder pitch; it
lies on joint 1's axis, so joint 1 does not move it), fixed in the base frame; targets
and base pose in world coordinates, m.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from lta_control.model.robot_frames import RobotFrames
from lta_control.wbc.kinematics import KinematicModel

_CACHE: dict[tuple[str, int], tuple[np.ndarray, float]] = {}


def shoulder_reach(kin: KinematicModel, frames: RobotFrames, samples: int = 4000) -> tuple[np.ndarray, float]:
    """(shoulder centre in the base frame (3,), largest shoulder-EE distance, m), the
    distance over ``samples`` arm configurations drawn within the joint limits (seeded;
    cached per robot)."""
    key = (frames.desc.name, samples)
    if key not in _CACHE:
        _CACHE[key] = _sample_reach(kin, frames, samples)
    c_b, reach = _CACHE[key]
    return c_b.copy(), reach


def _sample_reach(kin: KinematicModel, frames: RobotFrames, samples: int) -> tuple[np.ndarray, float]:
    model = kin.model
    data = model.createData()
    desc = frames.desc
    jid = model.getJointId(desc.arm_joints[1])
    q = frames.home_q()
    pin.framesForwardKinematics(model, data, q)
    M_base = data.oMf[frames.base]
    c_b = M_base.actInv(data.oMi[jid].translation)
    arm_iq = np.array([kin.joints[n].iq for n in desc.arm_joints])
    lo, hi = model.lowerPositionLimit[arm_iq], model.upperPositionLimit[arm_iq]
    rng = np.random.default_rng(0)
    reach = 0.0
    for _ in range(samples):
        q[arm_iq] = rng.uniform(lo, hi)
        pin.forwardKinematics(model, data, q)
        pe = pin.updateFramePlacement(model, data, frames.ee).translation
        reach = max(reach, float(np.linalg.norm(pe - data.oMi[jid].translation)))
    return c_b, reach


class ArmWorkspace:
    """Clamps a world EE position target into the arm's reachable sphere (module docstring)."""

    def __init__(self, kin: KinematicModel, frames: RobotFrames, margin: float = 0.95) -> None:
        self.centre_base, self.reach = shoulder_reach(kin, frames)
        self.radius = margin * self.reach
        self.clamped = 0  # ticks whose target was moved

    def clamp(self, p_world: np.ndarray, base_pos: np.ndarray, R_base: np.ndarray) -> np.ndarray:
        """``p_world`` (3,), moved in place onto the sphere when it lies outside; returned."""
        c = R_base @ self.centre_base
        dx = float(p_world[0] - base_pos[0] - c[0])
        dy = float(p_world[1] - base_pos[1] - c[1])
        dz = float(p_world[2] - base_pos[2] - c[2])
        d = math.sqrt(dx * dx + dy * dy + dz * dz)
        if d > self.radius:
            s = self.radius / d
            p_world[0] = base_pos[0] + c[0] + s * dx
            p_world[1] = base_pos[1] + c[1] + s * dy
            p_world[2] = base_pos[2] + c[2] + s * dz
            self.clamped += 1
        return p_world
