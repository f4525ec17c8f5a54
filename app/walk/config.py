"""``lta-console walk`` options, their validation, and the seeded start of a walk."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from app.backends.base import Backend
from app.backends.mujoco_sim import MujocoSim
from app.backends.options import BackendOptions
from app.backends.registry import open_backend
from lta_control.errors import LtaError
from lta_control.gait.gait_table import Gait
from lta_control.gait.scheduler import TransitionMethod
from lta_control.policies.kinematic_walker import WalkerConfig
from robots import registry

#: Contact flickers shorter than this are not strides (the shortest gait period is 0.3 s).
MIN_STRIDE_S = 0.1

GAIT_CHOICES = (*(g.value for g in Gait if g is not Gait.amble_ch4), "crawl", "auto")


class WalkError(LtaError, ValueError):
    """Bad walk options (message names the option)."""


@dataclass
class WalkConfig:
    """``lta-console walk`` options. gait: a Gait value, "crawl" or "auto"."""

    robot: str = registry.DEFAULT
    gait: str = "trot"
    duration_s: float = 10.0
    seed: int = 0
    method: str = "bio"  # transition method: hard | linear | bio | arbitrary
    state_source: str = "estimator"  # or "truth" (controller fed the simulator's state)
    gyro_noise: float = 0.002  # rad/s (1σ)
    acc_noise: float = 0.02  # m/s²
    encoder_noise: float = 1e-4  # rad
    walker: WalkerConfig = field(default_factory=WalkerConfig)
    rerun: tuple = ()  # app.sinks.rerun_target.RerunTarget values (``--rerun``); none: off
    backend: str = "mujoco"  # app.backends.registry.BACKENDS; zenoh: a robot over Zenoh
    link: BackendOptions = field(default_factory=BackendOptions)


def seeded_start(desc, frames, rng: np.random.Generator) -> tuple[np.ndarray, MujocoSim, float]:
    """Home pose with joints perturbed ±0.02 rad, a MuJoCo sim there, floor friction ×U(0.7, 1)."""
    q0 = frames.home_q()
    q0[frames.iq] += rng.uniform(-0.02, 0.02, len(frames.iq))
    sim = MujocoSim(desc, np.concatenate([q0[:7], frames.joints_of(q0)]))
    friction = float(rng.uniform(0.7, 1.0))
    sim.scale_floor_friction(friction)
    return q0, sim, friction


def start(
    cfg: WalkConfig, desc, frames, rng: np.random.Generator
) -> tuple[np.ndarray, Backend, float | None]:
    """The walk's start: in simulation :func:`seeded_start`; on a remote robot (it has its
    own floor and pose) the robot's measured configuration, floor friction unknown (None)."""
    if cfg.backend == "mujoco":
        return seeded_start(desc, frames, rng)
    q0 = frames.home_q()
    backend = open_backend(cfg.backend, desc, np.concatenate([q0[:7], frames.joints_of(q0)]), cfg.link)
    m = backend.read()
    q0[:3], q0[3:7] = m.base_pos, m.base_quat
    q0[frames.iq] = m.q
    return q0, backend, None


def check(cfg: WalkConfig) -> TransitionMethod:
    """Validate the options (WalkError naming the bad one); returns the transition method."""
    registry.get(cfg.robot)  # KeyError listing the robots
    if cfg.gait not in GAIT_CHOICES:
        raise WalkError(f"--gait {cfg.gait!r}: choose one of {', '.join(GAIT_CHOICES)}")
    try:
        method = TransitionMethod(cfg.method)
    except ValueError:
        raise WalkError(
            f"--method {cfg.method!r}: choose one of {', '.join(m.value for m in TransitionMethod)}"
        ) from None
    if cfg.state_source not in ("estimator", "truth"):
        raise WalkError(f"state_source {cfg.state_source!r}: choose estimator or truth")
    return method
