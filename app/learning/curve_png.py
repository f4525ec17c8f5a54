"""Training curves as a PNG without a plotting library (:func:`write_curves`, run by
``lta-console train curve OUT.png RUN_DIR[:TAG] ...``): each run's TensorBoard scalar
(default ``loss/val`` for behaviour cloning runs, ``Train/mean_reward`` for PPO runs), one
panel per run, min-max scaled, with imageio (a dependency already)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

import imageio.v3 as iio
import numpy as np


def _scalar(run: Path, tag: str | None) -> tuple[str, np.ndarray]:
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    ea = EventAccumulator(str(run))
    ea.Reload()
    tags = ea.Tags()["scalars"]
    tag = tag or ("loss/val" if "loss/val" in tags else "Train/mean_reward")
    if tag not in tags:
        raise ValueError(f"{run}: no TensorBoard scalar {tag!r} (found: {', '.join(tags) or 'none'})")
    return tag, np.array([e.value for e in ea.Scalars(tag)])


def _panel(y: np.ndarray, w: int = 400, h: int = 200) -> np.ndarray:
    img = np.full((h, w, 3), 255, np.uint8)
    img[[0, -1], :] = img[:, [0, -1]] = 0
    if len(y) < 2:
        return img
    lo, hi = float(y.min()), float(y.max())
    xs = np.linspace(5, w - 6, 4 * len(y))
    ys = np.interp(np.linspace(0, len(y) - 1, len(xs)), np.arange(len(y)), y)
    py = (h - 6 - (ys - lo) / max(hi - lo, 1e-12) * (h - 12)).astype(int)
    for x, yy in zip(xs.astype(int), py, strict=True):
        img[max(0, yy - 1) : yy + 2, max(0, x - 1) : x + 2] = (200, 30, 30)
    return img


def write_curves(out: Path, runs: Sequence[str], say: Callable[[str], None] = print) -> None:
    """Draw ``runs`` (``RUN_DIR[:TAG]`` each) one panel under the other into the PNG ``out``;
    ``say``: one line per run (its tag, length, first, last, min and max value).

    Raises:
        ValueError: a run without that scalar (the message lists the ones it has).
    """
    panels = []
    for r in runs:
        path, _, tag = r.partition(":")
        name, y = _scalar(Path(path), tag or None)
        say(
            f"{path} {name}: n={len(y)} first={y[0]:.4g} last={y[-1]:.4g} min={y.min():.4g} max={y.max():.4g}"
        )
        panels.append(_panel(y))
    iio.imwrite(out, np.concatenate(panels, axis=0))
