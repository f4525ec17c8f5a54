"""Shared fixtures: no test leaves a ``serve`` process behind, even after a failed assertion."""

from __future__ import annotations

import os
from collections.abc import Iterator

# Offscreen rendering (SimulatedBackend.render) on a machine without a display: EGL. MuJoCo
# reads this when it is first imported, so it is set before any test imports it.
os.environ.setdefault("MUJOCO_GL", "egl")

import pytest
from robot_sim_helpers import STARTED as ROBOTS
from serve_helpers import STARTED


@pytest.fixture(autouse=True)
def _no_orphaned_service() -> Iterator[None]:
    n = len(STARTED)
    yield
    for s in STARTED[n:]:
        s.close()
    del STARTED[n:]


@pytest.fixture(autouse=True)
def _no_orphaned_robot() -> Iterator[None]:
    n = len(ROBOTS)
    yield
    for r in ROBOTS[n:]:
        r.close()
    del ROBOTS[n:]
