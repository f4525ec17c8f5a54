"""``lta-console serve`` as a subprocess for tests, and condition waits.

The service runs with ``--no-realtime`` unless a test asks for the real-time loop: no
SCHED_FIFO, no CPU pinning, no idle filler, so a browser and the test beside it keep
a CPU on a 2-core host. Waits poll a condition up to a generous limit; none is a fixed
sleep and none is a time budget.
"""

from __future__ import annotations

import json
import signal
import socket
import subprocess
import sys
import threading
import time
import urllib.request
from collections.abc import Callable
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
CLIP = REPO / "recordings" / "sample_all_strategies.bvh"

#: How long any one condition may take before a wait gives up, s. Generous: a starved
#: host is slow, not wrong (a 2-core host ~2x slower than usual, mid-suite, took over
#: 120 s to save the console's one recorded episode; 137 s for that whole test alone).
PATIENCE = 300.0


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def wait_until(pred: Callable[[], object], what: str, timeout: float = PATIENCE, every: float = 0.05):
    """Poll ``pred`` until it returns something truthy (returned), or fail naming ``what``."""
    deadline = time.monotonic() + timeout
    while True:
        v = pred()
        if v:
            return v
        if time.monotonic() > deadline:
            raise AssertionError(f"gave up after {timeout} s waiting for {what}")
        time.sleep(every)


#: Every service started, so that a test failing before its own cleanup leaves none running.
STARTED: list[Served] = []


class Served:
    """``python -m app.cli serve`` on free ports; :meth:`state` reads its status endpoint."""

    def __init__(self, *extra: str, realtime: bool = False) -> None:
        STARTED.append(self)
        self.port, self.status_port = free_port(), free_port()
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "app.cli", "serve", "--port", str(self.port),
             "--status-port", str(self.status_port), *(() if realtime else ("--no-realtime",)), *extra],
            cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        )  # fmt: skip
        self.lines: list[str] = []
        self._ready = threading.Event()
        threading.Thread(target=self._read, daemon=True).start()
        if not self._ready.wait(PATIENCE):
            self.proc.kill()
            raise AssertionError("serve did not print its URL:\n" + "".join(self.lines))
        self.url = f"http://127.0.0.1:{self.port}"

    def _read(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            self.lines.append(line)
            if "console at http://" in line:
                self._ready.set()

    def state(self) -> dict:
        with urllib.request.urlopen(f"http://127.0.0.1:{self.status_port}/state", timeout=30) as r:
            return json.loads(r.read())

    def ticks_after(self, n: int, what: str) -> dict:
        """The first state whose loop has run ``n`` ticks past the current one."""
        n0 = self.state()["ticks"]
        return wait_until(lambda: (s := self.state())["ticks"] >= n0 + n and s, what)

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(30)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(30)


def run_cli(*args: str) -> subprocess.CompletedProcess:
    """``python -m app.cli ARGS`` to completion, output captured."""
    return subprocess.run(
        [sys.executable, "-m", "app.cli", *args], cwd=REPO, capture_output=True, text=True, timeout=300
    )
