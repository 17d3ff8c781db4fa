# Where each signal of a demonstration bag comes from (dmp_lfd.io.sources.DemonstrationSources).
# In a LearnDMPLfD request an empty string or list keeps the learn node's parameter of that name.

string joint_states_topic          # sensor_msgs/JointState topic of the arm (several publishers allowed)
string[] arm_joints                # arm joints in order; empty: the chain to the end-effector frame
string gripper_topic               # gripper opening topic (one-joint JointState, position in m)
string gripper_joint               # or: a joint in the joint states that measures the gripper
string gripper_mapping             # auto, robotiq_2f140, panda_hand or linear
float64 gripper_scale              # linear mapping: opening = gripper_scale * q + gripper_offset
float64 gripper_offset             # [m]; both used only when gripper_mapping is given here
string objects_source              # tracked_objects, tf or pose_stamped
string objects_topic               # lfd_msgs/TrackedObjects topic
string[] object_frames             # tf: name=frame (or frame)
string[] object_topics             # pose_stamped: name=topic (or topic)
string base_frame                  # frame of the object poses
string tf_topic
string tf_static_topic
