"""Arrow tables of the dataset's parquet files: frames, one episode's metadata row, tasks.

Column types follow LeRobot's reader (``datasets`` features from info.json): a (1,)
feature is a plain column, an (n,) feature a fixed-size list of n, an (a, b) feature a
fixed-size list of a fixed-size lists of b. ``meta/tasks.parquet``
carries pandas' index metadata so that ``pandas.read_parquet`` gives a frame indexed by
the task text, as LeRobot expects (written without pandas, which is not a dependency).
"""

from __future__ import annotations

import json

import numpy as np
import pyarrow as pa

from app.dataset import layout

_PA = {"float32": pa.float32(), "float64": pa.float64(), "int64": pa.int64(), "bool": pa.bool_()}


def frames_table(feats: dict, cols: dict[str, np.ndarray], n: int) -> pa.Table:
    """The first ``n`` rows of ``cols`` (feature -> (rows, *shape) array), non-video features."""
    arrays, names = [], []
    for key, ft in feats.items():
        if ft["dtype"] == "video":
            continue
        t = _PA[ft["dtype"]]
        v = np.ascontiguousarray(cols[key][:n]).astype(ft["dtype"], copy=False)
        if list(ft["shape"]) == [1]:
            arrays.append(pa.array(v.reshape(n), type=t))
        else:  # (n,) or (a, b): nested fixed-size lists (``datasets`` Sequence / Array2D)
            arr = pa.array(v.reshape(-1), type=t)
            for width in reversed(ft["shape"]):
                arr = pa.FixedSizeListArray.from_arrays(arr, int(width))
            arrays.append(arr)
        names.append(key)
    return pa.Table.from_arrays(arrays, names=names)


def episode_row(
    episode: int,
    tasks: list[str],
    length: int,
    from_index: int,
    fps: int,
    video_frames: dict[str, int],
    ep_stats: dict[str, dict[str, np.ndarray]],
) -> pa.Table:
    """One episode's ``meta/episodes`` row (its own file: chunk/file of its index)."""
    cf = layout.chunk_file(episode)
    row: dict[str, list] = {
        "episode_index": [episode],
        "tasks": [tasks],
        "length": [length],
        "data/chunk_index": [cf["chunk_index"]],
        "data/file_index": [cf["file_index"]],
        "dataset_from_index": [from_index],
        "dataset_to_index": [from_index + length],
    }
    for key, frames in video_frames.items():
        row[f"videos/{key}/chunk_index"] = [cf["chunk_index"]]
        row[f"videos/{key}/file_index"] = [cf["file_index"]]
        row[f"videos/{key}/from_timestamp"] = [0.0]
        row[f"videos/{key}/to_timestamp"] = [frames / fps]
    row["meta/episodes/chunk_index"] = [cf["chunk_index"]]
    row["meta/episodes/file_index"] = [cf["file_index"]]
    for feat, st in ep_stats.items():
        for name, v in st.items():
            arr = np.asarray(v)
            row[f"stats/{feat}/{name}"] = [arr.astype(np.int64 if name == "count" else np.float64).tolist()]
    return pa.Table.from_pydict(row)


def tasks_table(tasks: list[str]) -> pa.Table:
    """``task_index`` column, indexed (pandas metadata) by ``task``."""
    table = pa.table(
        {"task_index": pa.array(range(len(tasks)), pa.int64()), "task": pa.array(tasks, pa.string())}
    )
    pandas_meta = {
        "index_columns": ["task"],
        "column_indexes": [],
        "columns": [
            {
                "name": "task_index",
                "field_name": "task_index",
                "pandas_type": "int64",
                "numpy_type": "int64",
                "metadata": None,
            },
            {
                "name": "task",
                "field_name": "task",
                "pandas_type": "unicode",
                "numpy_type": "object",
                "metadata": None,
            },
        ],
        "creator": {"library": "pyarrow", "version": pa.__version__},
        "pandas_version": "2.2.3",
    }
    return table.replace_schema_metadata({b"pandas": json.dumps(pandas_meta).encode()})


def parquet_bytes(table: pa.Table) -> bytes:
    import pyarrow.parquet as pq

    sink = pa.BufferOutputStream()
    pq.write_table(table, sink, compression="snappy")
    return sink.getvalue().to_pybytes()
