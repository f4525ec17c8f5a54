"""``lta-console robot-sim`` as a subprocess for tests, on free loopback ports."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import threading
import urllib.request

from serve_helpers import PATIENCE, REPO, free_port

#: Every robot started, so that a failing test leaves none running.
STARTED: list[RobotSim] = []


class RobotSim:
    """``python -m app.cli robot-sim`` listening on a free loopback port; :meth:`state`
    reads its ``GET /state``."""

    def __init__(self, *extra: str, robot: str = "b1_z1") -> None:
        STARTED.append(self)
        self.zport, self.status_port = free_port(), free_port()
        self.endpoint = f"tcp/127.0.0.1:{self.zport}"
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "app.cli", "robot-sim", "--robot", robot, "--listen", self.endpoint,
             "--status-port", str(self.status_port), *extra],
            cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        )  # fmt: skip
        self.lines: list[str] = []
        self._ready = threading.Event()
        threading.Thread(target=self._read, daemon=True).start()
        if not self._ready.wait(PATIENCE):
            self.proc.kill()
            raise AssertionError("robot-sim did not start:\n" + "".join(self.lines))

    def _read(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            self.lines.append(line)
            if "status: http://" in line:
                self._ready.set()

    def state(self) -> dict:
        with urllib.request.urlopen(f"http://127.0.0.1:{self.status_port}/state", timeout=30) as r:
            return json.loads(r.read())

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGCONT)
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(30)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(30)
