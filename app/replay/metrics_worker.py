"""Replay report metrics computed beside the loop, in a second process.

The report's forward kinematics, drift latches and trace CSV cost about a fifth
of a replay tick; they only *observe* the loop, so the loop packs each tick into
preallocated arrays (a few µs) and ships them in batches over a pipe to a worker
that runs :class:`~app.replay.metrics.ReplayMetrics`. On a 2-core machine that overlaps
the two and lifts the closed-loop real-time factor (issue 2 asks for ≥ 5). The
controller and physics are untouched: same ticks, same order, same numbers.

:class:`InlineMetrics` has the same ``record``/``finish`` interface and computes
in-process (``ReplayConfig.metrics_process = False``; debugging, profiling).
"""

from __future__ import annotations

import os
import subprocess
import sys
import traceback
from contextlib import nullcontext
from dataclasses import dataclass
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Protocol

import numpy as np

from app.replay.metrics import ReplayMetrics, TickInfo, open_trace
from robots import registry
from robots.description import FOOT_ORDER

#: Ticks per message (0.5 s of simulated time at 500 Hz).
BATCH = 250

_FINISHING, _EE_HALTED, _HAS_EE = 1, 2, 4
_STANCE_SHIFT = 3  # bits 3..6: FOOT_ORDER membership


class ReportMetrics(Protocol):
    def record(self, t: float, q_desc: np.ndarray, dq_joints: np.ndarray, info: TickInfo) -> None: ...

    def finish(self) -> dict: ...


@dataclass(frozen=True)
class MetricsSetup:
    """Everything the worker needs to build its ReplayMetrics (picklable)."""

    robot: str
    wbc: bool
    period_s: float
    trace: Path | None


class InlineMetrics:
    """ReplayMetrics in this process."""

    def __init__(self, setup: MetricsSetup) -> None:
        self._setup = setup
        self._trace_cm = open_trace(setup.trace) if setup.trace else nullcontext()
        trace = self._trace_cm.__enter__()
        self.metrics = ReplayMetrics(registry.get(setup.robot), setup.wbc, trace=trace)

    def record(self, t: float, q_desc: np.ndarray, dq_joints: np.ndarray, info: TickInfo) -> None:
        self.metrics.update(t, q_desc, dq_joints, self._setup.period_s, info)

    def finish(self) -> dict:
        self._trace_cm.__exit__(None, None, None)
        return self.metrics.summary()


