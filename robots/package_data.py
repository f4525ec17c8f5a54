"""Locate the ``example-robot-data`` model files (URDF, meshes) installed with the package."""

from __future__ import annotations

import functools
import importlib.metadata
import sys
from pathlib import Path

from robots.errors import RobotDataError

_DIST = "example-robot-data"
_SUBDIR = Path("share") / "example-robot-data" / "robots"


def _candidates() -> list[Path]:
    found: list[Path] = []
    try:
        dist = importlib.metadata.distribution(_DIST)
    except importlib.metadata.PackageNotFoundError:
        dist = None
    if dist is not None:
        for f in dist.files or ():
            parts = Path(f).parts
            if "example-robot-data" in parts and "robots" in parts:
                i = parts.index("robots")
                found.append(Path(str(dist.locate_file(Path(*parts[: i + 1])))))
                break
    for prefix in (sys.prefix, sys.base_prefix):
        for site in Path(prefix).glob("lib/python*/site-packages/cmeel.prefix"):
            found.append(site / _SUBDIR)
        found.append(Path(prefix) / _SUBDIR)
    return found


@functools.cache
def robots_dir() -> Path:
    """The ``example-robot-data/robots`` directory (contains ``b1_description`` etc.).

    Found through the installed ``example-robot-data`` distribution (a cmeel
    wheel that installs under ``site-packages/cmeel.prefix``), falling back to
    ``sys.prefix``. Raises :class:`RobotDataError` naming the places searched.
    """
    tried = _candidates()
    for path in tried:
        if path.is_dir():
            return path
    raise RobotDataError(
        f"example-robot-data models not found; install it (pip install example-robot-data). "
        f"Searched: {[str(p) for p in tried]}"
    )


def model_file(relative: str) -> Path:
    """Absolute path of a file under the ``robots`` directory, e.g. ``"go2_description/urdf/go2.urdf"``."""
    path = robots_dir() / relative
    if not path.is_file():
        raise RobotDataError(f"example-robot-data file missing: {path}")
    return path


def resolve_uri(uri: str) -> Path:
    """Map a URDF mesh URI (``package://example-robot-data/robots/...`` or a path) to a file path."""
    prefix = "package://example-robot-data/robots/"
    if uri.startswith(prefix):
        return robots_dir() / uri[len(prefix) :]
    if uri.startswith("package://"):
        # package://<pkg>_description/... : look for the package folder in robots_dir.
        return robots_dir() / uri[len("package://") :]
    if uri.startswith("file://"):
        return Path(uri[len("file://") :])
    return Path(uri)
