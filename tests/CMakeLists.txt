find_package(GTest REQUIRED)
include(GoogleTest)

# quatfeat_add_test(<name> SOURCES ... LIBS ...): a GoogleTest executable registered with
# CTest test by test, built with our warnings (and sanitizers when QUATFEAT_SANITIZE). With
# QUATFEAT_UNITY_TESTS its files are compiled four to a unit: Eigen, Ceres and GoogleTest are
# parsed, and the templates the files share instantiated and optimized, once per four files.
function(quatfeat_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  if(QUATFEAT_UNITY_TESTS)
    set_target_properties(${name} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 4)
  endif()
  # src/ for the header-only helpers the tests share with the apps (common/numeric_jacobian.hpp).
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(${name} PRIVATE quatfeat::quatfeat GTest::gtest GTest::gtest_main ${ARG_LIBS})
  quatfeat_add_dev_target(${name})
  target_compile_definitions(${name} PRIVATE QUATFEAT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

add_subdirectory(common)
add_subdirectory(core)
add_subdirectory(headers)            # every header stands alone
add_subdirectory(ceres)              # quatfeat::ceres only
add_subdirectory(triangulation)
add_subdirectory(bundle_adjustment)  # quatfeat_bundle_adjustment (Ceres) only
add_subdirectory(vio)
add_subdirectory(numeric_edges)
add_subdirectory(linearity)
add_subdirectory(apps)               # the registry of the apps
add_subdirectory(consumer)           # QUATFEAT_INSTALL only
