"""Least-squares tasks of the IK-WBC, one file each (mink's layout): a task computes its
error and Jacobian rows; the solver stacks them (``solver.py``)."""

from lta_control.wbc.tasks.cartesian_log_task import CartesianLogTask
from lta_control.wbc.tasks.com_task import ComTask
from lta_control.wbc.tasks.frame_task import FrameTask
from lta_control.wbc.tasks.frames_orientation_task import FramesOrientationTask
from lta_control.wbc.tasks.joint_task import JointTask
from lta_control.wbc.tasks.joint_tracking_task import JointTrackingTask
from lta_control.wbc.tasks.posture_task import PostureTask
from lta_control.wbc.tasks.task import Task, frame_error

__all__ = [
    "CartesianLogTask",
    "ComTask",
    "FrameTask",
    "FramesOrientationTask",
    "JointTask",
    "JointTrackingTask",
    "PostureTask",
    "Task",
    "frame_error",
]
