"""The lta-console control stack: whole-body IK, teleoperation strategies, gaits.

Nothing in this package performs I/O (files, sockets, UI). Inputs arrive as the
typed frames of :mod:`lta_control.types`; outputs are joint
commands (:mod:`lta_control.types`).
"""
