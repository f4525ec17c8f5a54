"""Live Axis BVH broadcast: record framing, channel fitting, frame conversion, a real TCP stream.

The suit itself cannot exist here; its stream is replayed from real recordings
(../shared/mocap, and the project's own PN-style sample clip) through a real
socket on 127.0.0.1.
"""

from __future__ import annotations

import socket
import struct
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from axis_server import AxisServer, string_record

from mocap_adapters.axis_stream import AxisFrameError, AxisFrameSplitter, AxisLiveSource, fit_channels
from mocap_adapters.bvh import load_bvh
from mocap_adapters.bvh_source import BvhReplaySource
from mocap_adapters.frame_converter import FrameConverter

SHARED = Path(__file__).resolve().parents[3] / "shared" / "mocap"
STREAMER = SHARED / "pn_axisneuron_fullbody_displacement_2frames_axis-streamer.bvh"
SAMPLE = Path(__file__).resolve().parents[2] / "recordings" / "sample_all_strategies.bvh"


def binary_record(values: np.ndarray, frame: int = 0, disp: bool = True, ref: bool = False) -> bytes:
    head = bytearray(64)
    head[0:2] = b"\xff\xdd"
    head[2:6] = bytes([0, 0, 1, 1])
    struct.pack_into("<H", head, 6, values.size)
    head[8], head[9] = int(disp), int(ref)
    struct.pack_into("<I", head, 10, 0)
    head[14:22] = b"Avatar00"
    struct.pack_into("<I", head, 46, frame)
    head[62:64] = b"\xff\xee"
    return bytes(head) + values.astype("<f4").tobytes()


def chunks(data: bytes, rng: np.random.Generator) -> Iterator[bytes]:
    i = 0
    while i < len(data):
        n = int(rng.integers(1, 1500))  # records span reads, as over TCP / split datagrams
        yield data[i : i + n]
        i += n


@pytest.mark.parametrize("fmt", ["string", "binary"])
def test_splitter_recovers_every_frame_across_arbitrary_chunking(fmt: str) -> None:
    clip = load_bvh(STREAMER)  # a real Axis Neuron stream capture: 354 values, displacement
    assert clip.n_channels == 354
    enc = string_record if fmt == "string" else binary_record
    data = b"".join(enc(clip.values[k]) for k in range(clip.n_frames)) * 20
    sp = AxisFrameSplitter()
    recs = [r for c in chunks(data, np.random.default_rng(0)) for r in sp.feed(c)]
    assert not [r for r in recs if isinstance(r, AxisFrameError)]
    assert len(recs) == 2 * 20
    tol = 1e-6 if fmt == "string" else 1e-3  # float32 on the wire
    for i, r in enumerate(recs):
        assert np.allclose(r.values, clip.values[i % 2], atol=tol, rtol=1e-6)
    if fmt == "binary":
        assert recs[0].with_displacement is True and recs[0].with_reference is False


def test_malformed_records_are_counted_and_the_stream_resynchronises() -> None:
    clip = load_bvh(SAMPLE)
    good = string_record(clip.values[10])
    bad_text = b"0 Avatar00 1.0 2.0 nonsense 3.0 ||"
    bad_binary = b"\xff\xdd" + bytes(60) + b"\x00\x00"  # header without its end token
    sp = AxisFrameSplitter()
    recs = sp.feed(good + bad_text + good + bad_binary + good)
    errors = [r for r in recs if isinstance(r, AxisFrameError)]
    frames = [r for r in recs if not isinstance(r, AxisFrameError)]
    assert len(frames) == 3 and len(errors) >= 2
    assert "not '<index> <name> values" in str(errors[0])


