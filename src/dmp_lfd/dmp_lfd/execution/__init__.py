"""ROS-free execution of learned tasks: goals, guards, the state machine, the control loop."""
