"""Shared fixtures: no test leaves a ``serve`` process behind, even after a failed assertion;
the sample clip's b1_z1 replay (MuJoCo, in process) runs once for every test that needs it."""

from __future__ import annotations

import os
from collections.abc import Iterator

# Offscreen rendering (SimulatedBackend.render) on a machine without a display: EGL. MuJoCo
# reads this when it is first imported, so it is set before any test imports it.
os.environ.setdefault("MUJOCO_GL", "egl")

from pathlib import Path

import pytest
from robot_sim_helpers import STARTED as ROBOTS
from serve_helpers import CLIP, STARTED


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


@pytest.fixture(scope="session")
def b1_sample_replay(tmp_path_factory) -> tuple[dict, Path]:
    """(report, trace CSV) of the sample clip replayed on b1_z1 in MuJoCo, the defaults
    otherwise: the reference the replay tests and the Zenoh link test compare with
    (~40 s, so it is run once)."""
    from app.replay import ReplayConfig, run_replay

    trace = tmp_path_factory.mktemp("replay") / "trace.csv"
    return run_replay(ReplayConfig(CLIP, robot="b1_z1", trace=trace)), trace
