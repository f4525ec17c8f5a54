"""Live input over real sockets (issue 12): every shared recording streamed by the broadcaster
(``lta-console mocap-serve``) through TCP and UDP, string and binary, arrives as the same
frames as file replay; split datagrams are joined; bad records are counted and skipped; a
stream that stops holds the robot (TS0) within the 100 ms stream timeout.
"""

from __future__ import annotations

import socket
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from pn_postures import PN_PART1, pn_clip, posture_row
from serve_helpers import wait_until

from lta_control.teleop.config import TeleopConfig
from lta_control.teleop.controller import TeleopController
from mocap_adapters.axis_broadcaster import AxisBroadcaster, binary_record, string_record
from mocap_adapters.axis_stream import AxisLiveSource
from mocap_adapters.bvh import BvhClip, load_bvh
from mocap_adapters.bvh_source import BvhReplaySource
from robots import registry

SHARED = Path(__file__).resolve().parents[3] / "shared" / "mocap"
FILES = sorted(p for p in SHARED.glob("*.bvh") if load_bvh(p).n_frames > 0)
STREAMER = SHARED / "pn_axisneuron_fullbody_displacement_2frames_axis-streamer.bvh"
N = 120  # frames streamed per case (all of the shorter files)


def test_the_shared_set_is_streamed_whole() -> None:
    assert len(FILES) == 6  # the two Axis Studio skeletons have no motion lines


class Received:
    """Rows and frames a live source converted, in arrival order."""

    def __init__(self, src: AxisLiveSource) -> None:
        self.rows: list[np.ndarray] = []
        self.frames: list = []
        self._lock = threading.Lock()
        src.row_sink = self

    def __call__(self, row: np.ndarray, frame) -> None:
        with self._lock:
            self.rows.append(row.copy())
            self.frames.append(frame)

    def __len__(self) -> int:
        return len(self.rows)


def stream(
    clip: BvhClip, transport: str, fmt: str, frames: int, datagram_bytes: int | None = None
) -> tuple[AxisLiveSource, Received, AxisBroadcaster]:
    """Broadcast ``frames`` rows of ``clip`` at 1000 frames/s and receive them; returns once
    all arrived (or the source's counters say why not)."""
    b = AxisBroadcaster(
        clip, fmt=fmt, frames=frames, speed=1000 * clip.frame_time, datagram_bytes=datagram_bytes
    )
    if transport == "tcp":
        ready = threading.Event()
        threading.Thread(target=b.serve_tcp, args=("127.0.0.1", 0, ready), daemon=True).start()
        assert ready.wait(5)
        src = AxisLiveSource("127.0.0.1", b.port, clip, stale_s=10.0)
        got = Received(src)
        src.start()
    else:
        src = AxisLiveSource("127.0.0.1", 0, clip, stale_s=10.0, transport="udp")
        got = Received(src)
        src.start()
        assert src.ready.wait(5)
        threading.Thread(target=b.send_udp, args=("127.0.0.1", src.port), daemon=True).start()
    wait_until(lambda: len(got) + src.invalid_frames >= frames, f"{frames} frames over {transport}/{fmt}")
    return src, got, b


def assert_same_frames(a, b, atol: float) -> None:
    for attr in ("right_hand", "left_hand"):
        ha, hb = getattr(a, attr), getattr(b, attr)
        assert (ha is None) == (hb is None)
        if ha is not None:
            np.testing.assert_allclose(ha.position, hb.position, atol=atol)
            np.testing.assert_allclose(ha.rotation, hb.rotation, atol=atol)
    for attr in ("right_flexion", "left_flexion"):
        fa, fb = getattr(a, attr), getattr(b, attr)
        assert (fa is None) == (fb is None)
        if fa is not None:
            np.testing.assert_allclose(fa, fb, atol=atol, equal_nan=True)


@pytest.mark.parametrize("fmt", ["string", "binary"])
@pytest.mark.parametrize("transport", ["tcp", "udp"])
@pytest.mark.parametrize("path", FILES, ids=[p.stem[:24] for p in FILES])
def test_every_shared_file_streams_as_the_same_frames_as_file_replay(
    path: Path, transport: str, fmt: str
) -> None:
    clip = load_bvh(path)
    n = min(N, int(np.count_nonzero(clip.valid)))
    src, got, b = stream(clip, transport, fmt, n)
    try:
        assert src.invalid_frames == 0, src.last_error
        assert len(got) == n
        rows = clip.values[clip.valid][:n]
        if fmt == "string":
            np.testing.assert_array_equal(np.array(got.rows), rows)  # repr on the wire: exact
        else:
            np.testing.assert_allclose(np.array(got.rows), rows, rtol=1e-6, atol=1e-4)  # float32
        replay = BvhReplaySource(clip)
        idx = np.flatnonzero(clip.valid)[:n]
        converted = [k for k, f in enumerate(got.frames) if f is not None]  # None: superseded
        assert converted[-1] == n - 1 and len(converted) == src.frames == n - src.superseded
        for k in converted[::5]:
            assert_same_frames(got.frames[k], replay.frame(int(idx[k])), 1e-9 if fmt == "string" else 1e-4)
    finally:
        b.stop()
        src.stop()


