# The rung_msgs ROS 2 interface package (`colcon build --packages-select rung_msgs`); the Rust
# crate beside it (Cargo.toml) encodes the same message without ROS.
cmake_minimum_required(VERSION 3.8)
project(rung_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(action_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/RungEstimate.msg"
  "action/Hook.action"
  DEPENDENCIES std_msgs geometry_msgs action_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
