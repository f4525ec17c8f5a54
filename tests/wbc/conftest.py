"""Fixtures of the WBC tests: b1_z1, a fresh IK model of it and its frames for every test.

A test module that defines its own overrides these: ``test_wbc_constraints.py`` (one model per
module, for its long solve loops).
"""

from __future__ import annotations

import pytest

from lta_control.model.robot_frames import RobotFrames
from lta_control.wbc.kinematics import KinematicModel
from robots import registry


@pytest.fixture(scope="module")
def desc():
    return registry.get("b1_z1")


@pytest.fixture
def kin(desc) -> KinematicModel:
    return KinematicModel(desc.urdf_xml)


@pytest.fixture
def frames(desc, kin) -> RobotFrames:
    return RobotFrames(desc, kin)
