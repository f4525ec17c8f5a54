"""Live Perception Neuron input: Axis Neuron / Axis Studio "BVH broadcast" over TCP or UDP.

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

Two transports feed the same splitter and converter: TCP (Axis Neuron is the
server, port 7001 in public setups; we connect) and UDP (Axis sends datagrams to
our port, 7002 in public setups; a binary frame of 1480 bytes may arrive split in
two datagrams, which the splitter joins). A binary frame cut short (a lost
datagram) is recognised by the next frame's header inside its payload, counted
and skipped.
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
                cut = _next_header(buf, min(len(buf), size))
                if cut is not None:  # the next frame starts inside this one: it was cut short
                    out.append(AxisFrameError(f"binary frame truncated after {cut} of {size} bytes"))
                    del buf[:cut]
                    continue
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


def _next_header(buf: bytearray, end: int) -> int | None:
    """Offset in (0, end) of a full binary header (start token, end token 62 bytes on), or None."""
    i = buf.find(START, 1, end)
    while i >= 0:
        if i + HEADER <= len(buf) and buf[i + 62 : i + 64] == END:
            return i
        i = buf.find(START, i + 1, end)
    return None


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
    state: str  # "connecting" | "listening" (UDP, nothing yet) | "connected" | "disconnected" | "stopped"
    frames: int
    invalid_frames: int
    reconnects: int
    age_s: float | None  # since the newest valid frame (None: none yet)
    last_error: str | None


class AxisLiveSource:
    """A client of the Axis BVH broadcast, converting frames on its own thread.

    Args:
        host, port: ``transport="tcp"``: the Axis software's TCP server;
            ``"udp"``: the local address the datagrams are sent to (port 0: any free
            port, read :attr:`port` once :attr:`ready` is set).
        template: BVH file (or clip) of the streamed avatar's hierarchy.
        mirror: the left hand is the control hand.
        stale_s: :meth:`latest` returns None when the newest frame is older.
        retry_s: wait between connection (or bind) attempts.
        transport: "tcp" or "udp".
        references: the digits' flexion references (an operator calibration); None: defaults.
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
        transport: str = "tcp",
        references: dict | None = None,
    ) -> None:
        if transport not in ("tcp", "udp"):
            raise AxisFrameError(f"transport must be 'tcp' or 'udp', got {transport!r}")
        clip = template if isinstance(template, BvhClip) else load_bvh(template)
        self.template = clip
        self.references = references
        self.converter = FrameConverter(clip, mirror=mirror, references=references)
        self.transport = transport
        self.host, self.port = host, int(port)
        self.ready = threading.Event()  # UDP: bound (self.port is the real port)
        self.seq = 0  # frames converted so far; a consumer tells a new frame by it
        self.stale_s, self.retry_s = float(stale_s), float(retry_s)
        self._latest: tuple[float, int, OperatorFrame] | None = None
        self._state = "connecting"
        self.frames = 0
        self.invalid_frames = 0
        self.superseded = 0  # good records not converted: a newer one came in the same read
        self.reconnects = 0
        self.last_error: str | None = None
        #: Called with every fitted channel row (file units, degrees) and its converted frame
        #: (None for a superseded one) on the receive thread (``lta-console calibrate``
        #: records the operator; tests); None: not called.
        self.row_sink: Callable[[np.ndarray, OperatorFrame], None] | None = None
        self._stop = threading.Event()
        self._sock: socket.socket | None = None
        run = self._run if transport == "tcp" else self._run_udp
        self._thread = threading.Thread(target=run, name=f"axis-live-{transport}", daemon=True)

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
        return item[2]

    def newest(self) -> tuple[int, OperatorFrame] | None:
        """(sequence number, frame) of the newest frame younger than ``stale_s``, or None."""
        item = self._latest
        if item is None or time.monotonic() - item[0] > self.stale_s:
            return None
        return item[1], item[2]

    def status(self) -> LiveStatus:
        item = self._latest
        return LiveStatus(
            address=f"{self.transport} {self.host}:{self.port}"
            if self.transport == "udp"
            else f"{self.host}:{self.port}",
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
                    self._handle(splitter.feed(data), t0)
            except OSError as exc:
                self.last_error = f"{self.host}:{self.port}: {exc}"
            finally:
                self._sock = None
                sock.close()
                self._state = "disconnected"

    def _run_udp(self) -> None:
        first = True
        while not self._stop.is_set():
            if not first:
                self.reconnects += 1
                if self._stop.wait(self.retry_s):
                    break
            first = False
            sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            try:
                sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
                sock.bind((self.host, self.port))
            except OSError as exc:
                sock.close()
                self._state, self.last_error = "disconnected", f"bind udp {self.host}:{self.port}: {exc}"
                continue
            self.port = sock.getsockname()[1]
            self._sock = sock
            self._state = "listening"
            self.ready.set()
            sock.settimeout(0.5)
            splitter = AxisFrameSplitter()  # one per socket: a frame may span datagrams
            t0 = time.monotonic()
            try:
                while not self._stop.is_set():
                    try:
                        data = sock.recv(65536)
                    except TimeoutError:
                        continue
                    self._state = "connected"
                    recs = splitter.feed(data)
                    sock.setblocking(False)  # drain what queued meanwhile: convert the newest only
                    try:
                        while True:
                            recs += splitter.feed(sock.recv(65536))
                    except (BlockingIOError, InterruptedError):
                        pass
                    finally:
                        sock.settimeout(0.5)
                    self._handle(recs, t0)
            except OSError as exc:
                if not self._stop.is_set():
                    self.last_error = f"udp {self.host}:{self.port}: {exc}"
            finally:
                self._sock = None
                sock.close()
                self._state = "disconnected"

    def _handle(self, recs: list[AxisRecord | AxisFrameError], t0: float) -> None:
        """Records of one read: each is checked and fitted (a bad one counted and skipped),
        only the newest good one converted; older ones of the same read are counted as
        superseded, so a backlog (a slow host, a burst) never delays the newest frame."""
        rows: list[np.ndarray] = []
        for rec in recs:
            if isinstance(rec, AxisFrameError):
                self.invalid_frames += 1
                self.last_error = str(rec)
                continue
            try:
                rows.append(fit_channels(rec.values, self.template))
            except AxisFrameError as exc:
                self.invalid_frames += 1
                self.last_error = str(exc)
        sink = self.row_sink
        while rows:
            row = rows.pop(0)
            if rows:
                self.superseded += 1
                if sink is not None:
                    sink(row, None)
                continue
            try:
                now = time.monotonic()
                frame = self.converter.convert(row, now - t0)
            except (ValueError, FloatingPointError) as exc:
                self.invalid_frames += 1
                self.last_error = str(exc)
                return
            self.frames += 1
            self.seq += 1
            self._latest = (now, self.seq, frame)
            if sink is not None:
                sink(row, frame)


def restamp(frame: OperatorFrame, t: float) -> OperatorFrame:
    """The same frame at loop time ``t`` (s)."""
    return replace(frame, t=t)
