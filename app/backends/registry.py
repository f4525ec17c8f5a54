"""Backends by name, for ``--backend NAME``: the one place a new backend is registered."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from app.backends.base import Backend
from app.backends.mujoco_sim import MujocoSim
from lta_control.errors import LtaError
from robots.description import RobotDescription


class UnknownBackendError(LtaError):
    """``--backend`` names no registered backend (the message lists them)."""


#: name -> factory(description, initial pinocchio configuration [base xyz, quat xyzw, joints])
BACKENDS: dict[str, Callable[[RobotDescription, np.ndarray], Backend]] = {
    "mujoco": lambda desc, q0: MujocoSim(desc, q0),
}


def open_backend(name: str, desc: RobotDescription, q0: np.ndarray) -> Backend:
    """A connected backend ``name`` for ``desc``, starting (in simulation) at ``q0``."""
    factory = BACKENDS.get(name)
    if factory is None:
        raise UnknownBackendError(f"--backend {name!r}: choose one of {sorted(BACKENDS)}")
    backend = factory(desc, q0)
    backend.connect()
    return backend
