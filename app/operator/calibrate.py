"""``lta-console calibrate``: record an operator's open hands and fists, write the calibration TOML.

From a file (``--mocap replay:FILE.bvh``) the windows ``--open A:B`` and ``--fist C:D``
are seconds of the clip where both hands are open and where both are fists. Live
(``--mocap axis:HOST:PORT``, the Axis TCP broadcast) the operator is prompted: "open
both hands", then "make two fists", ``PROMPT_S`` each; the first ``SETTLE_S`` of each
prompt is not used (the operator is still moving). The maths is
:func:`app.operator.calibration.derive_calibration`.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from app.operator.calibration import (
    PROMPT_S,
    SETTLE_S,
    CalibrationError,
    OperatorCalibration,
    derive_calibration,
    save_calibration,
    window_rows,
)
from lta_control.types import DIGITS
from mocap_adapters.bvh import BvhError, load_bvh

#: A window whose flexion varies more than this (std) was probably not a held posture.
NOISY_STD = 0.1

__all__ = ["PROMPT_S", "calibrate_file", "calibrate_live", "parse_window", "summary"]


def parse_window(text: str, what: str) -> tuple[float, float]:
    """``"A:B"`` (seconds) -> (A, B); CalibrationError names the flag."""
    a, sep, b = text.partition(":")
    try:
        if not sep:
            raise ValueError
        return float(a), float(b)
    except ValueError:
        raise CalibrationError(f"--{what} {text!r}: expected A:B in seconds, e.g. 0.5:2.5") from None


def calibrate_file(
    path: Path, open_s: tuple[float, float], fist_s: tuple[float, float]
) -> OperatorCalibration:
    try:
        clip = load_bvh(path)
    except (BvhError, OSError) as exc:
        raise CalibrationError(str(exc)) from exc
    return derive_calibration(
        clip,
        window_rows(clip, open_s, "open"),
        window_rows(clip, fist_s, "fist"),
        source=f"replay:{path}",
        open_s=open_s,
        fist_s=fist_s,
    )


def calibrate_live(
    host: str,
    port: int,
    template: Path,
    say: Callable[[str], None] = print,
    prompt_s: float = PROMPT_S,
    settle_s: float = SETTLE_S,
    transport: str = "tcp",
    clock: Callable[[], float] = time.monotonic,
    sleep: Callable[[float], None] = time.sleep,
) -> OperatorCalibration:
    """Prompt the operator over a live Axis stream (TCP client, or UDP bound to host:port)
    and derive the calibration. ``clock`` stamps each row on arrival and starts each prompt,
    ``sleep`` lasts the prompt (s; the monotonic clock and a real sleep unless a test
    drives its own); the wait for the stream's first frame is in real time."""
    from mocap_adapters.axis_stream import AxisLiveSource

    clip = load_bvh(template)
    src = AxisLiveSource(host, port, clip, transport=transport)
    lock = threading.Lock()
    rows: list[tuple[float, np.ndarray]] = []

    def sink(row: np.ndarray, _frame: object) -> None:
        with lock:
            rows.append((clock(), row.copy()))

    src.row_sink = sink
    src.start()
    try:
        deadline = time.monotonic() + 5.0
        while src.frames == 0:
            if time.monotonic() > deadline:
                raise CalibrationError(f"axis:{host}:{port}: no frame within 5 s ({src.status().last_error})")
            time.sleep(0.05)
        spans = {}
        for what, prompt in (("open", "open both hands"), ("fist", "make two fists")):
            say(f"calibrate: {prompt} ({prompt_s:g} s)")
            t0 = clock()
            sleep(prompt_s)
            spans[what] = (t0 + settle_s, t0 + prompt_s)
    finally:
        src.stop()
    with lock:
        got = list(rows)
    pick = {w: np.array([r for t, r in got if a <= t <= b]) for w, (a, b) in spans.items()}
    return derive_calibration(
        clip,
        pick["open"].reshape(-1, clip.n_channels),
        pick["fist"].reshape(-1, clip.n_channels),
        source=f"axis:{host}:{port}",
        open_s=(settle_s, prompt_s),
        fist_s=(prompt_s + settle_s, 2 * prompt_s),
    )


def summary(cal: OperatorCalibration) -> str:
    """Per hand and digit: open/fist flexion of the samples and the thresholds."""
    lines = [f"calibration from {cal.source}"]
    spread = max(
        float(np.nanmax(np.maximum(cal.open_flexion[s][:, 1], cal.fist_flexion[s][:, 1])))
        for s in cal.close_above
    )
    if spread > NOISY_STD:
        lines.append(
            f"  WARNING: a window is not still (flexion std up to {spread:.2f}); the hysteresis was "
            "widened to cover it. If the hands moved in it, choose windows inside the held postures."
        )
    for side in ("left", "right"):
        if side not in cal.close_above:
            continue
        for d, name in enumerate(DIGITS):
            o, f = cal.open_flexion[side][d], cal.fist_flexion[side][d]
            lines.append(
                f"  {side:5s} {name:6s} open {o[0]:+.2f}±{o[1]:.2f}  fist {f[0]:+.2f}±{f[1]:.2f}  "
                f"opens below {cal.open_below[side][d]:.2f}, closes above {cal.close_above[side][d]:.2f}"
            )
    return "\n".join(lines)


def run(
    mocap: str, open_w: str | None, fist_w: str | None, out: Path, template: Path | None
) -> OperatorCalibration:
    """The command's body; raises CalibrationError with a message for the operator."""
    if mocap.startswith("replay:"):
        if open_w is None or fist_w is None:
            raise CalibrationError(
                "--mocap replay:FILE needs --open A:B and --fist C:D (seconds of the clip)"
            )
        cal = calibrate_file(
            Path(mocap[len("replay:") :]), parse_window(open_w, "open"), parse_window(fist_w, "fist")
        )
    elif mocap.startswith(("axis:", "axis-udp:")):
        udp = mocap.startswith("axis-udp:")
        host, sep, port = mocap.split(":", 1)[1].rpartition(":")
        if udp and not sep:
            host, sep = "127.0.0.1", ":"
        if not sep or not host or not port.isdigit():
            raise CalibrationError(f"--mocap axis:HOST:PORT | axis-udp:[HOST:]PORT: cannot read {mocap!r}")
        from app.operator.inputs import DEFAULT_LIVE_TEMPLATE

        tr = "udp" if udp else "tcp"
        cal = calibrate_live(host, int(port), template or DEFAULT_LIVE_TEMPLATE, transport=tr)
    else:
        raise CalibrationError(
            f"--mocap must be replay:FILE.bvh, axis:HOST:PORT or axis-udp:[HOST:]PORT, got {mocap!r}"
        )
    save_calibration(cal, out)
    return cal
