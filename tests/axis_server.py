"""A stand-in for Axis Neuron's TCP BVH broadcast, for tests: replays a BVH clip's rows.

The suit cannot exist here; a real recording goes through a real socket instead.
"""

from __future__ import annotations

import socket
import threading
import time
from pathlib import Path

import numpy as np

from mocap_adapters.bvh import load_bvh


def string_record(values: np.ndarray, name: str = "Avatar00") -> bytes:
    return ("0 " + name + " " + " ".join(f"{v:.6f}" for v in values) + " ||").encode()


class AxisServer:
    """A stand-in for Axis Neuron's TCP BVH broadcast: replays clip rows at the clip's rate."""

    def __init__(self, clip_path: Path, frames: int, garbage_every: int = 0, gated: bool = False) -> None:
        """Serve one client: ``frames`` rows at the clip's rate (a malformed record every
        ``garbage_every``), then keep the connection open, silent, until :attr:`release`.
        ``gated``: accept the client but send nothing until :attr:`start` is set (so a test
        can let the stream begin once the receiving service is ticking)."""
        self.clip = load_bvh(clip_path)
        self.frames, self.garbage_every = frames, garbage_every
        self.sock = socket.create_server(("127.0.0.1", 0))
        self.port = self.sock.getsockname()[1]
        self.sent = 0
        self.done = threading.Event()
        self.release = threading.Event()  # hold the connection open until told to drop it
        self.start = threading.Event()
        if not gated:
            self.start.set()
        threading.Thread(target=self._serve, daemon=True).start()

    def _serve(self) -> None:
        conn, _ = self.sock.accept()
        with conn:
            self.start.wait(120)
            t0 = time.monotonic()
            for k in range(self.frames):
                if self.garbage_every and k % self.garbage_every == self.garbage_every - 1:
                    conn.sendall(b"0 Avatar00 garbage ||")
                conn.sendall(string_record(self.clip.values[k % self.clip.n_frames]))
                self.sent += 1
                # pace like the suit (50 Hz clip): the client must cope with a live rate
                delay = t0 + (k + 1) * self.clip.frame_time - time.monotonic()
                if delay > 0:
                    time.sleep(delay)
            self.done.set()
            self.release.wait(10)
        self.sock.close()
