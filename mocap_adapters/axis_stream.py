"""Live Perception Neuron input: Axis Neuron / Axis Studio "BVH broadcast" over TCP.

The Axis software sends one frame per record: the BVH MOTION line of its avatar
(``../shared/mocap/PROTOCOLS.md``; values in the avatar hierarchy's depth-first
channel order, degrees, file units), either as a string record
``"<avatar index> <avatar name> v1 … vN ||"`` or as a binary frame (64-byte
little-endian header with start token ``0xDDFF`` and end token ``0xEEFF``, then
``DataCount`` float32). This module splits a byte stream into records (records
may span reads or datagrams), fits their values to a *template* hierarchy (the
avatar's own BVH export; with "displacement" every joint carries 6 values, with
"reference" 6 more come first) and converts them with
:class:`~mocap_adapters.frame_converter.FrameConverter`.

A malformed record is counted and skipped, never raised into the loop; a dropped
connection is retried, and :meth:`AxisLiveSource.latest` returns None once the
newest frame is older than ``stale_s`` — the controller then holds the robot (TS0).

Only the TCP client is implemented (Axis Neuron is the TCP server, port 7001 in
public setups); the UDP variant would feed the same splitter.
"""

from __future__ import annotations

import contextlib
import socket
import struct
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from lta_control.errors import LtaError
from lta_control.types import OperatorFrame
from mocap_adapters.bvh import BvhClip, load_bvh
from mocap_adapters.frame_converter import FrameConverter

__all__ = ["AxisFrameError", "AxisFrameSplitter", "AxisLiveSource", "LiveStatus", "fit_channels"]

START, END = b"\xff\xdd", b"\xff\xee"
HEADER = 64
_MAX_TEXT = 1 << 16  # a string record longer than this is garbage (354 values ≈ 4 KB)


class AxisFrameError(LtaError, ValueError):
    """A record that cannot be a frame of the template (message says why)."""


@dataclass(frozen=True)
class AxisRecord:
    """One frame as received: its float values and, for binary frames, the header's fields."""

    values: np.ndarray
    frame_index: int | None = None
    with_displacement: bool | None = None
    with_reference: bool | None = None


class AxisFrameSplitter:
    """Bytes in, records (or the errors of malformed ones) out, in arrival order."""

    def __init__(self) -> None:
        self._buf = bytearray()

    def feed(self, data: bytes) -> list[AxisRecord | AxisFrameError]:
        self._buf += data
        out: list[AxisRecord | AxisFrameError] = []
        buf = self._buf
        while buf:
            if buf.startswith(START):
                if len(buf) < HEADER:
                    break
                if buf[62:64] != END:
                    out.append(AxisFrameError("binary header without its end token 0xEEFF"))
                    del buf[:2]
                    continue
                count = struct.unpack_from("<H", buf, 6)[0]
                size = HEADER + 4 * count
                if len(buf) < size:
                    break
                values = np.frombuffer(bytes(buf[HEADER:size]), dtype="<f4").astype(float)
                out.append(
                    AxisRecord(values, struct.unpack_from("<I", buf, 46)[0], bool(buf[8]), bool(buf[9]))
                )
                del buf[:size]
                continue
            if buf[0] in b" \t\r\n|":
                del buf[:1]
                continue
            if not 48 <= buf[0] <= 57:  # a string record starts with its avatar index
                j = next(
                    (i for i in range(1, len(buf)) if 48 <= buf[i] <= 57 or buf[i : i + 2] == START), len(buf)
                )
                out.append(AxisFrameError(f"{j} bytes of garbage skipped"))
                del buf[:j]
                continue
            # a string record runs to "||" (or a line break); a binary start token also ends it
            ends = [i for i in (buf.find(b"||"), buf.find(b"\n"), buf.find(START)) if i >= 0]
            if not ends:
                if len(buf) > _MAX_TEXT:
                    out.append(AxisFrameError(f"no record end within {_MAX_TEXT} bytes"))
                    buf.clear()
                break
            end = min(ends)
            text = bytes(buf[:end])
            del buf[:end]
            out.append(_parse_string(text))
        return out


def _parse_string(text: bytes) -> AxisRecord | AxisFrameError:
    parts = text.split()
    if len(parts) < 3:
        return AxisFrameError(f"string record too short: {text[:40]!r}")
    try:
        int(parts[0])
        values = np.array([float(p) for p in parts[2:]])
    except ValueError:
        return AxisFrameError(f"string record is not '<index> <name> values…': {text[:40]!r}")
    if not np.all(np.isfinite(values)):
        return AxisFrameError("string record has non-finite values")
    return AxisRecord(values)


