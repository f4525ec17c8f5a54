"""Dataset episodes recorded from ``lta-console serve``: the console's start /
stop-and-keep / discard buttons and the operator's gesture (``record_gesture``).

A loop sink. The loop thread only fills the episode's preallocated columns (the same
:class:`~app.dataset.frame_sink.DatasetSink` as ``record``, sampling at the recording rate)
and hands the camera state to the encoder process; everything slow happens on one worker
thread at normal priority off the loop's CPU: opening the dataset (and its encoder process)
on the first start, opening an episode's videos, and committing or discarding it. While
the worker is busy the state is ``starting`` / ``saving`` and a new start is refused.

The dataset at ``root`` is opened as by ``record --resume``: episodes are appended and a
partial episode left by a crash is removed (and reported). An episode that reaches
``max_episode_s`` is kept by itself; one still recording when the service stops is
discarded (only an explicit keep commits). Each kept episode has its mocap input beside it
(``episode_mocap``): the replayed clip as the loop read it, or the live stream's rows;
the virtual hands have no BVH (their poses are in ``teleop.operator_hands``).
"""

from __future__ import annotations

import queue
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from app.dataset.episode_mocap import LiveTrack, ReplayTrack
from app.dataset.frame_sink import DatasetSink
from app.dataset.layout import DatasetError, check_fps
from app.dataset.mocap_segment import BvhText
from app.dataset.writer import DatasetWriter, Episode
from app.loop.runner import TickRecord
from app.operator.inputs import ServeInput
from app.sinks.helper_process import leave_the_loop_alone
from lta_control.teleop.record_gesture import GestureConfig, RecordGesture
from lta_control.teleop.tick_record import TeleopTick


@dataclass
class ConsoleRecordConfig:
    """root: the dataset directory (created, or appended to). task: the default task text.
    fps: recording rate (integer). cameras, width, height: as ``record``'s.
    max_episode_s: an episode this long is kept by itself, s. gesture: hold time."""

    root: Path
    task: str = "teleoperation"
    fps: int = 30
    cameras: tuple[str, ...] = ("front", "wrist")
    width: int = 256
    height: int = 192
    max_episode_s: float = 300.0
    gesture: GestureConfig = field(default_factory=GestureConfig)


