"""Robot models, forward kinematics and the Cartesian IK (Pinocchio)."""
