find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
# gimbal view's window and its overlay's text (the library links neither).
find_package(SDL2 REQUIRED)
find_package(SDL2_ttf REQUIRED)

add_executable(gimbal_cli
  gimbal/main.cpp
  gimbal/bsp_command.cpp
  gimbal/commands.cpp
  gimbal/info_command.cpp
  gimbal/pipeline_command.cpp
  gimbal/render_command.cpp
  gimbal/trace_command.cpp
  gimbal/frame_options.cpp
  gimbal/collide_command.cpp
  gimbal/csg_command.cpp
  gimbal/view_command.cpp
)
# One unity source: every command includes CLI11, whose inline code then compiles once, not
# once per file (each command keeps its names in a namespace named after its file).
set_target_properties(gimbal_cli PROPERTIES OUTPUT_NAME gimbal UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 0)
target_link_libraries(gimbal_cli PRIVATE gimbal::gimbal CLI11::CLI11 nlohmann_json::nlohmann_json
                                         SDL2::SDL2 SDL2_ttf::SDL2_ttf)
gimbal_warnings(gimbal_cli)
