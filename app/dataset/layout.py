"""The LeRobot v3.0 directory layout and durable file writes.

One episode per data file and per video file: episode ``e`` lives in chunk ``e // 1000``,
file ``e % 1000`` of ``data/``, of every ``videos/<key>/`` and of ``meta/episodes/``. So an
episode is written once, never appended to a file that already holds committed episodes,
and a partial one is removed by deleting its own files.

Durability: every file is written under a temporary name in its final folder, flushed,
fsynced and renamed into place (an atomic replace on POSIX), then the folder is fsynced.
``meta/info.json`` is written last for each episode: its ``total_episodes`` is the commit
point. Anything on disk for an episode index at or beyond it is a partial episode.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from lta_control.errors import LtaError

CODEBASE_VERSION = "v3.0"
CHUNK_SIZE = 1000
INFO = Path("meta/info.json")
STATS = Path("meta/stats.json")
TASKS = Path("meta/tasks.parquet")
DATA_PATH = "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
VIDEO_PATH = "videos/{video_key}/chunk-{chunk_index:03d}/file-{file_index:03d}.mp4"
EPISODES_PATH = "meta/episodes/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
#: Our own, beside LeRobot's layout (its reader ignores it): each episode's raw mocap input.
MOCAP_PATH = "mocap/episode-{episode_index:06d}.bvh"
#: Suffix of files being written (never read as data; removed by ``dataset check``).
PARTIAL = ".partial"


class DatasetError(LtaError):
    """A dataset on disk is not what it must be (message names the file and the problem)."""


#: Recording rates a dataset may have, frames per second: the control loop runs at 500 Hz.
MAX_FPS = 500


def check_fps(fps: object, name: str) -> int:
    """``fps`` as a recording rate (a whole number in 1..MAX_FPS), else a DatasetError
    naming the option or key ``name``."""
    if isinstance(fps, bool) or not isinstance(fps, int) or not 1 <= fps <= MAX_FPS:
        raise DatasetError(
            f"{name} {fps!r}: a whole number of frames per second, 1..{MAX_FPS} (the loop runs at 500 Hz)"
        )
    return fps


def chunk_file(episode: int) -> dict[str, int]:
    return {"chunk_index": episode // CHUNK_SIZE, "file_index": episode % CHUNK_SIZE}


def data_file(root: Path, episode: int) -> Path:
    return root / DATA_PATH.format(**chunk_file(episode))


def video_file(root: Path, key: str, episode: int) -> Path:
    return root / VIDEO_PATH.format(video_key=key, **chunk_file(episode))


def episodes_file(root: Path, episode: int) -> Path:
    return root / EPISODES_PATH.format(**chunk_file(episode))


def mocap_file(root: Path, episode: int) -> Path:
    return root / MOCAP_PATH.format(episode_index=episode)


def episode_of(path: Path) -> int:
    """The episode index of a data/video/meta file ``chunk-CCC/file-FFF.*``."""
    chunk = int(path.parent.name.split("-")[1])
    return chunk * CHUNK_SIZE + int(path.name.split(".")[0].split("-")[1])


def fsync_dir(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def partial_path(final: Path) -> Path:
    """Where ``final`` is written before its rename, in the same folder: ``NAME.partial``
    (so no ``*/*.parquet`` glob of a reader picks it up), except videos, which keep
    ``.mp4`` last (PyAV picks the container by it): ``file-000.partial.mp4``."""
    if final.suffix == ".mp4":
        return final.with_name(f"{final.stem}{PARTIAL}{final.suffix}")
    return final.with_name(final.name + PARTIAL)


def commit(partial: Path, final: Path) -> None:
    """fsync ``partial``, rename it to ``final`` and fsync the folder."""
    fd = os.open(partial, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
    os.replace(partial, final)
    fsync_dir(final.parent)


def write_bytes(final: Path, data: bytes) -> None:
    final.parent.mkdir(parents=True, exist_ok=True)
    tmp = partial_path(final)
    with open(tmp, "wb") as f:
        f.write(data)
    commit(tmp, final)


def write_json(final: Path, obj: object) -> None:
    write_bytes(final, (json.dumps(obj, indent=2) + "\n").encode())


def read_json(path: Path) -> dict:
    try:
        return json.loads(path.read_text())
    except FileNotFoundError as exc:
        raise DatasetError(f"{path}: missing") from exc
    except json.JSONDecodeError as exc:
        raise DatasetError(f"{path}: not JSON ({exc})") from exc
