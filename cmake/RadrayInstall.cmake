# `cmake --install build --prefix P` installs the library, its public headers, the
# radray program and a CMake package, so that an outside project can write
#   find_package(radray REQUIRED)
#   target_link_libraries(app PRIVATE radray::radray)
# (tests/install/ is such a project; the test `Install.ConsumerProjectBuildsAndRenders`
# builds it against a fresh install).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(RADRAY_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/radray)

# The static modules hold their include directories as BUILD_INTERFACE only, apart
# from include/, which is what is installed: the module headers stay private.
install(TARGETS radray_core radray_raytrace radray_radiosity radray_integrate radray
        EXPORT radrayTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS radray_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/radray DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        FILES_MATCHING PATTERN "*.h")
install(EXPORT radrayTargets NAMESPACE radray:: DESTINATION ${RADRAY_CMAKE_DIR})

configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/radrayConfig.cmake.in
  ${PROJECT_BINARY_DIR}/radrayConfig.cmake INSTALL_DESTINATION ${RADRAY_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/radrayConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/radrayConfig.cmake ${PROJECT_BINARY_DIR}/radrayConfigVersion.cmake
              ${PROJECT_SOURCE_DIR}/cmake/RadrayOIIO.cmake
        DESTINATION ${RADRAY_CMAKE_DIR})
