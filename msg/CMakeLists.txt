cmake_minimum_required(VERSION 3.8)
project(shotlang_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)

# The .msg files sit in this directory, whose name is "msg" as rosidl expects.
rosidl_generate_interfaces(${PROJECT_NAME}
  "Detection.msg"
  "DetectionArray.msg"
  "LensState.msg"
  "MpcStatus.msg"
  "Sequence.msg"
  "TargetEstimate.msg"
  "TargetEstimateArray.msg"
  "VehicleSetpoint.msg"
  "VehicleSetpointArray.msg"
  DEPENDENCIES std_msgs geometry_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
