"""The raw mocap input of an episode, kept beside it as BVH (``mocap/episode-N.bvh``).

The recording's clip is cut, not re-encoded: the file's HIERARCHY and ``Frame Time`` as
they are, and its motion lines for the episode's span of clip time, so an episode can be
replayed into the controller (``lta-console replay mocap/episode-000003.bvh``) and
re-targeted later.
"""

from __future__ import annotations

import math
from pathlib import Path

from app.dataset.layout import DatasetError


class BvhText:
    """A BVH file's header lines and motion lines (read once)."""

    def __init__(self, path: Path) -> None:
        lines = path.read_text().splitlines()
        try:
            m = next(i for i, ln in enumerate(lines) if ln.strip().upper() == "MOTION")
            ft = next(i for i in range(m, len(lines)) if lines[i].strip().lower().startswith("frame time"))
        except StopIteration as exc:
            raise DatasetError(f"{path}: no MOTION / Frame Time section") from exc
        self.header = lines[: m + 1]
        self.frame_time_line = lines[ft]
        self.frame_time = float(lines[ft].split(":", 1)[1])
        self.motion = [ln for ln in lines[ft + 1 :] if ln.strip()]

    @property
    def duration(self) -> float:
        return len(self.motion) * self.frame_time

    def segment(self, t0: float, t1: float) -> bytes:
        """The motion frames sampled in clip time [t0, t1] (wrapping round the clip end,
        as a looped replay does), as a BVH file."""
        n = len(self.motion)
        first = math.floor(t0 / self.frame_time)
        last = math.ceil(t1 / self.frame_time)
        rows = [self.motion[i % n] for i in range(first, last + 1)]
        text = [*self.header, f"Frames: {len(rows)}", self.frame_time_line, *rows]
        return ("\n".join(text) + "\n").encode()
