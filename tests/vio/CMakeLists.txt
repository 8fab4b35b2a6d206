# VIO tests. Suites are named Vio* so that `ctest -R Vio` selects them: the simulator's
# (VioSim*, sim_tests.cmake, owned by the simulator) and the filter's (VioEkf*, VioApp*).
include(${CMAKE_CURRENT_SOURCE_DIR}/sim_tests.cmake)
quatfeat_add_test(vio_ekf_test
  SOURCES
    ${CMAKE_CURRENT_SOURCE_DIR}/ekf_jacobian_test.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/ekf_propagation_test.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/ekf_evaluation_test.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/ekf_observability_test.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/ekf_update_test.cpp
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
