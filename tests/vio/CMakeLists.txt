# VIO tests. Suites are named Vio* so that `ctest -R Vio` selects them: the simulator's
# (VioSim*, sim_tests.cmake, owned by the simulator) and the filter's (VioEkf*, VioApp*).
include(${CMAKE_CURRENT_SOURCE_DIR}/sim_tests.cmake)
quatfeat_add_test(vio_ekf_test
  SOURCES
    ${CMAKE_CURRENT_SOURCE_DIR}/ekf_interval_test.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/ekf_jacobian_test.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/ekf_propagation_test.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/ekf_evaluation_test.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/ekf_observability_test.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/ekf_update_test.cpp
  LIBS quatfeat_vio)
# The linearization observer, the local observability matrix and quatfeat-observability's
# parse() and run() (in process).
quatfeat_add_test(vio_observability_test
  SOURCES
    ${CMAKE_CURRENT_SOURCE_DIR}/observability_test.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/observability_app_test.cpp
  LIBS quatfeat_vio)
quatfeat_add_test(vio_config_file_test
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/config_file_test.cpp
  LIBS quatfeat_vio)
# The statistical tests (simulated flights).
quatfeat_add_test(vio_ekf_consistency_test
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/ekf_consistency_test.cpp
  LIBS quatfeat_vio)
# The command line, run as a subprocess.
if(TARGET quatfeat-vio)
  quatfeat_add_test(vio_app_test
    SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/ekf_app_test.cpp
    LIBS quatfeat_common)
  add_dependencies(vio_app_test quatfeat-vio)
  target_compile_definitions(vio_app_test PRIVATE QUATFEAT_VIO_APP="$<TARGET_FILE:quatfeat-vio>")
endif()

# Extreme flag values are bounded: exit 2 with a message naming the limit, at once, instead
# of a run of hours or one that exhausts memory.
if(TARGET quatfeat-vio)
  set(expect sh ${PROJECT_SOURCE_DIR}/tests/bundle_adjustment/expect_exit.sh)
  set(vio $<TARGET_FILE:quatfeat-vio> --quiet --out ${CMAKE_CURRENT_BINARY_DIR}/vio_bounds_out)
  # name|regex|flags (space-separated)
  set(cases
      "Duration|--duration|--duration 36000"
      "Runs|--runs|--runs 1000"
      "ImuRate|--imu-rate|--imu-rate 10000"
      "InternalRate|--internal-rate|--internal-rate 100000"
      "CameraRate|--camera-rate|--camera-rate 1000"
      "FeaturesInView|--features-in-view|--features-in-view 10000"
      "MaxRange|--max-range|--max-range 1e9"
      "Altitude|--max-altitude|--max-altitude 1e6"
      "Speed|--max-speed|--max-speed 1e6"
      "SamplesPerRun|duration [*] imu_rate|--duration 3600 --imu-rate 2000"
      "IntegrationSteps|duration [*] internal_rate|--duration 3600 --internal-rate 20000"
      "SamplesOverAllRuns|runs [*] duration [*] imu_rate|--runs 200 --duration 1000"
      "FeaturesInRange|features within max_range|--features-in-view 1000 --fov-deg 1")
  foreach(case IN LISTS cases)
    string(REPLACE "|" ";" fields "${case}")
    list(GET fields 0 name)
    list(GET fields 1 regex)
    list(GET fields 2 flags)
    separate_arguments(flags UNIX_COMMAND "${flags}")
    add_test(NAME VioApp.Bounded_${name} COMMAND ${expect} 2 "${regex}" ${vio} ${flags})
  endforeach()
endif()
