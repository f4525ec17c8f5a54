"""Shared fixtures: no test leaves a ``serve`` process behind, even after a failed assertion;
the sample clip's MuJoCo replays (b1_z1, go2_z1, anymal_kinova) run once for every test that needs them."""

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


#: The robots whose sample-clip replay the suite checks (b1_z1's is the reference).
SAMPLE_REPLAY_ROBOTS = ("b1_z1", "go2_z1", "anymal_kinova")


@pytest.fixture(scope="session")
def sample_replays(tmp_path_factory) -> dict[str, tuple[dict, Path | None]]:
    """robot -> (report, trace CSV or None) of the sample clip replayed in MuJoCo, the
    defaults otherwise (with :class:`app.replay.promises.PromiseChecker` watching, see
    ``sample_promises``); b1_z1's has its trace. Each replay takes ~40-70 s, so they run once,
    two at a time in worker processes: the suite runs one test at a time, which leaves the
    second of a 2-core machine's cores idle. Replays are deterministic (simulated time), so
    a report does not depend on where it ran; only its wall-clock fields (tick_us) do."""
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    from app.replay.promises import check_session

    trace = tmp_path_factory.mktemp("replay") / "trace.csv"
    traces = {r: trace if r == "b1_z1" else None for r in SAMPLE_REPLAY_ROBOTS}
    with ProcessPoolExecutor(max_workers=2, mp_context=mp.get_context("spawn")) as pool:
        futures = {r: pool.submit(check_session, CLIP, r, None, traces[r]) for r in SAMPLE_REPLAY_ROBOTS}
        outcomes = {r: f.result() for r, f in futures.items()}
    _SAMPLE_OUTCOMES.update(outcomes)
    return {r: (o.report, traces[r]) for r, o in outcomes.items()}


_SAMPLE_OUTCOMES: dict = {}


@pytest.fixture(scope="session")
def sample_promises(sample_replays) -> dict:
    """robot -> :class:`app.replay.promises.SessionOutcome` of the same sample-clip replays:
    each strategy's promises checked tick by tick while they ran (no extra replay)."""
    return dict(_SAMPLE_OUTCOMES)


@pytest.fixture(scope="session")
def b1_sample_replay(sample_replays) -> tuple[dict, Path]:
    """(report, trace CSV) of the sample clip replayed on b1_z1 in MuJoCo: the reference the
    replay tests and the Zenoh link test compare with."""
    report, trace = sample_replays["b1_z1"]
    assert trace is not None
    return report, trace
