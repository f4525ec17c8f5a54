"""Constraints of the IK-WBC, one file each: a constraint returns its rows
``(C, lower, upper)`` on q̇ (equality when lower == upper)."""

from lta_control.wbc.constraints.collision_constraint import CollisionConstraint
from lta_control.wbc.constraints.com_polygon_constraint import ComPolygonConstraint
from lta_control.wbc.constraints.constraint import Constraint, skew
from lta_control.wbc.constraints.halt_constraint import HaltConstraint

__all__ = ["CollisionConstraint", "ComPolygonConstraint", "Constraint", "HaltConstraint", "skew"]
