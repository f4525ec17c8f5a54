"""The robot model both teleoperation and policies use: frames, joints, kinematic indices."""
