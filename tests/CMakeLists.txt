# One GoogleTest binary for the library; test files mirror src/ (tests/<module>/<name>_test.cpp).
find_package(GTest REQUIRED)
find_package(glm REQUIRED)  # test-only oracle
include(GoogleTest)

# GIMBAL_TEST_GLOBS narrows the build to some test files while working on them.
set(GIMBAL_TEST_GLOBS "*/*_test.cpp" CACHE STRING "Test sources to build, relative to tests/")
list(TRANSFORM GIMBAL_TEST_GLOBS PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/ OUTPUT_VARIABLE _globs)
file(GLOB GIMBAL_TEST_SOURCES CONFIGURE_DEPENDS ${_globs})
add_executable(gimbal_tests ${GIMBAL_TEST_SOURCES})
target_include_directories(gimbal_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# A few internal helpers are tested directly (tests/raster/streaming_test.cpp).
target_include_directories(gimbal_tests PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(gimbal_tests PRIVATE gimbal::gimbal GTest::gtest GTest::gtest_main glm::glm)
target_link_libraries(gimbal_tests PRIVATE gimbal_osmesa_peer)  # test-only peer renderer
# GLM in its left-handed, zero-to-one form is the oracle; its SIMD path is not needed here.
target_compile_definitions(gimbal_tests PRIVATE GLM_FORCE_DEPTH_ZERO_TO_ONE GLM_FORCE_LEFT_HANDED
                                                GLM_ENABLE_EXPERIMENTAL)
# Real test data, unpacked from Debian packages by scripts/fetch-data (make test runs it).
target_compile_definitions(gimbal_tests PRIVATE GIMBAL_DATA_DIR="${PROJECT_SOURCE_DIR}/data-cache/root")
# Reference images (tests/raster/golden/) live beside the tests.
target_compile_definitions(gimbal_tests PRIVATE GIMBAL_TEST_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
gimbal_warnings(gimbal_tests)
gtest_discover_tests(gimbal_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

if(GIMBAL_BUILD_APPS)
  add_test(NAME cli.exit_codes
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/app/cli_test.sh $<TARGET_FILE:gimbal_cli>
                   ${PROJECT_SOURCE_DIR}/data-cache/root)
  # gimbal view in a window of an Xvfb server the test starts.
  add_test(NAME cli.view_xvfb
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/app/view_test.sh $<TARGET_FILE:gimbal_cli>
                   ${PROJECT_SOURCE_DIR}/data-cache/root)
endif()

# No module includes a module above it (the layering table in CONVENTIONS.md).
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME layering.includes COMMAND Python3::Interpreter ${PROJECT_SOURCE_DIR}/scripts/check-layering)

# The scripts that counted the real data's expected values independently (tests/oracles/):
# they must still give the numbers the tests assert. Exit 77: the data is not fetched.
foreach(oracle quake3_counts quake3_shaders mesh_counts)
  add_test(NAME oracles.${oracle}
           COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/oracles/${oracle}.py
                   ${PROJECT_SOURCE_DIR}/data-cache/root --check)
  set_tests_properties(oracles.${oracle} PROPERTIES SKIP_RETURN_CODE 77)
endforeach()
