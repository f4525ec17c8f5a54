"""Shared fixtures: no test leaves a ``serve`` process behind, even after a failed assertion."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from serve_helpers import STARTED


@pytest.fixture(autouse=True)
def _no_orphaned_service() -> Iterator[None]:
    n = len(STARTED)
    yield
    for s in STARTED[n:]:
        s.close()
    del STARTED[n:]
