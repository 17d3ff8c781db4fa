# Poses of tracked objects at one instant, as published by the track_object node.
# header.stamp: when the poses were observed (not when they were published; latency shows as the gap).
# header.frame_id: frame all poses are expressed in.

std_msgs/Header header
SceneObject[] objects         # one entry per object seen at header.stamp; an object missing here was not seen
