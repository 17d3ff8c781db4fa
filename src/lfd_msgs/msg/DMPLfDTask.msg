# A task learned from one demonstration: a sequence of DMP segments with reference objects.
# header.frame_id: the task frame every pose here is expressed in (the demonstration's frame).

std_msgs/Header header
string name                   # task name, also the saved bag's name
string source                 # where it was learned from (bag path or "service request")
string robot_description      # robot the demonstration was recorded on
string end_effector_frame
SceneObject[] objects         # objects and their poses as seen at the start of the demonstration
DMPLfDTaskSegment[] segments  # in execution order
SegmentationParameters parameters
