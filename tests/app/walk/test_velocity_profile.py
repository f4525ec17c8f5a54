"""``lta-console walk --profile``: ramp shape and CSV parsing with file:line errors."""

from __future__ import annotations

import numpy as np
import pytest

from app.walk.velocity_profile import ProfileError, load_csv, parse


def test_ramp_accelerates_holds_and_stops_before_the_end():
    p = parse("ramp:0.6:0.2", 10.0)
    # 1 s standing, 3 s up, hold, 3 s down, at rest 1.5 s before the end.
    assert p.at(0.5).vx == 0.0
    assert p.at(2.5).vx == pytest.approx(0.3)
    assert p.at(4.0).vx == pytest.approx(0.6)
    assert p.at(4.5).vx == pytest.approx(0.6)
    assert p.at(7.0).vx == pytest.approx(0.3)
    assert p.at(8.5).vx == pytest.approx(0.0, abs=1e-12)
    assert p.at(9.9).vx == 0.0
    assert p.peak_speed == pytest.approx(0.6)
    ts = np.arange(0.0, 10.0, 0.002)
    acc = np.diff([p.at(t).vx for t in ts]) / 0.002
    assert np.max(np.abs(acc)) == pytest.approx(0.2, rel=1e-6)


@pytest.mark.parametrize(
    "spec, words",
    [
        ("ramp:0.6", "ramp:VMAX:ACC"),
        ("ramp:fast:0.2", "numbers"),
        ("ramp:0.6:0", "ACC > 0"),
        ("ramp:2.0:0.1", "--duration >= "),
    ],
)
def test_bad_ramp_specs_say_what_is_wrong(spec, words):
    with pytest.raises(ProfileError, match=words.replace("+", r"\+")):
        parse(spec, 10.0)


def test_csv_interpolates_velocities_and_holds_gaits(tmp_path):
    f = tmp_path / "p.csv"
    f.write_text("# a turn\nt,vx,vy,wz,gait\n0,0,0,0,stand\n1,0.4,0,0.2,trot\n2,0.4,0.1,0.2,\n")
    p = load_csv(f)
    s = p.at(0.5)
    assert (s.vx, s.wz, s.gait) == (pytest.approx(0.2), pytest.approx(0.1), "stand")
    s = p.at(1.5)
    assert (s.vx, s.vy, s.gait) == (pytest.approx(0.4), pytest.approx(0.05), "trot")
    s = p.at(5.0)
    assert (s.vx, s.vy, s.gait) == (0.4, 0.1, "trot")


@pytest.mark.parametrize(
    "text, where",
    [
        ("t,vx,vy\n0,0,0\n", ":1: header"),
        ("t,vx,vy,wz\n0,0,0,0\n1,0,x,0\n", ":3: could not convert"),
        ("t,vx,vy,wz\n0,0,0,0\n0,0,0,0\n", ":3: t must increase"),
        ("t,vx,vy,wz\n# note\n0,0,0\n", ":3: expected 4 fields"),
        ("t,vx,vy,wz\n0,0,nan,0\n", ":2: non-finite"),
        ("t,vx,vy,wz\n", "no rows"),
        ("t,vx,vy,wz,gait\n0,0,0,0,trot\n1,0,0,0,gallop\n", ":3: gait 'gallop'"),
    ],
)
def test_bad_csv_names_file_and_line(tmp_path, text, where):
    f = tmp_path / "bad.csv"
    f.write_text(text)
    with pytest.raises(ProfileError) as e:
        load_csv(f)
    assert str(f) in str(e.value) and where in str(e.value)


def test_missing_file_is_named(tmp_path):
    with pytest.raises(ProfileError, match=r"nope\.csv"):
        parse(str(tmp_path / "nope.csv"), 5.0)
