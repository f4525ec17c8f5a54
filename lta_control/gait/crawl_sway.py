"""The static crawl's CoM sway: over the coming legs, the smallest deviation from the
commanded path that keeps the CoM ``margin`` inside every support polygon.

A crawl with one foot up at a time has no stability margin where the CoM must cross a
diagonal of the stance (between the two legs of one side and the next side's), unless it
sways sideways or waits. Planned leg by leg, the sway needed comes in bursts; planned over
a whole cycle it is a few centimetres spread over the cycle. One small QP (daqp) per leg:
offsets δ_k (world x, y, m) of the CoM from the path ``p(t) = p0 + v t`` at sample times,
minimising the velocity deviation ``Σ h |δ̇|²`` (plus a little acceleration and offset),
subject to ``N (p(t_k) + δ_k) ≤ d - margin`` for the support polygon of each sample. Frames:
world, metres, seconds from the leg's start.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import daqp
import numpy as np

from lta_control.wbc.support_polygon import support_halfplanes


@dataclass(frozen=True)
class SwayPhase:
    """One span of the plan: its duration (s) and the support feet (k, 2) during it."""

    duration: float
    support_xy: np.ndarray
    lift_off: bool = False  # a swing: its first sample must already be inside it


@dataclass(frozen=True)
class SwayPlan:
    """Offsets of the CoM from the path at times ``t`` (s from the plan's start, t[0] = 0)."""

    t: np.ndarray  # (n + 1,)
    offset: np.ndarray  # (n + 1, 2), m

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """(offset (2,) m, its rate (2,) m/s) at time t; held after the last sample."""
        ts = self.t
        if t >= ts[-1]:
            return self.offset[-1].copy(), np.zeros(2)
        i = max(int(np.searchsorted(ts, t, side="right")) - 1, 0)
        h = ts[i + 1] - ts[i]
        a = (t - ts[i]) / h
        rate = (self.offset[i + 1] - self.offset[i]) / h
        return self.offset[i] + a * (self.offset[i + 1] - self.offset[i]), rate


def plan_sway(
    phases: list[SwayPhase],
    path0: np.ndarray,
    v: np.ndarray,
    offset0: np.ndarray,
    rate0: np.ndarray,
    margin: float,
    sample_s: float = 0.05,
    acc_weight: float = 1e-3,
    offset_weight: float = 1.0,
) -> SwayPlan | None:
    """The sway over ``phases`` from the CoM at ``path0 + offset0`` moving at ``v + rate0``.

    None when no sway keeps the margin (the caller falls back to a slower plan).
    """
    times = [0.0]
    rows_N: list[np.ndarray] = []
    rows_d: list[float] = []
    rows_k: list[int] = []
    t = 0.0
    for ph in phases:
        n = max(1, math.ceil(ph.duration / sample_s - 1e-9))
        N, d = support_halfplanes(ph.support_xy, margin)
        for j in range(1, n + 1):
            t_k = t + ph.duration * j / n
            times.append(t_k)
            k = len(times) - 1
            for i in range(len(d)):
                rows_N.append(N[i])
                rows_d.append(float(d[i]))
                rows_k.append(k)
        if ph.lift_off:  # the lift-off instant belongs to the swing as well
            k0 = len(times) - 1 - n
            if k0 >= 1:
                for i in range(len(d)):
                    rows_N.append(N[i])
                    rows_d.append(float(d[i]))
                    rows_k.append(k0)
        t += ph.duration
    ts = np.array(times)
    n = len(ts) - 1
    h = np.diff(ts)
    # Least squares in x = (δ_1 .. δ_n), δ_0 fixed: velocity rows, acceleration rows, offset rows.
    m_rows = 2 * n + 2 * n + 2 * n
    M = np.zeros((m_rows, 2 * n))
    c = np.zeros(m_rows)
    r = 0
    o0 = np.asarray(offset0, dtype=float)
    for k in range(n):  # u_k = (δ_{k+1} - δ_k) / h_k
        w = math.sqrt(h[k])
        for a in range(2):
            M[r, 2 * k + a] = w / h[k]
            if k > 0:
                M[r, 2 * (k - 1) + a] = -w / h[k]
            else:
                c[r] = w * o0[a] / h[k]
            r += 1
    wa = math.sqrt(acc_weight)
    rate = np.asarray(rate0, dtype=float)
    for k in range(n):  # (u_k - u_{k-1}) / h_k, u_{-1} = rate0
        for a in range(2):
            s = wa / h[k]
            M[r, 2 * k + a] += s / h[k]
            if k > 0:
                M[r, 2 * (k - 1) + a] -= s / h[k] + s / h[k - 1]
                if k > 1:
                    M[r, 2 * (k - 2) + a] += s / h[k - 1]
                else:
                    c[r] -= s * o0[a] / h[k - 1]
                c[r] += 0.0
            else:
                c[r] = s * (o0[a] / h[k] + rate[a])
            r += 1
    wo = math.sqrt(offset_weight)
    for k in range(n):
        for a in range(2):
            M[r, 2 * k + a] = wo * math.sqrt(h[k])
            r += 1
    H = M.T @ M + 1e-9 * np.eye(2 * n)
    f = -M.T @ c
    p = np.asarray(path0, dtype=float)
    vv = np.asarray(v, dtype=float)
    A = np.zeros((len(rows_k), 2 * n))
    ub = np.zeros(len(rows_k))
    for i, (nrm, d, k) in enumerate(zip(rows_N, rows_d, rows_k, strict=True)):
        A[i, 2 * (k - 1) : 2 * k] = nrm
        ub[i] = d - float(nrm @ (p + vv * ts[k]))
    lb = np.full_like(ub, -1e30)
    x, _, flag, _ = daqp.solve(H, f, A, ub, lb, np.zeros(len(ub), dtype=np.int32))
    if flag < 1:
        return None
    offsets = np.vstack([o0, np.asarray(x).reshape(n, 2)])
    return SwayPlan(ts, offsets)
