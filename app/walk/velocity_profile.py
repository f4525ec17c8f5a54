"""Velocity-command profiles for ``lta-console walk --profile``.

Two forms:

* ``ramp:VMAX:ACC`` — stand ``lead_s``, accelerate forward at ACC (m/s²) to VMAX
  (m/s), hold, decelerate at ACC to rest ``tail_s`` before the end of the run.
* a CSV file with a header ``t,vx,vy,wz`` (s, m/s, m/s, rad/s; body-yaw frame) and
  optional ``gait`` column; rows in increasing t. Velocities are interpolated
  linearly between rows and held after the last one; ``gait`` holds from its row on.
  ``#`` starts a comment line.

Errors name the file and line (or the bad spec) in a :class:`ProfileError`.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lta_control.errors import LtaError
from lta_control.gait.gait_table import Gait

_GAITS = frozenset(g.value for g in Gait)


class ProfileError(LtaError, ValueError):
    """The profile spec or file is malformed (message names the spec, or file:line)."""


@dataclass(frozen=True)
class ProfileSample:
    vx: float
    vy: float
    wz: float
    gait: str | None  # None: the run's --gait


class VelocityProfile:
    """Piecewise-linear U_cmd(t) (without Γ unless the file gives one)."""

    def __init__(self, t: np.ndarray, v: np.ndarray, gaits: list[str | None], description: str) -> None:
        self.t = t
        self.v = v  # (n, 3)
        self.gaits = gaits
        self.description = description

    def at(self, t: float) -> ProfileSample:
        i = int(np.searchsorted(self.t, t, side="right")) - 1
        if i < 0:
            return ProfileSample(*self.v[0], self.gaits[0])
        if i >= len(self.t) - 1:
            return ProfileSample(*self.v[-1], self.gaits[-1])
        t0, t1 = self.t[i], self.t[i + 1]
        a = (t - t0) / (t1 - t0) if t1 > t0 else 1.0
        vx, vy, wz = self.v[i] + a * (self.v[i + 1] - self.v[i])
        return ProfileSample(float(vx), float(vy), float(wz), self.gaits[i])

    @property
    def peak_speed(self) -> float:
        return float(np.max(np.hypot(self.v[:, 0], self.v[:, 1])))


def ramp(
    vmax: float, acc: float, duration_s: float, lead_s: float = 1.0, tail_s: float = 1.5
) -> VelocityProfile:
    """Forward ramp up to ``vmax`` and back to rest ``tail_s`` before ``duration_s``."""
    spec = f"ramp:{vmax}:{acc}"
    if vmax < 0.0 or acc <= 0.0:
        raise ProfileError(f"{spec}: need VMAX >= 0 and ACC > 0")
    t_acc = vmax / acc
    hold = duration_s - lead_s - tail_s - 2.0 * t_acc
    if hold < 0.0:
        need = lead_s + tail_s + 2.0 * t_acc
        raise ProfileError(
            f"{spec}: needs --duration >= {need:.2f} s to reach VMAX and stop, got {duration_s}"
        )
    t = np.array([0.0, lead_s, lead_s + t_acc, lead_s + t_acc + hold, lead_s + 2 * t_acc + hold, duration_s])
    v = np.zeros((6, 3))
    v[2:4, 0] = vmax
    return VelocityProfile(t, v, [None] * 6, spec)


def parse(spec: str, duration_s: float) -> VelocityProfile:
    """``ramp:VMAX:ACC`` or a CSV path (see module docstring)."""
    if spec.startswith("ramp:"):
        parts = spec.split(":")
        if len(parts) != 3:
            raise ProfileError(f"{spec}: expected ramp:VMAX:ACC (m/s, m/s²), e.g. ramp:0.6:0.2")
        try:
            vmax, acc = float(parts[1]), float(parts[2])
        except ValueError as exc:
            raise ProfileError(f"{spec}: VMAX and ACC must be numbers ({exc})") from None
        return ramp(vmax, acc, duration_s)
    return load_csv(Path(spec))


def load_csv(path: Path) -> VelocityProfile:
    try:
        text = path.read_text()
    except OSError as exc:
        raise ProfileError(f"{path}: {exc.strerror or exc}") from None
    lines = [
        (n, ln) for n, ln in enumerate(text.splitlines(), 1) if ln.strip() and not ln.lstrip().startswith("#")
    ]
    if not lines:
        raise ProfileError(f"{path}: empty profile (expected a header t,vx,vy,wz[,gait])")
    rows = list(csv.reader([ln for _, ln in lines]))
    header = [h.strip() for h in rows[0]]
    need = ["t", "vx", "vy", "wz"]
    if header[:4] != need or len(header) > 5 or (len(header) == 5 and header[4] != "gait"):
        raise ProfileError(f"{path}:{lines[0][0]}: header must be t,vx,vy,wz[,gait], got {','.join(header)}")
    ts: list[float] = []
    vs: list[list[float]] = []
    gaits: list[str | None] = []
    for (lineno, _), row in zip(lines[1:], rows[1:], strict=True):
        if len(row) != len(header):
            raise ProfileError(f"{path}:{lineno}: expected {len(header)} fields, got {len(row)}")
        try:
            vals = [float(x) for x in row[:4]]
        except ValueError as exc:
            raise ProfileError(f"{path}:{lineno}: {exc}") from None
        if not all(np.isfinite(vals)):
            raise ProfileError(f"{path}:{lineno}: non-finite value")
        if ts and vals[0] <= ts[-1]:
            raise ProfileError(f"{path}:{lineno}: t must increase (t={vals[0]} after {ts[-1]})")
        ts.append(vals[0])
        vs.append(vals[1:])
        g = row[4].strip() if len(header) == 5 and row[4].strip() else None
        if g is not None and g not in _GAITS:
            raise ProfileError(
                f"{path}:{lineno}: gait {g!r}: choose one of {', '.join(sorted(_GAITS))} "
                "(the static crawl is its own controller: use --gait crawl)"
            )
        gaits.append(g)
    if not ts:
        raise ProfileError(f"{path}: no rows after the header")
    for i in range(1, len(gaits)):
        if gaits[i] is None:
            gaits[i] = gaits[i - 1]
    return VelocityProfile(np.array(ts), np.array(vs), gaits, str(path))
