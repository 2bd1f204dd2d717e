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

# One target per module. The layering is the table under "Modules and their layering" in
# CONVENTIONS.md, read here: each module's sources see the headers of its own module and of the
# modules its row names, and no others. The headers all live in include/gimbal/<module>/, so each
# module compiles against a folder of its own, build/layers/<module>/gimbal/, holding links to
# just those modules' header folders: an include of a module above it does not compile. The
# modules are object libraries; libgimbal (gimbal::gimbal) is all of them in one archive, the
# one target users link and install. (scripts/check-layering, a test, checks relative includes.)
file(READ ${PROJECT_SOURCE_DIR}/CONVENTIONS.md _conventions)
string(FIND "${_conventions}" "## Modules and their layering" _at)
if(_at LESS 0)
  message(FATAL_ERROR "CONVENTIONS.md has no section 'Modules and their layering'")
endif()
string(SUBSTRING "${_conventions}" ${_at} -1 _section)
string(FIND "${_section}" "\n## " _end)
string(SUBSTRING "${_section}" 0 ${_end} _section)
string(REGEX MATCHALL "\n\\| [a-z]+ \\|[^|\n]*\\|" _rows "${_section}")
foreach(_row ${_rows})
  string(REGEX REPLACE "^\n\\| ([a-z]+) \\|([^|]*)\\|$" "\\1" _name "${_row}")
  string(REGEX REPLACE "^\n\\| ([a-z]+) \\|([^|]*)\\|$" "\\2" _below "${_row}")
  string(REGEX REPLACE "[ ,]+" ";" _below "${_below}")
  list(REMOVE_ITEM _below "")
  set(GIMBAL_LAYER_${_name} ${_below})
  list(APPEND _layered ${_name})
endforeach()

set(GIMBAL_MODULES)
function(gimbal_module name)
  cmake_parse_arguments(M "" "" "SOURCES" ${ARGN})
  if(NOT name IN_LIST _layered)
    message(FATAL_ERROR "module ${name} is not in CONVENTIONS.md's layering table")
  endif()
  set(layer ${PROJECT_BINARY_DIR}/layers/${name})
  file(REMOVE_RECURSE ${layer})
  file(MAKE_DIRECTORY ${layer}/gimbal)
  foreach(m ${name} ${GIMBAL_LAYER_${name}})
    file(CREATE_LINK ${PROJECT_SOURCE_DIR}/include/gimbal/${m} ${layer}/gimbal/${m} SYMBOLIC)
  endforeach()
  add_library(gimbal_${name} OBJECT ${M_SOURCES})
  target_include_directories(gimbal_${name} PRIVATE ${layer} ${PROJECT_BINARY_DIR}/include)
  target_compile_features(gimbal_${name} PRIVATE cxx_std_20)
  set_target_properties(gimbal_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  gimbal_warnings(gimbal_${name})
  set(GIMBAL_MODULES ${GIMBAL_MODULES} ${name} PARENT_SCOPE)
endfunction()

gimbal_module(core SOURCES
  core/check.cpp
  core/cpu.cpp
  core/thread_pool.cpp
  core/version.cpp)
gimbal_module(math SOURCES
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
  math/triangle3.cpp)
gimbal_module(scene SOURCES
  scene/scene.cpp
  scene/primitives.cpp
  scene/teapot.cpp
  scene/builtin.cpp)
# bsp: polygon BSP trees, their queries and file, the painter's piece mesh, CSG.
gimbal_module(bsp SOURCES
  bsp/build.cpp
  bsp/painter.cpp
  bsp/query.cpp
  bsp/bsp_file.cpp
  bsp/csg.cpp)
# collide: collision tests between shapes, the broad phase for many bodies, swept spheres
# through a level's brushes and the slide move.
gimbal_module(collide SOURCES
  # sphere against shapes, and the broad phase
  collide/primitives.cpp
  collide/broad_phase.cpp
  # swept spheres through a level's brushes, the slide move
  collide/brush_trace.cpp
  collide/mesh_trace.cpp)
# shade: what every renderer shares (lighting, texture sampling, the view, images).
gimbal_module(shade SOURCES
  shade/image.cpp
  shade/lighting.cpp
  shade/view.cpp)
# io: reading and writing files.
gimbal_module(io SOURCES
  io/pk3.cpp
  io/q3_shader.cpp
  io/quake3.cpp
  io/image.cpp
  io/load_scene.cpp
  io/mesh_file.cpp
  io/scene_file.cpp)
target_link_libraries(gimbal_io PRIVATE PkgConfig::LIBZIP PkgConfig::STB assimp::assimp
                                        nlohmann_json::nlohmann_json)
# raster: the transformation pipeline and the rasterizer.
gimbal_module(raster SOURCES
  raster/prepare.cpp
  raster/vertex_stage.cpp
  raster/setup_stage.cpp
  raster/setup_avx2.cpp
  raster/clip.cpp
  raster/tile_stage.cpp
  raster/raster_avx2.cpp
  raster/shade_avx2.cpp
  raster/plain_avx2.cpp
  raster/renderer.cpp)

# view: what `gimbal view` does without its window (input, recordings, the moving camera).
gimbal_module(view SOURCES
  view/input.cpp
  view/controller.cpp)
# rt: ray tracing, the accelerators behind one interface and the tracer.
gimbal_module(rt SOURCES
  rt/soup.cpp
  rt/accel.cpp
  rt/tracer.cpp
  rt/bvh_build.cpp
  rt/bvh.cpp
  rt/bvh_avx2.cpp
  rt/bvh_accel.cpp
  rt/kdtree.cpp)

set(_objects)
foreach(m ${GIMBAL_MODULES})
  list(APPEND _objects $<TARGET_OBJECTS:gimbal_${m}>)
endforeach()
add_library(gimbal STATIC ${_objects})
add_library(gimbal::gimbal ALIAS gimbal)
set_target_properties(gimbal PROPERTIES LINKER_LANGUAGE CXX)
target_include_directories(gimbal PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(gimbal PUBLIC cxx_std_20)
target_link_libraries(gimbal PRIVATE PkgConfig::LIBZIP PkgConfig::STB assimp::assimp
                                     nlohmann_json::nlohmann_json)
