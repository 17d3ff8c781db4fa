cmake_minimum_required(VERSION 3.8)
project(lfd_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(trajectory_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/SceneObject.msg"
  "msg/TrackedObjects.msg"
  "msg/DemonstrationSources.msg"
  "msg/LfDDemonstration.msg"
  "msg/DMP.msg"
  "msg/SegmentationParameters.msg"
  "msg/DMPLfDTaskSegment.msg"
  "msg/DMPLfDTask.msg"
  "srv/LearnDMPLfD.srv"
  "srv/ResetScene.srv"
  "srv/MoveObject.srv"
  "action/ExecuteTask.action"
  DEPENDENCIES builtin_interfaces std_msgs geometry_msgs trajectory_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