def fit_channels(values: np.ndarray, template: BvhClip) -> np.ndarray:
    """The values as one row of the template's channels (see module docstring).

    Raises:
        AxisFrameError: the count matches none of the layouts the template allows.
    """
    c, nj = template.n_channels, len(template.joints)
    n = values.size
    if n in (c + 6, 6 * nj + 6) and n != c:
        values, n = values[6:], n - 6  # "reference" node first
    if n == c:
        return values
    if n == 6 * nj:  # "displacement": every joint X Y Z translation then 3 angles
        row = np.empty(c)
        for k, j in enumerate(template.joints):
            pos = [i for i, ch in enumerate(j.channels) if ch.endswith("position")]
            rot = [i for i, ch in enumerate(j.channels) if ch.endswith("rotation")]
            for i in pos:
                row[j.first_channel + i] = values[6 * k + "XYZ".index(j.channels[i][0])]
            for m, i in enumerate(rot):
                row[j.first_channel + i] = values[6 * k + 3 + m]
        return row
    raise AxisFrameError(
        f"frame has {n} values; template {template.path} takes {c} (or {c + 6} with reference, "
        f"{6 * nj} / {6 * nj + 6} with displacement)"
    )


@dataclass(frozen=True)
class LiveStatus:
    """What the console shows of a live source."""

    address: str
    state: str  # "connecting" | "connected" | "disconnected" | "stopped"
    frames: int
    invalid_frames: int
    reconnects: int
    age_s: float | None  # since the newest valid frame (None: none yet)
    last_error: str | None


class AxisLiveSource:
    """A TCP client of the Axis BVH broadcast, converting frames on its own thread.

    Args:
        host, port: the Axis software's TCP server.
        template: BVH file (or clip) of the streamed avatar's hierarchy.
        mirror: the left hand is the control hand.
        stale_s: :meth:`latest` returns None when the newest frame is older.
        retry_s: wait between connection attempts.
    """

    def __init__(
        self,
        host: str,
        port: int,
        template: str | Path | BvhClip,
        *,
        mirror: bool = False,
        stale_s: float = 0.2,
        retry_s: float = 0.5,
    ) -> None:
        clip = template if isinstance(template, BvhClip) else load_bvh(template)
        self.template = clip
        self.converter = FrameConverter(clip, mirror=mirror)
        self.host, self.port = host, int(port)
        self.stale_s, self.retry_s = float(stale_s), float(retry_s)
        self._latest: tuple[float, OperatorFrame] | None = None
        self._state = "connecting"
        self.frames = 0
        self.invalid_frames = 0
        self.reconnects = 0
        self.last_error: str | None = None
        #: Called with every fitted channel row (file units, degrees) on the receive thread,
        #: e.g. by ``lta-console calibrate`` to record the operator; None: not called.
        self.row_sink: Callable[[np.ndarray], None] | None = None
        self._stop = threading.Event()
        self._sock: socket.socket | None = None
        self._thread = threading.Thread(target=self._run, name="axis-live", daemon=True)

    def start(self) -> AxisLiveSource:
        self._thread.start()
        return self

    def stop(self, timeout: float = 2.0) -> None:
        self._stop.set()
        sock = self._sock
        if sock is not None:
            with contextlib.suppress(OSError):
                sock.shutdown(socket.SHUT_RDWR)
        self._thread.join(timeout)
        self._state = "stopped"

    def latest(self) -> OperatorFrame | None:
        """Newest converted frame, or None if there is none younger than ``stale_s``."""
        item = self._latest
        if item is None or time.monotonic() - item[0] > self.stale_s:
            return None
        return item[1]

    def status(self) -> LiveStatus:
        item = self._latest
        return LiveStatus(
            address=f"{self.host}:{self.port}",
            state=self._state,
            frames=self.frames,
            invalid_frames=self.invalid_frames,
            reconnects=self.reconnects,
            age_s=None if item is None else time.monotonic() - item[0],
            last_error=self.last_error,
        )

    # -- thread ---------------------------------------------------------------------
    def _run(self) -> None:
        first = True
        while not self._stop.is_set():
            if not first:
                self.reconnects += 1
                if self._stop.wait(self.retry_s):
                    break
            first = False
            self._state = "connecting"
            try:
                sock = socket.create_connection((self.host, self.port), timeout=1.0)
            except OSError as exc:
                self._state, self.last_error = "disconnected", f"connect {self.host}:{self.port}: {exc}"
                continue
            self._sock = sock
            self._state = "connected"
            sock.settimeout(0.5)
            splitter = AxisFrameSplitter()
            t0 = time.monotonic()
            try:
                while not self._stop.is_set():
                    try:
                        data = sock.recv(65536)
                    except TimeoutError:
                        continue
                    if not data:
                        self.last_error = "the server closed the connection"
                        break
                    for rec in splitter.feed(data):
                        self._handle(rec, t0)
            except OSError as exc:
                self.last_error = f"{self.host}:{self.port}: {exc}"
            finally:
                self._sock = None
                sock.close()
                self._state = "disconnected"

    def _handle(self, rec: AxisRecord | AxisFrameError, t0: float) -> None:
        if isinstance(rec, AxisFrameError):
            self.invalid_frames += 1
            self.last_error = str(rec)
            return
        try:
            row = fit_channels(rec.values, self.template)
            now = time.monotonic()
            frame = self.converter.convert(row, now - t0)
        except (AxisFrameError, ValueError, FloatingPointError) as exc:
            self.invalid_frames += 1
            self.last_error = str(exc)
            return
        self.frames += 1
        self._latest = (now, frame)
        sink = self.row_sink
        if sink is not None:
            sink(row)


def restamp(frame: OperatorFrame, t: float) -> OperatorFrame:
    """The same frame at loop time ``t`` (s)."""
    return replace(frame, t=t)
