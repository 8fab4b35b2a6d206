# VIO tests. Suites are named Vio* so that `ctest -R Vio` selects them: the simulator's
# (VioSim*, sim_tests.cmake, owned by the simulator) and the filter's (VioEkf*, VioApp*).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/sim_tests.cmake)
  include(${CMAKE_CURRENT_SOURCE_DIR}/sim_tests.cmake)
endif()
quatfeat_add_test(vio_ekf_test
  SOURCES
    ${CMAKE_CURRENT_SOURCE_DIR}/ekf_jacobian_test.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/ekf_propagation_test.cpp
  LIBS quatfeat_vio)
