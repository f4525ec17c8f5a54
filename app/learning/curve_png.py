"""Training curves as a PNG without a plotting library: ``python -m app.learning.curve_png OUT.png
RUN_DIR[:TAG] ...`` draws each run's TensorBoard scalar (default ``loss/val`` for behaviour
cloning runs, ``Train/mean_reward`` for PPO runs), one panel per run, min-max scaled, with
imageio (a dependency already)."""

from __future__ import annotations

import sys
from pathlib import Path

import imageio.v3 as iio
import numpy as np


def _scalar(run: Path, tag: str | None) -> tuple[str, np.ndarray]:
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    ea = EventAccumulator(str(run))
    ea.Reload()
    tags = ea.Tags()["scalars"]
    tag = tag or ("loss/val" if "loss/val" in tags else "Train/mean_reward")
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


def main(argv: list[str] | None = None) -> int:
    a = sys.argv[1:] if argv is None else argv
    out, runs = Path(a[0]), a[1:]
    panels = []
    for r in runs:
        path, _, tag = r.partition(":")
        name, y = _scalar(Path(path), tag or None)
        print(
            f"{path} {name}: n={len(y)} first={y[0]:.4g} last={y[-1]:.4g} min={y.min():.4g} max={y.max():.4g}"
        )
        panels.append(_panel(y))
    iio.imwrite(out, np.concatenate(panels, axis=0))
    return 0


if __name__ == "__main__":
    sys.exit(main())
