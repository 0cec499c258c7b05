cmake_minimum_required(VERSION 3.16)
project(dp_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/MocapPose.msg"
  "msg/ThrusterCommand.msg"
  "msg/ActuatorSetpoints.msg"
  "msg/ThrusterFeedback.msg"
  "msg/ActuatorFeedback.msg"
  "msg/ThrusterAllocation.msg"
  "msg/AllocationResult.msg"
  "msg/ObserverState.msg"
  "msg/LoadComponent.msg"
  "msg/PlantTruth.msg"
  "msg/Environment.msg"
  "msg/DpStatus.msg"
  "msg/StepAck.msg"
  "srv/SetReference.srv"
  "srv/SetMode.srv"
  "srv/RunSummary.srv"
  DEPENDENCIES builtin_interfaces std_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