def test_a_binary_frame_split_across_two_datagrams_is_joined() -> None:
    clip = load_bvh(STREAMER)  # 59 joints with displacement: 354 floats, a 1480-byte frame
    assert len(binary_record(clip.values[0], disp=True)) == 1480
    src, got, b = stream(clip, "udp", "binary", 2, datagram_bytes=1024)  # 1024 + 456 bytes
    try:
        assert src.invalid_frames == 0 and len(got) == 2
        np.testing.assert_allclose(np.array(got.rows), clip.values, rtol=1e-6, atol=1e-4)
    finally:
        b.stop()
        src.stop()


def test_garbage_truncated_and_wrong_count_records_are_counted_and_skipped_over_udp() -> None:
    clip = load_bvh(STREAMER)
    src = AxisLiveSource("127.0.0.1", 0, clip, stale_s=10.0, transport="udp")
    got = Received(src)
    src.start()
    try:
        assert src.ready.wait(5)
        good = [binary_record(clip.values[k % 2], k, disp=True) for k in range(4)]
        datagrams = [
            good[0],
            b"\x00\x17garbage that is no record\x01\x02",
            good[1][:1024],  # the rest of this frame was lost
            good[2],
            string_record(clip.values[0][:100]),  # a record of the wrong count
            good[3],
        ]
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as tx:
            for d in datagrams:
                tx.sendto(d, ("127.0.0.1", src.port))
        wait_until(lambda: len(got) == 3 and src.invalid_frames >= 3, "3 frames and 3 bad records")
        assert src.invalid_frames == 3 and len(got) == 3
        np.testing.assert_allclose(np.array(got.rows), clip.values[[0, 0, 1]], rtol=1e-6, atol=1e-4)
    finally:
        src.stop()


@pytest.mark.parametrize("transport", ["tcp", "udp"])
def test_a_stream_that_stops_holds_the_robot_within_the_stream_timeout(transport: str) -> None:
    """A TS1a posture streamed at 125 Hz drives a real controller (kinematics only) in a
    loop paced on the clock; once the stream stops, the first tick more than the 0.1 s
    stream timeout after the last frame is in TS0 (loop times of the controller's own
    ticks, read after the fact: nothing here depends on the host's speed)."""
    from app.operator.inputs import ServeInput

    template = load_bvh(PN_PART1)
    clip = pn_clip(np.array([posture_row(template, "00000", "11111")] * 125))  # 1 s of TS1a
    b = AxisBroadcaster(clip, fmt="binary")
    if transport == "tcp":
        ready = threading.Event()
        threading.Thread(target=b.serve_tcp, args=("127.0.0.1", 0, ready), daemon=True).start()
        assert ready.wait(5)
        live = AxisLiveSource("127.0.0.1", b.port, clip)
    else:
        live = AxisLiveSource("127.0.0.1", 0, clip, transport="udp")
    live.start()
    if transport == "udp":
        assert live.ready.wait(5)
        threading.Thread(target=b.send_udp, args=("127.0.0.1", live.port), daemon=True).start()
    inp = ServeInput(live=live)
    cfg = TeleopConfig()
    ctl = TeleopController(registry.get("b1_z1"), cfg)
    ticks: list[tuple[float, bool, str]] = []
    t0 = time.monotonic()
    try:
        deadline = t0 + 30.0
        while time.monotonic() < deadline:
            t = time.monotonic() - t0
            frame = inp.frame(t, cfg.dt)
            ctl.step(t, None, frame)
            ticks.append((t, frame is not None, str(ctl.strategy_name)))
            if b.done.is_set() and ticks[-1][2] == "TS0" and any(s == "TS1a" for *_, s in ticks):
                break
            time.sleep(cfg.dt)  # pacing the loop, not waiting for a condition
    finally:
        b.stop()
        live.stop()
    names = [s for *_, s in ticks]
    assert "TS1a" in names, "the streamed posture never selected TS1a"
    i_last = max(i for i, (_, f, _) in enumerate(ticks) if f)
    t_last = ticks[i_last][0]
    assert names[i_last] == "TS1a"
    i_ts0 = next(i for i in range(i_last, len(ticks)) if names[i] == "TS0")
    assert ticks[i_ts0 - 1][0] - t_last <= cfg.stream_timeout_s < ticks[i_ts0][0] - t_last
    assert cfg.stream_timeout_s <= 0.1
