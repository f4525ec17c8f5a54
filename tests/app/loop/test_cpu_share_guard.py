"""The serve loop's guard against RT throttling, fed made-up clock readings (true on any host)."""

from __future__ import annotations

import pytest

from app.loop.cpu_share_guard import CpuShareGuard

DT = 0.002


def test_a_share_over_the_ceiling_raises_the_rest_to_land_just_under_it():
    g = CpuShareGuard(ceiling=0.7, rest_s=0.0, period_s=DT)
    rest = g.update(cpu_s=1.0, wall_s=1.0)  # spun the whole window
    assert rest == pytest.approx((1.0 - 0.7 + 0.01) * DT)
    assert g.share == pytest.approx(1.0) and g.share_max == pytest.approx(1.0)
    # A loop whose share falls by rest / period then sits 1 % under the ceiling.
    assert 1.0 - rest / DT == pytest.approx(0.69)


def test_a_share_under_the_ceiling_never_changes_the_rest():
    g = CpuShareGuard(ceiling=0.94, rest_s=0.00015, period_s=DT)
    for share in (0.0, 0.5, 0.93, 0.94):
        assert g.update(cpu_s=share * 2.0, wall_s=2.0) == 0.00015
    assert g.share_max == pytest.approx(0.94)


def test_the_rest_only_grows_and_stops_at_half_the_period():
    g = CpuShareGuard(ceiling=0.1, rest_s=0.0, period_s=DT)
    rests = [g.update(cpu_s=1.0, wall_s=1.0) for _ in range(10)]
    assert rests == sorted(rests)
    assert rests[-1] == pytest.approx(0.5 * DT)
    g.update(cpu_s=0.0, wall_s=1.0)  # an idle window lowers nothing
    assert g.rest_s == pytest.approx(0.5 * DT)
    assert g.share == 0.0 and g.share_max == pytest.approx(1.0)


@pytest.mark.parametrize("kw", [{"ceiling": 0.0}, {"ceiling": 1.5}, {"period_s": 0.0}])
def test_bad_settings_are_refused_by_name(kw):
    args = {"ceiling": 0.9, "rest_s": 0.0, "period_s": DT} | kw
    with pytest.raises(ValueError, match=next(iter(kw))):
        CpuShareGuard(**args)
