cmake_minimum_required(VERSION 3.8)
project(neatnav_interfaces)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/EpisodeStatus.msg"
  "srv/ResetEpisode.srv"
  "srv/LoadEnvironment.srv"
  "srv/GetEpisodeStatus.srv"
  "srv/Evaluate.srv"
  "srv/StartRun.srv"
  "srv/RunStatus.srv"
  "srv/StopRun.srv"
  DEPENDENCIES std_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
