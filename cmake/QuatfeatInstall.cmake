# Install the headers and export quatfeat::quatfeat (and quatfeat::ceres when built) so that
# find_package(quatfeat 0.1 CONFIG REQUIRED) works from an install prefix.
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
