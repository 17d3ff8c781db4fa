# One kinesthetic demonstration of an object manipulation task (thesis section 3.2).
# Every per-sample array has one entry per point of joint_trajectory.points (same length, same instants),
# or per entry of sample_times in the compact form.
# header.frame_id: the frame of end_effector_poses and objects (the robot base / world frame).

std_msgs/Header header

# Which robot the joints belong to: a built-in robot name the learning node knows (e.g. "ur5e",
# "panda"), URDF or MJCF text, or a URDF/MJCF file under the node's model_directories. Used for
# forward kinematics when end_effector_poses is empty.
string robot_description
string end_effector_frame     # frame (URDF link / MJCF site or body) whose pose the task is learned in

# Joint names, positions [rad or m] and time_from_start of every sample. time_from_start must increase.
trajectory_msgs/JointTrajectory joint_trajectory

# Compact form of the same samples (optional), for long demonstrations: two flat arrays (de)serialize
# in milliseconds, while one JointTrajectoryPoint message per sample costs tens of microseconds in
# Python (60,000 samples: seconds). Used when joint_trajectory.points is empty; then "every per-sample
# array" below has len(sample_times) entries.
float64[] sample_times        # [s] time from the first sample, strictly increasing
float64[] joint_positions     # row-major, len(sample_times) x len(joint_trajectory.joint_names)

# Optional: end-effector pose per sample (position [m], orientation unit quaternion xyzw). When present
# (same length as the trajectory), forward kinematics is skipped and robot_description may be empty.
geometry_msgs/Pose[] end_effector_poses

float64[] gripper_width       # opening of the gripper per sample [m]

SceneObject[] objects         # every object with its pose at the start of the demonstration
