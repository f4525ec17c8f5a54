"""Live mocap input: socket-to-frame latency, record parse throughput, One-Euro lag.

    python bench/mocap_latency.py [--seconds 3] [--json out/bench_mocap_latency.json]

1. **Socket-to-frame latency** at 120 Hz and 1000 Hz input, UDP and TCP, binary records of
   the 59-joint skeleton with displacement (1480 bytes, the shared axis-streamer file): a
   sender *process* sends each record at its time and notes ``time.monotonic()`` just
   before the send; the receiver (:class:`AxisLiveSource`, its own thread) notes the time
   its converted frame is handed over (``row_sink``). CLOCK_MONOTONIC is one clock for
   both processes. Reference in the same run: a bare socket ``recv`` loop (no splitting,
   fitting or conversion) on the same stream.
2. **Parse throughput** of one 59-joint frame (354 values): splitter + channel fit, string
   and binary, and with the conversion to an operator frame; target ≥ 20k frames/s for the
   parse. Reference: ``np.frombuffer`` / ``np.array(text.split())`` of the same bytes.
3. **One-Euro lag** of the hand pose at 120 Hz with the default parameters
   (min_cutoff 1 Hz, beta 0.5): steady lag behind a 0.5 m/s and a 0.05 m/s ramp, 90 % rise
   time of a 5 cm step, jitter left of 2 mm noise, and the filter's cost per frame.

Medians and p99; these machines are noisy (±40 %).
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import socket
import sys
import threading
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from lta_control.types import HandPose, OperatorFrame
from mocap_adapters.axis_broadcaster import binary_record, string_record
from mocap_adapters.axis_stream import AxisFrameSplitter, AxisLiveSource, fit_channels
from mocap_adapters.bvh import load_bvh
from mocap_adapters.frame_converter import FrameConverter
from mocap_adapters.one_euro import OneEuroConfig, PoseFilter

REPO = Path(__file__).resolve().parents[1]
STREAMER = REPO.parent / "shared" / "mocap" / "pn_axisneuron_fullbody_displacement_2frames_axis-streamer.bvh"


def _stats(us: np.ndarray) -> dict[str, float]:
    return {"median_us": float(np.median(us)), "p99_us": float(np.percentile(us, 99)), "n": int(us.size)}


# ------------------------------------------------------------------ 1. latency
def _sender(transport: str, port: int, records: list[bytes], rate: float, out) -> None:
    """Child process: send each record at t0 + k / rate, note the time just before each send."""
    if transport == "udp":
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)

        def send(b: bytes) -> None:
            sock.sendto(b, ("127.0.0.1", port))
    else:
        server = socket.create_server(("127.0.0.1", port))
        sock, _ = server.accept()
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        send = sock.sendall
    times = np.empty(len(records))
    t0 = time.monotonic() + 0.2
    for k, rec in enumerate(records):
        while (d := t0 + k / rate - time.monotonic()) > 0:
            time.sleep(min(d, 0.0005) if d > 0.002 else 0)
        times[k] = time.monotonic()
        send(rec)
    out.put(times.tolist())
    time.sleep(0.3)
    sock.close()


def _free_port(kind: int) -> int:
    with socket.socket(socket.AF_INET, kind) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _latency(clip, transport: str, rate: float, seconds: float, bare: bool) -> dict:
    n = int(rate * seconds)
    disp = clip.n_channels == 6 * len(clip.joints)
    records = [binary_record(clip.values[k % clip.n_frames], k, disp) for k in range(n)]
    port = _free_port(socket.SOCK_DGRAM if transport == "udp" else socket.SOCK_STREAM)
    got: list[float] = []
    ctx = mp.get_context("spawn")
    q = ctx.Queue()
    if bare:  # reference: the socket alone
        stop = threading.Event()
        if transport == "udp":
            rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            rx.bind(("127.0.0.1", port))
        proc = ctx.Process(target=_sender, args=(transport, port, records, rate, q))
        proc.start()
        if transport == "tcp":
            deadline = time.monotonic() + 10
            while True:
                try:
                    rx = socket.create_connection(("127.0.0.1", port), timeout=1)
                    break
                except OSError:
                    if time.monotonic() > deadline:
                        raise
                    time.sleep(0.01)
        rx.settimeout(0.5)
        size, buf = len(records[0]), 0

        def loop() -> None:
            nonlocal buf
            while not stop.is_set() and len(got) < n:
                try:
                    data = rx.recv(65536)
                except TimeoutError:
                    continue
                t = time.monotonic()
                buf += len(data)
                while buf >= size:  # whole records received (TCP may coalesce)
                    buf -= size
                    got.append(t)

        th = threading.Thread(target=loop, daemon=True)
        th.start()
        sent = q.get(timeout=seconds + 30)
        th.join(5)
        stop.set()
        rx.close()
    else:
        src = AxisLiveSource("127.0.0.1", port, clip, transport="udp") if transport == "udp" else None
        proc = ctx.Process(target=_sender, args=(transport, port, records, rate, q))
        proc.start()
        if src is None:
            time.sleep(0.1)  # the child's server is listening by then; the client retries anyway
            src = AxisLiveSource("127.0.0.1", port, clip, retry_s=0.02)
        # the time each record's row is handed over; a superseded one (frame None: a newer
        # record came in the same read, only that one is converted) counts at that time too
        src.row_sink = lambda row, frame: got.append(time.monotonic())
        src.start()
        sent = q.get(timeout=seconds + 30)
        deadline = time.monotonic() + 5
        while len(got) < n and time.monotonic() < deadline:
            time.sleep(0.01)
        src.stop()
    proc.join(5)
    m = min(len(got), len(sent))
    lat = (np.array(got[:m]) - np.array(sent[:m])) * 1e6
    extra = {} if bare else {"converted": src.frames, "superseded": src.superseded}
    return {**_stats(lat), "sent": len(sent), "received": len(got), **extra}


# ------------------------------------------------------------------ 2. parse
def _throughput(fn, reps: int) -> float:
    fn()
    t0 = time.perf_counter()
    for _ in range(reps):
        fn()
    return reps / (time.perf_counter() - t0)


def _parse(clip, reps: int) -> dict:
    row = clip.values[0]
    conv = FrameConverter(clip)
    out = {}
    for fmt, rec in (("string", string_record(row)), ("binary", binary_record(row, 0, True))):
        sp = AxisFrameSplitter()

        def parse(sp=sp, rec=rec) -> np.ndarray:
            return fit_channels(sp.feed(rec)[0].values, clip)

        def parse_convert(parse=parse) -> OperatorFrame:
            return conv.convert(parse(), 0.0)

        if fmt == "binary":

            def ref(rec=rec) -> np.ndarray:
                return np.frombuffer(rec[64:], dtype="<f4").astype(float)
        else:

            def ref(rec=rec) -> np.ndarray:
                return np.array(rec[:-3].split()[2:], dtype=float)

        out[fmt] = {
            "parse_frames_per_s": _throughput(parse, reps),
            "parse_and_convert_frames_per_s": _throughput(parse_convert, max(1, reps // 10)),
            "reference_frames_per_s": _throughput(ref, reps),
        }
    return out


# ------------------------------------------------------------------ 3. One-Euro
def _one_euro() -> dict:
    rate, cfg = 120.0, OneEuroConfig()

    def run(p: np.ndarray) -> np.ndarray:
        f = PoseFilter(cfg)
        return np.array(
            [
                f(OperatorFrame(k / rate, HandPose(x, np.eye(3)), None)).right_hand.position
                for k, x in enumerate(p)
            ]
        )

    t = np.arange(int(3 * rate)) / rate
    zeros = np.zeros_like(t)
    lags = {}
    for v in (0.5, 0.05):
        p = np.stack([v * t, zeros, zeros], 1)
        lags[f"ramp_{v:g}_m_per_s_lag_ms"] = float((p[-1, 0] - run(p)[-1, 0]) / v * 1e3)
    step = np.stack([np.where(t >= 0.5, 0.05, 0.0), zeros, zeros], 1)
    fs = run(step)[:, 0]
    k90 = int(np.argmax(fs >= 0.9 * 0.05))
    rng = np.random.default_rng(0)
    noisy = rng.normal(0.0, 0.002, (len(t), 3))
    fn = run(noisy)
    f = PoseFilter(cfg)
    frames = [OperatorFrame(k / rate, HandPose(x, np.eye(3)), None) for k, x in enumerate(noisy)]
    t0 = time.perf_counter()
    for fr in frames:
        f(fr)
    cost = (time.perf_counter() - t0) / len(frames) * 1e6
    return {
        "min_cutoff_hz": cfg.min_cutoff_hz,
        "beta": cfg.beta,
        **lags,
        "step_5cm_rise_90pct_ms": float((t[k90] - 0.5) * 1e3),
        "jitter_2mm_left_mm": float(fn[int(rate) :].std(axis=0).mean() * 1e3),
        "cost_per_frame_us": cost,
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=3.0, help="stream length per latency case")
    ap.add_argument("--reps", type=int, default=20000, help="parse repetitions")
    ap.add_argument("--json", type=Path, help="write the figures here")
    args = ap.parse_args(argv)
    clip = load_bvh(STREAMER)
    report: dict = {"latency": {}, "parse": _parse(clip, args.reps), "one_euro": _one_euro()}
    for transport in ("udp", "tcp"):
        for rate in (120.0, 1000.0):
            key = f"{transport}_{rate:g}hz"
            report["latency"][key] = {
                "frame": _latency(clip, transport, rate, args.seconds, bare=False),
                "reference_bare_socket": _latency(clip, transport, rate, args.seconds, bare=True),
            }
            print(key, json.dumps(report["latency"][key]), flush=True)
    print(json.dumps(report, indent=2))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(report, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