class MetricsProcess:
    """ReplayMetrics in a worker process, fed in batches of :data:`BATCH` ticks.

    Raises:
        RuntimeError: the worker failed (its traceback is in the message).
    """

    def __init__(self, setup: MetricsSetup, nq: int, nj: int) -> None:
        # A plain subprocess on two pipes, not multiprocessing's spawn: spawn re-imports
        # the caller's __main__, which breaks any script without a __main__ guard.
        to_child_r, to_child_w = os.pipe()
        to_parent_r, to_parent_w = os.pipe()
        root = str(Path(__file__).resolve().parents[2])
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [root, os.environ.get("PYTHONPATH")])))
        self._proc = subprocess.Popen(
            [sys.executable, "-m", "app.replay.metrics_worker", str(to_child_r), str(to_parent_w)],
            pass_fds=(to_child_r, to_parent_w),
            env=env,
        )
        os.close(to_child_r)
        os.close(to_parent_w)
        self._conn = Connection(to_child_w, readable=False)
        self._reply = Connection(to_parent_r, writable=False)
        self._conn.send(setup)
        self._t = np.empty(BATCH)
        self._q = np.empty((BATCH, nq))
        self._dq = np.empty((BATCH, nj))
        self._ee = np.empty((BATCH, 3))
        self._flags = np.empty(BATCH, dtype=np.int32)
        self._sid = np.empty(BATCH, dtype=np.int32)
        self._tick = np.empty(BATCH)
        self._qp = np.empty(BATCH)
        self._n = 0
        self._names: dict[str, int] = {}
        self._new_names: list[str] = []
        self._stance_bits: dict[tuple[str, ...], int] = {}
        self._expect("ready")

    def _expect(self, what: str) -> object:
        try:
            kind, payload = self._reply.recv()
        except EOFError:
            raise RuntimeError("replay metrics worker exited without a reply") from None
        if kind == "error":
            raise RuntimeError(f"replay metrics worker failed:\n{payload}")
        assert kind == what, (kind, what)
        return payload

    def record(self, t: float, q_desc: np.ndarray, dq_joints: np.ndarray, info: TickInfo) -> None:
        i = self._n
        self._t[i] = t
        self._q[i] = q_desc
        self._dq[i] = dq_joints
        sid = self._names.get(info.strategy)
        if sid is None:
            sid = self._names[info.strategy] = len(self._names)
            self._new_names.append(info.strategy)
        self._sid[i] = sid
        bits = self._stance_bits.get(info.stance)
        if bits is None:
            bits = sum(1 << (_STANCE_SHIFT + j) for j, k in enumerate(FOOT_ORDER) if k in info.stance)
            self._stance_bits[info.stance] = bits
        flags = bits | (_FINISHING if info.finishing else 0) | (_EE_HALTED if info.ee_halted else 0)
        if info.ee_target is not None:
            self._ee[i] = info.ee_target
            flags |= _HAS_EE
        self._flags[i] = flags
        self._tick[i] = info.tick_us
        self._qp[i] = info.qp_us
        self._n = i + 1
        if self._n == BATCH:
            self._flush()

    def _flush(self) -> None:
        n = self._n
        if n == 0:
            return
        arrays = (self._t, self._q, self._dq, self._ee, self._flags, self._sid, self._tick, self._qp)
        self._conn.send(("batch", (self._new_names, *(a[:n] for a in arrays))))
        self._new_names = []
        self._n = 0

    def finish(self) -> dict:
        self._flush()
        self._conn.send(("end", None))
        summary = self._expect("summary")
        self._proc.wait(timeout=10.0)
        self._conn.close()
        self._reply.close()
        assert isinstance(summary, dict)
        return summary

    def close(self) -> None:
        """Stop the worker without a summary (the loop failed)."""
        if self._proc.poll() is None:
            self._proc.kill()
            self._proc.wait(timeout=5.0)
        self._conn.close()
        self._reply.close()


def _worker(conn: Connection, reply: Connection) -> None:
    try:
        setup = conn.recv()
        inline = InlineMetrics(setup)
        reply.send(("ready", None))
        names: list[str] = []
        stance_of: dict[int, tuple[str, ...]] = {}
        while True:
            kind, payload = conn.recv()
            if kind == "end":
                reply.send(("summary", inline.finish()))
                return
            new_names, t, q, dq, ee, flags, sid, tick, qp = payload
            names.extend(new_names)
            for i in range(len(t)):
                fl = int(flags[i])
                sb = fl >> _STANCE_SHIFT
                stance = stance_of.get(sb)
                if stance is None:
                    stance = stance_of[sb] = tuple(k for j, k in enumerate(FOOT_ORDER) if sb >> j & 1)
                info = TickInfo(
                    strategy=names[int(sid[i])],
                    finishing=bool(fl & _FINISHING),
                    ee_target=ee[i] if fl & _HAS_EE else None,
                    stance=stance,
                    ee_halted=bool(fl & _EE_HALTED),
                    tick_us=float(tick[i]),
                    qp_us=float(qp[i]),
                )
                inline.record(float(t[i]), q[i], dq[i], info)
    except EOFError:  # the parent went away: nothing to report to
        return
    except Exception:
        reply.send(("error", traceback.format_exc()))


if __name__ == "__main__":
    _worker(Connection(int(sys.argv[1]), writable=False), Connection(int(sys.argv[2]), readable=False))
