"""WholeBodyIK holds tasks and constraints by handle: insertion order stacks the rows,
adding twice is a no-op, and a replaced constraint keeps its rows' place."""

from __future__ import annotations

import numpy as np
import pytest

from lta_control.model.robot_frames import RobotFrames
from lta_control.wbc.constraints import ComPolygonConstraint, HaltConstraint
from lta_control.wbc.errors import InfeasibleQPError
from lta_control.wbc.kinematics import KinematicModel
from lta_control.wbc.solver import JointLimits, WholeBodyIK
from lta_control.wbc.tasks import ComTask, FrameTask
from robots import registry

POS = np.array([1, 1, 1, 0, 0, 0], dtype=bool)


@pytest.fixture(scope="module")
def parts():
    desc = registry.get("b1_z1")
    kin = KinematicModel(desc.urdf_xml)
    frames = RobotFrames(desc, kin)
    kin.update(frames.home_q())
    return desc, kin, frames


def _ik(kin, frames) -> WholeBodyIK:
    return WholeBodyIK(kin, JointLimits(frames.lower, frames.upper, frames.velocity), 0.002)


def test_tasks_are_kept_by_identity_in_insertion_order(parts):
    desc, kin, frames = parts
    ik = _ik(kin, frames)
    a = ik.add_task(FrameTask(kin, desc.ee_frame, np.ones(6), 10.0, name="same"))
    b = ik.add_task(FrameTask(kin, desc.base_frame, np.ones(6), 10.0, name="same"))
    assert ik.add_task(a) is a  # adding again changes nothing
    assert ik.tasks == [a, b]  # equal names do not collide: handles, not keys
    ik.remove_task(a)
    assert ik.tasks == [b] and not ik.has_task(a) and ik.has_task(b)
    ik.remove_task(a)  # absent: no-op
    assert ik.tasks == [b]


def test_a_replaced_constraint_keeps_its_rows_in_place(parts):
    desc, kin, frames = parts
    ik = _ik(kin, frames)
    feet = [desc.foot_frames[k] for k in ("FL", "FR", "RL", "RR")]
    halts = [ik.add_constraint(HaltConstraint(kin, f, POS)) for f in feet[:2]]
    pts = np.array([kin.placement(kin.frame_id(f)).translation[:2] for f in feet])
    poly = ik.add_constraint(ComPolygonConstraint(pts[:3]))
    last = ik.add_constraint(HaltConstraint(kin, feet[2], POS))
    ik.add_task(ComTask(kin, np.array([1.0, 1.0, 0.0]), 10.0))
    rows_before = ik.build_qp().C.shape[0]
    poly4 = ik.replace_constraint(poly, ComPolygonConstraint(pts))
    assert ik.constraints == [*halts, poly4, last]
    # The 4-gon has one more edge row than the triangle, in the same place.
    qp = ik.build_qp()
    assert qp.C.shape[0] == rows_before + 1
    lone = ik.replace_constraint(None, HaltConstraint(kin, feet[3], POS))
    assert ik.constraints[-1] is lone


def test_infeasible_error_names_the_constraints(parts):
    desc, kin, frames = parts
    ik = _ik(kin, frames)
    a = ik.add_constraint(HaltConstraint(kin, desc.ee_frame, POS, name="first"))
    b = ik.add_constraint(HaltConstraint(kin, desc.ee_frame, POS, name="second"))
    b.p_lock = a.p_lock + np.array([0.0, 0.0, 0.01])
    ik.add_task(FrameTask(kin, desc.base_frame, np.ones(6), 10.0))
    with pytest.raises(InfeasibleQPError) as info:
        ik.solve()
    assert "first" in str(info.value) and "second" in str(info.value)
