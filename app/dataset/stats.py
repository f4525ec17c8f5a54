"""Feature statistics as LeRobot keeps them: per episode (in ``meta/episodes``, columns
``stats/<feature>/<stat>``) and over the dataset (``meta/stats.json``).

Each feature gets ``min``, ``max``, ``mean``, ``std``, ``count`` and the quantiles ``q01``,
``q10``, ``q50``, ``q90``, ``q99`` per element: shape (n,) for a vector, (1,) for a scalar,
(3, 1, 1) per colour channel for a video, in [0, 1] (pixels / 255). ``count`` is the
number of frames (images sampled, for videos). Over episodes, means and variances are
pooled exactly; quantiles are the count-weighted mean of the episodes' quantiles (an
approximation, as LeRobot's own aggregation).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

QUANTILES = {"q01": 0.01, "q10": 0.10, "q50": 0.50, "q90": 0.90, "q99": 0.99}
STAT_KEYS = ("min", "max", "mean", "std", "count", *QUANTILES)


def feature_stats(values: np.ndarray) -> dict[str, np.ndarray]:
    """Stats of (frames, n) values (or (frames,) for a scalar feature) along frames."""
    x = np.asarray(values, dtype=np.float64)
    if x.ndim == 1:
        x = x[:, None]
    out = {
        "min": x.min(axis=0),
        "max": x.max(axis=0),
        "mean": x.mean(axis=0),
        "std": x.std(axis=0),
        "count": np.array([x.shape[0]]),
    }
    qs = np.quantile(x, list(QUANTILES.values()), axis=0)
    for k, q in zip(QUANTILES, qs, strict=True):
        out[k] = q
    return out


def image_stats(frames: np.ndarray) -> dict[str, np.ndarray]:
    """Per-channel stats of (k, H, W, 3) uint8 images, scaled to [0, 1], shape (3, 1, 1)."""
    px = frames.reshape(-1, 3).astype(np.float64) / 255.0
    s = feature_stats(px)
    out = {k: v.reshape(3, 1, 1) for k, v in s.items() if k != "count"}
    out["count"] = np.array([frames.shape[0]])
    return out


def aggregate(per_episode: Sequence[dict[str, dict[str, np.ndarray]]]) -> dict[str, dict[str, np.ndarray]]:
    """Dataset stats from the episodes' stats (features present in every episode)."""
    if not per_episode:
        return {}
    out: dict[str, dict[str, np.ndarray]] = {}
    for key in per_episode[0]:
        eps = [e[key] for e in per_episode]
        n = np.array([float(e["count"][0]) for e in eps])
        w = (n / n.sum()).reshape(-1, *([1] * np.ndim(eps[0]["mean"])))
        means = np.stack([e["mean"] for e in eps])
        mean = (w * means).sum(axis=0)
        var = (w * (np.stack([e["std"] for e in eps]) ** 2 + (means - mean) ** 2)).sum(axis=0)
        agg = {
            "min": np.min(np.stack([e["min"] for e in eps]), axis=0),
            "max": np.max(np.stack([e["max"] for e in eps]), axis=0),
            "mean": mean,
            "std": np.sqrt(var),
            "count": np.array([int(n.sum())]),
        }
        for q in QUANTILES:
            agg[q] = (w * np.stack([e[q] for e in eps])).sum(axis=0)
        out[key] = agg
    return out


def to_json(stats: dict[str, dict[str, np.ndarray]]) -> dict:
    return {k: {s: np.asarray(v).tolist() for s, v in d.items()} for k, d in stats.items()}


def from_json(obj: dict) -> dict[str, dict[str, np.ndarray]]:
    return {k: {s: np.asarray(v) for s, v in d.items()} for k, d in obj.items()}
