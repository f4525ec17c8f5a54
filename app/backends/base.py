"""The robot seam: what the control loop needs from a robot, simulated or real.

A :class:`Backend` is LeRobot's ``Robot`` idea, typed: connect, read the measured
state, send a joint command and get back what was actually sent (after clipping to the
robot's limits), report its mode, and describe its bodies for drawing in neutral terms
(shapes and poses, no simulator types). A real robot implements only this Protocol.

A simulator is also a clock: :class:`SimulatedBackend` adds ``advance(dt)`` (run the
physics for ``dt`` seconds on the last command) and offscreen cameras. The loop calls
``advance`` only on a simulated backend; on a real robot, time passes by itself.

Frames and units: world frame (z up), metres, radians; joint arrays in the order of
``joint_names`` (= ``RobotDescription.joints``); quaternions x-y-z-w in
:class:`~lta_control.types.MeasuredState`, w-x-y-z in :class:`BodyPoses` (viser's order).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import Literal, Protocol, Self, runtime_checkable

import numpy as np

from lta_control.types import JointCommand, MeasuredState


class BackendMode(enum.Enum):
    """What the robot side does with commands.

    run: applies them. damping: ignores them and damps the joints (a watchdog tripped, or
    an e-stop). hold: holds the last valid set-point.
    """

    RUN = "run"
    DAMPING = "damping"
    HOLD = "hold"


Shape = Literal["box", "sphere", "capsule", "cylinder", "ellipsoid"]


@dataclass(frozen=True)
class ScenePrimitive:
    """One collision/visual primitive, fixed in a body.

    size: half-extents for a box and semi-axes for an ellipsoid (3,); (radius,) for a
    sphere; (radius, half-length) for a capsule or cylinder along the local z axis, m.
    pos, quat_wxyz: the primitive's pose in its body's frame. rgba: colour, 0..1.
    """

    body: int
    shape: Shape
    size: tuple[float, ...]
    pos: tuple[float, float, float]
    quat_wxyz: tuple[float, float, float, float]
    rgba: tuple[float, float, float, float]


@dataclass(frozen=True)
class SceneDescription:
    """The robot's bodies for drawing: names (= URDF link names, so meshes can be looked up
    by name) and primitives; poses come every tick as :class:`BodyPoses` in the same order."""

    body_names: tuple[str, ...]
    primitives: tuple[ScenePrimitive, ...]


@dataclass(frozen=True)
class BodyPoses:
    """World poses of the bodies of a :class:`SceneDescription`: (n, 3) m, (n, 4) w-x-y-z."""

    pos: np.ndarray
    quat_wxyz: np.ndarray


@runtime_checkable
class Backend(Protocol):
    """A robot the control loop drives. Use as a context manager (connect / close)."""

    @property
    def joint_names(self) -> tuple[str, ...]: ...

    @property
    def mode(self) -> BackendMode: ...

    def connect(self) -> None: ...

    def close(self) -> None: ...

    def __enter__(self) -> Self: ...

    def __exit__(self, *exc: object) -> None: ...

    def read(self) -> MeasuredState:
        """The latest measured state (joints, base, IMU, foot forces and contacts), stamped
        with the backend's own time ``t`` (s)."""
        ...

    def send(self, cmd: JointCommand) -> JointCommand:
        """Command the joints; returns what was sent (set-points clipped to the joint
        range; the drive clips the total torque to the effort limit)."""
        ...

    def scene(self) -> SceneDescription: ...

    def body_poses(self) -> BodyPoses: ...


@runtime_checkable
class SimulatedBackend(Backend, Protocol):
    """A backend whose time the caller advances."""

    @property
    def time(self) -> float:
        """Simulated time, s."""
        ...

    def advance(self, dt: float) -> None:
        """Run the physics for ``dt`` seconds on the last command sent."""
        ...

    def render(self, camera: str, width: int, height: int) -> np.ndarray:
        """An RGB image (height, width, 3) uint8 from the named camera (offscreen)."""
        ...
