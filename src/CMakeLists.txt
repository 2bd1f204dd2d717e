configure_file(${PROJECT_SOURCE_DIR}/include/gimbal/core/version.hpp.in
               ${PROJECT_BINARY_DIR}/include/gimbal/core/version.hpp @ONLY)

# Readers and writers use these; consumers of the static library link them too (gimbalConfig
# and gimbal.pc name them).
# (pkg-config for libzip too: Debian's libzip CMake package needs its command-line tools.)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET GLOBAL libzip)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)
find_package(assimp REQUIRED)
find_package(nlohmann_json REQUIRED)

add_library(gimbal
  core/check.cpp
  core/cpu.cpp
  core/thread_pool.cpp
  core/version.cpp
  math/aabb3.cpp
  math/batch.cpp
  math/batch_avx2.cpp
  math/batch_avx512.cpp
  math/bsphere3.cpp
  math/color.cpp
  math/matrix4.cpp
  math/matrix4_avx2.cpp
  math/plane3.cpp
  math/point3.cpp
  math/quat.cpp
  scene/scene.cpp
  scene/primitives.cpp
  scene/teapot.cpp
  scene/builtin.cpp
  # shade: what every renderer shares (lighting, texture sampling, the view, images)
  shade/image.cpp
  shade/lighting.cpp
  shade/view.cpp
  # io: readers and writers (io/*.cpp)
  io/pk3.cpp
  io/quake3.cpp
  io/image.cpp
  io/load_scene.cpp
  io/mesh_file.cpp
  io/scene_file.cpp
  # raster: the transformation pipeline and the rasterizer
  raster/setup_avx2.cpp
  raster/tile_avx2.cpp
  raster/renderer.cpp
)
add_library(gimbal::gimbal ALIAS gimbal)
target_include_directories(gimbal PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(gimbal PUBLIC cxx_std_20)
set_target_properties(gimbal PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_link_libraries(gimbal PRIVATE PkgConfig::LIBZIP PkgConfig::STB assimp::assimp
                                     nlohmann_json::nlohmann_json)
gimbal_warnings(gimbal)
