"""Per-operator calibration (issue 12): ``lta-console calibrate`` and ``replay --calibration``.

Operators are synthesised on the real Perception Neuron legacy hierarchy (a shared
recording's HIERARCHY), their fingers moving between postures like the measured
ones (``tests/pn_postures.py``), not away from the rest pose.
"""

from __future__ import annotations

import threading
from pathlib import Path

import numpy as np
import pytest
from pn_postures import PN_PART1, hierarchy_text, operator, pn_clip, session_rows
from serve_helpers import wait_until

from app import cli
from app.operator.calibration import CalibrationError, load_calibration, save_calibration
from app.replay.run import ReplayConfig, ReplayError, run_replay
from lta_control.teleop.hand_code import DigitDecoder
from mocap_adapters.bvh import load_bvh
from mocap_adapters.bvh_source import BvhReplaySource

FPS = 60.0
#: Every Table 3.1 row (TS3b as the project fills it), TS0 between them as an operator would.
ROWS = [
    ("TS1a", "00000", "11111"),
    ("TS1b", "00000", "00111"),
    ("TS1c", "00000", "01111"),
    ("TS2a", "11111", "01111"),
    ("TS2b", "11111", "00111"),
    ("TS3a", "01111", "00111"),
    ("TS3b", "00001", "00111"),
    ("TS3c", "00111", "00111"),
    ("TS3d", "00011", "00111"),
    ("TS4", "11111", "10110"),
    ("TS5", "11111", "11111"),
]
#: An operator whose thumb reaches only 45 % of the measured fist and whose fingers 70 %,
#: each angle offset by up to 6 deg: the defaults read their fist thumb as open.
WEAK = operator(thumb_reach=0.45, finger_reach=0.7, offset_deg=6.0, seed=5)


def write_clip(path: Path, rows: np.ndarray) -> Path:
    body = "\n".join(" ".join(f"{v:.4f}" for v in r) for r in rows)
    path.write_text(f"{hierarchy_text()}MOTION\nFrames: {len(rows)}\nFrame Time: {1 / FPS:.6f}\n{body}\n")
    return path


@pytest.fixture(scope="module")
def template():
    return load_bvh(PN_PART1)


@pytest.fixture(scope="module")
def calibrated(template, tmp_path_factory) -> tuple[Path, Path]:
    """(session clip, calibration TOML) of the WEAK operator, calibrated through the CLI."""
    d = tmp_path_factory.mktemp("cal")
    cal_rows = session_rows(template, [("00000", "00000", 1.5), ("11111", "11111", 1.5)], WEAK, FPS, seed=1)
    cal_clip = write_clip(d / "calib.bvh", cal_rows)
    out = d / "operator.toml"
    rc = cli.main(["calibrate", "--mocap", f"replay:{cal_clip}", "--open", "0.4:1.4", "--fist", "1.9:2.9",
                   "--out", str(out)])  # fmt: skip
    assert rc == 0 and out.is_file()
    segs = [("00000", "00000", 1.0)]
    for _, left, right in ROWS:
        segs += [(left, right, 1.2), ("00000", "00000", 0.8)]
    session = write_clip(d / "session.bvh", session_rows(template, segs, WEAK, FPS, seed=2))
    return session, out


def test_calibration_reads_the_operators_open_hand_as_0_and_fist_as_1(calibrated, template) -> None:
    _, toml = calibrated
    cal = load_calibration(toml)
    for side in ("left", "right"):
        assert np.all(np.abs(cal.open_flexion[side][:, 0]) < 0.05)
        assert np.all(np.abs(cal.fist_flexion[side][:, 0] - 1.0) < 0.05)
        bands = zip(cal.open_below[side], cal.close_above[side], strict=True)
        assert all(0.2 <= o < 0.5 < c <= 0.8 for o, c in bands)
    # a fresh operator frame in the fist posture: defaults miss the weak thumb, the calibration reads it
    rows = session_rows(template, [("11111", "11111", 0.2)], WEAK, FPS, noise_deg=0.0)
    clip = pn_clip(rows[-1:])
    default = BvhReplaySource(clip).frame(0).left_flexion
    calib = BvhReplaySource(clip, references=cal.references).frame(0).left_flexion
    assert default[0] < 0.5 and np.all(calib > 0.9)


def test_round_trip_of_the_toml(calibrated, tmp_path: Path) -> None:
    cal = load_calibration(calibrated[1])
    save_calibration(cal, tmp_path / "again.toml")
    again = load_calibration(tmp_path / "again.toml")
    assert again.close_above == cal.close_above and again.open_below == cal.open_below
    for side in ("left", "right"):
        for a, b in zip(cal.references[side].digits, again.references[side].digits, strict=True):
            np.testing.assert_array_equal(a.open_rotvec, b.open_rotvec)
            np.testing.assert_array_equal(a.closed_rotvec, b.closed_rotvec)


def test_replay_with_the_calibration_enters_every_table_3_1_strategy_in_order(calibrated) -> None:
    session, toml = calibrated
    report = run_replay(ReplayConfig(clip=session, calibration=toml, metrics_process=False, tail_s=0.5))
    expected = ["TS0"]
    for name, _, _ in ROWS:
        expected += [name, "TS0"]
    assert [s["name"] for s in report["strategies"]] == expected
    assert report["calibration"] == str(toml)
    # the defaults cannot read this operator's thumb: their TS2a (left fist) never decodes
    src = BvhReplaySource(session)
    dec = DigitDecoder()
    codes = {"".join(map(str, dec.update(src.frame(k).left_flexion))) for k in range(src.frames)}
    assert "11111" not in codes


