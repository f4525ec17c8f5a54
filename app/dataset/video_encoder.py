"""Camera frames to mp4 with PyAV, in a process of its own (never in the control loop).

With a camera spec (:class:`~app.backends.mujoco_cameras.MujocoCameraSpec`) the process
also renders: the loop hands it the simulation's configuration (:meth:`VideoEncoder.state`,
a copy of ``qpos``) and the process renders every camera there. Without one, the loop
hands it rendered frames (:meth:`VideoEncoder.frame`). Either call only queues; a feeder
thread pickles the message down a pipe to the encoder process, which encodes (H.264,
yuv420p, a key frame every 2 frames as LeRobot does, for exact seeks) and muxes it. At
the episode's end :meth:`VideoEncoder.finish` waits until every stream is flushed,
closed, fsynced and renamed into place, and returns each stream's frame count and
per-channel pixel statistics (from every 5th frame, every 4th pixel each way).
"""

from __future__ import annotations

import multiprocessing as mp
import os
import queue
import select
import threading
import time
from fractions import Fraction
from pathlib import Path

import numpy as np

from app.dataset.layout import DatasetError, commit, partial_path
from app.sinks.helper_process import leave_the_loop_alone, spawning_off_the_loop

CODEC, PIX_FMT = "libx264", "yuv420p"
#: Encoder options: a key frame every 2 frames (LeRobot's ``g=2``: a seek decodes at most
#: one frame more), constant quality.
OPTIONS = {"g": "2", "crf": "23", "preset": "veryfast"}
STAT_EVERY, STAT_STRIDE = 5, 4


def _add_frame(streams: dict, key: str, img: np.ndarray) -> None:
    import av

    out, st, _, _, n, samples = streams[key]
    frame = av.VideoFrame.from_ndarray(img, format="rgb24")
    frame.pts = n[0]
    for pkt in st.encode(frame):
        out.mux(pkt)
    if n[0] % STAT_EVERY == 0:
        samples.append(img[::STAT_STRIDE, ::STAT_STRIDE].copy())
    n[0] += 1


def _die_with_parent() -> None:
    """Linux: SIGKILL this process when the recording process dies (a killed recorder
    must not leave an encoder writing into the dataset that a ``--resume`` then reuses)."""
    import contextlib
    import ctypes
    import signal

    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, int(signal.SIGKILL))  # PR_SET_PDEATHSIG


def _encode(conn, fps: int, width: int, height: int, spec, parent: int, done) -> None:
    """The encoder process: ``done`` (a shared int) counts the frame and state messages
    it has finished, so the parent can tell a slow encoder from a stuck one."""
    _die_with_parent()
    if os.getppid() != parent:  # died before the line above took effect
        return

    # Software OpenGL (llvmpipe) renders on every core by default: one thread, and a lower
    # priority, leave the CPUs to the control loop.
    os.environ.setdefault("LP_NUM_THREADS", "1")
    leave_the_loop_alone()
    import av

    from app.dataset.stats import image_stats

    cams = spec.open() if spec is not None else None
    keys = [f"observation.images.{c}" for c in spec.cameras] if spec is not None else []
    streams: dict[str, tuple] = {}
    try:
        while True:
            try:
                msg = conn.recv()
            except (EOFError, OSError):  # the recording process is gone
                return
            kind = msg[0]
            if kind == "open":
                for key, final in msg[1].items():
                    final = Path(final)
                    final.parent.mkdir(parents=True, exist_ok=True)
                    tmp = partial_path(final)
                    out = av.open(str(tmp), "w")
                    st = out.add_stream(CODEC, rate=fps, options=OPTIONS)
                    st.width, st.height, st.pix_fmt = width, height, PIX_FMT
                    st.time_base = Fraction(1, fps)
                    st.codec_context.thread_count = 1
                    streams[key] = (out, st, tmp, final, [0], [])
            elif kind == "frame":
                _add_frame(streams, msg[1], msg[2])
                done.value += 1
            elif kind == "state":
                for key, img in zip(keys, cams.render(msg[1]), strict=True):
                    _add_frame(streams, key, img)
                done.value += 1
            elif kind == "finish":
                result = {}
                for key, (out, st, tmp, final, n, samples) in streams.items():
                    for pkt in st.encode():
                        out.mux(pkt)
                    out.close()
                    commit(tmp, final)
                    result[key] = (n[0], image_stats(np.stack(samples)) if samples else None)
                streams.clear()
                conn.send(("done", result))
            elif kind == "discard":
                for out, _, tmp, _, _, _ in streams.values():
                    out.close()
                    tmp.unlink(missing_ok=True)
                streams.clear()
                conn.send(("discarded", None))
            elif kind == "stop":
                return
    except Exception as exc:  # reported to the parent, which raises DatasetError
        conn.send(("error", f"{type(exc).__name__}: {exc}"))


