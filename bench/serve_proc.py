"""``lta-console serve`` as a subprocess for the benchmarks: started on free ports, and
handed back once it printed its URL."""

from __future__ import annotations

import json
import socket
import subprocess
import sys
import threading
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def start_serve(*extra: str, timeout_s: float = 120.0) -> tuple[subprocess.Popen, int, int]:
    """(process, console port, status port) of a started ``serve`` with ``extra`` flags."""
    port, sport = free_port(), free_port()
    proc = subprocess.Popen(
        [sys.executable, "-m", "app.cli", "serve", "--port", str(port), "--status-port", str(sport), *extra],
        cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )  # fmt: skip
    ready = threading.Event()

    def read() -> None:
        for line in proc.stdout:  # type: ignore[union-attr]
            if "console at http://" in line:
                ready.set()

    threading.Thread(target=read, daemon=True).start()
    if not ready.wait(timeout_s):
        proc.kill()
        raise RuntimeError("serve did not start")
    return proc, port, sport


def write_json(path: Path | None, data: dict) -> None:
    """Write a benchmark's results (``--json PATH``; None: nothing)."""
    if path is None:
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=2))
    print(f"wrote {path}")
