# The simulator's tests (suites VioSim*), included by tests/vio/CMakeLists.txt.
quatfeat_add_test(vio_sim_test
  SOURCES
    ${CMAKE_CURRENT_LIST_DIR}/sim_imu_test.cpp
    ${CMAKE_CURRENT_LIST_DIR}/sim_trajectory_test.cpp
    ${CMAKE_CURRENT_LIST_DIR}/sim_camera_test.cpp
    ${CMAKE_CURRENT_LIST_DIR}/sim_config_test.cpp
  LIBS quatfeat_vio)
