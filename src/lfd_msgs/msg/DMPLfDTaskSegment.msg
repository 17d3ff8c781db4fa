# One segment of a learned task: a DMP from one task-critical event to the next (thesis section 3.3).

uint8 GRIPPER_NONE = 0
uint8 GRIPPER_GRASP = 1
uint8 GRIPPER_RELEASE = 2

uint8 EVENT_GRIPPER = 0       # ended by a grasp or release
uint8 EVENT_ROTATION = 1      # ended by the start (or, with rotation_end_events, the end) of a roll of a held object
uint8 EVENT_PROXIMITY = 2     # ended at a distance minimum to an object
uint8 EVENT_END = 3           # ended with the demonstration

DMP dmp

# Reference object whose pose moves this segment's goal; empty = none (the goal stays in the task frame).
string reference_object
# Goal pose relative to the reference object, expressed in the object's frame:
# goal_in_task = object_pose (x) goal_offset. Identity when reference_object is empty.
geometry_msgs/Pose goal_offset

uint8 gripper_action          # what the gripper does when the segment ends (GRIPPER_*)
uint8 event_kind              # what ended the segment (EVENT_*)
string held_object            # the object in the gripper during this segment; empty = none

float64 start_time            # [s] segment start, time from the demonstration's first sample
float64 end_time              # [s] segment end (the event time)
