# Peer renderers for tests and benchmarks only; the gimbal library never links them.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)

# Draws a gimbal Scene through Mesa's OSMesa (llvmpipe) with OpenGL's fixed-function pipeline.
add_library(gimbal_osmesa_peer STATIC osmesa/osmesa_peer.cpp)
target_include_directories(gimbal_osmesa_peer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(gimbal_osmesa_peer PUBLIC gimbal::gimbal PRIVATE PkgConfig::OSMESA)
gimbal_warnings(gimbal_osmesa_peer)