def test_fit_channels_layouts_and_a_clear_error() -> None:
    clip = load_bvh(SAMPLE)  # 59 joints, hips 6 channels + 58 x 3 = 180
    row = clip.values[500]
    assert np.array_equal(fit_channels(row, clip), row)
    assert np.array_equal(fit_channels(np.concatenate([np.zeros(6), row]), clip), row)  # reference
    disp = np.zeros(6 * 59)  # displacement: every joint (x y z, 3 angles)
    for k, j in enumerate(clip.joints):
        rot = [i for i, ch in enumerate(j.channels) if ch.endswith("rotation")]
        disp[6 * k : 6 * k + 3] = j.offset if k else row[:3]
        disp[6 * k + 3 : 6 * k + 6] = row[[j.first_channel + i for i in rot]]
    assert np.allclose(fit_channels(disp, clip), row)
    with pytest.raises(AxisFrameError, match=r"frame has 100 values; template .*takes 180"):
        fit_channels(np.zeros(100), clip)


@pytest.mark.parametrize(
    "path,mirror",
    [
        (SAMPLE, False),
        (SAMPLE, True),
        (STREAMER, False),
        (SHARED / "mixamo_rig_fingers_freebvh.bvh", False),
        (SHARED / "mocapbank_test_nofingers.bvh", False),
    ],
)
def test_live_converter_matches_the_replay_source_frame_by_frame(path: Path, mirror: bool) -> None:
    clip = load_bvh(path)
    src, conv = BvhReplaySource(clip, mirror=mirror), FrameConverter(clip, mirror=mirror)
    for k in range(0, clip.n_frames, max(1, clip.n_frames // 200)):
        a, b = src.frame(k), conv.convert(clip.values[k], a_t := k * clip.frame_time)
        assert b.t == a_t
        for x, y in [
            (a.right_hand.position, b.right_hand.position),
            (a.right_hand.rotation, b.right_hand.rotation),
            (a.left_hand.position, b.left_hand.position),
            (a.left_hand.rotation, b.left_hand.rotation),
            (a.head_rotation, b.head_rotation),
        ]:
            assert np.abs(x - y).max() < 1e-9
        if a.right_flexion is None:
            assert b.right_flexion is None
        else:
            assert np.allclose(a.right_flexion, b.right_flexion, atol=1e-9, equal_nan=True)
            assert np.allclose(a.left_flexion, b.left_flexion, atol=1e-9, equal_nan=True)


def wait_for(cond, timeout: float = 120.0) -> None:
    t_end = time.monotonic() + timeout
    while not cond():
        assert time.monotonic() < t_end, "condition not reached in time"
        time.sleep(0.01)


def test_live_source_over_a_real_socket_counts_bad_frames_and_goes_stale_when_dropped() -> None:
    ref = BvhReplaySource(SAMPLE).frame(59)
    server = AxisServer(SAMPLE, frames=60, garbage_every=20)
    src = AxisLiveSource("127.0.0.1", server.port, SAMPLE, stale_s=1.0).start()
    try:
        wait_for(lambda: server.done.is_set() and src.frames + src.superseded + src.invalid_frames >= 63)
        st = src.status()
        assert st.state == "connected" and st.frames + src.superseded == 60 and st.invalid_frames == 3
        f = src.latest()
        assert f is not None and np.allclose(f.right_hand.position, ref.right_hand.position, atol=1e-5)
        server.release.set()  # the suit's software goes away
        wait_for(lambda: src.status().state != "connected")
        wait_for(lambda: src.latest() is None)  # stale: the controller will hold the robot
        assert src.status().reconnects >= 1 or src.status().state == "connecting"
    finally:
        server.release.set()
        src.stop()
    assert src.status().state == "stopped"


def test_live_source_reports_a_refused_connection() -> None:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]  # bound, not listening: connections are refused
        src = AxisLiveSource("127.0.0.1", port, SAMPLE, retry_s=0.05).start()
        try:
            wait_for(lambda: src.status().last_error is not None)
            st = src.status()
            assert st.state in ("disconnected", "connecting") and st.frames == 0
            assert f"127.0.0.1:{port}" in st.last_error
            assert src.latest() is None
        finally:
            src.stop()
