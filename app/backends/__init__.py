"""Where the robot is: the Backend Protocol, in-process MuJoCo, and the robot over Zenoh (console side)."""
