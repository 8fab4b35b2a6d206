# quatfeat_vio: the VIO filter (EKF over three feature parameterizations, evaluation) and
# the simulator (its sources are listed in sim.cmake).
set(QUATFEAT_VIO_FILTER_SOURCES
  ${CMAKE_CURRENT_SOURCE_DIR}/imu_state.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/ekf.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/evaluation.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/config_file.cpp)
include(${CMAKE_CURRENT_SOURCE_DIR}/sim.cmake)
add_library(quatfeat_vio STATIC ${QUATFEAT_VIO_FILTER_SOURCES} ${QUATFEAT_VIO_SIM_SOURCES})
target_include_directories(quatfeat_vio PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(quatfeat_vio PUBLIC quatfeat::quatfeat quatfeat_common)
quatfeat_add_dev_target(quatfeat_vio)
