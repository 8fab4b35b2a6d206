cmake_minimum_required(VERSION 3.16)
project(quatfeat VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Unit-quaternion parameterization of point features (Maley and Huang)")

# Top-level build or add_subdirectory()?
set(QUATFEAT_IS_TOP_LEVEL OFF)
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(QUATFEAT_IS_TOP_LEVEL ON)
endif()

option(QUATFEAT_BUILD_TESTS "Build the unit tests" ${QUATFEAT_IS_TOP_LEVEL})
option(QUATFEAT_UNITY_TESTS "Compile the files of each test executable four to a unit (a unity build)" ON)
option(QUATFEAT_BUILD_APPS "Build the apps and their support library" ${QUATFEAT_IS_TOP_LEVEL})
option(QUATFEAT_BUILD_BENCHMARKS "Build the Google Benchmark micro-benchmarks" ${QUATFEAT_IS_TOP_LEVEL})
option(QUATFEAT_SANITIZE "Build our own tests and apps with AddressSanitizer and UBSan" OFF)
option(QUATFEAT_WERROR "Treat warnings as errors in our own tests and apps" OFF)
option(QUATFEAT_INSTALL "Generate the install and export rules" ${QUATFEAT_IS_TOP_LEVEL})
option(QUATFEAT_BUILD_FUZZERS "Build the libFuzzer targets in fuzz/ (Clang only)" OFF)
option(QUATFEAT_BUILD_PYTHON "Build the Python extension module (pip install . sets it)" OFF)
set(QUATFEAT_PREBUILT_LIBRARIES "" CACHE PATH
    "With QUATFEAT_BUILD_PYTHON alone: a quatfeat build folder whose src/ libraries the module links instead of compiling them")

include(${PROJECT_SOURCE_DIR}/cmake/QuatfeatOptions.cmake)

# QUATFEAT_WITH_CERES: AUTO (default) provides quatfeat::ceres when Ceres 2.1+ is found, ON
# requires it, OFF never looks for it.
quatfeat_auto_option(QUATFEAT_WITH_CERES
    "Provide quatfeat::ceres: AUTO (when Ceres 2.1+ is found), ON (require Ceres) or OFF")

# The default build type is set only for quatfeat's own build, never for a parent project.
get_property(_quatfeat_multi_config GLOBAL PROPERTY GENERATOR_IS_MULTI_CONFIG)
if(QUATFEAT_IS_TOP_LEVEL AND NOT _quatfeat_multi_config AND NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
  set_property(CACHE CMAKE_BUILD_TYPE PROPERTY STRINGS Debug Release RelWithDebInfo MinSizeRel)
endif()

include(GNUInstallDirs)
# A parent project that already provides Eigen3::Eigen (its own Eigen) is respected.
if(NOT TARGET Eigen3::Eigen)
  find_package(Eigen3 3.3 REQUIRED NO_MODULE)
endif()

# ---- quatfeat::quatfeat: the Eigen-only, header-only core ----
add_library(quatfeat INTERFACE)
add_library(quatfeat::quatfeat ALIAS quatfeat)
target_include_directories(quatfeat INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(quatfeat INTERFACE Eigen3::Eigen)
target_compile_features(quatfeat INTERFACE cxx_std_17)

# ---- quatfeat::ceres: the Ceres plug-ins ----
# QUATFEAT_HAVE_CERES (used by the subdirectories): quatfeat::ceres is provided. A parent
# project's own Ceres::ceres target is used as it is.
set(QUATFEAT_HAVE_CERES OFF)
if(NOT QUATFEAT_WITH_CERES_MODE STREQUAL "OFF")
  if(NOT TARGET Ceres::ceres)
    find_package(Ceres 2.1 CONFIG QUIET)
  endif()
  if(TARGET Ceres::ceres)
    set(QUATFEAT_HAVE_CERES ON)
    add_library(quatfeat_ceres INTERFACE)
    add_library(quatfeat::ceres ALIAS quatfeat_ceres)
    set_target_properties(quatfeat_ceres PROPERTIES EXPORT_NAME ceres)
    target_link_libraries(quatfeat_ceres INTERFACE quatfeat Ceres::ceres)
    if(Ceres_VERSION)
      message(STATUS "quatfeat: Ceres ${Ceres_VERSION} found, quatfeat::ceres provided")
    else()
      message(STATUS "quatfeat: using the existing Ceres::ceres, quatfeat::ceres provided")
    endif()
  elseif(QUATFEAT_WITH_CERES_MODE STREQUAL "ON")
    message(FATAL_ERROR
      "quatfeat: QUATFEAT_WITH_CERES is ON but Ceres 2.1+ was not found. Point Ceres_DIR "
      "(or CMAKE_PREFIX_PATH) at a Ceres 2.1+ installation, or set QUATFEAT_WITH_CERES to "
      "AUTO or OFF to build without quatfeat::ceres.")
  else()
    message(STATUS "quatfeat: Ceres 2.1+ not found, quatfeat::ceres not provided")
  endif()
else()
  message(STATUS "quatfeat: QUATFEAT_WITH_CERES is OFF, quatfeat::ceres not provided")
endif()

include(${PROJECT_SOURCE_DIR}/cmake/QuatfeatWarnings.cmake)

# QUATFEAT_WITH_BLAS: AUTO (default) routes Eigen's large dense products in quatfeat's own
# code (tests, apps, src/, the Python module: the VIO filter's covariance updates) through
# OpenBLAS when it is found, ON requires it, OFF never looks. OpenBLAS picks its kernels for
# the CPU at run time, so a portable build gets the CPU's full vector width (docs/vio.md
# "Speed"). The headers never get it: quatfeat::quatfeat's consumers choose their own BLAS.
quatfeat_auto_option(QUATFEAT_WITH_BLAS
    "Eigen's products in quatfeat's own code through OpenBLAS: AUTO (when found), ON or OFF")
set(QUATFEAT_HAVE_BLAS OFF)
if(NOT QUATFEAT_WITH_BLAS_MODE STREQUAL "OFF")
  set(BLA_VENDOR OpenBLAS)
  find_package(BLAS QUIET)
  if(BLAS_FOUND)
    set(QUATFEAT_HAVE_BLAS ON)
    target_compile_definitions(quatfeat_dev_flags INTERFACE EIGEN_USE_BLAS)
    target_link_libraries(quatfeat_dev_flags INTERFACE ${BLAS_LIBRARIES})
    message(STATUS "quatfeat: OpenBLAS found (${BLAS_LIBRARIES}), Eigen's products use it")
  elseif(QUATFEAT_WITH_BLAS_MODE STREQUAL "ON")
    message(FATAL_ERROR "quatfeat: QUATFEAT_WITH_BLAS is ON but OpenBLAS was not found "
      "(Debian: apt-get install libopenblas-serial-dev), or set it to AUTO or OFF")
  else()
    message(STATUS "quatfeat: OpenBLAS not found, Eigen's own products are used")
  endif()
endif()

if(QUATFEAT_INSTALL)
  include(${PROJECT_SOURCE_DIR}/cmake/QuatfeatInstall.cmake)
endif()

# The fuzzers need the code they reach built with the sanitizers (every target of a fuzz
# build gets them) and the code they explore with libFuzzer's coverage hooks too.
if(QUATFEAT_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR
      "quatfeat: QUATFEAT_BUILD_FUZZERS needs Clang (libFuzzer), the compiler is "
      "${CMAKE_CXX_COMPILER_ID}; configure with -DCMAKE_CXX_COMPILER=clang++ (scripts/fuzz.sh does)")
  endif()
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
# quatfeat_fuzz_coverage(TARGETS <target>... SOURCES <file>...): in a fuzz build, libFuzzer's
# coverage hooks for the code the fuzzers explore (the file readers, the flag parsers, the
# fuzz targets themselves); the solvers and filters, which the sanitized unit tests of the
# same build run for minutes, keep the sanitizers only. SOURCES are files of the calling
# folder's targets.
function(quatfeat_fuzz_coverage)
  if(NOT QUATFEAT_BUILD_FUZZERS)
    return()
  endif()
  cmake_parse_arguments(ARG "" "" "TARGETS;SOURCES" ${ARGN})
  foreach(target IN LISTS ARG_TARGETS)
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer-no-link)
  endforeach()
  if(ARG_SOURCES)
    set_source_files_properties(${ARG_SOURCES} PROPERTIES COMPILE_OPTIONS -fsanitize=fuzzer-no-link)
  endif()
endfunction()

# The Python module links the apps' support libraries into a shared object: compiled here
# position-independent, or a PIC build's own (QUATFEAT_PREBUILT_LIBRARIES, which src/ exports
# as quatfeat-prebuilt.cmake; scripts/test.sh uses it so that the wheel compiles only its module).
# QUATFEAT_LIBRARY_NAMESPACE prefixes the library names where python/ links them.
set(QUATFEAT_LIBRARY_NAMESPACE "")
if(QUATFEAT_PREBUILT_LIBRARIES)
  if(NOT QUATFEAT_BUILD_PYTHON OR QUATFEAT_BUILD_APPS OR QUATFEAT_BUILD_TESTS OR
     QUATFEAT_BUILD_FUZZERS OR QUATFEAT_BUILD_BENCHMARKS)
    message(FATAL_ERROR "quatfeat: QUATFEAT_PREBUILT_LIBRARIES is for a build of the Python "
      "module alone (QUATFEAT_BUILD_PYTHON ON; apps, tests, benchmarks and fuzzers OFF)")
  endif()
  if(NOT EXISTS "${QUATFEAT_PREBUILT_LIBRARIES}/quatfeat-prebuilt.cmake")
    message(FATAL_ERROR "quatfeat: QUATFEAT_PREBUILT_LIBRARIES is '${QUATFEAT_PREBUILT_LIBRARIES}', "
      "which holds no quatfeat-prebuilt.cmake (a configured top-level quatfeat build folder does)")
  endif()
  include("${QUATFEAT_PREBUILT_LIBRARIES}/quatfeat-prebuilt.cmake")
elseif(QUATFEAT_BUILD_APPS OR QUATFEAT_BUILD_TESTS OR QUATFEAT_BUILD_FUZZERS OR QUATFEAT_BUILD_PYTHON)
  if(QUATFEAT_BUILD_PYTHON)
    set(CMAKE_POSITION_INDEPENDENT_CODE ON)
  endif()
  add_subdirectory(src)
endif()
if(QUATFEAT_BUILD_APPS OR QUATFEAT_BUILD_BENCHMARKS)
  add_subdirectory(apps)
endif()
if(QUATFEAT_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
if(QUATFEAT_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(QUATFEAT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
