cmake_minimum_required(VERSION 3.8)
project(arm_traj_interfaces)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(action_msgs REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(trajectory_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/TrialRecord.msg"
  "srv/PlanTrajectory.srv"
  "srv/ResetArm.srv"
  "srv/RunTrial.srv"
  "srv/IdentifyPayload.srv"
  "action/OptimizeTrajectory.action"
  DEPENDENCIES action_msgs builtin_interfaces trajectory_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
