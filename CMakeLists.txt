cmake_minimum_required(VERSION 3.16)
project(quatfeat VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Unit-quaternion parameterization of point features (Maley and Huang)")

# Top-level build or add_subdirectory()?
set(QUATFEAT_IS_TOP_LEVEL OFF)
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(QUATFEAT_IS_TOP_LEVEL ON)
endif()

option(QUATFEAT_BUILD_TESTS "Build the unit tests" ${QUATFEAT_IS_TOP_LEVEL})
option(QUATFEAT_BUILD_APPS "Build the apps and their support library" ${QUATFEAT_IS_TOP_LEVEL})
option(QUATFEAT_BUILD_BENCHMARKS "Build the Google Benchmark micro-benchmarks" ${QUATFEAT_IS_TOP_LEVEL})
option(QUATFEAT_WITH_CERES "Provide quatfeat::ceres when Ceres 2.1+ is found" ON)
option(QUATFEAT_SANITIZE "Build our own tests and apps with AddressSanitizer and UBSan" OFF)
option(QUATFEAT_WERROR "Treat warnings as errors in our own tests and apps" OFF)
option(QUATFEAT_INSTALL "Generate the install and export rules" ${QUATFEAT_IS_TOP_LEVEL})

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

include(GNUInstallDirs)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)

# ---- quatfeat::quatfeat: the Eigen-only, header-only core ----
add_library(quatfeat INTERFACE)
add_library(quatfeat::quatfeat ALIAS quatfeat)
target_include_directories(quatfeat INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(quatfeat INTERFACE Eigen3::Eigen)
target_compile_features(quatfeat INTERFACE cxx_std_17)

# ---- quatfeat::ceres: the Ceres plug-ins ----
set(QUATFEAT_HAVE_CERES OFF)
if(QUATFEAT_WITH_CERES)
  find_package(Ceres 2.1 CONFIG QUIET)
  if(Ceres_FOUND)
    set(QUATFEAT_HAVE_CERES ON)
    add_library(quatfeat_ceres INTERFACE)
    add_library(quatfeat::ceres ALIAS quatfeat_ceres)
    set_target_properties(quatfeat_ceres PROPERTIES EXPORT_NAME ceres)
    target_link_libraries(quatfeat_ceres INTERFACE quatfeat Ceres::ceres)
    message(STATUS "quatfeat: Ceres ${Ceres_VERSION} found, quatfeat::ceres provided")
  else()
    message(STATUS "quatfeat: Ceres 2.1+ not found, quatfeat::ceres not provided")
  endif()
endif()

include(cmake/QuatfeatWarnings.cmake)

if(QUATFEAT_INSTALL)
  include(cmake/QuatfeatInstall.cmake)
endif()

if(QUATFEAT_BUILD_APPS OR QUATFEAT_BUILD_TESTS)
  add_subdirectory(src)
endif()
if(QUATFEAT_BUILD_APPS OR QUATFEAT_BUILD_BENCHMARKS)
  add_subdirectory(apps)
endif()
if(QUATFEAT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
