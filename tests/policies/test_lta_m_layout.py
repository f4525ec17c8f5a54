"""π_LM's observation/action layouts: dimensions, named slices, what lands where."""

from __future__ import annotations

import numpy as np
import pytest

from lta_control.policies.ee_command import rot_z
from lta_control.policies.lta_m_layout import (
    ActionLayout,
    ObservationInputs,
    ObservationLayout,
    build_observation,
)


def test_b1_z1_dimensions_and_slices_tile_the_vector() -> None:
    lay = ObservationLayout(n_joints=18)
    assert lay.dim == 93  # 16 + 68 + 3 + 3 + 3 (module docstring)
    assert lay.state.stop - lay.state.start == 68  # s of §5.2.4 with n = 18
    ends = 0
    for name in lay.names:
        sl = getattr(lay, name)
        assert sl.start == ends, name
        ends = sl.stop
    assert ends == lay.dim
    assert ObservationLayout(n_joints=12).state.stop - ObservationLayout(n_joints=12).state.start == 50
    act = ActionLayout(12)
    assert act.dim == 15 and act.q_ref == slice(0, 12) and act.dp_ref == slice(12, 15)


def _inputs(yaw: float) -> ObservationInputs:
    R = rot_z(yaw)
    base = np.array([1.0, 2.0, 0.5])
    return ObservationInputs(
        c_ref=np.array([1, 0, 0, 1], bool),
        p_ref_world=base
        + (R @ np.array([[0.3, 0.2, -0.5], [0.3, -0.2, -0.4], [-0.3, 0.2, -0.5], [-0.3, -0.2, -0.5]]).T).T,
        base_pos=base,
        R_base=R,
        q=np.arange(18) * 0.1,
        dq=np.arange(18) * -0.1,
        tau=np.arange(18) * 1.0,
        omega_world=R @ np.array([0.1, 0.2, 0.3]),
        v_world=R @ np.array([0.5, 0.0, 0.0]),
        z=0.5,
        contact=np.array([1, 1, 0, 0], bool),
        v_cmd=np.array([0.5, 0.0, 0.1]),
        p_ee_world=base + R @ np.array([0.7, 0.0, 0.3]),
        v_ee_world=R @ np.array([0.6, 0.0, 0.0]),
    )


@pytest.mark.parametrize("yaw", [0.0, 1.0, -2.5])
def test_observation_is_in_base_frame_whatever_the_yaw(yaw: float) -> None:
    lay = ObservationLayout(n_joints=18)
    o = build_observation(lay, _inputs(yaw), np.zeros(lay.dim))
    b = o[lay.beta_L]
    np.testing.assert_array_equal(b[:4], [1, 0, 0, 1])
    np.testing.assert_allclose(b[4:8], [0.3, 0.3, -0.3, -0.3], atol=1e-12)  # x of each foot
    np.testing.assert_allclose(b[8:12], [0.2, -0.2, 0.2, -0.2], atol=1e-12)
    np.testing.assert_allclose(b[12:16], [-0.5, -0.4, -0.5, -0.5], atol=1e-12)
    np.testing.assert_allclose(o[lay.up], [0, 0, 1], atol=1e-12)
    np.testing.assert_allclose(o[lay.omega], [0.1, 0.2, 0.3], atol=1e-12)
    np.testing.assert_allclose(o[lay.v], [0.5, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(o[lay.p_ee], [0.7, 0.0, 0.3], atol=1e-12)
    np.testing.assert_allclose(o[lay.dp_ee], [0.1, 0.0, 0.0], atol=1e-12)
    np.testing.assert_array_equal(o[lay.q], np.arange(18) * 0.1)
    np.testing.assert_array_equal(o[lay.tau], np.arange(18) * 1.0)
    assert o[lay.z][0] == 0.5
    np.testing.assert_array_equal(o[lay.contact], [1, 1, 0, 0])


def test_up_axis_in_base_frame_when_pitched() -> None:
    lay = ObservationLayout(n_joints=18)
    x = _inputs(0.0)
    a = 0.3  # nose down by 0.3 rad (pitch about +y)
    x.R_base = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
    o = build_observation(lay, x, np.zeros(lay.dim))
    np.testing.assert_allclose(o[lay.up], [-np.sin(a), 0.0, np.cos(a)], atol=1e-12)