class ConsoleRecorder:
    """The serve loop's dataset sink (see module docstring). ``command`` and ``on_tick``
    run in the loop thread; ``status`` in any."""

    def __init__(self, cfg: ConsoleRecordConfig, backend, desc, dt: float, mocap: ServeInput) -> None:
        self.cfg, self.backend, self.desc, self.dt, self.mocap = cfg, backend, desc, dt, mocap
        self.gesture = RecordGesture(GestureConfig(cfg.gesture.hold_s, dt))
        self.state = "idle"  # idle | starting | recording | saving | discarding
        self.saved = 0  # episodes kept by this session
        self.message = f"not recording; dataset {cfg.root}"
        self.error: str | None = None
        self.writer: DatasetWriter | None = None
        self._ready: tuple[Episode, DatasetSink] | None = None  # set by the worker
        self._ep: Episode | None = None
        self._sink: DatasetSink | None = None
        self._track: ReplayTrack | LiveTrack | None = None
        self._closing: bool | None = None  # keep (True) / discard (False) on the next tick
        self._track_clip: Path | None = None  # the clip a ReplayTrack follows
        self._jobs: queue.SimpleQueue = queue.SimpleQueue()
        self._worker = threading.Thread(target=self._work, name="dataset-worker", daemon=True)
        self._worker.start()

    # -- loop thread ----------------------------------------------------------------------
    def command(self, value) -> None:
        """``("start", task | None)``, ``("keep",)`` or ``("discard",)``."""
        action = value[0] if isinstance(value, tuple | list) and value else value
        if action == "start":
            task = value[1] if isinstance(value, tuple | list) and len(value) > 1 and value[1] else None
            self._start(str(task).strip() if task else self.cfg.task)
        elif action == "keep":
            self._finish(keep=True)
        elif action == "discard":
            self._finish(keep=False)
        else:
            self.error = f"record: unknown action {action!r} (start, keep, discard)"

    def on_tick(self, rec: TickRecord) -> bool:
        tick = rec.info
        if isinstance(tick, TeleopTick):
            fired = self.gesture.update(tick.left_code, tick.right_code)
            if fired == "toggle" and self.state == "recording":
                self._finish(keep=True)
            elif fired == "toggle":
                self._start(self.cfg.task)
            elif fired == "discard" and self.state == "recording":
                self._finish(keep=False)
        if self._closing is not None:  # the last frame's action came with this tick
            assert self._sink is not None
            self._sink.complete(rec)
            keep, self._closing = self._closing, None
            self._commit(keep)
        elif self._ready is not None and self.state == "starting":
            self._ep, self._sink = self._ready
            self._ready = None
            self._sink.t0 = rec.t + self.dt
            self._sink.capture(rec.after)
            self._track = self._new_track()
            self.state = "recording"
            self.message = f"recording episode {self._ep.index} ({self._ep.task!r})"
        elif self.state == "recording":
            assert self._sink is not None and self._ep is not None
            if isinstance(self._track, ReplayTrack):
                if self.mocap.clip_path != self._track_clip:  # another clip loaded mid-episode
                    self._track = None
                    self.error = "record: the clip changed mid-episode; this episode keeps no BVH"
                else:
                    self._track.tick(self.mocap.replay_t)
            if self._sink.on_tick(rec):
                self._commit(keep=True)  # full (max_episode_s), its last action in
        return False

    def _start(self, task: str) -> None:
        if self.state != "idle":
            self.error = f"record: cannot start while {self.state}"
            return
        self.state, self.error = "starting", None
        self.message = "opening the episode"
        self._jobs.put(("start", task))

    def _finish(self, keep: bool) -> None:
        """Keep or discard the episode once its last frame has its action (next tick)."""
        if self.state != "recording" or self._closing is not None:
            self.error = f"record: nothing is recording ({self.state})"
            return
        self._closing = keep

    def _commit(self, keep: bool) -> None:
        ep, track = self._ep, self._track
        assert ep is not None
        if isinstance(track, LiveTrack):
            self.mocap.row_tap = None
        self._ep = self._sink = self._track = None
        self.state = "saving" if keep else "discarding"
        self.message = f"{'saving' if keep else 'discarding'} episode {ep.index} ({ep.n} frames)"
        self._jobs.put(("keep" if keep else "discard", (ep, track)))

    def _new_track(self) -> ReplayTrack | LiveTrack | None:
        inp = self.mocap
        try:
            if inp.live is not None:
                track = LiveTrack(BvhText(Path(inp.live.template.path)))
                inp.row_tap = track.add
                return track
            if inp.replay is not None and inp.clip_path is not None:
                max_ticks = round(self.cfg.max_episode_s / self.dt) + 2
                self._track_clip = inp.clip_path
                return ReplayTrack(BvhText(inp.clip_path), self.dt, max_ticks)
        except (OSError, DatasetError) as exc:
            self.error = f"record: the episode's mocap is not kept ({exc})"
        return None

    def status(self) -> dict:
        ep = self._ep
        enc = None if self.writer is None else self.writer.encoder
        backlog = 0 if enc is None else enc.backlog  # the encoder can trail a long episode
        message = self.message
        if backlog and self.state in ("saving", "discarding"):
            message += f": {backlog} camera frames still to render"
        return {
            "state": self.state,
            "episode": None if ep is None else ep.index,
            "frames": 0 if ep is None else ep.n,
            "seconds": 0.0 if ep is None else ep.n / self.cfg.fps,
            "task": None if ep is None else ep.task,
            "saved": self.saved,
            "total": None if self.writer is None else self.writer.episodes,
            "root": str(self.cfg.root),
            "message": message,
            "video_backlog": backlog,
            "error": self.error,
        }

    def close(self, timeout: float = 30.0) -> None:
        """Discard an episode still recording, finish the worker's jobs, close the dataset."""
        if self.state == "recording":
            self._commit(keep=False)
        self._jobs.put(None)
        self._worker.join(timeout)

    # -- worker thread --------------------------------------------------------------------
    def _work(self) -> None:
        leave_the_loop_alone()  # this thread: normal priority, off the loop's CPU
        while True:
            job = self._jobs.get()
            if job is None:
                break
            kind, arg = job
            try:
                {"start": self._open, "keep": self._keep, "discard": self._discard}[kind](arg)
            except Exception as exc:  # reported on the console; the loop never sees it
                self.error = f"record: {type(exc).__name__}: {exc}"
                self.message = "not recording"
                if kind == "start" or self.state in ("saving", "discarding"):
                    self.state = "idle"
        if self.writer is not None:
            self.writer.close()

    def _open(self, task: str) -> None:
        cfg = self.cfg
        if self.writer is None:
            from app.backends.mujoco_sim import MujocoSim

            spec = MujocoSim.camera_spec_of(self.desc, cfg.cameras, cfg.width, cfg.height)
            self.writer = DatasetWriter(
                cfg.root,
                self.desc.name,
                cfg.fps,
                [j.name for j in self.desc.joints],
                cfg.cameras,
                cfg.width,
                cfg.height,
                resume=True,
                camera_spec=spec,
            )
            for path in self.writer.removed:
                self.error = f"record: removed a partial episode's file {path}"
        frames = max(1, round(cfg.max_episode_s * cfg.fps))
        ep = self.writer.begin_episode(task, frames)
        sink = DatasetSink(
            self.writer, ep, self.backend, self.dt, self.desc.ee_frame, cfg.cameras, cfg.width, cfg.height
        )
        self._ready = (ep, sink)

    def _keep(self, arg: tuple[Episode, ReplayTrack | LiveTrack | None]) -> None:
        ep, track = arg
        assert self.writer is not None
        if track is not None:
            ep.mocap = track.bvh()
        summary = self.writer.end_episode(ep)
        self.saved += 1
        self.message = f"episode {summary['episode']} saved ({summary['frames']} frames) in {self.cfg.root}"
        self.state = "idle"

    def _discard(self, arg: tuple[Episode, ReplayTrack | LiveTrack | None]) -> None:
        ep, _ = arg
        assert self.writer is not None
        self.writer.discard_episode(ep)
        self.message = f"episode {ep.index} discarded"
        self.state = "idle"


def open_recorder(
    cfg, backend, desc, mocap: ServeInput, say: Callable[[str], None]
) -> ConsoleRecorder | None:
    """The serve loop's recorder for a ServeConfig ``cfg`` (None without ``cfg.dataset``:
    the console's record panel is off)."""
    if cfg.dataset is None:
        return None
    width, height = (int(v) for v in cfg.dataset_image)
    if width % 2 or height % 2 or width < 2 or height < 2:
        raise DatasetError(f"dataset_image {width}x{height}: width and height must be even (H.264, yuv420p)")
    fps = check_fps(cfg.dataset_fps, "dataset_fps")
    root = Path(cfg.dataset)
    rc = ConsoleRecordConfig(
        root, cfg.dataset_task or "teleoperation", fps, tuple(cfg.dataset_cameras), width, height
    )
    rec = ConsoleRecorder(rc, backend, desc, cfg.teleop.dt, mocap)
    say(f"dataset: episodes recorded from the console go to {root.resolve()}")
    return rec
