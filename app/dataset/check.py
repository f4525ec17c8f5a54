"""``lta-console dataset check DIR``: the dataset is what LeRobot 0.6.1 reads, or the first
problem is named.

Removes a partial episode first (and says so). Then checks: info.json's keys and
version; per episode, its data file's schema against the features, its row count against
``length``, contiguous ``episode_index`` / ``index`` / ``frame_index``,
``timestamp == frame_index / fps``, its meta/episodes row (indices, lengths, video
spans), each video's frame count (decoded with PyAV); the totals; the tasks table;
stats.json against the episodes' stats.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from app.dataset import layout, recovery, stats

REQUIRED_INFO = (
    "codebase_version", "robot_type", "fps", "features", "total_episodes", "total_frames", "total_tasks",
    "chunks_size", "data_files_size_in_mb", "video_files_size_in_mb", "data_path", "video_path", "splits",
)  # fmt: skip


def _fail(path: Path, msg: str) -> None:
    raise layout.DatasetError(f"{path}: {msg}")


def _expected_type(ft: dict) -> pa.DataType:
    t = {"float32": pa.float32(), "float64": pa.float64(), "int64": pa.int64(), "bool": pa.bool_()}[
        ft["dtype"]
    ]
    if list(ft["shape"]) == [1]:
        return t
    for width in reversed(ft["shape"]):
        t = pa.list_(t, int(width))
    return t


def video_frames(path: Path) -> int:
    import av

    with av.open(str(path)) as c:
        return sum(1 for _ in c.decode(video=0))


def check_dataset(root: Path) -> dict:
    """Validate ``root``; returns a summary (episodes, frames, removed partial files)."""
    info_path = root / layout.INFO
    info = layout.read_json(info_path)
    removed = recovery.remove_partial(root)
    for k in REQUIRED_INFO:
        if k not in info:
            _fail(info_path, f"lacks {k!r}")
    if info["codebase_version"] != layout.CODEBASE_VERSION:
        _fail(
            info_path, f"codebase_version {info['codebase_version']!r}, expected {layout.CODEBASE_VERSION!r}"
        )
    if not isinstance(info["fps"], int) or info["fps"] <= 0:
        _fail(info_path, f"fps must be a positive integer, got {info['fps']!r}")
    feats, fps, n_ep = info["features"], info["fps"], int(info["total_episodes"])
    videos = [k for k, f in feats.items() if f["dtype"] == "video"]
    for k in videos:
        if "info" not in feats[k] and n_ep:
            _fail(info_path, f"video feature {k!r} has no 'info' block")
    n_tasks = int(info["total_tasks"])
    try:
        tasks = recovery.committed_tasks(root, n_tasks) if n_ep else []
    except (KeyError, FileNotFoundError, pa.ArrowInvalid) as exc:
        _fail(root / layout.TASKS, f"unreadable or short of {n_tasks} tasks ({exc})")
    frames = 0
    ep_stats = []
    for e in range(n_ep):
        dpath = layout.data_file(root, e)
        if not dpath.is_file():
            _fail(dpath, f"missing (episode {e})")
        table = pq.read_table(dpath)
        for key, ft in feats.items():
            if ft["dtype"] == "video":
                continue
            if key not in table.column_names:
                _fail(dpath, f"no column {key!r}")
            if table.schema.field(key).type != _expected_type(ft):
                _fail(
                    dpath, f"column {key!r} is {table.schema.field(key).type}, expected {_expected_type(ft)}"
                )
        n = table.num_rows
        col = {
            k: table.column(k).to_numpy()
            for k in ("episode_index", "index", "frame_index", "timestamp", "task_index")
        }
        if not (col["episode_index"] == e).all():
            _fail(dpath, f"episode_index is not {e} throughout")
        if not np.array_equal(col["frame_index"], np.arange(n)):
            _fail(dpath, "frame_index is not 0..n-1")
        if not np.array_equal(col["index"], frames + np.arange(n)):
            _fail(dpath, f"index does not run on from {frames}")
        if not np.array_equal(col["timestamp"], (np.arange(n) / fps).astype(np.float32)):
            _fail(dpath, "timestamp is not frame_index / fps")
        if col["task_index"].min() < 0 or col["task_index"].max() >= n_tasks:
            _fail(dpath, f"task_index outside 0..{n_tasks - 1}")
        mpath = layout.episodes_file(root, e)
        if not mpath.is_file():
            _fail(mpath, f"missing (episode {e})")
        row = {k: v[0] for k, v in pq.read_table(mpath).to_pydict().items()}
        expect = {
            "episode_index": e,
            "length": n,
            "dataset_from_index": frames,
            "dataset_to_index": frames + n,
        }
        expect |= {f"data/{k}": v for k, v in layout.chunk_file(e).items()}
        for k, v in expect.items():
            if row.get(k) != v:
                _fail(mpath, f"{k} is {row.get(k)!r}, expected {v!r}")
        for t in row["tasks"]:
            if t not in tasks:
                _fail(mpath, f"task {t!r} is not in {layout.TASKS}")
        for key in videos:
            vpath = layout.video_file(root, key, e)
            if not vpath.is_file():
                _fail(vpath, f"missing (episode {e})")
            nv = video_frames(vpath)
            if nv != n:
                _fail(vpath, f"{nv} video frames, {n} data frames")
            span = row[f"videos/{key}/to_timestamp"] - row[f"videos/{key}/from_timestamp"]
            if abs(span - n / fps) > 1e-6:
                _fail(mpath, f"videos/{key} spans {span} s, expected {n / fps}")
        ep_stats.append(recovery.episode_stats(root, e))
        frames += n
    if frames != int(info["total_frames"]):
        _fail(info_path, f"total_frames {info['total_frames']}, the episodes hold {frames}")
    extra = recovery.stray_files(root, n_ep)
    if extra:
        _fail(extra[0], "belongs to no committed episode")
    if n_ep:
        spath = root / layout.STATS
        saved = stats.from_json(layout.read_json(spath))
        agg = stats.aggregate(ep_stats)
        for key, st in agg.items():
            for s, v in st.items():
                if key not in saved or s not in saved[key]:
                    _fail(spath, f"lacks {key}/{s}")
                if not np.allclose(saved[key][s], v, rtol=1e-6, atol=1e-9, equal_nan=True):
                    _fail(spath, f"{key}/{s} disagrees with the episodes' stats")
    return {"root": str(root), "episodes": n_ep, "frames": frames, "tasks": len(tasks), "removed": removed}
