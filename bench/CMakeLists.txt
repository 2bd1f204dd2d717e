# Benchmarks: gimbal and its peers on the same work in one run, results validated, ratios printed.
find_package(benchmark REQUIRED)
find_package(glm REQUIRED)

add_executable(gimbal_bench_math math_bench.cpp bench_util.cpp)
target_link_libraries(gimbal_bench_math PRIVATE gimbal::gimbal benchmark::benchmark glm::glm)
# The peer at its best: GLM's SSE paths (aligned types, intrinsics), left-handed zero-to-one.
target_compile_definitions(gimbal_bench_math PRIVATE GLM_FORCE_INTRINSICS
                           GLM_FORCE_DEFAULT_ALIGNED_GENTYPES GLM_FORCE_DEPTH_ZERO_TO_ONE
                           GLM_FORCE_LEFT_HANDED)
gimbal_warnings(gimbal_bench_math)

find_package(assimp REQUIRED)
add_executable(gimbal_bench_load load_bench.cpp bench_util.cpp)
target_link_libraries(gimbal_bench_load PRIVATE gimbal::gimbal benchmark::benchmark assimp::assimp
                                                PkgConfig::LIBZIP)
target_compile_definitions(gimbal_bench_load PRIVATE GIMBAL_DATA_DIR="${PROJECT_SOURCE_DIR}/data-cache/root")
gimbal_warnings(gimbal_bench_load)

# A smoke run in the test suite checks that the benchmark builds, validates and prints its
# ratios; it times nothing that a test asserts on.
if(GIMBAL_BUILD_TESTS)
  add_test(NAME bench.math_smoke COMMAND gimbal_bench_math --smoke)
  add_test(NAME bench.load_smoke COMMAND gimbal_bench_load --smoke)
endif()

add_executable(gimbal_bench_raster raster_bench.cpp bench_util.cpp)
target_link_libraries(gimbal_bench_raster PRIVATE gimbal::gimbal gimbal_osmesa_peer
                                                  benchmark::benchmark)
target_compile_definitions(gimbal_bench_raster PRIVATE GIMBAL_DATA_DIR="${PROJECT_SOURCE_DIR}/data-cache/root")
gimbal_warnings(gimbal_bench_raster)
if(GIMBAL_BUILD_TESTS)
  add_test(NAME bench.raster_smoke COMMAND gimbal_bench_raster --smoke)
endif()

# bench/collide: the broad phase against Bullet's btDbvtBroadphase (benchmark-only peer).
find_package(PkgConfig REQUIRED)
pkg_check_modules(BULLET REQUIRED IMPORTED_TARGET bullet)
add_executable(gimbal_bench_collide collide_bench.cpp bench_util.cpp)
target_link_libraries(gimbal_bench_collide PRIVATE gimbal::gimbal benchmark::benchmark
                                                   PkgConfig::BULLET)
gimbal_warnings(gimbal_bench_collide)
if(GIMBAL_BUILD_TESTS)
  add_test(NAME bench.collide_smoke COMMAND gimbal_bench_collide --smoke)
endif()

# Swept spheres against Bullet (libbullet-dev, benchmark-only: the library links none of it).
add_executable(gimbal_bench_sweep sweep_bench.cpp bench_util.cpp)
target_link_libraries(gimbal_bench_sweep PRIVATE gimbal::gimbal benchmark::benchmark
                                                 PkgConfig::BULLET)
target_compile_definitions(gimbal_bench_sweep PRIVATE GIMBAL_DATA_DIR="${PROJECT_SOURCE_DIR}/data-cache/root")
gimbal_warnings(gimbal_bench_sweep)
if(GIMBAL_BUILD_TESTS)
  add_test(NAME bench.sweep_smoke COMMAND gimbal_bench_sweep --smoke)
endif()

# bench/bsp: the polygon BSP tree against the brute-force loop (the text's experiment), and its
# build on the bunny and ctf_inyard.
add_executable(gimbal_bench_bsp bsp_bench.cpp bench_util.cpp)
target_link_libraries(gimbal_bench_bsp PRIVATE gimbal::gimbal benchmark::benchmark)
target_compile_definitions(gimbal_bench_bsp PRIVATE GIMBAL_DATA_DIR="${PROJECT_SOURCE_DIR}/data-cache/root")
gimbal_warnings(gimbal_bench_bsp)
if(GIMBAL_BUILD_TESTS)
  add_test(NAME bench.bsp_smoke COMMAND gimbal_bench_bsp --smoke)
endif()

# bench/trace: the ray queries against Embree 3 (libembree-dev, benchmark-only: the library links
# none of it), and the text's experiment.
find_package(embree 3 REQUIRED)
add_executable(gimbal_bench_trace trace_bench.cpp bench_util.cpp)
target_link_libraries(gimbal_bench_trace PRIVATE gimbal::gimbal benchmark::benchmark embree)
target_compile_definitions(gimbal_bench_trace PRIVATE GIMBAL_DATA_DIR="${PROJECT_SOURCE_DIR}/data-cache/root")
gimbal_warnings(gimbal_bench_trace)
if(GIMBAL_BUILD_TESTS)
  add_test(NAME bench.trace_smoke COMMAND gimbal_bench_trace --smoke)
endif()
