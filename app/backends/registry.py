"""Backends by name, for ``--backend NAME``: the one place a new backend is registered."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from app.backends.base import Backend
from app.backends.mujoco_sim import MujocoSim
from app.backends.options import BackendOptions
from lta_control.errors import LtaError
from robots.description import RobotDescription


class UnknownBackendError(LtaError):
    """``--backend`` names no registered backend (the message lists them)."""


def _zenoh(desc: RobotDescription, q0: np.ndarray, opts: BackendOptions) -> Backend:
    from app.backends.zenoh_backend import ZenohBackend  # only where a robot is remote

    return ZenohBackend(desc, q0, opts)


#: name -> factory(description, initial pinocchio configuration [base xyz, quat xyzw, joints],
#: how to reach it)
BACKENDS: dict[str, Callable[[RobotDescription, np.ndarray, BackendOptions], Backend]] = {
    "mujoco": lambda desc, q0, opts: MujocoSim(desc, q0),
    "zenoh": _zenoh,
}


def open_backend(
    name: str, desc: RobotDescription, q0: np.ndarray, opts: BackendOptions | None = None
) -> Backend:
    """A connected backend ``name`` for ``desc``, starting (in simulation) at ``q0``."""
    factory = BACKENDS.get(name)
    if factory is None:
        raise UnknownBackendError(f"--backend {name!r}: choose one of {sorted(BACKENDS)}")
    backend = factory(desc, q0, opts or BackendOptions())
    backend.connect()
    return backend
