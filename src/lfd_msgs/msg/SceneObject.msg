# A named object and its pose.
# Frame: the frame_id of the enclosing message's header (the world/base frame).
# geometry_msgs/Pose stores the quaternion as x, y, z, w (scalar last).

string name                   # unique object name, e.g. "can", "cup"
geometry_msgs/Pose pose       # object frame origin [m] and orientation (unit quaternion, xyzw)
