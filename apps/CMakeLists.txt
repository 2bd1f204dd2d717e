find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)

add_executable(gimbal_cli
  gimbal/main.cpp
  gimbal/bsp_command.cpp
  gimbal/commands.cpp
  gimbal/info_command.cpp
  gimbal/pipeline_command.cpp
  gimbal/render_command.cpp
  gimbal/collide_command.cpp
  gimbal/csg_command.cpp
)
set_target_properties(gimbal_cli PROPERTIES OUTPUT_NAME gimbal)
target_link_libraries(gimbal_cli PRIVATE gimbal::gimbal CLI11::CLI11 nlohmann_json::nlohmann_json)
gimbal_warnings(gimbal_cli)
