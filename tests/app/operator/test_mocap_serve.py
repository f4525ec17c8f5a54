"""``lta-console mocap-serve`` as a real process streaming to a real client (issue 12)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
from serve_helpers import REPO, run_cli, wait_until

from mocap_adapters.axis_stream import AxisLiveSource
from mocap_adapters.bvh import load_bvh

STREAMER = REPO.parent / "shared" / "mocap" / "pn_axisneuron_fullbody_displacement_2frames_axis-streamer.bvh"


def test_mocap_serve_sends_udp_datagrams_split_like_axis_on_macos() -> None:
    clip = load_bvh(STREAMER)
    src = AxisLiveSource("127.0.0.1", 0, clip, transport="udp", stale_s=30.0)
    rows: list[np.ndarray] = []
    src.row_sink = lambda row, frame: rows.append(row.copy())
    src.start()
    assert src.ready.wait(5)
    args = ["mocap-serve", str(STREAMER), "--udp", f"127.0.0.1:{src.port}", "--format", "binary"]
    args += ["--loop", "--datagram-bytes", "1024"]  # 1480-byte frames in two datagrams
    p = subprocess.Popen(
        [sys.executable, "-m", "app.cli", *args],
        cwd=REPO,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        wait_until(lambda: len(rows) >= 10, "10 frames from mocap-serve")
    finally:
        p.terminate()
        out, err = p.communicate(timeout=10)
        src.stop()
    assert "udp 127.0.0.1" in out, out + err
    assert src.invalid_frames == 0, src.last_error
    for k, r in enumerate(rows[:10]):
        np.testing.assert_allclose(r, clip.values[k % 2], rtol=1e-6, atol=1e-4)


def test_mocap_serve_refuses_bad_options_clearly(tmp_path: Path) -> None:
    p = run_cli("mocap-serve", str(STREAMER), "--tcp", "0", "--udp", "127.0.0.1:9")
    assert p.returncode == 2 and "exactly one of --tcp" in p.stderr and "Traceback" not in p.stderr
    p = run_cli("mocap-serve", str(STREAMER), "--udp", "nohostport")
    assert p.returncode == 2 and "--udp HOST:PORT" in p.stderr
    p = run_cli("mocap-serve", str(tmp_path / "none.bvh"), "--tcp", "0")
    assert p.returncode == 2 and "none.bvh" in p.stderr