class VideoEncoder:
    """Parent-side handle of the encoder process (see module docstring)."""

    def __init__(self, fps: int, width: int, height: int, spec=None) -> None:
        ctx = mp.get_context("spawn")
        self._conn, child = ctx.Pipe(duplex=True)
        self._done = ctx.RawValue("q", 0)  # written by the encoder process only
        self.queued = 0  # frame and state messages handed to the encoder
        self._proc = ctx.Process(
            target=_encode,
            args=(child, fps, width, height, spec, os.getpid(), self._done),
            name="lta-video",
            daemon=True,
        )
        # The child imports mujoco while unpickling ``spec``, before its first line runs: the
        # GL platform must be in the environment it is spawned with. Without a display,
        # EGL (a GPU's, or Mesa's llvmpipe); a MUJOCO_GL already set is kept.
        gl = os.environ.get("MUJOCO_GL")
        if gl is None and not os.environ.get("DISPLAY"):
            os.environ["MUJOCO_GL"] = "egl"
        try:
            with spawning_off_the_loop():
                self._proc.start()
        finally:
            if gl is None:
                os.environ.pop("MUJOCO_GL", None)
        child.close()
        self._q: queue.SimpleQueue = queue.SimpleQueue()
        self._send_lock = threading.Lock()  # one writer on the pipe at a time
        self._feeder = threading.Thread(target=self._feed, name="video-feeder", daemon=True)
        self._feeder.start()

    def _feed(self) -> None:
        leave_the_loop_alone(nice=0)  # this thread: not at the loop's priority on its CPU
        while True:
            msg = self._q.get()
            if msg is None:
                return
            try:
                with self._send_lock:
                    self._conn.send(msg)
            except (BrokenPipeError, OSError):
                return

    def open(self, files: dict[str, Path]) -> None:
        """Start one stream per camera key, written to ``files[key]`` (via a partial name)."""
        self._q.put(("open", {k: str(v) for k, v in files.items()}))

    def frame(self, key: str, img: np.ndarray) -> None:
        """Queue an RGB (H, W, 3) uint8 frame (the array must not be written afterwards)."""
        self.queued += 1
        self._q.put(("frame", key, img))

    def state(self, qpos: np.ndarray) -> None:
        """Send the configuration to render every camera at (needs a camera spec).

        A configuration is a few hundred bytes: written straight into the pipe from the
        calling thread (the loop's) when nothing is queued before it and the pipe has room
        (so the write cannot block), else queued for the feeder thread. Waking the feeder
        for every frame cost the real-time loop deadlines: the woken thread takes the GIL
        from the loop, then waits for a CPU on the busy other core while holding it.
        """
        self.queued += 1
        if self._q.empty() and self._send_lock.acquire(blocking=False):
            try:
                if self._q.empty() and select.select([], [self._conn], [], 0)[1]:
                    self._conn.send(("state", qpos))
                    return
            except (BrokenPipeError, OSError):
                return  # the encoder is gone: finish() reports it
            finally:
                self._send_lock.release()
        self._q.put(("state", qpos))

    @property
    def backlog(self) -> int:
        """Frame and state messages queued and not yet encoded (any thread may read it)."""
        return max(0, self.queued - int(self._done.value))

    def _reply(self, stall_s: float) -> tuple[str, object]:
        """The encoder's answer, waiting as long as it makes progress: a software renderer
        on a busy 2-core machine can be minutes behind a long episode, and giving up on it
        would lose the episode. Only ``stall_s`` without one encoded frame is an error."""
        seen, since = int(self._done.value), time.monotonic()
        try:
            while not self._conn.poll(min(1.0, stall_s)):
                now, n = time.monotonic(), int(self._done.value)
                if not self._proc.is_alive():
                    raise DatasetError(f"the video encoder process ended (exit code {self._proc.exitcode})")
                if n != seen:
                    seen, since = n, now
                elif now - since > stall_s:
                    raise DatasetError(
                        f"the video encoder made no progress for {stall_s:g} s ({self.backlog} frames behind)"
                    )
            kind, payload = self._conn.recv()
        except (EOFError, OSError) as exc:
            raise DatasetError(f"the video encoder process ended ({exc})") from exc
        if kind == "error":
            raise DatasetError(f"video encoder: {payload}")
        return kind, payload

    def finish(self, stall_s: float = 120.0) -> dict[str, tuple[int, dict | None]]:
        """Close every stream durably, once every queued frame is encoded; per key (frames
        written, pixel stats). Raises DatasetError if the encoder stops making progress
        for ``stall_s`` or ends."""
        self._q.put(("finish",))
        _, result = self._reply(stall_s)
        return result  # type: ignore[return-value]

    def discard(self, stall_s: float = 120.0) -> None:
        self._q.put(("discard",))
        self._reply(stall_s)

    def close(self) -> None:
        self._q.put(("stop",))
        self._q.put(None)
        self._feeder.join(5.0)
        self._proc.join(5.0)
        if self._proc.is_alive():
            self._proc.kill()
            self._proc.join(1.0)
