"""Stream a BVH recording the way the Axis software broadcasts a live suit (``lta-console mocap-serve``).

Not a mock of our client: it speaks the wire formats of ``../shared/mocap/PROTOCOLS.md``
(string records ``"0 <name> v1 … vN ||"``, binary frames with the 64-byte header
``0xDDFF … 0xEEFF`` and float32 values) over the two transports Axis Neuron uses: a
TCP server that every connecting client receives the stream from, or UDP datagrams
sent to a host and port. Frames go out at the clip's frame rate (times ``speed``),
paced on the monotonic clock; invalid motion lines are not sent.
"""

from __future__ import annotations

import socket
import struct
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from lta_control.errors import LtaError
from mocap_adapters.bvh import BvhClip

__all__ = ["AxisBroadcaster", "BroadcastError", "binary_record", "string_record"]

AVATAR = "Avatar00"


class BroadcastError(LtaError, ValueError):
    """Bad broadcaster options (the message names the option)."""


def string_record(values: np.ndarray, name: str = AVATAR) -> bytes:
    """One Axis string record; values written with ``repr`` (they read back exactly)."""
    return ("0 " + name + " " + " ".join(repr(float(v)) for v in values) + " ||\n").encode()


def binary_record(values: np.ndarray, frame: int = 0, disp: bool = False, ref: bool = False) -> bytes:
    """One Axis Neuron binary frame: 64-byte little-endian header then float32 values."""
    head = bytearray(64)
    head[0:2] = b"\xff\xdd"
    head[2:6] = bytes([0, 0, 1, 1])  # data version 1.1.0.0
    struct.pack_into("<H", head, 6, values.size)
    head[8], head[9] = int(disp), int(ref)
    struct.pack_into("<I", head, 10, 0)
    head[14 : 14 + len(AVATAR)] = AVATAR.encode()
    struct.pack_into("<I", head, 46, frame & 0xFFFFFFFF)
    head[62:64] = b"\xff\xee"
    return bytes(head) + np.asarray(values, dtype="<f4").tobytes()


@dataclass
class AxisBroadcaster:
    """Records of ``clip`` at its frame rate.

    fmt: "string" or "binary". loop: start again after the last frame. speed: clip seconds
    per wall second. frames: send only the first N valid frames (None: all).
    datagram_bytes: UDP only, cut each record into datagrams of at most this many bytes
    (as Axis Neuron on macOS does with 1024); None: one datagram per record.
    """

    clip: BvhClip
    fmt: str = "string"
    loop: bool = False
    speed: float = 1.0
    frames: int | None = None
    datagram_bytes: int | None = None
    port: int = 0  # TCP: the listening port once serving (useful with port 0)

    def __post_init__(self) -> None:
        if self.fmt not in ("string", "binary"):
            raise BroadcastError(f"--format must be 'string' or 'binary', got {self.fmt!r}")
        if not self.speed > 0:
            raise BroadcastError(f"--speed must be > 0, got {self.speed}")
        if self.datagram_bytes is not None and self.datagram_bytes < 1:
            raise BroadcastError(f"--datagram-bytes must be >= 1, got {self.datagram_bytes}")
        self._records = self._encode(self.clip)
        self.sent = 0
        self.stop_event = threading.Event()
        self.done = threading.Event()  # the last frame went out (never with ``loop``)

    def _encode(self, clip: BvhClip) -> list[bytes]:
        rows = clip.values[clip.valid]
        if self.frames is not None:
            rows = rows[: self.frames]
        if len(rows) == 0:
            raise BroadcastError(f"{clip.path}: no valid motion frame to stream")
        disp = clip.n_channels == 6 * len(clip.joints)
        if self.fmt == "string":
            return [string_record(r) for r in rows]
        return [binary_record(r, k, disp) for k, r in enumerate(rows)]

    def switch_to(self, clip: BvhClip) -> None:
        """Stream ``clip`` (same hierarchy) from the next pass of the loop on: what the
        operator does next (tests of prompted calibration)."""
        self._records = self._encode(clip)

    @property
    def period_s(self) -> float:
        return self.clip.frame_time / self.speed

    def records(self) -> Iterator[bytes]:
        """Every record in order, paced at :attr:`period_s`; forever with ``loop``."""
        t0 = time.monotonic()
        k = 0
        while not self.stop_event.is_set():
            for rec in self._records:
                if self.stop_event.is_set():
                    return
                delay = t0 + k * self.period_s - time.monotonic()
                if delay > 0 and self.stop_event.wait(delay):
                    return
                yield rec
                k += 1
            if not self.loop:
                return

    def stop(self) -> None:
        self.stop_event.set()

    # -- UDP ------------------------------------------------------------------------
    def send_udp(self, host: str, port: int) -> None:
        """Send the stream as datagrams to ``host:port`` (blocks until done or stopped)."""
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
            n = self.datagram_bytes
            for rec in self.records():
                for i in range(0, len(rec), n or len(rec)):
                    sock.sendto(rec[i : i + (n or len(rec))], (host, port))
                self.sent += 1
        self.done.set()

    # -- TCP ------------------------------------------------------------------------
    def serve_tcp(self, host: str, port: int, ready: threading.Event | None = None) -> None:
        """Listen on ``host:port`` and stream to one client at a time, from the first frame
        for each (blocks until stopped; without ``loop`` it returns after one full stream)."""
        with socket.create_server((host, port)) as server:
            server.settimeout(0.2)
            self.port = server.getsockname()[1]
            if ready is not None:
                ready.set()
            while not self.stop_event.is_set():
                try:
                    conn, _ = server.accept()
                except TimeoutError:
                    continue
                with conn:
                    try:
                        for rec in self.records():
                            conn.sendall(rec)
                            self.sent += 1
                    except OSError:
                        continue  # the client went away: wait for the next one
                    if not self.loop:
                        self.done.set()
                        self.stop_event.wait()  # connected but silent (capture stopped) until stopped
                        return