def test_a_digit_that_does_not_move_is_refused_naming_it(template, tmp_path: Path) -> None:
    rows = session_rows(template, [("00000", "00000", 1.0), ("10111", "11111", 1.0)], None, FPS)
    clip = write_clip(tmp_path / "lazy.bvh", rows)
    rc = cli.main(["calibrate", "--mocap", f"replay:{clip}", "--open", "0.2:0.9", "--fist", "1.3:1.9",
                   "--out", str(tmp_path / "x.toml")])  # fmt: skip
    assert rc == 2 and not (tmp_path / "x.toml").exists()
    with pytest.raises(CalibrationError, match="left index moves only"):
        from app.operator.calibrate import calibrate_file

        calibrate_file(clip, (0.2, 0.9), (1.3, 1.9))


def test_bad_windows_and_bad_files_name_the_problem(calibrated, tmp_path: Path) -> None:
    session, toml = calibrated
    from app.operator.calibrate import calibrate_file, parse_window

    with pytest.raises(CalibrationError, match="--open"):
        parse_window("1-2", "open")
    with pytest.raises(CalibrationError, match="holds no valid frame"):
        calibrate_file(session, (100.0, 101.0), (1.0, 2.0))
    bad = tmp_path / "bad.toml"
    bad.write_text(toml.read_text().replace("close_above = ", "close_above = 'x' #", 1))
    with pytest.raises(CalibrationError, match=r"bad.toml.*\[left.thumb\].*thresholds"):
        load_calibration(bad)
    other = tmp_path / "other.toml"
    other.write_text(toml.read_text().replace("LeftHandThumb1", "LeftThumbA"))
    with pytest.raises(ReplayError, match="LeftThumbA"):
        run_replay(ReplayConfig(clip=session, calibration=other, metrics_process=False, duration_s=0.01))


class _RowClock:
    """``calibrate_live``'s clock here: 8 ms (the stream's frame time) on for each row the
    receive thread stamps, so each prompt holds its 100 rows however slow the host; the
    prompt's sleep waits (polling) until the rows have moved the clock through it."""

    def __init__(self) -> None:
        self.t, self.rows = 0.0, 0
        self._main = threading.get_ident()
        self._lock = threading.Lock()

    def __call__(self) -> float:
        with self._lock:
            if threading.get_ident() != self._main:  # a row arriving
                self.rows += 1
                self.t = self.rows * 0.008
            return self.t

    def sleep(self, s: float) -> None:
        end = self() + s
        wait_until(lambda: self() >= end, f"{s} s of rows")


def test_live_calibration_over_tcp_follows_its_prompts(template) -> None:
    """``calibrate --mocap axis:HOST:PORT``: the broadcaster streams what the operator does;
    on each prompt the 'operator' (this test) switches posture. Rows are timed on the
    stream's frames (``_RowClock``), not on the wall clock."""
    from app.operator.calibrate import calibrate_live
    from mocap_adapters.axis_broadcaster import AxisBroadcaster

    rows = {c: session_rows(template, [(c, c, 0.2)], WEAK, 125.0, seed=7) for c in ("00000", "11111")}
    clips = {c: pn_clip(r) for c, r in rows.items()}
    b = AxisBroadcaster(clips["11111"], fmt="binary", loop=True)  # starts in fists: the prompt must change it
    ready = threading.Event()
    threading.Thread(target=b.serve_tcp, args=("127.0.0.1", 0, ready), daemon=True).start()
    assert ready.wait(5)
    said: list[str] = []
    clock = _RowClock()

    def say(msg: str) -> None:
        said.append(msg)
        code = "00000" if "open" in msg else "11111"
        b.switch_to(clips[code])

    try:
        cal = calibrate_live("127.0.0.1", b.port, PN_PART1, say=say, prompt_s=0.8, settle_s=0.4,
                             clock=clock, sleep=clock.sleep)  # fmt: skip
    finally:
        b.stop()
    assert [m.split(":")[1].split("(")[0].strip() for m in said] == ["open both hands", "make two fists"]
    fist = BvhReplaySource(clips["11111"], references=cal.references).frame(0)
    open_ = BvhReplaySource(clips["00000"], references=cal.references).frame(0)
    assert np.all(fist.left_flexion > 0.8) and np.all(np.abs(open_.right_flexion) < 0.2)


def test_serve_input_takes_the_calibration_and_the_udp_spec(calibrated) -> None:
    from app.operator.inputs import InputError, ServeInput

    session, toml = calibrated
    inp = ServeInput.open(f"replay:{session}", calibration=str(toml))
    assert inp.calibration is not None and inp.replay.references["left"].source.startswith("calibration")
    with pytest.raises(InputError, match=r"no-such\.toml"):
        ServeInput.open("virtual", calibration="no-such.toml")
    live = ServeInput.open("axis-udp:0", template=str(PN_PART1))
    try:
        assert live.live.transport == "udp" and live.live.ready.wait(5) and live.live.port > 0
    finally:
        live.close()
    with pytest.raises(InputError, match="axis-udp"):
        ServeInput.open("axis-udp:host:notaport")


def test_a_window_that_spans_a_posture_change_is_flagged(calibrated) -> None:
    from app.operator.calibrate import calibrate_file, summary

    calib = calibrated[0].parent / "calib.bvh"  # open 0-1.5 s, fists 1.5-3 s
    still = calibrate_file(calib, (0.4, 1.4), (1.9, 2.9))
    moving = calibrate_file(calib, (0.4, 1.4), (1.3, 2.9))  # starts before the fists are made
    assert "WARNING" not in summary(still) and "WARNING: a window is not still" in summary(moving)
    assert min(moving.open_below["left"]) < min(still.open_below["left"])  # the band was widened
