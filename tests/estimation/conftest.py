"""Fixtures of the state estimator tests: b1_z1 and its recordings (built once per test module
that uses them, see ``estimation_recordings.py``): ``push``, 8 s standing while pushed;
``crawl``, 12 s of TS4 static crawl; and the estimator's tracks of both (default config).
"""

from __future__ import annotations

import pytest
from estimation_recordings import Recording, Track, estimate, record_crawl, record_push

from robots import registry
from robots.description import RobotDescription


@pytest.fixture(scope="module")
def b1() -> RobotDescription:
    return registry.get("b1_z1")


@pytest.fixture(scope="module")
def push(b1) -> Recording:
    return record_push(b1, 8.0)


@pytest.fixture(scope="module")
def crawl(b1) -> Recording:
    return record_crawl(b1, 12.0)


@pytest.fixture(scope="module")
def push_track(b1, push) -> Track:
    return estimate(b1, push)


@pytest.fixture(scope="module")
def crawl_track(b1, crawl) -> Track:
    return estimate(b1, crawl)
