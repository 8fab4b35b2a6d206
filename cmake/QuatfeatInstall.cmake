# Install the headers and export quatfeat::quatfeat (and quatfeat::ceres when built) so that
# find_package(quatfeat 0.1 CONFIG REQUIRED) works from an install prefix, and export the
# same targets from the build tree so that it also works with quatfeat_DIR=<build dir>.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/quatfeat
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        COMPONENT Development
        FILES_MATCHING PATTERN "*.hpp")

set_target_properties(quatfeat PROPERTIES EXPORT_NAME quatfeat)
install(TARGETS quatfeat EXPORT quatfeatTargets COMPONENT Development)
install(EXPORT quatfeatTargets NAMESPACE quatfeat::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/quatfeat COMPONENT Development)

if(QUATFEAT_HAVE_CERES)
  install(TARGETS quatfeat_ceres EXPORT quatfeatCeresTargets COMPONENT Development)
  install(EXPORT quatfeatCeresTargets NAMESPACE quatfeat::
          DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/quatfeat COMPONENT Development)
endif()

# The build tree as a package: the targets files sit beside the quatfeatConfig.cmake and
# quatfeatConfigVersion.cmake written below into ${PROJECT_BINARY_DIR}; include paths point
# into the source tree.
export(EXPORT quatfeatTargets NAMESPACE quatfeat::
       FILE ${PROJECT_BINARY_DIR}/quatfeatTargets.cmake)
if(QUATFEAT_HAVE_CERES)
  export(EXPORT quatfeatCeresTargets NAMESPACE quatfeat::
         FILE ${PROJECT_BINARY_DIR}/quatfeatCeresTargets.cmake)
else()
  # A build tree reconfigured without Ceres must not keep offering quatfeat::ceres.
  file(REMOVE ${PROJECT_BINARY_DIR}/quatfeatCeresTargets.cmake)
endif()

configure_package_config_file(
  ${PROJECT_SOURCE_DIR}/cmake/quatfeatConfig.cmake.in
  ${PROJECT_BINARY_DIR}/quatfeatConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/quatfeat)
write_basic_package_version_file(
  ${PROJECT_BINARY_DIR}/quatfeatConfigVersion.cmake
  VERSION ${PROJECT_VERSION}
  COMPATIBILITY SameMinorVersion
  ARCH_INDEPENDENT)
install(FILES ${PROJECT_BINARY_DIR}/quatfeatConfig.cmake
              ${PROJECT_BINARY_DIR}/quatfeatConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/quatfeat COMPONENT Development)
