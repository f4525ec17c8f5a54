"""Episodes written one at a time, each complete and counted on disk before the next.

:class:`DatasetWriter` creates (or, with ``resume``, reopens) a dataset, hands out an
:class:`Episode` whose preallocated columns the loop's sink fills, and commits it in
:meth:`DatasetWriter.end_episode`: videos closed and renamed by the encoder process, then
the episode's data parquet, its ``meta/episodes`` row, the tasks table, ``stats.json`` and
last ``info.json`` (the commit point), each fsynced and renamed into place (``layout``).
A kill at any moment leaves the committed episodes readable; the partial one is removed
by :func:`app.dataset.recovery.remove_partial` (``--resume``, ``dataset check``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from app.dataset import features, layout, recovery, stats, tables
from app.dataset.video_encoder import VideoEncoder


@dataclass
class Episode:
    """One episode being recorded: ``cols[feature][row]`` for rows ``0..n-1``."""

    index: int
    task: str
    cols: dict[str, np.ndarray]
    capacity: int
    n: int = 0
    mocap: bytes | None = None
    extra: dict = field(default_factory=dict)


class DatasetWriter:
    """Writes a LeRobot v3.0 dataset at ``root`` (see module docstring)."""

    def __init__(
        self,
        root: Path,
        robot: str,
        fps: int,
        joints: Sequence[str],
        cameras: Sequence[str],
        width: int,
        height: int,
        resume: bool = False,
        camera_spec=None,
    ) -> None:
        self.root = root
        self.fps = int(fps)
        self.removed: list[str] = []
        feats = features.features(joints, cameras, height, width)
        info_path = root / layout.INFO
        if info_path.exists():
            if not resume:
                raise layout.DatasetError(
                    f"{root}: a dataset is already there (use --resume to add episodes)"
                )
            self.info = layout.read_json(info_path)
            if self.info.get("fps") != self.fps:
                raise layout.DatasetError(
                    f"{info_path}: fps is {self.info.get('fps')}, recording at {self.fps}"
                )
            old = {k: {a: b for a, b in v.items() if a != "info"} for k, v in self.info["features"].items()}
            if old != feats:
                raise layout.DatasetError(
                    f"{info_path}: its features differ from this recording's (robot, cameras)"
                )
            self.removed = recovery.remove_partial(root)
        else:
            root.mkdir(parents=True, exist_ok=True)
            self.info = features.new_info(robot, self.fps, feats)
            layout.write_json(info_path, self.info)
        self.feats = self.info["features"]
        n = int(self.info["total_episodes"])
        self.tasks = recovery.committed_tasks(root, int(self.info["total_tasks"])) if n else []
        self.ep_stats = [recovery.episode_stats(root, e) for e in range(n)]
        self.cameras = tuple(cameras)
        # With a camera spec (the backend's), the encoder process renders the cameras too.
        self.renders = camera_spec is not None
        self.encoder = VideoEncoder(self.fps, width, height, camera_spec) if cameras else None

    @property
    def episodes(self) -> int:
        return int(self.info["total_episodes"])

    def begin_episode(self, task: str, max_frames: int) -> Episode:
        """An episode with room for ``max_frames`` frames; its videos start now."""
        cols = {
            k: np.zeros((max_frames, *ft["shape"]), dtype=ft["dtype"])
            for k, ft in self.feats.items()
            if ft["dtype"] != "video"
        }
        ep = Episode(self.episodes, task, cols, max_frames)
        if self.encoder is not None:
            self.encoder.open(
                {self._key(c): layout.video_file(self.root, self._key(c), ep.index) for c in self.cameras}
            )
        return ep

    @staticmethod
    def _key(camera: str) -> str:
        return f"observation.images.{camera}"

    def frame(self, camera: str, img: np.ndarray) -> None:
        """The current frame's image from ``camera`` (to the encoder process)."""
        assert self.encoder is not None
        self.encoder.frame(self._key(camera), img)

    def frame_state(self, qpos: np.ndarray) -> None:
        """The current frame as a configuration, rendered by the encoder process."""
        assert self.encoder is not None
        self.encoder.state(qpos)

    def end_episode(self, ep: Episode) -> dict:
        """Commit ``ep`` durably (see module docstring); returns a summary."""
        n, root, fps = ep.n, self.root, self.fps
        if n == 0:
            raise layout.DatasetError(f"episode {ep.index}: no frames recorded")
        videos: dict[str, int] = {}
        ep_stats: dict[str, dict] = {}
        if self.encoder is not None:
            for key, (frames, st) in self.encoder.finish().items():
                if frames != n:
                    raise layout.DatasetError(f"episode {ep.index}: {key} has {frames} frames, data {n}")
                videos[key] = frames
                if st is not None:
                    ep_stats[key] = st
        from_index = int(self.info["total_frames"])
        if ep.task not in self.tasks:
            self.tasks.append(ep.task)
        c = ep.cols
        c["timestamp"][:n] = (np.arange(n) / fps).reshape(n, 1)
        c["frame_index"][:n, 0] = np.arange(n)
        c["episode_index"][:n, 0] = ep.index
        c["index"][:n, 0] = from_index + np.arange(n)
        c["task_index"][:n, 0] = self.tasks.index(ep.task)
        for key, ft in self.feats.items():
            if ft["dtype"] != "video":
                st = stats.feature_stats(c[key][:n].reshape(n, -1))
                shape = ft["shape"]  # per element, as LeRobot keeps them
                ep_stats[key] = {s: v if s == "count" else v.reshape(shape) for s, v in st.items()}
        layout.write_bytes(
            layout.data_file(root, ep.index), tables.parquet_bytes(tables.frames_table(self.feats, c, n))
        )
        if ep.mocap is not None:
            layout.write_bytes(layout.mocap_file(root, ep.index), ep.mocap)
        row = tables.episode_row(ep.index, [ep.task], n, from_index, fps, videos, ep_stats)
        layout.write_bytes(layout.episodes_file(root, ep.index), tables.parquet_bytes(row))
        layout.write_bytes(root / layout.TASKS, tables.parquet_bytes(tables.tasks_table(self.tasks)))
        self.ep_stats.append(ep_stats)
        layout.write_json(root / layout.STATS, stats.to_json(stats.aggregate(self.ep_stats)))
        info = self.info
        if ep.index == 0 and videos:
            for key in videos:
                info["features"][key]["info"] = {
                    "video.height": int(info["features"][key]["shape"][0]),
                    "video.width": int(info["features"][key]["shape"][1]),
                    "video.codec": "h264",
                    "video.pix_fmt": "yuv420p",
                    "video.is_depth_map": False,
                    "video.fps": fps,
                    "video.channels": 3,
                    "has_audio": False,
                }
        info["total_episodes"] = ep.index + 1
        info["total_frames"] = from_index + n
        info["total_tasks"] = len(self.tasks)
        info["splits"] = {"train": f"0:{ep.index + 1}"}
        layout.write_json(root / layout.INFO, info)  # the commit point
        return {"episode": ep.index, "frames": n, "task": ep.task, "videos": videos}

    def discard_episode(self, ep: Episode) -> None:
        """Drop ``ep``: its videos are deleted; nothing else was written."""
        if self.encoder is not None:
            self.encoder.discard()

    def close(self) -> None:
        if self.encoder is not None:
            self.encoder.close()
            self.encoder = None
