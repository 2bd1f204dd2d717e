# Installation: headers, the library, an exported CMake package and a pkg-config file.
include(CMakePackageConfigHelpers)

set(GIMBAL_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/gimbal)

install(TARGETS gimbal EXPORT gimbalTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/gimbal DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        FILES_MATCHING PATTERN "*.hpp")
install(DIRECTORY ${PROJECT_BINARY_DIR}/include/gimbal DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT gimbalTargets NAMESPACE gimbal:: DESTINATION ${GIMBAL_CMAKE_DIR})

configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/gimbalConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/gimbalConfig.cmake
                              INSTALL_DESTINATION ${GIMBAL_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/gimbalConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/gimbalConfig.cmake ${PROJECT_BINARY_DIR}/gimbalConfigVersion.cmake
        DESTINATION ${GIMBAL_CMAKE_DIR})

# The .pc file locates the prefix from its own folder, so an install moved with
# `cmake --install --prefix` still works.
file(RELATIVE_PATH GIMBAL_PC_UP "/root/${CMAKE_INSTALL_LIBDIR}/pkgconfig" "/root")
string(REGEX REPLACE "/$" "" GIMBAL_PC_UP "${GIMBAL_PC_UP}")
configure_file(${PROJECT_SOURCE_DIR}/cmake/gimbal.pc.in ${PROJECT_BINARY_DIR}/gimbal.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/gimbal.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

if(GIMBAL_BUILD_APPS)
  install(TARGETS gimbal_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
